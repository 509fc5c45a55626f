"""A render task: everything a worker needs, as plain JSON-able values (Mitsuba objects don't travel).

A task names a scene *kind* and its description as a dict; the worker builds the scene from it
the first time and afterwards only updates what changes (the liquid's media). Its key — a hash
of everything that determines the image — names its result in a store, so re-running a sweep
finds what is already done.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Sequence

from scatterlab.errors import ScatterLabError
from scatterlab.render.scenes.registry import scene_kind


@dataclass(frozen=True)
class RenderTask:
    """One image: the scene (kind + description dict), its resolution and sampling, the kind's build
    options (:attr:`SceneKind.options <scatterlab.render.scenes.contract.SceneKind.options>`; liquid:
    ``integrator``, ``max_depth``, ``pixel_filter``; translucent: ``method``, ``estimator``), and the parameters it was made for (for labels and the manifest; they are
    already in ``scene``).

    Liquid sweeps use the box pixel filter: it keeps every sample in its own pixel, where a wider
    filter's splats are summed by concurrent threads in a racing order, which changed images by
    an ulp between two runs of the same command. (The translucent and MERL scenes use it anyway.)
    """

    kind: str
    scene: dict
    width: int
    height: int
    spp: int
    seed: int = 0
    spp_per_pass: int = 4
    options: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        scene_kind(self.kind).check_options(self.options)
        for name in ("width", "height", "spp", "spp_per_pass"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ScatterLabError(f"task {name} must be a positive integer, got {getattr(self, name)!r}")

    @property
    def key(self) -> str:
        """Hash of everything that determines the image (not the labels)."""
        content = {k: v for k, v in asdict(self).items() if k != "parameters"}
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:20]

    @property
    def label(self) -> str:
        """``concentration=0.5_storage-days=4`` (file-name safe)."""
        parts = [f"{name}={shown(value)}" for name, value in self.parameters.items()]
        return "_".join(parts).replace(" ", "-").replace("/", "-") or "scene"

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> RenderTask:
        return cls(**data)

    def description(self) -> Any:
        """The scene description (validated) of the task's kind."""
        return scene_kind(self.kind).from_dict(self.scene)


def _cells(axes: Sequence[Sequence[Any]]):
    """Every combination of the axes' values, the first axis varying fastest (a contact sheet's row order)."""
    for values in itertools.product(*reversed(axes)):
        yield tuple(reversed(values))


def shown(value: Any) -> str:
    """A parameter value for labels: numbers in short form, files by their name without the folder."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return Path(str(value)).stem if "/" in str(value) else str(value)
    return f"{value:g}"


def sweep_tasks(description: Any, axes: Sequence[tuple[str, str, Sequence[float]]], *, width: int, height: int,
                spp: int, seed: int = 0, spp_per_pass: int = 4, integrator: str = "volpath_mnee",
                max_depth: int = 256, pixel_filter: str = "box") -> list[RenderTask]:
    """The liquid glass ``description`` at every combination of the axes' values (first axis fastest).

    Each axis is (parameter key, CLI name, values); every cell's description is validated
    (its optics computed) before any task is returned, so a bad value fails before rendering.
    """
    from scatterlab.render.scenes.description import to_dict
    from scatterlab.render.scenes.liquid_glass import scene_optics

    keys = [a[0] for a in axes]
    if len(set(keys)) != len(keys):
        raise ScatterLabError("vary each parameter once")
    tasks = []
    for values in _cells([a[2] for a in axes]):
        cell = description.with_liquid(**dict(zip(keys, values)))
        scene_optics(cell)
        options = {"integrator": integrator, "max_depth": max_depth, "pixel_filter": pixel_filter}
        tasks.append(RenderTask("liquid", to_dict(cell), width, height, spp, seed, spp_per_pass, options,
                                {a[1]: float(v) for a, v in zip(axes, values)}))
    return tasks


def field_tasks(description: Any, axes: Sequence[tuple[str, Sequence[Any]]], *, width: int, height: int,
                spp: int, seed: int = 0, spp_per_pass: int = 4, options: dict | None = None) -> list[RenderTask]:
    """The ``description`` (any kind's) with its fields set to every combination of the axes' values
    (field name — ``camera.azimuth_deg`` for a part's field —, values; first axis fastest), each cell
    validated by its class."""
    from scatterlab.render.scenes.description import replaced, to_dict
    from scatterlab.render.scenes.registry import kind_of

    kind = kind_of(description).name
    if len({a[0] for a in axes}) != len(axes):
        raise ScatterLabError("vary each field once")
    for name, values in axes:
        replaced(description, name, values[0])  # an unknown field fails before any task is made
    tasks = []
    for values in _cells([a[1] for a in axes]):
        changes = dict(zip((a[0] for a in axes), values))
        cell = description
        for name, value in changes.items():
            cell = replaced(cell, name, value)
        tasks.append(RenderTask(kind, to_dict(cell), width, height, spp, seed, spp_per_pass, dict(options or {}),
                                changes))
    return tasks
