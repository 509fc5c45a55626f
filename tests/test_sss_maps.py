"""Scattered-radiosity maps (paper III): against the reference renderer, view independence, VPLs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scatterlab.errors import ScatterLabError
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitLightSpec
from scatterlab.render.scenes.translucent import load_scene, preset
from scatterlab.render.sss.maps.directions import halton_directions, square_to_sphere, stratified_square
from scatterlab.render.sss.maps.options import MapsOptions

pytestmark = pytest.mark.slow

WIDTH, HEIGHT = 64, 48
#: Direct light only, as the paper: no VPLs, no bounce lights (tests that need them say so).
DIRECT = MapsOptions(vpls=0, bounce_lights=0, environment_lights=0)


def _mi():
    from scatterlab.render.backend import mitsuba

    return mitsuba()


def _maps(description, options=DIRECT, frames=32, seed=0, width=WIDTH, height=HEIGHT):
    _mi()
    from scatterlab.render.sss.maps.renderer import MapsRenderer

    renderer = MapsRenderer(description, options, width=width, height=height, seed=seed)
    for _ in range(frames):
        renderer.render_pass()
    return renderer


def _reference_passes(description, passes=24, spp=32, max_depth=None, width=WIDTH, height=HEIGHT):
    """(passes, H, W, 3) independent reference passes (probe estimator)."""
    mi = _mi()
    scene = load_scene(description, width=width, height=height, max_depth=max_depth)
    return np.array([np.asarray(mi.render(scene, spp=spp, seed=1000 + k)) for k in range(passes)])


def _blocks(image, block=8):
    h, w, c = image.shape
    return image[: h // block * block, : w // block * block].reshape(h // block, block, w // block, block, c).mean((1, 3))


# ---------------------------------------------------------------- against the reference renderer

# Discretisation budget of the maps, per 8×8 block: nearest-texel look-ups in a 256² light
# G-buffer and bilinear look-ups in 128² maps of a 5 cm object blur B over ≤ 0.4 mm, against a
# marble diffusion length 1/σtr of about 3 mm, and N = 4 samples × 32 frames per texel leave
# about 1 % noise per block: 4 % bounds both. The reference's own noise is added as 4 σ.
BLOCK_BUDGET = 0.04


@pytest.fixture(scope="module")
def marble_without_floor():
    description = preset("marble", floor=False)
    passes = _reference_passes(description)
    return description, passes


def test_converged_maps_match_the_reference_on_a_convex_object(marble_without_floor):
    description, passes = marble_without_floor
    maps = _maps(description, frames=48).image
    reference = passes.mean(axis=0)
    standard_error = _blocks(passes.std(axis=0, ddof=1) / np.sqrt(len(passes)))  # upper bound for a block mean
    ref_blocks, maps_blocks = _blocks(reference), _blocks(maps)
    lit = ref_blocks.mean(axis=2) > 0.05
    assert lit.sum() >= 8
    excess = np.abs(maps_blocks - ref_blocks) - (BLOCK_BUDGET * ref_blocks + 4 * standard_error)
    assert np.all(excess[lit] <= 0), np.max(excess[lit])
    # the whole object's light within 2 %: no energy lost or gained by the caching
    mask = reference.mean(axis=2) > 0.01
    assert maps[mask].sum() / reference[mask].sum() == pytest.approx(1.0, abs=0.02)


def test_the_maps_miss_the_floors_light_unless_bounce_lights_bring_it():
    """The paper's known deficit (its Fig. 8, "missing interreflections"), bounded.

    The reference continues paths from the point of incidence, so the floor lights the sphere
    from below; the paper's maps carry direct light only and are darker by the floor's share.
    Bounce lights gather it: with them the object is within 5 % (4 directions per frame, 24
    frames: about 2 % noise, plus the light the floor receives from the object itself, which
    they do not carry).
    """
    description = preset("marble", floor=True)
    reference = _reference_passes(description, passes=16).mean(axis=0)
    direct = _maps(description, frames=24).image
    bounced = _maps(description, replace(DIRECT, bounce_lights=4), frames=24).image
    sphere = _sphere_mask(description)
    ratio_direct = direct[sphere].sum() / reference[sphere].sum()
    ratio_bounced = bounced[sphere].sum() / reference[sphere].sum()
    assert 0.6 < ratio_direct < 0.95  # the deficit exists and is of the floor's order (albedo 0.5)
    assert ratio_bounced == pytest.approx(1.0, abs=0.05)


def test_cavity_layers_carry_the_light_a_concave_object_sends_to_itself():
    """The candle's inner walls light each other (an integrating cavity of white grapefruit juice).

    The reference continues paths inside the cavity; the maps' outermost captures never see it
    (≈ 58 % of the light), and one cavity layer per bounce direction brings most of it back: the
    radiosity then builds up over frames like progressive radiosity, from below, so it must
    approach the reference without passing it.
    """
    description = preset("candle", floor=False, environment=EnvironmentSpec())
    reference = _reference_passes(description, passes=16).mean(axis=0)
    mask = reference.mean(axis=2) > 0.05
    ratios = []
    for layers in (0, 1):
        options = MapsOptions(vpls=0, environment_lights=0, bounce_lights=4, cavity_layers=layers)
        ratios.append(_maps(description, options, frames=32).image[mask].sum() / reference[mask].sum())
    assert ratios[0] < 0.65
    assert 0.8 < ratios[1] < 1.02


def _seen(description, **changes):
    """Pixels whose centre sees any surface of the scene ``description`` with ``changes``."""
    mi = _mi()
    scene = load_scene(replace(description, **changes), width=WIDTH, height=HEIGHT)
    y, x = np.mgrid[0:HEIGHT, 0:WIDTH]
    film = mi.Point2f(((x + 0.5) / WIDTH).ravel(), ((y + 0.5) / HEIGHT).ravel())
    ray, _ = scene.sensors()[0].sample_ray(0.0, 0.0, film, mi.Point2f(0.5, 0.5))
    return np.array(scene.ray_intersect(ray).is_valid()).reshape(HEIGHT, WIDTH)


def _sphere_mask(description):
    return _seen(description, floor=False)


def _floor_mask(description):
    """Floor pixels at least two pixels from the object's silhouette (antialiased edges excluded)."""
    from scipy.ndimage import binary_dilation

    return _seen(description, floor=True) & ~binary_dilation(_seen(description, floor=False), iterations=2)


