"""A drinking glass of any liquid on a white table (thesis paper I, §4: cloudy apple juice).

The liquid is any registered liquid or recipe (:mod:`scatterlab.materials`): scene JSON says
``"liquid": {"model": "milk", "fat_percent": 1.5, "fill_height_m": 0.07}``; files written
before liquids were generic (``"juice": {...}``) still load as the apple juice.

The set-up of the thesis' reference photograph: the glass on a white tabletop in front
of a white backdrop, lit by a large diffuse light at 45°, seen through a 50 mm lens.
All lengths are metres; z is up, the glass stands on the table at the origin and the
camera looks along +y at azimuth 0.

Mitsuba has no medium stack, so the three kinds of interface are separate shapes that
share their boundary curves (no coincident surfaces):

``glass_air``   outer wall, base, rim and the inner wall above the juice (glass | air);
``glass_juice`` inner wall below the fill line and the inner bottom (glass | liquid);
``juice_air``   the free surface of the liquid (liquid | air).

``glass_air + glass_juice`` bound the glass and ``glass_juice (flipped) + juice_air`` bound
the liquid; both are closed and oriented outwards. (The shape names are kept from the juice
scene: saved Mitsuba parameter paths and the tests refer to them.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from scatterlab._validate import check_fields, finite_in_range
from scatterlab.color import THESIS_WAVELENGTHS_NM, spectrum_to_rgb
from scatterlab.errors import ScatterLabError
from scatterlab.geometry import TriangleMesh, revolve
from scatterlab.materials import get_liquid
from scatterlab.optics import CROWN_GLASS_SIGMA_A_PER_M, RGBOptics, SpectralOptics, nk5_index
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS
from scatterlab.render.scenes.building import (dielectric, environment_map, homogeneous_medium, medium_values, orbit,
                                               spectral_medium_values, white_radiance)

#: Gap between the glass base and the tabletop, so the two never coincide.
TABLE_GAP_M = 2e-4

#: Albedo of the checkerboard backdrop's dark squares (the light ones have the backdrop albedo).
CHECKER_DARK_ALBEDO = 0.05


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
        complete = get_liquid(self.model).validate(dict(self.values), "liquid")
        object.__setattr__(self, "values", tuple(complete.items()))

    @property
    def parameters(self) -> dict[str, float | bool]:
        return dict(self.values)

    def liquid(self):
        """The liquid model (:class:`~scatterlab.materials.LiquidModel`)."""
        return get_liquid(self.model)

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
    def from_calibration(cls, K: np.ndarray, R: np.ndarray, t: np.ndarray, width: int, height: int, *,
                         sensor_width_mm: float = 36.0) -> CameraSpec:
        """The camera of a calibration x = K [R | t] X (world → camera, x right, y down, z forward; pixel
        centres at integers) for an image of ``width`` × ``height``; square pixels, no skew."""
        K, R, t = (np.asarray(v, dtype=float) for v in (K, R, t))
        if K.shape != (3, 3) or R.shape != (3, 3) or t.shape != (3,):
            raise ScatterLabError("a calibration needs K and R as 3 × 3 matrices and t as three numbers")
        if abs(K[0, 0] - K[1, 1]) > 1e-3 * K[0, 0] or abs(K[0, 1]) > 1e-9 * K[0, 0]:
            raise ScatterLabError("ScatterLab's cameras have square pixels and no skew (K[0,0] = K[1,1], K[0,1] = 0)")
        position = -R.T @ t
        forward, down = R[2], R[1]
        offset = ((K[0, 2] - (width - 1) / 2) / width, (K[1, 2] - (height - 1) / 2) / height)
        return cls(focal_length_mm=float(K[0, 0] * sensor_width_mm / width), sensor_width_mm=sensor_width_mm,
                   pose="look_at", position_m=tuple(position.tolist()), look_at_m=tuple((position + forward).tolist()),
                   up=tuple((-down).tolist()), principal_offset=(float(offset[0]), float(offset[1])))

    @property
    def horizontal_fov_deg(self) -> float:
        return math.degrees(2 * math.atan(self.sensor_width_mm / (2 * self.focal_length_mm)))


@dataclass(frozen=True)
class StudioSpec:
    """White tabletop and a vertical backdrop behind the glass (plain or a checkerboard)."""

    table_albedo: float = 0.8
    backdrop_albedo: float = 0.8
    backdrop_distance_m: float = 0.25
    backdrop_pattern: Literal["plain", "checkerboard"] = "plain"
    checker_size_m: float = 0.01

    def __post_init__(self) -> None:
        check_fields(self, "studio", {
            "table_albedo": (0.0, 1.0), "backdrop_albedo": (0.0, 1.0), "backdrop_distance_m": (0.05, 10.0, "m"),
            "checker_size_m": (1e-4, 1.0, "m"),
        })


@dataclass(frozen=True)
class EnvironmentSpec:
    """Light from all around: a latitude–longitude EXR (z up; e.g. a mirror probe unwrapped by
    ``scatterlab capture probe`` with a pose), its radiance scale, and a turn about the vertical."""

    file: str = ""
    scale: float = 1.0
    rotation_deg: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "environment", {"scale": (0.0, 1e6), "rotation_deg": (-360.0, 360.0, "°")})
        if self.file and not Path(self.file).is_file():
            raise ScatterLabError(f"environment.file {self.file} does not exist")


@dataclass(frozen=True)
class LiquidGlassScene:
    """Everything that defines the juice-glass scene; saved and loaded as JSON."""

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


@dataclass(frozen=True)
class SceneOptics:
    """What the renderer needs of the materials, in the linear working RGB space."""

    glass_eta: float
    glass_sigma_a_per_m: tuple[float, float, float]
    liquid: RGBOptics
    #: The liquid's spectra, which a spectral variant's medium takes directly (``liquid`` is their band average).
    liquid_spectral: SpectralOptics | None = None

    @property
    def liquid_eta(self) -> float:
        return float(np.mean(self.liquid.eta))

    @property
    def liquid_g(self) -> float:
        return float(np.mean(self.liquid.g))


def scene_optics(description: LiquidGlassScene) -> SceneOptics:
    """Glass and liquid optics from the models (Mie theory for the liquid, N-K5 for the glass).

    Mitsuba's RGB dielectrics and Henyey–Greenstein phase functions take one real value,
    so the index of refraction and g are the means of their R, G, B band averages
    (their spread is below 0.01 for juice; milk's g spreads by 0.03); in spectral variants too.
    """
    spec = description.liquid
    spectral = spec.liquid().optics(THESIS_WAVELENGTHS_NM, **spec.parameters)
    glass_eta = float(np.mean(spectrum_to_rgb(nk5_index(THESIS_WAVELENGTHS_NM), THESIS_WAVELENGTHS_NM, "index")))
    sigma_a = tuple(float(s * description.glass.absorption_scale) for s in CROWN_GLASS_SIGMA_A_PER_M)
    return SceneOptics(glass_eta, sigma_a, spectral.to_rgb(), spectral)


def _arc(centre: tuple[float, float], radius: float, start_deg: float, stop_deg: float, count: int) -> np.ndarray:
    angles = np.radians(np.linspace(start_deg, stop_deg, count))
    return np.stack([centre[0] + radius * np.cos(angles), centre[1] + radius * np.sin(angles)], axis=1)


def glass_geometry(glass: GlassSpec, fill_height_m: float) -> dict[str, TriangleMesh]:
    """The three interface meshes, in metres, the glass base at z = 0."""
    h, w, base = glass.height_m, glass.wall_thickness_m, glass.base_thickness_m
    r_top, r_bottom = glass.outer_radius(h), glass.outer_radius(0.0)
    rim = _arc((r_top - w / 2, h), w / 2, 0.0, 180.0, 9)  # half-round rim from outside to inside
    fill_ring = (glass.inner_radius(fill_height_m), fill_height_m)
    inner_bottom_ring = (glass.inner_radius(base), base)
    outside = [
        np.array([[0.0, 0.0], [r_bottom, 0.0]]),  # underside of the base
        np.vstack([[[r_bottom, 0.0]], rim, [fill_ring]]),  # outer wall, rim, inner wall above the juice
    ]
    wetted = [
        np.array([fill_ring, inner_bottom_ring]),  # inner wall below the fill line
        np.array([inner_bottom_ring, [0.0, base]]),  # inner bottom
    ]
    surface = [np.array([fill_ring, [0.0, fill_height_m]])]  # juice top, facing up
    return {
        "glass_air": revolve(outside, glass.segments),
        "glass_juice": revolve(wetted, glass.segments),
        "juice_air": revolve(surface, glass.segments),
    }


def _sensor_dict(camera: CameraSpec, width: int, height: int, pixel_filter: str = "gaussian") -> dict:
    """The perspective camera with its film (Mitsuba dictionary)."""
    return {
        "type": "perspective",
        "fov": camera.horizontal_fov_deg,
        "fov_axis": "x",
        "principal_point_offset_x": -float(camera.principal_offset[0]),  # Mitsuba's offsets point the other way
        "principal_point_offset_y": -float(camera.principal_offset[1]),
        "near_clip": 1e-3,
        "to_world": camera_transform(camera),
        "film": {"type": "hdrfilm", "width": int(width), "height": int(height), "pixel_format": "rgb",
                 "rfilter": {"type": pixel_filter}},
        "sampler": {"type": "independent", "sample_count": 4},
    }


#: Reconstruction filters: ``gaussian`` for pictures; ``box`` where every pixel must be an unbiased
#: mean of its own samples (a filter spanning pixels makes each a ratio of weighted sums, biased by
#: O(1/spp) at edges — which moves analysis-by-synthesis fits between sample counts).
PIXEL_FILTERS = ("gaussian", "box")


def scene_dict(description: LiquidGlassScene, optics: SceneOptics, *, width: int, height: int,
               integrator: str = DEFAULT_INTEGRATOR, max_depth: int = 256, variant: str | None = None,
               pixel_filter: str = "gaussian") -> dict:
    """The Mitsuba scene dictionary (meshes and media already instantiated; ScatterLab's plugins registered)."""
    from scatterlab.render.plugins import register
    from scatterlab.render.shapes import mitsuba_mesh

    if integrator not in INTEGRATORS:
        raise ScatterLabError(f"unknown integrator {integrator!r}; choose one of {', '.join(INTEGRATORS)}")
    if pixel_filter not in PIXEL_FILTERS:
        raise ScatterLabError(f"unknown pixel filter {pixel_filter!r}; choose one of {', '.join(PIXEL_FILTERS)}")
    mi = register(variant)
    T = mi.ScalarTransform4f
    glass_medium = homogeneous_medium(mi, np.zeros(3), np.asarray(optics.glass_sigma_a_per_m), 0.0)
    liquid_medium = _liquid_medium(mi, optics)
    meshes = glass_geometry(description.glass, description.liquid.fill_height_m)
    lift = (0.0, 0.0, TABLE_GAP_M)
    shapes = {
        "glass_air": mitsuba_mesh(meshes["glass_air"], "glass_air", bsdf=dielectric(mi, optics.glass_eta, 1.0),
                                  interior=glass_medium, offset_m=lift),
        "glass_juice": mitsuba_mesh(meshes["glass_juice"], "glass_juice",
                                    bsdf=dielectric(mi, optics.glass_eta, optics.liquid_eta),
                                    interior=glass_medium, exterior=liquid_medium, offset_m=lift),
        "juice_air": mitsuba_mesh(meshes["juice_air"], "juice_air", bsdf=dielectric(mi, optics.liquid_eta, 1.0),
                                  interior=liquid_medium, offset_m=lift),
    }
    studio, light, camera = description.studio, description.light, description.camera
    backdrop_texture: dict = {"type": "rgb", "value": [studio.backdrop_albedo] * 3}
    if studio.backdrop_pattern == "checkerboard":
        periods = 1.0 / studio.checker_size_m  # the 2 m × 1 m backdrop holds 2/(2c) × 1/(2c) periods
        backdrop_texture = {"type": "checkerboard", "color0": {"type": "rgb", "value": [studio.backdrop_albedo] * 3},
                            "color1": {"type": "rgb", "value": [CHECKER_DARK_ALBEDO] * 3},
                            "to_uv": T().scale([periods, 0.5 * periods, 1.0])}
    centre = np.array([0.0, 0.0, 0.5 * description.glass.height_m])
    light_position = orbit(centre, light.distance_m, light.elevation_deg, light.azimuth_deg)
    lights: dict[str, Any] = {}
    if light.radiance > 0:  # a dark panel would still shadow the environment: none at all
        lights["light"] = {"type": "rectangle",
                           "to_world": T().look_at(origin=light_position.tolist(), target=centre.tolist(), up=[0, 0, 1])
                           .scale([0.5 * light.width_m, 0.5 * light.height_m, 1.0]),
                           "emitter": {"type": "area", "radiance": white_radiance(light.radiance)}}
    environment = description.environment
    if environment.file:
        lights["environment"] = environment_map(mi, environment.file, environment.scale, environment.rotation_deg)
    if not lights:
        raise ScatterLabError("the scene has no light: give light.radiance > 0 or an environment.file")
    return {
        "type": "scene",
        "integrator": {"type": integrator, "max_depth": int(max_depth)},
        "sensor": _sensor_dict(camera, width, height, pixel_filter),
        "table": {"type": "rectangle", "to_world": T().scale([1.0, 1.0, 1.0]),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [studio.table_albedo] * 3}}},
        "backdrop": {"type": "rectangle",
                     "to_world": T().translate([0.0, studio.backdrop_distance_m, 0.5]).rotate([1, 0, 0], 90).scale([1.0, 0.5, 1.0]),
                     "bsdf": {"type": "diffuse", "reflectance": backdrop_texture}},
        **lights,
        **shapes,
    }


