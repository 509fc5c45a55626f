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
  maps technique (:mod:`scatterlab.render.sss_maps`; render it with its ``MapsRenderer``);
* ``volume`` — the object is a homogeneous medium inside a smooth dielectric, rendered by the
  volumetric path tracer ``volpath_mnee``: the physical ground truth every diffusion model
  approximates. Its next-event estimation through the boundary needs area emitters, so a
  directional light becomes a distant disk of angular radius :data:`SUN_ANGULAR_RADIUS_DEG`
  and a point light a small emitting sphere, each with the same irradiance or intensity.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from scatterlab._validate import check_fields
from scatterlab.bssrdf.dipoles import MODELS
from scatterlab.bssrdf.medium import Medium
from scatterlab.errors import ScatterLabError
from scatterlab.geometry import TriangleMesh
from scatterlab.geometry.solids import CANDLE_WALL, SOLIDS, animated_blob, candle_light_position
from scatterlab.materials.measured import material
from scatterlab.render.scenes.building import dielectric, environment_map, homogeneous_medium, orbit

SHAPES = (*SOLIDS, "blob", "mesh")
LIGHTS = ("directional", "point", "area", "environment")
METHODS = ("reference", "maps", "volume")
#: The methods a progressive renderer runs on the loaded scene (``maps`` has its own frame loop).
PROGRESSIVE_METHODS = ("reference", "volume")
#: Fields that only move the camera: changing them keeps the scattered-radiosity maps.
CAMERA_FIELDS = ("camera_elevation_deg", "camera_azimuth_deg", "camera_distance", "fov_deg")
#: Fields that only move or deform the object (its animation time).
MOTION_FIELDS = ("time_s",)
#: The directional light's stand-in for ``volume`` renders (the sun is 0.27°).
SUN_ANGULAR_RADIUS_DEG = 1.0
#: A point light's stand-in for ``volume`` renders: a sphere of this radius (in object sizes).
POINT_LIGHT_RADIUS = 0.01
#: The object floats this far (in object sizes) above the floor, so no faces coincide.
FLOOR_GAP = 1e-3
#: Outside lights sit this far (in object sizes) from the object's centre.
LIGHT_DISTANCE = 4.0


@dataclass(frozen=True)
class TranslucentScene:
    """One translucent object, a floor, one light and a camera; lengths in object sizes unless named ``_m``."""

    shape: str = "sphere"
    mesh_file: str = ""
    size_m: float = 0.05
    material: str = "marble"
    material_scale: float = 1.0
    albedo_scale: float = 1.0
    model: str = "directional"
    light: str = LIGHTS[0]
    light_inside: bool = False
    light_elevation_deg: float = 45.0
    light_azimuth_deg: float = 60.0
    irradiance_w_per_m2: float = 3.0
    environment_radiance: float = 0.0
    environment_file: str = ""
    floor: bool = True
    floor_albedo: float = 0.5
    camera_elevation_deg: float = 20.0
    camera_azimuth_deg: float = 0.0
    camera_distance: float = 3.2
    fov_deg: float = 30.0
    time_s: float = 0.0
    spin_deg_per_s: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "scene", {
            "size_m": (1e-4, 100.0, "m"), "material_scale": (1e-6, 1e6), "albedo_scale": (0.0, 1.0),
            "light_elevation_deg": (-90.0, 90.0),
            "light_azimuth_deg": (-360.0, 360.0), "irradiance_w_per_m2": (0.0, 1e6), "environment_radiance": (0.0, 1e6),
            "floor_albedo": (0.0, 1.0), "camera_elevation_deg": (-89.0, 89.0), "camera_azimuth_deg": (-360.0, 360.0),
            "camera_distance": (0.6, 1000.0), "fov_deg": (1.0, 150.0), "time_s": (0.0, 1e6, "s"),
            "spin_deg_per_s": (-3600.0, 3600.0),
        })
        if self.shape not in SHAPES:
            raise ScatterLabError(f"unknown shape {self.shape!r}; choose one of {', '.join(SHAPES)}")
        if (self.shape == "mesh") != bool(self.mesh_file):
            raise ScatterLabError("give mesh_file (a .ply or .obj) exactly when shape is 'mesh'")
        if self.mesh_file and Path(self.mesh_file).suffix.lower() not in (".ply", ".obj"):
            raise ScatterLabError(f"mesh_file must be a .ply or .obj file, got {self.mesh_file!r}")
        if self.model not in MODELS:
            raise ScatterLabError(f"unknown BSSRDF model {self.model!r}; choose one of {', '.join(MODELS)}")
        if self.light not in LIGHTS:
            raise ScatterLabError(f"unknown light {self.light!r}; choose one of {', '.join(LIGHTS)}")
        if self.light_inside and (self.light != "point" or self.shape != "candle"):
            raise ScatterLabError("light_inside puts a point light into the candle holder: it needs "
                                  "shape 'candle' and light 'point'")
        if self.light == "environment" and not (self.environment_radiance > 0 or self.environment_file):
            raise ScatterLabError("an environment light needs environment_radiance > 0 or an environment_file")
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


