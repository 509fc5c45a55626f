"""The ``Liquid`` protocol: a named appearance model driven by typed production parameters.

A liquid turns production parameters (a juice's particle concentration, a milk's fat
content) into spectral optical properties (paper I §2: "appearance from production
parameters"). Everything that takes a liquid — the glass scene, ``scatterlab optics``,
``render``, the contact sheet, the viewer's sliders and ``fit`` — is driven by the
parameter metadata below, never by a liquid's own names.

The registry is the set of modules in :mod:`scatterlab.materials` that define a module-level
``LIQUID``: a new liquid is one new module (plus its tests), found by :func:`registry`.
A recipe file (:mod:`scatterlab.materials.recipe`) is a liquid too.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Literal, Mapping, Protocol

import numpy as np

from scatterlab.color import THESIS_WAVELENGTHS_NM
from scatterlab.errors import ScatterLabError
from scatterlab.optics import SpectralOptics

Value = float | bool


@dataclass(frozen=True)
class LiquidParameter:
    """One production parameter: its key (JSON, Python), CLI flag, unit, range, default and help.

    ``kind="number"`` parameters take a float in [low, high]; ``kind="flag"`` ones are booleans.
    ``fit_grid`` is the grid analysis by synthesis scans; ``discrete`` parameters are only
    meaningful at those values (scanned, never refined); ``log_scale`` ones span decades.
    """

    key: str
    flag: str
    label: str
    unit: str
    default: Value
    help: str
    low: float = 0.0
    high: float = 1.0
    kind: Literal["number", "flag"] = "number"
    fit_grid: tuple[float, ...] = ()
    discrete: bool = False
    log_scale: bool = False

    @property
    def name(self) -> str:
        """The parameter's name in fits, the viewer's API and Python: its CLI flag with underscores."""
        return self.flag.replace("-", "_")

    def validate(self, value: Any, where: str = "") -> Value:
        """``value`` checked against the type and range, or a ScatterLabError naming the range."""
        name = where or self.key
        if self.kind == "flag":
            if not isinstance(value, bool):
                raise ScatterLabError(f"{name} must be true or false, got {value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScatterLabError(f"{name} must be a number in [{self.low:g}, {self.high:g}] {self.unit}".rstrip()
                                  + f", got {value!r}")
        if not self.low <= value <= self.high:
            raise ScatterLabError(f"{name} = {value:g} is outside the allowed range [{self.low:g}, {self.high:g}]"
                                  + (f" {self.unit}" if self.unit else ""))
        return float(value)

    def describe(self) -> dict:
        """The metadata as JSON (the viewer builds its sliders from it)."""
        return {"key": self.key, "flag": self.flag, "name": self.name, "label": self.label, "unit": self.unit, "default": self.default,
                "help": self.help, "low": self.low, "high": self.high, "kind": self.kind,
                "log_scale": self.log_scale}


class Liquid(Protocol):
    """What every liquid offers: a name, its parameters and ``optics(wavelengths, **values)``."""

    name: str
    title: str
    parameters: tuple[LiquidParameter, ...]

    def optics(self, wavelength_nm: np.ndarray = ..., **values: Value) -> SpectralOptics: ...


@dataclass(frozen=True)
class LiquidModel:
    """A :class:`Liquid` from a function ``compute(wavelength_nm, host_absorption=…, **values)``.

    ``label`` turns complete values into a short caption (defaults to "value unit" per number).
    ``max_depth`` is the longest path a glass of it is rendered with (−1: none). Paths end there,
    so a dense liquid loses light with a short limit (milk at 256: −30 %); unlimited paths cost
    a clear liquid nothing, since its paths leave the glass after a few events.
    """

    name: str
    title: str
    parameters: tuple[LiquidParameter, ...]
    compute: Callable[..., SpectralOptics] = field(repr=False)
    reference: str = ""
    label: Callable[[dict], str] | None = field(default=None, repr=False)
    max_depth: int = -1

    def parameter(self, name: str) -> LiquidParameter:
        """The parameter called ``name`` (its key or its CLI flag)."""
        for p in self.parameters:
            if name in (p.key, p.flag, p.name):
                return p
        raise ScatterLabError(f"{self.name} has no parameter {name!r}; its parameters are "
                              f"{', '.join(p.flag for p in self.parameters)}")

    def defaults(self) -> dict[str, Value]:
        return {p.key: p.default for p in self.parameters}

    def validate(self, values: Mapping[str, Any], where: str = "") -> dict[str, Value]:
        """Complete, checked values keyed by parameter key (keys or flags accepted)."""
        where = where or self.name
        if not isinstance(values, Mapping):
            raise ScatterLabError(f"{where}: the parameters must be a JSON object")
        out = self.defaults()
        for name, value in values.items():
            try:
                parameter = self.parameter(name)
            except ScatterLabError:
                raise ScatterLabError(f"{where}: unknown parameter {name!r}; allowed: "
                                      f"{', '.join(p.key for p in self.parameters)}") from None
            out[parameter.key] = parameter.validate(value, f"{where}.{parameter.key}")
        return out

    def optics(self, wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM, *, host_absorption: str = "separate",
               **values: Value) -> SpectralOptics:
        """Spectral σs, σa, g and η for the parameter values (defaults for the others)."""
        return self.compute(np.asarray(wavelength_nm, dtype=float), host_absorption=host_absorption,
                            **self.validate(values))

    def caption(self, values: Mapping[str, Value]) -> str:
        """A short description of (complete) values, for table titles and contact-sheet labels."""
        complete = self.validate(values)
        if self.label is not None:
            return self.label(complete)
        return ", ".join(format_value(p, complete[p.key]) for p in self.parameters)


def format_value(parameter: LiquidParameter, value: Value) -> str:
    """``fat 3.5 wt-%`` style text for one value."""
    if parameter.kind == "flag":
        return parameter.label if value else f"not {parameter.label}"
    return f"{parameter.label} {value:g} {parameter.unit}".strip()


@lru_cache(maxsize=1)
def registry() -> dict[str, LiquidModel]:
    """Every built-in liquid: the ``LIQUID`` of each module of :mod:`scatterlab.materials`."""
    package = __name__.rpartition(".")[0]
    found: dict[str, LiquidModel] = {}
    for info in sorted(pkgutil.iter_modules([str(Path(__file__).parent)]), key=lambda m: m.name):
        module = importlib.import_module(f"{package}.{info.name}")
        liquid = getattr(module, "LIQUID", None)
        if liquid is not None:
            found[liquid.name] = liquid
    return found


def names() -> tuple[str, ...]:
    """Names of the built-in liquids (CLI choices, the viewer's menu).

    Returns
    -------
    tuple of str
        The names, in the registry's order.
    """
    return tuple(registry())


def built_in(name: str) -> LiquidModel:
    """The built-in liquid called ``name``; unknown names list the known ones."""
    liquids = registry()
    if name not in liquids:
        raise ScatterLabError(f"unknown liquid {name!r}; choose one of {', '.join(liquids)} or give a recipe .json file")
    return liquids[name]
