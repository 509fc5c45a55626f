"""The Monte Carlo reference: exact single scattering, and what it says about the dipoles."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.bssrdf import Medium
from scatterlab.bssrdf.profiles import incident_direction
from scatterlab.bssrdf.reference import simulate
from scatterlab.bssrdf.models import ANALYTIC, MODELS

pytestmark = pytest.mark.slow
Z = np.array([0.0, 0.0, 1.0])


def test_single_scattering_matches_the_exact_semi_infinite_result():
    # Index-matched half-space, isotropic phase, normal incidence: R₁ = (α/2)(1 − ln 2)
    m = Medium(990.0, 10.0, 0.0, 1.0)
    result = simulate(m, walks=40_000, batches=8, radius_edges_m=np.linspace(0, 0.2, 201), seed=3)
    value, error = result.diffuse_reflectance("single")
    expected = 0.99 / 2 * (1 - np.log(2))
    assert abs(value - expected) < 4 * error + 1e-4
    assert error < 0.01 * expected


def test_reference_is_reproducible_and_batches_are_independent():
    m = Medium(900.0, 100.0, 0.5, 1.4)
    a = simulate(m, walks=8_000, batches=4, seed=7)
    b = simulate(m, walks=8_000, batches=4, seed=7)
    assert np.array_equal(a.multiple, b.multiple)
    assert not np.array_equal(a.multiple[0], a.multiple[1])


@pytest.fixture(scope="module")
def oblique():
    m = Medium(990.0, 10.0, 0.0, 1.3)
    mfp = 1 / float(m.reduced_sigma_t)
    return m, simulate(m, incidence_deg=45.0, walks=320_000, batches=16, azimuth_bins=12,
                       radius_edges_m=np.linspace(0, 8 * mfp, 17), seed=11)


def _plane_of_incidence(m, result, model):
    """(model, reference, error) in the forward (φ≈0) and backward (φ≈π) bins, multiple scattering."""
    mean, error = result.exitance("multiple")
    r = result.radius_centres_m
    out = []
    for column, sign in ((0, 1.0), (6, -1.0)):
        xo = np.stack([sign * r, np.zeros_like(r), np.zeros_like(r)], axis=1)
        s = MODELS[model](m, np.zeros(3), Z, incident_direction(result.incidence_deg), xo, np.broadcast_to(Z, xo.shape))
        out.append((result.model_exitance(s), mean[:, column], error[:, column]))
    return out


def test_directional_dipole_tracks_the_forward_lobe_at_45_degrees(oblique):
    """Diffusive regime (α = 0.99, 3–8 transport mean free paths). The reference's relative
    standard error there is ≤ 5 %, so a 25 % band leaves room only for the diffusion
    approximation's own error (4σ of noise on top)."""
    m, result = oblique
    (model, reference, error), _ = _plane_of_incidence(m, result, "directional")
    diffusive = slice(6, 16)  # 3–8 mfp
    relative_error = error[diffusive] / reference[diffusive]
    assert np.all(relative_error < 0.05)
    assert np.all(np.abs(model[diffusive] / reference[diffusive] - 1) < 0.25 + 4 * relative_error)


def test_directional_dipole_beats_the_standard_dipole_at_45_degrees(oblique):
    m, result = oblique
    rms = {}
    for model in ("standard", "directional"):
        log_ratios = [np.log(mod[2:] / ref[2:]) for mod, ref, _ in _plane_of_incidence(m, result, model)]
        rms[model] = float(np.sqrt(np.mean(np.concatenate(log_ratios) ** 2)))
    assert rms["directional"] < 0.8 * rms["standard"], rms


def test_scalar_media_only():
    with pytest.raises(ScatterLabError, match="one colour channel"):
        simulate(Medium(np.array([1.0, 2.0, 3.0]), np.array([1.0, 1.0, 1.0])), walks=100)


def test_photon_beam_diffusion_matches_multiple_scattering_at_normal_incidence():
    """PBD integrates the better dipole along the refracted beam; in the diffusive regime
    (α = 0.99, 2–8 mfp) it should sit within 12 % of the reference (SE ≤ 3 % there)
    and be the closest of the four models."""
    m = Medium(990.0, 10.0, 0.0, 1.3)
    mfp = 1 / float(m.reduced_sigma_t)
    result = simulate(m, walks=200_000, batches=16, radius_edges_m=np.linspace(0, 8 * mfp, 17), seed=5)
    mean, error = result.exitance("multiple", azimuth_average=True)
    r = result.radius_centres_m
    xo = np.stack([r, np.zeros_like(r), np.zeros_like(r)], axis=1)
    diffusive = slice(4, 16)  # 2–8 mfp
    assert np.all(error[diffusive] / mean[diffusive] < 0.03)
    deviation = {}
    for name in ANALYTIC:  # the diffusion models (the tabulated one, which has single scattering too, is better)
        model = MODELS[name]
        ratio = result.model_exitance(model(m, np.zeros(3), Z, Z, xo, np.broadcast_to(Z, xo.shape))) / mean
        deviation[name] = float(np.sqrt(np.mean(np.log(ratio[diffusive]) ** 2)))
        if name == "pbd":
            assert np.all(np.abs(ratio[diffusive] - 1) < 0.12 + 4 * error[diffusive] / mean[diffusive])
    assert min(deviation, key=deviation.get) == "pbd", deviation
