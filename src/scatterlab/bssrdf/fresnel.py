"""Dielectric Fresnel reflectance and its angular moments (d'Eon & Irving 2011).

``eta`` in the moment functions is the relative index *inside / outside* of the
scattering medium: C₁(η), C₂(η) are moments of the reflectance met by light inside
the medium; C₁(1/η) that of light arriving from outside.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import integrate

from scatterlab._validate import finite_in_range


def fresnel_reflectance(cos_incident: np.ndarray, eta: float) -> np.ndarray:
    """Unpolarised reflectance of a smooth interface; ``eta`` = n_transmitted / n_incident.

    Exact Fresnel equations (average of s and p); 1 under total internal reflection.

    Parameters
    ----------
    cos_incident : array_like
        Cosine of the angle of incidence.
    eta : float
        n_transmitted / n_incident.

    Returns
    -------
    ndarray
        The reflectance in [0, 1].

    References
    ----------
    M. Born and E. Wolf, *Principles of Optics*, §1.5 (the Fresnel equations).
    """
    c = np.clip(np.abs(np.asarray(cos_incident, dtype=float)), 0.0, 1.0)
    sin2_t = (1.0 - c * c) / (eta * eta)
    tir = sin2_t >= 1.0
    ct = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = (c - eta * ct) / (c + eta * ct)
        rp = (eta * c - ct) / (eta * c + ct)
    return np.where(tir, 1.0, 0.5 * (rs * rs + rp * rp))


def fresnel_transmittance(cos_incident: np.ndarray, eta: float) -> np.ndarray:
    """1 − reflectance; ``eta`` = n_transmitted / n_incident.

    Parameters
    ----------
    cos_incident : array_like
        Cosine of the angle of incidence.
    eta : float
        n_transmitted / n_incident.

    Returns
    -------
    ndarray
        The transmittance in [0, 1].
    """
    return 1.0 - fresnel_reflectance(cos_incident, eta)


def _fit_2c1(eta: float) -> float:
    if eta < 1.0:
        return 0.919317 - 3.4793 * eta + 6.75335 * eta**2 - 7.80989 * eta**3 + 4.98554 * eta**4 - 1.36881 * eta**5
    return -9.23372 + 22.2272 * eta - 20.9292 * eta**2 + 10.2291 * eta**3 - 2.54396 * eta**4 + 0.254913 * eta**5


def _fit_3c2(eta: float) -> float:
    if eta < 1.0:
        return 0.828421 - 2.62051 * eta + 3.36231 * eta**2 - 1.95284 * eta**3 + 0.236494 * eta**4 + 0.145787 * eta**5
    return (-1641.1 + 135.926 / eta**3 - 656.175 / eta**2 + 1376.53 / eta + 1213.67 * eta - 568.556 * eta**2
            + 164.798 * eta**3 - 27.0181 * eta**4 + 1.91826 * eta**5)


@lru_cache(maxsize=256)
def _moment_integral(eta: float, order: int) -> float:
    # light inside (index η) meets outside (1): transmitted/incident = 1/η
    critical = np.sqrt(max(0.0, 1.0 - 1.0 / eta**2)) if eta > 1 else 0.0
    f = lambda mu: float(fresnel_reflectance(mu, 1.0 / eta)) * mu**order  # noqa: E731
    points = [critical] if 0 < critical < 1 else None
    return integrate.quad(f, 0.0, 1.0, points=points, epsabs=1e-12, epsrel=1e-10, limit=200)[0]


def fresnel_moment(eta: float, order: int, *, method: str = "fit") -> float:
    """Cₙ(η) = ∫₀¹ F_r(μ) μⁿ dμ for n = 1, 2 (d'Eon & Irving 2011, Eq. 29).

    ``method="fit"`` uses their polynomial fits (DATA.md), ``"integral"`` integrates
    the exact Fresnel reflectance numerically.

    Parameters
    ----------
    eta : float
        Relative index.
    order : {1, 2}
        The moment n.
    method : {"fit", "integral"}
        Polynomial fit or numerical integration.

    Returns
    -------
    float
        Cₙ(η).

    References
    ----------
    E. d'Eon and G. Irving, ACM TOG 30(4), 2011, Eq. 29 and its fits.
    """
    eta = finite_in_range("relative index of refraction", eta, 0.2, 5.0)
    if order not in (1, 2):
        raise ValueError("only the first two Fresnel moments are defined here")
    if method == "integral":
        return _moment_integral(eta, order)
    return _fit_2c1(eta) / 2.0 if order == 1 else _fit_3c2(eta) / 3.0


def c_phi(eta: float, method: str = "fit") -> float:
    """C_φ(η) = ¼(1 − 2C₁(η)).

    Parameters
    ----------
    eta : float
        Relative index.
    method : {"fit", "integral"}
        How C₁ is computed (:func:`fresnel_moment`).

    Returns
    -------
    float
        C_φ(η).

    References
    ----------
    E. d'Eon, "A better dipole", 2012.
    """
    return 0.25 * (1.0 - 2.0 * fresnel_moment(eta, 1, method=method))


def c_e(eta: float, method: str = "fit") -> float:
    """C_E(η) = ½(1 − 3C₂(η)).

    Parameters
    ----------
    eta : float
        Relative index.
    method : {"fit", "integral"}
        How C₂ is computed (:func:`fresnel_moment`).

    Returns
    -------
    float
        C_E(η).

    References
    ----------
    E. d'Eon, "A better dipole", 2012.
    """
    return 0.5 * (1.0 - 3.0 * fresnel_moment(eta, 2, method=method))


def boundary_a(eta: float, method: str = "fit") -> float:
    """A(η) = (1 − C_E)/(2C_φ) = (1 + 3C₂)/(1 − 2C₁): the boundary mismatch term.

    Parameters
    ----------
    eta : float
        Relative index n_medium / n_outside.
    method : {"fit", "integral"}
        How the Fresnel moments are computed (:func:`fresnel_moment`).

    Returns
    -------
    float
        A(η).

    References
    ----------
    E. d'Eon and G. Irving, "A quantized-diffusion model for rendering translucent materials",
    ACM TOG 30(4), 2011, Eqs. 29–30.
    """
    return (1.0 - c_e(eta, method)) / (2.0 * c_phi(eta, method))


def diffuse_fresnel_reflectance_jensen(eta: float) -> float:
    """F_dr = −1.440/η² + 0.710/η + 0.668 + 0.0636η (Jensen et al. 2001, Eq. 6; η > 1).

    Parameters
    ----------
    eta : float
        Relative index (> 1).

    Returns
    -------
    float
        F_dr.

    References
    ----------
    H. W. Jensen et al., "A practical model for subsurface light transport", SIGGRAPH 2001, Eq. 6.
    """
    eta = finite_in_range("relative index of refraction", eta, 1.0, 5.0)
    return -1.440 / eta**2 + 0.710 / eta + 0.668 + 0.0636 * eta


def boundary_a_jensen(eta: float) -> float:
    """A = (1 + F_dr)/(1 − F_dr) of the standard dipole.

    Parameters
    ----------
    eta : float
        Relative index n_medium / n_outside.

    Returns
    -------
    float
        A.

    References
    ----------
    H. W. Jensen et al., SIGGRAPH 2001, Eq. 6 and the text after it.
    """
    f_dr = diffuse_fresnel_reflectance_jensen(eta)
    return (1.0 + f_dr) / (1.0 - f_dr)
