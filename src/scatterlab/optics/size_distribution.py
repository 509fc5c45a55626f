"""Particle size distributions as number densities per radius bin."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scatterlab._validate import finite_in_range, positive_array
from scatterlab.errors import ScatterLabError

#: Upper bound on volume fraction: the independent-scattering assumption of
#: Lorenz–Mie bulk properties needs a dilute suspension.
MAX_VOLUME_FRACTION = 0.5


def sphere_volume(radius_m: np.ndarray) -> np.ndarray:
    """Volume (4/3)πr³ of spheres of the given radii, in m³."""
    return 4.0 / 3.0 * np.pi * np.asarray(radius_m, dtype=float) ** 3


@dataclass(frozen=True)
class SizeDistribution:
    """Spheres of radius ``radius_m[i]`` with number density ``number_density_per_m3[i]``.

    Build one with :func:`monodisperse`, :func:`lognormal`, :func:`from_volume_weights`
    or :func:`from_number_weights`; combine fractions with ``+`` (same particle material).
    """

    radius_m: np.ndarray
    number_density_per_m3: np.ndarray

    def __post_init__(self) -> None:
        r = positive_array("radius_m", self.radius_m).ravel()
        n = positive_array("number_density_per_m3", self.number_density_per_m3, allow_zero=True).ravel()
        if r.shape != n.shape:
            raise ScatterLabError(f"{r.size} radii but {n.size} number densities")
        object.__setattr__(self, "radius_m", r)
        object.__setattr__(self, "number_density_per_m3", n)

    @property
    def diameter_m(self) -> np.ndarray:
        return 2.0 * self.radius_m

    @property
    def volume_fraction(self) -> float:
        """Σ Nᵢ (4/3)π rᵢ³: particle volume per volume of suspension."""
        return float(np.sum(self.number_density_per_m3 * sphere_volume(self.radius_m)))

    def scaled(self, factor: float) -> SizeDistribution:
        """The same shape with all number densities multiplied by ``factor`` (≥ 0)."""
        factor = finite_in_range("scale factor", factor, 0.0)
        return SizeDistribution(self.radius_m, self.number_density_per_m3 * factor)

    def __add__(self, other: SizeDistribution) -> SizeDistribution:
        return SizeDistribution(
            np.concatenate([self.radius_m, other.radius_m]),
            np.concatenate([self.number_density_per_m3, other.number_density_per_m3]),
        )


def _volume_fraction(value: float) -> float:
    return finite_in_range("volume fraction", value, 0.0, MAX_VOLUME_FRACTION)


def monodisperse(diameter_m: float, volume_fraction: float) -> SizeDistribution:
    """Identical spheres of diameter ``diameter_m`` filling ``volume_fraction``.

    Parameters
    ----------
    diameter_m : float
        The spheres' diameter, m.
    volume_fraction : float
        The fraction of the volume they fill.

    Returns
    -------
    SizeDistribution
        One bin.
    """
    d = finite_in_range("diameter", diameter_m, 0.0, low_open=True, unit="m")
    phi = _volume_fraction(volume_fraction)
    return SizeDistribution(np.array([d / 2]), np.array([phi / sphere_volume(d / 2)]))


def from_volume_weights(diameter_m: np.ndarray, volume_weights: np.ndarray, volume_fraction: float) -> SizeDistribution:
    """Tabulated volume-weighted distribution (DATA.md): Nᵢ = φ wᵢ / (Σw · (4/3)π rᵢ³).

    Parameters
    ----------
    diameter_m : array_like
        Bin diameters, m.
    volume_weights : array_like
        Relative particle volume per bin (≥ 0), as particle-sizer data give it.
    volume_fraction : float
        The fraction of the volume the particles fill.

    Returns
    -------
    SizeDistribution
        Number densities per bin, m⁻³.

    References
    ----------
    ``shared/reference/DATA.md`` (the measured size distributions).
    """
    d = positive_array("diameters", diameter_m).ravel()
    w = positive_array("volume weights", volume_weights, allow_zero=True).ravel()
    if d.shape != w.shape or w.sum() <= 0:
        raise ScatterLabError("diameters and volume weights must have equal length and a positive sum")
    phi = _volume_fraction(volume_fraction)
    return SizeDistribution(d / 2, phi * (w / w.sum()) / sphere_volume(d / 2))


def from_number_weights(diameter_m: np.ndarray, number_weights: np.ndarray, volume_fraction: float) -> SizeDistribution:
    """Tabulated number-weighted distribution scaled to fill ``volume_fraction``.

    Parameters
    ----------
    diameter_m : array_like
        Bin diameters, m.
    number_weights : array_like
        Relative numbers of particles per bin (≥ 0).
    volume_fraction : float
        The fraction of the volume the particles fill.

    Returns
    -------
    SizeDistribution
        Number densities per bin, m⁻³.
    """
    d = positive_array("diameters", diameter_m).ravel()
    w = positive_array("number weights", number_weights, allow_zero=True).ravel()
    if d.shape != w.shape or w.sum() <= 0:
        raise ScatterLabError("diameters and number weights must have equal length and a positive sum")
    volume_weights = w * sphere_volume(d / 2)
    return from_volume_weights(d, volume_weights, volume_fraction)


def lognormal(
    median_diameter_m: float,
    geometric_std: float,
    volume_fraction: float,
    *,
    bins: int = 64,
    span_sigmas: float = 4.0,
) -> SizeDistribution:
    """Log-normal number distribution of diameters, discretised on a log grid.

    The count median diameter is ``median_diameter_m`` and ln D has standard deviation
    ln(``geometric_std``); bins cover ± ``span_sigmas`` standard deviations and are
    weighted by the density at their centre (midpoint rule in ln D).

    Parameters
    ----------
    median_diameter_m : float
        The count median diameter, m.
    geometric_std : float
        The geometric standard deviation (> 1).
    volume_fraction : float
        The fraction of the volume the particles fill.
    bins : int
        Number of bins.
    span_sigmas : float
        Half-width of the grid in standard deviations of ln D.

    Returns
    -------
    SizeDistribution
        Number densities per bin, m⁻³.
    """
    d50 = finite_in_range("median diameter", median_diameter_m, 0.0, low_open=True, unit="m")
    s = finite_in_range("geometric standard deviation", geometric_std, 1.0, 10.0, low_open=True)
    if not (isinstance(bins, int) and 2 <= bins <= 10_000):
        raise ScatterLabError(f"bins must be an integer in [2, 10000], got {bins!r}")
    sigma = np.log(s)
    edges = np.linspace(-span_sigmas, span_sigmas, bins + 1)
    centres = 0.5 * (edges[:-1] + edges[1:])
    diameters = d50 * np.exp(sigma * centres)
    return from_number_weights(diameters, np.exp(-0.5 * centres**2), volume_fraction)
