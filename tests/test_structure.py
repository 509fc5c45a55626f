"""The house: imports point down the floors, no module imports another in a circle, CLI choices come
from their registries."""

import argparse
import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1] / "src"
NUMPY_LAYERS = ("scatterlab.color", "scatterlab.optics", "scatterlab.bssrdf", "scatterlab.geometry",
                "scatterlab.materials", "scatterlab.compare", "scatterlab.brdf", "scatterlab.capture", "scatterlab.errors", "scatterlab.files",
                "scatterlab.exr")


@pytest.mark.parametrize("package", NUMPY_LAYERS)
def test_the_numpy_layers_never_import_mitsuba_or_drjit(package):
    code = ("import importlib, pkgutil, sys; p = importlib.import_module(%r);"
            "[importlib.import_module(m.name) for m in pkgutil.walk_packages(getattr(p, '__path__', []), p.__name__ + '.')];"
            "print(sorted(m for m in ('mitsuba', 'drjit') if m in sys.modules))") % package
    probe = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=os.environ)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "[]"


def _import_graph() -> dict[str, set[str]]:
    modules = {}
    for path in SOURCE.rglob("*.py"):
        name = ".".join(path.relative_to(SOURCE).with_suffix("").parts)
        modules[name.removesuffix(".__init__")] = path
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):  # imports inside functions count too
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(parts + ([base] if base else []))
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            graph[name] |= {t for t in targets if t in modules and t != name}
    return graph


def test_no_module_imports_another_in_a_circle():
    graph = _import_graph()
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for v in graph:
        if v not in index:
            visit(v)
    assert circles == []


def _choices(parser: argparse.ArgumentParser, path: tuple[str, ...], flag: str):
    for name in path:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[name]
    if flag == "COMMAND":
        return tuple(next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices)
    return tuple(next(a for a in parser._actions if flag in a.option_strings).choices)


def test_every_cli_choice_list_is_its_registry():
    from scatterlab.brdf.synthetic import PRESETS as BRDF_PRESETS
    from scatterlab.bssrdf.models import MODELS
    from scatterlab.cli import build_parser
    from scatterlab.distributed.executors import EXECUTORS
    from scatterlab.fit.synthesis import METHODS as FIT_METHODS
    from scatterlab.materials import names as liquids
    from scatterlab.optics.mie import HOST_ABSORPTION_TREATMENTS
    from scatterlab.render.backend import VARIANTS
    from scatterlab.render.integrators import INTEGRATORS
    from scatterlab.render.merl import INTERPOLATIONS, RGB_READINGS, SAMPLING
    from scatterlab.render.scenes.translucent import LIGHTS, METHODS, PROGRESSIVE_METHODS
    from scatterlab.render.sss import ESTIMATORS
    from scatterlab.stable_rt.names import SCENES, TECHNIQUES

    parser = build_parser()
    expected = {
        (("sss", "render"), "--model"): tuple(MODELS), (("sss", "render"), "--estimator"): ESTIMATORS,
        (("sss", "compare"), "--estimator"): ESTIMATORS, (("sss", "render"), "--method"): METHODS,
        (("sss", "render"), "--light"): LIGHTS, (("sss", "render"), "--variant"): VARIANTS,
        (("render", "juice"), "--variant"): VARIANTS, (("render", "milk"), "--integrator"): INTEGRATORS,
        (("view",), "--variant"): VARIANTS, (("view",), "--integrator"): INTEGRATORS,
        (("stable", "run"), "--technique"): TECHNIQUES, (("stable", "run"), "--scene"): SCENES,
        (("fit", "milk"), "--method"): FIT_METHODS, (("optics", "milk"), "--host-absorption"): HOST_ABSORPTION_TREATMENTS,
        (("brdf", "render"), "--sampling"): SAMPLING, (("brdf", "render"), "--interpolation"): INTERPOLATIONS,
        (("brdf", "render"), "--rgb"): RGB_READINGS, (("brdf", "render"), "--variant"): VARIANTS,
        (("brdf", "synth"), "--preset"): (*BRDF_PRESETS, "all"),
        (("sweep", "render"), "--executor"): EXECUTORS, (("fit", "juice"), "--executor"): EXECUTORS,
        (("sweep", "render"), "--integrator"): INTEGRATORS, (("sweep", "render"), "--variant"): VARIANTS,
        (("sweep", "sss"), "--method"): PROGRESSIVE_METHODS, (("sweep", "sss"), "--estimator"): ESTIMATORS,
        (("render", "grid"), "--executor"): EXECUTORS,
    }
    for (path, flag), registry in expected.items():
        assert _choices(parser, path, flag) == tuple(registry), (path, flag)
    for group, extra in (("optics", ("recipe", "mie")), ("render", ("recipe", "grid", "juice-grid", "scene")),
                         ("fit", ("recipe",))):
        assert set(_choices(parser, (group,), "COMMAND")) == set(liquids()) | set(extra), group


