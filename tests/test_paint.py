"""Paper V's paint page, library side: SH ambient, the reflection factor, the atlas, the painting model,
and the server's API (no browser: tests/test_paint_browser.py drives the page)."""

import json

import numpy as np
import pytest

from scatterlab.brdf.synthetic import PRESETS, AnalyticBRDF
from scatterlab.errors import ScatterLabError
from scatterlab.paint import ambient
from scatterlab.paint.brdf_atlas import ATLAS_SHAPE, TILE_COLUMNS, PaintMaterial, atlas, reflection_factor
from scatterlab.paint.painting import Painting, checksum, default_mesh, load, model, parse
from scatterlab.paint.texels import texel_points

RNG = np.random.default_rng(7)


def _unit(count):
    v = RNG.normal(size=(count, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_sh_ambient_of_a_constant_environment_is_rho_times_its_radiance():
    radiance = np.array([0.7, 1.3, 2.0])
    coefficients = ambient.project(np.broadcast_to(radiance, (8, 16, 3)))
    rho = np.array([0.8, 0.3, 0.05])
    np.testing.assert_allclose(ambient.ambient(coefficients, _unit(50), rho), np.broadcast_to(rho * radiance, (50, 3)),
                               rtol=1e-12)


def test_sh_irradiance_of_a_linear_environment_is_exact():
    # L(ω) = 1 + a·ω lies in the l ≤ 1 band: E(n) = π + (2π/3) a·n exactly (R&H 2001, Â₀ = π, Â₁ = 2π/3).
    # The map holds L at pixel centres; the midpoint rule's error is O((π/H)²) ≈ 1e-4 at H = 256.
    axis = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    d = ambient.world_directions(256)
    env = np.repeat((1 + 0.5 * d @ axis)[..., None], 3, axis=-1)
    n = _unit(40)
    expected = np.pi * (1 + 0.5 * (2 / 3) * n @ axis)
    np.testing.assert_allclose(ambient.irradiance(ambient.project(env), n)[:, 1], expected, rtol=1e-4)


def test_sh_projection_recovers_each_basis_function():
    d = ambient.world_directions(512)
    y = ambient.basis(d)
    for k in range(9):  # Y_k + 1 (radiances are ≥ 0): the constant 1 is Y00 / C0, i.e. 2√π on Y00
        c = ambient.project(np.repeat(1 + y[..., k, None], 3, axis=-1))[:, 0]
        expected = np.eye(9)[k] + 2 * np.sqrt(np.pi) * np.eye(9)[0]
        np.testing.assert_allclose(c, expected, atol=2e-4)  # orthonormal; midpoint error O((π/H)²)


def test_environment_maps_must_be_twice_as_wide_as_high_and_finite():
    with pytest.raises(ScatterLabError, match="twice as wide"):
        ambient.project(np.ones((8, 8, 3)))
    with pytest.raises(ScatterLabError, match="finite"):
        ambient.project(np.full((4, 8, 3), np.nan))


def test_reflection_factor_is_zero_for_any_lambertian_and_one_for_a_metal():
    for colour in [(0.8, 0.8, 0.8), (0.7, 0.08, 0.05)]:
        table = AnalyticBRDF(colour, (0.0, 0.0, 0.0), 1.0).table("lambert")
        material = PaintMaterial.from_table(table, samples=20_000)
        np.testing.assert_allclose(material.reflectance, colour, rtol=1e-9)  # f = ρ/π exactly: zero variance
        assert material.describe()["reflection_factor"] == pytest.approx(0.0, abs=1e-9)
    metal = PaintMaterial.from_table(PRESETS["polished-steel"].table("steel"), samples=20_000)
    assert metal.describe()["reflection_factor"] == 1.0
    # the formula between its limits: f̄_max/(C ρ_avg) − 1 = 0.5
    assert reflection_factor(np.array([1.5, 1.5, 1.5]), np.array([1.0, 1.0, 1.0]), c=1.0) == pytest.approx(0.5)
    with pytest.raises(ScatterLabError, match="C must be"):
        reflection_factor(np.ones(3), np.ones(3), c=0.0)


def test_atlas_holds_every_bin_in_its_tile():
    table = PRESETS["red-plastic"].table("red")
    packed = atlas(table)
    assert packed.shape == ATLAS_SHAPE and packed.dtype == np.float32
    values, measured = table.values, np.mean(table.measured, axis=0)
    for k in (0, 9, 10, 47, 89):
        row, column = divmod(k, TILE_COLUMNS)
        tile = packed[row * 90:(row + 1) * 90, column * 180:(column + 1) * 180]
        np.testing.assert_array_equal(tile[..., :3], values[k].astype(np.float32))
        np.testing.assert_array_equal(tile[..., 3], measured[k].astype(np.float32))


def test_the_brush_takes_the_vertices_inside_its_sphere():
    mesh = default_mesh()
    centre, radius = mesh.vertices[100], 0.15
    painting = Painting(mesh, ["a", "b"])
    painting.paint(centre, radius, 1)
    distances = np.linalg.norm(mesh.vertices.astype(float) - centre, axis=1)
    np.testing.assert_array_equal(np.flatnonzero(painting.labels == 1), np.flatnonzero(distances <= radius))
    with pytest.raises(ScatterLabError, match="radius"):
        painting.paint(centre, 0.0, 1)


def test_undo_and_redo_restore_the_labels_exactly():
    mesh = default_mesh()
    painting = Painting(mesh, ["a", "b", "c"])
    history = [painting.labels.copy()]
    for k, label in [(10, 1), (500, 2), (12, 2)]:
        assert painting.paint(mesh.vertices[k], 0.2, label) > 0
        history.append(painting.labels.copy())
    assert painting.paint(mesh.vertices[12], 0.2, 2) == 0  # nothing changes: no undo step
    for expected in reversed(history[:-1]):
        assert painting.undo()
        np.testing.assert_array_equal(painting.labels, expected)
    assert not painting.undo()
    for expected in history[1:]:
        assert painting.redo()
        np.testing.assert_array_equal(painting.labels, expected)
    with pytest.raises(ScatterLabError, match="bucket 3"):
        painting.paint(mesh.vertices[0], 0.1, 3)


def test_a_saved_painting_loads_with_the_same_labels_and_refuses_another_mesh(tmp_path):
    mesh = default_mesh()
    painting = Painting(mesh, ["white", "steel"], sources=["synthetic:white-lambert", "synthetic:polished-steel"])
    painting.paint(mesh.vertices[0], 0.3, 1)
    path = painting.save(tmp_path / "p.json")
    assert (tmp_path / "p.ply").is_file()
    again = load(path)
    np.testing.assert_array_equal(again.labels, painting.labels)
    assert again.materials == ["white", "steel"] and again.sources == painting.sources
    assert checksum(again.mesh) == checksum(mesh)
    with pytest.raises(ScatterLabError, match="exists"):
        painting.save(path)
    data = json.loads(path.read_text())
    other = default_mesh()
    other.vertices[0] += 0.01
    with pytest.raises(ScatterLabError, match="another mesh"):
        parse(data, other)
    with pytest.raises(ScatterLabError, match="base64"):
        parse({**data, "labels": "***"}, mesh)
    with pytest.raises(ScatterLabError, match="not a ScatterLab painting"):
        parse({"format": "x"}, mesh)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ScatterLabError, match="not JSON"):
        load(tmp_path / "bad.json")


# ---- labels in a texture (paper V: "if a UV map is present … write the labels into a texture") ----------
def _quad(uv_scale=1.0):
    """The unit square in z = 0, two triangles, uv = (x, y) × uv_scale."""
    from scatterlab.geometry.meshes import TriangleMesh

    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    return TriangleMesh(v, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), np.tile(np.float32([0, 0, 1]), (4, 1)),
                        v[:, :2] * uv_scale)


