"""Adaptive sampling (``render.adaptive``) and passes over chosen pixels (``render.pixel_passes``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.render.adaptive import MAX_PERIOD, TILE, AdaptiveRenderer, plan_from_pilot, srgb_slope
from scatterlab.render.backend import choose_variant, mitsuba
from scatterlab.render.pixel_passes import filter_margin, render_pixel_sums

Z_LIMIT = 3.0


# ---- the plan: numpy only -------------------------------------------------------------------------------

def pilot_with_noise(tile_noise: np.ndarray, level: float = 0.5, stride: int = 4):
    """Two sub-passes whose pilot pixels differ by exactly ±σ/√2 about ``level`` (a sample standard deviation of
    exactly σ = tile_noise[tile] · level), on the pilot grid of an image of tile_noise.shape · TILE pixels."""
    shape = (tile_noise.shape[0] * TILE, tile_noise.shape[1] * TILE)
    rows, columns = np.arange(stride // 2, shape[0], stride), np.arange(stride // 2, shape[1], stride)
    sigma = tile_noise[rows[:, None] // TILE, columns[None, :] // TILE] * level
    spread = np.stack([sigma, -sigma]) / np.sqrt(2.0)
    return level + np.repeat(spread[..., None], 3, axis=-1), rows, columns, shape


def test_a_uniformly_noisy_image_is_sampled_uniformly():
    values, rows, columns, shape = pilot_with_noise(np.full((4, 5), 0.3))
    plan = plan_from_pilot(values, rows, columns, shape)
    assert np.all(plan.periods == 1) and plan.relative_cost() == pytest.approx(1.0)


def test_periods_grow_as_the_noise_squared_and_the_noisy_tiles_neighbours_share_them():
    """Equal visible error needs samples ∝ noise²: a tile 2× less noisy than the noisiest gets
    every 4th pass, 4× less every 16th; the noisiest tile's 3×3 neighbourhood gets every pass."""
    noise = np.full((8, 8), 0.25)
    noise[1, 1] = 1.0
    noise[6, 6] = 0.5
    values, rows, columns, shape = pilot_with_noise(noise)
    # the same level everywhere, so the sRGB slope scales every tile's noise alike
    periods = plan_from_pilot(values, rows, columns, shape).periods
    assert np.all(periods[0:3, 0:3] == 1)
    assert np.all(periods[5:8, 5:8] == 4)
    assert periods[4, 0] == MAX_PERIOD and periods[0, 7] == MAX_PERIOD and periods[3, 3] == MAX_PERIOD


def test_noise_counts_as_the_display_shows_it():
    """The same linear noise is 2.7× as visible at 0.05 as at 0.5 (the sRGB slope), and invisible where the
    display clips."""
    assert srgb_slope(np.array([0.001, 0.05, 0.5, 1.0, 3.0])) == pytest.approx(
        [12.92, 1.055 / 2.4 * 0.05 ** (-1.4 / 2.4), 1.055 / 2.4 * 0.5 ** (-1.4 / 2.4), 0.0, 0.0])
    noise = np.full((2, 4), 0.2)
    values, rows, columns, shape = pilot_with_noise(noise)
    values[:, :, 8:] = 0.5 + (values[:, :, 8:] - 0.5) * 10  # the right half: ten times the linear noise …
    values[:, :, 8:] += 2.0  # … on a level the display clips
    periods = plan_from_pilot(values, rows, columns, shape).periods
    assert np.all(periods[:, :1] == 1) and np.all(periods[:, 3:] == MAX_PERIOD)


def test_one_firefly_in_the_pilot_does_not_make_its_tile_noisy():
    noise = np.full((4, 4), 0.2)
    values, rows, columns, shape = pilot_with_noise(noise)
    values[0, 5, 5] += 50.0  # one pilot pixel of one sub-pass in tile (1, 1)
    assert np.all(plan_from_pilot(values, rows, columns, shape).periods == 1)


