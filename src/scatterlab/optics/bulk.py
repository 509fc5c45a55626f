"""Bulk optical properties of a suspension of spheres (Frisvad et al. 2007)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from scatterlab._validate import positive_array
from scatterlab.color import spectrum_to_rgb
from scatterlab.errors import ScatterLabError
from scatterlab.optics.mie import HostAbsorption, sphere_cross_sections
from scatterlab.optics.size_distribution import SizeDistribution


@dataclass(frozen=True)
class ParticleComponent:
    """One kind of particle: its complex index spectrum (or a constant) and sizes."""

    index: complex | np.ndarray
    sizes: SizeDistribution
    name: str = "particles"


@dataclass(frozen=True)
class RGBOptics:
    """Band-averaged optical properties in the linear working space (R, G, B)."""

    sigma_s_per_m: np.ndarray
    sigma_a_per_m: np.ndarray
    g: np.ndarray
    eta: np.ndarray

    @property
    def sigma_t_per_m(self) -> np.ndarray:
        return self.sigma_s_per_m + self.sigma_a_per_m

    def to_dict(self) -> dict[str, list[float]]:
        return {k: np.asarray(getattr(self, k), dtype=float).tolist() for k in ("sigma_s_per_m", "sigma_a_per_m", "g", "eta")}


@dataclass(frozen=True)
class SpectralOptics:
    """σs(λ), σa(λ) in m⁻¹, asymmetry g(λ) and real bulk index η(λ) on a wavelength grid."""

    wavelength_nm: np.ndarray
    sigma_s_per_m: np.ndarray
    sigma_a_per_m: np.ndarray
    g: np.ndarray
    eta: np.ndarray
    parameters: dict = field(default_factory=dict, compare=False)

    @property
    def sigma_t_per_m(self) -> np.ndarray:
        return self.sigma_s_per_m + self.sigma_a_per_m

    @property
    def albedo(self) -> np.ndarray:
        return np.divide(self.sigma_s_per_m, self.sigma_t_per_m, out=np.zeros_like(self.sigma_s_per_m), where=self.sigma_t_per_m > 0)

    def to_rgb(self) -> RGBOptics:
        """Band averages per DESIGN.md: coefficients clamped ≥ 0, g to [−1, 1]."""
        wl = self.wavelength_nm
        return RGBOptics(
            sigma_s_per_m=spectrum_to_rgb(self.sigma_s_per_m, wl, "coefficient"),
            sigma_a_per_m=spectrum_to_rgb(self.sigma_a_per_m, wl, "coefficient"),
            g=spectrum_to_rgb(self.g, wl, "asymmetry"),
            eta=spectrum_to_rgb(self.eta, wl, "index"),
        )

    def to_dict(self) -> dict:
        """The JSON layout of ``scatterlab optics … --json``."""
        out = {k: np.asarray(getattr(self, k), dtype=float).tolist() for k in ("wavelength_nm", "sigma_s_per_m", "sigma_a_per_m", "g", "eta")}
        out["rgb"] = self.to_rgb().to_dict()
        if self.parameters:
            out["parameters"] = dict(self.parameters)
        return out


def host_absorption_per_m(host_index: np.ndarray, wavelength_nm: np.ndarray) -> np.ndarray:
    """Absorption coefficient 4π n″/λ₀ of the host, in m⁻¹ (Frisvad et al. 2007, Eq. 4).

    Parameters
    ----------
    host_index : array_like
        Complex index per wavelength.
    wavelength_nm : array_like
        Wavelengths in nm.

    Returns
    -------
    ndarray
        σa of the host, m⁻¹.

    References
    ----------
    J. R. Frisvad, N. J. Christensen and H. W. Jensen, ACM TOG 26(3), 2007, Eq. 4.
    """
    return 4.0 * np.pi * np.asarray(host_index).imag / (np.asarray(wavelength_nm, dtype=float) * 1e-9)


def bulk_optical_properties(
    wavelength_nm: np.ndarray,
    host_index: complex | np.ndarray,
    components: Sequence[ParticleComponent],
    *,
    host_absorption: HostAbsorption = "separate",
    parameters: dict | None = None,
) -> SpectralOptics:
    """σs, σa, g and η of particles suspended in a host (Frisvad et al. 2007, Eqs. 18–21).

    σt = 4πn″_host/λ₀ + Σ ∫ C_ext N dr, σs = Σ ∫ C_sca N dr, σa = σt − σs and
    g = Σ ∫ g C_sca N dr / σs. The real bulk index is the volume-weighted mean of the
    real parts of host and particles (a dilute-suspension mixing rule).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths in nm, (N,).
    host_index : complex or array_like
        The host's complex index n′ + i n″ (scalar or per wavelength).
    components : sequence of ParticleComponent
        The particle kinds: their complex indices and number-density size distributions.
    host_absorption : {"separate", "full"}
        How the host's absorption enters (:func:`~scatterlab.optics.mie.sphere_cross_sections`).
    parameters : dict, optional
        The production parameters, kept with the result for its provenance.

    Returns
    -------
    SpectralOptics
        σs, σa (m⁻¹), g and η per wavelength.

    References
    ----------
    J. R. Frisvad, N. J. Christensen and H. W. Jensen, "Computing the scattering properties of
    participating media using Lorenz–Mie theory", ACM TOG 26(3), 2007, Eqs. 18–21.
    """
    wl = positive_array("wavelength_nm", wavelength_nm).ravel()
    n_host = np.broadcast_to(np.asarray(host_index, dtype=complex), wl.shape)
    if not components:
        raise ScatterLabError("at least one particle component is needed (use a zero volume fraction for none)")
    sigma_t = host_absorption_per_m(n_host, wl)
    sigma_s = np.zeros_like(wl)
    g_weighted = np.zeros_like(wl)
    eta = n_host.real.copy()
    for component in components:
        n_part = np.broadcast_to(np.asarray(component.index, dtype=complex), wl.shape)
        sizes = component.sizes
        cross = sphere_cross_sections(n_part, n_host, sizes.radius_m, wl, host_absorption=host_absorption)
        number = sizes.number_density_per_m3[None, :]
        sigma_t = sigma_t + np.sum(cross.extinction_m2 * number, axis=1)
        scattering = np.sum(cross.scattering_m2 * number, axis=1)
        sigma_s = sigma_s + scattering
        g_weighted = g_weighted + np.sum(cross.asymmetry * cross.scattering_m2 * number, axis=1)
        eta = eta + sizes.volume_fraction * (n_part.real - n_host.real)
    g = np.divide(g_weighted, sigma_s, out=np.zeros_like(sigma_s), where=sigma_s > 0)
    return SpectralOptics(
        wavelength_nm=wl,
        sigma_s_per_m=sigma_s,
        sigma_a_per_m=np.maximum(sigma_t - sigma_s, 0.0),
        g=g,
        eta=eta,
        parameters=dict(parameters or {}),
    )
