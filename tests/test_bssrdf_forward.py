"""The forward scattering dipole (Frederickx & Dutré 2017) against its paper's equations and physical limits.

``paper_propagator`` below is written independently of :mod:`scatterlab.bssrdf.forward`: the propagator in
the paper's own form N exp(−C − D u₀·u_L + E R·(u₀ + u_L) − F R²), its coefficients as the authors'
implementation evaluates them (closed forms for σ̄s ≥ 0.3, their series below), in logarithms; the model uses
a completed-square form with other closed forms and its own quadratures.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from scatterlab.bssrdf import forward
from scatterlab.bssrdf.dipoles import modified_tangent_normal, refract_into
from scatterlab.bssrdf.fresnel import boundary_a_jensen, fresnel_transmittance
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.models import MODELS, bssrdf
from scatterlab.bssrdf.ops import NUMPY

Z = np.array([0.0, 0.0, 1.0])
SKIN = Medium(sigma_s=100.0, sigma_a=1.0, g=0.7, eta=1.3)  # per metre: σs′ = 30, α′ = 0.968


def paper_coefficients(m: Medium, s: float) -> tuple[float, float, float, float, float]:
    """(ln N, C, D, E, F) of Frederickx & Dutré 2017's propagator with Winkler's correction at path length s."""
    r6, r15 = np.sqrt(6.0), np.sqrt(1.5)
    q = r15 * m.sigma_s * (1.0 - m.g) * s
    t = np.exp(-q)
    C = 2.0 * r6 / q
    if q < 0.3:
        D = r15 * (2 / q - q / 30 + 13 / 12600 * q**3)
        E = r15 * (6 / q + 0.1 * q - q**3 / 1400)
        F = 0.5 * r15 * (12 / q + 6 / 5 * q - q**3 / 700)
    else:
        D = r15 * (1 - t * t - 2 * q * t) / (q - 2 + 4 * t - (q + 2) * t * t)
        E = r15 * q * (1 - t) / (q - 2 + (q + 2) * t)
        F = 0.5 * r15 * q * q * (1 + t) / (q - 2 + (q + 2) * t)
    Zc = E * E / F - 2 * D if q < 30 else 2 * r6 * t / (1 - t * t)
    E, F = E / s, F / (s * s)
    log_z = np.log(Zc) - Zc - np.log1p(-np.exp(-Zc)) if Zc > 1e-12 else -Zc / 2  # ln Z/(e^Z − 1)
    return np.log(0.25 * np.pi**-2.5) + C - D - m.sigma_a * s + 1.5 * np.log(F) + log_z, C, D, E, F


def paper_propagator(m: Medium, R, u0, uL, s: float):
    """G(R, u₀, u_L, s) = N exp(−C − D u₀·u_L + E R·(u₀ + u_L) − F R²) at one or many R (…, 3)."""
    log_n, C, D, E, F = paper_coefficients(m, s)
    R = np.asarray(R, dtype=float)
    return np.exp(log_n - C - D * np.dot(u0, uL) + E * (R @ (u0 + uL)) - F * np.sum(R * R, axis=-1))


def paper_bssrdf(m: Medium, wi, xo, wo) -> float:
    """S_d = η⁻² ∫ [G(real) − G(image)] ds by adaptive quadrature over ln s (xᵢ = 0, both normals +z)."""
    u0, uL = refract_into(NUMPY, wi, Z, m.eta), -refract_into(NUMPY, wo, Z, m.eta)
    n_star = modified_tangent_normal(NUMPY, Z, xo)
    zv = 4.0 * boundary_a_jensen(m.eta) / (3.0 * m.reduced_sigma_t)
    R_image, u0_image = xo - zv * n_star, u0 - 2.0 * np.dot(u0, n_star) * n_star

    def integrand(v):
        s = np.exp(v)
        return s * (paper_propagator(m, xo, u0, uL, s) - paper_propagator(m, R_image, u0_image, uL, s))

    value, _ = integrate.quad(integrand, np.log(1e-7), np.log(1e4), limit=500, epsabs=0.0, epsrel=1e-7)
    return value / m.eta**2


def unit(v):
    return np.asarray(v, dtype=float) / np.linalg.norm(v)


def direction(theta_deg: float, phi_deg: float = 0.0) -> np.ndarray:
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


def model_propagator(m: Medium, R, u0, uL, s: float) -> float:
    p = forward.forward_dipole_parameters(m)
    source = forward._Source(list(p.sigma_bar * np.asarray(R)), list(u0))
    q = np.float64(p.sigma_bar * s)
    return float(forward.scaled_propagator(NUMPY, p, source, list(uL), q, np.asarray) * p.sigma_bar**3)


def test_the_propagator_equals_the_papers_form():
    rng = np.random.default_rng(1)
    sigma_bar = np.sqrt(1.5) * SKIN.reduced_sigma_s
    for q in (0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 50.0):
        s = q / sigma_bar
        for _ in range(4):
            u0, uL = unit(rng.normal(size=3)), unit(rng.normal(size=3))
            R = rng.normal(size=3) * s * 0.4
            expected = paper_propagator(SKIN, R, u0, uL, s)
            assert model_propagator(SKIN, R, u0, uL, s) == pytest.approx(expected, rel=1e-6, abs=1e-12 * sigma_bar**3)


@pytest.mark.parametrize("q", [0.2, 2.0, 20.0])
def test_the_propagator_carries_all_light_but_the_absorbed(q):
    """∫∫ G dR du_L = e^{−σa s}: the paper's normalisation N(s), integrated numerically (R on a grid around
    the mean displacement, u_L by Gauss–Legendre × uniform azimuth)."""
    m = SKIN
    sigma_bar = np.sqrt(1.5) * m.reduced_sigma_s
    s = q / sigma_bar
    u0 = unit([0.3, -0.2, -1.0])
    y, v = np.polynomial.legendre.leggauss(24)
    phis = (np.arange(24) + 0.5) * 2 * np.pi / 24
    width = 7.0 / np.sqrt(forward.propagator_coefficients(NUMPY, q)[1] * sigma_bar**2)  # 7 standard deviations
    grid = np.linspace(-width, width, 41)
    cell = (grid[1] - grid[0]) ** 3
    a = np.tanh(q / 2) / sigma_bar
    offsets = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), -1).reshape(-1, 3)
    total = 0.0
    for mu, w in zip(y, v):
        for phi in phis:
            uL = np.array([np.sqrt(1 - mu * mu) * np.cos(phi), np.sqrt(1 - mu * mu) * np.sin(phi), mu])
            values = paper_propagator(m, a * (u0 + uL) + offsets, u0, uL, s)
            total += w * (2 * np.pi / 24) * values.sum() * cell
    assert total == pytest.approx(np.exp(-m.sigma_a * s), rel=2e-3)



def test_long_paths_diffuse_with_the_diffusion_coefficient():
    """q → ∞: the R-marginal tends to (4πDs)^{−3/2} e^{−R²/4Ds} with D = 1/(3σs′) (Winkler's correction); the
    mean drift of a few mean free paths fades as the spread grows (σa = 0 keeps e^{−σa s} out of the way)."""
    m = Medium(sigma_s=100.0, sigma_a=0.0, g=0.7, eta=1.3)
    diffusion = 1.0 / (3.0 * m.reduced_sigma_s)
    u0 = unit([0.0, 0.4, -1.0])
    y, v = np.polynomial.legendre.leggauss(24)
    phis = (np.arange(24) + 0.5) * 2 * np.pi / 24
    exits = [np.array([np.sqrt(1 - mu * mu) * np.cos(ph), np.sqrt(1 - mu * mu) * np.sin(ph), mu]) for mu in y
             for ph in phis]
    weights = [w * 2 * np.pi / 24 for w in v for _ in phis]
    deviation = {}
    for q in (3e3, 3e4):
        s = q / (np.sqrt(1.5) * m.reduced_sigma_s)
        for radius in (0.5, 1.0, 2.0):
            R = radius * np.sqrt(6 * diffusion * s) * unit([1.0, -0.3, 0.2])
            marginal = sum(w * paper_propagator(m, R, u0, uL, s) for w, uL in zip(weights, exits))
            expected = (4 * np.pi * diffusion * s) ** -1.5 * np.exp(-R @ R / (4 * diffusion * s))
            deviation[q, radius] = abs(marginal / expected - 1)
    for radius in (0.5, 1.0, 2.0):
        assert deviation[3e4, radius] < 0.01
        assert deviation[3e4, radius] < deviation[3e3, radius] / 2


def test_short_paths_deflect_as_small_angle_scattering():
    """q → 0: the mean squared deflection ⟨θ²⟩ ≈ 2⟨1 − u₀·u_L⟩ = 2σs′s, as many small-angle events give."""
    m = SKIN
    for q in (1e-3, 1e-2):
        s = q / (np.sqrt(1.5) * m.reduced_sigma_s)
        _, _, z, _ = forward.propagator_coefficients(NUMPY, np.float64(q))
        c, w = np.polynomial.legendre.leggauss(400)
        c = 1 - (1 - c) * 10 / z  # the von Mises–Fisher lobe, width 1/κ = 2/Z
        weights = np.exp(-z * (1 - c) / 2) * w
        mean_deflection = np.sum(weights * (1 - c)) / np.sum(weights)
        assert 2 * mean_deflection == pytest.approx(2 * m.reduced_sigma_s * s, rel=2 * q)


@pytest.mark.parametrize("distance_mfp", [0.05, 0.3, 1.0, 3.0, 10.0])
def test_the_bssrdf_equals_the_papers_equations(distance_mfp):
    """S_d at fixed ωᵢ, ωₒ against the paper's propagator integrated by adaptive quadrature, several angles."""
    mfp = 1.0 / SKIN.reduced_sigma_t
    for theta_i, theta_o, phi_o in ((0, 0, 0), (45, 30, 0), (60, 60, 180), (30, 75, 90)):
        wi, wo = direction(theta_i), direction(theta_o, phi_o)
        xo = distance_mfp * mfp * direction(90, 20)
        expected = paper_bssrdf(SKIN, wi, xo, wo)
        assert float(forward.forward_dipole(SKIN, np.zeros(3), Z, wi, xo, Z, wo)) == pytest.approx(expected, rel=1e-4)


def test_without_an_exit_direction_it_averages_over_the_exit():
    """wo=None: S̄_d = ∫F_t(ωₒ) S_d(ωₒ) cos dωₒ / ∫F_t cos dωₒ (a fine grid of exit directions)."""
    y, v = np.polynomial.legendre.leggauss(64)
    mu, w_mu = (y + 1) / 2, v / 2
    phis = (np.arange(64) + 0.5) * 2 * np.pi / 64
    M, P = np.meshgrid(mu, phis, indexing="ij")
    wo = np.stack([np.sqrt(1 - M**2) * np.cos(P), np.sqrt(1 - M**2) * np.sin(P), M], -1).reshape(-1, 3)
    weight = (w_mu[:, None] * np.full(64, 2 * np.pi / 64)).ravel() * fresnel_transmittance(M.ravel(), SKIN.eta) * M.ravel()
    mfp = 1.0 / SKIN.reduced_sigma_t
    many = lambda a: np.broadcast_to(a, (len(wo), 3))  # noqa: E731
    for theta_i in (0, 45, 70):
        for distance in (0.05, 1.0, 10.0):
            xo = distance * mfp * direction(90, 57)
            sd = forward.forward_dipole(SKIN, many(np.zeros(3)), many(Z), many(direction(theta_i)), many(xo), many(Z), wo)
            expected = np.sum(weight * sd) / np.sum(weight)
            got = float(forward.forward_dipole(SKIN, np.zeros(3), Z, direction(theta_i), xo, Z))
            assert got == pytest.approx(expected, rel=1e-3)


def test_no_scattering_carries_nothing_and_channels_are_independent():
    rgb = Medium(sigma_s=np.array([0.0, 100.0, 400.0]), sigma_a=np.array([5.0, 1.0, 2.0]), g=np.array([0.5, 0.7, 0.9]),
                 eta=1.4)
    xo = np.array([0.01, 0.004, 0.0])
    both = forward.forward_dipole(rgb, np.zeros(3), Z, direction(30), xo, Z, direction(50, 120))
    assert both[0] == 0.0
    for k, single in enumerate(rgb.each_channel()):
        alone = forward.forward_dipole(single, np.zeros(3), Z, direction(30), xo, Z, direction(50, 120))
        assert float(alone) == pytest.approx(both[k], rel=1e-12, abs=0.0)


def test_registered_and_with_fresnel_at_both_ends():
    assert MODELS["forward"] is forward.forward_dipole
    wi, wo, xo = direction(40), direction(20, 200), np.array([0.02, 0.0, 0.0])
    s = bssrdf("forward", SKIN, np.zeros(3), Z, wi, xo, Z, wo)
    s_d = forward.forward_dipole(SKIN, np.zeros(3), Z, wi, xo, Z, wo)
    factor = fresnel_transmittance(wi @ Z, SKIN.eta) * fresnel_transmittance(wo @ Z, SKIN.eta)
    assert float(s) == pytest.approx(float(s_d) * factor, rel=1e-12)


@pytest.mark.slow
def test_the_drjit_kernel_evaluates_the_same_formula():
    import os
    import sys

    sys.path.insert(0, os.path.dirname(__file__))
    from test_bssrdf_models import kernel_and_numpy

    m = Medium(np.array([2190.0, 2620.0, 3000.0]), np.array([2.1, 4.1, 7.1]), np.array([0.3, 0.5, 0.8]), 1.5)
    rng = np.random.default_rng(0)
    n = 400
    xo = np.concatenate([rng.normal(size=(n, 2)) * 1e-3, np.zeros((n, 1))], axis=1)
    wi = np.array([direction(t, p) for t, p in zip(rng.uniform(0, 80, n), rng.uniform(0, 360, n))])
    wo = np.array([direction(t, p) for t, p in zip(rng.uniform(0, 80, n), rng.uniform(0, 360, n))])
    for exit_direction in (wo, None):
        got, expected = kernel_and_numpy("forward", m, xo, wi, exit_direction)
        assert np.allclose(got, expected, rtol=2e-4, atol=1e-5 * expected.max())


def test_an_xml_scene_renders_the_forward_dipole_through_sss_reference():
    """The quadrature uses the camera's exit direction; the kernel's shorter quadrature is within 1.1 % of
    numpy's (benchmarks/bssrdf_forward.py), the allowance."""
    import os
    import sys

    sys.path.insert(0, os.path.dirname(__file__))
    from test_bssrdf_tabulated import assert_the_xml_pixel_is_the_quadrature

    assert_the_xml_pixel_is_the_quadrature("forward", 0.011)


def test_cli_profile_and_render_with_the_forward_dipole(cli, tmp_path):
    import json

    code, out, err = cli("bssrdf", "profile", "--material", "skin1", "--models", "forward,directional", "--json")
    assert code == 0, err
    profiles = json.loads(out)["models"]
    assert set(profiles) == {"forward", "directional"} and min(profiles["forward"]) > 0
    code, _, err = cli("bssrdf", "profile", "--material", "skin1", "--models", "forwards")
    assert code != 0 and "forward" in err and "Traceback" not in err
    for method in ("reference", "maps"):
        target = tmp_path / f"{method}.png"
        code, out, err = cli("sss", "render", "--scene", "skin", "--model", "forward", "--method", method,
                             "--width", "16", "--height", "12", "--spp", "4", "--maps", "2", "--samples", "1",
                             "--map-resolution", "16", "--out", str(target), "--json")
        assert code == 0, err
        assert json.loads(out)["model"] == "forward" and target.exists()
