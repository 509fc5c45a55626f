"""``scatterlab sss render``, the translucent scenes and their solids."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.solids import SOLIDS, candle_light_position
from scatterlab.render.scenes.description import from_dict, to_dict
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitCameraSpec, OrbitLightSpec
from scatterlab.render.scenes.translucent import PRESETS, TranslucentScene, load_scene, preset

SMALL = ("--width", "24", "--height", "18", "--spp", "8", "--quiet")


@pytest.mark.parametrize("name", sorted(SOLIDS))
def test_solids_are_closed_outward_and_unit_sized(name):
    trimesh = pytest.importorskip("trimesh")
    mesh = SOLIDS[name]()
    solid = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    assert solid.is_watertight and solid.volume > 0  # closed, faces wound outwards
    assert np.all(np.sum(mesh.face_normals() * mesh.normals[mesh.faces].mean(axis=1), axis=1) > 0)
    extent = mesh.vertices.max(axis=0) - mesh.vertices.min(axis=0)
    assert extent.max() == pytest.approx(1.0) and mesh.vertices[:, 2].min() == pytest.approx(0.0)


def _winding_number(mesh, point) -> float:
    """Σ signed solid angles / 4π (van Oosterom & Strackee 1983): 1 inside a closed mesh, 0 outside."""
    a, b, c = (mesh.vertices[mesh.faces[:, k]] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
    numerator = np.einsum("ij,ij->i", a, np.cross(b, c))
    denominator = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la
                   + np.einsum("ij,ij->i", c, a) * lb)
    return float(np.sum(2 * np.arctan2(numerator, denominator)) / (4 * np.pi))


def test_the_candle_flame_sits_inside_the_holder_cavity():
    mesh = SOLIDS["candle"]()
    assert _winding_number(mesh, candle_light_position()) == pytest.approx(0.0, abs=1e-6)  # in the cavity's air
    assert _winding_number(mesh, np.array([0.46, 0.0, 0.5])) == pytest.approx(1.0, abs=1e-6)  # the wall is solid
    assert _winding_number(mesh, np.array([0.0, 0.0, 0.05])) == pytest.approx(1.0, abs=1e-6)  # and so is the base


def test_scene_descriptions_round_trip_and_reject_bad_values():
    for name in PRESETS:
        description = preset(name)
        assert from_dict(TranslucentScene, json.loads(json.dumps(to_dict(description)))) == description
    with pytest.raises(ScatterLabError, match="unknown material"):
        TranslucentScene(material="cheese")
    with pytest.raises(ScatterLabError, match="size_m"):
        TranslucentScene(size_m=0.0)
    with pytest.raises(ScatterLabError, match="mesh_file"):
        TranslucentScene(shape="mesh")
    with pytest.raises(ScatterLabError, match="light_inside"):
        TranslucentScene(light_inside=True)
    with pytest.raises(ScatterLabError, match="unknown key"):
        from_dict(TranslucentScene, {"colour": "red"})


def _write_ply(path, mesh) -> None:
    lines = ["ply", "format ascii 1.0", f"element vertex {len(mesh.vertices)}", "property float x", "property float y",
             "property float z", f"element face {len(mesh.faces)}", "property list uchar int vertex_indices",
             "end_header"]
    lines += [" ".join(f"{v:.6f}" for v in vertex) for vertex in mesh.vertices * 7.0]  # any units: it is refitted
    lines += ["3 " + " ".join(str(i) for i in face) for face in mesh.faces]
    path.write_text("\n".join(lines) + "\n")


def _write_obj(path, mesh) -> None:
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in mesh.faces]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.slow
@pytest.mark.parametrize("writer,suffix", [(_write_ply, ".ply"), (_write_obj, ".obj")])
def test_a_user_mesh_is_fitted_to_the_requested_size(tmp_path, writer, suffix, cli):
    path = tmp_path / f"blob{suffix}"
    writer(path, SOLIDS["bunny"]())
    scene = load_scene(preset("marble", shape="mesh", mesh_file=str(path), size_m=0.1), width=8, height=6)
    shape = next(s for s in scene.shapes() if s.id() == "object")
    box = shape.bbox()
    assert float(np.max(np.array(box.max) - np.array(box.min))) == pytest.approx(0.1, rel=1e-4)
    assert float(box.min.z) == pytest.approx(1e-4, abs=1e-5)  # resting just above the floor
    code, out, err = cli("sss", "render", "--mesh", str(path), *SMALL, "--out", str(tmp_path / "mesh.png"), "--json")
    assert code == 0, err
    assert json.loads(out)["spp"] == 8


def test_open_or_inside_out_meshes_are_warned_about(tmp_path):
    from scatterlab.geometry import TriangleMesh

    sphere = SOLIDS["sphere"]()
    cases = {"open.ply": TriangleMesh(sphere.vertices, sphere.faces[1:], sphere.normals),
             "inside_out.ply": sphere.flipped()}
    for name, mesh in cases.items():
        _write_ply(tmp_path / name, mesh)
        with pytest.warns(UserWarning, match="not closed" if name == "open.ply" else "wound inwards"):
            load_scene(preset("marble", shape="mesh", mesh_file=str(tmp_path / name)), width=8, height=6)


def test_a_malformed_mesh_is_a_clear_error(tmp_path, cli):
    bad = tmp_path / "broken.ply"
    bad.write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    code, _, err = cli("sss", "render", "--mesh", str(bad), *SMALL, "--out", str(tmp_path / "x.png"))
    assert code == 2 and "cannot read mesh" in err
    code, _, err = cli("sss", "render", "--mesh", str(tmp_path / "missing.obj"), *SMALL, "--out", str(tmp_path / "x.png"))
    assert code == 2 and "does not exist" in err


@pytest.mark.slow
@pytest.mark.parametrize("method,estimator", [("reference", "probe"), ("reference", "camera"),
                                              ("reference", "thesis"), ("volume", "probe"), ("maps", "probe")])
def test_cli_renders_each_method_and_estimator(tmp_path, cli, method, estimator):
    out = tmp_path / "render.png"
    code, stdout, err = cli("sss", "render", "--scene", "torus", "--method", method, "--estimator", estimator,
                            "--scale", "0.1", *SMALL, "--out", str(out), "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["method"] == method and summary["size_m"] == 0.1
    assert out.exists() and out.with_suffix(".exr").exists()
    from scatterlab.exr import read_exr

    image = read_exr(out.with_suffix(".exr"))
    assert image.shape == (18, 24, 3) and np.all(np.isfinite(image)) and image.mean() > 0.01


@pytest.mark.slow
def test_cli_scene_file_round_trip_and_overwrite_protection(tmp_path, cli):
    scene_file, out = tmp_path / "scene.json", tmp_path / "a.png"
    code, _, err = cli("sss", "render", "--scene", "ketchup", "--model", "better", "--save-scene", str(scene_file),
                       *SMALL, "--out", str(out))
    assert code == 0, err
    assert json.loads(scene_file.read_text())["model"] == "better"
    code, _, err = cli("sss", "render", "--scene", str(scene_file), *SMALL, "--out", str(out))
    assert code == 2 and "already exists" in err
    code, _, err = cli("sss", "render", "--scene", str(scene_file), *SMALL, "--out", str(out), "--overwrite")
    assert code == 0, err


@pytest.mark.parametrize("args,message", [
    (("--scene", "nowhere"), "unknown scene"),
    (("--material", "cheese"), "unknown material"),
    (("--scale", "-1"), "outside the allowed range"),
    (("--estimator", "magic"), "invalid choice"),
    (("--scene", "missing.json"), "cannot read scene file"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, cli, args, message):
    code, _, err = cli("sss", "render", *args, *SMALL, "--out", str(tmp_path / "x.png"))
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_the_candle_lights_the_floor_through_its_wall():
    """With no sky, the floor around the candle holder is lit only by light that crossed the wall."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    description = preset("candle", environment=EnvironmentSpec(), camera=OrbitCameraSpec(45.0, 0.0, 6.0))
    image = np.asarray(mi.render(load_scene(description, width=32, height=24), spp=64, seed=1))
    floor = image[-3:]  # the bottom rows show only the floor in front of the holder
    assert floor.mean() > 1e-3
    assert image.max() > 10 * floor.mean()  # the holder glows far brighter than the floor it lights


