"""Translucent objects from the materials database on a diffuse floor (the thesis' paper III scenes).

A :class:`TranslucentScene` describes one object — a built-in solid (sphere, torus, bunny-like
blob, candle holder, slab) or a PLY/OBJ mesh the user gives — made of a measured material
(:mod:`scatterlab.materials.measured`), its size in metres (the thesis' Fig. 9 renders one
material at 0.01, 0.1 and 1 m), one light and a camera. Positions are in units of the object's
size, so a scene keeps its composition at any scale while the material's translucency changes.

Two ways to render it (:func:`load_scene`):

* ``reference`` — the object's boundary carries a diffusion BSSRDF (``bssrdf`` BSDF) and the
  ``sss_reference`` integrator estimates the subsurface light (:mod:`scatterlab.render.sss`);
* ``maps`` — the same boundary, with the ``sss_maps`` composition of the scattered-radiosity
  maps technique (:mod:`scatterlab.render.sss.maps`; render it with its ``MapsRenderer``);
* ``volume`` — the object is a homogeneous medium inside a smooth dielectric, rendered by the
  volumetric path tracer ``volpath_mnee``: the physical ground truth every diffusion model
  approximates. Its next-event estimation through the boundary needs area emitters, so a
  directional light becomes a distant disk of angular radius :data:`SUN_ANGULAR_RADIUS_DEG`
  and a point light a small emitting sphere, each with the same irradiance or intensity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from scatterlab._validate import check_fields
from scatterlab.bssrdf.models import check_model
from scatterlab.bssrdf.medium import Medium
from scatterlab.errors import ScatterLabError
from scatterlab.geometry import TriangleMesh
from scatterlab.geometry.solids import CANDLE_WALL, candle_light_position
from scatterlab.materials.measured import material
from scatterlab.render.scenes.building import volume_object
from scatterlab.render.scenes.objects import FLOOR_GAP, SHAPES, object_height, solid, solid_mesh, user_mesh
from scatterlab.render.scenes.contract import SceneKind, move_orbit_camera, orbit_structure
from scatterlab.render.scenes.specs import (LIGHT_KINDS, EnvironmentSpec, OrbitCameraSpec, OrbitLightSpec,
                                           read_flat_parts)

#: The main light's kinds (``none``: the environment alone).
LIGHTS = LIGHT_KINDS
METHODS = ("reference", "maps", "volume")
#: The methods a progressive renderer runs on the loaded scene (``maps`` has its own frame loop).
PROGRESSIVE_METHODS = ("reference", "volume")
#: Fields that only move the camera: changing them keeps the scattered-radiosity maps.
CAMERA_FIELDS = ("camera",)
#: Fields that only move or deform the object (its animation time).
MOTION_FIELDS = ("time_s",)
#: The directional light's stand-in for ``volume`` renders (the sun is 0.27°).
SUN_ANGULAR_RADIUS_DEG = 1.0
#: A point light's stand-in for ``volume`` renders: a sphere of this radius (in object sizes).
POINT_LIGHT_RADIUS = 0.01
#: Outside lights sit this far (in object sizes) from the object's centre.
LIGHT_DISTANCE = 4.0
#: The closest a camera may come to the object's centre, in object sizes.
CAMERA_MIN_DISTANCE = 0.6



@dataclass(frozen=True)
class TranslucentScene:
    """One translucent object, a floor, one light, an environment and a camera; lengths in object sizes
    unless named ``_m``."""

    shape: str = "sphere"
    mesh_file: str = ""
    size_m: float = 0.05
    material: str = "marble"
    material_scale: float = 1.0
    albedo_scale: float = 1.0
    model: str = "directional"
    light: OrbitLightSpec = OrbitLightSpec(distance=LIGHT_DISTANCE)
    light_inside: bool = False
    environment: EnvironmentSpec = EnvironmentSpec()
    floor: bool = True
    floor_albedo: float = 0.5
    camera: OrbitCameraSpec = OrbitCameraSpec(20.0, 0.0, 3.2, 30.0)
    time_s: float = 0.0
    spin_deg_per_s: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "scene", {
            "size_m": (1e-4, 100.0, "m"), "material_scale": (1e-6, 1e6), "albedo_scale": (0.0, 1.0),
            "floor_albedo": (0.0, 1.0), "time_s": (0.0, 1e6, "s"), "spin_deg_per_s": (-3600.0, 3600.0),
        })
        if self.shape not in SHAPES:
            raise ScatterLabError(f"unknown shape {self.shape!r}; choose one of {', '.join(SHAPES)}")
        if (self.shape == "mesh") != bool(self.mesh_file):
            raise ScatterLabError("give mesh_file (a .ply or .obj) exactly when shape is 'mesh'")
        if self.mesh_file and Path(self.mesh_file).suffix.lower() not in (".ply", ".obj"):
            raise ScatterLabError(f"mesh_file must be a .ply or .obj file, got {self.mesh_file!r}")
        check_model(self.model)
        if self.camera.distance < CAMERA_MIN_DISTANCE:
            raise ScatterLabError(f"camera.distance must be ≥ {CAMERA_MIN_DISTANCE} object sizes, "
                                  f"got {self.camera.distance!r}")
        if self.light_inside and (self.light.kind != "point" or self.shape != "candle"):
            raise ScatterLabError("light_inside puts a point light into the candle holder: it needs "
                                  "shape 'candle' and light.kind 'point'")
        if self.light.kind == "none" and not self.environment.shines:
            raise ScatterLabError("a scene lit by its environment alone needs environment.radiance > 0 or an "
                                  "environment.file")
        material(self.material)  # unknown names fail here, with the list of known ones

    def medium(self) -> Medium:
        """The object's three-channel medium: coefficients × ``material_scale``, and the scattering
        coefficient × ``albedo_scale`` at equal extinction (0: a black, purely absorbing object)."""
        medium = material(self.material).medium(self.material_scale)
        if self.albedo_scale == 1.0:
            return medium
        extinction = np.asarray(medium.sigma_s) + np.asarray(medium.sigma_a)
        sigma_s = np.asarray(medium.sigma_s) * self.albedo_scale
        return Medium(sigma_s, extinction - sigma_s, np.asarray(medium.g), medium.eta)

    @classmethod
    def from_json(cls, data: Any, where: str) -> TranslucentScene:
        """The scene from JSON; files with flat camera, light and environment keys (before the
        shared specs) load as before (an environment file was scaled by ``environment_radiance``)."""
        from scatterlab.render.scenes.description import fields_from_dict

        if isinstance(data, dict):
            data = dict(data)
            if isinstance(data.get("light"), str):  # the light's kind, before the light had its own object
                kind = data.pop("light")
                data["light_kind"] = "none" if kind == "environment" else kind
            data = read_flat_parts(data, where, {"irradiance_w_per_m2": ("light", "irradiance_w_per_m2"),
                                                 "light_kind": ("light", "kind")})
        return fields_from_dict(cls, data, where)


#: Built-in scenes: name → changes to the defaults.
PRESETS: dict[str, dict[str, Any]] = {
    "marble": {"shape": "sphere", "material": "marble"},
    "sphere": {"shape": "sphere", "material": "marble"},
    "torus": {"shape": "torus", "material": "potato"},
    "bunny": {"shape": "bunny", "material": "white grapefruit juice"},
    "ketchup": {"shape": "sphere", "material": "ketchup"},
    "skin": {"shape": "bunny", "material": "skin1"},
    "slab": {"shape": "slab", "material": "white grapefruit juice", "size_m": 0.5,
             "camera": OrbitCameraSpec(60.0, 0.0, 1.2, 30.0)},
    "candle": {"shape": "candle", "material": "white grapefruit juice", "light_inside": True,
               "light": OrbitLightSpec("point", distance=LIGHT_DISTANCE, irradiance_w_per_m2=8.0),
               "environment": EnvironmentSpec(radiance=0.02), "camera": OrbitCameraSpec(30.0, 0.0, 3.2, 30.0)},
    "blob": {"shape": "blob", "material": "regular soy milk",
             "light": OrbitLightSpec(elevation_deg=50.0, distance=LIGHT_DISTANCE),
             "camera": OrbitCameraSpec(25.0, 0.0, 3.2, 30.0)},
}


def preset(name: str, **changes: Any) -> TranslucentScene:
    """A built-in scene (:data:`PRESETS`), optionally changed."""
    if name not in PRESETS:
        raise ScatterLabError(f"unknown scene {name!r}; built-in scenes: {', '.join(PRESETS)} (or give a .json file)")
    return replace(TranslucentScene(**PRESETS[name]), **changes)


def object_shape(mi, description: TranslucentScene, bsdf: Any, interior: Any = None) -> Any:
    """The object as a Mitsuba shape, scaled to ``size_m``, resting on the floor, posed at ``time_s``."""
    from scatterlab.render.shapes import mitsuba_mesh

    if description.shape != "mesh":
        return mitsuba_mesh(object_mesh(description), "object", bsdf=bsdf, interior=interior)
    return user_mesh(mi, description.mesh_file, description.size_m, bsdf, interior, **_pose(description))


def object_mesh(description: TranslucentScene) -> TriangleMesh:
    """A built-in solid in metres, in its place at ``time_s`` (the blob deforms, ``spin_deg_per_s`` turns it)."""
    if description.shape == "mesh":
        raise ScatterLabError("object_mesh builds the built-in solids; a user mesh is read by object_shape")
    return solid_mesh(description.shape, description.size_m, time_s=description.time_s, **_pose(description))


def _pose(description: TranslucentScene) -> dict:
    """Turned by spin·time about the vertical axis and lifted by the floor gap."""
    return {"turn_deg": description.spin_deg_per_s * description.time_s,
            "offset_m": (0.0, 0.0, FLOOR_GAP * description.size_m)}


def _centre_m(description: TranslucentScene) -> np.ndarray:
    return np.array([0.0, 0.0, 0.5 * object_height(description.shape) * description.size_m])


def light_geometry(description: TranslucentScene) -> tuple[str, np.ndarray, float] | None:
    """(kind, where, strength) of the main light: ("directional", unit vector towards it, irradiance W/m²)
    or ("point"/"area", position m, intensity W/sr giving the scene's irradiance at the reference
    distance); None without one."""
    light, size = description.light, description.size_m
    if not light.shines:
        return None
    if light.kind == "directional":
        return "directional", light.towards(), light.irradiance_w_per_m2
    if description.light_inside:
        position = candle_light_position() * size + np.array([0.0, 0.0, FLOOR_GAP * size])
        distance = (0.5 - CANDLE_WALL) * size  # to the inner wall of the holder
        return light.kind, position, light.irradiance_w_per_m2 * distance**2
    return light.kind, light.position(_centre_m(description), size), light.intensity(size)


def _light_dicts(mi, description: TranslucentScene, area_lights: bool) -> dict:
    """The scene's emitters; ``area_lights`` replaces delta lights by small area lights of equal effect."""
    size, centre = description.size_m, _centre_m(description)
    lights: dict[str, Any] = {}
    main = light_geometry(description)
    if main is not None and main[0] == "directional":
        _, towards, E = main
        if not area_lights:
            lights["light"] = {"type": "directional", "direction": (-towards).tolist(), "irradiance": E}
        else:
            lights["light"] = _sun_disk(mi, centre, towards, E, size)
    elif main is not None:
        kind, position, intensity = main
        if kind == "area":
            side = size  # a square of one object size facing the object: L = I / A
            frame = mi.ScalarTransform4f().look_at(origin=position.tolist(), target=centre.tolist(),
                                                   up=_up((position - centre) / np.linalg.norm(position - centre)))
            lights["light"] = {"type": "rectangle", "to_world": frame @ mi.ScalarTransform4f().scale(side / 2),
                               "emitter": {"type": "area", "radiance": intensity / side**2},
                               "bsdf": {"type": "diffuse", "reflectance": 0.0}}
        elif not area_lights:
            lights["light"] = {"type": "point", "position": position.tolist(), "intensity": intensity}
        else:
            lights["light"] = _point_sphere(mi, position, intensity, size)
    environment = description.environment.emitter_dict(mi)
    if environment is not None:
        lights["environment"] = environment
    if not lights:
        raise ScatterLabError("the scene has no light: raise light.irradiance_w_per_m2 or give an environment")
    return lights


