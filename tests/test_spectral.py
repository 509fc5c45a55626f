"""Every plugin in the spectral variant (issue 23): the examples render, volpath_mnee passes a white furnace and
agrees with Mitsuba's volpathmis on the juice glass, grey scenes render as in RGB, RGB data become bounded
spectra, and ``render juice --spectral`` feeds the liquid's spectra to the medium.

The renders run in subprocesses (:mod:`spectral_checks`), one per variant: a process holds one variant.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scatterlab.brdf.merl import write_merl
from scatterlab.brdf.synthetic import PRESETS

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
#: |z| limit of a comparison of two independent estimates (each a mean of 12 passes).
Z_LIMIT = 4.0


@pytest.fixture(scope="module")
def checks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("spectral")
    red = write_merl(PRESETS["red-plastic"].table("red-plastic"), folder / "red.binary")
    grey = write_merl(PRESETS["white-lambert"].table("white-lambert"), folder / "grey.binary")
    out = {}
    for variant in ("llvm_ad_rgb", "llvm_ad_spectral"):
        result = subprocess.run([sys.executable, str(ROOT / "tests" / "spectral_checks.py"), variant, str(red), str(grey)],
                                capture_output=True, text=True, timeout=1200, env=os.environ, cwd=ROOT)
        assert result.returncode == 0, result.stderr[-3000:]
        out[variant] = json.loads(result.stdout.splitlines()[-1])
    return out


def _z(a, b) -> np.ndarray:
    """z-scores of the difference of two sets of per-pass means (passes on axis 0)."""
    a, b = np.asarray(a), np.asarray(b)
    se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
    return np.abs(a.mean(axis=0) - b.mean(axis=0)) / np.maximum(se, 1e-12)


def test_every_example_renders_in_both_variants(checks):
    for variant, result in checks.items():
        for name, (finite, mean, _) in result["examples"].items():
            assert finite and mean > 0.01, (variant, name, mean)
        assert result["examples"]["merl_sphere"][2] > 2.0, variant  # the red MERL table stays red


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "llvm_ad_spectral"])
def test_volpath_mnee_passes_a_white_furnace_in_both_variants(checks, variant):
    """The lossless ball's σt differs 16-fold between channels, so the hero channel's free flights and the
    spectral MIS weights are exercised: each channel must still see exactly the environment."""
    passes = np.asarray(checks[variant]["ball_and_sky"])  # (passes, [ball, sky], 3)
    ratio = passes[:, 0] / passes[:, 1]
    error = ratio.std(axis=0, ddof=1) / np.sqrt(len(ratio))
    assert np.all(np.abs(ratio.mean(axis=0) - 1.0) < Z_LIMIT * error + 1e-4), (ratio.mean(axis=0), error)


def test_grey_scenes_render_alike_in_rgb_and_spectral(checks):
    """A flat spectrum is the same in every wavelength, so grey bssrdf (a dipole, the tabulated and the forward
    model), merl and medium scenes must render the same colour in both variants (Mitsuba turns grey RGB into flat spectra)."""
    rgb, spectral = checks["llvm_ad_rgb"], checks["llvm_ad_spectral"]
    for key in ("spheres", "cube", "tabulated", "forward"):
        z = _z(rgb[key], spectral[key])
        assert np.all(z < Z_LIMIT), (key, np.round(z, 2), np.mean(rgb[key], axis=0), np.mean(spectral[key], axis=0))


def test_volpath_mnee_agrees_with_volpathmis_on_the_spectral_juice_glass(checks):
    glass = checks["llvm_ad_spectral"]["juice_glass"]
    z = _z(glass["volpath_mnee"], glass["volpathmis"])
    assert np.all(z < Z_LIMIT), np.round(z, 2)


def test_rgb_data_become_flat_grey_and_bounded_spectra(checks):
    basis = checks["llvm_ad_spectral"]
    assert basis["grey_min"] == pytest.approx(0.37, abs=1e-6) and basis["grey_max"] == pytest.approx(0.37, abs=1e-6)
    assert basis["random_min"] >= 0.0 and basis["random_max"] <= 1.0 + 1e-6


def test_render_juice_spectral_from_the_cli(tmp_path):
    out = tmp_path / "juice.exr"
    command = [sys.executable, "-m", "scatterlab", "render", "juice", "--spectral", "--spp", "4", "--width", "24",
               "--height", "18", "--out", str(out), "--quiet", "--json"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, env=os.environ, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert out.exists() and json.loads(result.stdout)["spp"] == 4
    refused = subprocess.run([sys.executable, "-m", "scatterlab", "render", "juice-grid", "--spectral", "--executor",
                              "ray", "--out", str(tmp_path / "sheet.png")],
                             capture_output=True, text=True, timeout=600, env=os.environ, cwd=ROOT)
    assert refused.returncode != 0 and "--spectral renders in this process" in refused.stderr