#: Built-in scenes: name → changes to the defaults.
PRESETS: dict[str, dict[str, Any]] = {
    "marble": {"shape": "sphere", "material": "marble"},
    "sphere": {"shape": "sphere", "material": "marble"},
    "torus": {"shape": "torus", "material": "potato"},
    "bunny": {"shape": "bunny", "material": "white grapefruit juice"},
    "ketchup": {"shape": "sphere", "material": "ketchup"},
    "skin": {"shape": "bunny", "material": "skin1"},
    "slab": {"shape": "slab", "material": "white grapefruit juice", "size_m": 0.5, "camera_elevation_deg": 60.0,
             "camera_distance": 1.2},
    "candle": {"shape": "candle", "material": "white grapefruit juice", "light": "point", "light_inside": True,
               "irradiance_w_per_m2": 8.0, "environment_radiance": 0.02, "camera_elevation_deg": 30.0},
    "blob": {"shape": "blob", "material": "regular soy milk", "light_elevation_deg": 50.0, "camera_elevation_deg": 25.0},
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
    return _user_mesh(mi, description, bsdf, interior)


def object_mesh(description: TranslucentScene) -> TriangleMesh:
    """A built-in solid in metres, in its place at ``time_s`` (the blob deforms, ``spin_deg_per_s`` turns it)."""
    if description.shape == "mesh":
        raise ScatterLabError("object_mesh builds the built-in solids; a user mesh is read by object_shape")
    mesh = animated_blob(description.time_s) if description.shape == "blob" else _solid(description.shape)
    return _posed(mesh.vertices * description.size_m, mesh.normals, mesh.faces, description)


def _posed(vertices: np.ndarray, normals: np.ndarray, faces: np.ndarray, description: TranslucentScene) -> TriangleMesh:
    """Turned by spin·time about the vertical axis and lifted by the floor gap (a rigid motion)."""
    angle = math.radians(description.spin_deg_per_s * description.time_s)
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    lift = np.array([0.0, 0.0, FLOOR_GAP * description.size_m])
    return TriangleMesh(vertices @ turn.T + lift, faces, normals @ turn.T)


def _user_mesh(mi, description: TranslucentScene, bsdf: Any, interior: Any) -> Any:
    """A PLY/OBJ file, fitted like the built-in solids (largest side = size, centred, on the floor)."""
    path = Path(description.mesh_file)
    if not path.is_file():
        raise ScatterLabError(f"mesh file {path} does not exist")
    kind = path.suffix.lower().lstrip(".")
    entry = {"type": kind, "filename": str(path), "bsdf": bsdf, "id": "object"}
    if interior is not None:
        entry["interior"] = interior
    try:
        mesh = mi.load_dict(entry)
    except RuntimeError as exc:
        raise ScatterLabError(f"cannot read mesh {path}: {str(exc).splitlines()[-1]}") from None
    params = mi.traverse(mesh)
    vertices = np.array(params["vertex_positions"], dtype=float).reshape(-1, 3)
    faces = np.array(params["faces"], dtype=np.int64).reshape(-1, 3)
    extent = float(np.max(np.ptp(vertices, axis=0))) if len(faces) else 0.0
    if not math.isfinite(extent) or extent <= 0:
        raise ScatterLabError(f"mesh {path} has no triangles with any extent")
    _check_closed(vertices, faces, path)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    # fit in place (a uniform scale and a shift leave the normals as they are)
    centre = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    normals = np.array(params["vertex_normals"], dtype=float).reshape(-1, 3)
    fitted = _posed((vertices - centre) * (description.size_m / extent), normals, faces, description)
    params["vertex_positions"] = mi.Float(fitted.vertices.astype(np.float32).ravel())
    if len(normals):
        params["vertex_normals"] = mi.Float(fitted.normals.astype(np.float32).ravel())
    params.update()
    return mesh


def _check_closed(vertices: np.ndarray, faces: np.ndarray, path: Path) -> None:
    """Warn when a user mesh has open edges or faces wound inwards: the BSSRDF (and the volume
    render) assume a closed object whose normals face outwards."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    open_edges = int(np.sum(counts != 2))
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    signed_volume = float(np.sum(np.einsum("ij,ij->i", a, np.cross(b, c)))) / 6.0
    if open_edges:
        warnings.warn(f"{path.name} is not closed ({open_edges} edges not shared by exactly two faces): "
                      "light may leak where the surface is open", stacklevel=3)
    elif signed_volume < 0:
        warnings.warn(f"{path.name} has its faces wound inwards: flip them, or the object renders black",
                      stacklevel=3)


@lru_cache(maxsize=8)
def _solid(name: str) -> TriangleMesh:
    return SOLIDS[name]()


def _object_height(description: TranslucentScene) -> float:
    """The object's height in object sizes (1 for a mesh and the blob; the camera aims at half of it)."""
    if description.shape in ("mesh", "blob"):
        return 1.0
    return float(_solid(description.shape).vertices[:, 2].max())


def _centre_m(description: TranslucentScene) -> np.ndarray:
    return np.array([0.0, 0.0, 0.5 * _object_height(description) * description.size_m])


def light_geometry(description: TranslucentScene) -> tuple[str, np.ndarray, float] | None:
    """(kind, where, strength) of the main light: ("directional", unit vector towards it, irradiance W/m²)
    or ("point"/"area", position m, intensity W/sr giving the scene's irradiance at the reference
    distance); None without one."""
    size, centre, E = description.size_m, _centre_m(description), description.irradiance_w_per_m2
    towards = orbit(np.zeros(3), 1.0, description.light_elevation_deg, description.light_azimuth_deg)
    if E <= 0 or description.light == "environment":
        return None
    if description.light == "directional":
        return "directional", towards, E
    if description.light_inside:
        position = candle_light_position() * size + np.array([0.0, 0.0, FLOOR_GAP * size])
        distance = (0.5 - CANDLE_WALL) * size  # to the inner wall of the holder
    else:
        position, distance = centre + LIGHT_DISTANCE * size * towards, LIGHT_DISTANCE * size
    return description.light, position, E * distance**2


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
    if description.environment_file:
        path = Path(description.environment_file)
        if not path.is_file():
            raise ScatterLabError(f"environment map {path} does not exist")
        lights["environment"] = environment_map(mi, str(path), description.environment_radiance or 1.0)
    elif description.environment_radiance > 0:
        lights["environment"] = {"type": "constant", "radiance": description.environment_radiance}
    if not lights:
        raise ScatterLabError("the scene has no light: raise irradiance_w_per_m2 or environment_radiance")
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
    unit = _solid("sphere")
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
        interior = homogeneous_medium(mi, np.asarray(medium.sigma_s), np.asarray(medium.sigma_a),
                                      float(np.mean(medium.g)))
        obj = object_shape(mi, description, dielectric(mi, medium.eta, 1.0), interior)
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

    mi = mitsuba()
    size, centre = description.size_m, _centre_m(description)
    eye = orbit(centre, description.camera_distance * size, description.camera_elevation_deg,
                description.camera_azimuth_deg)
    return {"type": "perspective", "fov": description.fov_deg, "fov_axis": "x", "near_clip": 1e-3 * size,
            "to_world": mi.ScalarTransform4f().look_at(origin=eye.tolist(), target=centre.tolist(), up=[0, 0, 1]),
            "film": {"type": "hdrfilm", "width": int(width), "height": int(height), "pixel_format": "rgb",
                     "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": 4}}


def load_scene(description: TranslucentScene, **options: Any) -> Any:
    """The loaded Mitsuba scene (options as :func:`scene_dict`)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba(options.get("variant"))
    return mi.load_dict(scene_dict(description, **options))