#: Where the liquid medium's parameters live in ``mi.traverse(scene)`` (shared by both liquid shapes).
LIQUID_MEDIUM = "glass_juice.exterior_medium"
LIQUID_INTERFACES = ("glass_juice", "juice_air")


def load_scene(description: LiquidGlassScene, *, width: int = 400, height: int = 300, optics: SceneOptics | None = None,
               integrator: str = DEFAULT_INTEGRATOR, max_depth: int = 256, variant: str | None = None,
               pixel_filter: str = "gaussian") -> Any:
    """Build the Mitsuba scene for ``description`` (optics from the models unless given)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba(variant)
    optics = optics or scene_optics(description)
    return mi.load_dict(scene_dict(description, optics, width=width, height=height,
                                   integrator=integrator, max_depth=max_depth, variant=variant,
                                   pixel_filter=pixel_filter))


def _opaque(mi, value):
    """A Dr.Jit value the kernels read from memory: changing it later does not recompile them."""
    import drjit as dr

    if np.ndim(value):
        colour = mi.Color3f(*(float(v) for v in value))
        dr.make_opaque(colour)
        return colour
    return dr.opaque(mi.Float, float(value))


#: Mitsuba keeps a dielectric's η as a compile-time scalar: re-set it (one recompilation)
#: only when it moves by more than this (a 0.1 % change of reflectance): 10 g/l of particles
#: shift the juice's η by ~1e-3, the soluble-solids slider by 1.6e-3 per g/dl.
ETA_TOLERANCE = 2e-3


def _liquid_medium(mi, optics: SceneOptics):
    """The liquid's medium: its spectra in a spectral variant, its band averages in RGB."""
    from scatterlab.render.backend import is_spectral

    if not is_spectral():
        return homogeneous_medium(mi, optics.liquid.sigma_s_per_m, optics.liquid.sigma_a_per_m, optics.liquid_g)
    spectral = _spectra(optics.liquid_spectral)
    return homogeneous_medium(mi, spectral.sigma_s_per_m, spectral.sigma_a_per_m, optics.liquid_g,
                              wavelength_nm=spectral.wavelength_nm)


