"""The glass as a scene kind of the contract (:mod:`scatterlab.render.scenes.contract`).

Its structure is everything but the liquid's parameter values. A loaded scene keeps values from its
loading (the medium's ``scale``; η while it moves less than ``ETA_TOLERANCE``), so each structure is
loaded with the liquid's *default* parameters and every description updates it, η snapped to the
loaded value within the tolerance and set exactly otherwise. Sweeps on any number of workers and fits
in or out of process therefore give the same images for the same seeds.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from typing import Any

import numpy as np

from scatterlab.render.scenes.contract import SceneKind
from scatterlab.render.scenes.liquid_glass.mitsuba_scene import load_scene
from scatterlab.render.scenes.liquid_glass.optics import scene_optics
from scatterlab.render.scenes.liquid_glass.schema import LiquidGlassScene, LiquidSpec
from scatterlab.render.scenes.liquid_glass.updates import ETA_TOLERANCE, update_liquid


def structure(description: LiquidGlassScene) -> LiquidGlassScene:
    """The description with the liquid's parameters at their defaults (the same liquid, as full)."""
    spec = description.liquid
    return replace(description, liquid=LiquidSpec(spec.model, (), spec.fill_height_m))


@lru_cache(maxsize=32)
def _loaded_eta(canonical: LiquidGlassScene) -> float:
    return float(np.mean(scene_optics(canonical).liquid.eta))


def update(scene: Any, description: LiquidGlassScene) -> None:
    """Set the liquid of a scene loaded from ``structure(description)`` to the description's."""
    loaded_eta = _loaded_eta(structure(description))
    liquid = scene_optics(description).liquid
    eta = float(np.mean(liquid.eta))
    snapped = loaded_eta if abs(eta - loaded_eta) <= ETA_TOLERANCE else eta
    update_liquid(scene, replace(liquid, eta=np.full_like(liquid.eta, snapped)), eta_tolerance=0.0)


def build(description: LiquidGlassScene, width: int, height: int, **options: Any) -> Any:
    """The contract's builder: :func:`~scatterlab.render.scenes.liquid_glass.load_scene`."""
    return load_scene(description, width=width, height=height, **options)


KIND = SceneKind("liquid", LiquidGlassScene, build, update, structure,
                 summary="a drinking glass of a scattering liquid on a white table (paper I)",
                 options=("integrator", "max_depth", "pixel_filter", "variant", "optics", "integrator_properties"),
                 presets={"juice": LiquidGlassScene})
