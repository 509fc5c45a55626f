"""Stable ray tracing on Mitsuba ray casts: stability, hole filling and agreement with supersampling."""

import numpy as np
import pytest

from scatterlab.stable_rt.cache import SUBPIXELS, popcount, reproject
from scatterlab.geometry.camera import PinholeCamera
from scatterlab.stable_rt.baselines import supersample
from scatterlab.stable_rt.pipeline import StableRayTracer, reconstruct
from scatterlab.stable_rt.shading import Light

pytestmark = pytest.mark.slow
W, H = 64, 48
LIGHT = Light((1.0, -1.0, 2.5), 20.0)


@pytest.fixture(scope="module")
def scene():
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    return mi.load_dict({"type": "scene", "floor": {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(3)},
                         "ball": {"type": "sphere", "center": [0, 0, 0.5], "radius": 0.5},
                         "small": {"type": "sphere", "center": [0.9, 0.6, 0.3], "radius": 0.3}})


def orbit(angle: float) -> PinholeCamera:
    return PinholeCamera.look_at((3 * np.cos(angle), -3 * np.sin(angle) - 1, 1.5), (0, 0, 0.4), 40, W, H)


def test_camera_projection_inverts_ray_generation():
    camera = orbit(0.3)
    xy = np.random.default_rng(0).uniform([0, 0], [W, H], size=(50, 2))
    points = np.asarray(camera.eye) + camera.directions(xy) * 2.5
    assert np.allclose(camera.project(points), xy, atol=1e-9)


def test_static_camera_shades_the_same_points_every_frame(scene):
    srt = StableRayTracer(scene, LIGHT, seed=1)
    camera = orbit(0.0)
    frames = [srt.frame(camera)[0] for _ in range(4)]
    assert all(np.array_equal(frames[1], f) for f in frames[2:])  # zero temporal change
    rng = np.random.default_rng(2)
    jittered = [supersample(scene, camera, LIGHT, spp=1, rng=rng) for _ in range(3)]
    assert not np.array_equal(jittered[0], jittered[1])  # while jittered supersampling flickers
    fixed = [supersample(scene, camera, LIGHT, spp=1, jitter=False) for _ in range(2)]
    assert np.array_equal(fixed[0], fixed[1])


def test_stable_frames_agree_with_supersampling(scene):
    srt = StableRayTracer(scene, LIGHT, d_target=2.0, d_tolerance=0.5, seed=3)
    camera = orbit(0.1)
    for _ in range(2):
        image, _ = srt.frame(camera)
    reference = supersample(scene, camera, LIGHT, spp=16, jitter=False)
    assert np.mean(np.abs(image - reference)) < 0.02 * np.mean(reference) + 1e-3


def test_reconstruction_kernel_is_the_normalised_gaussian_sum_of_the_3x3_footprint():
    """Against the definition, pixel by pixel: I(p) = Σ w c / Σ w over samples whose pixel is within one
    of p, w = exp(−|x − centre(p)|²/2σ²); samples off screen or non-finite give nothing."""
    rng = np.random.default_rng(3)
    w, h = 9, 7
    xy = np.concatenate([rng.uniform([-1.0, -1.0], [w + 1.0, h + 1.0], size=(300, 2)), [[np.nan, 2.0], [np.inf, 1.0]]])
    colours = rng.random((len(xy), 3))
    image, weight = reconstruct(xy, colours, w, h)
    finite = np.isfinite(xy).all(axis=1)
    cell = np.floor(np.where(finite[:, None], xy, -10.0))
    for py in range(h):
        for px in range(w):
            near = finite & (np.abs(cell[:, 0] - px) <= 1) & (np.abs(cell[:, 1] - py) <= 1)
            wk = np.exp(-np.sum((xy[near] - [px + 0.5, py + 0.5]) ** 2, axis=1) / (2 * 0.5**2))
            assert weight[py, px] == pytest.approx(wk.sum(), rel=1e-5)
            assert np.allclose(image[py, px], wk @ colours[near] / wk.sum(), rtol=1e-5)


