"""The forward scattering dipole (Frederickx & Dutré 2017): a fully directional BSSRDF S_d(xᵢ, ωᵢ; xₒ, ωₒ).

Light is carried by the propagator of Tessendorf's functional integral in the small-angle approximation —
the density, per unit path length s, of light that entered at the origin along u₀ and is found at R
travelling along u_L (Frederickx & Dutré 2017, §4, with Winkler's correction that makes both of its limits
exact):

    G(R, u₀, u_L, s) = N(s) exp(−C − D u₀·u_L + E R·(u₀ + u_L) − F R²),

whose coefficients depend on q = σ̄ s with σ̄ = √(3/2) σs′. Completing the square gives the same function
as a normalised Gaussian in R times a von Mises–Fisher distribution in u_L, and C drops out:

    G = (F/π)^{3/2} exp(−F ‖R − a (u₀ + u_L)‖²) · Z e^{−Z(1 − u₀·u_L)/2} / (4π (1 − e^{−Z})) · e^{−σa s},
    a = tanh(q/2)/σ̄,   F = (√(3/2)/4) σ̄² / (q/2 − tanh(q/2)),   Z = √6 / sinh q,

so ∫∫ G dR du_L = e^{−σa s} exactly; for q → ∞ the R-marginal is diffusion's Gaussian with D = 1/(3σs′)
and for q → 0 the mean squared deflection is 2σs′s (the small-angle limit). The BSSRDF is the propagator
integrated over path length, a real source at xᵢ along the refracted ωᵢ minus a mirrored one:

    S_d = η⁻² ∫₀^∞ [G(R, u₀, u_L, s) − G(R − z_v n*, u₀ − 2(u₀·n*) n*, u_L, s)] ds,

R = xₒ − xᵢ, u₀ = ωᵢ refracted into the medium, u_L the refracted ωₒ reversed (the light's direction inside,
towards the exit), n* the modified tangent-plane normal of the directional dipole (Frisvad et al. 2014) and
z_v = 4AD the classical dipole's image distance (A from Jensen's F_dr, D = 1/(3σt′), the reference
implementation's default). η⁻² is the radiance theorem at the exit (S = F_t(ωₒ) S_d F_t(ωᵢ)); the s
integral is Gauss–Legendre in ln q over the range that carries light to distance ‖R‖.

Without ωₒ (radiosity maps, profiles, total reflectance) the model returns the exit-averaged S̄_d, which
carries the exitance exactly: S̄_d ∫F_t cos dωₒ = ∫ T(u_L) (u_L·nₒ) ∫G ds du_L over the inner hemisphere
(étendue cancels η⁻²), the azimuth of u_L integrated in closed form (a modified Bessel function I₀) and its
polar cosine by Gauss–Legendre above the critical angle.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from scatterlab.bssrdf.dipoles import modified_tangent_normal, refract_into
from scatterlab.bssrdf.fresnel import boundary_a_jensen, c_phi, fresnel_transmittance
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.ops import NUMPY

#: Gauss–Legendre nodes over ln q (the path length) and over the exit cosine (the exit-averaged form):
#: within 0.12 % of converged quadrature for the measured materials (0.05–20 mean free paths, 0–85°);
#: render kernels use fewer (within 1.1 %, below a render's noise; 3× cheaper).
PATH_NODES = 48
EXIT_COSINE_NODES = 12
KERNEL_PATH_NODES = 32
KERNEL_EXIT_COSINE_NODES = 6
#: The path-length range per evaluation: from a quarter of the distance (light cannot arrive sooner; the
#: Gaussian's tail there is negligible) to where diffusion has long passed xₒ or absorption ended it.
Q_MIN = 1e-3
DIFFUSION_SPAN = 1e3
ABSORPTION_LENGTHS = 40.0
SQRT_3_2 = float(np.sqrt(1.5))
SQRT_6 = float(np.sqrt(6.0))


def forward_dipole_parameters(m: Medium, path_nodes: int = PATH_NODES,
                              exit_cosine_nodes: int = EXIT_COSINE_NODES) -> SimpleNamespace:
    """Per-medium constants: σ̄ = √(3/2)σs′, σa/σ̄, z_v σ̄ and the quadrature nodes (arithmetic on the medium
    only, so that a kernel prepares them per lane for textured and spectral media)."""
    sigma_bar = SQRT_3_2 * m.reduced_sigma_s + 1e-30  # a band that does not scatter is masked (``scatters``)
    x, w = np.polynomial.legendre.leggauss(path_nodes)
    eta = float(m.eta)
    mu_c = float(np.sqrt(max(1.0 - 1.0 / (eta * eta), 0.0)))
    y, v = np.polynomial.legendre.leggauss(exit_cosine_nodes)
    mu = mu_c + (1.0 - mu_c) * (y + 1.0) / 2.0
    # 2π T(μ) μ dμ of the light leaving from inside, for the exit-averaged form (fixed nodes: plain floats)
    exit_weights = 2.0 * np.pi * fresnel_transmittance(mu, 1.0 / eta) * mu * v * (1.0 - mu_c) / 2.0
    return SimpleNamespace(
        channels=m.channels, eta=eta, sigma_bar=sigma_bar, absorption=m.sigma_a / sigma_bar,
        image_distance=4.0 * boundary_a_jensen(eta) / (3.0 * m.reduced_sigma_t) * sigma_bar,
        scatters=m.reduced_sigma_s > 0,
        path_count=int(path_nodes), path_nodes=(x + 1.0) / 2.0, path_weights=w / 2.0,
        kernel_tables=("path_nodes", "path_weights"),
        exit_cosines=[float(c) for c in mu], exit_weights=[float(c) for c in exit_weights],
        # 1/∫F_t cos dωₒ = 1/(4π C_φ(1/η)), the same exit factor the profiles use (exact moment)
        exit_norm=1.0 / (4.0 * np.pi * c_phi(1.0 / eta, method="integral")),
    )


def forward_dipole_kernel_parameters(m: Medium) -> SimpleNamespace:
    """:func:`forward_dipole_parameters` with the render kernels' shorter quadratures."""
    return forward_dipole_parameters(m, KERNEL_PATH_NODES, KERNEL_EXIT_COSINE_NODES)


