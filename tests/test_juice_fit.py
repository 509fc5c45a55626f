"""``scatterlab fit juice``: recovery of production parameters from rendered photographs, and bad input.

A "photograph" is rendered at parameters drawn at random (fixed generator seed), with 4× the fit's
samples (16× in the 2-D test), another seed, a 1.25× exposure and sensor noise. The refined
concentration's error over ten photographs is 6.1 % rms at 128 spp since the coarse-to-fine scan (10.5 %
before: benchmarks/fit_coverage.py, benchmarks/RESULTS.md) in 1-D fits, so the issue's 15 % is ≈ 2.5σ
there. The 2-D fit of the first test spreads more at its truth (0.64 g/l, 4 days). With its photograph at
512 spp, six fits (three photograph seeds, two random streams of the renderer) erred by −18 % to +3.5 %,
rms 10.6 %: 15 % was ≈ 1.4σ, and a change of the renderer's random stream could flip it. So that
photograph is rendered at 2 048 spp (+20 s): six fits (three photograph seeds, fit seeds 0 and 10) then
erred by −12.2 % to +3.3 %, rms 6.7 %, and 15 % is ≈ 2.2σ (docs/notes/analysis-by-synthesis.md, "The 2-D
juice test's power"). A change that keeps the images keeps the test's result. A glass channel's refined
absorption spreads by ≈ 2.5 % at 64 spp (docs/fit.md), ≈ 3.6 % at the test's 32, so 15 % is ≈ 4σ. The
interval's coverage is measured by benchmarks/fit_coverage.py (10 of 10 juice fits) and asserted on a fast
synthetic renderer in tests/test_fit.py; here the tests check the issue's criteria.
"""

import json

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.cli import main
from scatterlab.compare import Region
from scatterlab.fit.synthesis import NOISE_SEED_PAIRS, REFINE_REPLICATES
from scatterlab.fit.liquid_glass import LiquidRenderer, downsample, fit_liquid, fit_parameters
from scatterlab.materials import get_liquid
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

pytestmark = pytest.mark.slow
JUICE_PARAMETERS = fit_parameters(get_liquid("juice"))
WIDTH, HEIGHT = 64, 48
FIT_SPP = 128
#: The 2-D test's photograph: its Monte Carlo noise at 4 × FIT_SPP was a large share of that fit's error.
PHOTOGRAPH_SPP_2D = 16 * FIT_SPP
#: The glass and its shadow on the table, in the 64×48 framing.
GLASS_AND_SHADOW = Region(patch=(18, 8, 36, 36))


def _photograph(description: LiquidGlassScene, *, seed: int, spp: int = 4 * FIT_SPP, params: dict | None = None) -> np.ndarray:
    """A "photograph": more samples and another seed than the fit, 1.25× exposure, sensor noise."""
    image = LiquidRenderer(description, width=WIDTH, height=HEIGHT, spp=spp)(params or {}, 10_000 + seed)
    return 1.25 * image + np.random.default_rng(seed).normal(0.0, 0.005, image.shape)