def test_each_texel_of_a_square_holds_its_centre_on_the_model():
    size = 16
    points = texel_points(_quad(), size)
    centres = (np.arange(size) + 0.5) / size
    expected = np.stack(np.meshgrid(centres, centres), axis=-1).reshape(-1, 2)  # row j is v, column i is u
    np.testing.assert_allclose(points[:, :2], expected, atol=1e-6)
    np.testing.assert_array_equal(points[:, 2], 0)


def test_a_triangle_claims_every_texel_its_square_touches_and_none_far_outside():
    from scatterlab.geometry.meshes import TriangleMesh

    size = 32
    quad = _quad()
    half = TriangleMesh(quad.vertices, quad.faces[:1], quad.normals, quad.uv)  # the triangle u ≥ v
    covered = ~np.isnan(texel_points(half, size)[:, 0]).reshape(size, size)
    row, column = np.mgrid[0:size, 0:size]
    touches = column + 1 > row  # the square [i, i+1] × [j, j+1] meets u ≥ v (the corner (i+1, j) does)
    beyond = (row + 0.5 - (column + 0.5)) / np.sqrt(2)  # the centre's distance past the diagonal
    assert np.all(covered[touches])
    assert not np.any(covered[beyond > np.sqrt(0.5)])


def test_the_globe_texels_lie_on_its_sphere_and_cover_its_texture():
    mesh = model("globe")
    points = texel_points(mesh, 64)
    assert not np.isnan(points).any()  # its UVs span the square
    radius = np.linalg.norm(points - np.array([0, 0, 0.5]), axis=1)
    # points on the 128-gon's flat triangles: inside the sphere by at most the sagitta r(1 − cos(π/64))
    assert radius.max() <= 0.5 + 1e-6 and radius.min() >= 0.5 * np.cos(np.pi / 64) - 1e-6


