"""The Mitsuba scene of a description: meshes, media, dielectrics, studio, lights and camera."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.optics import SpectralOptics
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS
from scatterlab.render.scenes.building import dielectric, homogeneous_medium, orbit, white_radiance
from scatterlab.render.scenes.liquid_glass.optics import SceneOptics, scene_optics
from scatterlab.render.scenes.liquid_glass.profile import TABLE_GAP_M, glass_geometry
from scatterlab.render.scenes.liquid_glass.schema import CameraSpec, LiquidGlassScene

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
               pixel_filter: str = "gaussian", integrator_properties: Mapping[str, Any] | None = None) -> dict:
    """The Mitsuba scene dictionary (meshes and media already instantiated; ScatterLab's plugins registered).

    ``integrator_properties`` are added to the integrator's (e.g. ``{"rr_weight": 1.0}`` for ``volpath_mnee``;
    each plugin's docstring lists its own); the plugin validates them when the scene is loaded."""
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
        "glass_liquid": mitsuba_mesh(meshes["glass_liquid"], "glass_liquid",
                                    bsdf=dielectric(mi, optics.glass_eta, optics.liquid_eta),
                                    interior=glass_medium, exterior=liquid_medium, offset_m=lift),
        "liquid_air": mitsuba_mesh(meshes["liquid_air"], "liquid_air", bsdf=dielectric(mi, optics.liquid_eta, 1.0),
                                  interior=liquid_medium, offset_m=lift),
    }
    studio, light, camera = description.studio, description.light, description.camera
    centre = np.array([0.0, 0.0, 0.5 * description.glass.height_m])
    light_position = orbit(centre, light.distance_m, light.elevation_deg, light.azimuth_deg)
    lights: dict[str, Any] = {}
    if light.radiance > 0:  # a dark panel would still shadow the environment: none at all
        lights["light"] = {"type": "rectangle",
                           "to_world": T().look_at(origin=light_position.tolist(), target=centre.tolist(), up=[0, 0, 1])
                           .scale([0.5 * light.width_m, 0.5 * light.height_m, 1.0]),
                           "emitter": {"type": "area", "radiance": white_radiance(light.radiance)}}
    environment = description.environment.emitter_dict(mi)
    if environment is not None:
        lights["environment"] = environment
    if not lights:
        raise ScatterLabError("the scene has no light: give light.radiance > 0, an environment.file or "
                              "environment.radiance > 0")
    return {
        "type": "scene",
        "integrator": {**(integrator_properties or {}), "type": integrator, "max_depth": int(max_depth)},
        "sensor": _sensor_dict(camera, width, height, pixel_filter),
        **studio.shape_dicts(mi),
        **lights,
        **shapes,
    }


#: Where the liquid medium's parameters live in ``mi.traverse(scene)`` (shared by both liquid shapes).
LIQUID_MEDIUM = "glass_liquid.exterior_medium"
LIQUID_INTERFACES = ("glass_liquid", "liquid_air")


def load_scene(description: LiquidGlassScene, *, width: int = 400, height: int = 300, optics: SceneOptics | None = None,
               integrator: str = DEFAULT_INTEGRATOR, max_depth: int = 256, variant: str | None = None,
               pixel_filter: str = "gaussian", integrator_properties: Mapping[str, Any] | None = None) -> Any:
    """Build the Mitsuba scene for ``description`` (optics from the models unless given; ``integrator_properties``
    as in :func:`scene_dict`)."""
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.plugins import load_error

    mi = mitsuba(variant)
    optics = optics or scene_optics(description)
    spec = scene_dict(description, optics, width=width, height=height, integrator=integrator, max_depth=max_depth,
                      variant=variant, pixel_filter=pixel_filter, integrator_properties=integrator_properties)
    try:
        return mi.load_dict(spec)
    except RuntimeError as exc:  # e.g. an integrator property its plugin refuses
        raise load_error(exc) from None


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