def test_recovers_concentration_and_storage_from_a_photograph():
    rng = np.random.default_rng(2026)
    concentration = float(np.exp(rng.uniform(np.log(0.5), np.log(2.0))))
    storage_days = float(rng.choice(JUICE_PARAMETERS["storage_days"].grid))
    truth = LiquidGlassScene().with_liquid(concentration_g_per_l=concentration, storage_days=storage_days)
    result = fit_liquid(_photograph(truth, seed=1, spp=PHOTOGRAPH_SPP_2D), GLASS_AND_SHADOW, spp=FIT_SPP,
                        progress=False)
    assert result.estimate["storage_days"] == storage_days
    assert result.estimate["concentration"] == pytest.approx(concentration, rel=0.15)
    low, high = result.uncertainty["concentration"]
    assert low < result.estimate["concentration"] < high and not result.warnings
    grid = len(JUICE_PARAMETERS["concentration"].grid) * len(JUICE_PARAMETERS["storage_days"].grid)
    # in full renders: grid pairs, per replicate ≤ 4 Gauss–Newton steps of 6 renders, the noise floor — of
    # which the coarse-to-fine scan renders at most half
    assert result.samples <= FIT_SPP * (2 * grid + REFINE_REPLICATES * 4 * 6 + 2 * NOISE_SEED_PAIRS) / 2
    assert {row["spp"] for row in result.table} == {FIT_SPP // 4, FIT_SPP}


@pytest.mark.parametrize("channel, method", [("glass_sigma_a_red_per_m", "grid+refine"),
                                             ("glass_sigma_a_red_per_m", "gradient")])
def test_recovers_one_channel_of_the_glass_absorption(channel, method):
    """Both refinements — finite differences, and prbvolpath's reverse-mode gradients."""
    truth = float(np.random.default_rng(len(channel)).uniform(40.0, 300.0))
    photo = _photograph(LiquidGlassScene(), seed=2, spp=4 * 32, params={channel: truth})
    result = fit_liquid(photo, GLASS_AND_SHADOW, parameters=(channel,), spp=32, method=method, progress=False)
    assert result.estimate[channel] == pytest.approx(truth, rel=0.15)
    low, high = result.uncertainty[channel]
    assert low < result.estimate[channel] < high and not result.warnings


def test_a_landscape_without_information_is_reported_flat():
    # A corner of plain backdrop far from the glass: only the exposure match over the whole image
    # ties it to the concentration, far below the noise of 6×6 pixels (a 12×10 patch still
    # narrows it to a factor of ~8 at 16 spp).
    photo = _photograph(LiquidGlassScene(), seed=3, spp=64)
    result = fit_liquid(photo, Region(patch=(0, 0, 6, 6)), parameters=("concentration",), spp=16, progress=False)
    assert any("flat along concentration" in w for w in result.warnings)


def test_downsampling_averages_whole_blocks():
    image = np.arange(12 * 8 * 3, dtype=float).reshape(12, 8, 3)[:11]  # 11 rows: the last one is cropped
    small = downsample(image, 2)
    assert small.shape == (5, 4, 3)
    assert np.allclose(small[0, 0], image[:2, :2].mean(axis=(0, 1)))
    assert np.allclose(small[4, 3], image[8:10, 6:8].mean(axis=(0, 1)))
    with pytest.raises(ScatterLabError, match="smaller than one"):
        downsample(image[:1], 2)


def test_unknown_pixel_filters_are_refused():
    from scatterlab.render.scenes.liquid_glass import load_scene

    with pytest.raises(ScatterLabError, match="unknown pixel filter"):
        load_scene(LiquidGlassScene(), width=8, height=6, pixel_filter="mitchell")


def test_unknown_parameters_are_refused():
    with pytest.raises(ScatterLabError, match="unknown fit parameter"):
        fit_liquid(np.zeros((48, 64, 3)), Region(), parameters=("viscosity",))


def test_cli_fits_a_rendered_photograph_and_reports_json(tmp_path, capsys):
    from scatterlab.render.io import write_image_pair

    photo = _photograph(LiquidGlassScene().with_liquid(concentration_g_per_l=0.15, storage_days=9.5), seed=3, spp=32)
    write_image_pair(tmp_path / "photo.png", photo.astype(np.float32))
    code = main(["fit", "juice", str(tmp_path / "photo.exr"), "--patch", "26,14,12,20", "--params", "concentration",
                 "--method", "grid", "--spp", "8", "--json", "--plot", str(tmp_path / "landscape.png")])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"estimate", "error", "table"} and "concentration" in out["estimate"]
    assert len(out["table"]) == len(JUICE_PARAMETERS["concentration"].grid)
    assert all(set(row) == {"concentration", "rmse", "cost", "spp"} for row in out["table"])
    assert out["samples"] > 0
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
        from scatterlab.exr import write_exr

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
