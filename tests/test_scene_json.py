"""Scene descriptions round-trip through JSON and reject malformed files clearly."""

import json

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.render.scenes.description import from_dict, to_dict
from scatterlab.render.scenes.registry import read_scene, save_scene
from scatterlab.render.scenes.liquid_glass import CameraSpec, EnvironmentSpec, LiquidGlassScene, LightSpec


def test_round_trip(tmp_path):
    scene = LiquidGlassScene(light=LightSpec(elevation_deg=30.0), camera=CameraSpec(distance_m=0.5)).with_liquid(
        concentration_g_per_l=1.5, storage_days=9.5, peeled=True)
    path = save_scene(scene, tmp_path / "scene.json")
    assert read_scene(path, kinds=("liquid",)) == scene


def test_partial_files_keep_defaults(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"juice": {"concentration_g_per_l": 2}}))
    scene = read_scene(path, kinds=("liquid",))
    assert scene.liquid.parameters["concentration_g_per_l"] == 2.0 and scene.glass == LiquidGlassScene().glass


@pytest.mark.parametrize(
    "text, message",
    [("{not json", "not valid JSON: .* line 1"), ('{"lamp": {}}', "unknown key.*lamp.*allowed: glass"),
     ('{"glass": {"height_m": "tall"}}', "glass.height_m must be a number"),
     ('{"glass": {"segments": 1.5}}', "glass.segments must be an integer"),
     ('{"studio": {"backdrop_pattern": "stripes"}}', "one of 'plain', 'checkerboard'"),
     ('{"light": {"elevation_deg": 120}}', r"light.elevation_deg must be in \[1, 90\]"),
     ('[1, 2]', "must be a JSON object")],
)
def test_malformed_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ScatterLabError, match=message):
        read_scene(path, kinds=("liquid",))


def test_missing_file_and_no_clobbering(tmp_path):
    with pytest.raises(ScatterLabError, match="cannot read"):
        read_scene(tmp_path / "absent.json", kinds=("liquid",))
    path = save_scene(LiquidGlassScene(), tmp_path / "s.json")
    with pytest.raises(ScatterLabError, match="already exists"):
        save_scene(LiquidGlassScene(), path)


def test_dict_layout_is_nested_plain_data():
    data = to_dict(LiquidGlassScene())
    assert set(data) == {"glass", "liquid", "light", "camera", "studio", "environment"}
    assert data["environment"] == {"file": "", "scale": 1.0, "rotation_deg": 0.0, "radiance": 0.0}
    assert data["liquid"] == {"model": "juice", "concentration_g_per_l": 0.8, "storage_days": 4.0, "peeled": False,
                              "soluble_solids_g_per_dl": 11.25, "fill_height_m": 0.07}
    assert from_dict(LiquidGlassScene, json.loads(json.dumps(data))) == LiquidGlassScene()


def test_a_scene_holds_any_liquid_and_round_trips(tmp_path):
    path = tmp_path / "milk.json"
    path.write_text(json.dumps({"liquid": {"model": "milk", "fat_percent": 1.5, "fill_height_m": 0.06}}))
    scene = read_scene(path, kinds=("liquid",))
    assert scene.liquid.model == "milk"
    assert scene.liquid.parameters == {"fat_percent": 1.5, "protein_percent": 3.4, "homogenisation_mpa": 20.0}
    assert scene.liquid.fill_height_m == 0.06
    assert read_scene(save_scene(scene, tmp_path / "again.json"), kinds=("liquid",)) == scene


def test_pre_liquid_juice_files_still_load_over_the_default_juice(tmp_path):
    path = tmp_path / "old.json"
    path.write_text(json.dumps({"juice": {"storage_days": 9.5, "fill_height_m": 0.05}}))
    scene = read_scene(path, kinds=("liquid",))
    assert scene.liquid.model == "juice" and scene.liquid.fill_height_m == 0.05
    assert scene.liquid.parameters["storage_days"] == 9.5
    assert scene.liquid.parameters["concentration_g_per_l"] == 0.8  # the old default juice, not the model's 1 g/l


