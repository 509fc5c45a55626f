"""The viewer's HTTP and WebSocket API with a real render worker behind it."""

import asyncio
import io
import json

import imageio.v3 as iio
import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
from scatterlab.viewer.server import Viewer
from scatterlab.viewer.state import ViewState

#: Upper bound of a wait for the server (a guard against hangs, generous for a slow shared 2-core CI machine).
WAIT_S = 180

pytestmark = pytest.mark.slow
W, H = 32, 24
#: Passes of 768 samples: a frame of milk in about 0.1 s instead of the default 120 000 samples' ~10 s.
SPP_PER_PASS = 1


async def _client(aiohttp_client, token=None):
    viewer = Viewer(LiquidGlassScene(), width=W, height=H, token=token, spp_per_pass=SPP_PER_PASS)
    return viewer, await aiohttp_client(viewer.app())


async def _frames(ws, count, timeout=WAIT_S):
    """Collect ``count`` frame headers (each followed by its JPEG)."""
    frames = []
    async with asyncio.timeout(timeout):
        while len(frames) < count:
            message = await ws.receive()
            if message.type.name == "TEXT":
                data = json.loads(message.data)
                if data["type"] == "frame":
                    frames.append(data)
                    jpeg = await ws.receive()
                    assert jpeg.data[:3] == b"\xff\xd8\xff"
    return frames


def _png(image):
    buffer = io.BytesIO()
    iio.imwrite(buffer, (np.clip(image, 0, 1) * 255).astype(np.uint8), extension=".png")
    return buffer.getvalue()


async def test_page_state_and_streaming_frames(aiohttp_client):
    viewer, client = await _client(aiohttp_client)
    page = await client.get("/")
    assert page.status == 200 and "ScatterLab viewer" in await page.text()
    assert (await client.get("/app.js")).status == 200
    state = await (await client.get("/api/state")).json()
    assert state["state"] == ViewState.from_scene(LiquidGlassScene()).to_dict() and state["worker_pid"]
    ws = await client.ws_connect("/ws")
    frames = await _frames(ws, 3)
    assert frames[-1]["spp"] > frames[0]["spp"] and frames[0]["width"] == W
    # a slider change restarts the accumulation under a new version
    await ws.send_str(json.dumps({"type": "state", "changes": {"concentration": 2.0}}))
    async with asyncio.timeout(WAIT_S):
        while True:
            frame = (await _frames(ws, 1))[0]
            if frame["version"] == 1:
                break
    assert frame["spp"] <= frames[-1]["spp"]
    # camera moves render previews at a quarter of the resolution
    await ws.send_str(json.dumps({"type": "state", "changes": {"azimuth_deg": 30.0}, "moving": True}))
    async with asyncio.timeout(WAIT_S):
        while not (frame := (await _frames(ws, 1))[0])["preview"]:
            pass
    assert frame["width"] == W // 4
    await ws.close()


@pytest.mark.parametrize("message, expected", [
    ({"type": "state", "changes": {"concentration": -1}}, "[0, 100]"),
    ({"type": "state", "changes": {"storage_days": "soon"}}, "must be a number"),
    ({"type": "state", "changes": {"flavour": 1}}, "unknown parameter"),
    ({"type": "shutdown"}, "messages must be"),
    ("not json", "Expecting value"),
])
async def test_bad_websocket_messages_get_an_error_and_the_server_survives(aiohttp_client, message, expected):
    viewer, client = await _client(aiohttp_client)
    ws = await client.ws_connect("/ws")
    await ws.send_str(message if isinstance(message, str) else json.dumps(message))
    async with asyncio.timeout(WAIT_S):
        while True:
            data = json.loads((await ws.receive()).data)
            if data.get("type") == "error":
                break
    assert expected in data["message"]
    assert (await client.get("/api/state")).status == 200
    await ws.close()