def test_moving_camera_fills_disocclusions_and_bounds_the_density(scene):
    srt = StableRayTracer(scene, LIGHT, d_target=1.0, d_tolerance=0.5, seed=4)
    for k in range(8):
        camera = orbit(0.06 * k)  # the small sphere uncovers floor behind it as the camera turns
        image, stats = srt.frame(camera)
        assert np.isfinite(image).all()
        # no holes: every pixel gets filter weight from a visible sample of the next frame's cache
        visible = ~srt.occluded
        xy = camera.project(srt.points[visible])
        _, weight = reconstruct(xy, np.ones((len(xy), 3)), W, H)
        assert (weight > 0).all(), f"frame {k}: {(weight == 0).sum()} empty pixels"
    counts = popcount(reproject(camera.project(srt.points), srt.occluded, W, H).masks & np.uint32((1 << SUBPIXELS) - 1))
    assert counts.max() <= SUBPIXELS
    assert 0.5 <= counts.mean() <= 1.5 + 0.5  # d_target ± d_tolerance, on average


def test_cached_points_follow_a_moving_object():
    from scatterlab.stable_rt.baselines import supersample
    from scatterlab.stable_rt.scenes import glossy

    seq = glossy(frames=6)
    srt = StableRayTracer(seq.scene, seq.light, d_target=1.0, d_tolerance=1.0, seed=5, movable=seq.movable)
    added = []
    for k, camera in enumerate(seq.cameras[:4]):  # the camera is still for the first frames
        image, stats = srt.frame(camera, transforms=seq.transforms_at(k))
        added.append(stats.added)
    centre = seq.transforms_at(3)["mover"][:3, 3]
    on_mover = srt.ids == 1
    distance = np.linalg.norm(srt.points[on_mover] - centre, axis=1)
    assert on_mover.sum() > 100 and np.allclose(distance, 0.45, atol=1e-3)  # they moved with the sphere
    assert max(added[1:]) < 0.2 * added[0]  # only the uncovered strip needs new samples
    reference = supersample(seq.scene, seq.cameras[3], seq.light, spp=16, jitter=False)
    assert np.mean(np.abs(image - reference)) < 0.03 * np.mean(reference) + 2e-3


def test_martin_reprojection_keeps_one_point_per_pixel_and_settles_for_a_still_view(scene):
    from scatterlab.stable_rt.baselines import MartinReprojection

    martin = MartinReprojection(scene, LIGHT)
    camera = orbit(0.0)
    frames = [martin.frame(camera) for _ in range(5)]
    assert np.array_equal(frames[3], frames[4])  # same points, box filter over identical frames
    assert len(martin.local_points) == W * H
    moved = martin.frame(orbit(0.05))
    reference = supersample(scene, orbit(0.05), LIGHT, spp=16, jitter=False)
    assert np.isfinite(moved).all() and np.mean(np.abs(moved - reference)) < 0.1 * np.mean(reference)


def test_indirect_light_cached_per_stable_sample_converges(scene):
    """The application: one-bounce diffuse indirect light, averaged per stable sample (EMA 0.1).
    Because the samples stay put, the average is per shading point: frame-to-frame noise falls
    to about α/√(α(2−α))·√2 ≈ 0.32 of an unaveraged estimate's."""
    camera = orbit(0.0)

    def run(alpha):
        srt = StableRayTracer(scene, LIGHT, seed=6, indirect_alpha=alpha)
        return [srt.frame(camera)[0] for _ in range(20)]

    averaged, fresh = run(0.1), run(1.0)
    direct = StableRayTracer(scene, LIGHT, seed=6).frame(camera)[0]
    assert np.mean(averaged[-1]) > 1.02 * np.mean(direct)  # indirect light adds energy
    change = lambda frames: np.mean([np.mean(np.abs(b - a)) for a, b in zip(frames[-6:-1], frames[-5:])])  # noqa: E731
    assert change(averaged) < 0.45 * change(fresh)
    assert np.mean(averaged[-1]) == pytest.approx(np.mean(fresh[-1]), rel=0.05)  # same light, less noise