def test_texture_painting_is_as_fine_as_its_texels_not_the_mesh():
    quad, size, radius = _quad(), 64, 0.1
    texture = Painting(quad, ["a", "b"], texture_size=size)
    vertices = Painting(quad, ["a", "b"])
    centre = np.array([0.5, 0.5, 0.0])
    assert vertices.paint(centre, radius, 1) == 0  # the four corners are all 0.7 away
    centres = (np.arange(size) + 0.5) / size
    inside = (centres[None, :] - 0.5) ** 2 + (centres[:, None] - 0.5) ** 2 <= radius ** 2
    assert texture.paint(centre, radius, 1) == inside.sum() > 100  # ≈ π (0.1 · 64)² = 129 texels
    np.testing.assert_array_equal(texture.label_texture(), inside.astype(np.uint16))
    assert texture.undo() and not texture.labels.any()


def test_labels_go_into_a_texture_for_a_mesh_with_uvs_and_on_vertices_otherwise():
    names = ["a", "b"]
    assert Painting.blank(model("globe"), names, texture_size=32).labels_on == "texture"
    assert Painting.blank(model("globe"), names, labels_on="vertices").labels_on == "vertices"
    assert Painting.blank(default_mesh(), names).labels_on == "vertices"
    assert Painting.blank(_quad(uv_scale=2.0), names).labels_on == "vertices"  # tiled UVs: auto paints vertices
    with pytest.raises(ScatterLabError, match="no texture coordinates"):
        Painting.blank(default_mesh(), names, labels_on="texture")
    with pytest.raises(ScatterLabError, match=r"in \[0, 1\]"):
        Painting.blank(_quad(uv_scale=2.0), names, labels_on="texture")
    with pytest.raises(ScatterLabError, match="8 to 4096"):
        Painting.blank(model("globe"), names, texture_size=4)
    with pytest.raises(ScatterLabError, match="per texel"):
        Painting(_quad(), names, labels=np.zeros(4), texture_size=16)


def test_a_texture_painting_saves_its_uvs_and_loads_back_and_refuses_other_uvs(tmp_path):
    from scatterlab.geometry.meshes import TriangleMesh

    globe = model("globe")
    painting = Painting.blank(globe, ["white", "steel"], ["synthetic:white-lambert", "synthetic:polished-steel"],
                              texture_size=64)
    assert painting.paint(globe.vertices[500], 0.2, 1) > 0
    path = painting.save(tmp_path / "globe.json")
    data = json.loads(path.read_text())
    assert data["labels_on"] == "texture" and data["texture_size"] == 64
    again = load(path)
    assert again.texture_size == 64 and again.mesh.uv is not None
    np.testing.assert_array_equal(again.labels, painting.labels)
    np.testing.assert_array_equal(again.mesh.uv, globe.uv)
    np.testing.assert_array_equal(again.mesh.normals, globe.normals)  # the file's own, not recomputed
    shifted = TriangleMesh(globe.vertices, globe.faces, globe.normals, np.clip(globe.uv + 0.01, 0, 1))
    with pytest.raises(ScatterLabError, match="other texture coordinates"):
        parse(data, shifted)


