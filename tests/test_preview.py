"""Denoised previews (render --denoise): guides that see the medium through the glass, a denoiser that lowers
the error against a known answer, and a preview file that compare and fit refuse."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.render.plugins import register


@pytest.fixture(scope="module")
def mi():
    return register()


def _furnace(mi, spp: int):
    """A lossless chromatic medium in a glass ball under a uniform sky: every pixel is exactly 1."""
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "volpath_mnee", "max_depth": -1},
        "sensor": {"type": "perspective", "fov": 30,
                   "to_world": mi.ScalarTransform4f().look_at(origin=[0, -4, 0], target=[0, 0, 0], up=[0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 48, "height": 48, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": spp}},
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
        "ball": {"type": "sphere", "radius": 1.0, "bsdf": {"type": "dielectric", "int_ior": 1.33},
                 "interior": {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [0.25, 0.5, 1.0]},
                              "scale": 4.0, "albedo": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}},
    })


def test_guides_see_the_medium_through_the_glass(mi):
    """Inside the glass of liquid the albedo guide is the liquid's σs/σt exactly (not the glass's 0), the
    normal a unit vector; the table keeps its own reflectance."""
    from scatterlab.render.preview import guides
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene, scene_optics

    description = LiquidGlassScene()
    albedo, normal = guides(load_scene(description, width=48, height=36), spp=4)
    liquid = scene_optics(description).liquid
    expected = liquid.sigma_s_per_m / (liquid.sigma_s_per_m + liquid.sigma_a_per_m)
    mask = liquid_mask(description, width=48, height=36)
    inner = mask & np.roll(mask, 2, 0) & np.roll(mask, -2, 0) & np.roll(mask, 2, 1) & np.roll(mask, -2, 1)
    np.testing.assert_allclose(albedo[inner], np.broadcast_to(expected, albedo[inner].shape), rtol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=-1), 1.0, atol=1e-5)
    # away from the glass: the studio's table (its own grey), not the sky's 1 or the glass's 0
    bottom = albedo[-3:].reshape(-1, 3)
    np.testing.assert_allclose(bottom, description.studio.table_albedo, rtol=1e-5)


def test_the_denoised_furnace_is_closer_to_its_exact_answer(mi):
    """At 4 spp the raw furnace image scatters about 1; the denoised one is at least 3 times closer (RMSE)."""
    from scatterlab.render.preview import denoise, guides

    scene = _furnace(mi, 4)
    raw = np.asarray(mi.render(scene, spp=4, seed=3))
    albedo, normal = guides(scene)
    denoised = denoise(raw, albedo, normal)
    error_raw, error_denoised = np.sqrt(np.mean((raw - 1) ** 2)), np.sqrt(np.mean((denoised - 1) ** 2))
    assert error_denoised < error_raw / 3, (error_raw, error_denoised)


def test_render_denoise_writes_a_marked_preview_that_compare_refuses(cli, tmp_path):
    from scatterlab.compare.images import load_image

    out = tmp_path / "juice.png"
    code, _, err = cli("render", "juice", "--spp", "8", "--width", "40", "--height", "30", "--quiet", "--denoise",
                       "--out", str(out))
    assert code == 0, err
    preview = tmp_path / "juice.preview.png"
    assert out.is_file() and (tmp_path / "juice.exr").is_file() and preview.is_file()
    assert "denoised preview" in err
    with pytest.raises(ScatterLabError, match="denoised preview"):
        load_image(preview)
    load_image(out)  # the raw render stays usable
    code, _, err = cli("compare", str(out), str(preview))
    assert code != 0 and "denoised preview" in err
    # the preview is an output like the others: never overwritten unasked, and checked before rendering
    code, _, err = cli("render", "juice", "--spp", "8", "--width", "40", "--height", "30", "--quiet", "--denoise",
                       "--out", str(tmp_path / "other.png"))
    assert code == 0
    (tmp_path / "third.preview.png").write_bytes(b"mine")
    code, _, err = cli("render", "juice", "--spp", "8", "--width", "40", "--height", "30", "--quiet", "--denoise",
                       "--out", str(tmp_path / "third.png"))
    assert code != 0 and "already exists" in err and not (tmp_path / "third.exr").exists()
