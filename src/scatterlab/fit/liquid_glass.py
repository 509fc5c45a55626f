"""Estimate a liquid's production parameters (and the glass's absorption) from a photograph of the glass
(paper I §5: the juice; any registered liquid or recipe the same way).

A :class:`LiquidRenderer` keeps one loaded scene and only updates its media between
renders (no rebuild, no recompilation), so a grid scan costs its samples only. The
photograph is reduced to the fit's render resolution by averaging whole blocks of
pixels (it must show the scene's framing); the patch scales with it. The fit's names are
the liquid's CLI names with underscores (``concentration``, ``storage_days``, ``fat_percent``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError
from scatterlab.fit.synthesis import FitParameter, FitResult, analysis_by_synthesis
from scatterlab.materials.liquids import LiquidModel, LiquidParameter
from scatterlab.optics import CROWN_GLASS_SIGMA_A_PER_M
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

GLASS_CHANNELS = ("glass_sigma_a_red_per_m", "glass_sigma_a_green_per_m", "glass_sigma_a_blue_per_m")
#: The glass's absorption: a scale of the crown glass's, or one channel at a time (paper II, Fig. 11).
GLASS_PARAMETERS = {
    "glass_absorption_scale": FitParameter("glass_absorption_scale", 0.0, 400.0, (0.0, 8.0, 25.0, 50.0, 100.0, 200.0, 400.0)),
    **{name: FitParameter(name, 0.0, 400.0, (0.0, 25.0, 50.0, 100.0, 200.0, 400.0)) for name in GLASS_CHANNELS},
}
#: The glass parameters' CLI names.
GLASS_FLAGS = {"glass-absorption": "glass_absorption_scale", "glass-red": GLASS_CHANNELS[0],
               "glass-green": GLASS_CHANNELS[1], "glass-blue": GLASS_CHANNELS[2]}


def fit_parameter(parameter: LiquidParameter) -> FitParameter:
    """The parameter's grid and bounds for analysis by synthesis (its ``fit_grid``, else five values
    around the default: ×¼ … ×4 for a positive default, evenly over the range otherwise)."""
    grid = parameter.fit_grid
    if not grid:
        d = float(parameter.default)
        grid = tuple(sorted({min(parameter.high, max(parameter.low, d * f)) for f in (0.25, 0.5, 1.0, 2.0, 4.0)})) \
            if d > 0 else tuple(np.linspace(parameter.low, parameter.high, 5))
    log_scale = parameter.log_scale and min(grid) > 0
    return FitParameter(parameter.name, min(grid), max(grid), tuple(grid), discrete=parameter.discrete,
                        log_scale=log_scale)


def fit_parameters(liquid: LiquidModel) -> dict[str, FitParameter]:
    """Everything a fit of this liquid in its glass can estimate, by fit name."""
    return {**{p.name: fit_parameter(p) for p in liquid.parameters if p.kind == "number"}, **GLASS_PARAMETERS}


class LiquidRenderer:
    """``render(params, seed) → image`` for :func:`analysis_by_synthesis` on the glass of liquid."""

    def __init__(self, description: LiquidGlassScene, *, width: int, height: int, spp: int,
                 integrator: str | None = None, pixel_filter: str = "box") -> None:
        from scatterlab.render.integrators import DEFAULT_INTEGRATOR
        from scatterlab.render.scenes.registry import SceneCache

        if spp < 1:
            raise ScatterLabError(f"samples per pixel must be ≥ 1, got {spp}")
        self.description, self.spp = description, spp
        self.liquid = description.liquid.liquid()
        self._keys = {p.name: p.key for p in self.liquid.parameters if p.kind == "number"}
        self.options = {"width": width, "height": height, "integrator": integrator or DEFAULT_INTEGRATOR,
                        "max_depth": self.liquid.max_depth, "pixel_filter": pixel_filter}
        self._scenes = SceneCache()  # each render a function of its parameters alone
        self.scene = self._scenes.scene(description, **self.options)
        self._differentiable = None  # prbvolpath, loaded on the first gradient

    def __call__(self, params: dict, seed: int, spp: int | None = None) -> np.ndarray:
        """The image at ``params`` with ``seed`` and ``spp`` samples per pixel (default: the fit's)."""
        from scatterlab.render.backend import render

        self._set_point(params)
        return np.asarray(render(self.scene, spp=spp or self.spp, seed=seed), dtype=np.float64)

    def _set_point(self, params: dict) -> None:
        """Set the media of the loaded scene to the parameters (the description's values otherwise)."""
        from scatterlab.render.scenes.liquid_glass import update_glass_absorption

        self.scene = self._scenes.scene(self._described(params), **self.options)
        if "glass_absorption_scale" in params or any(c in params for c in GLASS_CHANNELS):
            # Otherwise the glass stays as loaded from the description.
            update_glass_absorption(self.scene, tuple(self._glass_sigma_a(params)))

    def _described(self, params: dict, **changes) -> LiquidGlassScene:
        """The description with the liquid at the parameters (and ``changes``, by fit name)."""
        values = {self._keys[n]: float(v) for n, v in {**params, **changes}.items() if n in self._keys}
        return self.description.with_liquid(**values)

    def _glass_sigma_a(self, params: dict) -> list[float]:
        """The glass's RGB absorption (m⁻¹): a channel parameter, else the (fitted or described) scale × crown glass."""
        scale = float(params.get("glass_absorption_scale", self.description.glass.absorption_scale))
        return [float(params.get(c, scale * s)) for c, s in zip(GLASS_CHANNELS, CROWN_GLASS_SIGMA_A_PER_M)]

    def cost_gradient(self, params: dict, seed: int, names: Sequence[str], adjoint: np.ndarray) -> np.ndarray:
        """d/dθ Σ adjoint·image for the liquid's continuous parameters and the glass's per-channel absorption,
        by reverse-mode rendering with Mitsuba's ``prbvolpath`` (path replay; Vicini et al. 2021).

        The medium is linearised in each liquid parameter at the point (σs, σa from a 1 % step of the
        Mie model): exact for the derivative there, and exact everywhere for the juice's
        concentration, in which σs and σa are affine (paper I)."""
        import drjit as dr

        from scatterlab.render.backend import mitsuba
        from scatterlab.render.scenes.liquid_glass import (GLASS_MEDIUM, LIQUID_MEDIUM, scene_optics,
                                                          set_differentiable_medium)

        unsupported = [n for n in names if n not in self._keys and n not in GLASS_CHANNELS]
        if unsupported:
            raise ScatterLabError(f"no gradient for {', '.join(unsupported)}")
        mi = mitsuba()
        self._set_point(params)  # every medium at the point; the differentiable parts replace them below
        scene_params = mi.traverse(self.scene)
        variables = {n: mi.Float(float(params[n])) for n in names}
        for variable in variables.values():
            dr.enable_grad(variable)

        def colour(values) -> object:
            return mi.Color3f(*(float(v) for v in values))

        liquid_names = [n for n in names if n in self._keys]
        if liquid_names:
            base = scene_optics(self._described(params)).liquid
            sigma_s, sigma_a = colour(base.sigma_s_per_m), colour(base.sigma_a_per_m)
            for name in liquid_names:
                x = float(params[name])
                step = 0.01 * x if x > 0 else 0.01 * self.liquid.parameter(self._keys[name]).high
                moved = scene_optics(self._described(params, **{name: x + step})).liquid
                offset = variables[name] - x
                sigma_s = sigma_s + offset * colour((moved.sigma_s_per_m - base.sigma_s_per_m) / step)
                sigma_a = sigma_a + offset * colour((moved.sigma_a_per_m - base.sigma_a_per_m) / step)
            set_differentiable_medium(scene_params, LIQUID_MEDIUM, sigma_s, sigma_a)
        if any(n in variables for n in GLASS_CHANNELS):
            channels = [variables.get(n, mi.Float(v)) for n, v in zip(GLASS_CHANNELS, self._glass_sigma_a(params))]
            set_differentiable_medium(scene_params, GLASS_MEDIUM, colour((0.0, 0.0, 0.0)), mi.Color3f(*channels))
        scene_params.update()
        if self._differentiable is None:
            self._differentiable = mi.load_dict({"type": "prbvolpath", "max_depth": 256, "rr_depth": 5})
        image = mi.render(self.scene, scene_params, integrator=self._differentiable, spp=self.spp, seed=seed,
                          seed_grad=seed + 7919)
        dr.backward(dr.sum(image * mi.TensorXf(np.asarray(adjoint, np.float32)), axis=None))
        gradient = np.array([float(dr.grad(variables[n])[0]) for n in names])
        self._set_point(params)  # back to opaque, non-differentiable media for the next primal render
        return gradient


def downsample(image: np.ndarray, factor: int) -> np.ndarray:
    """Mean over ``factor``×``factor`` blocks (the image is cropped to whole blocks)."""
    if factor == 1:
        return image
    h, w = (image.shape[0] // factor) * factor, (image.shape[1] // factor) * factor
    if h == 0 or w == 0:
        raise ScatterLabError(f"the photograph ({image.shape[1]}×{image.shape[0]}) is smaller than one "
                              f"{factor}×{factor} block")
    return image[:h, :w].reshape(h // factor, factor, w // factor, factor, -1).mean(axis=(1, 3))


def fit_liquid(photo: np.ndarray, region: Region, *, description: LiquidGlassScene = LiquidGlassScene(),
               parameters: Sequence[str] = ("concentration", "storage_days"), method: str = "grid+refine",
               width: int = 64, spp: int = 128, integrator: str | None = None, seed: int = 0,
               progress: bool = True, renderer=None) -> FitResult:
    """Analysis by synthesis of the glass of the description's liquid against ``photo`` (linear RGB)
    over ``region``; ``parameters`` are fit names (:func:`fit_parameters`).

    Renders at ``width`` pixels across (the photograph is block-averaged to match), two
    independent seeds per point (see :mod:`scatterlab.fit.synthesis`), exposure matched over
    the whole image. ``renderer`` builds the renderer (default :class:`LiquidRenderer`, in this
    process; :mod:`scatterlab.distributed.fit` passes one that renders on workers).
    """
    available = fit_parameters(description.liquid.liquid())
    unknown = [p for p in parameters if p not in available]
    if unknown or not parameters:
        raise ScatterLabError(f"unknown fit parameter(s) {', '.join(unknown) or '(none given)'}; "
                              f"choose from {', '.join(available)}")
    photo = np.asarray(photo, dtype=np.float64)
    factor = max(1, photo.shape[1] // width)
    selected = region.select(photo.shape)  # checks the patch or mask against the full photograph
    if region.mask is not None:
        scaled = Region(mask=downsample(selected[..., None].astype(float), factor)[..., 0] >= 0.5)
    else:
        scaled = region.scaled(1 / factor, 1 / factor)
    small = downsample(photo, factor)
    scaled.select(small.shape)
    if abs(small.shape[1] / small.shape[0] - photo.shape[1] / photo.shape[0]) > 0.05:
        raise ScatterLabError("the photograph's aspect ratio changes too much when reduced; use a larger --width")
    build = renderer or LiquidRenderer
    render = build(description, width=small.shape[1], height=small.shape[0], spp=spp, integrator=integrator)
    return analysis_by_synthesis(render, small, scaled, [available[p] for p in parameters], method=method,
                                 seed=seed, progress=progress)


def plot_landscape(result: FitResult, path, *, log_x: bool = False, overwrite: bool = False):
    """Cost against the first parameter, one line per value of the second (the thesis' Table 2 / Fig. 4)."""
    from scatterlab.plotting import pyplot, save_figure

    names = result.parameter_names
    fig, ax = pyplot().subplots(figsize=(6.2, 4.2), constrained_layout=True)
    first = names[0]
    groups = sorted({row[names[1]] for row in result.table}) if len(names) > 1 else [None]
    for value in groups:
        rows = sorted((r for r in result.table if value is None or r[names[1]] == value), key=lambda r: r[first])
        label = f"{names[1]} = {value:g}" if value is not None else None
        ax.plot([r[first] for r in rows], [r["cost"] for r in rows], "o-", label=label)
    ax.axhline(result.error + result.noise_floor, color="grey", ls=":", label="best + noise floor")
    ax.axvline(result.estimate[first], color="k", lw=0.8)
    if log_x:
        ax.set_xscale("log")
    if first in result.uncertainty:
        ax.axvspan(*result.uncertainty[first], color="k", alpha=0.08, label="uncertainty")
    ax.set_xlabel(first)
    ax.set_ylabel("weighted RMSE over the region (noise-free estimate)")
    ax.legend(fontsize=8)
    return save_figure(fig, path, overwrite=overwrite)
