"""Next-event estimation through refraction chains (``volpath_mnee``): geometry and unbiasedness."""

import numpy as np
import pytest
from render_helpers import mean_and_standard_error
from scipy.optimize import brentq

from scatterlab import ScatterLabError
from scatterlab.render.plugins import register as mitsuba
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene

pytestmark = pytest.mark.slow
WIDTH, HEIGHT = 48, 36
#: Region means of independent passes are compared at this many combined standard errors
#: (12 comparisons per test: a false alarm at 4σ has probability ≈ 1e-3).
Z_LIMIT = 4.0


@pytest.fixture(scope="module")
def mi():
    return mitsuba()


def _interaction(mi, points: np.ndarray):
    import drjit as dr

    ref = dr.zeros(mi.Interaction3f, len(points))
    ref.p = mi.Point3f(*(points[:, k].astype(np.float32) for k in range(3)))
    ref.time = 0.0
    return ref


def _slab_scene(mi, eta: float):
    """A glass slab z ∈ [−1, 0] (flat faces) under a 0.4 m square light facing down at z = 0.5."""
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "slab": {"type": "cube", "to_world": T().translate([0, 0, -1]).scale([2, 2, 1]),
                 "bsdf": {"type": "dielectric", "int_ior": eta, "ext_ior": 1.0}},
        "light": {"type": "rectangle", "to_world": T().translate([0.3, 0.1, 0.5]).rotate([1, 0, 0], 180).scale(0.2),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 1.0}}},
    })


def test_the_solver_finds_the_snell_path_through_a_flat_interface(mi):
    """From points under a flat interface to points on a light above it, the solved chain
    refracts where Snell's law puts the crossing (found independently by root finding)."""
    import drjit as dr

    from scatterlab.render.integrators.chains import RELATIVE_TOLERANCE, seed_direction, solve_chain

    eta = 1.5
    scene = _slab_scene(mi, eta)
    rng = np.random.default_rng(3)
    n = 64
    x0 = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.4, -0.05, n)])
    y = np.column_stack([0.3 + rng.uniform(-0.19, 0.19, n), 0.1 + rng.uniform(-0.19, 0.19, n), np.full(n, 0.5)])
    ref = _interaction(mi, x0)
    target = mi.Point3f(*(y[:, k].astype(np.float32) for k in range(3)))
    normal = mi.Vector3f(0, 0, -1)
    emitter = scene.shapes()[[s.id() for s in scene.shapes()].index("light")].emitter()
    seed, _ = seed_direction(scene, ref, target, normal, 4, mi.Bool(True))
    solution = solve_chain(scene, ref, seed, target, normal, mi.EmitterPtr(emitter), dr.zeros(mi.MediumPtr, n),
                           mi.Bool(True), mi.Float(dr.inf), 4, 8, mi.Bool(True))
    assert np.asarray(solution.found).all()
    direction = np.asarray(solution.direction).T
    crossing = x0 + direction * (-x0[:, 2:3] / direction[:, 2:3])  # where the solved chain meets z = 0
    # Newton stops within RELATIVE_TOLERANCE·|y − x₀| of y; the crossing moves less than the landing point
    tolerance = RELATIVE_TOLERANCE * np.linalg.norm(y - x0, axis=1)

    for k in range(n):
        horizontal = y[k, :2] - x0[k, :2]
        distance, depth, height = np.linalg.norm(horizontal), -x0[k, 2], y[k, 2]
        # Snell: η sin θ_glass = sin θ_air along the horizontal offset s of the crossing
        s = brentq(lambda s: eta * s / np.hypot(s, depth) - (distance - s) / np.hypot(distance - s, height),
                   0.0, distance)
        expected = x0[k, :2] + s * horizontal / distance
        assert np.linalg.norm(crossing[k, :2] - expected) < tolerance[k], k
    landed = np.asarray(solution.chain.end.p).T
    assert (np.linalg.norm(landed - y, axis=1) < tolerance).all()