@pytest.mark.slow
@pytest.mark.parametrize("light", ["point", "area", "none"])
def test_every_light_type_lights_the_object(light):
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    description = preset("marble", light=OrbitLightSpec(light), environment=EnvironmentSpec(radiance=0.5 if light == "none" else 0.0))
    image = np.asarray(mi.render(load_scene(description, width=24, height=18), spp=16, seed=3))
    assert np.all(np.isfinite(image)) and image[6:12, 9:15].mean() > 0.05


@pytest.mark.slow
def test_a_constant_environment_map_renders_like_a_constant_sky(tmp_path):
    """An EXR sky of uniform radiance 0.5 and Mitsuba's constant emitter are the same light."""
    from scatterlab.render.backend import mitsuba
    from scatterlab.exr import write_exr

    mi = mitsuba()
    sky = tmp_path / "sky.exr"
    write_exr(sky, np.full((16, 32, 3), 0.5, dtype=np.float32))
    images = {}
    for name, environment in (("map", EnvironmentSpec(str(sky))), ("constant", EnvironmentSpec(radiance=0.5))):
        description = preset("marble", light=OrbitLightSpec("none"), environment=environment)
        scene = load_scene(description, width=16, height=12)
        passes = np.array([np.asarray(mi.render(scene, spp=32, seed=k)).mean(axis=(0, 1)) for k in range(12)])
        images[name] = (passes.mean(axis=0), passes.std(axis=0, ddof=1) / np.sqrt(len(passes)))
    (a, sa), (b, sb) = images["map"], images["constant"]
    assert np.all(np.abs(a - b) < 4 * np.hypot(sa, sb) + 1e-3), (a, b)