def test_a_point_light_inside_the_candle_matches_the_references_direct_light():
    """Cube-map G-buffer and stereographic look-up (Eq. 13–14) with their exact density: the
    light through the holder's wall equals the reference's direct term (paths of two vertices)."""
    description = preset("candle", floor=False, environment=EnvironmentSpec())
    reference_passes = _reference_passes(description, passes=16, max_depth=2)
    reference = reference_passes.mean(axis=0)
    maps = _maps(description, frames=24).image
    mask = reference.mean(axis=2) > 0.05
    assert mask.sum() > 200
    assert maps[mask].sum() / reference[mask].sum() == pytest.approx(1.0, abs=0.03)
    assert np.abs(_blocks(maps) - _blocks(reference)).max() < 0.08 * reference[mask].mean()


def test_directional_lights_drawn_from_a_sky_converge_to_its_light():
    """Paper III, Fig. 15, made progressive: fresh directions per frame, E_k = L/(count·pdf)."""
    description = preset("marble", floor=False, light=OrbitLightSpec("none"), environment=EnvironmentSpec(radiance=1.0))
    reference = _reference_passes(description, passes=16).mean(axis=0)
    maps = _maps(description, replace(DIRECT, environment_lights=8), frames=48).image
    mask = reference.mean(axis=2) > 0.05
    assert mask.sum() > 300
    assert maps[mask].sum() / reference[mask].sum() == pytest.approx(1.0, abs=0.04)
    # and the sky itself, seen past the object (two pixels clear of its antialiased edge), is the sky
    from scipy.ndimage import binary_dilation

    np.testing.assert_allclose(maps[~binary_dilation(_sphere_mask(description), iterations=2)], 1.0, rtol=1e-5)


def test_ketchup_shows_no_colour_shift():
    """σtr differs by more than 10× between ketchup's bands; each band keeps its own samples."""
    description = preset("ketchup", floor=False)
    reference = _reference_passes(description, passes=16).mean(axis=0)
    maps = _maps(description, frames=32).image
    mask = reference.mean(axis=2) > 0.01
    ref_rgb, maps_rgb = reference[mask].mean(axis=0), maps[mask].mean(axis=0)
    assert ref_rgb[0] > 2 * ref_rgb[2]  # ketchup is red
    np.testing.assert_allclose(maps_rgb, ref_rgb, rtol=0.05)
    np.testing.assert_allclose(maps_rgb / maps_rgb.sum(), ref_rgb / ref_rgb.sum(), atol=0.01)


# ---------------------------------------------------------------- view independence

def test_moving_the_camera_keeps_the_maps_and_the_image_keeps_converging(marble_without_floor):
    description, _ = marble_without_floor
    renderer = _maps(description, frames=12)
    before, frames = renderer.radiosity_maps(), renderer.maps.frames
    moved = replace(description, camera=replace(description.camera, azimuth_deg=70.0, elevation_deg=35.0))
    assert renderer.update(moved) == "maps"
    renderer.render_pass()
    np.testing.assert_array_equal(renderer.radiosity_maps()[..., 0] > 0, before[..., 0] > 0)
    assert renderer.maps.frames == frames + 1  # the new frame adds to the cached maps
    one_frame = renderer.image
    for _ in range(23):
        renderer.render_pass()
    later = renderer.image
    truth = _reference_passes(moved, passes=16).mean(axis=0)
    fresh = _maps(moved, frames=1).image
    error = lambda image: float(np.sqrt(np.mean((image - truth) ** 2)))  # noqa: E731
    # the cached maps carry over: one frame after the move beats a fresh renderer's first frame ...
    assert error(one_frame) < 0.8 * error(fresh)
    # ... and the image goes on converging
    assert error(later) < error(one_frame)


