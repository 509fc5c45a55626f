"""A liquid from a recipe file: a host, dissolved solutes and particle components (JSON).

The bulk properties follow Frisvad et al. 2007 (Eqs. 18–21) as for the built-in liquids;
a solute adds ``index_increment_l_per_g · c`` to the host's real index (a linear dn/dc, as
Genovese & Lozano 2006 use for sugars in juice) and, optionally, ``c · k(λ)`` to its
absorption coefficient::

    {
      "name": "oil-in-water emulsion",
      "host": "water",                                     // or {"index": 1.34} or
                                                           // {"index": {"wavelength_nm": [...], "real": [...], "imag": [...]}}
      "solutes": [{"name": "sucrose", "concentration_g_per_l": 100, "index_increment_l_per_g": 1.43e-4,
                   "absorption_per_m_per_g_per_l": {"wavelength_nm": [...], "values": [...]}}],   // optional
      "particles": [{"name": "oil", "index": [1.47, 1e-6],  // n′ or [n′, n″] or a spectrum as for the host
                     "sizes": {"distribution": "lognormal", "median_diameter_um": 0.5, "geometric_std": 1.6},
                     // or {"distribution": "monodisperse", "diameter_um": 0.3}
                     // or {"distribution": "table", "diameter_um": [...], "volume_weights": [...]}
                     "volume_fraction": 0.01}]             // or "number_density_per_m3": 1e17
    }

Each particle component's volume fraction and each solute's concentration become the
liquid's parameters (``oil-volume-fraction``, ``sucrose-g-per-l``), so a recipe is swept,
fitted and put on sliders like the built-in liquids. Every field is checked; a message
names the field (``recipe.json: particles[0].sizes.geometric_std must be …``).
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.files import read_json
from scatterlab.materials.liquids import LiquidModel, LiquidParameter
from scatterlab.optics import (
    ParticleComponent,
    SpectralOptics,
    bulk_optical_properties,
    from_volume_weights,
    lognormal,
    monodisperse,
    tabulated,
    water_index,
)
from scatterlab.optics.size_distribution import MAX_VOLUME_FRACTION

MAX_SOLUTE_G_PER_L = 2000.0


class _Fields:
    """Reads a JSON object's fields, with errors that name the field's path."""

    def __init__(self, data: Any, where: str, allowed: tuple[str, ...]) -> None:
        if not isinstance(data, dict):
            raise ScatterLabError(f"{where} must be a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            raise ScatterLabError(f"{where}: unknown field(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}")
        self.data, self.where = data, where

    def has(self, key: str) -> bool:
        return key in self.data

    def path(self, key: str) -> str:
        return f"{self.where}.{key}"

    def get(self, key: str, default: Any = None) -> Any:
        if key not in self.data and default is None:
            raise ScatterLabError(f"{self.path(key)} is missing")
        return self.data.get(key, default)

    def number(self, key: str, low: float, high: float = math.inf, *, low_open: bool = False,
               default: float | None = None) -> float:
        value = self.get(key, default)
        below = (value <= low) if low_open else (value < low) if isinstance(value, (int, float)) else True
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or below \
                or value > high:
            bound = f"{'>' if low_open else '≥'} {low:g}" + (f" and ≤ {high:g}" if math.isfinite(high) else "")
            raise ScatterLabError(f"{self.path(key)} must be a number {bound}, got {value!r}")
        return float(value)

    def text(self, key: str, default: str | None = None) -> str:
        value = self.get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise ScatterLabError(f"{self.path(key)} must be a non-empty string, got {value!r}")
        return value

    def numbers(self, key: str, *, positive: bool = False) -> np.ndarray:
        value = self.get(key)
        if not isinstance(value, list) or not value or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
            raise ScatterLabError(f"{self.path(key)} must be a non-empty list of numbers")
        array = np.asarray(value, dtype=float)
        if positive and np.any(array <= 0):
            raise ScatterLabError(f"{self.path(key)} must hold positive numbers")
        return array


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "component"


def _spectrum(fields: _Fields, key: str, wl: np.ndarray) -> np.ndarray:
    """A spectrum ``{"wavelength_nm": [...], "values": [...]}`` interpolated to ``wl`` (never extrapolated)."""
    spec = _Fields(fields.get(key), fields.path(key), ("wavelength_nm", "values"))
    table_wl = spec.numbers("wavelength_nm", positive=True)
    values = spec.numbers("values")
    _check_table(spec, table_wl, values, wl)
    return np.interp(wl, table_wl, values)


def _check_table(spec: _Fields, table_wl: np.ndarray, values: np.ndarray, wl: np.ndarray) -> None:
    if table_wl.shape != values.shape or np.any(np.diff(table_wl) <= 0):
        raise ScatterLabError(f"{spec.where}: wavelength_nm must increase strictly and match the values in length")
    if wl.min() < table_wl[0] - 1e-9 or wl.max() > table_wl[-1] + 1e-9:
        raise ScatterLabError(f"{spec.where} is tabulated for {table_wl[0]:g}–{table_wl[-1]:g} nm, but "
                              f"{wl.min():g}–{wl.max():g} nm are needed")


def _index(fields: _Fields, key: str, wl: np.ndarray) -> np.ndarray:
    """A refractive index: n′, [n′, n″], or {"wavelength_nm", "real", "imag"} (n″ interpolated log-linearly)."""
    value, where = fields.get(key), fields.path(key)
    if isinstance(value, dict):
        spec = _Fields(value, where, ("wavelength_nm", "real", "imag"))
        table_wl = spec.numbers("wavelength_nm", positive=True)
        real = spec.numbers("real", positive=True)
        imag = spec.numbers("imag") if spec.has("imag") else np.zeros_like(real)
        _check_table(spec, table_wl, real, wl)
        if imag.shape != real.shape or np.any(imag < 0):
            raise ScatterLabError(f"{where}.imag must match real in length and be ≥ 0")
        absorbing = np.all(imag > 0)
        n_imag = tabulated(where, table_wl, imag)(wl) if absorbing else np.interp(wl, table_wl, imag)
        return np.interp(wl, table_wl, real) + 1j * n_imag
    pair = value if isinstance(value, list) else [value, 0.0]
    if len(pair) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                             for v in pair) or pair[0] <= 0 or pair[1] < 0:
        raise ScatterLabError(f"{where} must be n′ > 0, [n′, n″ ≥ 0] or a spectrum object, got {value!r}")
    return np.full(wl.shape, complex(pair[0], pair[1]))


def _sizes(fields: _Fields, key: str, volume_fraction: float):
    sizes = fields.get(key)
    kind = _Fields(sizes, fields.path(key), tuple(sizes) if isinstance(sizes, dict) else ()).text("distribution")
    allowed = {"lognormal": ("distribution", "median_diameter_um", "geometric_std"),
               "monodisperse": ("distribution", "diameter_um"),
               "table": ("distribution", "diameter_um", "volume_weights")}
    if kind not in allowed:
        raise ScatterLabError(f"{fields.path(key)}.distribution must be one of {', '.join(allowed)}, got {kind!r}")
    spec = _Fields(sizes, fields.path(key), allowed[kind])
    if kind == "lognormal":
        return lognormal(spec.number("median_diameter_um", 0.0, 1e4, low_open=True) * 1e-6,
                         spec.number("geometric_std", 1.0, 10.0, low_open=True), volume_fraction)
    if kind == "monodisperse":
        return monodisperse(spec.number("diameter_um", 0.0, 1e4, low_open=True) * 1e-6, volume_fraction)
    diameters = spec.numbers("diameter_um", positive=True) * 1e-6
    weights = spec.numbers("volume_weights")
    if weights.shape != diameters.shape or np.any(weights < 0) or weights.sum() <= 0:
        raise ScatterLabError(f"{spec.where}.volume_weights must match diameter_um in length, be ≥ 0 and sum > 0")
    return from_volume_weights(diameters, weights, volume_fraction)


def load_recipe(path: str | Path) -> LiquidModel:
    """The liquid a recipe file describes (cached per file and modification time).

    Parameters
    ----------
    path : str or Path
        A recipe JSON file (docs/liquids.md).

    Returns
    -------
    LiquidModel
        The liquid it describes, validated.
    """
    source = Path(path)
    try:
        stamp = source.stat().st_mtime_ns
    except OSError as exc:
        raise ScatterLabError(f"cannot read recipe {source}: {exc.strerror or exc}") from None
    return _load(str(source.resolve()), stamp)


@lru_cache(maxsize=32)
def _load(path: str, _stamp: int) -> LiquidModel:
    source = Path(path)
    data = read_json(source, "recipe")
    return recipe_liquid(data, source.name, model=str(source))


def recipe_liquid(data: Any, where: str = "recipe", *, model: str = "recipe") -> LiquidModel:
    """A :class:`LiquidModel` from a parsed recipe; ``model`` is the name scenes store (the file's path)."""
    top = _Fields(data, where, ("name", "host", "solutes", "particles", "reference"))
    title = top.text("name")
    host = top.get("host")
    solutes = top.get("solutes", [])
    particles = top.get("particles")
    for key, value in (("solutes", solutes), ("particles", particles)):
        if not isinstance(value, list):
            raise ScatterLabError(f"{top.path(key)} must be a list")
    if not particles:
        raise ScatterLabError(f"{top.path('particles')} needs at least one particle component")
    parameters: list[LiquidParameter] = []
    solute_fields, particle_fields = [], []
    for i, solute in enumerate(solutes):
        f = _Fields(solute, f"{where}.solutes[{i}]", ("name", "concentration_g_per_l", "index_increment_l_per_g",
                                                     "absorption_per_m_per_g_per_l"))
        f.number("index_increment_l_per_g", -1.0, 1.0)
        name = f.text("name")
        parameters.append(LiquidParameter(f"{_slug(name).replace('-', '_')}_g_per_l", f"{_slug(name)}-g-per-l", name,
                                          "g/l", f.number("concentration_g_per_l", 0.0, MAX_SOLUTE_G_PER_L),
                                          f"concentration of dissolved {name}", 0.0, MAX_SOLUTE_G_PER_L))
        solute_fields.append(f)
    for i, particle in enumerate(particles):
        f = _Fields(particle, f"{where}.particles[{i}]", ("name", "index", "sizes", "volume_fraction",
                                                         "number_density_per_m3"))
        name = f.text("name")
        if f.has("volume_fraction") == f.has("number_density_per_m3"):
            raise ScatterLabError(f"{f.where}: give exactly one of volume_fraction and number_density_per_m3")
        shape = _sizes(f, "sizes", 1e-3)  # checks the distribution; scaled to the fraction below
        if f.has("volume_fraction"):
            fraction = f.number("volume_fraction", 0.0, MAX_VOLUME_FRACTION)
        else:
            per_particle = shape.volume_fraction / float(np.sum(shape.number_density_per_m3))
            fraction = f.number("number_density_per_m3", 0.0) * per_particle
            if fraction > MAX_VOLUME_FRACTION:
                raise ScatterLabError(f"{f.path('number_density_per_m3')} fills a volume fraction of {fraction:.3g} "
                                      f"> {MAX_VOLUME_FRACTION:g}")
        parameters.append(LiquidParameter(f"{_slug(name).replace('-', '_')}_volume_fraction",
                                          f"{_slug(name)}-volume-fraction", name, "", fraction,
                                          f"volume fraction of {name}", 0.0, MAX_VOLUME_FRACTION))
        particle_fields.append(f)
    keys = [p.key for p in parameters]
    if len(set(keys)) != len(keys):
        raise ScatterLabError(f"{where}: two components share a name ({', '.join(keys)}); give each its own")

    def compute(wavelength_nm: np.ndarray, *, host_absorption: str, **values) -> SpectralOptics:
        wl = np.asarray(wavelength_nm, dtype=float)
        n_host = water_index(wl) if host == "water" else _index(_Fields(host, top.path("host"), ("index",)), "index", wl)
        sigma_a_solutes = np.zeros_like(wl)
        for parameter, f in zip(parameters, solute_fields):
            c = values[parameter.key]
            n_host = n_host + f.number("index_increment_l_per_g", -1.0, 1.0) * c
            if f.has("absorption_per_m_per_g_per_l"):
                sigma_a_solutes = sigma_a_solutes + c * _spectrum(f, "absorption_per_m_per_g_per_l", wl)
        n_host = n_host + 1j * np.maximum(sigma_a_solutes, 0.0) * wl * 1e-9 / (4 * math.pi)
        components = [ParticleComponent(_index(f, "index", wl), _sizes(f, "sizes", values[parameter.key]),
                                        f.text("name"))
                      for parameter, f in zip(parameters[len(solute_fields):], particle_fields)]
        return bulk_optical_properties(wl, n_host, components, host_absorption=host_absorption,
                                       parameters={"recipe": model, **values, "host_absorption": host_absorption})

    liquid = LiquidModel(name=model, title=title, parameters=tuple(parameters), compute=compute,
                         reference=str(top.get("reference", "user recipe")))
    liquid.optics()  # every spectrum and index is checked now (on the rendering grid), not at the first render
    return liquid