def _up(direction: np.ndarray) -> list[float]:
    return [0.0, 1.0, 0.0] if abs(direction[2]) > 0.99 else [0.0, 0.0, 1.0]


def _sun_disk(mi, centre: np.ndarray, towards: np.ndarray, irradiance: float, size: float) -> dict:
    """A disk far away whose irradiance at the object is ``irradiance``: L = E / (π sin²δ)."""
    delta = math.radians(SUN_ANGULAR_RADIUS_DEG)
    distance = 100.0 * size
    radius = distance * math.tan(delta)
    frame = mi.ScalarTransform4f().look_at(origin=(centre + distance * towards).tolist(), target=centre.tolist(),
                                           up=_up(towards))
    return {"type": "disk", "to_world": frame @ mi.ScalarTransform4f().scale(radius),
            "emitter": {"type": "area", "radiance": irradiance / (math.pi * math.sin(delta) ** 2)},
            "bsdf": {"type": "diffuse", "reflectance": 0.0}}


def _point_sphere(mi, position: np.ndarray, intensity: float, size: float) -> Any:
    """An emitting sphere of radius a with the point light's intensity: I = π a² L."""
    from scatterlab.render.shapes import mitsuba_mesh

    a = POINT_LIGHT_RADIUS * size
    unit = solid("sphere")
    vertices = (unit.vertices - np.array([0.0, 0.0, 0.5])) * 2 * a + position
    emitter = mi.load_dict({"type": "area", "radiance": intensity / (math.pi * a * a)})
    black = mi.load_dict({"type": "diffuse", "reflectance": 0.0})
    return mitsuba_mesh(TriangleMesh(vertices, unit.faces, unit.normals), "light", bsdf=black, emitter=emitter)