def test_a_solve_whose_first_chain_misses_the_target_plane_traces_once(mi):
    """A seed whose chain leaves away from the light's plane has no Newton step to halve: the solve stops after
    that one trace (it used to retrace the same chain four more times), and a seed merely off target still
    iterates to the chain."""
    import drjit as dr

    from scatterlab.render.integrators.chains import seed_direction, solve_chain

    scene = _slab_scene(mi, 1.5)
    n = 16
    rng = np.random.default_rng(11)
    x0 = np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-0.2, 0.2, n), np.full(n, -0.2)])
    y = np.column_stack([np.full(n, 0.3), np.full(n, 0.1), np.full(n, 0.5)])
    ref = _interaction(mi, x0)
    target = mi.Point3f(*(y[:, k].astype(np.float32) for k in range(3)))
    normal = mi.Vector3f(0, 0, -1)
    emitter = mi.EmitterPtr(scene.shapes()[[s.id() for s in scene.shapes()].index("light")].emitter())

    def solve(seed):
        return solve_chain(scene, ref, seed, target, normal, emitter, dr.zeros(mi.MediumPtr, n), mi.Bool(True),
                           mi.Float(dr.inf), 4, 8, mi.Bool(True))

    away = solve(dr.normalize(mi.Vector3f(0.1, 0.0, -1.0)))  # downwards, away from the interface and the light
    assert not np.asarray(away.found).any()
    assert (np.asarray(away.traces) == 1).all()
    seed, _ = seed_direction(scene, ref, target, normal, 4, mi.Bool(True))
    off = solve(dr.normalize(seed + mi.Vector3f(0.05, -0.05, 0.0)))
    assert np.asarray(off.found).all()
    assert (np.asarray(off.traces) > 1).all()


def test_chain_jacobian_matches_finite_differences_through_the_curved_glass(mi):
    """∂y/∂ω₀ from ray differentials (smooth normals of the glass wall included) against
    central differences of traced chains; their truncation error is O(h²·curvature)."""
    import drjit as dr

    from scatterlab.render.integrators.chains import trace_chain

    scene = load_scene(LiquidGlassScene(), width=8, height=6)
    juice = next(s for s in scene.shapes() if s.id() == "liquid_air").interior_medium()
    rng = np.random.default_rng(5)
    n = 60_000
    radius, angle = 0.026 * np.sqrt(rng.random(n)), 2 * np.pi * rng.random(n)
    points = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), rng.uniform(0.01, 0.069, n)])
    ref = _interaction(mi, points)
    u = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
    direction = mi.warp.square_to_uniform_sphere(u)
    medium = mi.MediumPtr(juice)
    trace = lambda d: trace_chain(scene, ref, d, medium, mi.Bool(True), mi.Float(dr.inf), 4, mi.Bool(True))  # noqa: E731
    centre = trace(direction)
    e1, _ = mi.coordinate_system(direction)
    h = 2e-4
    plus, minus = trace(dr.normalize(direction + h * e1)), trace(dr.normalize(direction - h * e1))
    ok = np.asarray(centre.landed & plus.landed & minus.landed)
    assert ok.sum() > 200  # the light is seen through the glass from many of these points
    numeric = (np.asarray(plus.end.p) - np.asarray(minus.end.p)) / (2 * h)
    analytic = np.asarray(centre.dPa)
    error = np.linalg.norm(numeric - analytic, axis=0)[ok] / np.linalg.norm(analytic, axis=0)[ok]
    assert np.median(error) < 3e-3 and np.quantile(error, 0.9) < 2e-2


def _region_means(mi, scene, masks, *, passes: int, spp: int, seed: int) -> np.ndarray:
    """(passes, regions, 3) region means of independent passes."""
    out = []
    for k in range(passes):
        image = np.asarray(mi.render(scene, spp=spp, seed=seed + k))
        assert np.isfinite(image).all()
        out.append([image[m].mean(axis=0) for m in masks])
    return np.array(out)


def _bands(mask: np.ndarray, count: int) -> list[np.ndarray]:
    rows = np.nonzero(mask.any(axis=1))[0]
    edges = np.linspace(rows[0], rows[-1] + 1, count + 1).astype(int)
    bands = []
    for a, b in zip(edges[:-1], edges[1:]):
        band = np.zeros_like(mask)
        band[a:b] = mask[a:b]
        bands.append(band)
    return bands


def _assert_same_means(a: np.ndarray, b: np.ndarray) -> None:
    (mean_a, se_a), (mean_b, se_b) = mean_and_standard_error(a), mean_and_standard_error(b)
    z = np.abs(mean_a - mean_b) / np.sqrt(se_a**2 + se_b**2)
    assert (z < Z_LIMIT).all(), f"z-scores {np.round(z, 2)}; means {mean_a} vs {mean_b}"


@pytest.mark.parametrize("absorption_scale", [8.0, 1500.0])
def test_converges_to_the_stock_integrator_on_the_juice_glass(mi, absorption_scale):
    """Unbiased: liquid-region band means agree with volpathmis within their combined error,
    for the default glass and for a glass absorbing 1500 × crown glass (≈ e⁻¹ per wall)."""
    from dataclasses import replace

    description = LiquidGlassScene()
    description = replace(description, glass=replace(description.glass, absorption_scale=absorption_scale))
    bands = _bands(liquid_mask(description, width=WIDTH, height=HEIGHT), 4)
    stock = load_scene(description, width=WIDTH, height=HEIGHT, integrator="volpathmis")
    mnee = load_scene(description, width=WIDTH, height=HEIGHT, integrator="volpath_mnee")
    _assert_same_means(_region_means(mi, mnee, bands, passes=16, spp=32, seed=100),
                       _region_means(mi, stock, bands, passes=16, spp=128, seed=500))