def test_the_cached_radiosity_does_not_depend_on_the_camera(marble_without_floor):
    description, _ = marble_without_floor
    a = _maps(description, frames=3, seed=5)
    b = _maps(replace(description, camera=replace(description.camera, azimuth_deg=-120.0, fov_deg=50.0)), frames=3, seed=5)
    np.testing.assert_array_equal(a.radiosity_maps(), b.radiosity_maps())


def test_a_light_or_material_change_restarts_the_maps(marble_without_floor):
    description, _ = marble_without_floor
    renderer = _maps(description, frames=2)
    assert renderer.update(replace(description, light=replace(description.light, azimuth_deg=-30.0))) == "none"
    assert renderer.maps.frames == 0


# ---------------------------------------------------------------- deforming objects and VPLs

def test_vpls_move_continuously_with_a_deforming_blob():
    description = preset("blob")
    renderer = _maps(description, MapsOptions(vpls=64, bounce_lights=0), frames=1)
    first = renderer.vpls.positions_np.copy()
    assert renderer.update(replace(description, time_s=1 / 30)) == "scene"
    renderer.render_pass()
    second = renderer.vpls.positions_np
    assert len(first) == len(second) == 64
    # no VPL moves much faster than the fastest lobe (a neck between merging lobes may, a little)
    from scatterlab.geometry.solids import BLOB_LOBES

    speed = np.max(np.linalg.norm(BLOB_LOBES[:, 3:6], axis=1) * 2 * np.pi / BLOB_LOBES[:, 6]) * description.size_m
    assert np.max(np.linalg.norm(second - first, axis=1)) < 3 * speed / 30
    # a fresh placement at the same time is identical: the directions are fixed
    again = _maps(replace(description, time_s=1 / 30), MapsOptions(vpls=64, bounce_lights=0), frames=1)
    np.testing.assert_allclose(again.vpls.positions_np, second, atol=1e-7)


def test_the_candle_lights_the_floor_through_vpls_and_not_at_zero_albedo():
    options = MapsOptions(vpls=64, bounce_lights=0, environment_lights=0)
    candle = preset("candle", environment=EnvironmentSpec())
    lit = _maps(candle, options, frames=4).image
    dark = _maps(replace(candle, albedo_scale=0.0), options, frames=4).image
    without = _maps(candle, replace(options, vpls=0), frames=4).image
    floor = _floor_mask(candle)
    assert floor.sum() > 500
    assert without[floor].max() == 0.0  # the holder blocks the flame: the floor sees it only through the wax
    assert lit[floor].mean() > 0.005
    assert dark.max() == 0.0  # no scattering: no light leaves the holder at all


def test_vpls_are_placed_on_backlit_surfaces_only_for_a_light_inside():
    renderer = _maps(preset("candle"), MapsOptions(vpls=128, bounce_lights=0), frames=1)
    from scatterlab.render.sss.maps.views import rays_from

    light = renderer.main_light.view.position
    points, normals = renderer.vpls.positions_np, renderer.vpls.normals_np
    start = points + normals * 1e-6
    rays = rays_from(start, light - start)
    rays.maxt = 1 - 1e-4
    assert renderer.vpls.count > 40
    assert np.all(np.array(renderer.scene.ray_test(rays)))  # the flame sees none of them


# ---------------------------------------------------------------- parts

def test_halton_and_stratified_directions_are_unit_and_spread():
    for directions in (halton_directions(256), halton_directions(256, seed=3),
                       square_to_sphere(stratified_square(256, 7))):
        np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0, atol=1e-12)
        assert np.linalg.norm(directions.mean(axis=0)) < 0.05  # equal-area: no hemisphere favoured
    np.testing.assert_array_equal(halton_directions(16, seed=3), halton_directions(16, seed=3))


def test_the_map_filter_keeps_a_constant_and_smooths_noise(marble_without_floor):
    description, _ = marble_without_floor
    renderer = _maps(description, frames=1)
    mi = _mi()
    maps = renderer.maps
    valid = np.array(maps.valid)
    constant = mi.Color3f(*(np.where(valid, 2.0, 0.0).astype(np.float32) for _ in range(3)))
    filtered = np.array(maps.filtered(constant, 1, renderer.lookup.bias.numpy()[0]))
    np.testing.assert_allclose(filtered.reshape(3, -1)[:, valid], 2.0, rtol=1e-6)
    noisy = maps.latest
    assert np.array(maps.filtered(noisy, 2, 1e-3)).reshape(3, -1)[:, valid].std() < np.array(noisy).reshape(3, -1)[:, valid].std()


def test_maps_options_are_checked():
    with pytest.raises(ScatterLabError, match="maps.maps"):
        MapsOptions(maps=0)
    with pytest.raises(ScatterLabError, match="integer"):
        MapsOptions(samples=2.5)
    with pytest.raises(ScatterLabError, match="bias_texels"):
        MapsOptions(bias_texels=-1.0)


def test_the_maps_refuse_area_lights():
    _mi()
    from scatterlab.render.sss.maps.renderer import MapsRenderer

    with pytest.raises(ScatterLabError, match="area"):
        MapsRenderer(preset("marble", light=OrbitLightSpec("area")), DIRECT, width=8, height=6)
