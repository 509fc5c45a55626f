"""The BSSRDF reference renderer: estimators against quadrature and each other, energy, colour, volume."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from scatterlab.bssrdf.models import MODELS
from scatterlab.bssrdf.fresnel import fresnel_reflectance
from scatterlab.bssrdf.medium import Medium
from scatterlab.materials.measured import material
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitCameraSpec, OrbitLightSpec
from scatterlab.render.scenes.translucent import TranslucentScene, load_scene, preset

pytestmark = pytest.mark.slow


def _mi():
    from scatterlab.render.plugins import register as mitsuba

    return mitsuba()


def pass_images(scene, *, passes: int, spp: int, seed: int = 0) -> np.ndarray:
    """(passes, H, W, 3): independent passes (fresh seeds, and fresh surface samples for the thesis)."""
    mi = _mi()
    return np.array([np.asarray(mi.render(scene, spp=spp, seed=seed + k)) for k in range(passes)])


def block_statistics(images: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error over passes of block×block pixel means."""
    n, h, w, c = images.shape
    blocks = images[:, : h // block * block, : w // block * block].reshape(n, h // block, block, w // block, block, c)
    means = blocks.mean(axis=(2, 4))
    return means.mean(axis=0), means.std(axis=0, ddof=1) / np.sqrt(n)


def z_scores(a: tuple, b: tuple) -> np.ndarray:
    (ma, sa), (mb, sb) = a, b
    return (ma - mb) / np.sqrt(sa**2 + sb**2 + 1e-30)


# ---------------------------------------------------------------- a pixel against quadrature

RADIUS = 0.02
LIGHT = np.array([0.6, 0.5, -0.4]) / np.linalg.norm([0.6, 0.5, -0.4])


def _pixel_scene(estimator: str, medium: Medium, model: str, **integrator):
    """A tiny orthographic view of the sphere's front point xₒ under a directional light."""
    from scatterlab.render.sss import plugin_dict

    mi = _mi()
    T = mi.ScalarTransform4f
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "sss_reference", "estimator": estimator, **integrator},
        "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, -1, RADIUS], target=[0, 0, RADIUS],
                                                                   up=[0, 0, 1]).scale([1e-5, 1e-5, 1]),
                   "film": {"type": "hdrfilm", "width": 2, "height": 2, "rfilter": {"type": "box"}}},
        "object": {"type": "sphere", "radius": RADIUS, "center": [0, 0, RADIUS], "bsdf": plugin_dict(medium, model)},
        "sun": {"type": "directional", "direction": LIGHT.tolist(), "irradiance": 1.0},
    })


def _quadrature(medium: Medium, model: str, points: int = 1_000_000) -> np.ndarray:
    """(1 − F(ωₒ)) ∫ S_d F_t(ωᵢ) E cos dA over the sphere by a Fibonacci lattice (numpy model; ωₒ = nₒ, the
    orthographic camera's view of xₒ)."""
    k = np.arange(points) + 0.5
    polar, azimuth = np.arccos(1 - 2 * k / points), np.pi * (1 + 5**0.5) * k
    n = np.stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=1)
    centre = np.array([0, 0, RADIUS])
    wi = -LIGHT
    cos = n @ wi
    irradiance = np.where(cos > 0, cos * (1 - fresnel_reflectance(cos, medium.eta)), 0.0)
    xo, no = centre + [0, -RADIUS, 0], np.array([0.0, -1.0, 0.0])
    s = MODELS[model](medium, centre + RADIUS * n, n, np.broadcast_to(wi, n.shape), np.broadcast_to(xo, n.shape),
                      np.broadcast_to(no, n.shape), np.broadcast_to(no, n.shape))  # seen along the normal
    area = 4 * np.pi * RADIUS**2 / points
    return (s * irradiance[:, None]).sum(axis=0) * area * (1 - fresnel_reflectance(1.0, medium.eta))


@pytest.mark.parametrize("estimator,options", [("probe", {}), ("camera", {}),
                                               ("thesis", {"surface_samples": 1024})])
def test_estimators_match_quadrature_at_a_point(estimator, options):
    """Each estimator's mean radiance at the sphere's front equals the quadrature of the same integral."""
    medium = material("marble").medium()
    expected = _quadrature(medium, "standard")
    samples = pass_images(_pixel_scene(estimator, medium, "standard", **options), passes=48, spp=256).mean(axis=(1, 2))
    mean, error = samples.mean(axis=0), samples.std(axis=0, ddof=1) / np.sqrt(len(samples))
    assert np.all(np.abs(mean - expected) < 4.5 * error + 2e-3 * expected), (mean, error, expected)


