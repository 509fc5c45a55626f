"""The glass scene's description: the glass, the liquid in it, light, camera, studio and environment;
validated, saved and loaded as JSON. Files written before liquids were generic (``"juice": {...}``)
load as the apple juice."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from scatterlab._validate import check_fields, finite_in_range
from scatterlab.errors import ScatterLabError
from scatterlab.geometry.camera import PinholeCamera
from scatterlab.materials import get_liquid
from scatterlab.render.scenes.specs import EnvironmentSpec, StudioSpec


@dataclass(frozen=True)
class GlassSpec:
    """A tapered tumbler: straight conical wall, rounded rim, flat thick base."""

    outer_radius_top_m: float = 0.035
    outer_radius_bottom_m: float = 0.031
    height_m: float = 0.10
    wall_thickness_m: float = 0.002
    base_thickness_m: float = 0.008
    absorption_scale: float = 8.0
    segments: int = 192

    def __post_init__(self) -> None:
        narrowest = min(finite_in_range("glass.outer_radius_top_m", self.outer_radius_top_m, 0.005, 0.5, unit="m"),
                        finite_in_range("glass.outer_radius_bottom_m", self.outer_radius_bottom_m, 0.005, 0.5, unit="m"))
        height = finite_in_range("glass.height_m", self.height_m, 0.01, 1.0, unit="m")
        check_fields(self, "glass", {
            "wall_thickness_m": (2e-4, 0.5 * narrowest, "m"),
            "base_thickness_m": (5e-4, 0.5 * height, "m"),
            "absorption_scale": (0.0, 1e4),
        })
        if not isinstance(self.segments, int) or not 8 <= self.segments <= 4096:
            raise ScatterLabError(f"glass.segments must be an integer in [8, 4096], got {self.segments!r}")

    def outer_radius(self, z: float) -> float:
        t = z / self.height_m
        return (1 - t) * self.outer_radius_bottom_m + t * self.outer_radius_top_m

    def inner_radius(self, z: float) -> float:
        return self.outer_radius(z) - self.wall_thickness_m


@dataclass(frozen=True)
class LiquidSpec:
    """Which liquid fills the glass (a registered name or a recipe file), its parameter values, and how full it is.

    ``values`` holds every parameter of the liquid (validated, defaults filled in) as (key, value) pairs.
    """

    model: str = "juice"
    values: tuple[tuple[str, float | bool], ...] = ()
    fill_height_m: float = 0.07

    def __post_init__(self) -> None:
        liquid = get_liquid(self.model)  # looked up once: every later use asks the spec
        object.__setattr__(self, "_liquid", liquid)
        object.__setattr__(self, "values", tuple(liquid.validate(dict(self.values), "liquid").items()))

    def __reduce__(self):
        """Pickled as its fields (a recipe's model holds functions that do not pickle): the model is looked
        up again where it is unpickled."""
        return (type(self), (self.model, self.values, self.fill_height_m))

    @property
    def parameters(self) -> dict[str, float | bool]:
        return dict(self.values)

    def liquid(self):
        """The liquid model (:class:`~scatterlab.materials.LiquidModel`)."""
        return self._liquid

    def with_values(self, **changes) -> LiquidSpec:
        """A copy with some parameter values changed (keys or CLI names; validated)."""
        return replace(self, values=tuple({**self.parameters, **changes}.items()))

    def to_json(self) -> dict:
        return {"model": self.model, **self.parameters, "fill_height_m": self.fill_height_m}

    @classmethod
    def from_json(cls, data: Any, where: str) -> LiquidSpec:
        if not isinstance(data, dict):
            raise ScatterLabError(f"{where} must be a JSON object, got {type(data).__name__}")
        values = dict(data)
        model = values.pop("model", "juice")
        if not isinstance(model, str):
            raise ScatterLabError(f"{where}.model must be a liquid name or a recipe .json file, got {model!r}")
        fill = values.pop("fill_height_m", cls.fill_height_m)
        if isinstance(fill, bool) or not isinstance(fill, (int, float)):
            raise ScatterLabError(f"{where}.fill_height_m must be a number, got {fill!r}")
        get_liquid(model).validate(values, where)  # errors name the scene file's key
        return cls(model, tuple(values.items()), float(fill))


#: The scene's default liquid: the thesis' reference juice (0.8 g/l, 4 days).
DEFAULT_LIQUID = LiquidSpec("juice", (("concentration_g_per_l", 0.8),))


@dataclass(frozen=True)
class LightSpec:
    """A one-sided rectangular diffuse emitter aimed at the glass."""

    width_m: float = 0.5
    height_m: float = 0.5
    distance_m: float = 0.7
    elevation_deg: float = 45.0
    azimuth_deg: float = -60.0
    radiance: float = 6.0

    def __post_init__(self) -> None:
        check_fields(self, "light", {
            "width_m": (1e-3, 10.0, "m"), "height_m": (1e-3, 10.0, "m"), "distance_m": (0.05, 100.0, "m"),
            "elevation_deg": (1.0, 90.0, "°"), "azimuth_deg": (-360.0, 360.0, "°"), "radiance": (0.0, 1e6),
        })


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera with the field of view of a lens on a 36 mm-wide sensor.

    ``pose="orbit"`` (default) places it by distance, elevation and azimuth around the target on
    the glass axis; ``pose="look_at"`` puts it at ``position_m`` looking at ``look_at_m`` with
    ``up`` — a calibrated camera (:meth:`from_calibration`). ``principal_offset`` shifts the
    principal point from the image centre by fractions of the width and height (x right, y down).
    """

    distance_m: float = 0.38
    elevation_deg: float = 10.0
    azimuth_deg: float = 0.0
    target_height_m: float = 0.05
    focal_length_mm: float = 50.0
    sensor_width_mm: float = 36.0
    pose: Literal["orbit", "look_at"] = "orbit"
    position_m: tuple[float, float, float] = (0.0, -0.38, 0.12)
    look_at_m: tuple[float, float, float] = (0.0, 0.0, 0.05)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    principal_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        check_fields(self, "camera", {
            "distance_m": (0.05, 100.0, "m"), "elevation_deg": (-30.0, 89.0, "°"), "azimuth_deg": (-360.0, 360.0, "°"),
            "target_height_m": (-1.0, 2.0, "m"), "focal_length_mm": (5.0, 1000.0, "mm"),
            "sensor_width_mm": (1.0, 100.0, "mm"),
        })
        if self.pose not in ("orbit", "look_at"):
            raise ScatterLabError(f"camera.pose must be 'orbit' or 'look_at', got {self.pose!r}")
        vectors = {name: np.asarray(getattr(self, name), float) for name in ("position_m", "look_at_m", "up")}
        if not all(v.shape == (3,) and np.all(np.isfinite(v)) for v in vectors.values()):
            raise ScatterLabError("camera.position_m, look_at_m and up must be three finite numbers each")
        forward = vectors["look_at_m"] - vectors["position_m"]
        if self.pose == "look_at" and (np.linalg.norm(forward) < 1e-6 or
                                       np.linalg.norm(np.cross(forward, vectors["up"])) < 1e-9 * np.linalg.norm(forward)):
            raise ScatterLabError("camera: look_at_m must differ from position_m and not lie along up")
        if len(self.principal_offset) != 2 or not all(abs(v) <= 0.5 for v in self.principal_offset):
            raise ScatterLabError("camera.principal_offset must be two fractions of the image in [−0.5, 0.5]")

    @classmethod
    def from_camera(cls, camera: PinholeCamera, *, sensor_width_mm: float = 36.0) -> CameraSpec:
        """The glass scene's camera of a calibrated :class:`~scatterlab.geometry.camera.PinholeCamera` (its image
        size given): its pose, its focal length on a ``sensor_width_mm`` sensor, its principal point."""
        if camera.width is None or camera.height is None:
            raise ScatterLabError("a scene camera needs the calibrated camera's image size")
        right, down, forward = camera.R
        position = np.asarray(camera.eye, float)
        offset = ((camera.principal_px[0] - camera.width / 2) / camera.width,
                  (camera.principal_px[1] - camera.height / 2) / camera.height)
        return cls(focal_length_mm=float(camera.focal_px * sensor_width_mm / camera.width), sensor_width_mm=sensor_width_mm,
                   pose="look_at", position_m=tuple(position.tolist()), look_at_m=tuple((position + forward).tolist()),
                   up=tuple((-down).tolist()), principal_offset=(float(offset[0]), float(offset[1])))

    @classmethod
    def from_calibration(cls, K: np.ndarray, R: np.ndarray, t: np.ndarray, width: int, height: int, *,
                         sensor_width_mm: float = 36.0) -> CameraSpec:
        """The camera of an OpenCV calibration x = K [R | t] X (pixel centres at integers) for an image of
        ``width`` × ``height`` (:meth:`from_camera` of :meth:`PinholeCamera.from_opencv
        <scatterlab.geometry.camera.PinholeCamera.from_opencv>`)."""
        return cls.from_camera(PinholeCamera.from_opencv(K, R, t, width, height), sensor_width_mm=sensor_width_mm)

    @property
    def horizontal_fov_deg(self) -> float:
        return math.degrees(2 * math.atan(self.sensor_width_mm / (2 * self.focal_length_mm)))


@dataclass(frozen=True)
class LiquidGlassScene:
    """Everything that defines the glass scene; saved and loaded as JSON."""

    glass: GlassSpec = field(default_factory=GlassSpec)
    liquid: LiquidSpec = DEFAULT_LIQUID
    light: LightSpec = field(default_factory=LightSpec)
    camera: CameraSpec = field(default_factory=CameraSpec)
    studio: StudioSpec = field(default_factory=StudioSpec)
    environment: EnvironmentSpec = field(default_factory=EnvironmentSpec)

    def __post_init__(self) -> None:
        finite_in_range("liquid.fill_height_m", self.liquid.fill_height_m,
                        self.glass.base_thickness_m + 1e-3, self.glass.height_m - 1e-3, unit="m")

    def with_liquid(self, **changes) -> LiquidGlassScene:
        """A copy with some liquid parameter values changed (validated)."""
        return replace(self, liquid=self.liquid.with_values(**changes))

    def with_liquid_model(self, model: str) -> LiquidGlassScene:
        """The glass filled with liquid ``model`` at its defaults, as full as before; itself if it holds it."""
        if model == self.liquid.model:
            return self
        return replace(self, liquid=LiquidSpec(model, (), self.liquid.fill_height_m))

    @classmethod
    def from_json(cls, data: Any, where: str) -> LiquidGlassScene:
        """The scene from JSON; a pre-liquid file's ``juice`` object is the apple juice's parameters
        (over the default juice, as such files were read before)."""
        from scatterlab.render.scenes.description import fields_from_dict

        if isinstance(data, dict) and "juice" in data:
            if "liquid" in data:
                raise ScatterLabError(f"{where}: give either liquid or (the older) juice, not both")
            data = {**{k: v for k, v in data.items() if k != "juice"},
                    "liquid": {**DEFAULT_LIQUID.to_json(), **(data["juice"] if isinstance(data["juice"], dict) else {})}}
        return fields_from_dict(cls, data, where)