def _spectra(spectral: SpectralOptics | None) -> SpectralOptics:
    """The liquid's spectra, which a spectral variant's scene needs (to load it, and to update it)."""
    if spectral is None:
        raise ScatterLabError("a spectral variant renders the liquid's spectra; these optics carry RGB values only")
    return spectral


def _set_spectral_medium(mi, params, prefix: str, spectral: SpectralOptics) -> None:
    """σt and albedo spectra in place, against the loaded ``scale`` as :func:`_set_medium` does."""
    _, sigma_t, albedo, own_scale = spectral_medium_values(spectral.wavelength_nm, spectral.sigma_s_per_m,
                                                           spectral.sigma_a_per_m)
    import drjit as dr

    if len(sigma_t) != dr.width(params[f"{prefix}.sigma_t.value.values"]):
        raise ScatterLabError("the liquid's spectra changed wavelength grid: load the scene again")
    params[f"{prefix}.sigma_t.value.values"] = mi.Float(sigma_t * own_scale / float(params[f"{prefix}.scale"]))
    params[f"{prefix}.albedo.value.values"] = mi.Float(albedo)


def _set_medium(mi, params, prefix: str, sigma_s, sigma_a) -> None:
    """σt and albedo as opaque colours; the medium's ``scale`` (a compile-time scalar) stays as loaded."""
    normalised, albedo, own_scale = medium_values(sigma_s, sigma_a)
    loaded_scale = float(params[f"{prefix}.scale"])
    params[f"{prefix}.sigma_t.value.value"] = _opaque(mi, np.asarray(normalised) * own_scale / loaded_scale)
    params[f"{prefix}.albedo.value.value"] = _opaque(mi, albedo)


