"""Mirror-probe unwrapping against ground truth: Mitsuba renders a chrome ball in a known environment
through a pinhole camera at close range, and the unwrapped map must give the environment back."""

from __future__ import annotations

import numpy as np
import pytest

from scatterlab.capture.probe import (MirrorBall, level_camera, map_directions, merge_views, metal_index, solid_angles, unwrap)
from scatterlab.geometry.camera import PinholeCamera

pytestmark = pytest.mark.slow

MAP_WIDTH = 256
SIZE, FOCAL = 400, 900.0
RADIUS = 0.025


def _environment() -> np.ndarray:
    """A sky gradient and three coloured lamps, in the map's own frame (y up)."""
    d = map_directions(MAP_WIDTH)
    env = 0.3 + 0.7 * np.clip(d[..., 1:2], 0, 1) * np.array([0.6, 0.8, 1.0])
    for centre, colour in (((0.5, 0.3, 0.8), (4, 1, 0.5)), ((-0.7, 0.1, -0.7), (0.5, 3, 0.5)),
                           ((0.2, -0.4, 0.9), (1, 1, 5)), ((0.0, 0.6, -0.8), (2, 2, 2))):
        c = np.array(centre) / np.linalg.norm(centre)
        env = env + np.exp((d @ c - 1) / 0.05)[..., None] * np.array(colour)  # lamps ~25° wide
    return env.astype(np.float32)


@pytest.fixture(scope="module")
def environment(tmp_path_factory):
    from scatterlab.exr import write_exr

    env = _environment()
    return env, write_exr(tmp_path_factory.mktemp("probe") / "truth.exr", env)


def _render(path, eye, forward, up, ball_centre, env_to_world):
    from scatterlab.render.plugins import register

    mi = register()
    chrome = metal_index("chrome")
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "perspective", "fov": float(np.degrees(2 * np.arctan(SIZE / 2 / FOCAL))), "fov_axis": "x",
                   "to_world": mi.ScalarTransform4f().look_at(origin=list(eye), target=list(np.add(eye, forward)),
                                                              up=list(up)),
                   "film": {"type": "hdrfilm", "width": SIZE, "height": SIZE, "rfilter": {"type": "box"},
                            "pixel_format": "rgb"}},
        "ball": {"type": "sphere", "center": list(ball_centre), "radius": RADIUS,
                 "bsdf": {"type": "conductor", "eta": {"type": "rgb", "value": chrome.real.tolist()},
                          "k": {"type": "rgb", "value": chrome.imag.tolist()}}},
        "env": {"type": "envmap", "filename": str(path), "to_world": mi.ScalarTransform4f(env_to_world)},
    })
    return np.asarray(mi.render(scene, spp=64, seed=1))


def _errors(unwrapped, env, min_weight=0.5):  # where the ball is seen at < 60° from its normal
    sa = solid_angles(MAP_WIDTH)
    valid = unwrapped.weight > min_weight
    integral = (unwrapped.image[valid] * sa[valid, None]).sum(0) / (env[valid] * sa[valid, None]).sum(0) - 1
    pixel = float(np.abs(unwrapped.image - env)[valid].mean() / env[valid].mean())
    blocks = []  # 8 × 4 regions of the map, solid-angle weighted means where mostly valid
    h, w = env.shape[:2]
    for r in range(4):
        for c in range(8):
            cell = (slice(r * h // 4, (r + 1) * h // 4), slice(c * w // 8, (c + 1) * w // 8))
            m, a = valid[cell], sa[cell]
            if (a * m).sum() > 0.9 * a.sum():
                got = (unwrapped.image[cell][m] * a[m, None]).sum(0)
                want = (env[cell][m] * a[m, None]).sum(0)
                blocks.append(np.abs(got / want - 1).max())
    return integral, pixel, np.array(blocks)


def test_a_close_chrome_ball_unwraps_to_its_environment(environment):
    env, path = environment
    distance = 6 * RADIUS  # close range: the view direction varies by ±10° over the ball
    camera_to_map = np.diag([-1.0, -1.0, 1.0, 1.0])  # the map frame of an unposed probe (see probe.py)
    photo = _render(path, (0, 0, 0), (0, 0, 1), (0, -1, 0), (0, 0, distance), camera_to_map)
    camera = PinholeCamera(FOCAL, (SIZE / 2, SIZE / 2), SIZE, SIZE)  # a centred principal point (pixel centres at +½, as Mitsuba's film)
    radius_px = FOCAL * RADIUS / np.sqrt(distance**2 - RADIUS**2)
    ball = MirrorBall.from_image(camera, camera.principal_px, radius_px, distance, RADIUS)
    results = {model: _errors(unwrap(photo, camera, ball, width=MAP_WIDTH, model=model), env)
               for model in ("exact", "pinhole", "orthographic")}
    integral, pixel, blocks = results["exact"]
    assert np.all(np.abs(integral) < 0.005) and blocks.size >= 16 and np.all(blocks < 0.03), results["exact"]
    assert pixel < 0.006
    # at close range the view direction varies over the ball: both approximations err by ~4 % per pixel
    assert results["orthographic"][1] > 5 * pixel and results["pinhole"][1] > 5 * pixel


def test_two_posed_views_merge_in_world_space(environment):
    env, path = environment
    distance = 10 * RADIUS
    world_to_map = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])  # ScatterLab's z-up world (probe.py)
    env_to_world = np.eye(4)
    env_to_world[:3, :3] = world_to_map.T
    camera = PinholeCamera(FOCAL, (SIZE / 2, SIZE / 2), SIZE, SIZE)  # a centred principal point (pixel centres at +½, as Mitsuba's film)
    radius_px = FOCAL * RADIUS / np.sqrt(distance**2 - RADIUS**2)
    views = []
    for eye, forward in (((0, -distance, 0), (0, 1, 0)), ((distance, 0, 0), (-1, 0, 0))):
        camera_to_world = level_camera(np.array(forward, float))  # columns: x right, y down, z forward
        photo = _render(path, eye, forward, (0, 0, 1), (0, 0, 0), env_to_world)
        ball = MirrorBall(tuple(camera_to_world.T @ -np.array(eye, float)), RADIUS, (*camera.principal_px, radius_px))
        views.append(unwrap(photo, camera, ball, width=MAP_WIDTH, camera_to_world=camera_to_world))
    merged = merge_views(views)
    sa = solid_angles(MAP_WIDTH)
    coverage = [float((sa * (v.weight > 0.5)).sum()) for v in (*views, merged)]
    assert coverage[2] > 1.2 * max(coverage[:2])  # the second view fills the first one's blind spot
    integral, pixel, blocks = _errors(merged, env)
    assert np.all(np.abs(integral) < 0.01) and np.all(blocks < 0.03) and pixel < 0.01, (integral, pixel, blocks)
