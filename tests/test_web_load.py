"""The load test of issue 37 on both apps, shortened: 50 concurrent clients for 10 s mixing state requests,
uploads, saves and renders (``benchmarks/web_load.py``, whose 60 s run gives the latencies in
benchmarks/RESULTS.md). Every request is answered — served, or refused with 503 while the work queue is
full — the page answers every probe, memory stays bounded and no save is lost or torn."""

import asyncio
import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow
CLIENTS, SECONDS = 50, 10.0
#: Resident memory the server may gain over the run: its queue holds at most nine jobs of a few MB each,
#: while a leak of one 80 × 60 photograph or one render per request (thousands of requests) would pass it.
MAX_GROWTH_MB = 256


def _load_benchmark():
    path = Path(__file__).resolve().parent.parent / "benchmarks" / "web_load.py"
    spec = importlib.util.spec_from_file_location("web_load", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check(result: dict) -> None:
    requests = dict(result["requests"])
    pages = {k: v for k, v in requests.items() if str(k).startswith("page")}
    assert set(pages) == {"page 200"} and pages["page 200"] >= SECONDS / 2, result
    others = {k: v for k, v in requests.items() if k not in pages}
    assert set(others) <= {200, 503} and others.get(200, 0) > CLIENTS, result  # nothing failed or was dropped
    assert result["rss_mb_after"] - result["rss_mb_before"] < MAX_GROWTH_MB, result


@pytest.mark.parametrize("app", ["viewer", "paint"])
def test_fifty_clients_leave_the_server_answering(app):
    from scatterlab.render.backend import mitsuba

    mitsuba()
    benchmark = _load_benchmark()
    run = benchmark.run_viewer if app == "viewer" else benchmark.run_paint
    result = asyncio.run(run(CLIENTS, SECONDS))
    _check(result)
    if app == "paint":
        assert result["saved_paintings"] == 3 and result["every_save_whole"], result