# ---------------------------------------------------------------- whole images

def _sphere_scene(**changes) -> TranslucentScene:
    return preset("marble", **{"camera": OrbitCameraSpec(20.0, 0.0, 2.2, 40.0), **changes})


def test_three_estimators_converge_to_one_image():
    """Probe, camera and thesis estimators agree on a marble sphere under a directional light (4×4 blocks)."""
    description = _sphere_scene()
    stats = {estimator: block_statistics(pass_images(load_scene(description, estimator=estimator, width=32, height=24,
                                                                surface_samples=256), passes=32, spp=64), 4)
             for estimator in ("probe", "camera", "thesis")}
    for a, b in (("probe", "camera"), ("probe", "thesis"), ("camera", "thesis")):
        z = z_scores(stats[a], stats[b])
        assert np.abs(z).max() < 4.5, (a, b, np.abs(z).max())
        assert np.mean(z**2) < 2.0, (a, b, np.mean(z**2))
    assert stats["probe"][0].max() > 0.2  # the sphere is lit, not black


def test_probe_converges_fastest_per_sample():
    """At equal samples the default (probe) estimator is less noisy than the thesis' stored samples."""
    description = _sphere_scene()
    errors = {estimator: np.median(block_statistics(pass_images(load_scene(description, estimator=estimator, width=32,
                                                                           height=24), passes=8, spp=16), 4)[1])
              for estimator in ("probe", "thesis")}
    assert errors["probe"] < 0.8 * errors["thesis"], errors  # measured 0.54 (seeded)


def test_white_non_absorbing_slab_reflects_the_closed_form_and_no_more():
    """Spectralon (σa = 0), standard dipole (R_d = 1), uniform sky L = 1: the top of a large slab shows
    F(ωₒ) + (1 − F(ωₒ))(1 − 2C₁(1/η)) ≤ 1 — the light that enters all leaves, none is made."""
    from scatterlab.bssrdf.fresnel import fresnel_moment
    from scatterlab.render.sss import plugin_dict

    mi = _mi()
    medium = material("spectralon").medium()
    T = mi.ScalarTransform4f
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "sss_reference", "estimator": "probe"},
        "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, 0, 2], target=[0, 0, 0], up=[0, 1, 0])
                   .scale([0.01, 0.01, 1]), "film": {"type": "hdrfilm", "width": 4, "height": 4, "rfilter": {"type": "box"}}},
        "object": {"type": "cube", "to_world": T().scale([0.3, 0.3, 0.3]).translate([0, 0, -1]),
                   "bsdf": plugin_dict(medium, "standard")},
        "sky": {"type": "constant", "radiance": 1.0},
    })
    samples = pass_images(scene, passes=32, spp=256).mean(axis=(1, 2))
    mean, error = samples.mean(axis=0), samples.std(axis=0, ddof=1) / np.sqrt(len(samples))
    reflectance = float(fresnel_reflectance(1.0, medium.eta))
    expected = reflectance + (1 - reflectance) * (1 - 2 * fresnel_moment(1.0 / medium.eta, 1, method="integral"))
    assert expected < 1.0
    assert np.all(np.abs(mean - expected) < 4.5 * error + 5e-3), (mean, error, expected)


def test_white_sphere_in_a_uniform_sky_does_not_exceed_it():
    """A non-absorbing sphere (standard dipole) in a uniform sky of radiance 1 is on average no brighter than 1."""
    description = _sphere_scene(material="spectralon", model="standard", light=OrbitLightSpec("none"),
                                environment=EnvironmentSpec(radiance=1.0), floor=False,
                                camera=OrbitCameraSpec(20.0, 0.0, 2.0, 40.0))
    images = pass_images(load_scene(description, width=24, height=24), passes=16, spp=64)
    on_object = np.abs(images.mean(axis=0) - 1.0).max(axis=-1) > 1e-4
    means = images[:, on_object].mean(axis=1)
    mean, error = means.mean(axis=0), means.std(axis=0, ddof=1) / np.sqrt(len(means))
    assert on_object.sum() > 100
    assert np.all(mean < 1.0 + 3 * error), (mean, error)
    assert np.all(mean > 0.8)  # and most of it does come back out


