"""What the page may change, validated: appearance parameters and the orbiting camera."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import ClassVar

from scatterlab._validate import check_fields
from scatterlab.errors import ScatterLabError
from scatterlab.render.scenes.juice_glass import JuiceGlassScene


class EditableState:
    """Frozen dataclass fields the page may change: numbers within ``RANGES``, names within ``CHOICES``."""

    RANGES: ClassVar[dict[str, tuple]] = {}
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {}
    #: The field the mouse wheel changes (the camera's distance).
    DISTANCE: ClassVar[str] = ""

    def __post_init__(self) -> None:
        check_fields(self, "view", self.RANGES)
        for name, allowed in self.CHOICES.items():
            if getattr(self, name) not in allowed:
                raise ScatterLabError(f"{name} must be one of {', '.join(allowed)}, got {getattr(self, name)!r}")

    def updated(self, changes: object):
        """A copy with ``changes`` (a JSON object of field → value) applied and validated."""
        if not isinstance(changes, dict):
            raise ScatterLabError("state changes must be a JSON object")
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ScatterLabError(f"unknown parameter(s) {', '.join(unknown)}; allowed: {', '.join(sorted(names))}")
        values = {}
        for key, value in changes.items():
            if key in self.CHOICES:
                if not isinstance(value, str):
                    raise ScatterLabError(f"{key} must be a name, got {value!r}")
                values[key] = value
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScatterLabError(f"{key} must be a number, got {value!r}")
            else:
                values[key] = float(value)
        return replace(self, **values)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def describe(cls) -> dict:
        """What the page needs to build its controls: ranges, choices and the wheel's field."""
        return {"ranges": {k: list(v[:2]) for k, v in cls.RANGES.items()},
                "choices": {k: list(v) for k, v in cls.CHOICES.items()}, "distance_field": cls.DISTANCE}


RANGES = {
    "concentration": (0.0, 100.0, "g/l"), "storage_days": (4.0, 27.0, "days"), "soluble_solids": (0.0, 40.0, "g/dl"),
    "glass_absorption_scale": (0.0, 1000.0), "azimuth_deg": (-360.0, 360.0, "°"), "elevation_deg": (-30.0, 89.0, "°"),
    "distance_m": (0.1, 3.0, "m"),
}


@dataclass(frozen=True)
class ViewState(EditableState):
    """Slider and camera values of the juice glass; ranges are checked on construction."""

    concentration: float = 0.8
    storage_days: float = 4.0
    soluble_solids: float = 11.25
    glass_absorption_scale: float = 8.0
    azimuth_deg: float = 0.0
    elevation_deg: float = 10.0
    distance_m: float = 0.38

    RANGES: ClassVar[dict[str, tuple]] = RANGES
    DISTANCE: ClassVar[str] = "distance_m"

    @classmethod
    def from_scene(cls, scene: JuiceGlassScene) -> ViewState:
        return cls(scene.juice.concentration_g_per_l, scene.juice.storage_days, scene.juice.soluble_solids_g_per_dl,
                   scene.glass.absorption_scale, scene.camera.azimuth_deg, scene.camera.elevation_deg,
                   scene.camera.distance_m)

    def apply(self, scene: JuiceGlassScene) -> JuiceGlassScene:
        """The scene description with these values."""
        return replace(
            scene.with_juice(concentration_g_per_l=self.concentration, storage_days=self.storage_days,
                             soluble_solids_g_per_dl=self.soluble_solids),
            glass=replace(scene.glass, absorption_scale=self.glass_absorption_scale),
            camera=replace(scene.camera, azimuth_deg=self.azimuth_deg, elevation_deg=self.elevation_deg,
                           distance_m=self.distance_m),
        )