def set_differentiable_medium(params, prefix: str, sigma_s, sigma_a) -> None:
    """σt and albedo from Dr.Jit colours (which may carry gradients), against the loaded ``scale``
    as in :func:`_set_medium`; the caller calls ``params.update()``."""
    import drjit as dr

    sigma_t = sigma_s + sigma_a
    params[f"{prefix}.sigma_t.value.value"] = sigma_t / float(params[f"{prefix}.scale"])
    params[f"{prefix}.albedo.value.value"] = dr.select(sigma_t > 0, sigma_s / sigma_t, 0.0)


def update_liquid(scene: Any, liquid: RGBOptics, *, spectral: SpectralOptics | None = None,
                  eta_tolerance: float = ETA_TOLERANCE) -> None:
    """Change the liquid's optics in a loaded scene in place (any liquid: the medium is the same
    Mitsuba object): no rebuild, and no kernel recompilation unless the index of refraction moves
    by more than ``eta_tolerance``. A spectral variant's scene takes the ``spectral`` optics."""
    from scatterlab.render.backend import is_spectral, mitsuba

    mi = mitsuba()
    params = mi.traverse(scene)
    if is_spectral():
        _set_spectral_medium(mi, params, LIQUID_MEDIUM, _spectra(spectral))
    else:
        _set_medium(mi, params, LIQUID_MEDIUM, liquid.sigma_s_per_m, liquid.sigma_a_per_m)
    params[f"{LIQUID_MEDIUM}.phase_function.g"] = _opaque(mi, float(np.mean(liquid.g)))
    eta = float(np.mean(liquid.eta))
    if abs(float(params["juice_air.bsdf.eta"]) - eta) > eta_tolerance:
        params["glass_juice.bsdf.eta"] = float(params["glass_air.bsdf.eta"]) / eta
        params["juice_air.bsdf.eta"] = eta
    params.update()


