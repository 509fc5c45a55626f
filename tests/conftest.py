"""Shared fixtures: every test in a folder of its own, and a CLI runner."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from scatterlab.cli import main


@pytest.fixture(autouse=True)
def _own_folder(tmp_path, monkeypatch):
    """Every test runs in its own temporary folder: what it (or Mitsuba, e.g. a failing χ² test's
    ``chi2_data.py``) writes to the working directory never lands in the checkout."""
    monkeypatch.chdir(tmp_path)


#: Photons per tabulated-BSSRDF table node in the tests: enough for their statistics, cheap to build.
TABLE_WALKS = 8000


@pytest.fixture(autouse=True, scope="session")
def _bssrdf_tables(tmp_path_factory):
    """The tabulated BSSRDF's nodes in a session folder (never the user's cache), built with few walks, here
    and in every process a test starts (the environment variables)."""
    from scatterlab.bssrdf import tables, tabulated

    folder = tmp_path_factory.getbasetemp().parent / "bssrdf-tables"  # shared by the xdist workers
    saved = (tables.SETTINGS.walks, tables.SETTINGS.folder, tables.SETTINGS.progress)
    patch = pytest.MonkeyPatch()
    patch.setenv("SCATTERLAB_BSSRDF_TABLES", str(folder))
    patch.setenv("SCATTERLAB_BSSRDF_TABLE_WALKS", str(TABLE_WALKS))
    tables.SETTINGS.walks, tables.SETTINGS.folder, tables.SETTINGS.progress = TABLE_WALKS, folder, False
    tabulated.reset_table()
    yield
    patch.undo()
    tables.SETTINGS.walks, tables.SETTINGS.folder, tables.SETTINGS.progress = saved
    tabulated.reset_table()


@pytest.fixture
def cli(capsys):
    """Run ``scatterlab ARGS`` in-process; returns (exit code, stdout, stderr)."""

    def run(*args: str):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse usage errors and --help
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


def run_module(*args: str) -> subprocess.CompletedProcess:
    """Run ``python -m scatterlab ARGS`` as a user would."""
    return subprocess.run([sys.executable, "-m", "scatterlab", *args], capture_output=True, text=True, timeout=300)


def parse_json(text: str):
    return json.loads(text)


#: Modules whose tests take the longest (tens of seconds to minutes each), started first so that the two
#: workers end together instead of one of them finishing a long fit alone (measured: about 80 s of a 12-min run).
LONG_FIRST = ("test_juice_fit", "test_distributed", "test_sss_maps", "test_liquids_cli", "test_spectral",
              "test_docs", "test_paint_browser", "test_viewer_browser", "test_stable_temporal", "test_stable_materials")


def pytest_collection_modifyitems(items):
    rank = {name: k for k, name in enumerate(LONG_FIRST)}
    items.sort(key=lambda item: rank.get(item.module.__name__.rpartition(".")[2], len(LONG_FIRST)))