def test_a_version_1_painting_still_loads():
    import base64

    mesh = default_mesh()
    labels = (np.arange(len(mesh.vertices)) % 2).astype("<u2")
    data = {"format": "scatterlab.painting", "version": 1, "materials": [{"name": "a"}, {"name": "b"}],
            "vertex_count": len(mesh.vertices), "vertices_sha256": checksum(mesh),
            "labels": base64.b64encode(labels.tobytes()).decode()}
    np.testing.assert_array_equal(parse(data, mesh).labels, labels)


def test_the_ground_truth_reads_each_hit_material_from_the_label_texture():
    # a furnace: Lambertian tables under a constant radiance 1 reflect exactly ρ; the square seen from above
    # (x right, y up) must show its label texture's lower-left quadrant (u, v < ½) and one painted dab
    from scatterlab.color.display import working_to_srgb
    from scatterlab.paint.ground_truth import SceneFiles, PageView, scene_dict
    from scatterlab.render.plugins import register

    mi = register()
    colours = {"white": (0.8, 0.8, 0.8), "dark": (0.2, 0.4, 0.6)}
    palette = [PaintMaterial.from_table(AnalyticBRDF(c, (0.0, 0.0, 0.0), 1.0).table(n), samples=2000)
               for n, c in colours.items()]
    painting = Painting(_quad(), list(colours), texture_size=8)
    painting.label_texture()[:4, :4] = 1
    assert painting.paint(np.array([0.93, 0.93, 0.0]), 0.05, 1) == 1  # texel (7, 7) alone
    view = PageView(eye=(0.5, 0.5, 3.0), target=(0.5, 0.5, 0.0), up=(0.0, 1.0, 0.0), fov_y_deg=2 * np.degrees(np.arctan(0.5 / 3)),
                width=64, height=64, light_intensity=0.0)
    mi.set_log_level(mi.LogLevel.Warn)
    image = np.array(mi.render(mi.load_dict(scene_dict(painting, palette, view, 1.0, SceneFiles())), spp=64))
    image = working_to_srgb(image.reshape(-1, 3), encode=False, clip=False).reshape(image.shape)
    texel = image.reshape(8, 8, 8, 8, 3)[:, 1:-1, :, 1:-1].mean(axis=(1, 3))  # each texel's inner 6 × 6 pixels
    expected = np.where(np.flipud(painting.label_texture())[..., None] == 1, colours["dark"], colours["white"])
    # per texel 36 pixels × 64 spp; the white region's per-pixel standard error at 64 spp is < 0.02
    np.testing.assert_allclose(texel, expected, atol=0.02)


# ---- the server's API (aiohttp test client) ----------------------------------------------------
@pytest.fixture(scope="module")
def palette():
    return [PaintMaterial.from_table(PRESETS[n].table(n), samples=20_000) for n in ("white-lambert", "polished-steel")]


async def _client(aiohttp_client, palette, tmp_path, token=None):
    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.server import PaintApp

    app = PaintApp(list(palette), ["synthetic:white-lambert", "synthetic:polished-steel"], default_mesh(),
                   [default_environment()], tmp_path / "saved", token=token)
    return app, await aiohttp_client(app.app())


