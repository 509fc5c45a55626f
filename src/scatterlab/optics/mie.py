"""Lorenz–Mie cross sections of spheres in a (weakly) absorbing host.

Index convention throughout ScatterLab: n = n′ + i n″ with n″ ≥ 0 for absorption.
Two treatments of host absorption are offered:

``"separate"`` (default)
    Mie theory with the real host index n′_host (miepython's efficiencies), host
    absorption added separately in the bulk as 4πn″_host/λ₀. Fast; for the weakly
    absorbing hosts of foods and beverages it agrees with the full theory to well
    under 1 % (tested for the apple juice model).
``"full"``
    Frisvad, Christensen & Jensen 2007 (ACM TOG 26(3):60, Eqs. 13–17): Mie coefficients
    with the complex host index and the absorbing-host correction of the scattering
    cross section. Evaluated here, vectorised over all spheres, because miepython only
    takes real size parameters.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from typing import Iterator, Literal, get_args

import numpy as np

from scatterlab._validate import positive_array
from scatterlab.errors import ScatterLabError

HostAbsorption = Literal["separate", "full"]
#: The treatments of host absorption, the default first (the CLI's choices).
HOST_ABSORPTION_TREATMENTS: tuple[str, ...] = get_args(HostAbsorption)


@dataclass(frozen=True)
class SphereCrossSections:
    """Per-sphere optics on a (wavelength, radius) grid; cross sections in m²."""

    extinction_m2: np.ndarray
    scattering_m2: np.ndarray
    asymmetry: np.ndarray


#: Cross sections kept per process. Concentrations only scale the number density, so a fit's or a
#: slider's concentrations reuse one entry per size distribution (a juice fit: 91 Mie solves → 3).
CACHE_ENTRIES = 64
_CACHE: dict[tuple, SphereCrossSections] = {}


def size_parameter(radius_m: np.ndarray, wavelength_nm: np.ndarray, host_index: np.ndarray) -> np.ndarray:
    """x = 2π r n_host / λ₀ on a (wavelength, radius) grid (complex if the host index is)."""
    k0 = 2.0 * np.pi / (np.asarray(wavelength_nm, dtype=float) * 1e-9)
    return (k0 * np.asarray(host_index))[:, None] * np.asarray(radius_m, dtype=float)[None, :]


def sphere_cross_sections(
    particle_index: np.ndarray,
    host_index: np.ndarray,
    radius_m: np.ndarray,
    wavelength_nm: np.ndarray,
    *,
    host_absorption: HostAbsorption = "separate",
) -> SphereCrossSections:
    """Extinction and scattering cross sections and asymmetry g of single spheres.

    ``particle_index`` and ``host_index`` are complex spectra (or scalars) on the
    wavelength grid; the result has shape ``(len(wavelength_nm), len(radius_m))``.
    With ``"separate"`` the host is taken as lossless (its n″ is ignored here and
    added by the caller as 4πn″/λ₀); with ``"full"`` the complex host index enters
    the Mie coefficients (Frisvad et al. 2007).

    Parameters
    ----------
    particle_index : array_like
        Complex index of the particles per wavelength (or a scalar).
    host_index : array_like
        Complex index of the host per wavelength (or a scalar).
    radius_m : array_like
        Sphere radii, m.
    wavelength_nm : array_like
        Vacuum wavelengths, nm.
    host_absorption : {"separate", "full"}
        Whether the host's absorption is left to the caller or enters the Mie coefficients.

    Returns
    -------
    SphereCrossSections
        C_ext and C_sca (m²) and g, each (wavelengths, radii).

    References
    ----------
    C. F. Bohren and D. R. Huffman, *Absorption and Scattering of Light by Small Particles*, 1983;
    J. R. Frisvad, N. J. Christensen and H. W. Jensen, ACM TOG 26(3), 2007 (absorbing host);
    efficiencies from miepython.
    """
    wl = positive_array("wavelength_nm", wavelength_nm).ravel()
    r = positive_array("particle radius", radius_m).ravel()
    n_p = np.broadcast_to(np.asarray(particle_index, dtype=complex), wl.shape)
    n_h = np.broadcast_to(np.asarray(host_index, dtype=complex), wl.shape)
    _check_index("particle index", n_p)
    _check_index("host index", n_h)
    if host_absorption not in HOST_ABSORPTION_TREATMENTS:
        raise ScatterLabError(f"host_absorption must be one of {HOST_ABSORPTION_TREATMENTS}, got {host_absorption!r}")
    key = (n_p.tobytes(), n_h.tobytes(), r.tobytes(), wl.tobytes(), host_absorption)
    cached = _CACHE.pop(key, None)
    if cached is None:
        if host_absorption == "separate":
            cached = _read_only(_lossless_host(n_p, n_h.real, r, wl))
        else:
            cached = _read_only(_absorbing_host(n_p, n_h, r, wl))
        if len(_CACHE) >= CACHE_ENTRIES:
            _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = cached  # most recently used last
    return cached


def _read_only(cross: SphereCrossSections) -> SphereCrossSections:
    for array in (cross.extinction_m2, cross.scattering_m2, cross.asymmetry):
        array.setflags(write=False)  # shared between callers through the cache
    return cross


def _check_index(name: str, index: np.ndarray) -> None:
    if not np.all(np.isfinite(index)) or np.any(index.real <= 0) or np.any(index.imag < 0):
        raise ScatterLabError(f"{name} must have a positive real part and an imaginary part ≥ 0 (n′ + i n″)")


def _miepython():
    """Import miepython with its numba kernels when numba is present (~80× faster)."""
    os.environ.setdefault("MIEPYTHON_USE_JIT", "1" if importlib.util.find_spec("numba") else "0")
    import miepython

    return miepython


def _lossless_host(n_p: np.ndarray, n_h: np.ndarray, r: np.ndarray, wl: np.ndarray) -> SphereCrossSections:
    """Classical Lorenz–Mie in a real host, through miepython (Wiscombe 1979 algorithm)."""
    x = size_parameter(r, wl, n_h)
    m = np.broadcast_to((n_p / n_h)[:, None], x.shape)
    # miepython's convention is n − i k; it needs arrays of equal length.
    qext, qsca, _, g = _miepython().efficiencies_mx(np.conj(m).ravel(), x.ravel())
    geometric = np.pi * r[None, :] ** 2
    return SphereCrossSections(
        extinction_m2=qext.reshape(x.shape) * geometric,
        scattering_m2=qsca.reshape(x.shape) * geometric,
        asymmetry=np.asarray(g, dtype=float).reshape(x.shape),
    )


def _log_derivative(z: np.ndarray, n_max: int) -> np.ndarray:
    """D_n(z) = ψ′_n(z)/ψ_n(z) for n = 0…n_max by downward recurrence (stable for any z).

    Bohren & Huffman 1983, Eq. 4.89: D_{n−1} = n/z − 1/(D_n + n/z), started from 0
    far enough above max(n_max, ∣z∣) that the start error has decayed below double
    precision: past n ≈ ∣z∣ it shrinks like exp(−c (n − ∣z∣)^{3/2} / ∣z∣^{1/2}), so a
    margin of 12 ∣z∣^{1/3} (+16) suffices.
    """
    z_max = float(np.abs(z).max())
    start = int(max(n_max, z_max) + 12.0 * z_max ** (1.0 / 3.0)) + 16
    d = np.zeros((n_max + 1,) + z.shape, dtype=complex)
    current = np.zeros(z.shape, dtype=complex)
    for n in range(start, 0, -1):
        current = n / z - 1.0 / (current + n / z)
        if n - 1 <= n_max:
            d[n - 1] = current
    return d


def mie_coefficients(m: np.ndarray, x: np.ndarray) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """Yield ``(n, a_n, b_n)`` for n = 1, 2, … for spheres of relative index m, size x.

    Both m and x may be complex (an absorbing host makes x = 2πr n_host/λ₀ complex);
    Bohren & Huffman 1983 Eq. 4.88 in log-derivative form, e^{−iωt} convention:
    a_n = [(D_n(mx)/m + n/x) ψ_n(x) − ψ_{n−1}(x)] / [(D_n(mx)/m + n/x) ξ_n(x) − ξ_{n−1}(x)],
    b_n likewise with m D_n(mx). ψ_n comes from the downward D_n(x) (ψ_n = ψ_{n−1}/(D_n + n/x)),
    ξ_n = x h_n^(1)(x) from its (stable) upward recurrence. Each sphere is summed to
    Wiscombe's n ≤ ∣x∣ + 4.05∣x∣^{1/3} + 2; its coefficients beyond that are 0.
    """
    m = np.asarray(m, dtype=complex) * np.ones_like(x, dtype=complex)
    x = np.asarray(x, dtype=complex)
    terms = np.floor(np.abs(x) + 4.05 * np.abs(x) ** (1.0 / 3.0) + 2.0).astype(int)
    n_max = int(terms.max())
    d_mx = _log_derivative(m * x, n_max)
    d_x = _log_derivative(x, n_max)
    psi_prev = np.sin(x)  # ψ_0
    xi_prev2 = np.cos(x) + 1j * np.sin(x)  # ξ_{−1}
    xi_prev = np.sin(x) - 1j * np.cos(x)  # ξ_0
    with np.errstate(all="ignore"):  # orders past a sphere's own truncation may overflow; masked
        for n in range(1, n_max + 1):
            psi = psi_prev / (d_x[n] + n / x)
            xi = (2 * n - 1) / x * xi_prev - xi_prev2
            ta = d_mx[n] / m + n / x
            tb = d_mx[n] * m + n / x
            keep = n <= terms
            a = np.where(keep, (ta * psi - psi_prev) / (ta * xi - xi_prev), 0.0)
            b = np.where(keep, (tb * psi - psi_prev) / (tb * xi - xi_prev), 0.0)
            yield n, a, b
            psi_prev, xi_prev2, xi_prev = psi, xi_prev, xi


def _absorbing_host(n_p: np.ndarray, n_h: np.ndarray, r: np.ndarray, wl: np.ndarray) -> SphereCrossSections:
    """Frisvad et al. 2007 Eqs. 13–17: cross sections and g with a complex host index."""
    x = size_parameter(r, wl, n_h)
    ext_sum = np.zeros(x.shape, dtype=complex)
    sca_sum = np.zeros(x.shape)
    asym_sum = np.zeros(x.shape)
    a_prev = b_prev = None
    for n, a, b in mie_coefficients((n_p / n_h)[:, None], x):
        ext_sum += (2 * n + 1) * (a + b)
        sca_sum += (2 * n + 1) * (np.abs(a) ** 2 + np.abs(b) ** 2)
        asym_sum += (2 * n + 1) / (n * (n + 1)) * (a * np.conj(b)).real
        if a_prev is not None:  # the n(n+2)/(n+1) Re(a_n a*_{n+1} + b_n b*_{n+1}) term, for n − 1
            asym_sum += (n - 1) * (n + 1) / n * (a_prev * np.conj(a) + b_prev * np.conj(b)).real
        a_prev, b_prev = a, b

    lam0 = wl[:, None] * 1e-9
    n_h2 = n_h[:, None]
    alpha = 4.0 * np.pi * r[None, :] * n_h2.imag / lam0
    extinction = lam0**2 / (2 * np.pi) * (ext_sum / n_h2**2).real
    scattering = lam0**2 / (2 * np.pi) * _attenuation_factor(alpha) * sca_sum / np.abs(n_h2) ** 2
    asymmetry = np.divide(2.0 * asym_sum, sca_sum, out=np.zeros_like(sca_sum), where=sca_sum > 0)
    return SphereCrossSections(extinction, scattering, asymmetry)


def _attenuation_factor(alpha: np.ndarray) -> np.ndarray:
    """e^{−α} α² / (2(1 + (α − 1)e^α)) of Frisvad et al. 2007 (Eq. 16), → 1 as α → 0.

    1 + (α − 1)e^α = Σ_{k≥2} (k − 1) α^k / k!, summed as a series where the closed
    form would cancel catastrophically.
    """
    alpha = np.asarray(alpha, dtype=float)
    series = 0.5 + alpha / 3 + alpha**2 / 8 + alpha**3 / 30 + alpha**4 / 144
    with np.errstate(all="ignore"):
        closed = (1.0 + (alpha - 1.0) * np.exp(alpha)) / alpha**2
    f_over_a2 = np.where(alpha < 1e-2, series, closed)
    return np.exp(-alpha) / (2.0 * f_over_a2)