def test_every_tile_is_in_the_first_pass_and_then_once_in_each_of_its_periods():
    noise = np.random.default_rng(3).uniform(0.05, 1.0, (6, 9))
    values, rows, columns, shape = pilot_with_noise(noise)
    plan = plan_from_pilot(values, rows, columns, shape)
    assert plan.pixels_in_pass(0).all() and plan.pixels_in_pass(0).shape == shape
    counts = np.zeros(shape, dtype=int)
    for index in range(1, MAX_PERIOD + 1):
        counts += plan.pixels_in_pass(index)
    per_pixel_period = np.repeat(np.repeat(plan.periods, TILE, axis=0), TILE, axis=1)
    assert np.array_equal(counts, MAX_PERIOD // per_pixel_period)
    # the phases spread a period's tiles over its passes: no pass holds all the tiles of a long period
    long = plan.periods == MAX_PERIOD
    if long.sum() >= 4:
        shares = [((plan.phases + k) % plan.periods == 0)[long].mean() for k in range(1, MAX_PERIOD + 1)]
        assert max(shares) < 0.75


def test_an_image_without_noise_and_a_tile_without_pilot_pixels_are_sampled_in_every_pass():
    values, rows, columns, shape = pilot_with_noise(np.zeros((3, 3)))
    assert np.all(plan_from_pilot(values, rows, columns, shape).periods == 1)
    noise = np.full((3, 4), 0.25)
    noise[0, 0] = 1.0
    values, rows, columns, (height, width) = pilot_with_noise(noise)
    # one more image row: a fourth row of tiles that no pilot row reaches, judged noisy (as are its neighbours)
    periods = plan_from_pilot(values, rows, columns, (height + 1, width)).periods
    assert periods.shape == (4, 4) and np.all(periods[2:] == 1)
    assert np.all(periods[:2, :2] == 1) and periods[0, 3] == MAX_PERIOD


def test_bad_pilots_and_periods_are_refused():
    values, rows, columns, shape = pilot_with_noise(np.full((2, 2), 0.2))
    with pytest.raises(ScatterLabError, match="two sub-passes"):
        plan_from_pilot(values[:1], rows, columns, shape)
    with pytest.raises(ScatterLabError, match="do not match"):
        plan_from_pilot(values, rows[:-1], columns, shape)
    with pytest.raises(ScatterLabError, match="power of two"):
        plan_from_pilot(values, rows, columns, shape, max_period=12)


# ---- renders ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def mi():
    choose_variant()
    return mitsuba()


def small_scene(mi, integrator: str = "path", rfilter: str = "box", width: int = 48, height: int = 32):
    """A diffuse sphere under an area light and a grey sky: sharp silhouettes, soft shadows, cheap."""
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene", "integrator": {"type": integrator, "max_depth": 6},
        "sensor": {"type": "perspective", "fov": 40,
                   "to_world": T().look_at(origin=[0, -4, 1.5], target=[0, 0, 0.4], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": rfilter}},
                   "sampler": {"type": "independent"}},
        "ball": {"type": "sphere", "center": [0, 0, 0.6], "radius": 0.6,
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.4, 0.2]}}},
        "floor": {"type": "rectangle", "to_world": T().scale(3), "bsdf": {"type": "diffuse"}},
        "light": {"type": "rectangle", "to_world": T().look_at(origin=[1.5, -1, 3], target=[0, 0, 0], up=[0, 0, 1])
                  .scale(0.3), "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 20.0}}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.2}},
    })


def region_pass_means(images: list, regions: list) -> np.ndarray:
    return np.array([[image[region].mean(axis=0) for region in regions] for image in images])


