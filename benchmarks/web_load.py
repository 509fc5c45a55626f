"""Load on the two web apps: N concurrent clients for S seconds mixing state requests, uploads, saves and
renders, while a probe asks for the page once a second. Prints, per app, one JSON line: requests by
status, the page's latency (median, worst), the server process's resident memory before and after, and
for paint whether every painting saved under a shared name is whole.

    python benchmarks/web_load.py [--clients 50] [--seconds 60] [--app viewer|paint|both]
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import json
import random
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


async def drive(app, token: str, requests, clients: int, seconds: float) -> dict:
    """Serve ``app`` on a free port; ``clients`` loops of random ``requests`` (functions of a session and the
    base URL) for ``seconds``, and a probe of the page once a second."""
    import aiohttp
    from aiohttp import web

    runner = web.AppRunner(app, handler_cancellation=True)  # as scatterlab.webapp.run serves
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", 0)
    await site.start()
    port = site._server.sockets[0].getsockname()[1]
    base = f"http://127.0.0.1:{port}"
    statuses: collections.Counter = collections.Counter()
    page_ms: list[float] = []
    before = rss_mb()
    deadline = time.perf_counter() + seconds
    headers = {"X-ScatterLab-Token": token, "Origin": base}

    async def client(k: int) -> None:
        rng = random.Random(k)
        async with aiohttp.ClientSession(headers=headers) as session:
            while time.perf_counter() < deadline:
                try:
                    async with await rng.choice(requests)(session, base, rng) as response:
                        await response.read()
                        statuses[response.status] += 1
                except aiohttp.ClientError as exc:
                    statuses[type(exc).__name__] += 1

    async def probe() -> None:
        async with aiohttp.ClientSession(headers=headers) as session:
            while time.perf_counter() < deadline:
                start = time.perf_counter()
                async with session.get(f"{base}/") as response:
                    await response.read()
                    statuses[f"page {response.status}"] += 1
                page_ms.append(1e3 * (time.perf_counter() - start))
                await asyncio.sleep(1.0)

    await asyncio.gather(probe(), *(client(k) for k in range(clients)))
    after = rss_mb()
    await runner.cleanup()
    return {"requests": dict(statuses), "page_ms_median": round(statistics.median(page_ms), 1),
            "page_ms_worst": round(max(page_ms), 1), "rss_mb_before": round(before), "rss_mb_after": round(after)}


def viewer_requests():
    import imageio.v3 as iio

    photo = iio.imwrite("<bytes>", np.full((60, 80, 3), 128, np.uint8), extension=".png")
    return [
        lambda s, b, r: s.get(f"{b}/api/state"),
        lambda s, b, r: s.post(f"{b}/api/photo", data=photo),
        lambda s, b, r: s.get(f"{b}/api/compare?patch=0,0,80,60"),
        lambda s, b, r: s.get(f"{b}/api/save/image.png"),
    ]


def paint_requests():
    view = {"eye": [0.0, -3.0, 1.0], "target": [0.0, 0.0, 0.0], "width": 32, "height": 32}
    return [
        lambda s, b, r: s.get(f"{b}/api/state"),
        lambda s, b, r: s.post(f"{b}/api/truth", data=json.dumps({"view": view, "passes": 1})),
        lambda s, b, r: s.post(f"{b}/api/save?name=shared-{r.randrange(3)}&overwrite=1"),
        lambda s, b, r: s.get(f"{b}/api/mesh/positions.bin"),
    ]


async def run_viewer(clients: int, seconds: float) -> dict:
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
    from scatterlab.viewer.server import Viewer

    viewer = Viewer(LiquidGlassScene(), width=80, height=60, token="load-test", spp_per_pass=1)
    viewer.photo = np.full((60, 80, 3), 0.5)  # comparisons from the first request on (uploads replace it)
    try:
        return {"app": "viewer", **await drive(viewer.app(), "load-test", viewer_requests(), clients, seconds)}
    finally:
        viewer.stop()


async def run_paint(clients: int, seconds: float) -> dict:
    from scatterlab.brdf.synthetic import PRESETS
    from scatterlab.paint import painting as paintings
    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.palette import PaintMaterial
    from scatterlab.paint.server import PaintApp

    materials = [PaintMaterial.from_table(PRESETS[n].table(n), samples=20_000) for n in ("white-lambert", "red-plastic")]
    with tempfile.TemporaryDirectory() as folder:
        app = PaintApp(materials, ["synthetic:white-lambert", "synthetic:red-plastic"], paintings.model("bunny"),
                       [default_environment()], Path(folder), token="load-test")
        result = await drive(app.app(), "load-test", paint_requests(), clients, seconds)
        saved = sorted(Path(folder).glob("shared-*.json"))
        whole = all(paintings.load(path).labels.size for path in saved)
        return {"app": "paint", **result, "saved_paintings": len(saved), "every_save_whole": whole}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--app", choices=("viewer", "paint", "both"), default="both")
    args = parser.parse_args()
    from scatterlab.render.backend import mitsuba

    mitsuba()
    for name, run in (("viewer", run_viewer), ("paint", run_paint)):
        if args.app in (name, "both"):
            print(json.dumps(asyncio.run(run(args.clients, args.seconds))), flush=True)


if __name__ == "__main__":
    main()
