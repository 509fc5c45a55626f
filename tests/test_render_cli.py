"""``scatterlab render``: outputs, interruption, overwrite protection and bad input."""

import json
import os
import signal
import subprocess
import sys
import time

import imageio.v3 as iio
import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.exr import read_exr
from scatterlab.render.io import to_srgb8, write_image_pair

pytestmark = pytest.mark.slow
SMALL = ["--width", "32", "--height", "24", "--quiet"]


def test_render_writes_a_linear_exr_and_an_srgb_png(cli, tmp_path):
    out = tmp_path / "juice.png"
    code, stdout, err = cli("render", "juice", "--concentration", "0.5", "--spp", "8", *SMALL, "--out", str(out),
                            "--json", "--save-scene", str(tmp_path / "scene.json"))
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["spp"] == 8 and not summary["interrupted"]
    linear = read_exr(tmp_path / "juice.exr")
    png = iio.imread(out)
    assert linear.shape == (24, 32, 3) and png.shape == (24, 32, 3) and png.dtype == np.uint8
    assert np.array_equal(png, to_srgb8(linear))  # the PNG is the EXR shown in sRGB
    assert json.loads((tmp_path / "scene.json").read_text())["liquid"]["concentration_g_per_l"] == 0.5


def test_existing_outputs_are_not_overwritten(cli, tmp_path):
    out = tmp_path / "juice.exr"
    out.write_bytes(b"precious")
    code, _, err = cli("render", "juice", "--spp", "4", *SMALL, "--out", str(out))
    assert code == 2 and "already exists" in err and out.read_bytes() == b"precious"
    code, _, err = cli("render", "juice", "--spp", "4", *SMALL, "--out", str(out), "--overwrite")
    assert code == 0, err
    assert read_exr(out).shape == (24, 32, 3)


def test_scene_file_drives_the_render(cli, tmp_path):
    """The image is the library's render of the file's scene (same seed), not of the default one."""
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.registry import read_scene
    from scatterlab.render.scenes.liquid_glass import load_scene

    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({"juice": {"concentration_g_per_l": 2.0}, "camera": {"distance_m": 0.6}}))
    code, _, err = cli("render", "juice", "--scene", str(scene), "--spp", "4", *SMALL, "--out", str(tmp_path / "a.exr"),
                       "--save-scene", str(tmp_path / "used.json"))
    assert code == 0, err
    used = read_scene(tmp_path / "used.json", kinds=("liquid",))
    assert used.liquid.parameters["concentration_g_per_l"] == 2.0 and used.camera.distance_m == 0.6
    code, _, err = cli("render", "juice", "--spp", "4", *SMALL, "--out", str(tmp_path / "default.exr"))
    assert code == 0, err
    expected = ProgressiveRenderer(load_scene(used, width=32, height=24), spp_per_pass=4, seed=0).run(spp=4).image
    image = read_exr(tmp_path / "a.exr")
    assert np.allclose(image, expected, rtol=1e-3, atol=1e-5)
    assert not np.allclose(image, read_exr(tmp_path / "default.exr"), rtol=0.05, atol=1e-3)


def test_rr_weight_reaches_the_integrator(cli, tmp_path):
    """``--rr-weight`` renders what the library renders with that integrator property (same seed), which is
    not the default's image: the roulette's decisions differ."""
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, load_scene

    code, _, err = cli("render", "juice", "--rr-weight", "0.25", "--spp", "4", *SMALL, "--out", str(tmp_path / "a.exr"))
    assert code == 0, err
    image = read_exr(tmp_path / "a.exr")

    def library(properties):
        scene = load_scene(LiquidGlassScene(), width=32, height=24, integrator_properties=properties)
        return ProgressiveRenderer(scene, spp_per_pass=4, seed=0).run(spp=4).image

    assert np.allclose(image, library({"rr_weight": 0.25}), rtol=1e-3, atol=1e-5)
    assert not np.allclose(image, library(None), rtol=0.05, atol=1e-3)
    with pytest.raises(ScatterLabError, match=r"rr_weight in \(0, 1\]"):  # the plugin's refusal, unwrapped
        library({"rr_weight": 2.0})


BAD = [
    (["--spp", "-4"], "[1, "),
    (["--spp", "0"], "[1, "),
    (["--storage-days", "30"], "[4, 27]"),
    (["--storage-days", "4", "--peeled"], "9.5"),
    (["--width", "abc"], "not an integer"),
    (["--out", "/no/such/folder/x.png"], "does not exist"),
    (["--out", "picture.jpg"], ".png or .exr"),
    (["--rr-weight", "0"], "(0, 1]"),
    (["--rr-weight", "1.5"], "(0, 1]"),
    (["--rr-weight", "0.5", "--integrator", "volpathmis"], "property of volpath_mnee"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_bad_input_exits_2_before_rendering(cli, tmp_path, args, message):
    full = ["render", "juice", "--quiet"] + args
    if "--out" not in args:
        full += ["--out", str(tmp_path / "x.png")]
    code, out, err = cli(*full)
    assert code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("text, message", [("{oops", "not valid JSON"), ('{"glass": {"height_m": 5}}', "glass.height_m")])
def test_malformed_scene_files_exit_2(cli, tmp_path, text, message):
    scene = tmp_path / "bad.json"
    scene.write_text(text)
    code, _, err = cli("render", "juice", "--scene", str(scene), "--out", str(tmp_path / "x.png"))
    assert code == 2 and message in err


def test_ctrl_c_leaves_a_valid_partial_image(tmp_path):
    out = tmp_path / "partial.png"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "scatterlab", "render", "juice", "--spp", "100000", "--width", "48",
                             "--height", "36", "--out", str(out), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 120
    seen = ""
    while time.time() < deadline and "8/100000" not in seen:  # let two passes finish
        seen += proc.stderr.read(1) or ""
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, seen + stderr
    assert stdout.strip(), seen + stderr
    summary = json.loads(stdout)
    assert summary["interrupted"] and summary["spp"] >= 4
    assert iio.imread(out).shape == (36, 48, 3)
    assert np.isfinite(read_exr(out.with_suffix(".exr"))).all()


def test_juice_grid_contact_sheet(cli, tmp_path):
    out = tmp_path / "grid.png"
    code, stdout, err = cli("render", "juice-grid", "--concentrations", "0,1", "--storage-days", "4,27", "--spp", "4",
                            "--width", "32", "--height", "24", "--quiet", "--out", str(out), "--json")
    assert code == 0, err
    cells = json.loads(stdout)["cells"]
    assert [(c["concentration_g_per_l"], c["storage_days"]) for c in cells] == [(0, 4), (1, 4), (0, 27), (1, 27)]
    assert iio.imread(out).ndim == 3


def test_image_pair_round_trip(tmp_path):
    image = np.random.default_rng(0).uniform(0, 4, size=(5, 7, 3)).astype(np.float32)
    png, exr = write_image_pair(tmp_path / "x.exr", image)
    assert np.array_equal(read_exr(exr), image)
    assert np.array_equal(iio.imread(png), to_srgb8(image))