def test_cli_help_names_every_built_in_scene(cli):
    code, out, _ = cli("sss", "render", "--help")
    assert code == 0 and all(name in out for name in PRESETS)


@pytest.mark.slow
def test_cli_maps_render_reports_the_step_breakdown(tmp_path, cli):
    out = tmp_path / "candle.png"
    code, stdout, err = cli("sss", "render", "--scene", "candle", "--method", "maps", "--maps", "6", "--samples", "2",
                            "--vpls", "16", *SMALL, "--out", str(out), "--json")
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["spp"] == 8 and set(summary["ms_per_frame"]) == {"geometry", "light_gbuffers", "maps", "vpls",
                                                                    "composition", "total"}


@pytest.mark.slow
def test_cli_compare_writes_images_and_a_json_list(tmp_path, cli):
    out = tmp_path / "cmp"
    args = ("sss", "compare", "--scene", "marble", "--time", "1", "--width", "24", "--height", "18",
            "--reference-spp", "32", "--maps", "6", "--quiet", "--out", str(out), "--json")
    code, stdout, err = cli(*args)
    assert code == 0, err
    rows = json.loads(stdout)
    assert [row["method"] for row in rows] == ["maps", "reference"]
    for row in rows:
        assert {"method", "rmse", "frames", "ms_per_frame"} <= set(row)
        assert row["frames"] >= 1 and row["rmse"] > 0 and row["ms_per_frame"] > 0
    assert json.loads((out / "summary.json").read_text()) == rows
    for name in ("maps.png", "reference.exr", "converged.exr", "error_maps.png", "error_reference.png"):
        assert (out / name).exists()
    code, _, err = cli(*args)  # the outputs exist now
    assert code == 2 and "exists" in err
    code, _, err = cli(*args[:-4], "--converged", str(out / "converged.exr"), "--width", "30", "--out",
                       str(tmp_path / "other"))
    assert code == 2 and "not the requested" in err


@pytest.mark.slow
def test_cli_animate_writes_frames_of_a_deforming_blob(tmp_path, cli):
    out = tmp_path / "blob"
    code, stdout, err = cli("sss", "animate", "--duration", "0.25", "--fps", "8", "--width", "24", "--height", "18",
                            "--maps", "4", "--vpls", "8", "--quiet", "--out", str(out), "--json")
    assert code == 0, err
    assert json.loads(stdout)["frames"] == 2
    frames = sorted(out.glob("frame_*.png"))
    assert len(frames) == 2
    import imageio.v3 as iio

    assert not np.array_equal(iio.imread(frames[0]), iio.imread(frames[1]))  # the blob moved


@pytest.mark.parametrize("args,message", [
    (("--method", "maps", "--light", "area"), "area"),
    (("--method", "maps", "--maps", "0"), "outside the allowed range"),
])
def test_cli_maps_bad_input_exits_2(tmp_path, cli, args, message):
    code, _, err = cli("sss", "render", *args, *SMALL, "--out", str(tmp_path / "x.png"))
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
