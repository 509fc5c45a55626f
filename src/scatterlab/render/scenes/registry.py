"""The one registry of scene kinds, and the cache of loaded scenes every renderer shares.

Every dispatcher — the sweep and its workers, the fit, the viewer, the CLI — finds a kind here, by
name (:func:`scene_kind`), by description (:func:`kind_of`) or from a file (:func:`read_scene`). A new
kind is one module defining ``KIND`` (:class:`~scatterlab.render.scenes.contract.SceneKind`) plus its
tests, and one line below.
"""

from __future__ import annotations

import json
import os
from collections import OrderedDict
from pathlib import Path
from typing import Any

from scatterlab.errors import ScatterLabError
from scatterlab.render.scenes import brdf_sphere, tabletop, translucent
from scatterlab.render.scenes.contract import SceneKind
from scatterlab.render.scenes.liquid_glass import kind as liquid_glass

#: Scene kinds by name.
SCENE_KINDS: dict[str, SceneKind] = {k.name: k for k in (liquid_glass.KIND, translucent.KIND, brdf_sphere.KIND,
                                                           tabletop.KIND)}


def scene_kind(name: str) -> SceneKind:
    """The kind called ``name`` (an error lists the kinds)."""
    if name not in SCENE_KINDS:
        raise ScatterLabError(f"unknown scene kind {name!r}; choose from {', '.join(SCENE_KINDS)}")
    return SCENE_KINDS[name]


def kind_of(description: Any) -> SceneKind:
    """The kind of a description."""
    for kind in SCENE_KINDS.values():
        if isinstance(description, kind.description):
            return kind
    raise ScatterLabError(f"{type(description).__name__} is not a scene description")


def presets() -> dict[str, tuple[SceneKind, Any]]:
    """Every built-in scene: name → (kind, description factory)."""
    return {name: (kind, make) for kind in SCENE_KINDS.values() for name, make in kind.presets.items()}


def to_json(description: Any) -> dict:
    """The description as JSON, with its ``kind``."""
    from scatterlab.render.scenes.description import to_dict

    return {"kind": kind_of(description).name, **to_dict(description)}


def save_scene(description: Any, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write a description as indented JSON with its ``kind``, atomically, never replacing a file unasked."""
    from scatterlab.files import write_json

    return write_json(path, to_json(description), overwrite=overwrite)


def read_scene(name_or_path: str | os.PathLike, *, kinds: tuple[str, ...] | None = None) -> Any:
    """A built-in scene by name, or a JSON scene file. A file names its ``kind``; a file written before
    kinds were named is read as the one kind whose fields it has. ``kinds`` limits what is accepted."""
    from scatterlab.files import read_json

    allowed = {name: SCENE_KINDS[name] for name in (kinds or tuple(SCENE_KINDS))}
    text = str(name_or_path)
    if not text.lower().endswith(".json"):
        known = {name: made for name, made in presets().items() if made[0].name in allowed}
        if text not in known:
            raise ScatterLabError(f"unknown scene {text!r}; built-in scenes: {', '.join(known)} (or give a .json file)")
        return known[text][1]()
    source = Path(text)
    data = read_json(source, "scene file")
    if not isinstance(data, dict):
        raise ScatterLabError(f"{source.name} must be a JSON object, got {type(data).__name__}")
    if "kind" in data:
        data = dict(data)
        kind = scene_kind(data.pop("kind"))
        if kind.name not in allowed:
            raise ScatterLabError(f"{source.name} is a {kind.name} scene; this command takes {', '.join(allowed)}")
        return kind.from_dict(data, source.name)
    return _guess(allowed, data, source.name)


def _guess(allowed: dict[str, SceneKind], data: dict, where: str) -> Any:
    """The one allowed kind that reads ``data`` (files written before kinds were named)."""
    errors = {}
    for name, kind in allowed.items():
        try:
            return kind.from_dict(data, where)
        except ScatterLabError as exc:
            errors[name] = str(exc)
    if len(errors) == 1:
        raise ScatterLabError(next(iter(errors.values())))
    # the kind whose fields the file uses tells which error to show
    fields = {name: {f for f in kind.description.__dataclass_fields__} for name, kind in allowed.items()}
    best = max(errors, key=lambda name: len(fields[name] & set(data)))
    raise ScatterLabError(f"{errors[best]} (read as a {best} scene; give \"kind\" to say which)")


class SceneCache:
    """Loaded scenes by kind and structure, each rendering a function of its description alone.

    A scene is built from ``kind.structure(description)`` and updated to the description, so the
    same description gives the same image whichever descriptions were rendered before. The
    ``capacity`` least recently used scenes are kept (each holds its meshes, media and textures).
    """

    def __init__(self, capacity: int = 8) -> None:
        self.capacity = capacity
        self._scenes: OrderedDict[str, Any] = OrderedDict()
        self.loaded = 0  # scenes built so far

    def __len__(self) -> int:
        return len(self._scenes)

    def scene(self, description: Any, *, width: int, height: int, **options: Any) -> Any:
        """The loaded scene of the description's structure, updated to the description."""
        from scatterlab.render.scenes.description import to_dict

        kind = kind_of(description)
        kind.check_options(options)
        structure = kind.structure(description)
        key = json.dumps([kind.name, to_dict(structure), width, height, _plain(options)], sort_keys=True)
        if key in self._scenes:
            self._scenes.move_to_end(key)
        else:
            if len(self._scenes) >= self.capacity:
                self._scenes.popitem(last=False)
            self._scenes[key] = kind.build(structure, width, height, **options)
            self.loaded += 1
        scene = self._scenes[key]
        kind.update(scene, description)
        return scene


def _plain(options: dict) -> dict:
    """Options as JSON for the cache key (objects by their ``repr``)."""
    return {k: v if isinstance(v, (str, int, float, bool, type(None))) else repr(v) for k, v in options.items()}
