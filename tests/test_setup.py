"""The environment the two make commands build: import hygiene and Dr.Jit's CPU backend."""

import os
import subprocess
import sys

from scatterlab.render.llvm import MIN_LLVM_MAJOR, _major_from_name, find_libllvm


def _python(code: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


def test_physics_modules_never_import_mitsuba_or_drjit():
    probe = _python(
        "import sys, scatterlab.color, scatterlab.optics, scatterlab.materials, scatterlab.cli;"
        "from scatterlab.materials.apple_juice import apple_juice_optics; apple_juice_optics(1.0, 4);"
        "print(sorted(m for m in ('mitsuba', 'drjit') if m in sys.modules))"
    )
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "[]"


def test_llvm_version_is_read_from_library_names():
    assert _major_from_name("/usr/lib/x86_64-linux-gnu/libLLVM-19.so.1") == 19
    assert _major_from_name("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1") == 19
    assert _major_from_name("/usr/lib/llvm-16/lib/libLLVM.so") == 16
    assert _major_from_name("/usr/lib/libLLVM-15.so") == 15


def test_a_new_enough_libllvm_is_installed_and_drjit_runs_on_it():
    path = find_libllvm()
    assert path is not None, "make setup should have installed libLLVM >= 16"
    assert _major_from_name(path) >= MIN_LLVM_MAJOR
    probe = _python(
        "import drjit as dr; from drjit.llvm import Float, UInt32;"
        "assert dr.has_backend(dr.JitBackend.LLVM);"
        "x = dr.arange(Float, 1000); print(dr.sum(x * 2)[0])",
        env={"DRJIT_LIBLLVM_PATH": path},
    )
    assert probe.returncode == 0, probe.stderr
    assert float(probe.stdout) == 999000.0  # 2 · Σ_{k<1000} k


_WIDTH_PROBE = """
import ctypes, json, sys
from pathlib import Path
import numpy as np
from scatterlab.render.backend import mitsuba
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, load_scene
mi = mitsuba("llvm_ad_rgb")
import drjit as dr
core = ctypes.CDLL(str(Path(dr.__file__).with_name("libdrjit-core.so")))
width = core._Z21jit_llvm_vector_widthv
width.restype = ctypes.c_uint32
image = np.asarray(mi.render(load_scene(LiquidGlassScene(), width=16, height=12), spp=4, seed=3))
walk = np.asarray(mi.render(load_scene(LiquidGlassScene(), width=48, height=36, integrator_properties={"nee": False}),
                            spp=8, seed=1))
np.savez(sys.argv[1], image=image, walk=walk)
print(width())
"""


def test_the_cpu_kernels_vector_width_can_be_chosen_and_images_do_not_depend_on_it(tmp_path):
    """SCATTERLAB_LLVM_TARGET=avx2 compiles 8-lane kernels on an AVX-512 machine (how the suite runs at AVX2
    width); each sample's random numbers follow its index, not its lane, so the image is the same up to float
    rounding (math functions vectorise differently at each width). The walks alone (``nee`` off) match on a
    larger image (measured 3·10⁻⁶ at most). With chain NEE, a contribution whose roulette draw or Newton
    residual lands within rounding of its threshold can go either way: on 48×36 at 8 spp 141 of 5 184 values
    differed (by up to 0.014 in radiance); the 16×12 probe has none (6·10⁻⁶)."""
    import numpy as np
    import pytest

    from scatterlab.render.llvm_target import TARGETS

    runs = {}
    for target in ("native", "avx2"):
        probe = _python(_WIDTH_PROBE.replace("sys.argv[1]", repr(str(tmp_path / f"{target}.npz"))),
                        env={"SCATTERLAB_LLVM_TARGET": target})
        if target == "avx2" and "lacks avx2" in probe.stderr:
            pytest.skip("this CPU has no AVX2")
        assert probe.returncode == 0, probe.stderr[-2000:]
        runs[target] = int(probe.stdout.split()[-1])
    assert runs["avx2"] == TARGETS["avx2"][2] == 8
    native, avx2 = np.load(tmp_path / "native.npz"), np.load(tmp_path / "avx2.npz")
    for name in ("image", "walk"):
        assert np.allclose(native[name], avx2[name], rtol=1e-4, atol=1e-6), name
    unknown = _python("from scatterlab.render.backend import mitsuba; mitsuba('llvm_ad_rgb')",
                      env={"SCATTERLAB_LLVM_TARGET": "avx1024"})
    assert unknown.returncode != 0 and "not a known target" in unknown.stderr