async def test_api_serves_the_mesh_the_atlases_and_the_environment(aiohttp_client, palette, tmp_path):
    from scatterlab.brdf.merl import DIMS

    app, client = await _client(aiohttp_client, palette, tmp_path)
    state = await (await client.get("/api/state")).json()
    vertices, faces = state["mesh"]["vertex_count"], state["mesh"]["face_count"]
    assert [m["name"] for m in state["materials"]] == ["white-lambert", "polished-steel"]
    assert state["environments"][0]["name"] == "studio" and len(state["environments"][0]["sh"]) == 9
    sizes = {"positions": 12 * vertices, "normals": 12 * vertices, "indices": 12 * faces, "labels": 2 * vertices}
    for part, size in sizes.items():
        assert len(await (await client.get(f"/api/mesh/{part}.bin")).read()) == size
    body = await (await client.get("/api/material/1/atlas.bin")).read()
    packed = np.frombuffer(body, "<f4").reshape(ATLAS_SHAPE)
    np.testing.assert_array_equal(packed, atlas(palette[1].table))
    assert (await client.get("/api/material/2/atlas.bin")).status == 400
    swatch = await (await client.get("/api/material/0/swatch.png")).read()
    assert swatch[:4] == b"\x89PNG"
    env = np.frombuffer(await (await client.get("/api/environment/0.bin")).read(), "<f4")
    assert env.size == int(np.prod(state["environments"][0]["shape"]))
    assert DIMS == (90, 90, 180)


async def test_api_serves_a_label_texture_for_a_mesh_with_uvs(aiohttp_client, palette, tmp_path):
    import trimesh

    from scatterlab.paint.environment import default_environment
    from scatterlab.paint.server import PaintApp

    app = PaintApp(list(palette), ["synthetic:white-lambert", "synthetic:polished-steel"], default_mesh(),
                   [default_environment()], tmp_path / "saved", texture_size=32)
    client = await aiohttp_client(app.app())
    assert (await (await client.get("/api/state")).json())["mesh"]["labels_on"] == "vertices"  # the bunny has no UVs
    globe = model("globe")
    obj = trimesh.Trimesh(globe.vertices, globe.faces, process=False)
    obj.visual = trimesh.visual.TextureVisuals(uv=globe.uv)
    state = await (await client.post("/api/mesh?name=globe.obj", data=obj.export(file_type="obj"))).json()
    assert state["mesh"]["labels_on"] == "texture" and state["mesh"]["texture_size"] == 32
    vertices = state["mesh"]["vertex_count"]
    uv = np.frombuffer(await (await client.get("/api/mesh/uv.bin")).read(), "<f4").reshape(vertices, 2)
    assert uv.min() >= 0 and uv.max() <= 1
    sites = np.frombuffer(await (await client.get("/api/mesh/sites.bin")).read(), "<f4").reshape(32 * 32, 3)
    np.testing.assert_array_equal(sites, texel_points(app.painting.mesh, 32))
    labels = (np.arange(32 * 32) % 2).astype("<u2")
    assert (await client.put("/api/labels", data=labels[:-1].tobytes())).status == 400  # one per texel
    assert (await client.put("/api/labels", data=labels.tobytes())).status == 200
    assert (await client.post("/api/save?name=globe")).status == 200
    assert (await client.put("/api/labels", data=np.zeros(32 * 32, "<u2").tobytes())).status == 200
    assert (await client.post("/api/load?name=globe")).status == 200
    assert app.painting.texture_size == 32
    np.testing.assert_array_equal(np.frombuffer(await (await client.get("/api/mesh/labels.bin")).read(), "<u2"), labels)


async def test_api_refuses_bad_uploads_with_a_message(aiohttp_client, palette, tmp_path):
    app, client = await _client(aiohttp_client, palette, tmp_path)
    header = np.array([90, 90, 180], "<i4").tobytes()
    response = await client.post("/api/material?name=short", data=header + b"\x00" * 100)
    assert response.status == 400 and "truncated" in (await response.json())["error"]
    response = await client.post("/api/material?name=../evil", data=b"")
    assert response.status == 400 and "letters, digits" in (await response.json())["error"]
    response = await client.post("/api/mesh?name=model.ply", data=b"this is not a mesh")
    assert response.status == 400 and "not a mesh" in (await response.json())["error"]
    response = await client.post("/api/mesh?name=notes.txt", data=b"x")
    assert response.status == 400 and ".ply" in (await response.json())["error"]
    response = await client.put("/api/labels", data=b"\x00\x00")
    assert response.status == 400 and "uint16" in (await response.json())["error"]
    count = len(app.painting.mesh.vertices)
    response = await client.put("/api/labels", data=np.full(count, 7, "<u2").tobytes())
    assert response.status == 400 and "palette" in (await response.json())["error"]


