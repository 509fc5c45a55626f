"""Optical properties of a homogeneous scattering medium, as the dipole models use them."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scatterlab._validate import finite_in_range
from scatterlab.errors import ScatterLabError


class DerivedCoefficients:
    """The quantities the dipoles derive from σs, σa and g, written once for any array type: numpy here,
    Dr.Jit per lane on the render side (:class:`scatterlab.render.sss.coefficients.Lanes`), which
    overrides :meth:`sqrt`."""

    sigma_s: Any
    sigma_a: Any
    g: Any

    @staticmethod
    def sqrt(x):
        """√x in this medium's array type."""
        return np.sqrt(x)

    @property
    def sigma_t(self):
        return self.sigma_s + self.sigma_a

    @property
    def reduced_sigma_s(self):
        """σs′ = (1 − g)σs."""
        return (1.0 - self.g) * self.sigma_s

    @property
    def reduced_sigma_t(self):
        """σt′ = σs′ + σa."""
        return self.reduced_sigma_s + self.sigma_a

    @property
    def reduced_albedo(self):
        """α′ = σs′/σt′."""
        return self.reduced_sigma_s / self.reduced_sigma_t

    @property
    def albedo(self):
        return self.sigma_s / self.sigma_t

    @property
    def diffusion_coefficient(self):
        """D = 1/(3σt′) (classical diffusion)."""
        return 1.0 / (3.0 * self.reduced_sigma_t)

    @property
    def sigma_tr(self):
        """Effective transport coefficient σtr = √(3σa σt′) = √(σa/D)."""
        return self.sqrt(3.0 * self.sigma_a * self.reduced_sigma_t)


@dataclass(frozen=True)
class Medium(DerivedCoefficients):
    """σs, σa in m⁻¹, asymmetry g and relative index η = n_inside / n_outside.

    σs, σa and g may be floats or arrays of colour channels (same length); η is one
    real number (the interface geometry — refraction — does not depend on channel).
    """

    sigma_s: float | np.ndarray
    sigma_a: float | np.ndarray
    g: float | np.ndarray = 0.0
    eta: float = 1.3

    def __post_init__(self) -> None:
        s, a, g = (np.asarray(v, dtype=float) for v in (self.sigma_s, self.sigma_a, self.g))
        try:
            s, a, g = np.broadcast_arrays(s, a, g)
        except ValueError:
            raise ScatterLabError("sigma_s, sigma_a and g must be scalars or arrays of equal length") from None
        if s.ndim > 1 or not np.all(np.isfinite([s, a, g])):
            raise ScatterLabError("sigma_s, sigma_a and g must be finite scalars or 1-D channel arrays")
        if np.any(s < 0) or np.any(a < 0) or np.any(s + a <= 0):
            raise ScatterLabError("sigma_s and sigma_a must be ≥ 0 with σs + σa > 0 (per metre)")
        if np.any(np.abs(g) >= 1):
            raise ScatterLabError("g must lie in (−1, 1)")
        finite_in_range("eta", self.eta, 1.0, 4.0)
        object.__setattr__(self, "sigma_s", s.copy() if s.ndim else float(s))
        object.__setattr__(self, "sigma_a", a.copy() if a.ndim else float(a))
        object.__setattr__(self, "g", g.copy() if g.ndim else float(g))
        object.__setattr__(self, "eta", float(self.eta))

    @property
    def channels(self) -> int:
        """Number of colour channels (0 for a scalar medium)."""
        return int(np.size(self.sigma_s)) if np.ndim(self.sigma_s) else 0

    def each_channel(self) -> list[Medium]:
        """Every colour channel as a scalar medium (``[self]`` for a scalar medium)."""
        return [self.channel(c) for c in range(self.channels)] if self.channels else [self]

    def channel(self, index: int) -> Medium:
        """One colour channel as a scalar medium."""
        if not self.channels:
            return self
        if not 0 <= index < self.channels:
            raise ScatterLabError(f"channel must be in [0, {self.channels - 1}], got {index}")
        return Medium(self.sigma_s[index], self.sigma_a[index], self.g[index], self.eta)