class LiquidScenes:
    """Loaded glass scenes by structure (everything but the liquid's parameter values), each rendering a
    function of its description alone — not of the descriptions rendered before.

    A loaded scene keeps values from its loading (the medium's ``scale``; η while it moves less
    than ``ETA_TOLERANCE``), so each structure is loaded with the liquid's *default* parameters
    and every description updates it, η snapped to the loaded value within the tolerance and set
    exactly otherwise. Sweeps on any number of workers and fits in or out of process therefore
    give the same images for the same seeds.
    """

    def __init__(self) -> None:
        self._scenes: dict[str, tuple[Any, float]] = {}

    @property
    def loaded(self) -> int:
        return len(self._scenes)

    def scene(self, description: LiquidGlassScene, *, width: int, height: int, integrator: str = DEFAULT_INTEGRATOR,
              max_depth: int = 256, pixel_filter: str = "gaussian") -> Any:
        """The loaded scene of the description's structure, its liquid set to the description's."""
        import json

        from scatterlab.render.scenes.description import to_dict

        spec = description.liquid
        canonical = replace(description, liquid=LiquidSpec(spec.model, (), spec.fill_height_m))
        structure = json.dumps([to_dict(canonical), width, height, integrator, max_depth, pixel_filter], sort_keys=True)
        if structure not in self._scenes:
            loaded_eta = float(np.mean(scene_optics(canonical).liquid.eta))
            self._scenes[structure] = (load_scene(canonical, width=width, height=height, integrator=integrator,
                                                  max_depth=max_depth, pixel_filter=pixel_filter), loaded_eta)
        scene, loaded_eta = self._scenes[structure]
        liquid = scene_optics(description).liquid
        eta = float(np.mean(liquid.eta))
        snapped = loaded_eta if abs(eta - loaded_eta) <= ETA_TOLERANCE else eta
        update_liquid(scene, replace(liquid, eta=np.full_like(liquid.eta, snapped)), eta_tolerance=0.0)
        return scene