def _open_scene(mi, integrator: str):
    """No smooth interfaces: a scattering medium behind a null boundary, a diffuse floor,
    an area light and a uniform sky."""
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": integrator, "max_depth": 64},
        "sensor": {"type": "perspective", "fov": 40, "to_world": T().look_at(origin=[0, -3, 1.2], target=[0, 0, 0.4], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 32, "height": 24, "rfilter": {"type": "box"}}},
        "floor": {"type": "rectangle", "to_world": T().scale(3), "bsdf": {"type": "diffuse"}},
        "cloud": {"type": "sphere", "center": [0, 0, 0.6], "radius": 0.5, "bsdf": {"type": "null"},
                  "interior": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [1.0, 0.5, 0.25]},
                               "scale": 4.0, "albedo": {"type": "rgb", "value": [0.9, 0.8, 0.6]},
                               "phase": {"type": "hg", "g": 0.6}}},
        "light": {"type": "rectangle", "to_world": T().translate([1, -1, 2.5]).rotate([1, 0, 0], 180).scale(0.5),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 8.0}}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.3}},
    })


def test_without_smooth_interfaces_it_matches_the_stock_integrator(mi):
    stock, mnee = _open_scene(mi, "volpathmis"), _open_scene(mi, "volpath_mnee")
    blocks = []
    for r in range(2):
        for c in range(2):
            block = np.zeros((24, 32), bool)
            block[12 * r:12 * (r + 1), 16 * c:16 * (c + 1)] = True
            blocks.append(block)
    _assert_same_means(_region_means(mi, mnee, blocks, passes=12, spp=32, seed=10),
                       _region_means(mi, stock, blocks, passes=12, spp=32, seed=900))


def test_no_fireflies_from_degenerate_chains(mi):
    """Seeded: every sample is finite, and no pixel of the liquid is noisier than the stock
    integrator's worst (MIS bounds a near-caustic connection by the path-sampling density)."""
    description = LiquidGlassScene()
    mask = liquid_mask(description, width=WIDTH, height=HEIGHT)

    def pixel_variance(integrator: str) -> np.ndarray:
        scene = load_scene(description, width=WIDTH, height=HEIGHT, integrator=integrator)
        passes = np.array([np.asarray(mi.render(scene, spp=4, seed=k)) for k in range(24)])
        assert np.isfinite(passes).all()
        return passes.var(axis=0, ddof=1)[mask]

    mnee, stock = pixel_variance("volpath_mnee"), pixel_variance("volpathmis")
    assert mnee.max() <= stock.max()
    assert np.quantile(mnee, 0.99) <= np.quantile(stock, 0.99)


def test_heterogeneous_media_are_refused_clearly(mi):
    T = mi.ScalarTransform4f
    grid = mi.VolumeGrid(np.ones((2, 2, 2, 1), dtype=np.float32))
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "volpath_mnee"},
        "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8},
                   "to_world": T().look_at(origin=[0, -4, 0], target=[0, 0, 0], up=[0, 0, 1])},
        "box": {"type": "cube", "bsdf": {"type": "null"},
                "interior": {"type": "heterogeneous", "sigma_t": {"type": "gridvolume", "grid": grid}}},
    })
    from scatterlab.render.progressive import ProgressiveRenderer

    with pytest.raises(ScatterLabError, match="homogeneous media only; shape 'box'"):
        ProgressiveRenderer(scene, spp_per_pass=1).render_pass()


def test_bad_integrator_parameters_are_refused(mi):
    with pytest.raises(Exception, match="max_interfaces"):
        mi.load_dict({"type": "volpath_mnee", "max_interfaces": -1})
    for weight in (0.0, 1.5):
        with pytest.raises(Exception, match="rr_weight"):
            mi.load_dict({"type": "volpath_mnee", "rr_weight": weight})
    with pytest.raises(ScatterLabError):
        load_scene(LiquidGlassScene(), width=8, height=6, integrator="no_such_integrator")