async def test_photo_upload_compare_views_and_saves(aiohttp_client):
    viewer, client = await _client(aiohttp_client)
    assert (await client.get("/api/compare")).status == 400  # no photo yet
    bad = await client.post("/api/photo", data=b"GIF89a not allowed")
    assert bad.status == 400 and "PNG, JPEG, TIFF or EXR" in (await bad.json())["error"]
    photo = np.full((H * 2, W * 2, 3), 0.5)
    ok = await client.post("/api/photo", data=_png(photo))
    assert ok.status == 200
    metrics = await (await client.get("/api/compare?patch=4,4,10,8")).json()
    assert metrics["pixels"] == 80 and 0 <= metrics["rmse"] and -1 <= metrics["ssim"] <= 1
    for bad_patch in ("40,4,10,8", "a,b,c,d"):
        response = await client.get(f"/api/compare?patch={bad_patch}")
        assert response.status == 400
    for mode, magic in (("difference", b"\xff\xd8\xff"), ("error", b"\x89PNG")):
        view = await client.get(f"/api/view?mode={mode}")
        assert view.status == 200 and (await view.read())[:len(magic)] == magic
    assert (await client.get("/api/view?mode=sepia")).status == 400
    assert (await (await client.get("/api/photo.jpg")).read())[:3] == b"\xff\xd8\xff"
    exr = await client.get("/api/save/image.exr")
    assert exr.status == 200 and (await exr.read())[:4] == b"v/1\x01"
    assert (await (await client.get("/api/save/image.png")).read())[:4] == b"\x89PNG"
    scene = await (await client.get("/api/save/scene.json")).json()
    assert scene["liquid"]["model"] == "juice" and scene["liquid"]["concentration_g_per_l"] == 0.8
    assert (await client.get("/api/save/passwords.txt")).status == 400


async def test_liquid_menu_split_and_denoised_preview(aiohttp_client):
    viewer, client = await _client(aiohttp_client)
    info = await (await client.get("/api/state")).json()
    assert info["mode"] == "liquid" and info["liquids"] == ["juice", "milk"]
    assert [p["name"] for p in info["parameters"]] == ["concentration", "storage_days", "peeled", "soluble_solids"]
    juice = await (await client.get("/api/optics")).json()
    assert juice["liquid"] == "juice" and "b" not in juice
    ws = await client.ws_connect("/ws")
    await ws.send_str(json.dumps({"type": "state", "changes": {"liquid": "milk"}}))
    async with asyncio.timeout(WAIT_S):
        while (frame := (await _frames(ws, 1))[0])["version"] < 1:
            pass
    info = await (await client.get("/api/state")).json()
    assert info["state"]["liquid"] == "milk" and info["state"]["parameters"]["fat_percent"] == 3.5
    assert [p["name"] for p in info["parameters"]] == ["fat_percent", "protein_percent", "homogenisation_mpa"]
    milk = await (await client.get("/api/optics")).json()
    assert milk["title"] == "Milk" and milk["a"]["rgb"]["sigma_s_per_m"][0] > 10 * juice["a"]["rgb"]["sigma_s_per_m"][0]
    # the split shows two parameter sets; B follows A until it is on, then moves on its own
    await ws.send_str(json.dumps({"type": "state", "changes": {"split": True, "b.fat_percent": 0.1, "denoise": True}}))
    async with asyncio.timeout(2 * WAIT_S):
        while not ((frame := (await _frames(ws, 1))[0])["split"] and frame["denoised"]):
            pass
    optics = await (await client.get("/api/optics")).json()
    assert optics["b"]["parameters"]["fat_percent"] == 0.1 and optics["a"]["parameters"]["fat_percent"] == 3.5
    assert optics["b"]["rgb"]["sigma_s_per_m"][0] < optics["a"]["rgb"]["sigma_s_per_m"][0]
    # saves are the A side's raw accumulation, never the split or the denoised frame
    image, description, _ = await viewer.snapshot()
    assert description.liquid.model == "milk" and description.liquid.parameters["fat_percent"] == 3.5
    await ws.close()


async def test_uploads_are_size_limited(aiohttp_client):
    from scatterlab.viewer import server

    viewer, client = await _client(aiohttp_client)
    response = await client.post("/api/photo", data=b"\x89PNG" + b"0" * (server.MAX_UPLOAD_BYTES + 10))
    assert response.status in (400, 413)


async def test_hostile_requests_are_refused(aiohttp_client):
    """No token, a wrong one, a foreign Host (DNS rebinding), a foreign Origin on a state change or the
    WebSocket: refused with JSON errors; the page's own requests pass (web_helpers)."""
    from web_helpers import assert_hostile_requests_are_refused

    viewer, client = await _client(aiohttp_client, token="s3cret")
    await assert_hostile_requests_are_refused(client, "s3cret", ("POST", "/api/recipe"), websocket="/ws")


