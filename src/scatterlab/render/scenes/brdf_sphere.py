"""A sphere of one BRDF — a MERL table through the ``merl`` plugin, or any Mitsuba BSDF — under an
environment (constant or an EXR map) and/or a point light: the classic material preview.

The film is box-filtered, so a pixel is the area mean of the radiance over it. Under a constant
environment of radiance 1 (a white furnace) a convex sphere's radiance towards the camera is its
directional albedo ρ(θₒ), and the mean over its orthographic image — which weighs θₒ by
cos θₒ sin θₒ — is the bihemispherical reflectance ρ_hh: :func:`furnace_reflectance` reads it
back from an image, the check that the plugin, its sampling and the analysis agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from scatterlab._validate import check_fields
from scatterlab.errors import ScatterLabError
from scatterlab.render.merl import INTERPOLATIONS, RGB_READINGS, SAMPLING
from scatterlab.render.scenes.contract import SceneKind, move_orbit_camera, orbit_structure
from scatterlab.render.scenes.specs import EnvironmentSpec, OrbitCameraSpec, OrbitLightSpec, read_flat_parts

Projection = Literal["perspective", "orthographic"]
#: The closest a camera or a light may come to the sphere's centre, in radii.
MIN_DISTANCE = 1.5



@dataclass(frozen=True)
class BRDFSphereScene:
    """A unit sphere at the origin, its material, its lights and a camera (lengths in sphere radii)."""

    material_file: str = ""
    interpolation: str = "trilinear"
    sampling: str = "tabulated"
    rgb: str = "srgb"
    environment: EnvironmentSpec = EnvironmentSpec(radiance=0.3)
    light: OrbitLightSpec = OrbitLightSpec("point", 50.0, -40.0, 6.0, 20.0 / 6.0**2)
    projection: Projection = "perspective"
    camera: OrbitCameraSpec = OrbitCameraSpec(15.0, 0.0, 5.0, 30.0)
    max_depth: int = 3

    def __post_init__(self) -> None:
        check_fields(self, "scene", {"max_depth": (-1, 1 << 16)})
        for name, allowed in (("interpolation", INTERPOLATIONS), ("sampling", SAMPLING), ("rgb", RGB_READINGS),
                              ("projection", ("perspective", "orthographic"))):
            if getattr(self, name) not in allowed:
                raise ScatterLabError(f"scene.{name} must be one of {', '.join(allowed)}, got {getattr(self, name)!r}")
        if self.light.kind not in ("point", "directional", "none"):
            raise ScatterLabError(f"the BRDF sphere's light.kind is point, directional or none, got {self.light.kind!r}")
        for name in ("camera", "light"):
            if getattr(self, name).distance < MIN_DISTANCE:
                raise ScatterLabError(f"{name}.distance must be ≥ {MIN_DISTANCE} sphere radii, "
                                      f"got {getattr(self, name).distance!r}")
        if not (self.environment.shines or self.light.shines):
            raise ScatterLabError("the scene has no light: give an environment or a light irradiance > 0")

    def material(self) -> dict[str, Any]:
        """The ``merl`` BSDF dictionary of :attr:`material_file`."""
        if not self.material_file:
            raise ScatterLabError("the scene has no material_file (a MERL .binary file)")
        return {"type": "merl", "filename": str(self.material_file), "interpolation": self.interpolation,
                "sampling": self.sampling, "rgb": self.rgb}

    @classmethod
    def from_json(cls, data: Any, where: str) -> BRDFSphereScene:
        """The scene from JSON; files with flat camera, light and environment keys (before the shared
        specs) load as before: ``point_light_intensity`` I at ``light_distance`` d is E = I / d², and an
        environment file was scaled by ``environment_radiance``."""
        from scatterlab.render.scenes.description import fields_from_dict

        if isinstance(data, dict):
            data = dict(data)
            if isinstance(data.get("camera"), str):  # the projection, before the camera had its own object
                data["projection"] = data.pop("camera")
            legacy_intensity = data.pop("point_light_intensity", None)
            data = read_flat_parts(data, where, {"light_distance": ("light", "distance")})
            light = data.get("light", {})
            if isinstance(legacy_intensity, (int, float)) and isinstance(light, dict):
                distance = light.get("distance", cls.light.distance)  # the light's own checks judge a bad one
                if isinstance(distance, (int, float)) and distance > 0:
                    irradiance = OrbitLightSpec.irradiance_of(legacy_intensity, distance)
                    data["light"] = {**light, "irradiance_w_per_m2": irradiance}
        return fields_from_dict(cls, data, where)


def scene_dict(description: BRDFSphereScene, width: int, height: int, *, bsdf: dict | None = None) -> dict:
    """The Mitsuba scene dictionary; ``bsdf`` (a Mitsuba BSDF dict) replaces the MERL material."""
    from scatterlab.render.plugins import register

    mi = register()
    target = np.zeros(3)
    sensor = description.camera.sensor_dict(mi, target, width, height, near_clip=None)
    if description.projection == "orthographic":  # the sphere (radius 1) fills 90 % of the frame's width
        sensor = {"type": "orthographic", "film": sensor["film"], "sampler": sensor["sampler"],
                  "to_world": sensor["to_world"] @ mi.ScalarTransform4f().scale([1 / 0.9, 1 / 0.9, 1])}
    scene: dict[str, Any] = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": description.max_depth},
        "sensor": sensor,
        "sphere": {"type": "sphere", "bsdf": bsdf if bsdf is not None else description.material()},
    }
    environment = description.environment.emitter_dict(mi)
    if environment is not None:
        scene["environment"] = environment
    light = description.light
    if light.shines and light.kind == "point":
        scene["light"] = {"type": "point", "position": light.position(target).tolist(), "intensity": light.intensity()}
    elif light.shines:
        scene["light"] = {"type": "directional", "direction": (-light.towards()).tolist(),
                          "irradiance": light.irradiance_w_per_m2}
    return scene


def load_scene(description: BRDFSphereScene, width: int = 256, height: int = 256, *,
               bsdf: dict | None = None, variant: str | None = None) -> Any:
    """The loaded Mitsuba scene (see :func:`scene_dict`)."""
    from scatterlab.render.plugins import load_error, register

    mi = register(variant)
    try:
        return mi.load_dict(scene_dict(description, width, height, bsdf=bsdf))
    except RuntimeError as exc:
        raise load_error(exc) from None


def update(scene: Any, description: BRDFSphereScene) -> None:
    """Move the loaded scene's camera to the description's (a perspective one: the orthographic
    framing is part of the structure)."""
    if description.projection == "perspective":
        move_orbit_camera(scene, description.camera, np.zeros(3))


def _structure(description: BRDFSphereScene) -> BRDFSphereScene:
    return orbit_structure(description) if description.projection == "perspective" else description


KIND = SceneKind("brdf_sphere", BRDFSphereScene, load_scene, update, _structure,
                 summary="a sphere of one measured (MERL) BRDF under an environment and a point light (paper V)",
                 options=("bsdf", "variant"))


def furnace_reflectance(image: np.ndarray, environment_radiance: float = 1.0) -> np.ndarray:
    """ρ_hh per channel from an orthographic furnace image (sphere filling 90 % of the width):
    the image's deficit below the background, over the disk's area in pixels."""
    height, width = image.shape[:2]
    radius_px = 0.9 * width / 2
    disk_pixels = math.pi * radius_px**2
    deficit = (environment_radiance - np.asarray(image, float)).reshape(-1, 3).sum(axis=0)
    return 1.0 - deficit / (environment_radiance * disk_pixels)
