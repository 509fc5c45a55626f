"""MERL measured BRDF tables (Matusik et al. 2003): the ``.binary`` format, its parameterisation, look-ups.

A file holds three int32 dimensions (90, 90, 180: θ_h, θ_d, φ_d) and then the red, green and
blue tables as float64, each 90·90·180 values in C order (φ_d fastest). A stored value times the
channel's scale factor (1/1500, 1.15/1500, 1.66/1500) is the BRDF in sr⁻¹; a negative value
marks an unmeasured bin. The coordinates are Rusinkiewicz's half/difference angles (1998):
θ_h is indexed non-linearly, ``int(sqrt(θ_h / (π/2)) · 90)``, to resolve the specular peak;
θ_d linearly over [0, π/2); φ_d over [0, π) only, since reciprocity makes f(φ_d) = f(φ_d + π)
— a negative φ_d is shifted by π, as the format's reference code does.

Colour: MERL's values are the camera's RGB after its calibration; the loader takes them as
linear sRGB (Rec. 709 primaries, D65 white), the usual reading, and :meth:`MerlBRDF.working_rgb`
converts look-ups to ScatterLab's working RGB. ``info``-style figures stay in the file's RGB.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Literal

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.files import write_atomically

DIMS = (90, 90, 180)  # θ_h, θ_d, φ_d bins
SCALE = np.array([1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0])
_HEADER_BYTES = 3 * 4
_VALUES = DIMS[0] * DIMS[1] * DIMS[2]

Interpolation = Literal["nearest", "trilinear"]


def _normalised(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rotate(v: np.ndarray, axis: str, angle: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (…, 3) about the z or y axis by ``angle`` (…)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    if axis == "z":
        return np.stack([c * x - s * y, s * x + c * y, z], axis=-1)
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def half_diff_angles(wi: np.ndarray, wo: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(θ_h, φ_h, θ_d, φ_d) of unit directions in the local frame, normal +z (Rusinkiewicz 1998)."""
    wi, wo = np.asarray(wi, float), np.asarray(wo, float)
    h = _normalised(wi + wo)
    theta_h = np.arccos(np.clip(h[..., 2], -1.0, 1.0))
    phi_h = np.arctan2(h[..., 1], h[..., 0])
    d = _rotate(_rotate(wi, "z", -phi_h), "y", -theta_h)
    theta_d = np.arccos(np.clip(d[..., 2], -1.0, 1.0))
    phi_d = np.arctan2(d[..., 1], d[..., 0])
    return theta_h, phi_h, theta_d, phi_d


def directions_from_half_diff(theta_h, phi_h, theta_d, phi_d) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`half_diff_angles`: (ωᵢ, ωₒ)."""
    d = np.stack([np.sin(theta_d) * np.cos(phi_d), np.sin(theta_d) * np.sin(phi_d), np.cos(theta_d)], axis=-1)
    h = np.stack([np.sin(theta_h) * np.cos(phi_h), np.sin(theta_h) * np.sin(phi_h), np.cos(theta_h)], axis=-1)
    wi = _rotate(_rotate(d, "y", np.asarray(theta_h)), "z", np.asarray(phi_h))
    wo = 2.0 * np.sum(wi * h, axis=-1, keepdims=True) * h - wi
    return wi, wo


def _continuous_indices(theta_h, theta_d, phi_d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions in bin units (bin k spans [k, k+1)), the format's mapping, φ_d folded into [0, π)."""
    u_h = np.sqrt(np.clip(theta_h, 0.0, np.pi / 2) / (np.pi / 2)) * DIMS[0]
    u_d = np.clip(theta_d, 0.0, np.pi / 2) / (np.pi / 2) * DIMS[1]
    u_p = np.mod(phi_d, np.pi) / np.pi * DIMS[2]
    return u_h, u_d, u_p


