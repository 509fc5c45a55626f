"""A user's install: the wheel built from this tree holds the package and declares its dependencies, and
installed into a fresh environment, plain Mitsuba loads ScatterLab's plugins from it and renders an example."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from email.parser import Parser
from importlib.metadata import version
from pathlib import Path

import pytest
from packaging.requirements import Requirement

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "scatterlab"


def _run(*command: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(list(command), capture_output=True, text=True, timeout=900, **kwargs)


def test_the_wheel_installs_and_plain_mitsuba_uses_its_plugins(tmp_path):
    built = _run(sys.executable, "-m", "build", "--wheel", "--outdir", str(tmp_path / "dist"), str(ROOT))
    assert built.returncode == 0, built.stderr[-2000:]
    wheel = next((tmp_path / "dist").glob("scatterlab-*-py3-none-any.whl"))  # pure Python: no compiled parts
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        metadata = Parser().parsestr(archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode())
    sources = {f"scatterlab/{path.relative_to(PACKAGE).as_posix()}" for path in PACKAGE.rglob("*")
               if path.is_file() and "__pycache__" not in path.parts}
    assert sources <= names, sorted(sources - names)[:10]  # every module, page and vendored script
    declared = {str(Requirement(r)) for r in metadata.get_all("Requires-Dist") if "extra ==" not in r}
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert declared == {str(Requirement(r)) for r in project}  # what `pip install` of the wheel resolves
    for requirement in map(Requirement, declared):  # … and this environment, which runs it below, satisfies
        assert version(requirement.name) in requirement.specifier, requirement

    # A fresh environment with the wheel installed; its dependencies are this one's, through a .pth (which
    # does not read this environment's own .pth files, so this checkout's editable ScatterLab stays out).
    venv = tmp_path / "venv"
    assert _run(sys.executable, "-m", "venv", "--without-pip", str(venv)).returncode == 0
    python = venv / "bin" / "python"
    site = Path(_run(str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip())
    (site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    installed = _run(sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-index", "--target", str(site),
                     str(wheel))
    assert installed.returncode == 0, installed.stderr[-2000:]
    code = ("import numpy as np, mitsuba as mi; mi.set_variant('llvm_ad_rgb'); import scatterlab, scatterlab.mitsuba;"
            "image = np.asarray(mi.render(mi.load_file('examples/juice_block.xml', spp='4', width='32', height='24')));"
            "print(scatterlab.__file__); print(image.shape, bool(np.isfinite(image).all()), float(image.mean()) > 0.01)")
    used = _run(str(python), "-c", code, cwd=ROOT, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert used.returncode == 0, used.stderr[-2000:]
    location, *shown = used.stdout.split()
    assert Path(location).is_relative_to(site)  # the wheel's copy, not this checkout's
    assert shown == ["(24,", "32,", "3)", "True", "True"]


BLOCK_EXTRAS = '''
import importlib.abc, sys

class Absent(importlib.abc.MetaPathFinder):
    """As if the extras were not installed."""

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in ("ray", "aiohttp", "trimesh"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, Absent())
from scatterlab.cli import main
sys.exit(main(sys.argv[1:]))
'''


def _without_extras(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return _run(sys.executable, "-c", BLOCK_EXTRAS, *args, cwd=cwd)


def test_the_extras_are_declared_once_and_name_their_modules():
    from scatterlab.extras import EXTRAS

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert set(declared) - {"test", "docs", "all"} == set(EXTRAS)  # test, docs: for developers
    assert declared["all"] == [f"scatterlab[{','.join(EXTRAS)}]"]
    for extra, (_, modules) in EXTRAS.items():
        assert sorted(Requirement(r).name for r in declared[extra]) == sorted(modules)


def test_the_core_install_works_without_the_extras_and_names_the_missing_one(tmp_path):
    optics = _without_extras("optics", "juice", "--json", cwd=tmp_path)
    assert optics.returncode == 0, optics.stderr[-2000:]
    assert "sigma_s_per_m" in optics.stdout
    rendered = _without_extras("render", "juice", "--width", "16", "--height", "12", "--spp", "2", "--out", "j.png",
                               cwd=tmp_path)
    assert rendered.returncode == 0, rendered.stderr[-2000:]
    assert (tmp_path / "j.exr").is_file()
    for command, extra in ((("view",), "web"), (("paint",), "web"),
                           (("sweep", "render", "--liquid", "juice", "--vary", "concentration=0.5,1", "--out", "s"), "ray")):
        refused = _without_extras(*command, cwd=tmp_path)
        assert refused.returncode != 0 and "Traceback" not in refused.stderr, refused.stderr[-2000:]
        assert refused.stderr.strip().count("\n") == 0 and f"pip install 'scatterlab[{extra}]'" in refused.stderr
