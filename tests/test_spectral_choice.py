"""Free flights with the channel chosen per flight ∝ throughput × albedo (spectral_choice, Chiang et al. 2016):
the mixture-weighted estimator against closed-form transmittance and scattering, and volpath_mnee against
Mitsuba's volpathmis on a chromatic XML scene it was not tuned to."""

from pathlib import Path

import numpy as np
import pytest

from scatterlab.render.plugins import register

DATA = Path(__file__).resolve().parent / "data"
#: z limit per channel of the XML scene's comparison (issue 35: agreement within z < 3 per channel).
Z_LIMIT = 3.0


@pytest.fixture(scope="module")
def mi():
    return register()


def test_channel_probabilities_follow_throughput_times_albedo_with_a_uniform_share(mi):
    from scatterlab.render.integrators.spectral_choice import UNIFORM_SHARE, channel_probabilities, pick_channel

    beta, albedo = mi.Spectrum([2.0, 1.0, 0.0]), mi.Spectrum([0.5, 1.0, 1.0])
    p = np.asarray(channel_probabilities(beta, albedo)).ravel()
    expected = (1 - UNIFORM_SHARE) * np.array([0.5, 0.5, 0.0]) + UNIFORM_SHARE / 3
    np.testing.assert_allclose(p, expected, rtol=1e-6)
    # a path with no throughput left falls back to uniform
    np.testing.assert_allclose(np.asarray(channel_probabilities(mi.Spectrum(0.0), albedo)).ravel(), 1 / 3, rtol=1e-6)
    u = (np.arange(30_000) + 0.5) / 30_000  # stratified: the frequencies are exact up to one stratum
    picked = np.asarray(pick_channel(mi.Spectrum(*map(float, expected)), mi.Float(u)))
    np.testing.assert_allclose(np.bincount(picked, minlength=3) / len(u), expected, atol=1e-4)


def test_flights_through_a_slab_match_closed_form_transmittance_and_scattering(mi):
    """Flights through a slab of thickness d with chromatic σs and σa, the channel drawn from a skewed P:
    E[w · 1(no event)] = exp(−σt d) and E[w · 1(scatter)] = σs/σt (1 − exp(−σt d)) per channel (the
    one-sample balance heuristic is unbiased for any P > 0). Tolerance: 4 standard errors of the estimate."""
    import drjit as dr

    from scatterlab.render.integrators.spectral_choice import free_flight

    n, d = 400_000, 0.5
    sigma_s, sigma_a = np.array([0.5, 2.0, 6.0]), np.array([0.3, 0.1, 1.0])
    sigma_t = sigma_s + sigma_a
    scene = mi.load_dict({"type": "scene", "slab": {
        "type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, d]).scale(100),
        "bsdf": {"type": "null"},
        "interior": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": (sigma_t / sigma_t.max()).tolist()},
                     "scale": float(sigma_t.max()),
                     "albedo": {"type": "rgb", "value": (sigma_s / sigma_t).tolist()}}}})
    medium = scene.shapes()[0].interior_medium()
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(7, n)
    ray = mi.Ray3f(dr.zeros(mi.Point3f, n), dr.zeros(mi.Vector3f, n) + mi.Vector3f(0, 0, 1))
    si = scene.ray_intersect(ray)
    probabilities = mi.Spectrum(0.6, 0.3, 0.1)
    scatters, t, _, _, weight, escape = free_flight(sampler, mi.MediumPtr(medium), ray, si.t, probabilities,
                                                    mi.Bool(True))
    w, s = np.asarray(weight).T.reshape(n, 3), np.asarray(scatters).ravel()[:, None]
    for estimate, expected in ((w * ~s, np.exp(-sigma_t * d)), (w * s, sigma_s / sigma_t * (1 - np.exp(-sigma_t * d)))):
        error = estimate.std(axis=0, ddof=1) / np.sqrt(n)
        assert np.all(np.abs(estimate.mean(axis=0) - expected) < 4 * error), (estimate.mean(axis=0), expected, error)
    # the escape probability reported is the mixture's
    crossed = ~np.asarray(scatters).ravel()
    expected_escape = np.sum(np.asarray(probabilities).ravel() * np.exp(-sigma_s * d))
    np.testing.assert_allclose(np.asarray(escape).ravel()[crossed], expected_escape, rtol=1e-4)


@pytest.mark.slow
def test_volpath_mnee_agrees_with_volpathmis_on_a_chromatic_sphere_in_glass(mi):
    """An XML scene neither integrator was tuned to (tests/data/chromatic_sphere.xml): the sphere's mean per
    channel, 16 independent passes each, within z < 3 — with chain NEE, and with path sampling alone."""
    rows, cols = np.mgrid[:24, :32]
    sphere = (rows - 11.0) ** 2 + (cols - 15.5) ** 2 < 6.5**2
    scene = mi.load_file(str(DATA / "chromatic_sphere.xml"))

    def passes(integrator: dict, spp: int, seed: int) -> np.ndarray:
        chosen = mi.load_dict({"max_depth": -1, **integrator})
        return np.array([np.asarray(mi.render(scene, integrator=chosen, spp=spp, seed=seed + k))[sphere].mean(axis=0)
                         for k in range(16)])

    stock = passes({"type": "volpathmis"}, 64, 1000)
    for integrator, spp in (({"type": "volpath_mnee"}, 16), ({"type": "volpath_mnee", "nee": False}, 64)):
        mnee = passes(integrator, spp, 0)
        se = np.sqrt(mnee.var(axis=0, ddof=1) / len(mnee) + stock.var(axis=0, ddof=1) / len(stock))
        z = np.abs(mnee.mean(axis=0) - stock.mean(axis=0)) / se
        assert np.all(z < Z_LIMIT), (integrator, np.round(z, 2), mnee.mean(axis=0), stock.mean(axis=0))
