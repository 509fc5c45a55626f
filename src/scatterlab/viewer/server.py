"""The viewer's web server (aiohttp): page, WebSocket frames and a small JSON API.

Routes (all but ``/`` need ``?token=…`` when the server listens beyond loopback)::

    GET /                      the page
    GET /ws                    WebSocket: frames (JSON stats, then JPEG bytes); send
                               {"type": "state", "changes": {...}, "moving": bool}
    GET /api/state             current parameters, allowed ranges, worker pid
    POST /api/photo            reference photograph (PNG, JPEG, TIFF or EXR; ≤ 32 MB)
    GET /api/photo.jpg         the reference, resampled to the render size
    GET /api/view?mode=difference|error  |render − photo| ×4, or the log-error map
    GET /api/compare?patch=X,Y,W,H       RMSE and SSIM over a patch (render pixels)
    GET /api/save/image.exr|image.png|scene.json  downloads of the current state (raw, never denoised)
    POST /api/recipe           a recipe (JSON, ≤ 256 kB), checked field by field; it joins the liquid menu
    GET /api/optics            the liquid's spectral σs, σa, g, η and RGB values, A and B sides (liquid mode)
"""

from __future__ import annotations

import asyncio
import io
import itertools
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.materials import get_liquid
from scatterlab.materials import names as liquid_names
from scatterlab.render.scenes.description import to_dict
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
from scatterlab.render.scenes.translucent import TranslucentScene
from scatterlab.viewer import worker
from scatterlab.viewer.frames import jpeg
from scatterlab.viewer.state import ViewState
from scatterlab.viewer.translucent import TranslucentViewState
from scatterlab.webapp import Limit, WorkGate, guard, new_token, read_body, run, web

MAX_UPLOAD_BYTES = 32 * 1024 * 1024
#: A photograph's largest size, read from its header before it is decoded (a 32 MB PNG can hold gigabytes).
MAX_PHOTO_PIXELS = 64_000_000
MAX_RECIPE_BYTES = 256 * 1024
MAX_MESSAGE_BYTES = 64 * 1024
IMAGE_MAGIC = {b"\x89PNG": ".png", b"\xff\xd8\xff": ".jpg", b"II*\x00": ".tif", b"MM\x00*": ".tif", b"v/1\x01": ".exr"}
STATIC = Path(__file__).parent / "static"


#: The scene kinds the viewer shows, with the state its page edits.
MODES = {"liquid": ViewState, "translucent": TranslucentViewState}


def limits() -> tuple[Limit, ...]:
    """Every numeric input of every endpoint and its range (docs/viewer.md's table is generated from it):
    the page's state changes in each mode (a liquid's parameters from its own metadata), uploads, patches."""
    from scatterlab.viewer import state, translucent

    change = "WS /ws"
    rows = [Limit(change, "message", 0, MAX_MESSAGE_BYTES, "bytes", "one JSON state change")]
    rows += [Limit(change, name, low, high, unit[0] if unit else "", "liquid mode")
             for name, (low, high, *unit) in state.RANGES.items()]
    for liquid in liquid_names():
        rows += [Limit(change, p.name, p.low, p.high, p.unit, f"liquid mode, {liquid}" + (" (true/false)"
                       if p.describe()["kind"] == "flag" else "") + "; `b.NAME` for the B side")
                 for p in get_liquid(liquid).parameters]
    rows += [Limit(change, name, low, high, unit[0] if unit else "", "translucent mode" + ("" if unit else
                   ", in object sizes")) for name, (low, high, *unit) in translucent.RANGES.items()]
    return (*rows,
            Limit("POST /api/photo", "body", 0, MAX_UPLOAD_BYTES, "bytes", "PNG, JPEG, TIFF or EXR"),
            Limit("POST /api/photo", "pixels", 1, MAX_PHOTO_PIXELS, "pixels", "read from the header before decoding"),
            Limit("GET /api/compare", "patch", "0,0,1,1", "inside the render", "px", "X,Y,W,H in whole pixels"),
            Limit("POST /api/recipe", "body", 0, MAX_RECIPE_BYTES, "bytes", "each field checked (docs/liquids.md)"))


