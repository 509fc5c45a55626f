"""Total diffuse reflectance R_d = π ∫ S_d dA of each model (plane, given incidence)."""

from __future__ import annotations

import numpy as np
from scipy import integrate

from scatterlab.bssrdf.dipoles import better_dipole_parameters, standard_dipole_parameters
from scatterlab.bssrdf.models import MODELS, check_model, model_parameters
from scatterlab.bssrdf.medium import Medium
from scatterlab.errors import ScatterLabError


def analytic_diffuse_reflectance(model: str, m: Medium) -> np.ndarray:
    """Closed forms for the point-source dipoles, from ∫₀^∞ 2πρ z(1+σd)e^{−σd}/d³ dρ = 2π e^{−σz}
    and ∫₀^∞ 2πρ e^{−σd}/d dρ = 2π e^{−σz}/σ (d² = ρ² + z²).

    standard: R_d = (α′/2)(e^{−σtr z_r} + e^{−σtr z_v}) (Jensen et al. 2001, Eq. 5 integrated);
    better:   R_d = α′/(8C_φ(1/η)) [C_φ(η)/(Dσtr)(e^{−σtr z_r} − e^{−σtr z_v}) + C_E(η)(e^{−σtr z_r} + e^{−σtr z_v})].
    """
    if model == "standard":
        p = standard_dipole_parameters(m)
        return p.alpha_p / 2.0 * (np.exp(-p.sigma_tr * p.z_r) + np.exp(-p.sigma_tr * p.z_v))
    if model == "better":
        p = better_dipole_parameters(m)
        er, ev = np.exp(-p.sigma_tr * p.z_r), np.exp(-p.sigma_tr * p.z_v)
        return p.alpha_p * p.norm / 2.0 * (p.c_phi / (p.D * p.sigma_tr) * (er - ev) + p.c_e * (er + ev))
    raise ScatterLabError(f"no closed form for the {model!r} model; use total_diffuse_reflectance")


#: Normal incidence: the trapezoidal rule in log r over this range (in transport mean free paths 1/σt′)
#: with this many nodes per decade; agrees with adaptive quadrature within 10⁻⁶ (tested).
LOG_RADIUS_RANGE, NODES_PER_DECADE = (1e-8, 1e7), 48


def total_diffuse_reflectance(model: str, m: Medium, *, incidence_deg: float = 0.0) -> np.ndarray:
    """π ∫ S_d(xᵢ, ωᵢ; xₒ) dAₒ over the plane by numerical quadrature (per channel).

    The light arrives at ``incidence_deg`` from the normal in the x–z plane. Integrates in
    polar coordinates around xᵢ with the radius in units of the transport mean free path.
    At normal incidence every model's profile is radially symmetric, so R_d = 2π² ∫ S_d(r) r² d(ln r)
    on one ray, all channels at once (what the albedo inversion tables need, fast); otherwise
    adaptive quadrature over rings.

    Parameters
    ----------
    model : str
        A model's name (:data:`~scatterlab.bssrdf.models.MODELS`).
    m : Medium
        The medium.
    incidence_deg : float
        The light's angle from the normal.

    Returns
    -------
    ndarray
        R_d per channel.
    """
    check_model(model)
    if incidence_deg == 0.0:
        return _normal_incidence_reflectance(model, m)
    channels = m.each_channel()
    theta = np.radians(incidence_deg)
    wi = np.array([-np.sin(theta), 0.0, np.cos(theta)])
    n = np.array([0.0, 0.0, 1.0])
    out = []
    for medium in channels:
        scale = 1.0 / float(medium.reduced_sigma_t)
        params = model_parameters(model, medium, incidence_deg)

        def ring(u: float) -> float:
            r = scale * u / (1.0 - u)  # map [0, 1) to [0, ∞)
            phi = np.linspace(0.0, 2 * np.pi, 129)[:-1]
            xo = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros_like(phi)], axis=1)
            s = MODELS[model](medium, np.zeros(3), n, wi, xo, np.broadcast_to(n, xo.shape), params=params)
            return float(np.mean(s)) * 2 * np.pi * r * scale / (1.0 - u) ** 2

        value, _ = integrate.quad(ring, 0.0, 1.0, limit=400, epsrel=1e-7, points=[1e-6, 1e-4, 1e-2])
        out.append(np.pi * value)
    return np.array(out) if m.channels else out[0]


def _normal_incidence_reflectance(model: str, m: Medium) -> np.ndarray:
    """π ∫ 2π r S_d(r) dr with r = e^s: the trapezoidal rule in s, spectrally accurate for an integrand that
    vanishes at both ends (r² S_d → 0 at 0, e^{−σtr r} beyond)."""
    low, high = np.log10(LOG_RADIUS_RANGE[0]), np.log10(LOG_RADIUS_RANGE[1])
    u = np.logspace(low, high, int((high - low) * NODES_PER_DECADE) + 1)
    n = np.array([0.0, 0.0, 1.0])
    out = []
    for medium in m.each_channel():
        r = u / float(medium.reduced_sigma_t)
        xo = np.stack([r, np.zeros_like(r), np.zeros_like(r)], axis=1)
        s_d = MODELS[model](medium, np.zeros(3), n, n, xo, np.broadcast_to(n, xo.shape),
                            params=model_parameters(model, medium, 0.0))
        out.append(2.0 * np.pi**2 * np.trapezoid(s_d * r**2, np.log(u)))
    return np.array(out) if m.channels else out[0]
