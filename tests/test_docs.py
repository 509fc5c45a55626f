"""What the manuals and docstrings show still runs: ``>>>`` examples as doctests, and every ``python``
snippet of the README and ``docs/`` (:mod:`doc_snippets`, one subprocess for all of them, since a
snippet may choose a Mitsuba variant)."""

from __future__ import annotations

import doctest
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from doc_snippets import blocks

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "src"
pytestmark = pytest.mark.xdist_group("docs")  # one worker runs the documents' subprocess once

DOCUMENTS = sorted(path for path in [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")] if "```python" in path.read_text())
MODULES = sorted(".".join(path.relative_to(SOURCE).with_suffix("").parts).removesuffix(".__init__")
                 for path in SOURCE.rglob("*.py") if ">>>" in path.read_text())


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_hold(name):
    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in doctest.DocTestFinder().find(module):
        runner.run(test)
    results = runner.summarize(verbose=False)
    assert results.attempted > 0 and results.failed == 0, name


@pytest.fixture(scope="module")
def snippet_report(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("snippets")
    result = subprocess.run([sys.executable, str(ROOT / "tests" / "doc_snippets.py"), *map(str, DOCUMENTS)],
                            capture_output=True, text=True, timeout=600, cwd=folder, env=os.environ)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.splitlines()[-1])


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda path: str(path.relative_to(ROOT)))
def test_the_python_snippets_run(document, snippet_report):
    results = snippet_report[str(document)]
    assert len(results) == len(blocks(document.read_text()))  # none was skipped after a failure
    for result in results:
        assert result["error"] is None, f"{document.name}, line {result['line']}:\n{result['error']}"


def test_every_document_and_module_with_examples_is_collected():
    assert {"README.md", "paint.md", "brdf.md"} <= {path.name for path in DOCUMENTS}
    assert "scatterlab.color.wavelengths" in MODULES and "scatterlab.bssrdf" in MODULES


def test_every_plugin_documents_its_parameters_in_mitsubas_format():
    """A plugin's docstring is its manual: a ``pluginparameters`` table of two-level bullets (name, |type|,
    description), as Mitsuba 3's plugins write theirs."""
    import re

    from scatterlab.render.plugins import PLUGIN_MODULES

    for module in PLUGIN_MODULES:
        source = (SOURCE / Path(*module.split("."))).with_suffix(".py").read_text()
        tables = [part.split("\n\n")[1] for part in source.split(".. pluginparameters::")[1:]]
        assert len(tables) == 1, module
        rows = re.findall(r"^\s*\* - (\w+)\n\s*- \|(\w+)\|\n\s*- \S", tables[0], re.M)
        assert rows and len(rows) == tables[0].count("* - "), (module, tables[0])


@pytest.mark.slow
def test_the_api_reference_builds_without_a_warning(tmp_path):
    """``make docs``: Sphinx over every public module's docstrings, warnings as errors, with the plugins'
    tables rendered as tables."""
    import shutil

    source = tmp_path / "api"
    shutil.copytree(ROOT / "docs" / "api", source, ignore=shutil.ignore_patterns("generated"))
    result = subprocess.run([sys.executable, "-m", "sphinx", "-q", "-E", "-W", "--keep-going", "-b", "html",
                             str(source), str(tmp_path / "html")], capture_output=True, text=True, timeout=600,
                            env={**os.environ, "PYTHONPATH": str(SOURCE)})
    assert result.returncode == 0, result.stderr[-4000:]
    page = (tmp_path / "html" / "generated" / "scatterlab.render.integrators.volpath_mnee.html").read_text()
    assert "<th" in page and "max_interfaces" in page and "Parameter" in page


#: The science floors whose public API (their ``__all__``) carries numpydoc sections.
DOCUMENTED_FLOORS = ("scatterlab.color", "scatterlab.optics", "scatterlab.bssrdf", "scatterlab.geometry",
                     "scatterlab.materials", "scatterlab.compare", "scatterlab.brdf", "scatterlab.capture",
                     "scatterlab.exr")
#: A source cited in the prose: an author and a year, e.g. "(Frisvad et al. 2007" or "Jensen et al. 2001".
CITATION = r"[A-Z][\w'’-]+(?: et al\.| & [A-Z][\w'’-]+|,? [A-Z][\w'’-]+)*,? (?:19|20)\d\d\b"


def _public_functions():
    import inspect

    for package in DOCUMENTED_FLOORS:
        module = importlib.import_module(package)
        for name in module.__all__:
            value = getattr(module, name)
            if inspect.isfunction(value):
                yield f"{value.__module__}.{name}"


@pytest.mark.parametrize("name", sorted(set(_public_functions())))
def test_public_functions_of_the_numpy_floors_document_parameters_returns_and_references(name):
    """numpydoc's own validation: every parameter documented (none unknown), a Returns section, the
    sections in order; and a References section wherever the text cites a source."""
    import re

    from numpydoc.docscrape import FunctionDoc
    from numpydoc.validate import validate

    errors = [(code, message) for code, message in validate(name)["errors"]
              if code in ("PR01", "PR02", "PR03", "RT01", "GL07", "GL08")]
    assert not errors, errors
    module, _, function = name.rpartition(".")
    doc = FunctionDoc(getattr(importlib.import_module(module), function))
    prose = " ".join(doc["Summary"] + doc["Extended Summary"])
    assert not re.search(CITATION, prose) or doc["References"], f"{name} cites a source but has no References"