#: A ray in a glass wall between two coaxial tubes, glass/air outside (r = 1) and glass/juice inside
#: (r = 0.95), launched horizontally at impact parameter 0.94: it meets the outer face at 70° (critical
#: 41.8°) and the inner one at 82° (critical 64°), so it is totally reflected at every bounce and its
#: spawn offsets, outwards at one face and inwards at the other, keep it there. Every lane holds the
#: same trapped ray, so no lane, whatever the CPU's vector width, can miss it.
TRAP = """
import sys
import drjit as dr
import numpy as np
from scatterlab.render.plugins import register
mi = register()
scene = mi.load_dict({"type": "scene",
    "outer": {"type": "cylinder", "radius": 1.0, "p0": [0, 0, -1], "p1": [0, 0, 1],
              "bsdf": {"type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0}},
    "inner": {"type": "cylinder", "radius": 0.95, "p0": [0, 0, -1], "p1": [0, 0, 1],
              "bsdf": {"type": "dielectric", "int_ior": 1.35, "ext_ior": 1.5}},
    "furnace": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}}})
cap = {} if sys.argv[1] == "default" else {"rr_cap_depth": int(sys.argv[1])}
integrator = mi.load_dict({"type": "volpath_mnee", "max_depth": -1, **cap})
lanes = 256
sampler = mi.load_dict({"type": "independent"})
sampler.seed(0, lanes)
origin, direction = mi.Point3f(0.2, 0.94, 0.0), mi.Vector3f(1.0, 0.0, 0.0)
ray = mi.Ray3f(dr.zeros(mi.Point3f, lanes) + origin, dr.zeros(mi.Vector3f, lanes) + direction)
radiance, _, _ = integrator.sample(scene, sampler, ray, None, mi.Bool(True))
print(float(np.abs(np.asarray(radiance)).max()))
"""


@pytest.mark.parametrize("cap_depth", ["64", "default"])
def test_a_ray_trapped_in_the_glass_wall_by_total_internal_reflection_ends(cap_depth):
    """Without a termination cap this path never ends (a lossless trap keeps roulette's survival at 1):
    the render would hang. Run in a process of its own, so that a regression fails here instead."""
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-c", TRAP, cap_depth], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert float(result.stdout.split()[-1]) == 0.0  # the trapped ray never reaches the light


def test_capped_roulette_keeps_the_expected_weight():
    """Roulette starts after rr_depth; past the cap a path survives with at most 0.95 and its weight is
    divided by its survival probability, so E[alive · factor] = 1."""
    from scatterlab.render.integrators.roulette import CAP_SURVIVAL, play, survival

    mi = mitsuba()
    lanes = 1 << 20
    kind = np.arange(lanes) % 4  # depth 0 and 1: not past rr_depth 1; depth 2: past it; depth 3: past the cap too
    depth = mi.UInt32(kind)
    segments = mi.UInt32(np.where(kind == 3, 100, 10))
    for potential, expected in ((1.0, (1.0, 1.0, 1.0, CAP_SURVIVAL)), (0.6, (1.0, 1.0, 0.6, 0.6))):
        survive = np.asarray(survival(mi.Float(potential), depth, segments, 1, 50))
        assert np.allclose(survive, np.take(expected, kind)), potential
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(7, lanes)
    alive, factor = play(sampler, survival(mi.Float(1.0), depth, segments, 1, 50), mi.Bool(True))
    alive, factor = np.asarray(alive), np.asarray(factor)
    assert alive[kind < 3].all() and np.all(factor[kind < 3] == 1.0)  # no roulette: no draw, no weight change
    weight = np.where(alive, factor, 0.0)[kind == 3]
    standard_error = np.sqrt((1 - CAP_SURVIVAL) / CAP_SURVIVAL / weight.size)  # of a Bernoulli(p)/p mean
    assert abs(weight.mean() - 1.0) < 5 * standard_error


def test_agrees_with_volpathmis_on_a_chromatic_sphere_in_glass(mi):
    """An XML scene neither integrator was tuned to (tests/data/chromatic_sphere.xml: σs 1–9 and σt 1–13 per
    unit length across the channels): the sphere's mean per channel, 16 independent passes each, within
    z < 3 — with chain NEE, and with path sampling alone (``nee`` off)."""
    from pathlib import Path

    rows, cols = np.mgrid[:24, :32]
    sphere = (rows - 11.0) ** 2 + (cols - 15.5) ** 2 < 6.5**2
    scene = mi.load_file(str(Path(__file__).resolve().parent / "data" / "chromatic_sphere.xml"))

    def passes(integrator: dict, spp: int, seed: int) -> np.ndarray:
        chosen = mi.load_dict({"max_depth": -1, **integrator})
        return np.array([np.asarray(mi.render(scene, integrator=chosen, spp=spp, seed=seed + k))[sphere].mean(axis=0)
                         for k in range(16)])

    stock = passes({"type": "volpathmis"}, 64, 1000)
    for integrator, spp in (({"type": "volpath_mnee"}, 16), ({"type": "volpath_mnee", "nee": False}, 64)):
        mnee = passes(integrator, spp, 0)
        se = np.sqrt(mnee.var(axis=0, ddof=1) / len(mnee) + stock.var(axis=0, ddof=1) / len(stock))
        z = np.abs(mnee.mean(axis=0) - stock.mean(axis=0)) / se
        assert np.all(z < 3.0), (integrator, np.round(z, 2), mnee.mean(axis=0), stock.mean(axis=0))
