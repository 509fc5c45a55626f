"""Diffusion BSSRDFs: standard, better and directional dipoles, and photon beam diffusion.

Every model returns the diffusive part S_d(xᵢ, ωᵢ; xₒ) in m⁻² sr⁻¹ **without** the
Fresnel transmittance factors, clamped at 0; shape ``(...)`` for a scalar medium and
``(..., C)`` for C channels. Points, normals and directions are arrays ``(..., 3)``;
``wi`` points from the surface towards the light. The full BSSRDF is
S = F_t(ωₒ) S_d F_t(ωᵢ) (:func:`bssrdf`).

Each formula is written once against an array namespace (``ops``, see
:mod:`scatterlab.bssrdf.ops`) so render kernels evaluate the same code with Dr.Jit.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from scatterlab.bssrdf.fresnel import boundary_a, boundary_a_jensen, c_e, c_phi
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.ops import NUMPY

DE_FACTOR = 2.131  # extrapolation distance d_e = 2.131 D / √α′ (Frisvad et al. 2014, after Davison)


def _dipole_terms(ops, sigma_tr, depth, rho2):
    """z (1 + σtr d) e^{−σtr d} / d³ (flux) and e^{−σtr d} / d (fluence) of a point source at ``depth``."""
    d = ops.sqrt(rho2 + depth * depth)
    e = ops.exp(-sigma_tr * d)
    return depth * (1.0 + sigma_tr * d) * e / (d * d * d), e / d


def standard_dipole(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """Jensen et al. 2001 (Eq. 4–6): S_d = R_d(r)/π with z_r = 1/σt′, z_v = z_r(1 + 4A/3).

    A = (1 + F_dr)/(1 − F_dr) with Jensen's F_dr polynomial; depends on r = ∣xₒ − xᵢ∣ only.

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel.
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ: not used (the exit is F_t(ωₒ) times S_d).
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        The model's per-medium constants, precomputed once for many evaluations.

    Returns
    -------
    ndarray
        The diffuse part S_d in m⁻², (..., channels).

    References
    ----------
    H. W. Jensen, S. R. Marschner, M. Levoy and P. Hanrahan, "A practical model for subsurface
    light transport", SIGGRAPH 2001, Eqs. 4–6.
    """
    p = params or standard_dipole_parameters(m)
    x = xo - xi
    rho2 = ops.channel(ops.dot(x, x), p.channels)
    real, _ = _dipole_terms(ops, p.sigma_tr, p.z_r, rho2)
    virtual, _ = _dipole_terms(ops, p.sigma_tr, p.z_v, rho2)
    return ops.maximum(p.alpha_p / (4.0 * np.pi * np.pi) * (real + virtual), 0.0)


def standard_dipole_parameters(m: Medium) -> SimpleNamespace:
    z_r = 1.0 / m.reduced_sigma_t
    return SimpleNamespace(channels=m.channels, alpha_p=m.reduced_albedo, sigma_tr=m.sigma_tr, z_r=z_r,
                           z_v=z_r * (1.0 + 4.0 * boundary_a_jensen(m.eta) / 3.0))


def better_dipole_parameters(m: Medium) -> SimpleNamespace:
    """d'Eon 2012: Grosjean's D = (2σa + σs′)/(3σt′²), z_v = z_r + 4AD, moment-based A."""
    sigma_tr_p = m.reduced_sigma_t
    D = (2.0 * m.sigma_a + m.reduced_sigma_s) / (3.0 * sigma_tr_p * sigma_tr_p)
    z_r = 1.0 / sigma_tr_p
    return SimpleNamespace(channels=m.channels, alpha_p=m.reduced_albedo, D=D, sigma_tr=m.sqrt(m.sigma_a / D),
                           z_r=z_r, z_v=z_r + 4.0 * boundary_a(m.eta) * D, c_phi=c_phi(m.eta), c_e=c_e(m.eta),
                           norm=1.0 / (4.0 * c_phi(1.0 / m.eta)))


def better_dipole(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """d'Eon 2012 (thesis §2.2.6): point-source fluence and flux terms, Fresnel-moment boundary.

    S_d = α′/(4C_φ(1/η) 4π²) [C_φ(η)/D (e^{−σtr d_r}/d_r − e^{−σtr d_v}/d_v)
          + C_E(η)(z_r(1+σtr d_r)e^{−σtr d_r}/d_r³ + z_v(1+σtr d_v)e^{−σtr d_v}/d_v³)].

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel.
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ: not used (the exit is F_t(ωₒ) times S_d).
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        The model's per-medium constants, precomputed once for many evaluations.

    Returns
    -------
    ndarray
        The diffuse part S_d in m⁻², (..., channels).

    References
    ----------
    E. d'Eon, "A better dipole", Tech. report, 2012; the thesis §2.2.6.
    """
    p = params or better_dipole_parameters(m)
    x = xo - xi
    rho2 = ops.channel(ops.dot(x, x), p.channels)
    flux_r, fluence_r = _dipole_terms(ops, p.sigma_tr, p.z_r, rho2)
    flux_v, fluence_v = _dipole_terms(ops, p.sigma_tr, p.z_v, rho2)
    value = p.c_phi / p.D * (fluence_r - fluence_v) + p.c_e * (flux_r + flux_v)
    return ops.maximum(p.norm * p.alpha_p / (4.0 * np.pi * np.pi) * value, 0.0)


def directional_dipole_parameters(m: Medium) -> SimpleNamespace:
    D = m.diffusion_coefficient
    return SimpleNamespace(
        channels=m.channels, eta=m.eta, D=D, sigma_tr=m.sqrt(m.sigma_a / D),
        d_e=DE_FACTOR * D / m.sqrt(m.reduced_albedo), A=boundary_a(m.eta),
        c_phi=c_phi(m.eta), c_e=c_e(m.eta), norm=1.0 / (4.0 * c_phi(1.0 / m.eta) * 4.0 * np.pi * np.pi),
        real_cap=1.0 / (3.0 * m.sigma_t) ** 2,
    )


def refract_into(ops, wi, ni, eta):
    """ω₁₂: ``wi`` (towards the light) refracted into a medium of relative index η."""
    cos_i = ops.dot(wi, ni)
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    return ops.scale(ni, cos_i / eta) - wi * (1.0 / eta) - ops.scale(ni, ops.sqrt(1.0 - sin2_t))


def modified_tangent_normal(ops, ni, x):
    """n* = x̂ × (nᵢ × x)/‖nᵢ × x‖, the normal of the plane through xᵢ and xₒ that contains xₒ − xᵢ and is
    closest to nᵢ (Frisvad et al. 2014, §4); nᵢ itself when xₒ = xᵢ."""
    n_cross_x = ops.cross(ni, x)
    length = ops.sqrt(ops.dot(x, x) * ops.dot(n_cross_x, n_cross_x))
    safe = length > 1e-30
    return _select_vector(ops, safe, ops.scale(ops.cross(x, n_cross_x), 1.0 / ops.select(safe, length, 1.0)), ni)


def _s_prime(ops, p, x_dot_w, x_dot_n, w_dot_n, r):
    """S′_d of the ray source (Frisvad et al. 2014, Eq. 11; thesis paper III appendix A)."""
    sr = p.sigma_tr * r
    r2 = r * r
    fluence = p.c_phi * (r2 / p.D + 3.0 * (1.0 + sr) * x_dot_w)
    flux = p.c_e * (3.0 * p.D * (1.0 + sr) * w_dot_n
                    - ((1.0 + sr) + 3.0 * p.D * (3.0 * (1.0 + sr) + sr * sr) / r2 * x_dot_w) * x_dot_n)
    return p.norm * ops.exp(-sr) / (r2 * r) * (fluence - flux)


def directional_dipole(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """Frisvad, Hachisuka & Kjeldsen 2014 (thesis paper III, appendix A).

    Real ray source along ω₁₂ with modified distance d_r; virtual source at
    xᵥ = xᵢ + 2A d_e n*ᵢ travelling along ω₁₂ mirrored in the modified tangent plane (n*ᵢ).

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel.
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ: not used (the exit is F_t(ωₒ) times S_d).
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        The model's per-medium constants, precomputed once for many evaluations.

    Returns
    -------
    ndarray
        The diffuse part S_d in m⁻², (..., channels).

    References
    ----------
    J. R. Frisvad, T. Hachisuka and T. K. Kjeldsen, "Directional dipole model for subsurface
    scattering", ACM TOG 34(1), 2014 (the thesis, paper III, appendix A).
    """
    p = params or directional_dipole_parameters(m)
    ch = lambda v: ops.channel(v, p.channels)  # noqa: E731 - lift point scalars to channels
    w12 = refract_into(ops, wi, ni, p.eta)
    x = xo - xi
    r2 = ops.dot(x, x)
    x_dot_w = ops.dot(x, w12)
    n_star = modified_tangent_normal(ops, ni, x)

    # real source: modified distance
    mu0 = -ops.dot(no, w12)
    cos_beta = -ops.sqrt(ch(r2 - x_dot_w * x_dot_w) / (ch(r2) + p.d_e * p.d_e))
    dr2 = ops.select(ch(mu0) > 0.0, ch(r2) + p.D * ch(mu0) * (p.D * ch(mu0) - 2.0 * p.d_e * cos_beta), ch(r2) + p.real_cap)
    real = _s_prime(ops, p, ch(x_dot_w), ch(ops.dot(x, no)), ch(ops.dot(w12, no)), ops.sqrt(dr2))

    # virtual source: xv = xi + 2A de n*, ωv = ω12 − 2(ω12·n*)n*
    shift = 2.0 * p.A * p.d_e
    wv = w12 - ops.scale(n_star, 2.0 * ops.dot(w12, n_star))
    xv_dot_wv = ch(ops.dot(x, wv)) - shift * ch(ops.dot(n_star, wv))
    xv_dot_n = ch(ops.dot(x, no)) - shift * ch(ops.dot(n_star, no))
    dv2 = ch(r2) - 2.0 * shift * ch(ops.dot(x, n_star)) + shift * shift
    virtual = _s_prime(ops, p, xv_dot_wv, xv_dot_n, ch(ops.dot(wv, no)), ops.sqrt(dv2))
    return ops.maximum(real - virtual, 0.0)


PBD_NODES = 48


def photon_beam_diffusion_parameters(m: Medium) -> SimpleNamespace:
    """Habel, Christensen & Jarosz 2013: the better dipole's point response integrated along the beam."""
    better = better_dipole_parameters(m)
    nodes, weights = np.polynomial.laguerre.laggauss(PBD_NODES)
    return SimpleNamespace(**vars(better), eta=m.eta, z_b=2.0 * boundary_a(m.eta) * better.D,
                           sigma_t_p=m.reduced_sigma_t, nodes=nodes, weights=weights)


