"""Temporal integration, TAA and the stability metrics."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.stable_rt.metrics import blur, flicker_map, luminance, temporal_error
from scatterlab.stable_rt.temporal import bilinear, neighbourhood_bounds


def test_temporal_error_measures_only_change_the_reference_lacks():
    rng = np.random.default_rng(0)
    reference = [np.full((8, 8, 3), 0.2 + 0.01 * t) for t in range(5)]
    assert temporal_error(reference, reference) == 0.0
    flicker = [r + (0.02 if t % 2 else 0.0) for t, r in enumerate(reference)]
    value = temporal_error(flicker, reference)
    diffs = np.diff(np.stack([luminance(f) for f in flicker]), axis=0) - np.diff(np.stack([luminance(f) for f in reference]), axis=0)
    assert value == pytest.approx(np.sqrt(np.mean(diffs**2))) and value > 0.01
    assert flicker_map(flicker, reference).shape == (8, 8)
    noisy = [r + rng.normal(0, 0.01, r.shape) for r in reference]
    assert temporal_error(noisy, reference) > 0
    with pytest.raises(ScatterLabError):
        temporal_error(reference[:1], reference[:1])


def test_blur_effect_ranks_a_blurred_image_higher():
    from scipy.ndimage import gaussian_filter

    sharp = np.random.default_rng(1).uniform(0, 0.8, (32, 32, 1)).repeat(3, axis=2)
    assert blur(gaussian_filter(sharp, (1.5, 1.5, 0))) > blur(sharp)


def test_bilinear_and_bounds():
    image = np.arange(12, dtype=float).reshape(3, 4, 1).repeat(3, axis=2)
    values, valid = bilinear(image, np.array([[0.5, 0.5], [1.0, 0.5], [9.0, 9.0]]))
    assert values[0, 0] == 0 and values[1, 0] == 0.5 and valid.tolist() == [True, True, False]
    low, high = neighbourhood_bounds(image)
    assert low[1, 1, 0] == 0 and high[1, 1, 0] == 10


@pytest.mark.slow
def test_taa_converges_for_a_static_view_and_srt_flickers_less_than_supersampling():
    from scatterlab.render.backend import mitsuba
    from scatterlab.geometry.camera import PinholeCamera
    from scatterlab.stable_rt.baselines import TemporalAntialiasing, supersample
    from scatterlab.stable_rt.pipeline import StableRayTracer
    from scatterlab.stable_rt.shading import Light

    mi = mitsuba()
    scene = mi.load_dict({"type": "scene", "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(3)},
                          "ball": {"type": "sphere", "center": [0, 0, 0.5], "radius": 0.5},
                          "small": {"type": "sphere", "center": [0.9, 0.6, 0.3], "radius": 0.3}})
    light = Light((1.0, -1.0, 2.5), 20.0)
    cameras = [PinholeCamera.look_at((3 * np.cos(0.02 * k), -3 * np.sin(0.02 * k) - 1, 1.5), (0, 0, 0.4), 40, 64, 48)
               for k in range(8)]
    reference = [supersample(scene, c, light, spp=64, jitter=False) for c in cameras]
    taa = TemporalAntialiasing(scene, light)
    for _ in range(20):
        still = taa.frame(cameras[0])
    single = supersample(scene, cameras[0], light, spp=1, rng=np.random.default_rng(0))
    rmse = lambda a, b: float(np.sqrt(np.mean((a - b) ** 2)))  # noqa: E731
    assert rmse(still, reference[0]) < 0.25 * rmse(single, reference[0])
    # moving camera, equal samples per pixel: stable points flicker less than jittered rays
    srt = StableRayTracer(scene, light, d_target=1.0, d_tolerance=1.0, seed=0)
    stable = [srt.frame(c)[0] for c in cameras]
    jittered = [supersample(scene, c, light, spp=1, rng=np.random.default_rng(k)) for k, c in enumerate(cameras)]
    assert temporal_error(stable[2:], reference[2:]) < 0.8 * temporal_error(jittered[2:], reference[2:])


@pytest.mark.slow
def test_figure5_orderings_on_the_hairball():
    """Paper IV Figure 5's orderings, its set-ups, at 96×72, 24 frames, the default seed. Over seeds 0–4
    (docs/notes/stable-ray-tracing.md): CPBD(SRT 2 spp + TI) − CPBD(SS 4 spp + TAA) = 0.107 ± 0.026 (the
    issue asks ≥ 0.05); temporal error of SS 4 spp minus SRT 2 spp + TI = 0.0266 ± 0.0010 (> 0);
    CPBD(SRT 2 spp) − CPBD(SS 32 spp) = 0.024 ± 0.012, within the issue's 0.03 on average but not for
    every seed (0.045 at seed 3; 0.018 at seed 0, which is asserted against the issue's bound)."""
    from scatterlab.stable_rt.runner import paper_figure
    from scatterlab.stable_rt.scenes import hairball

    result = paper_figure(hairball(frames=24), seed=0)
    rows = {r["technique"]: r for r in result.rows}
    assert result.complete and list(rows) == ["ss4", "ss4_taa", "srt2", "srt2_ti", "ss32"]
    assert rows["srt2_ti"]["cpbd"] - rows["ss4_taa"]["cpbd"] >= 0.05, rows
    assert rows["srt2_ti"]["temporal_error"] < rows["ss4"]["temporal_error"] - 0.02, rows
    assert abs(rows["srt2"]["cpbd"] - rows["ss32"]["cpbd"]) < 0.03, rows
    # TAA is the blurriest, as in the paper (0.661 against 0.78–0.81 for the others)
    assert rows["ss4_taa"]["cpbd"] == min(r["cpbd"] for r in rows.values())


@pytest.mark.slow
def test_taa_history_follows_moving_objects():
    """With motion vectors from the transform ids, TAA's history tracks the rolling sphere, so it
    ghosts less than a history that only follows the camera."""
    from scatterlab.stable_rt.baselines import TemporalAntialiasing, supersample
    from scatterlab.stable_rt.pipeline import RigidMotion
    from scatterlab.stable_rt.scenes import glossy

    seq = glossy(frames=6, width=64, height=48, step_m=0.06)
    errors = {}
    for label, use_motion in (("motion vectors", True), ("camera only", False)):
        motion = RigidMotion(seq.scene, seq.movable)
        taa = TemporalAntialiasing(seq.scene, seq.light, motion=motion if use_motion else None)
        for k, camera in enumerate(seq.cameras[:4]):
            motion.set(seq.transforms_at(k))
            image = taa.frame(camera)
        reference = supersample(seq.scene, seq.cameras[3], seq.light, spp=16, jitter=False)
        errors[label] = float(np.sqrt(np.mean((image - reference) ** 2)))
    assert errors["motion vectors"] < 0.8 * errors["camera only"], errors


def test_cpbd_scores_the_whole_frame_and_equals_the_package_on_whole_blocks():
    """At 128 × 64 (whole 64 × 64 blocks) our CPBD is the package's; at 96 × 72 a blur confined to the
    partial blocks lowers ours, while the package's (top-left block only) barely moves."""
    import cpbd as cpbd_package
    from scipy.ndimage import gaussian_filter

    from scatterlab.stable_rt.metrics import cpbd

    package = lambda f: cpbd_package.compute(np.clip(luminance(f), 0, 1) * 255.0)  # noqa: E731
    blobs = gaussian_filter(np.random.default_rng(5).uniform(size=(72, 96)), 1.2)
    image = gaussian_filter((0.05 + 0.8 * (blobs > np.median(blobs)))[..., None].repeat(3, axis=2), (0.6, 0.6, 0))
    whole = np.concatenate([image[:64], image[:64, :32]], axis=1)
    assert cpbd(whole) == pytest.approx(package(whole), abs=1e-12)
    blurred, blur_all = image.copy(), gaussian_filter(image, (2, 2, 0))
    blurred[:, 64:], blurred[64:] = blur_all[:, 64:], blur_all[64:]
    assert abs(package(blurred) - package(image)) < 0.02  # (only its global edge thresholds move)
    assert cpbd(blurred) < cpbd(image) - 0.08


def test_variance_clamp_is_mean_plus_minus_sigma_of_the_neighbourhood():
    from scatterlab.stable_rt.temporal import variance_bounds

    image = np.random.default_rng(6).uniform(size=(5, 6, 3))
    low, high = variance_bounds(image)
    patch = image[1:4, 1:4].reshape(-1, 3)
    assert np.allclose(low[2, 2], patch.mean(0) - patch.std(0)) and np.allclose(high[2, 2], patch.mean(0) + patch.std(0))
    corner = np.pad(image, ((1, 1), (1, 1), (0, 0)), mode="edge")[:3, :3].reshape(-1, 3)  # edges replicated
    assert np.allclose(high[0, 0], corner.mean(0) + corner.std(0))
    flat = np.full((4, 4, 3), 0.3)
    assert np.allclose(variance_bounds(flat)[0], 0.3) and np.allclose(variance_bounds(flat)[1], 0.3)


def test_catmull_rom_history_is_exact_at_pixel_centres_and_blurs_less_under_motion():
    """Catmull–Rom interpolates (no change at zero motion) and reproduces linear ramps, like bilinear;
    an edge carried along by ten 0.3-pixel steps (a history under constant motion) stays close to the
    exactly shifted edge, where bilinear resampling smears it."""
    from scatterlab.stable_rt.temporal import catmull_rom

    ys, xs = np.mgrid[0:8, 0:24]
    ramp = (0.1 * xs + 0.05 * ys).astype(float)[..., None]
    centres = np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], 1).astype(float)
    assert np.allclose(catmull_rom(ramp, centres)[0].reshape(ramp.shape), ramp)
    inner = (xs.ravel() > 1) & (xs.ravel() < 21) & (ys.ravel() > 1) & (ys.ravel() < 6)
    assert np.allclose(catmull_rom(ramp, centres + [0.3, 0.6])[0][inner], ramp.reshape(-1, 1)[inner] + 0.06)
    edge = lambda shift: 0.5 + 0.5 * np.tanh((xs + 0.5 - 8.0 - shift) / 2.0)[..., None]  # noqa: E731
    carried = {"catmull-rom": edge(0), "bilinear": edge(0)}
    for _ in range(10):
        for name, sample in (("catmull-rom", catmull_rom), ("bilinear", bilinear)):
            carried[name] = sample(carried[name], centres - [0.3, 0.0])[0].reshape(edge(0).shape)
    error = {name: float(np.abs(image - edge(3.0)).max()) for name, image in carried.items()}
    assert error["catmull-rom"] < 0.4 * error["bilinear"], error  # measured 0.020 vs 0.071


def test_sample_patterns_fill_the_pixel_and_taa_jitters_within_the_strata():
    from scatterlab.stable_rt.baselines import TemporalAntialiasing, sample_pattern

    for spp in (1, 2, 4, 5, 32):
        pattern = sample_pattern(spp)
        assert pattern.shape == (spp, 2) and np.all((pattern >= 0) & (pattern < 1))
        assert len({tuple(p) for p in np.round(pattern, 9)}) == spp
        # evenly spread: the count in each half of the pixel, either axis, is within one of spp / 2
        assert np.all(np.abs((pattern < 0.5).sum(axis=0) - spp / 2) <= 1)
    taa = TemporalAntialiasing(None, None, spp=4)
    strata = np.floor(sample_pattern(4) * 2)
    firsts = set()
    for index in range(1, 9):
        taa.index = index
        assert np.array_equal(np.floor(taa.offsets() * 2), strata)
        firsts.add(tuple(np.round(taa.offsets()[0], 9)))
    assert len(firsts) == 8
