"""The scene contract: what every scene kind provides, so that the sweep, the fit, the viewer, the
workers and the CLI handle any kind the same way (see :mod:`scatterlab.render.scenes.registry`).

A kind is one module with three parts:

* a **description** — a frozen dataclass, validated on construction, read from and written to JSON
  (:mod:`scatterlab.render.scenes.description`);
* ``build(description, width, height, **options)`` — the loaded Mitsuba scene;
* ``update(scene, description)`` — the scene, built from a description of the same *structure*,
  changed in place to show ``description`` (same kernels: no recompilation).

``structure(description)`` is the description with everything ``update`` can change set to fixed
values: a scene is built from its structure and then updated, so that an image is a function of
its description alone, whichever descriptions a worker rendered before.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np

from scatterlab.render.scenes.specs import OrbitCameraSpec


def _unchanged(description: Any) -> Any:
    return description


def _nothing_to_update(scene: Any, description: Any) -> None:
    """For kinds whose every field is structural: the cache rebuilds on any change."""


@dataclass(frozen=True)
class SceneKind:
    """One kind of scene: its name, description class, builder, in-place updater and presets.

    ``options`` names ``build``'s keyword options (a task's or a command's, checked before loading);
    ``presets`` maps built-in scene names to functions returning their descriptions.
    """

    name: str
    description: type
    build: Callable[..., Any]
    update: Callable[[Any, Any], None] = _nothing_to_update
    structure: Callable[[Any], Any] = _unchanged
    summary: str = ""
    options: tuple[str, ...] = ()
    presets: Mapping[str, Callable[[], Any]] = field(default_factory=dict)

    def from_dict(self, data: Any, where: str = "scene") -> Any:
        """The validated description of a JSON object (errors name the key)."""
        from scatterlab.render.scenes.description import from_dict

        return from_dict(self.description, data, where)

    def check_options(self, options: Mapping[str, Any]) -> None:
        from scatterlab.errors import ScatterLabError

        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise ScatterLabError(f"{self.name} scenes take no option(s) {', '.join(unknown)}; "
                                  f"they take {', '.join(self.options) or 'none'}")


def orbit_structure(description: Any) -> Any:
    """The description with its orbiting camera at a fixed place (its field of view kept)."""
    return replace(description, camera=replace(OrbitCameraSpec(), fov_deg=description.camera.fov_deg))


def move_orbit_camera(scene: Any, camera: OrbitCameraSpec, target: np.ndarray, unit: float = 1.0) -> None:
    """Place a loaded scene's sensor where ``camera`` orbits ``target`` (in place; same kernels)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    params = mi.traverse(scene)
    params["sensor.to_world"] = mi.AffineTransform4f(camera.to_world(mi, target, unit).matrix)
    params.update()
