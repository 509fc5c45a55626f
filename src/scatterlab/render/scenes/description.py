"""Frozen dataclass scene descriptions ↔ JSON, with strict validation."""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, TypeVar

from scatterlab.errors import ScatterLabError

T = TypeVar("T")


def to_dict(description: Any) -> Any:
    """Nested plain dict of a dataclass description (a part with ``to_json()`` writes itself)."""
    if hasattr(description, "to_json"):
        return description.to_json()
    if dataclasses.is_dataclass(description):
        return {f.name: to_dict(getattr(description, f.name)) for f in dataclasses.fields(description)}
    if isinstance(description, tuple):
        return [to_dict(v) for v in description]
    return description


def from_dict(cls: type[T], data: Any, where: str = "scene") -> T:
    """Build dataclass ``cls`` from ``data``; unknown keys and wrong types are errors naming the key.

    A class with a ``from_json(data, where)`` classmethod reads itself (older layouts, free-form parts).
    """
    if hasattr(cls, "from_json"):
        return cls.from_json(data, where)
    return fields_from_dict(cls, data, where)


def fields_from_dict(cls: type[T], data: Any, where: str) -> T:
    """Build dataclass ``cls`` field by field from a JSON object."""
    if not isinstance(data, dict):
        raise ScatterLabError(f"{where} must be a JSON object, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ScatterLabError(f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(fields)}")
    hints = typing.get_type_hints(cls)
    values = {}
    for name, value in data.items():
        values[name] = _convert(hints[name], value, f"{where}.{name}")
    return cls(**values)


def regroup(data: dict, moves: dict[str, tuple[str, str]], where: str) -> dict:
    """Move an older file's flat keys into their groups: ``{"camera_distance": 3}`` with
    ``{"camera_distance": ("camera", "distance")}`` becomes ``{"camera": {"distance": 3}}``."""
    data = dict(data)
    for old, (group, key) in moves.items():
        if old not in data:
            continue
        nested = data.setdefault(group, {})
        if not isinstance(nested, dict) or key in nested:
            raise ScatterLabError(f"{where}: give {group}.{key} or (the older) {old}, not both")
        data[group] = {**nested, key: data.pop(old)}
    return data


def _convert(kind: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(kind):
        return from_dict(kind, value, where)
    origin = typing.get_origin(kind)
    if origin is typing.Literal:
        if value not in typing.get_args(kind):
            raise ScatterLabError(f"{where} must be one of {', '.join(map(repr, typing.get_args(kind)))}, got {value!r}")
        return value
    if origin is tuple and typing.get_args(kind)[1:] == (Ellipsis,):
        if not isinstance(value, list):
            raise ScatterLabError(f"{where} must be a list")
        return tuple(_convert(typing.get_args(kind)[0], v, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is tuple:
        if not isinstance(value, list) or len(value) != len(typing.get_args(kind)):
            raise ScatterLabError(f"{where} must be a list of {len(typing.get_args(kind))} numbers")
        return tuple(_convert(t, v, f"{where}[{i}]") for i, (t, v) in enumerate(zip(typing.get_args(kind), value)))
    if kind is bool:
        if not isinstance(value, bool):
            raise ScatterLabError(f"{where} must be true or false, got {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScatterLabError(f"{where} must be an integer, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScatterLabError(f"{where} must be a number, got {value!r}")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ScatterLabError(f"{where} must be a string, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {kind!r} at {where}")  # a programming error, not user input


def replaced(description: T, name: str, value: Any, *, where: str = "") -> T:
    """A copy with one field changed; ``camera.azimuth_deg`` names a part's field (validated by its class)."""
    head, _, rest = name.partition(".")
    fields = {f.name for f in dataclasses.fields(description)}
    if head not in fields or (rest and not dataclasses.is_dataclass(getattr(description, head))):
        parts = sorted(f"{where}{f}.…" if dataclasses.is_dataclass(getattr(description, f)) else f"{where}{f}"
                       for f in fields)
        raise ScatterLabError(f"the scene has no field {where + name!r}; choose from {', '.join(parts)}")
    if rest:
        value = replaced(getattr(description, head), rest, value, where=f"{where}{head}.")
    return dataclasses.replace(description, **{head: value})
