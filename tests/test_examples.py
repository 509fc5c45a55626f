"""ScatterLab's plugins in plain Mitsuba: ``import scatterlab.mitsuba`` after ``mi.set_variant``, then the XML
scenes of ``examples/`` load and render."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scatterlab.brdf.merl import write_merl
from scatterlab.brdf.synthetic import PRESETS

pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=os.environ,
                          cwd=EXAMPLES.parent)


def test_every_example_loads_and_renders_in_plain_mitsuba(tmp_path):
    table = write_merl(PRESETS["red-plastic"].table("red-plastic"), tmp_path / "red.binary")
    code = f"""
import numpy as np, mitsuba as mi
mi.set_variant("llvm_ad_rgb")
import scatterlab.mitsuba
for name, extra in (("translucent_marble", {{}}), ("merl_sphere", {{"filename": {str(table)!r}}}), ("juice_block", {{}}),
                    ("textured_jade", {{}})):
    image = np.asarray(mi.render(mi.load_file(f"examples/{{name}}.xml", spp="8", width="48", height="36", **extra)))
    left = image[12:24, 8:20].mean(axis=(0, 1))
    print(name, bool(np.all(np.isfinite(image))), float(image.mean()), float(left[0] / max(left[2], 1e-6)))
"""
    result = _run(code)
    assert result.returncode == 0, result.stderr
    rows = {line.split()[0]: line.split()[1:] for line in result.stdout.splitlines()}
    assert set(rows) == {"translucent_marble", "merl_sphere", "juice_block", "textured_jade"}
    for name, (finite, mean, _) in rows.items():
        assert finite == "True" and float(mean) > 0.01, (name, mean)
    assert float(rows["merl_sphere"][2]) > 2.0  # the left sphere is the red MERL table


def test_registration_follows_the_users_variant_and_needs_one():
    result = _run("import scatterlab.mitsuba")
    assert result.returncode != 0 and "set a Mitsuba variant first" in result.stderr
    result = _run("import mitsuba as mi; mi.set_variant('scalar_rgb'); import scatterlab.mitsuba")
    assert result.returncode != 0 and "the current variant is scalar_rgb" in result.stderr
    result = _run("import mitsuba as mi; mi.set_variant('llvm_ad_rgb'); import scatterlab.mitsuba;"
                  "from scatterlab.render.plugins import register; register();"
                  "print(mi.variant(), type(mi.load_dict({'type': 'volpath_mnee'})).__name__)")
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["llvm_ad_rgb", "VolpathMNEE"]


def test_register_again_after_switching_variants_renders_in_each():
    """RGB → spectral → RGB in one process: the plugin classes follow the variant, and the RGB image returns."""
    code = """
import numpy as np, mitsuba as mi
means = []
for variant in ("llvm_ad_rgb", "llvm_ad_spectral", "llvm_ad_rgb"):
    mi.set_variant(variant)
    import scatterlab.mitsuba
    scatterlab.mitsuba.register()
    scene = mi.load_file("examples/translucent_marble.xml", spp="2", width="16", height="12")
    means.append(float(np.asarray(mi.render(scene, seed=1)).mean()))
print(*means)
"""
    result = _run(code)
    assert result.returncode == 0, result.stderr[-2000:]
    rgb, spectral, rgb_again = (float(v) for v in result.stdout.split())
    assert rgb == rgb_again and spectral > 0.05 and spectral != rgb


def test_a_database_material_by_name_is_the_explicit_coefficients():
    from scatterlab.materials.measured import material
    from scatterlab.render.plugins import register

    mi = register()
    by_name = mi.load_dict({"type": "bssrdf", "material": "marble", "scale": 2.0})
    medium = material("marble").medium(2.0)
    assert np.allclose(by_name.medium.sigma_s, medium.sigma_s) and by_name.medium.eta == medium.eta
    with pytest.raises(RuntimeError, match="not both"):
        mi.load_dict({"type": "bssrdf", "material": "marble", "eta": 1.5})
    with pytest.raises(RuntimeError, match="unknown"):
        mi.load_dict({"type": "bssrdf", "material": "granite"})


def test_an_artists_albedo_and_mean_free_path_become_the_model_s_coefficients():
    from scatterlab.bssrdf.reflectance import total_diffuse_reflectance
    from scatterlab.render.plugins import register

    mi = register()
    bsdf = mi.load_dict({"type": "bssrdf", "model": "better", "eta": 1.4,
                         "albedo": mi.ScalarColor3f(0.8, 0.5, 0.3), "mfp": mi.ScalarColor3f(4e-3, 2e-3, 1e-3)})
    assert np.allclose(total_diffuse_reflectance("better", bsdf.medium), [0.8, 0.5, 0.3], rtol=1e-3)
    assert np.allclose(1.0 / np.asarray(bsdf.medium.sigma_tr), [4e-3, 2e-3, 1e-3])
    with pytest.raises(RuntimeError, match="not material and albedo and mfp"):
        mi.load_dict({"type": "bssrdf", "material": "marble", "albedo": mi.ScalarColor3f(0.5, 0.5, 0.5),
                      "mfp": mi.ScalarColor3f(1e-3, 1e-3, 1e-3)})