def propagator_coefficients(ops: SimpleNamespace, q):
    """(ã, F̃, Z, Z/(1 − e^{−Z})) at q = σ̄s: a = ã/σ̄ and F = F̃σ̄² of the module docstring, written without
    cancellation (series for small q/2 − tanh(q/2) and Z)."""
    h = q * 0.5
    e = ops.exp(-q)
    tanh_h = (1.0 - e) / (1.0 + e)
    h2 = h * h
    series = h * h2 * (1.0 / 3.0 - h2 * (2.0 / 15.0 - h2 * (17.0 / 315.0 - h2 * (62.0 / 2835.0))))
    f = (SQRT_3_2 / 4.0) / ops.select(h < 0.25, series, h - tanh_h)
    far = ops.exp(-ops.minimum(q, 80.0))  # beyond, Z underflows to 0 all the same
    sinh_q = ops.select(q < 0.1, q * (1.0 + q * q * (1.0 / 6.0 + q * q / 120.0)), (1.0 / far - far) * 0.5)
    z = SQRT_6 / sinh_q
    ratio = ops.select(z < 1e-3, 1.0 + z * (0.5 + z / 12.0), z / (1.0 - ops.exp(-ops.maximum(z, 1e-3))))
    return tanh_h, f, z, ratio


def _path_range(ops, p, rho):
    """ln q from a quarter of the (dimensionless) distance ρ to diffusion's reach or absorption's end."""
    low = ops.log(ops.maximum(rho * 0.25, Q_MIN))
    reach = DIFFUSION_SPAN * ops.maximum(rho * rho, 1.0)
    high = ops.log(ops.minimum(reach, ABSORPTION_LENGTHS / ops.maximum(p.absorption, 1e-30)))
    return low, ops.maximum(high, low + 1.0)


class _Source:
    """A source's geometry in xₒ's frame (s, t, nₒ), shared by every path length: σ̄(xₒ − source) per channel
    and its direction u₀ (point scalars)."""

    def __init__(self, rho: list, u0: list) -> None:
        self.rho, self.u0 = rho, u0


def _prefactor(ops, p, coefficients, q):
    """(F̃/π)^{3/2} Z/(4π(1 − e^{−Z})) e^{−σa s}: G̃ = G/σ̄³ without the source's Gaussian and lobe."""
    _, f, _, ratio = coefficients
    return (f * (1.0 / np.pi)) ** 1.5 * ratio * (1.0 / (4.0 * np.pi)) * ops.exp(-p.absorption * q)


def scaled_propagator(ops, p, source: _Source, u_exit, q, ch):
    """G̃ = G/σ̄³ at q = σ̄s for one source and a fixed exit direction (the module docstring's G)."""
    coefficients = propagator_coefficients(ops, q)
    return _prefactor(ops, p, coefficients, q) * _propagated(ops, coefficients, source, u_exit, ch)


def _propagated(ops, coefficients, source: _Source, u_exit, ch):
    """G̃ / prefactor for a fixed exit direction (components in xₒ's frame): the Gaussian and the lobe."""
    a, f, z, _ = coefficients
    distance2 = 0.0
    for rho, u0, ul in zip(source.rho, source.u0, u_exit):
        d = rho - a * ch(u0 + ul)
        distance2 = distance2 + d * d
    cosine = ch(source.u0[0] * u_exit[0] + source.u0[1] * u_exit[1] + source.u0[2] * u_exit[2])
    return ops.exp(ops.minimum(-f * distance2 - 0.5 * z * (1.0 - cosine), 0.0))


