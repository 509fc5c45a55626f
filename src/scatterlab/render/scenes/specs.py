"""The parts every scene kind shares, written once: an orbiting camera, a main light placed the same
way, the environment and the studio (table and backdrop). Each validates its own fields; a kind adds
only the checks that depend on its own geometry (a camera outside its object, say).

Lengths of the orbiting camera and light are in the kind's length unit (metres for the glass and the
tabletop, object sizes for the translucent object, sphere radii for the BRDF sphere); a kind passes
that unit when it places them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from scatterlab._validate import check_fields
from scatterlab.errors import ScatterLabError
from scatterlab.render.scenes.building import environment_map, orbit


@dataclass(frozen=True)
class OrbitCameraSpec:
    """A pinhole camera at ``distance`` from the scene's target, at an elevation and an azimuth
    (0° looks along +y), looking at the target with z up; ``fov_deg`` is the horizontal field of view."""

    elevation_deg: float = 20.0
    azimuth_deg: float = 0.0
    distance: float = 3.2
    fov_deg: float = 30.0

    def __post_init__(self) -> None:
        check_fields(self, "camera", {"elevation_deg": (-89.0, 89.0, "°"), "azimuth_deg": (-360.0, 360.0, "°"),
                                      "distance": (1e-3, 1e4), "fov_deg": (1.0, 150.0, "°")})

    def eye(self, target: np.ndarray, unit: float = 1.0) -> np.ndarray:
        """The camera's position for a target and the kind's length unit (in metres)."""
        return orbit(np.asarray(target, float), self.distance * unit, self.elevation_deg, self.azimuth_deg)

    def to_world(self, mi: Any, target: np.ndarray, unit: float = 1.0) -> Any:
        """The sensor's transform: at :meth:`eye`, looking at ``target``, z up."""
        return mi.ScalarTransform4f().look_at(origin=self.eye(target, unit).tolist(),
                                              target=np.asarray(target, float).tolist(), up=[0, 0, 1])

    def sensor_dict(self, mi: Any, target: np.ndarray, width: int, height: int, *, unit: float = 1.0,
                    pixel_filter: str = "box", near_clip: float | None = 1e-3) -> dict:
        """Mitsuba's perspective sensor with an RGB film (box filter: each pixel the mean of its own
        samples); ``near_clip`` in the kind's unit (None: Mitsuba's default, 0.01 m)."""
        clip = {} if near_clip is None else {"near_clip": near_clip * unit}
        return {"type": "perspective", "fov": self.fov_deg, "fov_axis": "x", **clip,
                "to_world": self.to_world(mi, target, unit),
                "film": {"type": "hdrfilm", "width": int(width), "height": int(height), "pixel_format": "rgb",
                         "rfilter": {"type": pixel_filter}},
                "sampler": {"type": "independent", "sample_count": 4}}


#: The main light's kinds; ``none`` leaves the scene to its environment.
LIGHT_KINDS = ("directional", "point", "area", "none")


@dataclass(frozen=True)
class OrbitLightSpec:
    """The main light, placed like the camera: from a direction (``directional``), or a point or a
    square area light at ``distance`` from the target; its strength is the irradiance it gives at the
    target, facing it (a point light of intensity I at distance d gives E = I / d²)."""

    kind: Literal["directional", "point", "area", "none"] = "directional"
    elevation_deg: float = 45.0
    azimuth_deg: float = 60.0
    distance: float = 4.0
    irradiance_w_per_m2: float = 3.0

    def __post_init__(self) -> None:
        check_fields(self, "light", {"elevation_deg": (-90.0, 90.0, "°"), "azimuth_deg": (-360.0, 360.0, "°"),
                                     "distance": (1e-3, 1e4), "irradiance_w_per_m2": (0.0, 1e6, "W/m²")})
        if self.kind not in LIGHT_KINDS:
            raise ScatterLabError(f"light.kind must be one of {', '.join(LIGHT_KINDS)}, got {self.kind!r}")

    @property
    def shines(self) -> bool:
        return self.kind != "none" and self.irradiance_w_per_m2 > 0

    def towards(self) -> np.ndarray:
        """The unit vector from the target towards the light."""
        return orbit(np.zeros(3), 1.0, self.elevation_deg, self.azimuth_deg)

    def position(self, target: np.ndarray, unit: float = 1.0) -> np.ndarray:
        return np.asarray(target, float) + self.distance * unit * self.towards()

    def intensity(self, unit: float = 1.0) -> float:
        """W/sr of a point light with this irradiance at the target: I = E d²."""
        return self.irradiance_w_per_m2 * (self.distance * unit) ** 2

    @staticmethod
    def irradiance_of(intensity_w_per_sr: float, distance_m: float) -> float:
        """The irradiance E = I / d² a point light of intensity I gives at distance d (:meth:`intensity`'s
        inverse)."""
        return float(intensity_w_per_sr) / float(distance_m) ** 2