def scene_dict(description: TranslucentScene, *, method: str = "reference", estimator: str = "probe",
               width: int = 256, height: int = 192, max_depth: int | None = None, surface_samples: int | None = None,
               area_lights: bool | None = None, variant: str | None = None) -> dict:
    """The Mitsuba scene dictionary of a translucent scene rendered by ``method``.

    ``area_lights`` (default: for ``volume`` only) replaces directional and point lights by
    their small area stand-ins; comparisons with ``volume`` renders pass it for both methods,
    so that both show the same lights (and the same glint of the sun on the boundary).
    """
    from scatterlab.render.plugins import register

    if method not in METHODS:
        raise ScatterLabError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    mi = register(variant)
    from scatterlab.render.sss import ESTIMATORS
    from scatterlab.render.sss import plugin_dict

    if estimator not in ESTIMATORS:
        raise ScatterLabError(f"unknown BSSRDF estimator {estimator!r}; choose one of {', '.join(ESTIMATORS)}")
    medium = description.medium()
    if method in ("reference", "maps"):
        bsdf = mi.load_dict(plugin_dict(medium, description.model))
        obj = object_shape(mi, description, bsdf)
        integrator = {"type": "sss_reference", "estimator": estimator, "max_depth": max_depth or 16}
        if surface_samples:
            integrator["surface_samples"] = int(surface_samples)
        if method == "maps":
            integrator = {"type": "sss_maps", "max_depth": max_depth or 4}
    else:
        bsdf, interior = volume_object(mi, medium.sigma_s, medium.sigma_a, float(np.mean(medium.g)), medium.eta)
        obj = object_shape(mi, description, bsdf, interior)
        integrator = {"type": "volpath_mnee", "max_depth": max_depth or 1024, "max_interfaces": 4}
    size = description.size_m
    scene: dict[str, Any] = {
        "type": "scene",
        "integrator": integrator,
        "sensor": sensor_dict(description, width, height),
        "object": obj,
        **_light_dicts(mi, description, method == "volume" if area_lights is None else area_lights),
    }
    if description.floor:
        scene["floor"] = {"type": "rectangle", "to_world": mi.ScalarTransform4f().scale(20.0 * size),
                          "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb",
                                                                        "value": [description.floor_albedo] * 3}}}
    return scene