def photon_beam_diffusion(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """Photon beam diffusion (Habel et al. 2013), multiple scattering along the refracted beam.

    S_d = ∫₀^∞ σs′ e^{−σt′ t} [S_pt(xₒ; xᵢ + t ω₁₂) − S_pt(xₒ; mirror)] dt with the better dipole's
    point-source response S_pt = 1/(4C_φ(1/η) 4π²) e^{−σtr r}/r³ [C_φ r²/D + C_E (1 + σtr r) (xₒ − x)·nₒ]
    and the mirror image in the extrapolated boundary 2AD above the surface; Gauss–Laguerre
    quadrature in σt′ t. Oblique incidence shifts the beam, so the profile is directional.

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel.
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ: not used (the exit is F_t(ωₒ) times S_d).
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        The model's per-medium constants, precomputed once for many evaluations.

    Returns
    -------
    ndarray
        The diffuse part S_d in m⁻², (..., channels).

    References
    ----------
    R. Habel, P. H. Christensen and W. Jarosz, "Photon beam diffusion: a hybrid Monte Carlo method
    for subsurface scattering", Computer Graphics Forum 32(4), 2013.
    """
    p = params or photon_beam_diffusion_parameters(m)
    ch = lambda v: ops.channel(v, p.channels)  # noqa: E731
    w12 = refract_into(ops, wi, ni, p.eta)
    x = xo - xi
    along, down = ops.dot(x, w12), ops.dot(w12, ni)  # beam direction components
    x_dot_n, r2 = ops.dot(x, ni), ops.dot(x, x)
    total = 0.0
    for u, weight in zip(p.nodes, p.weights):
        t = float(u) / p.sigma_t_p  # depth along the beam (per channel)
        depth = -t * ch(down)  # > 0 below the surface
        # real source s = xi + t ω12; virtual v = s + 2(z_b + depth) n (mirror in the plane z_b above)
        d_r2 = ch(r2) - 2.0 * t * ch(along) + t * t
        offset = 2.0 * (p.z_b + depth)
        d_v2 = d_r2 - 2.0 * offset * (ch(x_dot_n) - t * ch(down)) + offset * offset
        xn_r = ch(x_dot_n) + depth
        xn_v = xn_r - offset
        term = 0.0
        for d2, xn, sign in ((d_r2, xn_r, 1.0), (d_v2, xn_v, -1.0)):
            d = ops.sqrt(d2)
            term = term + sign * ops.exp(-p.sigma_tr * d) / (d2 * d) * (p.c_phi * d2 / p.D + p.c_e * (1.0 + p.sigma_tr * d) * xn)
        total = total + float(weight) * term
    return ops.maximum(p.alpha_p * p.norm / (4.0 * np.pi * np.pi) * total, 0.0)


def _select_vector(ops, mask, a, b):
    if ops.name == "numpy":
        return np.where(np.asarray(mask)[..., None], a, b)
    return ops.select(mask, a, b)
