"""Every numeric input of both web apps has a documented range, and each range is enforced: the manuals'
tables are the apps' ``limits()``, every route is either in them or takes no number, and a value just
beyond each limit gets a 400 (or a closed WebSocket) whose message names the field."""

import asyncio
import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from scatterlab.paint import server as paint_server
from scatterlab.viewer import server as viewer_server
from scatterlab.webapp import LIMITS_BEGIN as BEGIN, LIMITS_END as END, limits_table

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: Routes that take no number (pages, downloads, reads of the state).
VIEWER_WITHOUT_NUMBERS = {"/", "/app.js", "/api/state", "/api/photo.jpg", "/api/view", "/api/save/{name}",
                          "/api/optics"}
PAINT_WITHOUT_NUMBERS = {"/", "/static/{path}", "/api/state", "/api/mesh/{part}.bin", "/api/paintings"}


@pytest.mark.parametrize("manual, limits", [("viewer.md", viewer_server.limits), ("paint.md", paint_server.limits)])
def test_the_manual_tables_are_the_apps_limits(manual, limits):
    text = (DOCS / manual).read_text(encoding="utf-8")
    assert BEGIN in text, f"docs/{manual} has no limits block"
    block = text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n") + "\n"
    assert block == limits_table(limits()), f"docs/{manual} is stale: run python tools/web-limits.py"


def _routes(app) -> set[str]:
    return {r.resource.canonical.replace("{path:.+}", "{path}") for r in app.router.routes()}


def _covered(limits, routes, without_numbers) -> None:
    documented = {path for limit in limits for part in limit.endpoint.split(" ", 1)[1].split(", ")
                  for path in routes if path.startswith(part.rstrip("…"))}
    assert routes - documented - without_numbers == set(), "routes with numbers but no documented range"


