"""Renders for tests/test_spectral.py, one Mitsuba variant per process (a process holds one variant):

    python tests/spectral_checks.py VARIANT MERL_FILE GREY_MERL_FILE   → one JSON line on stdout

Every result is per-pass statistics (means over pixel regions of independent passes), so the test can
compare variants and integrators within their standard errors.
"""

from __future__ import annotations

import json
import sys

import numpy as np

PASSES = 12


def _passes(mi, scene, regions, *, spp: int, seed: int, passes: int = PASSES) -> list:
    out = []
    for k in range(passes):
        image = np.asarray(mi.render(scene, spp=spp, seed=seed + k))
        if not np.isfinite(image).all():
            raise SystemExit("non-finite pixels")
        out.append([image[r].mean(axis=0).tolist() for r in regions])
    return out


def _boxes(height: int, width: int, *boxes) -> list:
    regions = []
    for y0, y1, x0, x1 in boxes:
        mask = np.zeros((height, width), bool)
        mask[y0:y1, x0:x1] = True
        regions.append(mask)
    return regions


def examples(mi, merl_file: str) -> dict:
    out = {}
    for name, extra in (("translucent_marble", {}), ("merl_sphere", {"filename": merl_file}), ("juice_block", {}),
                        ("textured_jade", {})):
        image = np.asarray(mi.render(mi.load_file(f"examples/{name}.xml", spp="8", width="48", height="36", **extra)))
        left = image[12:24, 8:20].mean(axis=(0, 1))
        out[name] = [bool(np.all(np.isfinite(image))), float(image.mean()), float(left[0] / max(left[2], 1e-6))]
    return out


def furnace(mi) -> dict:
    """A closed smooth dielectric sphere holding a non-absorbing medium whose σt differs 16-fold between
    channels, in a uniform environment: every pixel must equal the environment (volpath_mnee)."""
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "volpath_mnee", "max_depth": -1},
        "sensor": {"type": "perspective", "fov": 30,
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, -4, 0], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 32, "height": 32, "rfilter": {"type": "box"}}},
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
        "ball": {"type": "sphere", "radius": 1.0, "bsdf": {"type": "dielectric", "int_ior": 1.33},
                 "interior": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [0.0625, 0.25, 1.0]},
                              "scale": 4.0, "albedo": {"type": "rgb", "value": [1.0, 1.0, 1.0]},
                              "phase": {"type": "hg", "g": 0.5}}},
    })
    ball, sky = _boxes(32, 32, (12, 20, 12, 20), (0, 3, 0, 32))
    return {"ball_and_sky": _passes(mi, scene, [ball, sky], spp=8, seed=0)}


