"""Where a translucent object's medium comes from at a point: constants, textures, or spectra.

The ``bssrdf`` material (:mod:`~scatterlab.render.sss.material`) holds one :class:`MediumField`. In an RGB variant with
constant values the field is constant and the model's parameters are computed once (the fast
path). Otherwise :meth:`MediumField.at` gives the medium of every lane at an interaction as
:class:`Lanes` — σs, σa, g as ``mi.Spectrum``, i.e. per RGB channel or, in a spectral variant,
at the path's wavelength samples — and the model's parameters are computed per lane:

* **coefficients** ``sigma_s``, ``sigma_a``, ``g``: evaluated at the interaction;
* **artist** ``albedo`` (the model's total diffuse reflectance R_d) and ``mfp`` (diffuse mean
  free path 1/σ_tr, metres): inverted per texel through the model's own R_d(α′) at the fixed η
  (a table uniform in R_d, :func:`scatterlab.bssrdf.inversion.kernel_table`, interpolated
  linearly), then σs, σa by Jensen & Buhler (2002, §4).

A value is a constant (a float or RGB triple) or any Mitsuba texture (``bitmap``, ``spectrum``,
``checkerboard``…). In spectral variants a constant RGB triple becomes a smooth spectrum by
Jakob & Hanika's (2019) sRGB model, scaled by its largest channel so that coefficients above 1
per metre keep their size; a nested texture is evaluated at the path's wavelengths by Mitsuba.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.bssrdf.inversion import artist_coefficients, artist_medium, kernel_table
from scatterlab.bssrdf.medium import DerivedCoefficients, Medium
from scatterlab.errors import ScatterLabError
from scatterlab.render.backend import is_spectral

#: Wavelengths standing for the R, G, B bands where a spectral texture is summarised per band (the
#: representative medium that chooses sampling radii), in nm.
BAND_WAVELENGTHS_NM = (610.0, 550.0, 465.0)
#: Texels per side of the uv grid a texture is summarised (and range-checked) on at load time.
SUMMARY_GRID = 32


class Lanes(DerivedCoefficients):
    """σs, σa (m⁻¹) and g per lane as ``mi.Spectrum``, with one relative index η: the medium the model's
    parameter functions (:data:`scatterlab.bssrdf.dipoles.PARAMETERS`) take, in Dr.Jit."""

    channels = 3  # the numpy namespace's broadcasting hint; Dr.Jit broadcasts by itself

    def __init__(self, sigma_s: Any, sigma_a: Any, g: Any, eta: float) -> None:
        self.sigma_s, self.sigma_a, self.g, self.eta = sigma_s, sigma_a, g, float(eta)

    @staticmethod
    def sqrt(x: Any) -> Any:
        return dr.sqrt(dr.maximum(x, 0.0))


class Value:
    """One parameter of the medium: a constant (float or RGB) or a Mitsuba texture."""

    def __init__(self, name: str, value: Any) -> None:
        self.name = name
        self.texture = value if isinstance(value, mi.Texture) else None
        if self.texture is None:
            try:
                rgb = np.broadcast_to(np.array(value, dtype=float).ravel(), (3,)).copy()
            except (TypeError, ValueError):
                raise ScatterLabError(f"bssrdf material: {name} must be a float, an RGB value or a texture, "
                                      f"got {value!r}") from None
            if not np.all(np.isfinite(rgb)):
                raise ScatterLabError(f"bssrdf material: {name} must be finite, got {rgb.tolist()}")
            self.rgb = rgb
            self._spectral = _rgb_spectrum(rgb, name) if is_spectral() else None

    @property
    def constant(self) -> bool:
        return self.texture is None

    def eval(self, si: Any, active: Any = True) -> Any:
        """The value per lane at ``si`` (its uv; its wavelengths in spectral variants)."""
        if self.texture is not None:
            return self.texture.eval(si, active)
        if self._spectral is None:
            return mi.Spectrum(*(float(v) for v in self.rgb))
        coefficients, scale = self._spectral
        return mi.Spectrum(mi.srgb_model_eval(mi.Vector3f(*coefficients), si.wavelengths)) * scale

    def summary(self) -> np.ndarray:
        """(texels, 3) values on a uv grid (a spectral texture at :data:`BAND_WAVELENGTHS_NM`)."""
        if self.texture is None:
            return self.rgb[None, :]
        k = SUMMARY_GRID
        u, v = np.meshgrid((np.arange(k) + 0.5) / k, (np.arange(k) + 0.5) / k)
        si = dr.zeros(mi.SurfaceInteraction3f, k * k)
        si.uv = mi.Point2f(u.ravel(), v.ravel())
        if not is_spectral():
            return np.array(self.texture.eval(si)).reshape(3, -1).T
        bands = []
        for wavelength in BAND_WAVELENGTHS_NM:
            si.wavelengths = mi.Spectrum(wavelength)
            bands.append(np.array(self.texture.eval(si))[0])
        return np.stack(bands, axis=1)


def _rgb_spectrum(rgb: np.ndarray, name: str) -> tuple[tuple[float, float, float], float]:
    """(sRGB-model coefficients, scale) of a non-negative RGB triple: spectrum(λ) = scale · model(λ)."""
    if np.any(rgb < 0):
        raise ScatterLabError(f"bssrdf material: in a spectral variant {name} must be ≥ 0 per channel (an RGB "
                              f"triple becomes a spectrum), got {rgb.tolist()}")
    scale = float(np.max(rgb))
    if scale == 0.0:
        return (0.0, 0.0, 0.0), 0.0
    return tuple(float(c) for c in mi.srgb_model_fetch(mi.ScalarColor3f(*(rgb / scale)))), scale


@dataclass
class MediumField:
    """The medium of a ``bssrdf`` material: ``kind`` "coefficients" (σs, σa, g) or "artist" (albedo, mfp, g)."""

    kind: str
    values: dict[str, Value]
    model: str
    eta: float

    def __post_init__(self) -> None:
        self.representative = self._representative()
        if self.kind == "artist" and not self.constant:  # the constant path uses the representative medium
            low, high, table = kernel_table(self.model, self.eta)
            self._low, self._high, self._nodes = low, high, len(table)
            self._table = mi.Float(table)

    @property
    def constant(self) -> bool:
        """Constant RGB values: the model's parameters need no per-lane evaluation."""
        return not is_spectral() and all(value.constant for value in self.values.values())

    def at(self, si: Any, active: Any = True) -> Lanes:
        """The medium of each lane at ``si`` (the exit point: its texel drives the profile)."""
        g = self.values["g"].eval(si, active)
        if self.kind == "coefficients":
            return Lanes(self.values["sigma_s"].eval(si, active), self.values["sigma_a"].eval(si, active), g, self.eta)
        albedo = self.values["albedo"].eval(si, active)
        u = mi.Spectrum(*(self._inverse(albedo[c]) for c in range(dr.size_v(mi.Spectrum))))
        sigma_s, sigma_a = artist_coefficients(1.0 - u * u, self.values["mfp"].eval(si, active), g, sqrt=Lanes.sqrt)
        return Lanes(sigma_s, sigma_a, g, self.eta)

    def _inverse(self, albedo: Any) -> Any:
        """u = √(1 − α′) of one band's R_d by linear interpolation in the table (clamped to its range)."""
        position = (dr.clip(albedo, self._low, self._high) - self._low) * ((self._nodes - 1) / (self._high - self._low))
        index = mi.UInt32(dr.minimum(dr.floor(position), self._nodes - 2))
        fraction = position - mi.Float(index)
        return dr.lerp(dr.gather(mi.Float, self._table, index), dr.gather(mi.Float, self._table, index + 1), fraction)

    @cached_property
    def span(self) -> Medium:
        """Every summarised texel's bands as the channels of one medium: the range the field covers (building
        it checks every summarised texel is a valid medium)."""
        samples = {name: value.summary() for name, value in self.values.items()}
        texels = max(len(s) for s in samples.values())
        s = {name: np.broadcast_to(v, (texels, 3)).ravel() for name, v in samples.items()}
        if self.kind == "artist":
            if np.any(s["mfp"] <= 0):
                raise ScatterLabError(f"bssrdf material: mfp must be > 0 m everywhere, got minimum {s['mfp'].min():g}")
            return artist_medium(s["albedo"], s["mfp"], model=self.model, eta=self.eta, g=s["g"])
        return Medium(s["sigma_s"], s["sigma_a"], s["g"], self.eta)

    def _representative(self) -> Medium:
        """One RGB medium standing for the field (per band, the median over the texels): it chooses the
        estimators' sampling radii."""
        bands = {name: np.reshape(getattr(self.span, name), (-1, 3)) for name in ("sigma_s", "sigma_a", "g")}
        return Medium(*(np.median(v, axis=0) for v in bands.values()), self.eta)
