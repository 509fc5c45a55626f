"""``scatterlab paint``: the web app for inspecting and painting with measured BRDFs (paper V).

The library computes what the page needs — each material's ρ, f_max and reflection factor, its
table packed as an atlas (:func:`~scatterlab.paint.brdf_atlas.atlas`), the environment's SH
coefficients — and the page renders with WebGL2 (three.js, vendored by ``make``) and paints
client-side; the server keeps the labels it is sent and writes paintings.

Routes (all but the page and its static files need ``?token=…`` beyond loopback)::

    GET /                              the page
    GET /api/state                     palette, mesh, environments, light, C
    GET /api/mesh/{positions|normals|uv|indices}.bin   little-endian float32 / float32 / float32 / uint32
    GET /api/mesh/{sites|labels}.bin   what the brush tests — the vertices, or each texel's point (NaN off the
                                       UV charts) — float32 × 3, and their labels, uint16
    GET /api/material/{i}/atlas.bin    the table's atlas, float32 RGBA (810 × 1800 × 4)
    GET /api/material/{i}/swatch.png   a sphere of the material
    GET /api/environment/{i}.bin       float32 RGBA latitude–longitude map (128 × 256)
    POST /api/material?name=N          a MERL .binary file (its exact size is checked) joins the palette
    POST /api/mesh?name=FILE.ply       a mesh (PLY, OBJ, GLB, STL; ≤ 64 MB) replaces the model; labels reset (in a
                                       texture when it has UVs and the server was started with --labels auto)
    PUT /api/labels                    the page's labels, uint16 per site (vertex, or texel row by row from v = 0)
    POST /api/save?name=N[&overwrite=1] writes N.json + N.ply into the save folder
    GET /api/paintings                 the saved paintings; POST /api/load?name=N loads one
    POST /api/truth                    {"view": …, "environment": i, "exposure": x, "tone": 0|1, "passes": n}: n more
                                       path-traced passes of that view (the merl plugin; restarted when the view,
                                       the labels or the environment change), as a PNG in the page's display
                                       transform; header X-Samples holds the samples per pixel so far
"""

from __future__ import annotations

import asyncio
import io
import json
import re
import tempfile
import threading
from pathlib import Path

import numpy as np

from scatterlab.brdf.merl import read_merl
from scatterlab.errors import ScatterLabError
from scatterlab.paint import painting as paintings
from scatterlab.paint.ambient import shader_coefficients
from scatterlab.paint.environment import Environment
from scatterlab.paint.brdf_atlas import ATLAS_SHAPE, DEFAULT_C, PaintMaterial, atlas
from scatterlab.paint.painting import DEFAULT_TEXTURE_SIZE, MAX_MATERIALS, Painting
from scatterlab.paint.ground_truth import FOV_Y_DEG, IMAGE_SIDE_PX, LIGHT_INTENSITY_W_PER_SR
from scatterlab.paint.texels import MAX_SIZE, MIN_SIZE
from scatterlab.webapp import Limit, WorkGate, cancellable, guard, new_token, read_body, run, web

STATIC = Path(__file__).parent / "static"
VENDOR = STATIC / "vendor"
MAX_MERL_BYTES = 40 * 2**20
MAX_MESH_BYTES = 64 * 2**20
MAX_TRUTH_PASSES = 64
MAX_VIEW_BYTES = 64 * 1024
MAX_EXPOSURE = 1e6
#: The most triangles an uploaded mesh may have (the page keeps every one in WebGL buffers).
MAX_MESH_TRIANGLES = 4_000_000
TRUTH_SPP_PER_PASS = 4
MESH_SUFFIXES = (".ply", ".obj", ".glb", ".gltf", ".stl")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")