async def test_api_adds_a_merl_upload_to_the_palette(aiohttp_client, palette, tmp_path):
    from scatterlab.brdf.merl import write_merl

    app, client = await _client(aiohttp_client, palette, tmp_path)
    path = write_merl(PRESETS["rough-gold"].table("gold"), tmp_path / "gold.binary")
    response = await client.post("/api/material?name=gold", data=path.read_bytes())
    assert response.status == 200
    added = await response.json()
    assert added["index"] == 2 and added["material"]["reflection_factor"] == 1.0
    assert (await client.post("/api/material?name=gold", data=path.read_bytes())).status == 400  # same name


async def test_api_saves_and_loads_a_painting(aiohttp_client, palette, tmp_path):
    app, client = await _client(aiohttp_client, palette, tmp_path)
    count = len(app.painting.mesh.vertices)
    labels = (np.arange(count) % 2).astype("<u2")
    assert (await client.put("/api/labels", data=labels.tobytes())).status == 200
    saved = await (await client.post("/api/save?name=stripes")).json()
    assert saved["paintings"] == ["stripes"]
    assert (await client.post("/api/save?name=stripes")).status == 400  # never over a file unasked
    assert (await client.post("/api/save?name=stripes&overwrite=1")).status == 200
    assert (await client.put("/api/labels", data=np.zeros(count, "<u2").tobytes())).status == 200
    assert (await client.post("/api/load?name=stripes")).status == 200
    np.testing.assert_array_equal(np.frombuffer(await (await client.get("/api/mesh/labels.bin")).read(), "<u2"), labels)
    response = await client.post("/api/load?name=missing")
    assert response.status == 400 and "stripes" in (await response.json())["error"]


async def test_hostile_requests_are_refused(aiohttp_client, palette, tmp_path):
    """As the viewer's (web_helpers); and a saved painting is never written from a foreign page."""
    from web_helpers import assert_hostile_requests_are_refused

    app, client = await _client(aiohttp_client, palette, tmp_path, token="secret")
    await assert_hostile_requests_are_refused(client, "secret", ("POST", "/api/save?name=evil"), websocket=None)
    response = await client.post("/api/save?name=foreign", headers={"Origin": "http://evil.example"},
                                 cookies={"scatterlab_token": "secret"})
    assert response.status == 403 and not (tmp_path / "saved" / "foreign.json").exists()
    assert (await client.get("/static/paint.js?token=secret")).status == 200
    client.session.cookie_jar.clear()
    assert (await client.get("/static/paint.js")).status == 401  # the page's files need it too
    for path in ("/static/%2E%2E/server.py?token=secret", "/static/..%2Fserver.py?token=secret"):
        response = await client.get(path)  # never a file outside static/
        assert response.status == 404 and b"PaintApp" not in await response.read()


def test_the_paint_command_refuses_bad_input_before_serving(cli, tmp_path):
    code, _, err = cli("paint", "--materials", "no-such-table", "--port", "1")
    assert code == 2 and "preset" in err
    code, _, err = cli("paint", "--painting", str(tmp_path / "p.json"), "--mesh", str(tmp_path / "m.ply"))
    assert code == 2 and "not both" in err
    code, _, err = cli("paint", "--materials", "white-lambert", "--mesh", str(tmp_path / "missing.ply"))
    assert code == 2 and "does not exist" in err
    code, _, err = cli("paint", "--materials", "white-lambert", "--env", str(tmp_path / "notes.txt"))
    assert code == 2 and ".exr" in err
    code, _, err = cli("paint", "--materials", "white-lambert", "--mesh", "bunny", "--labels", "texture")
    assert code == 2 and "no texture coordinates" in err
    code, _, err = cli("paint", "--texture-size", "4")
    assert code == 2 and "--texture-size" in err


