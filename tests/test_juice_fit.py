"""``scatterlab fit juice``: the fit's mechanics and its handling of bad input.

Recovery of the production parameters from rendered photographs is not yet reliable
(docs/notes/analysis-by-synthesis.md), so no recovery test asserts it yet.
"""

import json

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.cli import main
from scatterlab.compare import Region
from scatterlab.compare.juice_fit import JUICE_PARAMETERS, JuiceRenderer, downsample, fit_juice
from scatterlab.render.scenes.juice_glass import JuiceGlassScene

pytestmark = pytest.mark.slow
WIDTH, HEIGHT = 64, 48
FIT_SPP = 32
def _photograph(concentration: float, storage_days: float, *, seed: int) -> np.ndarray:
    """A "photograph": more samples and another seed than the fit, 1.25× exposure, sensor noise."""
    truth = JuiceGlassScene().with_juice(concentration_g_per_l=concentration, storage_days=storage_days)
    image = JuiceRenderer(truth, width=WIDTH, height=HEIGHT, spp=4 * FIT_SPP)({}, 10_000 + seed)
    return 1.25 * image + np.random.default_rng(seed).normal(0.0, 0.005, image.shape)


def test_downsampling_averages_whole_blocks():
    image = np.arange(12 * 8 * 3, dtype=float).reshape(12, 8, 3)[:11]  # 11 rows: the last one is cropped
    small = downsample(image, 2)
    assert small.shape == (5, 4, 3)
    assert np.allclose(small[0, 0], image[:2, :2].mean(axis=(0, 1)))
    assert np.allclose(small[4, 3], image[8:10, 6:8].mean(axis=(0, 1)))
    with pytest.raises(ScatterLabError, match="smaller than one"):
        downsample(image[:1], 2)


def test_unknown_parameters_are_refused():
    with pytest.raises(ScatterLabError, match="unknown fit parameter"):
        fit_juice(np.zeros((48, 64, 3)), Region(), parameters=("viscosity",))


def test_cli_fits_a_rendered_photograph_and_reports_json(tmp_path, capsys):
    from scatterlab.render.io import write_image_pair

    photo = _photograph(0.15, 9.5, seed=3)
    write_image_pair(tmp_path / "photo.png", photo.astype(np.float32))
    code = main(["fit", "juice", str(tmp_path / "photo.exr"), "--patch", "26,14,12,20", "--params", "concentration",
                 "--method", "grid", "--spp", "8", "--json", "--plot", str(tmp_path / "landscape.png")])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"estimate", "error", "table"} and "concentration" in out["estimate"]
    assert len(out["table"]) == len(JUICE_PARAMETERS["concentration"].grid)
    assert all(set(row) == {"concentration", "rmse"} for row in out["table"])
    assert (tmp_path / "landscape.png").stat().st_size > 0


@pytest.mark.parametrize("problem, arguments, message", [
    ("unreadable", ["--patch", "0,0,4,4"], "cannot read image"),
    ("outside", ["--patch", "60,40,10,10"], "must lie inside"),
    ("empty mask", ["--mask", "MASK"], "selects no pixels"),
    ("nan", ["--patch", "0,0,4,4"], "NaN"),
    ("bad params", ["--patch", "0,0,4,4", "--params", "colour"], "unknown --params"),
])
def test_bad_input_exits_2_with_a_clear_message(tmp_path, capsys, problem, arguments, message):
    import imageio.v3 as iio

    photo = tmp_path / ("photo.exr" if problem == "nan" else "photo.png")
    if problem == "unreadable":
        photo.write_bytes(b"not an image")
    elif problem == "nan":
        from scatterlab.render.io import write_exr

        pixels = np.full((48, 64, 3), 0.5, np.float32)
        pixels[3, 3] = np.nan
        write_exr(photo, pixels)
    else:
        iio.imwrite(photo, np.full((48, 64, 3), 128, np.uint8))
    mask = tmp_path / "mask.png"
    iio.imwrite(mask, np.zeros((48, 64), np.uint8))
    arguments = [str(mask) if a == "MASK" else a for a in arguments]
    assert main(["fit", "juice", str(photo), *arguments]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