def test_zero_albedo_shows_only_the_fresnel_reflection():
    """σs = 0: the object looks like a smooth black dielectric (Mitsuba's plastic with no diffuse part)."""
    from scatterlab.render.sss import plugin_dict

    mi = _mi()
    T = mi.ScalarTransform4f
    black = Medium(np.zeros(3), np.full(3, 500.0), np.zeros(3), 1.5)

    def scene(integrator: dict, bsdf: dict):
        return mi.load_dict({
            "type": "scene", "integrator": integrator,
            "sensor": {"type": "perspective", "fov": 30, "to_world": T().look_at(origin=[0, -0.2, 0.08], target=[0, 0, 0.02],
                                                                                 up=[0, 0, 1]),
                       "film": {"type": "hdrfilm", "width": 24, "height": 24, "rfilter": {"type": "box"}}},
            "object": {"type": "sphere", "radius": 0.02, "center": [0, 0, 0.02], "bsdf": bsdf},
            "floor": {"type": "rectangle", "to_world": T().scale(0.5), "bsdf": {"type": "diffuse"}},
            "sun": {"type": "directional", "direction": [0.5, 0.3, -0.8], "irradiance": 3.0},
            "sky": {"type": "constant", "radiance": 0.3},
        })

    ours = block_statistics(pass_images(scene({"type": "sss_reference", "max_depth": 8}, plugin_dict(black, "directional")),
                                        passes=16, spp=64), 4)
    plastic = {"type": "plastic", "diffuse_reflectance": {"type": "rgb", "value": [0, 0, 0]}, "int_ior": 1.5,
               "ext_ior": 1.0, "nonlinear": False}
    theirs = block_statistics(pass_images(scene({"type": "path", "max_depth": 8}, plastic), passes=16, spp=64), 4)
    z = z_scores(ours, theirs)
    assert np.abs(z).max() < 4.5 and np.mean(z**2) < 2.0, (np.abs(z).max(), np.mean(z**2))


def test_ketchup_has_no_colour_shift_against_per_channel_references():
    """Ketchup's σtr differs ~5× between red and blue; the RGB render matches three grey renders, one per band."""
    description = preset("ketchup", camera=OrbitCameraSpec(20.0, 0.0, 2.2, 40.0), floor=False)
    kwargs = {"width": 24, "height": 24}
    rgb = pass_images(load_scene(description, **kwargs), passes=24, spp=64)
    medium = description.medium()
    on_object = rgb.mean(axis=0).max(axis=-1) > 1e-3
    per_band = []
    for band in range(3):
        scene = _grey_scene(description, medium.channel(band), **kwargs)
        per_band.append(pass_images(scene, passes=24, spp=64, seed=100)[..., band])
    reference = np.stack(per_band, axis=-1)
    a, b = rgb[:, on_object].mean(axis=1), reference[:, on_object].mean(axis=1)  # (passes, 3) object means
    error = np.sqrt(a.var(axis=0, ddof=1) + b.var(axis=0, ddof=1)) / np.sqrt(len(a))
    assert np.all(np.abs(a.mean(axis=0) - b.mean(axis=0)) < 4 * error), (a.mean(axis=0), b.mean(axis=0), error)
    chromaticity = lambda x: x.mean(axis=0) / x.mean(axis=0).sum()  # noqa: E731
    assert np.allclose(chromaticity(a), chromaticity(b), atol=0.01)
    assert a.mean(axis=0)[0] > 2 * a.mean(axis=0)[2]  # ketchup is red


def _grey_scene(description: TranslucentScene, band: Medium, **kwargs):
    """The scene with the object's medium replaced by one band's coefficients in all three channels."""
    from scatterlab.render.scenes.translucent import object_shape, scene_dict
    from scatterlab.render.sss import plugin_dict

    mi = _mi()
    grey = Medium(np.full(3, band.sigma_s), np.full(3, band.sigma_a), np.full(3, band.g), band.eta)
    entries = scene_dict(description, **kwargs)
    entries["object"] = object_shape(mi, description, mi.load_dict(plugin_dict(grey, description.model)))
    return mi.load_dict(entries)


