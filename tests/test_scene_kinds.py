"""The scene contract: every kind in one registry, JSON in and out with its kind, older files still
read, scenes built from their structure and updated in place exactly as if built directly, and the
tabletop kind (paper II's digitised scene) — added as one module — conserving energy in a furnace."""

import json
from dataclasses import replace

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.render.scenes.brdf_sphere import BRDFSphereScene
from scatterlab.render.scenes.description import replaced, to_dict
from scatterlab.render.scenes.registry import SCENE_KINDS, SceneCache, kind_of, presets, read_scene, save_scene
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitCameraSpec, OrbitLightSpec, StudioSpec
from scatterlab.render.scenes.tabletop import TabletopObject, TabletopScene
from scatterlab.render.scenes.translucent import TranslucentScene, preset


def test_every_kind_is_registered_once_with_its_presets():
    assert set(SCENE_KINDS) == {"liquid", "translucent", "brdf_sphere", "tabletop"}
    names = [name for kind in SCENE_KINDS.values() for name in kind.presets]
    assert len(names) == len(set(names)) == len(presets())  # a built-in name means one scene
    for name, (kind, make) in presets().items():
        assert kind_of(make()) is kind


@pytest.mark.parametrize("name", ["juice", "candle", "tabletop-trio"])
def test_a_saved_scene_names_its_kind_and_reads_back_equal(tmp_path, name):
    description = read_scene(name)
    path = save_scene(description, tmp_path / f"{name}.json")
    data = json.loads(path.read_text())
    assert data["kind"] == kind_of(description).name
    assert read_scene(path) == description
    with pytest.raises(ScatterLabError, match="this command takes"):
        read_scene(path, kinds=tuple(k for k in SCENE_KINDS if k != data["kind"]))


def test_the_shared_parts_have_one_layout_in_every_kind():
    camera_keys = set(to_dict(OrbitCameraSpec()))
    for description in (preset("marble"), BRDFSphereScene(), TabletopScene()):
        data = to_dict(description)
        assert set(data["camera"]) == camera_keys
        assert set(data["environment"]) == set(to_dict(EnvironmentSpec()))
    assert set(to_dict(read_scene("juice"))["studio"]) == set(to_dict(TabletopScene())["studio"])


def test_files_written_before_the_shared_parts_read_as_before(tmp_path):
    sky = tmp_path / "sky.exr"
    sky.write_bytes(b"")  # only its existence is checked when reading
    old = {"shape": "bunny", "material": "skin1", "light": "environment", "light_elevation_deg": 30.0,
           "environment_radiance": 2.0, "environment_file": str(sky), "camera_distance": 4.0, "fov_deg": 40.0}
    (tmp_path / "old.json").write_text(json.dumps(old))
    assert read_scene(tmp_path / "old.json") == TranslucentScene(
        shape="bunny", material="skin1", light=OrbitLightSpec("none", elevation_deg=30.0),
        environment=EnvironmentSpec(str(sky), scale=2.0), camera=OrbitCameraSpec(20.0, 0.0, 4.0, 40.0))
    sphere = {"material_file": "", "camera": "orthographic", "point_light_intensity": 8.0, "light_distance": 4.0,
              "environment_radiance": 0.5, "camera_elevation_deg": 30.0}
    (tmp_path / "sphere.json").write_text(json.dumps(sphere))
    read = read_scene(tmp_path / "sphere.json")
    assert read.projection == "orthographic" and read.camera.elevation_deg == 30.0
    assert read.light.intensity() == pytest.approx(8.0) and read.environment.radiance == 0.5
    (tmp_path / "both.json").write_text(json.dumps({"camera_distance": 4.0, "camera": {"distance": 3.0},
                                                    "material": "marble"}))
    with pytest.raises(ScatterLabError, match="not both"):
        read_scene(tmp_path / "both.json", kinds=("translucent",))


