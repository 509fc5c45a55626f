"""The digitised tabletop of paper II: objects of measured materials on a table under an environment map.

Paper II (§2) reassembles a photographed scene digitally — the objects' geometry, their measured
appearance and an environment map from an HDR mirror probe — so that renderings are pixel-wise
comparable to photographs. A :class:`TabletopScene` holds such a scene: up to
:data:`MAX_OBJECTS` objects, each a built-in solid or a PLY/OBJ mesh at a place on the table, made of

* a measured translucent material (``material``: a name from ``scatterlab materials list``): a
  homogeneous medium in a smooth dielectric, the volume ground truth of paper III's BSSRDFs;
* a measured BRDF (``material: "merl"`` with ``material_file``, through the ``merl`` plugin);
* clear glass (``"glass"``, a smooth dielectric of index 1.5) or a grey Lambertian (``"diffuse"``);

on the studio's table (:class:`~scatterlab.render.scenes.specs.StudioSpec`, backdrop optional), lit
by the environment (a latitude–longitude EXR, e.g. ``scatterlab capture probe``'s, or a constant)
and seen by an orbiting camera around the table's centre, in metres. ``volpath_mnee`` renders it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scatterlab._validate import check_fields
from scatterlab.errors import ScatterLabError
from scatterlab.materials.measured import material as measured_material
from scatterlab.render.scenes.building import dielectric, volume_object
from scatterlab.render.scenes.contract import SceneKind, move_orbit_camera, orbit_structure
from scatterlab.render.scenes.objects import FLOOR_GAP, SHAPES, object_height, solid_mesh, user_mesh
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitCameraSpec, StudioSpec

#: Surface materials besides the measured media: clear glass, a grey Lambertian, a MERL BRDF file.
SURFACES = ("glass", "diffuse", "merl")
MAX_OBJECTS = 8
GLASS_ETA = 1.5


@dataclass(frozen=True)
class TabletopObject:
    """One object: its shape and size, where it stands (x, y on the table, m) and turns, and its material.

    ``material_scale`` multiplies a measured medium's coefficients and ``absorption_scale`` its
    absorption alone (0: a lossless medium, the white furnace's); ``albedo`` is the diffuse's.
    """

    shape: str = "sphere"
    mesh_file: str = ""
    size_m: float = 0.05
    position_m: tuple[float, float] = (0.0, 0.0)
    turn_deg: float = 0.0
    material: str = "marble"
    material_file: str = ""
    material_scale: float = 1.0
    absorption_scale: float = 1.0
    albedo: float = 0.8

    def __post_init__(self) -> None:
        check_fields(self, "object", {"size_m": (1e-3, 1.0, "m"), "turn_deg": (-360.0, 360.0, "°"),
                                      "material_scale": (1e-6, 1e6), "absorption_scale": (0.0, 1e6),
                                      "albedo": (0.0, 1.0)})
        if self.shape not in SHAPES or self.shape == "blob":
            raise ScatterLabError(f"object.shape must be one of {', '.join(s for s in SHAPES if s != 'blob')}, "
                                  f"got {self.shape!r}")
        if (self.shape == "mesh") != bool(self.mesh_file):
            raise ScatterLabError("give object.mesh_file (a .ply or .obj) exactly when its shape is 'mesh'")
        if not all(abs(float(v)) <= 0.9 for v in self.position_m):
            raise ScatterLabError(f"object.position_m must lie on the 2 m table (|x|, |y| ≤ 0.9), got {self.position_m}")
        if (self.material == "merl") != bool(self.material_file):
            raise ScatterLabError("give object.material_file (a MERL .binary) exactly when its material is 'merl'")
        if self.material not in SURFACES:
            measured_material(self.material)  # unknown names fail here, with the list of known ones

    @property
    def offset_m(self) -> tuple[float, float, float]:
        return (float(self.position_m[0]), float(self.position_m[1]), FLOOR_GAP * self.size_m)

    def centre_m(self) -> np.ndarray:
        return np.array([*self.position_m, 0.5 * object_height(self.shape) * self.size_m], float)


@dataclass(frozen=True)
class TabletopScene:
    """Objects on a table under an environment, and an orbiting camera (metres)."""

    objects: tuple[TabletopObject, ...] = (TabletopObject(),)
    environment: EnvironmentSpec = EnvironmentSpec(radiance=1.0)
    studio: StudioSpec = StudioSpec(backdrop_pattern="none")
    camera: OrbitCameraSpec = OrbitCameraSpec(25.0, 0.0, 0.35, 30.0)
    max_depth: int = 1024

    def __post_init__(self) -> None:
        if not 1 <= len(self.objects) <= MAX_OBJECTS:
            raise ScatterLabError(f"a tabletop holds 1 to {MAX_OBJECTS} objects, got {len(self.objects)}")
        if not self.environment.shines:
            raise ScatterLabError("the tabletop is lit by its environment: give environment.file or radiance > 0")
        check_fields(self, "scene", {"max_depth": (-1, 1 << 16)})

    def target_m(self) -> np.ndarray:
        """Where the camera looks: the mean of the objects' centres."""
        return np.mean([o.centre_m() for o in self.objects], axis=0)


def _object(mi: Any, index: int, spec: TabletopObject) -> Any:
    """One object as a Mitsuba shape with its BSDF (and medium)."""
    from scatterlab.render.shapes import mitsuba_mesh

    interior = None
    if spec.material == "glass":
        bsdf = dielectric(mi, GLASS_ETA, 1.0)
    elif spec.material == "diffuse":
        bsdf = mi.load_dict({"type": "diffuse", "reflectance": {"type": "rgb", "value": [spec.albedo] * 3}})
    elif spec.material == "merl":
        bsdf = mi.load_dict({"type": "merl", "filename": spec.material_file})
    else:
        medium = measured_material(spec.material).medium(spec.material_scale)
        bsdf, interior = volume_object(mi, medium.sigma_s, np.asarray(medium.sigma_a) * spec.absorption_scale,
                                       float(np.mean(medium.g)), medium.eta)
    name = f"object_{index}"
    if spec.shape == "mesh":
        return user_mesh(mi, spec.mesh_file, spec.size_m, bsdf, interior, shape_id=name, turn_deg=spec.turn_deg,
                         offset_m=spec.offset_m)
    mesh = solid_mesh(spec.shape, spec.size_m, turn_deg=spec.turn_deg, offset_m=spec.offset_m)
    return mitsuba_mesh(mesh, name, bsdf=bsdf, interior=interior)


def build(description: TabletopScene, width: int, height: int, *, variant: str | None = None) -> Any:
    """The loaded Mitsuba scene, rendered by ``volpath_mnee`` (box pixel filter)."""
    from scatterlab.render.plugins import load_error, register

    mi = register(variant)
    scene = {"type": "scene",
             "integrator": {"type": "volpath_mnee", "max_depth": description.max_depth},
             "sensor": description.camera.sensor_dict(mi, description.target_m(), width, height),
             "environment": description.environment.emitter_dict(mi),
             **description.studio.shape_dicts(mi),
             **{f"object_{i}": _object(mi, i, spec) for i, spec in enumerate(description.objects)}}
    try:
        return mi.load_dict(scene)
    except RuntimeError as exc:
        raise load_error(exc) from None


def update(scene: Any, description: TabletopScene) -> None:
    """Move the loaded scene's camera to the description's."""
    move_orbit_camera(scene, description.camera, description.target_m())


#: Built-in tabletops.
PRESETS = {
    "tabletop": lambda: TabletopScene(),
    "tabletop-trio": lambda: TabletopScene(objects=(
        TabletopObject("sphere", position_m=(-0.06, 0.0), material="skin1"),
        TabletopObject("bunny", position_m=(0.0, 0.03), material="white grapefruit juice"),
        TabletopObject("sphere", size_m=0.04, position_m=(0.06, 0.0), material="glass"))),
}

KIND = SceneKind("tabletop", TabletopScene, build, update, orbit_structure,
                 summary="objects of measured materials on a table under an environment map (paper II)",
                 options=("variant",), presets=PRESETS)