def grey_scenes(mi, grey_merl_file: str) -> dict:
    """Grey materials lit by grey light, whose spectral and RGB renders must agree: a ``bssrdf`` sphere and a
    ``merl`` sphere under ``sss_reference``, a scattering cube behind glass under ``volpath_mnee``, and
    ``bssrdf`` spheres with the tabulated and the forward scattering dipole models."""
    T = mi.ScalarTransform4f
    sensor = lambda width, height, origin, target: {  # noqa: E731
        "type": "perspective", "fov": 35, "to_world": T().look_at(origin=origin, target=target, up=[0, 0, 1]),
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"}}}
    def sss_scene(bsdf: dict, **others) -> object:
        """A translucent sphere (and ``others``) on a floor under sky and sun, through ``sss_reference``."""
        return mi.load_dict({
            "type": "scene", "integrator": {"type": "sss_reference", "max_depth": 8},
            "sensor": sensor(48, 24, [0, -0.5, 0.06], [0, 0, 0.02]),
            "translucent": {"type": "sphere", "center": [-0.05, 0, 0.03], "radius": 0.03, "bsdf": bsdf},
            **others,
            "floor": {"type": "rectangle", "to_world": T().scale(0.5), "bsdf": {"type": "diffuse"}},
            "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.5}},
            "sun": {"type": "point", "position": [0.1, -0.2, 0.3], "intensity": {"type": "rgb", "value": 0.05}},
        })

    spheres = sss_scene({"type": "bssrdf", "sigma_s": 400.0, "sigma_a": 4.0, "g": 0.0, "eta": 1.3, "model": "better"},
                        measured={"type": "sphere", "center": [0.05, 0, 0.03], "radius": 0.03,
                                  "bsdf": {"type": "merl", "filename": grey_merl_file}})
    left, right = _boxes(24, 48, (8, 16, 8, 16), (8, 16, 32, 40))
    cube = mi.load_dict({
        "type": "scene", "integrator": {"type": "volpath_mnee", "max_depth": 128},
        "sensor": sensor(32, 24, [0, -0.25, 0.1], [0, 0, 0.025]),
        "block": {"type": "cube", "to_world": T().translate([0, 0, 0.0252]).scale(0.025),
                  "bsdf": {"type": "dielectric", "int_ior": 1.33},
                  "interior": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": 1.0}, "scale": 200.0,
                               "albedo": {"type": "rgb", "value": 0.95}, "phase": {"type": "hg", "g": 0.7}}},
        "floor": {"type": "rectangle", "bsdf": {"type": "diffuse"}},
        "light": {"type": "rectangle", "to_world": T().look_at(origin=[0.25, -0.2, 0.4], target=[0, 0, 0.03],
                                                                 up=[0, 0, 1]).scale([0.1, 0.1, 1]),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": 6.0}}},
    })
    (block,) = _boxes(24, 32, (6, 18, 8, 24))
    # the tabulated model: per channel in RGB, per wavelength (its field path) in spectral
    tabulated = sss_scene({"type": "bssrdf", "sigma_s": 300.0, "sigma_a": 30.0, "g": 0.0, "eta": 1.3,
                           "model": "tabulated"})
    # the forward dipole: it reads the viewing direction at the exit
    forward = sss_scene({"type": "bssrdf", "sigma_s": 600.0, "sigma_a": 6.0, "g": 0.6, "eta": 1.3, "model": "forward"})
    return {"spheres": _passes(mi, spheres, [left, right], spp=8, seed=0),
            "cube": _passes(mi, cube, [block], spp=8, seed=0),
            "tabulated": _passes(mi, tabulated, [left], spp=8, seed=0),
            "forward": _passes(mi, forward, [left], spp=8, seed=0)}


def juice_glass(mi) -> dict:
    """volpath_mnee and Mitsuba's volpathmis on the juice glass, liquid-region band means."""
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene

    description = LiquidGlassScene()
    mask = liquid_mask(description, width=48, height=36)
    rows = np.nonzero(mask.any(axis=1))[0]
    edges = np.linspace(rows[0], rows[-1] + 1, 3).astype(int)
    bands = [mask & (np.arange(36)[:, None] >= a) & (np.arange(36)[:, None] < b) for a, b in zip(edges[:-1], edges[1:])]
    out = {}
    for integrator, spp, seed in (("volpath_mnee", 16, 100), ("volpathmis", 64, 500)):
        scene = load_scene(description, width=48, height=36, integrator=integrator, pixel_filter="box")
        out[integrator] = _passes(mi, scene, bands, spp=spp, seed=seed)
    return out


def basis(mi) -> dict:
    """The linear RGB → spectrum map of RGB data: grey is flat, [0, 1]³ stays within [0, 1]."""
    from scatterlab.render.spectra import spectrum_from_rgb

    wavelengths = mi.Spectrum(*(np.linspace(360.0, 830.0, 64) + offset for offset in (0.0, 1.0, 2.0, 3.0)))
    rng = np.random.default_rng(1)
    colours = rng.random((3, 64))
    grey = np.asarray(spectrum_from_rgb(mi.Color3f(0.37, 0.37, 0.37), wavelengths))
    random = np.asarray(spectrum_from_rgb(mi.Color3f(*colours), wavelengths))
    return {"grey_min": float(grey.min()), "grey_max": float(grey.max()),
            "random_min": float(random.min()), "random_max": float(random.max())}


def main() -> None:
    variant, merl_file, grey_merl_file = sys.argv[1:4]
    import mitsuba as mi

    mi.set_variant(variant)
    from scatterlab.mitsuba import register

    register()  # importing registered them already; the call says so

    result = {"examples": examples(mi, merl_file), **furnace(mi), **grey_scenes(mi, grey_merl_file)}
    if "spectral" in variant:
        result.update(basis(mi), juice_glass=juice_glass(mi))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