def test_the_files_an_option_names_are_checked_before_the_palette_is_built(cli, tmp_path, monkeypatch):
    """A bad painting or environment fails before any material's tables are built (seconds each)."""
    import scatterlab.paint.palette as palettes

    def built(*_):
        raise AssertionError("the palette was built before the bad file was refused")

    monkeypatch.setattr(palettes, "palette", built)
    (tmp_path / "bad.json").write_text("{}")
    code, _, err = cli("paint", "--painting", str(tmp_path / "bad.json"))
    assert code == 2 and "bad.json names no mesh file" in err
    code, _, err = cli("paint", "--env", str(tmp_path / "notes.txt"))
    assert code == 2 and ".exr" in err


async def test_oversized_bodies_are_refused_with_their_limit_in_the_message(aiohttp_client, palette, tmp_path):
    app, client = await _client(aiohttp_client, palette, tmp_path)
    response = await client.post("/api/truth", data=b"x" * (64 * 1024 + 1))
    assert response.status == 400 and (await response.json())["error"] == "a view is larger than 64 kB"


@pytest.mark.slow
async def test_a_burst_of_renders_is_bounded_and_the_page_still_answers(aiohttp_client, palette, tmp_path):
    """60 concurrent ground-truth requests: one render at a time, a few queued, the rest refused at once with
    503 and Retry-After — none fails, and the page's next request answers within a second. An absurd
    request (10⁹ passes) is refused at once even while the renderer is busy."""
    import asyncio
    import json as json_module
    import time

    from scatterlab.paint.server import MAX_TRUTH_PASSES

    app, client = await _client(aiohttp_client, palette, tmp_path)
    view = {"eye": [0.0, -3.0, 1.0], "target": [0.0, 0.0, 0.0], "width": 16, "height": 16}
    body = json_module.dumps({"view": view, "passes": 1})
    burst = [client.post("/api/truth", data=body) for _ in range(60)]
    absurd = client.post("/api/truth", data=json_module.dumps({"view": view, "passes": 10**9}))
    responses = await asyncio.gather(*burst, absurd)
    statuses = [r.status for r in responses[:-1]]
    assert set(statuses) <= {200, 503} and statuses.count(200) >= 1 and statuses.count(503) >= 40, statuses
    busy = next(r for r in responses if r.status == 503)
    assert busy.headers["Retry-After"] and "busy" in (await busy.json())["error"]
    assert responses[-1].status == 400 and str(MAX_TRUTH_PASSES) in (await responses[-1].json())["error"]
    start = time.perf_counter()
    assert (await client.get("/api/state")).status == 200 and time.perf_counter() - start < 1.0


async def test_a_mesh_with_too_many_triangles_is_refused(aiohttp_client, palette, tmp_path, monkeypatch):
    import trimesh

    import scatterlab.paint.server as server

    app, client = await _client(aiohttp_client, palette, tmp_path)
    sphere = trimesh.creation.icosphere(subdivisions=2)
    monkeypatch.setattr(server, "MAX_MESH_TRIANGLES", len(sphere.faces) - 1)
    response = await client.post("/api/mesh?name=ball.ply", data=sphere.export(file_type="ply"))
    assert response.status == 400 and "triangles; at most" in (await response.json())["error"]


async def test_two_tabs_saving_one_name_leave_one_whole_painting(aiohttp_client, palette, tmp_path):
    """Concurrent saves of one name: each write is atomic (a temporary file renamed), so the file is one of
    them, whole — never a mix, never torn."""
    import asyncio

    from scatterlab.paint import painting as paintings

    app, client = await _client(aiohttp_client, palette, tmp_path)
    responses = await asyncio.gather(*(client.post("/api/save?name=shared&overwrite=1") for _ in range(12)))
    assert all(r.status == 200 for r in responses)
    saved = paintings.load(tmp_path / "saved" / "shared.json")
    assert saved.labels.size == app.painting.labels.size
    assert sorted(p.name for p in (tmp_path / "saved").iterdir()) == ["shared.json", "shared.ply"]  # no leftovers
    for name in ("../escape", "a/b", "", "x" * 300):
        response = await client.post(f"/api/save?name={name}")
        assert response.status == 400, name