@dataclass(frozen=True)
class EnvironmentSpec:
    """Light from all around: a latitude–longitude EXR (z up; e.g. a mirror probe unwrapped by
    ``scatterlab capture probe`` with a pose) times ``scale``, turned about the vertical; or, without a
    file, a constant ``radiance`` (0: no environment)."""

    file: str = ""
    scale: float = 1.0
    rotation_deg: float = 0.0
    radiance: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "environment", {"scale": (0.0, 1e6), "rotation_deg": (-360.0, 360.0, "°"),
                                           "radiance": (0.0, 1e6)})
        if self.file and not Path(self.file).is_file():
            raise ScatterLabError(f"environment.file {self.file} does not exist")

    @property
    def shines(self) -> bool:
        return bool(self.file) and self.scale > 0 or self.radiance > 0

    def emitter_dict(self, mi: Any) -> dict | None:
        """The Mitsuba emitter (an ``envmap`` or a ``constant``), or None without an environment."""
        if self.file:
            return environment_map(mi, self.file, self.scale, self.rotation_deg)
        if self.radiance > 0:
            return {"type": "constant", "radiance": self.radiance}
        return None


#: The flat keys of scene files written before the shared parts (translucent object, BRDF sphere).
FLAT_KEYS = {"camera_elevation_deg": ("camera", "elevation_deg"), "camera_azimuth_deg": ("camera", "azimuth_deg"),
             "camera_distance": ("camera", "distance"), "fov_deg": ("camera", "fov_deg"),
             "light_elevation_deg": ("light", "elevation_deg"), "light_azimuth_deg": ("light", "azimuth_deg"),
             "environment_radiance": ("environment", "radiance"), "environment_file": ("environment", "file")}


def read_flat_parts(data: dict, where: str, moves: dict[str, tuple[str, str]]) -> dict:
    """An older file's flat keys (:data:`FLAT_KEYS` and a kind's ``moves``) in their parts, with their old
    meaning: an environment file was scaled by ``environment_radiance`` (1 when it was 0)."""
    from scatterlab.render.scenes.description import regroup

    data = regroup(data, {**FLAT_KEYS, **moves}, where)
    environment = data.get("environment")
    if isinstance(environment, dict) and environment.get("file") and "scale" not in environment:
        data["environment"] = {"file": environment["file"], "scale": environment.get("radiance") or 1.0}
    return data


#: Albedo of the checkerboard backdrop's dark squares (the light ones have the backdrop albedo).
CHECKER_DARK_ALBEDO = 0.05


@dataclass(frozen=True)
class StudioSpec:
    """A white tabletop (2 m × 2 m, its top at z = 0) and a vertical backdrop behind the scene
    (plain, a checkerboard, or none)."""

    table_albedo: float = 0.8
    backdrop_albedo: float = 0.8
    backdrop_distance_m: float = 0.25
    backdrop_pattern: Literal["plain", "checkerboard", "none"] = "plain"
    checker_size_m: float = 0.01

    def __post_init__(self) -> None:
        check_fields(self, "studio", {
            "table_albedo": (0.0, 1.0), "backdrop_albedo": (0.0, 1.0), "backdrop_distance_m": (0.05, 10.0, "m"),
            "checker_size_m": (1e-4, 1.0, "m"),
        })
        if self.backdrop_pattern not in ("plain", "checkerboard", "none"):
            raise ScatterLabError(f"studio.backdrop_pattern must be plain, checkerboard or none, "
                                  f"got {self.backdrop_pattern!r}")

    def shape_dicts(self, mi: Any) -> dict[str, dict]:
        """The table and (unless ``none``) the backdrop, 2 m × 1 m, ``backdrop_distance_m`` behind the origin along +y."""
        T = mi.ScalarTransform4f
        grey = lambda albedo: {"type": "rgb", "value": [albedo] * 3}  # noqa: E731
        shapes = {"table": {"type": "rectangle", "to_world": T().scale([1.0, 1.0, 1.0]),
                            "bsdf": {"type": "diffuse", "reflectance": grey(self.table_albedo)}}}
        if self.backdrop_pattern == "none":
            return shapes
        texture: dict = grey(self.backdrop_albedo)
        if self.backdrop_pattern == "checkerboard":
            periods = 1.0 / self.checker_size_m  # the 2 m × 1 m backdrop holds 2/(2c) × 1/(2c) periods
            texture = {"type": "checkerboard", "color0": grey(self.backdrop_albedo),
                       "color1": grey(CHECKER_DARK_ALBEDO), "to_uv": T().scale([periods, 0.5 * periods, 1.0])}
        shapes["backdrop"] = {"type": "rectangle",
                              "to_world": T().translate([0.0, self.backdrop_distance_m, 0.5]).rotate([1, 0, 0], 90)
                              .scale([1.0, 0.5, 1.0]),
                              "bsdf": {"type": "diffuse", "reflectance": texture}}
        return shapes