def test_bad_files_and_fields_are_named(tmp_path):
    (tmp_path / "k.json").write_text(json.dumps({"kind": "teapot"}))
    with pytest.raises(ScatterLabError, match="unknown scene kind 'teapot'; choose from liquid"):
        read_scene(tmp_path / "k.json")
    with pytest.raises(ScatterLabError, match="unknown scene 'teapot'"):
        read_scene("teapot")
    with pytest.raises(ScatterLabError, match=r"no field 'camera.zoom'"):
        replaced(preset("marble"), "camera.zoom", 2.0)
    with pytest.raises(ScatterLabError, match=r"camera.distance must be in"):
        replaced(preset("marble"), "camera.distance", -1.0)
    assert replaced(preset("marble"), "camera.azimuth_deg", 90.0).camera.azimuth_deg == 90.0


@pytest.mark.parametrize("changes, message", [
    ({"objects": ()}, "1 to 8 objects"),
    ({"objects": (TabletopObject(),) * 9}, "1 to 8 objects"),
    ({"environment": EnvironmentSpec()}, "lit by its environment"),
])
def test_a_tabletop_refuses_what_it_cannot_render(changes, message):
    with pytest.raises(ScatterLabError, match=message):
        replace(TabletopScene(), **changes)


@pytest.mark.parametrize("fields, message", [
    ({"material": "cheese"}, "unknown material"), ({"material": "merl"}, "material_file"),
    ({"position_m": (1.5, 0.0)}, "on the 2 m table"), ({"shape": "blob"}, "object.shape"),
    ({"shape": "mesh"}, "mesh_file"), ({"size_m": 0.0}, "object.size_m"),
])
def test_a_tabletop_object_refuses_bad_fields(fields, message):
    with pytest.raises(ScatterLabError, match=message):
        TabletopObject(**fields)


def _render(scene, spp: int, seed: int = 0) -> np.ndarray:
    from scatterlab.render.backend import render

    return np.asarray(render(scene, spp=spp, seed=seed), dtype=np.float64)


@pytest.mark.slow
@pytest.mark.parametrize("description", [
    preset("ketchup", floor=False),
    BRDFSphereScene(material_file="", environment=EnvironmentSpec(radiance=1.0)),
    TabletopScene(objects=(TabletopObject(material="diffuse"),)),
], ids=["translucent", "brdf_sphere", "tabletop"])
def test_a_scene_moved_in_place_renders_as_one_built_there(description):
    """The contract: build(structure(d)) then update(d) is the scene build(d), to rounding — so an image
    depends on its description alone, whichever scenes the cache held before."""
    kind = kind_of(description)
    moved = replace(description, camera=replace(description.camera, azimuth_deg=35.0, elevation_deg=30.0))
    options = {"bsdf": {"type": "diffuse"}} if isinstance(description, BRDFSphereScene) else {}
    direct = _render(kind.build(moved, 24, 18, **options), spp=16, seed=2)
    cache = SceneCache()
    cache.scene(description, width=24, height=18, **options)
    updated = _render(cache.scene(moved, width=24, height=18, **options), spp=16, seed=2)
    assert cache.loaded == 1  # the camera moved in place: one scene, its kernels reused
    assert np.allclose(updated, direct, rtol=1e-4, atol=1e-6)
    assert np.abs(direct - _render(kind.build(description, 24, 18, **options), spp=16, seed=2)).max() > 1e-3


