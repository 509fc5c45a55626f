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

``glass_air``     outer wall, base, rim and the inner wall above the liquid (glass | air);
``glass_liquid``  inner wall below the fill line and the inner bottom (glass | liquid);
``liquid_air``    the free surface of the liquid (liquid | air).

``glass_air + glass_liquid`` bound the glass and ``glass_liquid (flipped) + liquid_air`` bound
the liquid; both are closed and oriented outwards.

One module per job: :mod:`~scatterlab.render.scenes.liquid_glass.schema` (the description and its JSON), :mod:`~scatterlab.render.scenes.liquid_glass.optics` (the models'
optics), :mod:`~scatterlab.render.scenes.liquid_glass.profile` (the meshes), :mod:`~scatterlab.render.scenes.liquid_glass.mitsuba_scene` (the Mitsuba scene), :mod:`~scatterlab.render.scenes.liquid_glass.updates`
(in-place changes), :mod:`~scatterlab.render.scenes.liquid_glass.kind` (the scene contract), :mod:`~scatterlab.render.scenes.liquid_glass.mask` (the liquid's pixels). The
names below are the package's API.
"""

from scatterlab.render.scenes.liquid_glass.mask import liquid_mask
from scatterlab.render.scenes.liquid_glass.mitsuba_scene import (LIQUID_INTERFACES, LIQUID_MEDIUM, PIXEL_FILTERS,
                                                                 camera_transform, load_scene, scene_dict)
from scatterlab.render.scenes.liquid_glass.optics import SceneOptics, scene_optics
from scatterlab.render.scenes.liquid_glass.profile import TABLE_GAP_M, glass_geometry
from scatterlab.render.scenes.liquid_glass.schema import DEFAULT_LIQUID, CameraSpec, GlassSpec, LightSpec, LiquidGlassScene, LiquidSpec
from scatterlab.render.scenes.specs import EnvironmentSpec, StudioSpec
from scatterlab.render.scenes.specs import CHECKER_DARK_ALBEDO
from scatterlab.render.scenes.liquid_glass.updates import (ETA_TOLERANCE, GLASS_MEDIUM, set_differentiable_medium,
                                                           update_camera, update_glass_absorption, update_liquid)

__all__ = [
    "CHECKER_DARK_ALBEDO", "DEFAULT_LIQUID", "ETA_TOLERANCE", "GLASS_MEDIUM", "LIQUID_INTERFACES", "LIQUID_MEDIUM", "PIXEL_FILTERS",
    "TABLE_GAP_M", "CameraSpec", "EnvironmentSpec", "GlassSpec", "LightSpec", "LiquidGlassScene", "LiquidSpec", "SceneOptics", "StudioSpec", "camera_transform", "glass_geometry", "liquid_mask", "load_scene",
    "scene_dict", "scene_optics", "set_differentiable_medium", "update_camera", "update_glass_absorption",
    "update_liquid",
]