def display_rmse(image: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    """RMSE over ``mask`` of images clipped to [0, 1] (a sub-pixel glint of the sun must not dominate)."""
    return float(np.sqrt(np.mean((np.clip(image[mask], 0, 1) - np.clip(truth[mask], 0, 1)) ** 2)))


def test_directional_dipole_is_closer_to_the_volume_truth_than_the_standard_dipole():
    """White grapefruit juice (g ≈ 0.55) lit at 20° elevation: brute-force volume rendering vs two dipoles."""
    description = preset("bunny", shape="sphere", size_m=0.02, light=OrbitLightSpec(elevation_deg=20.0, azimuth_deg=100.0),
                         floor=False, camera=OrbitCameraSpec(20.0, 0.0, 2.2, 40.0))
    size = {"width": 32, "height": 24, "area_lights": True}
    truth = pass_images(load_scene(description, method="volume", **size), passes=16, spp=64, seed=7).mean(axis=0)
    mask = truth.max(axis=-1) > 1e-4
    errors = {model: display_rmse(pass_images(load_scene(replace(description, model=model), **size), passes=16,
                                              spp=64).mean(axis=0), truth, mask) for model in ("standard", "directional")}
    assert mask.sum() > 150
    assert errors["directional"] < 0.8 * errors["standard"], errors


def test_volume_truth_of_a_thick_slab_matches_the_planar_theory():
    """The ground truth itself: on a 0.5 m slab of white grapefruit juice (semi-infinite at 4 mm transport mean
    free path) the volume render agrees with the better dipole, which is within 3 % of the planar Monte Carlo
    reference's total reflectance (bssrdf.reference: 0.313 vs 0.323 at normal incidence); 8 % allows both."""
    from scatterlab.render.scenes.translucent import scene_dict

    mi = _mi()
    description = preset("slab", floor=False, light=OrbitLightSpec(elevation_deg=60.0))
    T = mi.ScalarTransform4f
    top = 0.25 * description.size_m
    sensor = {"type": "orthographic", "film": {"type": "hdrfilm", "width": 4, "height": 4, "rfilter": {"type": "box"}},
              "to_world": T().look_at(origin=[0, 0.3, top + 1], target=[0, 0, top], up=[0, 1, 0]).scale([0.005, 0.005, 1])}
    means = {}
    for method, model in (("volume", "better"), ("reference", "better")):
        entries = scene_dict(replace(description, model=model), method=method, area_lights=True)
        entries["sensor"] = sensor
        samples = pass_images(mi.load_dict(entries), passes=16, spp=256).mean(axis=(1, 2))
        means[method] = (samples.mean(axis=0), samples.std(axis=0, ddof=1) / 4)
    (volume, volume_error), (dipole, _) = means["volume"], means["reference"]
    assert np.all(volume_error < 0.02 * volume)
    assert np.allclose(dipole, volume, rtol=0.08), (dipole, volume)


def test_two_translucent_objects_each_keep_their_own_light():
    """A marble and a ketchup sphere far apart render as each does alone: each object's light enters and leaves
    that object (the light they exchange, ~(r/d)² ≈ 0.7 % of their brightness, is below the noise)."""
    from scatterlab.render.sss import plugin_dict

    mi = _mi()
    T = mi.ScalarTransform4f
    spheres = {"marble": (-0.12, material("marble").medium()), "ketchup": (0.12, material("ketchup").medium())}

    def scene(names):
        entries = {"type": "scene", "integrator": {"type": "sss_reference"},
                   "sensor": {"type": "orthographic", "to_world": T().look_at(origin=[0, -1, 0.02], target=[0, 0, 0.02],
                                                                              up=[0, 0, 1]).scale([0.15, 0.025, 1]),
                              "film": {"type": "hdrfilm", "width": 48, "height": 8, "rfilter": {"type": "box"}}},
                   "sun": {"type": "directional", "direction": [0.0, 0.4, -1.0], "irradiance": 3.0}}
        for name in names:
            x, medium = spheres[name]
            entries[name] = {"type": "sphere", "radius": 0.02, "center": [x, 0, 0.02], "bsdf": plugin_dict(medium, "better")}
        return mi.load_dict(entries)

    both = block_statistics(pass_images(scene(["marble", "ketchup"]), passes=16, spp=64), 4)
    alone = [block_statistics(pass_images(scene([name]), passes=16, spp=64, seed=50), 4) for name in spheres]
    combined = (alone[0][0] + alone[1][0], np.hypot(alone[0][1], alone[1][1]))
    z = z_scores(both, combined)
    assert np.abs(z).max() < 4.5 and np.mean(z**2) < 2.0, (np.abs(z).max(), np.mean(z**2))
    left, right = both[0][:, :6].mean(axis=(0, 1)), both[0][:, 6:].mean(axis=(0, 1))
    assert left[2] > 0.5 * left[0] and right[0] > 3 * right[2]  # white marble on the left, red ketchup on the right