def viewer_mode(scene: object) -> str:
    """The scene's kind, if the viewer shows it."""
    from scatterlab.render.scenes.registry import kind_of

    kind = kind_of(scene).name
    if kind not in MODES:
        raise ScatterLabError(f"the viewer shows {' and '.join(MODES)} scenes, not {kind} scenes "
                              "(render those with scatterlab sweep scene or the library)")
    return kind


class Viewer:
    """One render worker shared by every page connected to this server.

    A :class:`LiquidGlassScene` is path traced (liquid mode); a :class:`TranslucentScene` is rendered
    with scattered-radiosity maps (translucent mode: material picker, movable light).
    """

    def __init__(self, scene: LiquidGlassScene | TranslucentScene, *, width: int, height: int,
                 token: str | None = None, host: str = "127.0.0.1", variant: str | None = None,
                 integrator: str | None = None,
                 spp_per_pass: int | None = None) -> None:
        self.scene, self.width, self.height, self.token, self.host = scene, width, height, token, host
        self.mode = viewer_mode(scene)
        self.state_type = MODES[self.mode]
        translucent = self.mode == "translucent"
        self.state = self.state_type.from_scene(scene)
        #: Liquids the page may pick: the built-in ones, the scene's, and recipes uploaded to this server.
        self.liquids = list(dict.fromkeys([*liquid_names(), *([] if translucent else [scene.liquid.model])]))
        self._recipes = tempfile.TemporaryDirectory(prefix="scatterlab-recipes-")
        self.process, self.commands, self.frames = worker.start(to_dict(scene), width, height, variant=variant,
                                                                 integrator=integrator, translucent=translucent,
                                                                 spp_per_pass=spp_per_pass)
        self.sockets: set[web.WebSocketResponse] = set()
        self.photo: np.ndarray | None = None
        self.last_frame: tuple[dict, bytes] | None = None
        self.error: str | None = None
        self._snapshots: dict[int, asyncio.Future] = {}
        self._ids = itertools.count(1)
        self._pump: asyncio.Task | None = None
        self._work = WorkGate()  # photo decodes, comparisons, spectra: one at a time, bounded

    # ---- worker side -----------------------------------------------------------------
    async def pump(self) -> None:
        """Forward worker output to the pages (runs until cancelled)."""
        loop = asyncio.get_running_loop()
        while True:
            item = await loop.run_in_executor(None, self._next)
            if item is None:
                continue
            if item[0] == "frame":
                self.last_frame = (item[1], item[2])
                await self._broadcast(item[1], item[2])
            elif item[0] == "snapshot":
                future = self._snapshots.pop(item[1], None)
                if future is not None and not future.done():
                    future.set_result(item[2:])
            elif item[0] == "error":
                self.error = item[1]
                await self._broadcast({"type": "error", "message": item[1]}, None)

    def _next(self):
        try:
            return self.frames.get(timeout=0.2)
        except Exception:  # noqa: BLE001 - queue.Empty or a closed queue at shutdown
            return None

    async def _broadcast(self, message: dict, payload: bytes | None) -> None:
        for ws in list(self.sockets):
            try:
                await ws.send_str(json.dumps({"type": "frame", **message} if payload is not None else message))
                if payload is not None:
                    await ws.send_bytes(payload)
            except (ConnectionError, RuntimeError):
                self.sockets.discard(ws)

    async def snapshot(self, timeout: float = 30.0):
        """(image, scene description, spp) of the current full-resolution accumulation."""
        request = next(self._ids)
        future = asyncio.get_running_loop().create_future()
        self._snapshots[request] = future
        self.commands.put(("snapshot", request))
        return await asyncio.wait_for(future, timeout)

    def change(self, changes: object, moving: bool) -> ViewState:
        if isinstance(changes, dict) and "liquid" in changes and changes["liquid"] not in self.liquids:
            raise ScatterLabError(f"unknown liquid {changes['liquid']!r}; choose one of the menu's "
                                  f"({', '.join(map(str, self.liquids))}) or upload a recipe")
        self.state = self.state.updated(changes)
        self.commands.put(("state", self.state.to_dict(), bool(moving)))
        return self.state

    def stop(self) -> None:
        """Stop the worker and make sure no process is left behind."""
        try:
            self.commands.put(("stop",))
        except (ValueError, OSError):
            pass
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()

    # ---- HTTP side -------------------------------------------------------------------
    def app(self) -> web.Application:
        app = web.Application(client_max_size=MAX_UPLOAD_BYTES + 1024 * 1024,
                              middlewares=[guard(self.token, host=self.host)])
        app.add_routes([
            web.get("/", self.page), web.get("/app.js", self.script), web.get("/ws", self.websocket),
            web.get("/api/state", self.get_state), web.post("/api/photo", self.post_photo),
            web.get("/api/photo.jpg", self.get_photo), web.get("/api/view", self.get_view),
            web.get("/api/compare", self.get_compare), web.get("/api/save/{name}", self.get_save),
            web.get("/api/optics", self.get_optics), web.post("/api/recipe", self.post_recipe),
        ])

        async def on_startup(_app):
            self._pump = asyncio.create_task(self.pump())

        async def on_cleanup(_app):
            if self._pump:
                self._pump.cancel()
            for ws in list(self.sockets):
                await ws.close()
            await asyncio.get_running_loop().run_in_executor(None, self.stop)

        app.on_startup.append(on_startup)
        app.on_cleanup.append(on_cleanup)
        return app

    async def page(self, request: web.Request) -> web.Response:
        return web.FileResponse(STATIC / "index.html")

    async def script(self, request: web.Request) -> web.Response:
        return web.FileResponse(STATIC / "app.js")

    async def get_state(self, request: web.Request) -> web.Response:
        titles = {} if self.mode != "liquid" else {name: get_liquid(name).title for name in self.liquids}
        return web.json_response({"state": self.state.to_dict(), "mode": self.mode, **self.state.describe(),
                                  "liquids": self.liquids, "liquid_titles": titles,
                                  "width": self.width, "height": self.height, "worker_pid": self.process.pid,
                                  "photo": self.photo is not None, "error": self.error,
                                  "frame": self.last_frame[0] if self.last_frame else None})

    async def websocket(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(max_msg_size=MAX_MESSAGE_BYTES)
        await ws.prepare(request)
        self.sockets.add(ws)
        await ws.send_str(json.dumps({"type": "state", "state": self.state.to_dict()}))
        async for message in ws:
            if message.type != web.WSMsgType.TEXT:
                continue
            try:
                data = json.loads(message.data)
                if not isinstance(data, dict) or data.get("type") != "state":
                    raise ScatterLabError('messages must be {"type": "state", "changes": {...}, "moving": bool}')
                state = self.change(data.get("changes", {}), bool(data.get("moving", False)))
                await ws.send_str(json.dumps({"type": "state", "state": state.to_dict()}))
            except (ScatterLabError, json.JSONDecodeError, TypeError) as exc:
                await ws.send_str(json.dumps({"type": "error", "message": str(exc)}))
        self.sockets.discard(ws)
        return ws

    async def post_photo(self, request: web.Request) -> web.Response:
        from scatterlab.compare.images import image_size, load_image, match_size

        body = await read_body(request, MAX_UPLOAD_BYTES, "the photograph")
        suffix = next((ext for magic, ext in IMAGE_MAGIC.items() if body.startswith(magic)), None)
        if suffix is None:
            raise ScatterLabError("upload a PNG, JPEG, TIFF or EXR image")
        fd, name = tempfile.mkstemp(suffix=suffix)
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(body)
            width, height = image_size(name)
            if width * height > MAX_PHOTO_PIXELS:
                raise ScatterLabError(f"the photograph is {width}×{height}: at most {MAX_PHOTO_PIXELS / 1e6:g} "
                                      "megapixels")
            async with self._work.slot("a photograph"):
                photo = await asyncio.get_running_loop().run_in_executor(None, load_image, name)
        finally:
            os.unlink(name)
        self.photo = match_size(photo, (self.height, self.width), resize=True, name="photograph")
        return web.json_response({"ok": True, "width": self.width, "height": self.height})

    def _require_photo(self) -> np.ndarray:
        if self.photo is None:
            raise ScatterLabError("load a reference photograph first")
        return self.photo

    async def get_photo(self, request: web.Request) -> web.Response:
        return web.Response(body=jpeg(self._require_photo()), content_type="image/jpeg")

    async def get_view(self, request: web.Request) -> web.Response:
        from scatterlab.compare.error_maps import error_image

        photo = self._require_photo()
        mode = request.query.get("mode", "")
        if mode not in ("difference", "error"):
            raise ScatterLabError("mode must be 'difference' or 'error'")
        image, _, _ = await self.snapshot()
        if mode == "difference":
            return web.Response(body=jpeg(np.abs(image - photo) * 4.0), content_type="image/jpeg")
        buffer = io.BytesIO()
        import imageio.v3 as iio

        iio.imwrite(buffer, error_image(photo, image), extension=".png")
        return web.Response(body=buffer.getvalue(), content_type="image/png")

    async def get_compare(self, request: web.Request) -> web.Response:
        from scatterlab.compare import Region, compare
        from scatterlab.compare.regions import parse_patch

        photo = self._require_photo()
        patch = request.query.get("patch")
        region = Region(patch=parse_patch(patch)) if patch else Region()
        image, _, spp = await self.snapshot()
        async with self._work.slot("a comparison"):
            result = await asyncio.get_running_loop().run_in_executor(None, compare, photo, image, region,
                                                                      ("rmse", "ssim"))
        return web.json_response({**result, "spp": spp})

    async def get_optics(self, request: web.Request) -> web.Response:
        if self.mode != "liquid":
            raise ScatterLabError("optical properties are shown for the glass of liquid")
        state = self.state
        sides = {"a": state.values} | ({"b": state.values_b} if state.split else {})
        loop = asyncio.get_running_loop()
        liquid = get_liquid(state.liquid)
        out = {}
        for side, values in sides.items():
            out[side] = (await loop.run_in_executor(None, lambda v=values: liquid.optics(**dict(v)))).to_dict()
        return web.json_response({"liquid": state.liquid, "title": liquid.title, **out})

    async def post_recipe(self, request: web.Request) -> web.Response:
        """A recipe (JSON) checked field by field; once valid it joins the liquid menu."""
        from scatterlab.materials.recipe import recipe_liquid

        if self.mode != "liquid":
            raise ScatterLabError("recipes fill the glass of liquid")
        body = await read_body(request, MAX_RECIPE_BYTES, "a recipe")
        try:
            data = json.loads(body)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ScatterLabError(f"the recipe is not valid JSON: {exc}") from None
        liquid = await asyncio.get_running_loop().run_in_executor(None, recipe_liquid, data, "recipe")
        path = Path(self._recipes.name) / f"recipe-{next(self._ids)}.json"
        path.write_text(json.dumps(data), encoding="utf-8")
        self.liquids.append(str(path))
        return web.json_response({"liquid": str(path), "title": liquid.title})

    async def get_save(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name not in ("image.exr", "image.png", "scene.json"):
            raise ScatterLabError("save image.exr, image.png or scene.json")
        image, description, _ = await self.snapshot()
        headers = {"Content-Disposition": f'attachment; filename="scatterlab-{name}"'}
        if name == "scene.json":
            return web.Response(text=json.dumps(to_dict(description), indent=2), content_type="application/json",
                                headers=headers)
        with tempfile.TemporaryDirectory() as folder:
            from scatterlab.exr import write_exr
            from scatterlab.render.io import write_png

            path = Path(folder) / name
            (write_exr if name.endswith(".exr") else write_png)(path, image)
            body = path.read_bytes()
        return web.Response(body=body, content_type="image/x-exr" if name.endswith(".exr") else "image/png",
                            headers=headers)


def serve(scene: LiquidGlassScene | TranslucentScene, *, host: str = "127.0.0.1", port: int = 8000, width: int = 400, height: int = 300,
          variant: str | None = None, integrator: str | None = None, spp_per_pass: int | None = None,
          no_token: bool = False) -> None:
    """Run the viewer until Ctrl-C behind a random token (:mod:`scatterlab.webapp`; ``no_token`` on loopback
    only). ``spp_per_pass``: the glass's samples per pixel per pass (default
    :func:`~scatterlab.viewer.worker.passes_for`)."""
    token = new_token(host, no_token=no_token)
    viewer = Viewer(scene, width=width, height=height, token=token, host=host, variant=variant,
                    integrator=integrator, spp_per_pass=spp_per_pass)
    try:
        run(viewer.app(), host=host, port=port, title="ScatterLab viewer", token=token)
    finally:
        viewer.stop()