@pytest.mark.parametrize(
    "liquid, message",
    [({"model": "lemonade"}, "unknown liquid 'lemonade'; choose one of juice, milk"),
     ({"model": "milk", "fat_percent": 40}, r"fat_percent = 40 is outside the allowed range \[0, 15\] wt-%"),
     ({"model": "milk", "sugar": 1}, "unknown parameter 'sugar'; allowed: fat_percent, protein_percent"),
     ({"model": "milk", "fat_percent": "lots"}, "fat_percent must be a number")],
)
def test_bad_liquids_are_named(tmp_path, liquid, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"liquid": liquid}))
    with pytest.raises(ScatterLabError, match=message):
        read_scene(path, kinds=("liquid",))


def test_an_environment_lights_the_glass_and_must_exist(tmp_path):
    from scatterlab.exr import write_exr
    from scatterlab.render.scenes.liquid_glass import load_scene, scene_optics

    with pytest.raises(ScatterLabError, match="environment.file .* does not exist"):
        EnvironmentSpec("missing.exr")
    sky = write_exr(tmp_path / "sky.exr", np.ones((8, 16, 3), np.float32))
    lit = LiquidGlassScene(light=LightSpec(radiance=0.0), environment=EnvironmentSpec(str(sky), scale=2.0))
    dark = LiquidGlassScene(light=LightSpec(radiance=0.0))
    scene = load_scene(lit, width=16, height=12, optics=scene_optics(lit))
    assert len(scene.emitters()) == 1
    with pytest.raises(ScatterLabError, match="no light"):
        load_scene(dark, width=16, height=12, optics=scene_optics(dark))



def test_a_calibrated_camera_images_points_where_its_projection_says(tmp_path, cli):
    """K [R | t] → CameraSpec → Mitsuba: a small lamp lands on its projected pixel (off-centre principal point)."""
    from scatterlab.capture.probe import level_camera
    from scatterlab.render.plugins import register
    from scatterlab.render.scenes.liquid_glass.mitsuba_scene import _sensor_dict

    mi = register()
    width, height, focal = 160, 120, 300.0
    K = np.array([[focal, 0, 90.0], [0, focal, 50.0], [0, 0, 1]])
    camera_to_world = level_camera(np.array([0.2, 1.0, -0.3]))
    eye = np.array([-0.05, -0.4, 0.15])
    R, t = camera_to_world.T, -camera_to_world.T @ eye
    camera = CameraSpec.from_calibration(K, R, t, width, height)
    point = eye + 0.4 * camera_to_world @ np.array([0.1, -0.05, 1.0])
    projected = K @ (R @ point + t)
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "direct"},
                          "sensor": _sensor_dict(camera, width, height, "box"),
                          "lamp": {"type": "sphere", "center": point.tolist(), "radius": 0.004,
                                   "emitter": {"type": "area", "radiance": 1.0}}})
    image = np.asarray(mi.render(scene, spp=64))[..., 0]
    yy, xx = np.mgrid[0:height, 0:width]
    centroid = np.array([(image * xx).sum(), (image * yy).sum()]) / image.sum()
    assert np.allclose(centroid, projected[:2] / projected[2], atol=0.05)
    (tmp_path / "views.json").write_text(json.dumps({"cameras": [{"K": K.tolist(), "R": R.tolist(), "t": t.tolist()}]}))
    code, out, err = cli("capture", "camera", "--views", str(tmp_path / "views.json"), "--image-size", "160,120",
                         "--out", str(tmp_path / "posed.json"), "--json")
    assert code == 0, err
    posed = read_scene(tmp_path / "posed.json", kinds=("liquid",)).camera
    assert posed.pose == "look_at" and np.allclose(posed.position_m, camera.position_m)
    assert np.allclose(posed.principal_offset, camera.principal_offset) and posed.focal_length_mm == camera.focal_length_mm
    with pytest.raises(ScatterLabError, match="square pixels"):
        CameraSpec.from_calibration(np.diag([300.0, 310.0, 1.0]), R, t, width, height)


def test_a_scene_pickles_for_another_process():
    """The viewer's and the workers' processes receive descriptions through pickles; a liquid's model
    (whose optics may be a closure) is looked up again on arrival, not pickled."""
    import pickle

    scene = LiquidGlassScene().with_liquid_model("milk").with_liquid(fat_percent=1.5)
    again = pickle.loads(pickle.dumps(scene))
    assert again == scene and again.liquid.liquid() is scene.liquid.liquid()
