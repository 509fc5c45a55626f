"""Texture-driven translucency (issue 23): the ``bssrdf`` material takes per-texel albedo and mean free path
(inverted through the model's R_d in the kernel) or per-texel coefficients; a constant texture renders as the
constant; bad textures are refused at load time."""

from __future__ import annotations

import numpy as np
import pytest

from scatterlab.bssrdf.inversion import reflectance_of_albedo
from scatterlab.bssrdf.medium import Medium
from scatterlab.render.plugins import register


@pytest.fixture(scope="module")
def mi():
    return register()


def _bitmap(mi, values: np.ndarray):
    """A raw (no colour management), nearest-filtered bitmap texture of (H, W, 3) values."""
    return mi.load_dict({"type": "bitmap", "data": mi.TensorXf(np.asarray(values, dtype=np.float32)), "raw": True,
                         "filter_type": "nearest"})


def _texel_lanes(mi, material, size: int):
    """The field's per-lane σs, σa, g at every texel centre, as numpy (texels, 3)."""
    import drjit as dr

    u, v = np.meshgrid((np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size)
    si = dr.zeros(mi.SurfaceInteraction3f, size * size)
    si.uv = mi.Point2f(u.ravel(), v.ravel())
    lanes = material.field.at(si)
    return [np.broadcast_to(np.array(getattr(lanes, k), dtype=float).reshape(3, -1).T, (size * size, 3))
            for k in ("sigma_s", "sigma_a", "g")]


@pytest.mark.parametrize("model, size", [("better", 16), ("standard", 16), ("directional", 4)])
def test_per_texel_inversion_round_trips_the_albedo_and_the_mean_free_path(mi, model, size):
    rng = np.random.default_rng(7)
    low = 0.16 if model == "directional" else 0.01  # the directional dipole's R_d starts at 0.148 (η = 1.3)
    albedo = rng.uniform(low, 0.95, (size, size, 3))
    mfp = rng.uniform(2e-4, 2e-2, (size, size, 3))
    material = mi.load_dict({"type": "bssrdf", "model": model, "eta": 1.3, "albedo": _bitmap(mi, albedo),
                             "mfp": _bitmap(mi, mfp), "g": 0.4})
    sigma_s, sigma_a, g = _texel_lanes(mi, material, size)
    # texels in the order the uv grid visits them: row v, column u (the bitmap's first row is v = 0)
    expected_albedo, expected_mfp = albedo.reshape(-1, 3), mfp.reshape(-1, 3)
    media = Medium(sigma_s.ravel(), sigma_a.ravel(), g.ravel(), 1.3)
    reduced = np.asarray(media.reduced_albedo)
    back = reflectance_of_albedo(model, reduced, 1.3).reshape(-1, 3)
    assert np.max(np.abs(back / expected_albedo - 1.0)) < 1e-3  # the issue's 0.1 %; measured ≈ 3·10⁻⁵
    assert np.allclose(1.0 / np.asarray(media.sigma_tr).reshape(-1, 3), expected_mfp, rtol=1e-4)
    assert np.allclose(g, 0.4)


def _sphere_image(mi, bsdf: dict, seed: int = 3) -> np.ndarray:
    T = mi.ScalarTransform4f
    scene = mi.load_dict({
        "type": "scene", "integrator": {"type": "sss_reference", "max_depth": 6},
        "sensor": {"type": "perspective", "fov": 30, "to_world": T().look_at(origin=[0, -0.3, 0.05], target=[0, 0, 0.03],
                                                                            up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 32, "height": 24, "rfilter": {"type": "box"}}},
        "object": {"type": "sphere", "center": [0, 0, 0.03], "radius": 0.03, "bsdf": bsdf},
        "floor": {"type": "rectangle", "to_world": T().scale(0.3), "bsdf": {"type": "diffuse"}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.6}},
        "sun": {"type": "point", "position": [0.1, -0.1, 0.2], "intensity": {"type": "rgb", "value": 0.02}},
    })
    return np.asarray(mi.render(scene, spp=8, seed=seed))


@pytest.mark.parametrize("form", ["artist", "coefficients"])
def test_a_constant_texture_renders_as_the_constant(mi, form):
    """Same seed, same medium: the per-lane path (texture, kernel inversion table) and the constant path
    (parameters computed once) give the same image up to the table's interpolation (≈ 10⁻⁵)."""
    if form == "artist":
        values = {"albedo": [0.8, 0.55, 0.3], "mfp": [4e-3, 2e-3, 1e-3]}
    else:
        values = {"sigma_s": [900.0, 1100.0, 1300.0], "sigma_a": [3.0, 8.0, 20.0]}
    constant = {"type": "bssrdf", "model": "better", **{k: mi.ScalarColor3f(*v) for k, v in values.items()}}
    textured = {"type": "bssrdf", "model": "better",
                **{k: _bitmap(mi, np.broadcast_to(np.asarray(v), (4, 4, 3))) for k, v in values.items()}}
    a, b = _sphere_image(mi, constant), _sphere_image(mi, textured)
    assert a.mean() > 0.05
    assert np.abs(a - b).mean() / a.mean() < 1e-3, np.abs(a - b).max()


def test_a_varying_albedo_texture_brightens_where_the_albedo_is_high(mi):
    """Left half of the uv square dark (albedo 0.2), right half bright (0.9): the sphere's two halves differ."""
    albedo = np.full((8, 8, 3), 0.2)
    albedo[:, 4:] = 0.9
    material = mi.load_dict({"type": "bssrdf", "model": "better", "albedo": _bitmap(mi, albedo),
                             "mfp": mi.ScalarColor3f(2e-3, 2e-3, 2e-3)})
    sigma_s, sigma_a, _ = _texel_lanes(mi, material, 8)
    reduced = sigma_s / (sigma_s + sigma_a)
    dark, bright = reduced.reshape(8, 8, 3)[:, :4], reduced.reshape(8, 8, 3)[:, 4:]
    assert dark.max() < bright.min()  # the exit texel chooses the medium


def test_bad_textures_are_refused_with_the_range(mi):
    too_dark = np.full((2, 2, 3), 0.05)
    with pytest.raises(RuntimeError, match=r"must lie in \[0.14"):
        mi.load_dict({"type": "bssrdf", "model": "directional", "albedo": _bitmap(mi, too_dark),
                      "mfp": mi.ScalarColor3f(1e-3, 1e-3, 1e-3)})
    with pytest.raises(RuntimeError, match="mfp must be > 0"):
        mi.load_dict({"type": "bssrdf", "model": "better", "albedo": mi.ScalarColor3f(0.5, 0.5, 0.5),
                      "mfp": _bitmap(mi, np.zeros((2, 2, 3)))})
    with pytest.raises(RuntimeError, match="missing mfp"):
        mi.load_dict({"type": "bssrdf", "albedo": mi.ScalarColor3f(0.5, 0.5, 0.5)})
    with pytest.raises(RuntimeError, match="sigma_s and sigma_a must be"):
        mi.load_dict({"type": "bssrdf", "sigma_s": _bitmap(mi, -np.ones((2, 2, 3))),
                      "sigma_a": mi.ScalarColor3f(1.0, 1.0, 1.0)})