def limits() -> tuple[Limit, ...]:
    """Every numeric input of every endpoint and its range (docs/paint.md's table is generated from it)."""
    return (
        Limit("POST /api/truth", "body", 0, MAX_VIEW_BYTES, "bytes", "a JSON object"),
        Limit("POST /api/truth", "view.fov_y_deg", *FOV_Y_DEG, "°", "vertical field of view"),
        Limit("POST /api/truth", "view.width", *IMAGE_SIDE_PX, "px", "whole pixels"),
        Limit("POST /api/truth", "view.height", *IMAGE_SIDE_PX, "px", "whole pixels"),
        Limit("POST /api/truth", "view.light_intensity", *LIGHT_INTENSITY_W_PER_SR, "W/sr"),
        Limit("POST /api/truth", "view.eye, target, up, light_position", "finite", "finite", "m", "three numbers each"),
        Limit("POST /api/truth", "view.object_to_world", "finite", "finite", "", "16 numbers, an invertible placement"),
        Limit("POST /api/truth", "exposure", 0.0, MAX_EXPOSURE, "", "exclusive at both ends"),
        Limit("POST /api/truth", "tone", 0, 1, "", "0 clip, 1 Reinhard"),
        Limit("POST /api/truth", "environment", 0, "environments − 1", "", "an index"),
        Limit("POST /api/truth", "passes", 1, MAX_TRUTH_PASSES, "passes", f"{TRUTH_SPP_PER_PASS} spp each"),
        Limit("GET /api/material/{index}/…", "index", 0, "materials − 1", "", "atlas.bin, swatch.png"),
        Limit("GET /api/environment/{index}.bin", "index", 0, "environments − 1"),
        Limit("POST /api/material", "body", 0, MAX_MERL_BYTES, "bytes", "exactly a MERL table's size"),
        Limit("POST /api/material", "materials", 1, MAX_MATERIALS, "materials", "the palette, uploads included"),
        Limit("POST /api/mesh", "body", 0, MAX_MESH_BYTES, "bytes", ", ".join(MESH_SUFFIXES)),
        Limit("POST /api/mesh", "triangles", 1, MAX_MESH_TRIANGLES, "triangles"),
        Limit("POST /api/mesh", "texture size", MIN_SIZE, MAX_SIZE, "texels a side", "`--texture-size`, for meshes with UVs"),
        Limit("PUT /api/labels", "body", "2 × sites", "2 × sites", "bytes", "one uint16 per vertex or texel"),
        Limit("PUT /api/labels", "label", 0, "materials − 1", "", "each site's"),
        Limit("POST /api/save, /api/load, /api/material", "name", 1, 64, "characters", "letters, digits, '.', '_', '-'"),
    )


def _name(value: str | None, what: str) -> str:
    if not value or not _NAME.match(value):
        raise ScatterLabError(f"{what} must be 1–64 letters, digits, '.', '_' or '-', got {value!r}")
    return value