def bin_centres() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ_h, θ_d, φ_d) at the centre of every bin, each of shape ``DIMS`` (radians)."""
    k_h, k_d, k_p = (np.arange(n) + 0.5 for n in DIMS)
    theta_h = (k_h / DIMS[0]) ** 2 * (np.pi / 2)
    theta_d = k_d / DIMS[1] * (np.pi / 2)
    phi_d = k_p / DIMS[2] * np.pi
    return np.meshgrid(theta_h, theta_d, phi_d, indexing="ij")


@lru_cache(maxsize=1)
def _srgb_to_working_matrix() -> np.ndarray:
    """The (linear) sRGB → working RGB conversion as a 3 × 3 matrix: a whole table converts at once."""
    from scatterlab.color.display import srgb_to_working

    return srgb_to_working(np.eye(3), encoded=False).T


@dataclass(frozen=True)
class MerlBRDF:
    """A MERL table: ``stored`` (3, 90, 90, 180) values as in the file (scale factors not applied)."""

    stored: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        stored = np.asarray(self.stored, dtype=np.float64)
        if stored.shape != (3, *DIMS):
            raise ScatterLabError(f"a MERL table has shape (3, {', '.join(map(str, DIMS))}), got {stored.shape}")
        if not np.all(np.isfinite(stored)):
            raise ScatterLabError(f"MERL table {self.name or ''} holds NaN or infinite values".replace("  ", " "))
        object.__setattr__(self, "stored", stored)

    @property
    def measured(self) -> np.ndarray:
        """(3, 90, 90, 180) mask of measured bins (the format marks the others negative)."""
        return self.stored >= 0.0

    @property
    def unmeasured_fraction(self) -> float:
        return float(1.0 - self.measured.mean())

    @property
    def values(self) -> np.ndarray:
        """(90, 90, 180, 3) BRDF values in sr⁻¹ (file RGB), unmeasured bins 0."""
        return np.moveaxis(np.where(self.measured, self.stored, 0.0) * SCALE[:, None, None, None], 0, -1)

    def lookup(self, wi: np.ndarray, wo: np.ndarray, interpolation: Interpolation = "trilinear") -> np.ndarray:
        """f(ωᵢ, ωₒ) in sr⁻¹ (file RGB), shape (…, 3); 0 below the horizon. Trilinear interpolation
        weighs the measured neighbours among the 8 bin centres (φ_d wraps, θ_h and θ_d clamp)."""
        wi, wo = np.asarray(wi, float), np.asarray(wo, float)
        theta_h, _, theta_d, phi_d = half_diff_angles(wi, wo)
        u = _continuous_indices(theta_h, theta_d, phi_d)
        above = (wi[..., 2] > 0) & (wo[..., 2] > 0)
        if interpolation == "nearest":
            k = [np.clip(np.floor(x).astype(int), 0, n - 1) for x, n in zip(u, DIMS)]
            value = self.values[k[0], k[1], k[2]]
        elif interpolation == "trilinear":
            value = self._trilinear(u)
        else:
            raise ScatterLabError(f"interpolation must be 'nearest' or 'trilinear', got {interpolation!r}")
        return np.where(above[..., None], value, 0.0)

    def _trilinear(self, u) -> np.ndarray:
        values = self.values
        measured = np.moveaxis(self.measured, 0, -1).astype(float)
        total = np.zeros((*np.shape(u[0]), 3))
        weights = np.zeros_like(total)
        base = [np.floor(x - 0.5).astype(int) for x in u]
        frac = [x - 0.5 - b for x, b in zip(u, base)]
        for corner in range(8):
            offsets = [(corner >> axis) & 1 for axis in range(3)]
            k_h = np.clip(base[0] + offsets[0], 0, DIMS[0] - 1)
            k_d = np.clip(base[1] + offsets[1], 0, DIMS[1] - 1)
            k_p = np.mod(base[2] + offsets[2], DIMS[2])
            w = np.ones_like(frac[0])
            for axis, o in enumerate(offsets):
                w = w * (frac[axis] if o else 1.0 - frac[axis])
            m = measured[k_h, k_d, k_p]
            total += (w[..., None] * m) * values[k_h, k_d, k_p]
            weights += w[..., None] * m
        return np.divide(total, weights, out=np.zeros_like(total), where=weights > 0)

    def working_rgb(self, rgb: np.ndarray) -> np.ndarray:
        """File RGB (taken as linear sRGB) → ScatterLab's working RGB (Stiles & Burch 1959, E white)."""
        return np.asarray(rgb, float) @ _srgb_to_working_matrix().T


