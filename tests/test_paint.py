"""Paper V's paint page, library side: SH ambient, the reflection factor, the atlas, the painting model,
and the server's API (no browser: tests/test_paint_browser.py drives the page)."""

import json

import numpy as np
import pytest

from scatterlab.brdf.synthetic import PRESETS, AnalyticBRDF
from scatterlab.errors import ScatterLabError
from scatterlab.paint import ambient
from scatterlab.paint.materials import ATLAS_SHAPE, TILE_COLUMNS, PaintMaterial, atlas, reflection_factor
from scatterlab.paint.painting import Painting, brush_vertices, checksum, default_mesh, load, parse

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
    inside = brush_vertices(mesh.vertices, centre, radius)
    distances = np.linalg.norm(mesh.vertices.astype(float) - centre, axis=1)
    np.testing.assert_array_equal(inside, np.flatnonzero(distances <= radius))
    with pytest.raises(ScatterLabError, match="radius"):
        brush_vertices(mesh.vertices, centre, 0.0)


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


async def test_api_beyond_loopback_needs_the_token(aiohttp_client, palette, tmp_path):
    app, client = await _client(aiohttp_client, palette, tmp_path, token="secret")
    assert (await client.get("/api/state")).status == 401
    assert (await client.get("/api/state?token=secret")).status == 200
    assert (await client.get("/")).status == 200
    assert (await client.get("/static/paint.js")).status == 200  # the page's files are public
    for path in ("/static/%2E%2E/server.py", "/static/..%2Fserver.py"):  # never a file outside static/
        response = await client.get(path)
        assert response.status in (401, 404) and b"PaintApp" not in await response.read()


def test_the_paint_command_refuses_bad_input_before_serving(cli, tmp_path):
    code, _, err = cli("paint", "--materials", "no-such-table", "--port", "1")
    assert code == 2 and "preset" in err
    code, _, err = cli("paint", "--painting", str(tmp_path / "p.json"), "--mesh", str(tmp_path / "m.ply"))
    assert code == 2 and "not both" in err
    code, _, err = cli("paint", "--materials", "white-lambert", "--mesh", str(tmp_path / "missing.ply"))
    assert code == 2 and "does not exist" in err
    code, _, err = cli("paint", "--materials", "white-lambert", "--env", str(tmp_path / "notes.txt"))
    assert code == 2 and ".exr" in err


async def test_oversized_bodies_are_refused_with_their_limit_in_the_message(aiohttp_client, palette, tmp_path):
    app, client = await _client(aiohttp_client, palette, tmp_path)
    response = await client.post("/api/truth", data=b"x" * (64 * 1024 + 1))
    assert response.status == 400 and (await response.json())["error"] == "a view is larger than 64 kB"