class PaintApp:
    """The palette, the painted mesh, the environments and the save folder of one server."""

    def __init__(self, materials: list[PaintMaterial], sources: list[str], mesh, environments: list[Environment],
                 save_dir: Path, *, token: str | None = None, host: str = "127.0.0.1", labels_on: str = "auto",
                 texture_size: int = DEFAULT_TEXTURE_SIZE) -> None:
        if not materials:
            raise ScatterLabError("the palette needs at least one material")
        self.materials, self.environments, self.save_dir = list(materials), environments, save_dir
        self.token, self.host = token, host
        self.labels_on, self.texture_size = labels_on, texture_size  # for each new mesh
        self.painting = Painting.blank(mesh, [m.name for m in materials], sources, labels_on=labels_on,
                                       texture_size=texture_size)
        self._atlases: dict[int, bytes] = {}
        self._truth: tuple | None = None  # (key, progressive renderer, material files) of the last view
        self._work = WorkGate()  # renders, mesh and material processing: one at a time, bounded

    # ---- what the page reads ---------------------------------------------------------
    def state(self) -> dict:
        mesh = self.painting.mesh
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        return {"materials": [m.describe() for m in self.materials], "default_c": DEFAULT_C,
                "atlas_shape": list(ATLAS_SHAPE),
                "mesh": {"vertex_count": len(mesh.vertices), "face_count": len(mesh.faces),
                         "bounds": [lo.tolist(), hi.tolist()], "has_uv": mesh.uv is not None,
                         "labels_on": self.painting.labels_on, "texture_size": self.painting.texture_size},
                "environments": [{"name": e.name, "sh": shader_coefficients(e.coefficients),
                                  "shape": list(e.page_image.shape)} for e in self.environments],
                "saved": self.saved()}

    def saved(self) -> list[str]:
        return sorted(p.stem for p in self.save_dir.glob("*.json")) if self.save_dir.is_dir() else []

    def atlas_bytes(self, index: int) -> bytes:
        if index not in self._atlases:
            self._atlases[index] = atlas(self.material(index).table).astype("<f4").tobytes()
        return self._atlases[index]

    def material(self, index: int) -> PaintMaterial:
        if not 0 <= index < len(self.materials):
            raise ScatterLabError(f"no material {index}; the palette has {len(self.materials)}")
        return self.materials[index]

    def environment(self, index: int) -> Environment:
        if not 0 <= index < len(self.environments):
            raise ScatterLabError(f"no environment {index}; there are {len(self.environments)}")
        return self.environments[index]

    # ---- what the page changes ---------------------------------------------------------
    def add_material(self, body: bytes, name: str) -> dict:
        if len(self.materials) >= MAX_MATERIALS:
            raise ScatterLabError(f"the palette is full ({MAX_MATERIALS} materials)")
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / f"{name}.binary"
            path.write_bytes(body)
            table = read_merl(path)  # refuses truncated files and wrong dimensions
        material = PaintMaterial.from_table(table, samples=50_000)
        self.materials.append(material)
        self.painting.materials.append(material.name)
        self.painting.sources.append(f"upload:{name}")
        return material.describe()

    def replace_mesh(self, body: bytes, filename: str) -> None:
        suffix = Path(filename).suffix.lower()
        if suffix not in MESH_SUFFIXES:
            raise ScatterLabError(f"a mesh is one of {', '.join(MESH_SUFFIXES)}, got {filename!r}")
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / f"upload{suffix}"
            path.write_bytes(body)
            mesh = paintings.load_mesh(path)
        if len(mesh.faces) > MAX_MESH_TRIANGLES:
            raise ScatterLabError(f"the mesh has {len(mesh.faces):,} triangles; at most {MAX_MESH_TRIANGLES:,}")
        self.painting = Painting.blank(mesh, self.painting.materials, self.painting.sources, labels_on=self.labels_on,
                                       texture_size=self.texture_size)

    def set_labels(self, body: bytes) -> None:
        count = self.painting.site_count
        if len(body) != 2 * count:
            raise ScatterLabError(f"labels are {count} uint16 values ({2 * count} bytes), got {len(body)} bytes")
        self.painting.set_labels(np.frombuffer(body, "<u2"))

    def save(self, name: str, overwrite: bool) -> Path:
        self.save_dir.mkdir(parents=True, exist_ok=True)
        return self.painting.save(self.save_dir / f"{name}.json", overwrite=overwrite)

    def load(self, name: str) -> None:
        path = self.save_dir / f"{name}.json"
        if not path.is_file():
            raise ScatterLabError(f"no saved painting {name!r}; saved: {', '.join(self.saved()) or 'none'}")
        self.adopt(paintings.load(path))

    def adopt(self, loaded: Painting) -> None:
        """Take a loaded painting's mesh and labels, its materials matched to the palette by name."""
        palette = [m.name for m in self.materials]
        missing = [n for n in loaded.materials if n not in palette]
        if missing:
            raise ScatterLabError(f"the painting uses materials not in the palette: {', '.join(missing)}")
        remap = np.array([palette.index(n) for n in loaded.materials], np.uint16)
        self.painting = Painting(loaded.mesh, palette, remap[loaded.labels], sources=self.painting.sources,
                                 texture_size=loaded.texture_size)

    def truth(self, view, environment: int, passes: int, cancelled: threading.Event | None = None):
        """The path-traced image (working RGB) of ``view`` after ``passes`` more passes, and its spp. When
        ``cancelled`` is set (the client went away) it stops after the pass under way; what is accumulated
        serves the next request."""
        from scatterlab.paint.ground_truth import SceneFiles, scene_dict
        from scatterlab.render.plugins import load_error, register
        from scatterlab.render.progressive import ProgressiveRenderer

        chosen = self.environment(environment)
        _check_passes(passes)
        key = (view, environment, self.painting.labels.tobytes(), len(self.painting.mesh.vertices),
               self.painting.texture_size)
        if self._truth is None or self._truth[0] != key:
            mi = register()
            files = self._truth[2] if self._truth else SceneFiles()
            try:
                scene = mi.load_dict(scene_dict(self.painting, self.materials, view, chosen,
                                                files, sources=self.painting.sources))
            except RuntimeError as exc:
                raise load_error(exc) from None
            self._truth = (key, ProgressiveRenderer(scene, spp_per_pass=TRUTH_SPP_PER_PASS), files)
        renderer = self._truth[1]
        for _ in range(passes):
            if cancelled is not None and cancelled.is_set():
                return None, renderer.spp
            image = renderer.render_pass()
        return image.copy(), renderer.spp

    # ---- HTTP ---------------------------------------------------------------------------
    def app(self) -> web.Application:
        app = web.Application(client_max_size=MAX_MESH_BYTES + 2**20,
                              middlewares=[guard(self.token, host=self.host)])
        app.add_routes([
            web.get("/", self.page), web.get("/static/{path:.+}", self.static),
            web.get("/api/state", self.get_state), web.get("/api/mesh/{part}.bin", self.get_mesh),
            web.get("/api/material/{index}/atlas.bin", self.get_atlas),
            web.get("/api/material/{index}/swatch.png", self.get_swatch),
            web.get("/api/environment/{index}.bin", self.get_environment),
            web.post("/api/material", self.post_material), web.post("/api/mesh", self.post_mesh),
            web.put("/api/labels", self.put_labels), web.post("/api/save", self.post_save),
            web.get("/api/paintings", self.get_paintings), web.post("/api/load", self.post_load),
            web.post("/api/truth", self.post_truth),
        ])
        return app

    async def page(self, request: web.Request) -> web.Response:
        return web.FileResponse(STATIC / "index.html")

    async def static(self, request: web.Request) -> web.Response:
        path = (STATIC / request.match_info["path"]).resolve()
        if STATIC.resolve() not in path.parents or not path.is_file():
            raise web.HTTPNotFound(text="no such file" + ("" if VENDOR.is_dir() else
                                                          " (three.js is not vendored: run `make setup`)"))
        return web.FileResponse(path)

    async def get_state(self, request: web.Request) -> web.Response:
        return web.json_response(self.state())

    def mesh_part(self, part: str) -> bytes:
        painting = self.painting
        mesh = painting.mesh
        arrays = {"positions": (lambda: mesh.vertices, "<f4"), "normals": (lambda: mesh.normals, "<f4"),
                  "uv": (lambda: np.zeros((len(mesh.vertices), 2)) if mesh.uv is None else mesh.uv, "<f4"),
                  "indices": (lambda: mesh.faces, "<u4"), "sites": (lambda: painting.sites, "<f4"),
                  "labels": (lambda: painting.labels, "<u2")}
        if part not in arrays:
            raise ScatterLabError(f"the mesh parts are {', '.join(arrays)}")
        array, dtype = arrays[part]
        return np.ascontiguousarray(array(), dtype).tobytes()

    async def get_mesh(self, request: web.Request) -> web.Response:
        # the texels' points take seconds on a large mesh the first time: off the event loop
        body = await asyncio.get_running_loop().run_in_executor(None, self.mesh_part, request.match_info["part"])
        return web.Response(body=body, content_type="application/octet-stream")

    def _index(self, request: web.Request) -> int:
        try:
            return int(request.match_info["index"])
        except ValueError:
            raise ScatterLabError("an index is an integer") from None

    async def get_atlas(self, request: web.Request) -> web.Response:
        index = self._index(request)
        body = await asyncio.get_running_loop().run_in_executor(None, self.atlas_bytes, index)
        return web.Response(body=body, content_type="application/octet-stream")

    async def get_swatch(self, request: web.Request) -> web.Response:
        material = self.material(self._index(request))
        image = await asyncio.get_running_loop().run_in_executor(None, material.swatch)  # linear sRGB
        scale = max(1.0, float(np.percentile(image, 99)))  # a mirror's highlight would darken the rest
        return web.Response(body=display_png(image / scale, 1.0, 0), content_type="image/png")

    async def get_environment(self, request: web.Request) -> web.Response:
        return web.Response(body=self.environment(self._index(request)).page_image.astype("<f4").tobytes(),
                            content_type="application/octet-stream")

    async def post_material(self, request: web.Request) -> web.Response:
        name = _name(request.query.get("name"), "a material's name")
        if name in self.painting.materials:
            raise ScatterLabError(f"the palette already has a material named {name!r}")
        body = await read_body(request, MAX_MERL_BYTES, "a MERL file")
        async with self._work.slot("a material's tables"):
            described = await asyncio.get_running_loop().run_in_executor(None, self.add_material, body, name)
        return web.json_response({"material": described, "index": len(self.materials) - 1})

    async def post_mesh(self, request: web.Request) -> web.Response:
        filename = request.query.get("name", "")
        body = await read_body(request, MAX_MESH_BYTES, "a mesh")
        async with self._work.slot("a mesh"):
            await asyncio.get_running_loop().run_in_executor(None, self.replace_mesh, body, filename)
        return web.json_response(self.state())

    async def put_labels(self, request: web.Request) -> web.Response:
        self.set_labels(await read_body(request, 2 * self.painting.site_count + 1, "a label upload"))
        return web.json_response({"ok": True})

    async def post_save(self, request: web.Request) -> web.Response:
        name = _name(request.query.get("name"), "a painting's name")
        path = self.save(name, request.query.get("overwrite") == "1")
        return web.json_response({"saved": str(path), "paintings": self.saved()})

    async def get_paintings(self, request: web.Request) -> web.Response:
        return web.json_response({"paintings": self.saved(), "folder": str(self.save_dir)})

    async def post_load(self, request: web.Request) -> web.Response:
        name = _name(request.query.get("name"), "a painting's name")
        await asyncio.get_running_loop().run_in_executor(None, self.load, name)
        return web.json_response(self.state())

    async def post_truth(self, request: web.Request) -> web.Response:
        from scatterlab.paint.ground_truth import PageView

        try:
            data = json.loads(await read_body(request, MAX_VIEW_BYTES, "a view"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise ScatterLabError(f"the request is not JSON: {exc}") from None
        if not isinstance(data, dict):
            raise ScatterLabError("the request is a JSON object")
        view = PageView.from_dict(data.get("view"))
        exposure, tone = data.get("exposure", 1.0), _integer(data.get("tone", 1), "tone")
        if isinstance(exposure, bool) or not isinstance(exposure, (int, float)) or not 0 < exposure < MAX_EXPOSURE:
            raise ScatterLabError(f"exposure must be a number between 0 and {MAX_EXPOSURE:g} (exclusive), got {exposure!r}")
        if tone not in (0, 1):
            raise ScatterLabError(f"tone must be 0 (clip) or 1 (Reinhard), got {tone!r}")
        environment, passes = _integer(data.get("environment", 0), "environment"), _integer(data.get("passes", 1), "passes")
        self.environment(environment)
        _check_passes(passes)  # before waiting for the renderer: a refusal is immediate
        async with self._work.slot("a render"):  # one Mitsuba render at a time; a client gone stops it
            image, spp = await cancellable(lambda cancelled: self.truth(view, environment, passes, cancelled))
        from scatterlab.color.display import working_to_srgb

        linear = np.clip(working_to_srgb(image, encode=False, clip=False), 0, None)
        return web.Response(body=display_png(linear, exposure, tone), content_type="image/png",
                            headers={"X-Samples": str(spp)})


def _check_passes(passes: int) -> None:
    if not 1 <= passes <= MAX_TRUTH_PASSES:
        raise ScatterLabError(f"passes must be 1 to {MAX_TRUTH_PASSES}, got {passes!r}")


def _integer(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScatterLabError(f"{what} must be an integer, got {value!r}")
    return value


def display_png(image: np.ndarray, exposure: float, tone: int) -> bytes:
    """A linear sRGB image through the page's display transform (its shaders' ``display``): × exposure,
    Reinhard c/(1 + c) when ``tone`` is 1, clipped, sRGB-encoded; as PNG bytes."""
    import colour
    import imageio.v3 as iio

    c = np.asarray(image, float) * exposure
    c = c / (1 + c) if tone == 1 else c
    encoded = colour.cctf_encoding(np.clip(c, 0, 1), function="sRGB")
    buffer = io.BytesIO()
    iio.imwrite(buffer, (encoded * 255 + 0.5).astype(np.uint8), extension=".png")
    return buffer.getvalue()


def serve(app: PaintApp, *, host: str = "127.0.0.1", port: int = 8010, no_token: bool = False) -> None:
    """Run the paint page until Ctrl-C behind a random token (:mod:`scatterlab.webapp`; ``no_token`` on
    loopback only)."""
    if not (VENDOR / "three.module.js").is_file():
        raise ScatterLabError("three.js is not vendored into the package's static files: run `make setup` "
                              "(it runs `tools/vendor-web.sh`, which needs npm)")
    app.token, app.host = new_token(host, no_token=no_token), host
    run(app.app(), host=host, port=port, title="ScatterLab paint", token=app.token)