def tabulate(brdf: Callable[[np.ndarray, np.ndarray], np.ndarray], name: str = "") -> MerlBRDF:
    """A MERL table of an isotropic ``brdf(ωᵢ, ωₒ) -> (…, 3)`` in sr⁻¹, sampled at the bin centres (φ_h = 0).

    Centres whose directions fall below the horizon are evaluated too (a bin near grazing holds
    valid pairs although its centre does not); a negative value is stored as unmeasured.

    Parameters
    ----------
    brdf : callable
        ``brdf(wi, wo)`` of unit directions (..., 3) → (..., 3) in sr⁻¹.
    name : str
        The table's name.

    Returns
    -------
    MerlBRDF
        The table.

    References
    ----------
    S. Rusinkiewicz, "A new change of variables for efficient BRDF representation", EGWR 1998 (the
    half/difference angles of the MERL layout).
    """
    theta_h, theta_d, phi_d = bin_centres()
    wi, wo = directions_from_half_diff(theta_h, np.zeros_like(theta_h), theta_d, phi_d)
    f = np.asarray(brdf(wi, wo), dtype=float)
    stored = np.moveaxis(np.where(f >= 0.0, f / SCALE, -1.0), -1, 0)
    return MerlBRDF(stored, name)


def read_merl(path: str | os.PathLike) -> MerlBRDF:
    """Read a MERL ``.binary`` file; truncated files, other dimensions and NaNs are clear errors.

    Parameters
    ----------
    path : str or PathLike
        A MERL ``.binary`` file.

    Returns
    -------
    MerlBRDF
        The table (90 × 90 × 180 × 3, sr⁻¹; unmeasured bins negative).

    References
    ----------
    W. Matusik, H. Pfister, M. Brand and L. McMillan, "A data-driven reflectance model",
    ACM TOG 22(3), 2003 (the format).
    """
    source = Path(path)
    try:
        data = source.read_bytes()
    except OSError as exc:
        raise ScatterLabError(f"cannot read MERL file {source}: {exc.strerror or exc}") from None
    if len(data) < _HEADER_BYTES:
        raise ScatterLabError(f"{source.name} is not a MERL file: {len(data)} bytes, shorter than its header")
    dims = tuple(int(d) for d in np.frombuffer(data[:_HEADER_BYTES], dtype="<i4"))
    if dims != DIMS:
        raise ScatterLabError(f"{source.name}: MERL dimensions must be {DIMS}, the file says {dims}")
    expected = _HEADER_BYTES + 3 * _VALUES * 8
    if len(data) != expected:
        state = "truncated" if len(data) < expected else "longer than a MERL table"
        raise ScatterLabError(f"{source.name} is {state}: {len(data)} bytes, a MERL table has {expected}")
    stored = np.frombuffer(data[_HEADER_BYTES:], dtype="<f8").reshape(3, *DIMS).copy()
    return MerlBRDF(stored, source.stem)


def write_merl(table: MerlBRDF, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``table`` as a MERL ``.binary`` file (atomically; never replacing a file unasked).

    Parameters
    ----------
    table : MerlBRDF
        The table.
    path : str or PathLike
        Where to write.
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    Path
        The file written.
    """
    payload = np.asarray(DIMS, dtype="<i4").tobytes() + np.ascontiguousarray(table.stored, dtype="<f8").tobytes()
    return write_atomically(path, lambda tmp: tmp.write_bytes(payload), overwrite=overwrite)