def z_scores(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the difference of per-pass means; the sky seen directly has no variance at all, so the standard
    error has a float32 rounding floor (10⁻⁶ of the mean) instead of none."""
    se2 = a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b)
    return np.abs(a.mean(axis=0) - b.mean(axis=0)) / np.sqrt(se2 + (1e-6 * np.abs(a.mean(axis=0))) ** 2 + 1e-30)


def test_the_filter_margin_is_the_filters_reach(mi):
    assert filter_margin(small_scene(mi, rfilter="box")) == 0
    assert filter_margin(small_scene(mi, rfilter="gaussian")) == 2  # Mitsuba's Gaussian: radius 4σ = 2 pixels


@pytest.mark.parametrize("rfilter", ["box", "gaussian"])
def test_a_pass_over_listed_pixels_is_distributed_as_mi_render_there(mi, rfilter):
    """Listed pixels with their filter's margin listed too: the same estimate as a full pass, checked per
    region and channel (silhouette, shadow, sky) over 24 independent passes of each; unlisted pixels
    receive no weight (box) or only the margin's splats."""
    width, height = 48, 32
    scene = small_scene(mi, rfilter=rfilter, width=width, height=height)
    inside = np.zeros((height, width), bool)
    inside[4:28, 8:40] = True
    margin = filter_margin(scene)
    listed = np.zeros_like(inside)
    listed[4 - margin:28 + margin, 8 - margin:40 + margin] = True
    regions = [inside & (np.arange(width) < 24)[None, :], inside & (np.arange(width) >= 24)[None, :],
               np.zeros_like(inside)]
    regions[2][4:8, 8:40] = True  # the sky above the ball
    ours, theirs = [], []
    for k in range(24):
        sums = render_pixel_sums(scene, np.flatnonzero(listed), spp=4, seed=k)
        assert np.all(sums[..., 3][inside] > 0)
        if margin == 0:
            assert np.all(sums[~listed] == 0)
        ours.append(sums[..., :3] / np.maximum(sums[..., 3:], 1e-30))
        theirs.append(np.asarray(mi.render(scene, spp=4, seed=1000 + k)))
    z = z_scores(region_pass_means(ours, regions), region_pass_means(theirs, regions))
    assert np.all(z < Z_LIMIT), np.round(z, 2)


def test_the_pass_kernel_compiles_once_for_any_number_of_pixels(mi):
    """Neither the pixel count nor the seed is written into the kernel (a recompilation costs ~1 s a pass)."""
    import drjit as dr

    scene = small_scene(mi)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        kernels = []
        for count, seed, spp in ((100, 0, 4), (37, 1, 4), (555, 2, 2), (1000, 3, 8)):
            dr.kernel_history()  # clears it
            render_pixel_sums(scene, np.arange(count), spp=spp, seed=seed)
            kernels.append(sorted(k["hash"] for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT))
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert kernels[0] and all(hashes == kernels[0] for hashes in kernels), kernels


def test_pixel_passes_refuse_bad_pixels_and_non_sampling_integrators(mi):
    scene = small_scene(mi, width=8, height=8)
    with pytest.raises(ScatterLabError, match="outside the 8×8 film"):
        render_pixel_sums(scene, [64], spp=1, seed=0)
    assert np.all(render_pixel_sums(scene, [], spp=1, seed=0) == 0)
    with pytest.raises(ScatterLabError, match="sampling integrator"):
        AdaptiveRenderer(small_scene(mi, integrator="ptracer", width=8, height=8))


def test_the_adaptive_image_agrees_with_a_uniform_one_where_it_samples_less(mi):
    """Unbiased: independent adaptive renders (their own pilots, Gaussian filter) agree per channel with
    uniform ones within z < 3, over the tiles sampled least and over those sampled most."""
    scene = small_scene(mi, rfilter="gaussian", width=64, height=48)
    adaptive, uniform, plans = [], [], []
    for k in range(12):
        renderer = AdaptiveRenderer(scene, spp_per_pass=4, seed=100 * k, max_period=4)
        result = renderer.run(spp=32, progress=False)
        adaptive.append(result.image)
        plans.append(result.spp_map)
        uniform.append(np.asarray(mi.render(scene, spp=16, seed=50_000 + k)))
    spp = np.mean(plans, axis=0)
    assert spp.min() < spp.max()  # the plan did adapt
    assert all(p.max() == 32 for p in plans)
    regions = [spp <= np.quantile(spp, 0.25), spp >= spp.max() - 1e-9]
    z = z_scores(region_pass_means(adaptive, regions), region_pass_means(uniform, regions))
    assert np.all(z < Z_LIMIT), np.round(z, 2)


def test_the_adaptive_renderer_counts_samples_per_pixel_and_stops_like_the_progressive_one(mi):
    scene = small_scene(mi, width=64, height=48)
    renderer = AdaptiveRenderer(scene, spp_per_pass=2, seed=7)
    assert renderer.spp_map is None
    result = renderer.run(spp=16, progress=False)
    assert result.spp == 16 and result.passes == 8 and not result.interrupted
    assert result.spp_map.max() == 16 and result.spp_map.min() >= 2
    assert np.isfinite(result.image).all() and result.image.dtype == np.float32
    passes = sum(renderer.plan.pixels_in_pass(k).astype(int) for k in range(8))
    assert np.array_equal(result.spp_map, 2 * passes)
    assert result.samples == int(result.spp_map.sum())
    renderer.reset()
    assert renderer.spp_map is None and renderer.plan is None
    timed = AdaptiveRenderer(scene, spp_per_pass=2).run(time_limit_s=0.5, progress=False)
    assert timed.spp >= 2 and timed.seconds < 5


def test_render_adaptive_from_the_cli(cli, tmp_path):
    out = tmp_path / "juice.exr"
    code, stdout, stderr = cli("render", "juice", "--adaptive", "--spp", "8", "--width", "40", "--height", "30",
                               "--out", str(out), "--quiet", "--json")
    assert code == 0, stderr
    assert out.exists() and "noisiest tiles" in stderr
    summary = json.loads(stdout)
    assert summary["spp"] == 8 and 4 <= summary["spp_min"] <= 8