def test_every_stable_scene_name_has_its_builder():
    from scatterlab.stable_rt import scenes
    from scatterlab.stable_rt.names import SCENES

    assert all(callable(getattr(scenes, name)) for name in SCENES)


def test_plugins_register_in_one_place_and_not_with_the_variant():
    code = ("from scatterlab.render.backend import mitsuba; mi = mitsuba();"
            "import sys; print('volpath_mnee' in mi.PluginManager.instance().__repr__() if hasattr(mi, 'PluginManager') else '',"
            " 'scatterlab.render.integrators.volpath_mnee' in sys.modules);"
            "from scatterlab.render.plugins import register; register();"
            "mi.load_dict({'type': 'volpath_mnee'}); print('ok')")
    probe = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=os.environ)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.split()[-2:] == ["False", "ok"]


BLOCK_MITSUBA = '''
import importlib.abc, importlib.machinery, sys

class Refuse(importlib.abc.Loader):
    def create_module(self, spec):
        raise ImportError(f"{spec.name} is blocked in this test")

    def exec_module(self, module):
        raise ImportError(f"{module.__name__} is blocked in this test")

class BlockMitsuba(importlib.abc.MetaPathFinder):
    """Finds the packages (their data folders stay reachable) but refuses to import them."""

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] not in ("mitsuba", "drjit"):
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)
        if spec is not None:
            spec.loader = Refuse()
        return spec

sys.meta_path.insert(0, BlockMitsuba())
'''

NUMPY_FLOORS_AT_WORK = '''
import numpy as np
from scatterlab.exr import read_exr, write_exr
from scatterlab.compare import Region, compare, exposure_scale, load_image
from scatterlab.capture.calibration import calibrate, reference_xyz
from scatterlab.capture.probe import conductor_reflectance, metal_index, solid_angles
from scatterlab.brdf import read_merl, tabulate, write_merl
from scatterlab.bssrdf import Medium, total_diffuse_reflectance
from scatterlab.materials import get_liquid, names

rng = np.random.default_rng(7)
image = rng.uniform(0.05, 1.0, (24, 32, 3))
write_exr("image.exr", image)
assert np.allclose(read_exr("image.exr"), image, rtol=1e-6)
loaded = load_image("image.exr")
scores = compare(loaded, 1.02 * loaded, Region(patch=(4, 4, 16, 12)))
assert scores["rmse"] > 0 and np.isclose(exposure_scale(1.02 * loaded, loaded), 1 / 1.02, rtol=1e-6)

xyz, white = reference_xyz()
calibration = calibrate(xyz @ np.array([[0.9, 0.1, 0.0], [0.05, 0.9, 0.05], [0.0, 0.1, 0.9]]).T, degree=1)
assert calibration.per_patch.mean() < 1.0

assert np.isclose(solid_angles(64).sum(), 4 * np.pi, rtol=1e-6)
assert np.all((conductor_reflectance(np.array([1.0, 0.3]), metal_index("chrome")) > 0.4))

lambertian = tabulate(lambda wi, wo: np.full(wi.shape[:-1] + (3,), 0.5 / np.pi))
write_merl(lambertian, "white.binary")
assert np.array_equal(read_merl("white.binary").stored, lambertian.stored)

r_d = total_diffuse_reflectance("directional", Medium(sigma_s=[200.0, 100.0], sigma_a=[1.0, 5.0], g=0.5, eta=1.3))
assert np.all((r_d > 0) & (r_d < 1))

for name in names():
    optics = get_liquid(name).optics()
    assert np.all(optics.sigma_s_per_m >= 0)
print("ok", sorted(m for m in ("mitsuba", "drjit") if m in sys.modules))
'''


def test_the_numpy_floors_work_with_mitsuba_blocked(tmp_path):
    """Call-time imports count too: EXRs, comparisons, calibration, probes, MERL files, dipoles and
    liquids all run in a process that cannot import Mitsuba or Dr.Jit."""
    script = BLOCK_MITSUBA + "import sys\n" + NUMPY_FLOORS_AT_WORK
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                          env=os.environ)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split() == ["ok", "[]"]