GLASS_MEDIUM = "glass_air.interior_medium"


def update_glass_absorption(scene: Any, sigma_a_per_m: tuple[float, float, float]) -> None:
    """Change the glass's RGB absorption coefficient (m⁻¹) in a loaded scene, in place."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    params = mi.traverse(scene)
    _set_medium(mi, params, GLASS_MEDIUM, np.zeros(3), np.asarray(sigma_a_per_m, float))
    params.update()


def camera_transform(camera: CameraSpec) -> Any:
    """The sensor's to_world for a camera description (orbiting the target)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    if camera.pose == "look_at":
        return mi.ScalarTransform4f().look_at(origin=list(camera.position_m), target=list(camera.look_at_m),
                                              up=list(camera.up))
    target = np.array([0.0, 0.0, camera.target_height_m])
    eye = orbit(target, camera.distance_m, camera.elevation_deg, camera.azimuth_deg)
    return mi.ScalarTransform4f().look_at(origin=eye.tolist(), target=target.tolist(), up=[0, 0, 1])


def update_camera(scene: Any, camera: CameraSpec) -> None:
    """Move the camera of a loaded scene (same kernels)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    params = mi.traverse(scene)
    params["sensor.to_world"] = mi.AffineTransform4f(camera_transform(camera).matrix)
    params.update()


def liquid_mask(description: LiquidGlassScene, *, width: int, height: int) -> np.ndarray:
    """Pixels whose straight camera ray passes through the liquid (refraction ignored), (H, W) bool."""
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.shapes import mitsuba_mesh

    mi = mitsuba()
    import drjit as dr

    meshes = glass_geometry(description.glass, description.liquid.fill_height_m)
    probe = mi.load_dict({
        "type": "scene", "sensor": _sensor_dict(description.camera, width, height),
        **{name: mitsuba_mesh(meshes[name], name, bsdf=mi.load_dict({"type": "null"}), offset_m=(0.0, 0.0, TABLE_GAP_M))
           for name in LIQUID_INTERFACES},
    })
    sensor = probe.sensors()[0]
    y, x = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    uv = mi.Point2f(((x.ravel() + 0.5) / width).astype(np.float32), ((y.ravel() + 0.5) / height).astype(np.float32))
    rays, _ = sensor.sample_ray(0.0, 0.5, uv, mi.Point2f(0.5, 0.5))
    hit = probe.ray_intersect_preliminary(rays).is_valid()
    return np.asarray(dr.detach(hit), dtype=bool).reshape(height, width)