def _png_header(width: int, height: int) -> bytes:
    """A PNG claiming ``width × height`` with no pixels (its header is what the size check reads)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"")) + chunk(b"IEND", b""))


def _beyond(low, high):
    return high + max(1.0, 0.01 * (high - low))


async def _refused(response, *words) -> None:
    assert response.status == 400, (words, response.status)
    message = (await response.json())["error"]
    assert all(w in message for w in words), (words, message)


@pytest.mark.slow
async def test_every_viewer_limit_is_enforced(aiohttp_client):
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
    from scatterlab.viewer.translucent import TranslucentViewState

    viewer = viewer_server.Viewer(LiquidGlassScene(), width=32, height=24, spp_per_pass=1)
    client = await aiohttp_client(viewer.app())
    limits = viewer_server.limits()
    _covered(limits, _routes(viewer.app()), VIEWER_WITHOUT_NUMBERS)
    checked = set()
    ws = await client.ws_connect("/ws")
    await ws.receive_json()  # the state
    for limit in limits:
        if limit.endpoint != "WS /ws" or limit.field == "message":
            continue
        value = _beyond(limit.low, limit.high)
        if "translucent mode" in limit.note:  # the translucent page's state, as its WebSocket applies it
            with pytest.raises(Exception, match=limit.field):
                TranslucentViewState().updated({limit.field: value})
        else:
            liquid = limit.note.split(", ")[1].split(" ")[0].rstrip(";") if "liquid mode, " in limit.note else None
            value = 2 if "true/false" in limit.note else value
            await ws.send_json({"type": "state", "changes": {**({"liquid": liquid} if liquid else {}),
                                                               limit.field: value}})
            reply = await ws.receive_json()
            assert reply["type"] == "error" and limit.field in reply["message"], (limit, reply)
        checked.add((limit.endpoint, limit.field, limit.note))
    await ws.send_str(json.dumps({"type": "state", "changes": {"pad": "x" * viewer_server.MAX_MESSAGE_BYTES}}))
    closed = await ws.receive()
    assert closed.type.name in ("CLOSE", "CLOSED") and ws.close_code == 1009  # message too big
    checked.add(("WS /ws", "message", limits[0].note))
    await _refused(await client.post("/api/photo", data=_png_header(1, 1) + b"\0" * viewer_server.MAX_UPLOAD_BYTES),
                   "larger than")
    side = int(np.ceil(np.sqrt(viewer_server.MAX_PHOTO_PIXELS))) + 1
    await _refused(await client.post("/api/photo", data=_png_header(side, side)), f"{side}×{side}", "megapixels")
    photo = viewer_server.jpeg(np.full((24, 32, 3), 0.5))
    assert (await client.post("/api/photo", data=photo)).status == 200
    await _refused(await client.get("/api/compare?patch=20,0,16,8"), "patch", "inside")
    await _refused(await client.post("/api/recipe", data=b" " * (viewer_server.MAX_RECIPE_BYTES + 1)), "larger than")
    checked |= {(e, f, next(x.note for x in limits if (x.endpoint, x.field) == (e, f))) for e, f in (
        ("POST /api/photo", "body"), ("POST /api/photo", "pixels"), ("GET /api/compare", "patch"),
        ("POST /api/recipe", "body"))}
    assert checked == {(x.endpoint, x.field, x.note) for x in limits}
    await ws.close()


@pytest.fixture(scope="module")
def palette():
    from scatterlab.brdf.synthetic import PRESETS
    from scatterlab.paint.palette import PaintMaterial

    return [PaintMaterial.from_table(PRESETS[n].table(n), samples=20_000) for n in ("white-lambert", "red-plastic")]


async def test_every_paint_limit_is_enforced(aiohttp_client, palette, tmp_path, monkeypatch, cli):
    import trimesh

    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.painting import default_mesh

    app = paint_server.PaintApp(list(palette), ["synthetic:white-lambert", "synthetic:red-plastic"], default_mesh(),
                                [default_environment()], tmp_path / "saved")
    client = await aiohttp_client(app.app())
    _covered(paint_server.limits(), _routes(app.app()), PAINT_WITHOUT_NUMBERS)
    view = {"eye": [0.0, -3.0, 1.0], "target": [0.0, 0.0, 0.0], "width": 16, "height": 16}

    def truth(**changes):
        request = {"view": dict(view), "passes": 1}
        for key, value in changes.items():
            if key.startswith("view."):
                request["view"][key[5:]] = value
            else:
                request[key] = value
        return client.post("/api/truth", data=json.dumps(request))

    sites = app.painting.site_count
    probes = {
        ("POST /api/truth", "body"): (lambda: client.post("/api/truth", data=b" " * (paint_server.MAX_VIEW_BYTES + 1)),
                                      "larger than"),
        ("POST /api/truth", "view.fov_y_deg"): (lambda: truth(**{"view.fov_y_deg": 151.0}), "fov_y_deg"),
        ("POST /api/truth", "view.width"): (lambda: truth(**{"view.width": 4097}), "view.width"),
        ("POST /api/truth", "view.height"): (lambda: truth(**{"view.height": 4097}), "view.height"),
        ("POST /api/truth", "view.light_intensity"): (lambda: truth(**{"view.light_intensity": 2e9}),
                                                      "light_intensity"),
        ("POST /api/truth", "view.eye, target, up, light_position"): (lambda: truth(**{"view.eye": [0, 1]}),
                                                                      "view.eye"),
        ("POST /api/truth", "view.object_to_world"): (lambda: truth(**{"view.object_to_world": [0.0] * 16}),
                                                      "object_to_world"),
        ("POST /api/truth", "exposure"): (lambda: truth(exposure=paint_server.MAX_EXPOSURE), "exposure"),
        ("POST /api/truth", "tone"): (lambda: truth(tone=2), "tone"),
        ("POST /api/truth", "environment"): (lambda: truth(environment=1), "environment"),
        ("POST /api/truth", "passes"): (lambda: truth(passes=paint_server.MAX_TRUTH_PASSES + 1), "passes"),
        ("GET /api/material/{index}/…", "index"): (lambda: client.get("/api/material/2/swatch.png"), "material 2"),
        ("GET /api/environment/{index}.bin", "index"): (lambda: client.get("/api/environment/1.bin"), "environment 1"),
        ("POST /api/material", "body"): (lambda: client.post("/api/material?name=big",
                                                             data=b"\0" * (paint_server.MAX_MERL_BYTES + 1)),
                                         "larger than"),
        ("POST /api/mesh", "body"): (lambda: client.post("/api/mesh?name=big.ply",
                                                         data=b"\0" * (paint_server.MAX_MESH_BYTES + 1)),
                                     "larger than"),
        ("PUT /api/labels", "body"): (lambda: client.put("/api/labels", data=b"\0" * (2 * sites - 2)), "uint16"),
        ("PUT /api/labels", "label"): (lambda: client.put("/api/labels", data=np.full(sites, 2, "<u2").tobytes()),
                                       "palette"),
        ("POST /api/save, /api/load, /api/material", "name"): (lambda: client.post(f"/api/save?name={'x' * 65}"),
                                                               "64 letters"),
    }
    for (endpoint, field), (send, words) in probes.items():
        await _refused(await send(), words)
    # the palette and the triangle count at their limits (a palette of 64 tables and a 4-million-triangle
    # upload would each take a minute; the constants are the documented ones)
    monkeypatch.setattr(paint_server, "MAX_MATERIALS", len(app.materials))
    await _refused(await client.post("/api/material?name=more", data=b"\0" * 16), "palette is full")
    sphere = trimesh.creation.icosphere(subdivisions=1)
    monkeypatch.setattr(paint_server, "MAX_MESH_TRIANGLES", len(sphere.faces) - 1)
    await _refused(await client.post("/api/mesh?name=ball.ply", data=sphere.export(file_type="ply")), "at most")
    code, _, err = cli("paint", "--texture-size", str(paint_server.MAX_SIZE + 1), "--port", "1")
    assert code == 2 and "texture-size" in err
    probes.update(dict.fromkeys([("POST /api/material", "materials"), ("POST /api/mesh", "triangles"),
                                 ("POST /api/mesh", "texture size")]))
    assert set(probes) == {(x.endpoint, x.field) for x in paint_server.limits()}


@pytest.mark.slow
async def test_a_client_that_goes_away_stops_its_render_and_frees_its_queue_slot(aiohttp_client, palette, tmp_path):
    """A ground truth of 64 passes whose client disconnects stops after the pass under way; a request queued
    behind it whose client went away never runs; the next request is served at once."""
    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.painting import default_mesh

    app = paint_server.PaintApp(list(palette), ["synthetic:white-lambert", "synthetic:red-plastic"], default_mesh(),
                                [default_environment()], tmp_path / "saved")
    client = await aiohttp_client(app.app())
    passes_run = []
    original = app.truth

    told = []

    def truth(view, environment, passes, cancelled=None):
        passes_run.append(passes)
        if passes == 64:  # hold the long render until its client's departure reaches it
            told.append(cancelled.wait(60))
        result = original(view, environment, passes, cancelled)
        passes_run.append(f"end {passes}")
        return result

    app.truth = truth
    view = {"eye": [0.0, -3.0, 1.0], "target": [0.0, 0.0, 0.0], "width": 16, "height": 16}
    assert (await client.post("/api/truth", data=json.dumps({"view": view, "passes": 1}))).status == 200
    long = asyncio.create_task(client.post("/api/truth", data=json.dumps({"view": view, "passes": 64})))
    await asyncio.sleep(0)
    queued = asyncio.create_task(client.post("/api/truth", data=json.dumps({"view": view, "passes": 2})))
    async with asyncio.timeout(60):
        while passes_run != [1, "end 1", 64] or app._work._queued < 1:  # the long render runs; the other waits
            await asyncio.sleep(0.02)
    long.cancel(), queued.cancel()  # both clients go away
    for task in (long, queued):
        with pytest.raises(asyncio.CancelledError):
            await task
    response = await client.post("/api/truth", data=json.dumps({"view": view, "passes": 1}))
    assert response.status == 200
    assert told == [True]  # the job learnt that its client went away
    # the queued request never ran, and the next one waited for the long job's thread to finish
    assert passes_run == [1, "end 1", 64, "end 64", 1, "end 1"]
    # the long render stopped before its first pass: 1 + 0 + 1 passes accumulated
    assert int(response.headers["X-Samples"]) == 2 * paint_server.TRUTH_SPP_PER_PASS