@pytest.mark.slow
def test_a_lossless_tabletop_in_a_white_furnace_is_white():
    """Glass, a non-absorbing scattering medium and a white Lambertian on a white table under a uniform
    sky of radiance 1: every path ends in the sky with weight 1 in expectation (energy conservation
    through refraction, volume scattering, diffuse reflection and next-event estimation), so every
    pixel's expectation is 1. Tolerance: z < 4 per channel of the image mean, from the spread of
    independent passes."""
    description = TabletopScene(
        objects=(TabletopObject("sphere", position_m=(-0.03, 0.0), size_m=0.03, material="glass"),
                 TabletopObject("sphere", position_m=(0.0, 0.02), size_m=0.03, material="marble",
                                material_scale=0.01, absorption_scale=0.0),
                 TabletopObject("torus", position_m=(0.03, 0.0), size_m=0.03, material="diffuse", albedo=1.0)),
        environment=EnvironmentSpec(radiance=1.0), studio=StudioSpec(table_albedo=1.0, backdrop_pattern="none"),
        camera=OrbitCameraSpec(35.0, 0.0, 0.2, 40.0), max_depth=-1)
    scene = kind_of(description).build(description, 20, 15)
    passes = np.array([_render(scene, spp=16, seed=k).mean(axis=(0, 1)) for k in range(8)])
    mean, error = passes.mean(axis=0), passes.std(axis=0, ddof=1) / np.sqrt(len(passes))
    assert np.all(np.abs(mean - 1.0) < 4 * error + 1e-4), (mean, error)


@pytest.mark.slow
def test_a_tabletop_renders_a_measured_brdf_and_a_measured_medium(tmp_path):
    """The MERL object and the skin medium load and light up; the absorbing medium is darker than the sky."""
    from scatterlab.brdf.merl import write_merl
    from scatterlab.brdf.synthetic import PRESETS

    path = write_merl(PRESETS["red-plastic"].table("red-plastic"), tmp_path / "red.binary")
    description = TabletopScene(objects=(
        TabletopObject("sphere", position_m=(-0.03, 0.0), material="merl", material_file=str(path)),
        TabletopObject("sphere", position_m=(0.03, 0.0), material="skin1")),
        camera=OrbitCameraSpec(10.0, 0.0, 0.3, 40.0))
    image = _render(kind_of(description).build(description, 24, 12), spp=16)
    assert np.all(np.isfinite(image)) and image.min() >= 0
    redness = image[..., 0] / np.maximum(image[..., 2], 1e-6)  # the white table and sky: 1
    assert (redness[:, :12] > 3).sum() >= 4  # the red plastic (k_d = 0.7, 0.08, 0.05), on the left
    assert image[:, 12:].mean() < image[:, :12].mean() + 0.5 and image[:, 12:].max() < 10


@pytest.mark.slow
def test_sweep_scene_takes_any_kind(cli, tmp_path):
    code, out, _ = cli("sweep", "scene", "--help")
    assert code == 0 and all(name in out for name in SCENE_KINDS)
    code, out, err = cli("sweep", "scene", "--scene", "tabletop", "--vary", "camera.azimuth_deg=0,90", "--spp", "2",
                         "--width", "8", "--height", "6", "--executor", "serial", "--out", str(tmp_path / "s"),
                         "--quiet", "--json")
    assert code == 0, err
    renders = sorted(p.name.split("-")[0] for p in (tmp_path / "s" / "renders").glob("*.exr"))
    assert renders == ["camera.azimuth_deg=0", "camera.azimuth_deg=90"]
    code, _, err = cli("sweep", "scene", "--scene", "tabletop", "--vary", "camera.zoom=1", "--executor", "serial",
                       "--out", str(tmp_path / "t"))
    assert code != 0 and "no field 'camera.zoom'" in err


@pytest.mark.slow
def test_render_scene_renders_any_kind_from_the_cli(cli, tmp_path):
    path = save_scene(TabletopScene(objects=(TabletopObject(material="glass"),)), tmp_path / "table.json")
    code, out, err = cli("render", "scene", str(path), "--spp", "4", "--width", "16", "--height", "12",
                         "--out", str(tmp_path / "table.png"), "--quiet", "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["kind"] == "tabletop" and summary["spp"] == 4 and (tmp_path / "table.exr").is_file()
    code, _, err = cli("render", "scene", "teapot", "--out", str(tmp_path / "x.png"))
    assert code == 2 and "unknown scene 'teapot'" in err and "tabletop-trio" in err
