"""BSSRDF models: Fresnel moments, energy, symmetry, directionality, and one source of truth."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.bssrdf import (
    MODELS,
    Medium,
    boundary_a,
    bssrdf,
    c_e,
    c_phi,
    diffuse_fresnel_reflectance_jensen,
    fresnel_moment,
    fresnel_reflectance,
    fresnel_transmittance,
    total_diffuse_reflectance,
)
from scatterlab.bssrdf.models import ANALYTIC
from scatterlab.bssrdf.reflectance import analytic_diffuse_reflectance

Z = np.array([0.0, 0.0, 1.0])
ETAS = np.linspace(1.1, 1.6, 11)


def incident(theta_deg: float, phi_deg: float = 180.0) -> np.ndarray:
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


def evaluate(model, m, xo, wi=Z):
    xo = np.atleast_2d(xo)
    return MODELS[model](m, np.zeros(3), Z, wi, xo, np.broadcast_to(Z, xo.shape))


# ---- Fresnel -----------------------------------------------------------------------------------

def test_fresnel_normal_incidence_and_total_internal_reflection():
    assert fresnel_reflectance(1.0, 1.5) == pytest.approx(((1.5 - 1) / (1.5 + 1)) ** 2)
    critical = np.sqrt(1 - 1 / 1.5**2)  # cos of the critical angle from inside glass
    assert fresnel_reflectance(critical - 1e-6, 1 / 1.5) == 1.0
    assert fresnel_reflectance(critical + 1e-3, 1 / 1.5) < 1.0
    mu = np.linspace(0, 1, 7)
    assert np.allclose(fresnel_reflectance(mu, 1.3) + fresnel_transmittance(mu, 1.3), 1.0)


def test_fresnel_is_reciprocal_across_the_interface():
    # T(θᵢ; 1 → η) = T(θₜ; η → 1) for the refracted angle θₜ
    cos_i = np.linspace(0.05, 1.0, 20)
    cos_t = np.sqrt(1 - (1 - cos_i**2) / 1.4**2)
    assert np.allclose(fresnel_transmittance(cos_i, 1.4), fresnel_transmittance(cos_t, 1 / 1.4))


@pytest.mark.parametrize("eta", ETAS)
def test_moment_fits_match_integration_where_the_models_use_them(eta):
    assert fresnel_moment(eta, 1) == pytest.approx(fresnel_moment(eta, 1, method="integral"), rel=0.01)
    for quantity in (c_phi, c_e, boundary_a):
        assert quantity(eta) == pytest.approx(quantity(eta, "integral"), rel=0.01)
        assert quantity(1 / eta) == pytest.approx(quantity(1 / eta, "integral"), rel=0.01)
    assert fresnel_moment(1 / eta, 2) == pytest.approx(fresnel_moment(1 / eta, 2, method="integral"), rel=0.01)


@pytest.mark.parametrize("eta", [1.3, 1.4, 1.5, 1.6])
def test_second_moment_fit_within_one_percent_away_from_index_matching(eta):
    # d'Eon & Irving's 3C₂ fit drifts near η = 1 (−5 % at 1.1, where C₂ itself is tiny)
    assert fresnel_moment(eta, 2) == pytest.approx(fresnel_moment(eta, 2, method="integral"), rel=0.01)


@pytest.mark.parametrize("eta", ETAS)
def test_jensen_diffuse_reflectance_is_twice_the_first_moment(eta):
    assert diffuse_fresnel_reflectance_jensen(eta) == pytest.approx(2 * fresnel_moment(eta, 1, method="integral"), abs=6e-3)


def test_moments_vanish_without_an_interface():
    assert fresnel_moment(1.0, 1, method="integral") == pytest.approx(0.0, abs=1e-12)
    assert c_phi(1.0, "integral") == pytest.approx(0.25) and c_e(1.0, "integral") == pytest.approx(0.5)


# ---- energy ------------------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["standard", "better"])
@pytest.mark.parametrize("albedo", [0.3, 0.8, 0.99, 0.9999])
def test_point_source_dipoles_integrate_to_their_closed_form_reflectance(model, albedo):
    m = Medium(1000 * albedo, 1000 * (1 - albedo), 0.0, 1.3)
    numeric = total_diffuse_reflectance(model, m)
    assert numeric == pytest.approx(analytic_diffuse_reflectance(model, m), rel=1e-5)


@pytest.mark.parametrize("model", ["directional", "pbd"])
def test_the_radial_normal_incidence_rule_agrees_with_adaptive_quadrature_over_rings(model):
    """R_d at normal incidence by the trapezoidal rule in ln r on one ray (fast, what the inversion tables
    use) against adaptive quadrature over rings (at 10⁻⁹ °, which takes the general path)."""
    m = Medium(np.array([300.0, 990.0]), np.array([700.0, 10.0]), np.array([0.0, 0.5]), 1.4)
    fast = total_diffuse_reflectance(model, m)
    rings = total_diffuse_reflectance(model, m, incidence_deg=1e-9)
    assert fast == pytest.approx(rings, rel=1e-6)


def test_standard_dipole_matches_jensens_published_total_reflectance():
    # Jensen et al. 2001, Eq. 5 integrated: R_d = α′/2 (1 + e^{−4/3 A √(3(1−α′))}) e^{−√(3(1−α′))}
    for albedo in (0.5, 0.9, 0.99):
        m = Medium(albedo * 100.0, (1 - albedo) * 100.0, 0.0, 1.3)
        A = (1 + diffuse_fresnel_reflectance_jensen(1.3)) / (1 - diffuse_fresnel_reflectance_jensen(1.3))
        s = np.sqrt(3 * (1 - albedo))
        expected = albedo / 2 * (1 + np.exp(-4 / 3 * A * s)) * np.exp(-s)
        assert analytic_diffuse_reflectance("standard", m) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("model, albedo", [(m, a) for m in MODELS for a in (0.3, 0.8, 0.95, 0.99)]
                         + [("standard", 0.9999), ("better", 0.9999)])
def test_models_reflect_less_than_they_receive(model, albedo):
    # Emergent power per transmitted power, 4C_φ(1/η) · π∫S_d dA (the exit Fresnel factor
    # included), must not exceed 1. The directional dipole — all transmitted power in one
    # point source — exceeds it for α′ ≳ 0.995 (1.10 at α′ = 0.999; README, known limits).
    m = Medium(1000 * albedo, 1000 * (1 - albedo), 0.0, 1.3)
    assert 0 < 4 * c_phi(1 / 1.3) * total_diffuse_reflectance(model, m) <= 1.0


def test_reflectance_rises_with_albedo_for_every_model():
    for model in MODELS:
        values = [total_diffuse_reflectance(model, Medium(1000 * a, 1000 * (1 - a), 0.0, 1.3)) for a in (0.5, 0.9, 0.99)]
        assert values[0] < values[1] < values[2]


# ---- geometry ----------------------------------------------------------------------------------

def test_standard_and_better_dipoles_depend_on_distance_only():
    m = Medium(1000.0, 5.0, 0.3, 1.4)
    r = 1.5e-3
    angles = np.radians(np.arange(0, 360, 45))
    ring = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros_like(angles)], axis=1)
    for model in ("standard", "better"):
        values = [evaluate(model, m, ring, wi) for wi in (Z, incident(60), incident(30, 45))]
        assert np.allclose(values, values[0][0], rtol=1e-12)


def test_directional_dipole_is_symmetric_at_normal_incidence():
    m = Medium(1000.0, 5.0, 0.0, 1.3)
    angles = np.radians(np.arange(0, 360, 30))
    for r in (0.3e-3, 1e-3, 4e-3):
        ring = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros_like(angles)], axis=1)
        values = evaluate("directional", m, ring)
        assert np.allclose(values, values[0], rtol=1e-10)


def test_directional_dipole_shifts_light_forward_at_oblique_incidence():
    m = Medium(1000.0, 5.0, 0.0, 1.3)
    x = np.linspace(-6e-3, 6e-3, 601)
    line = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    normal = evaluate("directional", m, line)
    oblique = evaluate("directional", m, line, incident(60))  # light from −x, refracted ray heads to +x
    centroid = lambda s: np.sum(x * s) / np.sum(s)  # noqa: E731
    assert abs(centroid(normal)) < 1e-9
    assert centroid(oblique) > 0.05e-3
    forward, backward = evaluate("directional", m, [[1e-3, 0, 0], [-1e-3, 0, 0]], incident(60))
    assert forward > backward


def test_channels_and_clamping():
    m = Medium(np.array([1000.0, 2000.0, 3000.0]), np.array([1.0, 10.0, 100.0]), 0.0, 1.3)
    for model in ANALYTIC:  # the tabulated model: tests/test_bssrdf_tabulated.py
        values = evaluate(model, m, [[1e-3, 0, 0], [5e-3, 2e-3, 0]], incident(40))
        assert values.shape == (2, 3) and np.all(values >= 0)
        for c in range(3):
            assert np.allclose(values[:, c], evaluate(model, m.channel(c), [[1e-3, 0, 0], [5e-3, 2e-3, 0]], incident(40)))


def test_full_bssrdf_applies_both_fresnel_transmittances():
    m = Medium(1000.0, 5.0, 0.0, 1.3)
    wi, wo, xo = incident(50), incident(20, 0), np.array([[1e-3, 0, 0]])
    full = bssrdf("directional", m, np.zeros(3), Z, wi, xo, Z, wo)
    expected = evaluate("directional", m, xo, wi) * fresnel_transmittance(wi[2], 1.3) * fresnel_transmittance(wo[2], 1.3)
    assert np.allclose(full, expected)
    with pytest.raises(ScatterLabError, match="unknown BSSRDF model"):
        bssrdf("quadrupole", m, np.zeros(3), Z, wi, xo, Z, wo)


@pytest.mark.parametrize("kwargs", [dict(sigma_s=-1.0, sigma_a=1.0), dict(sigma_s=0.0, sigma_a=0.0),
                                    dict(sigma_s=1.0, sigma_a=1.0, g=1.0), dict(sigma_s=1.0, sigma_a=1.0, eta=0.5),
                                    dict(sigma_s=[1.0, 2.0], sigma_a=[1.0, 2.0, 3.0])])
def test_bad_media_are_rejected(kwargs):
    with pytest.raises(ScatterLabError):
        Medium(**kwargs)


def random_exits(rng, n: int, spread_m: float, max_incidence_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """``n`` exit points around xᵢ = 0 on the plane z = 0 (Gaussian, ``spread_m``) and directions towards the
    light up to ``max_incidence_deg``."""
    xo = np.concatenate([rng.normal(size=(n, 2)) * spread_m, np.zeros((n, 1))], axis=1)
    theta, phi = np.radians(rng.uniform(0, max_incidence_deg, n)), rng.uniform(0, 2 * np.pi, n)
    return xo, np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1)


def kernel_and_numpy(name: str, m: Medium, xo, wi, wo=None) -> tuple[np.ndarray, np.ndarray]:
    """Model ``name`` from xᵢ = 0 (normals +z) in a Dr.Jit kernel and in numpy, both with the parameters a
    kernel uses (``PARAMETERS``): (kernel, numpy), (n, channels)."""
    from scatterlab.bssrdf.models import MODELS, PARAMETERS
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.sss.model import drjit_ops, drjit_parameters

    mi = mitsuba()
    n = len(xo)
    z, origin = np.broadcast_to(Z, (n, 3)), np.zeros((n, 3))
    params = PARAMETERS[name](m)
    vec = lambda a: mi.Vector3f(*np.asarray(a, np.float32).T)  # noqa: E731
    expected = MODELS[name](m, origin, z, wi, xo, z, wo, params=params)
    got = MODELS[name](m, vec(origin), vec(z), vec(wi), vec(xo), vec(z), None if wo is None else vec(wo),
                       ops=drjit_ops(), params=drjit_parameters(params))
    return np.asarray(got).T, expected


@pytest.mark.slow
def test_drjit_kernels_evaluate_the_same_formulas():
    m = Medium(np.array([2190.0, 2620.0, 3000.0]), np.array([2.1, 4.1, 7.1]), 0.0, 1.5)
    xo, wi = random_exits(np.random.default_rng(0), 500, 1e-3, 80)
    for name in ANALYTIC:  # the tabulated and forward models: their own test files
        got, expected = kernel_and_numpy(name, m, xo, wi)
        assert np.allclose(got, expected, rtol=2e-5, atol=1e-5 * expected.max()), name