def sensor_dict(description: TranslucentScene, width: int, height: int) -> dict:
    """The scene's pinhole camera with a box-filtered RGB film (Mitsuba dictionary)."""
    from scatterlab.render.backend import mitsuba

    return description.camera.sensor_dict(mitsuba(), _centre_m(description), width, height, unit=description.size_m)


def load_scene(description: TranslucentScene, **options: Any) -> Any:
    """The loaded Mitsuba scene (options as :func:`scene_dict`)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba(options.get("variant"))
    return mi.load_dict(scene_dict(description, **options))


def build(description: TranslucentScene, width: int, height: int, **options: Any) -> Any:
    """The scene contract's builder (:mod:`scatterlab.render.scenes.contract`): :func:`load_scene`."""
    return load_scene(description, width=width, height=height, **options)


def update(scene: Any, description: TranslucentScene) -> None:
    """Move the loaded scene's camera to the description's (everything else is its structure)."""
    move_orbit_camera(scene, description.camera, _centre_m(description), description.size_m)


KIND = SceneKind("translucent", TranslucentScene, build, update, orbit_structure,
                 summary="a translucent object of a measured material on a floor (paper III)",
                 options=("method", "estimator", "max_depth", "surface_samples", "area_lights", "variant"),
                 presets={name: partial(preset, name) for name in PRESETS})