def _exitance(ops, p, coefficients, source: _Source, ch):
    """∫ T(u_L)(u_L·nₒ) G̃ du_L / prefactor over the inner hemisphere: azimuth by I₀, the cosine by
    Gauss–Legendre."""
    a, f, z, _ = coefficients
    ps = [rho - a * ch(u0) for rho, u0 in zip(source.rho, source.u0)]  # σ̄R − ãu₀ in (s, t, n)
    kappa_s = 2.0 * f * a * ps[0] + 0.5 * z * ch(source.u0[0])
    kappa_t = 2.0 * f * a * ps[1] + 0.5 * z * ch(source.u0[1])
    kappa_perp = ops.sqrt(kappa_s * kappa_s + kappa_t * kappa_t)
    tangential2 = ps[0] * ps[0] + ps[1] * ps[1]
    total = 0.0
    for mu, weight in zip(p.exit_cosines, p.exit_weights):
        sin = float(np.sqrt(1.0 - mu * mu))
        normal = ps[2] - a * mu
        x = kappa_perp * sin
        exponent = (-f * (normal * normal + tangential2 + a * a * (sin * sin))
                    + 0.5 * z * (ch(source.u0[2]) * mu - 1.0) + x)
        total = total + weight * ops.exp(ops.minimum(exponent, 0.0)) * scaled_bessel_i0(ops, x)
    return total


def scaled_bessel_i0(ops, x):
    """e^{−x} I₀(x) for x ≥ 0 (Abramowitz & Stegun 9.8.1–9.8.2, error < 2·10⁻⁷)."""
    t = x * (1.0 / 3.75)
    t2 = t * t
    small = 1.0 + t2 * (3.5156229 + t2 * (3.0899424 + t2 * (1.2067492 + t2 * (0.2659732 + t2 * (0.0360768
                                                                                    + t2 * 0.0045813)))))
    inv = 1.0 / ops.maximum(t, 1.0)
    large = (0.39894228 + inv * (0.01328592 + inv * (0.00225319 + inv * (-0.00157565 + inv * (0.00916281 + inv * (
        -0.02057706 + inv * (0.02635537 + inv * (-0.01647633 + inv * 0.00392377)))))))) / ops.sqrt(ops.maximum(x, 3.75))
    return ops.select(x < 3.75, small * ops.exp(-x), large)


def forward_dipole(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """The forward scattering dipole's S_d (module docstring), in m⁻² sr⁻¹, per channel.

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel.
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ, (..., 3); None gives the exit-averaged S̄_d.
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        :func:`forward_dipole_parameters` of the medium, prepared once.

    Returns
    -------
    ndarray
        The diffuse part S_d in m⁻², (..., channels).

    References
    ----------
    R. Frederickx and P. Dutré, "A forward scattering dipole model from a functional integral
    approximation", ACM TOG 36(4), 2017 (SIGGRAPH); J. R. Frisvad et al., ACM TOG 34(1), 2014 (n*).
    """
    p = params or forward_dipole_parameters(m)
    ch = lambda v: ops.channel(v, p.channels)  # noqa: E731 - lift point scalars to channels
    x = xo - xi
    u0 = refract_into(ops, wi, ni, p.eta)
    n_star = modified_tangent_normal(ops, ni, x)
    s_axis, t_axis = ops.tangents(no)
    frame = (s_axis, t_axis, no)
    rho = [p.sigma_bar * ch(ops.dot(x, axis)) for axis in frame]
    real = _Source(rho, [ops.dot(u0, axis) for axis in frame])
    # the image: z_v above xᵢ along n*, its direction mirrored in the modified tangent plane
    u0_image = u0 - ops.scale(n_star, 2.0 * ops.dot(u0, n_star))
    virtual = _Source([r - p.image_distance * ch(ops.dot(n_star, axis)) for r, axis in zip(rho, frame)],
                      [ops.dot(u0_image, axis) for axis in frame])
    if wo is None:
        transport, scale = (lambda c, src: _exitance(ops, p, c, src, ch)), p.exit_norm
    else:
        u_exit = [-ops.dot(refract_into(ops, wo, no, p.eta), axis) for axis in frame]
        transport, scale = (lambda c, src: _propagated(ops, c, src, u_exit, ch)), 1.0 / (p.eta * p.eta)
    low, high = _path_range(ops, p, p.sigma_bar * ch(ops.sqrt(ops.dot(x, x))))
    span = high - low

    def step(k, total):
        q = ops.exp(low + span * ops.gather(p.path_nodes, k))
        coefficients = propagator_coefficients(ops, q)  # once per path length, for both sources
        difference = transport(coefficients, real) - transport(coefficients, virtual)
        weight = _prefactor(ops, p, coefficients, q) * q * span * ops.gather(p.path_weights, k)
        return total + difference * weight

    total = ops.fold(p.path_count, step, low * 0.0)
    return ops.select(p.scatters, ops.maximum(total * (p.sigma_bar * p.sigma_bar * scale), 0.0), 0.0)