async def test_translucent_mode_picks_materials_moves_the_light_and_keeps_maps_on_orbit(aiohttp_client):
    from scatterlab.bssrdf.models import MODELS
    from scatterlab.render.scenes.translucent import preset
    from scatterlab.viewer.translucent import TranslucentViewState

    viewer = Viewer(preset("marble"), width=W, height=H)
    client = await aiohttp_client(viewer.app())
    info = await (await client.get("/api/state")).json()
    assert info["mode"] == "translucent" and "ketchup" in info["choices"]["material"]
    assert info["distance_field"] == "distance" and info["state"] == TranslucentViewState().to_dict()
    ws = await client.ws_connect("/ws")
    frames = await _frames(ws, 3)
    assert frames[-1]["map_frames"] > frames[0]["map_frames"]
    # orbiting keeps the maps: the map frame count goes on from where it was
    await ws.send_str(json.dumps({"type": "state", "changes": {"azimuth_deg": 40.0}, "moving": True}))
    async with asyncio.timeout(WAIT_S):
        while (frame := (await _frames(ws, 1))[0])["version"] != 1:
            pass
    assert frame["kept"] == "maps" and frame["map_frames"] > frames[-1]["map_frames"]
    # a new material or light restarts them
    await ws.send_str(json.dumps({"type": "state", "changes": {"material": "ketchup", "light_azimuth_deg": -20.0}}))
    async with asyncio.timeout(WAIT_S):
        while (frame := (await _frames(ws, 1))[0])["version"] != 2:
            pass
    assert frame["kept"] == "none" and frame["map_frames"] <= 3
    await ws.send_str(json.dumps({"type": "state", "changes": {"material": "cheese"}}))
    async with asyncio.timeout(WAIT_S):
        while (data := json.loads((await ws.receive()).data)).get("type") != "error":
            pass
    assert "material must be one of" in data["message"]
    # the model picker offers every registered model; a new model rebuilds the maps
    assert info["choices"]["model"] == list(MODELS) and "tabulated" in info["choices"]["model"]
    await ws.send_str(json.dumps({"type": "state", "changes": {"model": "better"}}))
    async with asyncio.timeout(WAIT_S):
        while (frame := (await _frames(ws, 1))[0])["version"] != 3:
            pass
    assert frame["kept"] == "none"
    saved = await (await client.get("/api/save/scene.json")).json()
    assert saved["material"] == "ketchup" and saved["camera"]["azimuth_deg"] == 40.0 and saved["model"] == "better"
    await ws.close()


def test_passes_of_a_translucent_scene_cannot_be_sized(cli):
    code, _, err = cli("view", "--scene", "marble", "--spp-per-pass", "2")
    assert code == 2 and "--spp-per-pass sets the glass's passes" in err and "Traceback" not in err


@pytest.mark.slow
async def test_a_burst_of_mixed_requests_leaves_the_page_answering(aiohttp_client):
    """60 concurrent requests mixing state, photo uploads and comparisons: every one answers (200, or 503
    with Retry-After from the bounded queue), and the page's next request answers 200 within a second."""
    import time

    viewer, client = await _client(aiohttp_client)
    photo = _png(np.full((H, W, 3), 0.5))
    assert (await client.post("/api/photo", data=photo)).status == 200
    requests = []
    for k in range(60):
        if k % 3 == 0:
            requests.append(client.get("/api/state"))
        elif k % 3 == 1:
            requests.append(client.post("/api/photo", data=photo))
        else:
            requests.append(client.get(f"/api/compare?patch=0,0,{W},{H}"))
    statuses = [r.status for r in await asyncio.gather(*requests)]
    assert set(statuses) <= {200, 503}, statuses
    start = time.perf_counter()
    assert (await client.get("/")).status == 200 and time.perf_counter() - start < 1.0


def test_no_token_is_an_explicit_opt_out_on_loopback_only(cli, capsys):
    from scatterlab.webapp import new_token

    first, second = new_token("127.0.0.1"), new_token("127.0.0.1")
    assert first != second and len(first) >= 22  # a fresh 128-bit token every start, loopback included
    assert new_token("localhost", no_token=True) is None and "warning: --no-token" in capsys.readouterr().err
    with pytest.raises(ScatterLabError, match="loopback only"):
        new_token("0.0.0.0", no_token=True)
    code, _, err = cli("view", "--no-token", "--host", "0.0.0.0", "--port", "8123")
    assert code == 2 and "loopback only" in err


async def test_a_photograph_too_large_is_refused_from_its_header(aiohttp_client, monkeypatch):
    """A decompression bomb is refused from its header, before a pixel is decoded."""
    import scatterlab.viewer.server as server

    viewer, client = await _client(aiohttp_client)
    monkeypatch.setattr(server, "MAX_PHOTO_PIXELS", W * H - 1)
    response = await client.post("/api/photo", data=_png(np.full((H, W, 3), 0.5)))
    assert response.status == 400 and "megapixels" in (await response.json())["error"]
    response = await client.post("/api/photo", data=b"\x89PNG" + b"\x00" * 64)  # a PNG's magic, garbage after
    assert response.status == 400 and "cannot read image" in (await response.json())["error"]
