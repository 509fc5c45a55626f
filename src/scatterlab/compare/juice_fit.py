"""Estimate the juice's production parameters from a photograph of the juice glass (paper I §5).

A :class:`JuiceRenderer` keeps one loaded scene and only updates its media between
renders (no rebuild, no recompilation), so a grid scan costs its samples only. The
photograph is reduced to the fit's render resolution by averaging whole blocks of
pixels (it must show the scene's framing); the patch scales with it.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from scatterlab.compare.fit import FitParameter, FitResult, analysis_by_synthesis
from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError
from scatterlab.materials.apple_juice import STORAGE_DAYS
from scatterlab.optics import CROWN_GLASS_SIGMA_A_PER_M
from scatterlab.render.scenes.juice_glass import JuiceGlassScene

#: What ``fit_juice`` can estimate: bounds and the grid scanned (storage periods are the
#: measured ones of paper I, Table 1; concentrations span the thesis' Fig. 3 range).
JUICE_PARAMETERS = {
    "concentration": FitParameter("concentration", 0.02, 4.0, (0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.8, 1.2, 2.0, 4.0),
                                  log_scale=True),
    "storage_days": FitParameter("storage_days", STORAGE_DAYS[0], STORAGE_DAYS[-1], STORAGE_DAYS, discrete=True),
    "glass_absorption_scale": FitParameter("glass_absorption_scale", 0.0, 400.0, (0.0, 8.0, 25.0, 50.0, 100.0, 200.0, 400.0)),
    # One channel of the glass's absorption coefficient at a time (paper II, Fig. 11).
    **{name: FitParameter(name, 0.0, 400.0, (0.0, 25.0, 50.0, 100.0, 200.0, 400.0)) for name in
       ("glass_sigma_a_red_per_m", "glass_sigma_a_green_per_m", "glass_sigma_a_blue_per_m")},
}
GLASS_CHANNELS = ("glass_sigma_a_red_per_m", "glass_sigma_a_green_per_m", "glass_sigma_a_blue_per_m")


class JuiceRenderer:
    """``render(params, seed) → image`` for :func:`analysis_by_synthesis` on the juice glass."""

    def __init__(self, description: JuiceGlassScene, *, width: int, height: int, spp: int,
                 integrator: str | None = None, pixel_filter: str = "box") -> None:
        from scatterlab.render.integrators import DEFAULT_INTEGRATOR
        from scatterlab.render.scenes.juice_glass import load_scene

        if spp < 1:
            raise ScatterLabError(f"samples per pixel must be ≥ 1, got {spp}")
        self.description, self.spp = description, spp
        self.scene = load_scene(description, width=width, height=height, integrator=integrator or DEFAULT_INTEGRATOR,
                                pixel_filter=pixel_filter)
        self._differentiable = None  # prbvolpath, loaded on the first gradient

    def __call__(self, params: dict, seed: int) -> np.ndarray:
        from scatterlab.render.backend import render

        self._set_point(params)
        return np.asarray(render(self.scene, spp=self.spp, seed=seed), dtype=np.float64)

    def _set_point(self, params: dict) -> None:
        """Set the media of the loaded scene to the parameters (the description's values otherwise)."""
        from scatterlab.render.scenes.juice_glass import scene_optics, update_glass_absorption, update_juice

        update_juice(self.scene, scene_optics(self._described(params)).juice)
        if "glass_absorption_scale" in params or any(c in params for c in GLASS_CHANNELS):
            # Otherwise the glass stays as loaded from the description.
            update_glass_absorption(self.scene, tuple(self._glass_sigma_a(params)))

    def _described(self, params: dict, **juice_changes) -> JuiceGlassScene:
        """The description with the juice at the parameters (and ``juice_changes``)."""
        juice = self.description.juice
        return self.description.with_juice(**{
            "concentration_g_per_l": float(params.get("concentration", juice.concentration_g_per_l)),
            "storage_days": float(params.get("storage_days", juice.storage_days)), **juice_changes})

    def _glass_sigma_a(self, params: dict) -> list[float]:
        """The glass's RGB absorption (m⁻¹): a channel parameter, else the (fitted or described) scale × crown glass."""
        scale = float(params.get("glass_absorption_scale", self.description.glass.absorption_scale))
        return [float(params.get(c, scale * s)) for c, s in zip(GLASS_CHANNELS, CROWN_GLASS_SIGMA_A_PER_M)]

    def cost_gradient(self, params: dict, seed: int, names: Sequence[str], adjoint: np.ndarray) -> np.ndarray:
        """d/dθ Σ adjoint·image for the juice's concentration and the glass's per-channel absorption,
        by reverse-mode rendering with Mitsuba's ``prbvolpath`` (path replay; Vicini et al. 2021)."""
        import drjit as dr

        from scatterlab.render.backend import mitsuba
        from scatterlab.render.scenes.juice_glass import (GLASS_MEDIUM, JUICE_MEDIUM, scene_optics,
                                                          set_differentiable_medium)

        unsupported = [n for n in names if n != "concentration" and n not in GLASS_CHANNELS]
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

        if "concentration" in variables:
            c = float(params["concentration"])
            at = [scene_optics(self._described(params, concentration_g_per_l=x)).juice for x in (c, c * 1.01)]
            slope_s = (at[1].sigma_s_per_m - at[0].sigma_s_per_m) / (0.01 * c)  # σs, σa affine in C (Mie, paper I)
            slope_a = (at[1].sigma_a_per_m - at[0].sigma_a_per_m) / (0.01 * c)
            offset = variables["concentration"] - c
            set_differentiable_medium(scene_params, JUICE_MEDIUM, colour(at[0].sigma_s_per_m) + offset * colour(slope_s),
                                      colour(at[0].sigma_a_per_m) + offset * colour(slope_a))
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


def fit_juice(photo: np.ndarray, region: Region, *, description: JuiceGlassScene = JuiceGlassScene(),
              parameters: Sequence[str] = ("concentration", "storage_days"), method: str = "grid+refine",
              width: int = 64, spp: int = 128, integrator: str | None = None, seed: int = 0,
              progress: bool = True) -> FitResult:
    """Analysis by synthesis of the juice glass against ``photo`` (linear RGB) over ``region``.

    Renders at ``width`` pixels across (the photograph is block-averaged to match), two
    independent seeds per point (see :mod:`scatterlab.compare.fit`), exposure matched over
    the whole image.
    """
    unknown = [p for p in parameters if p not in JUICE_PARAMETERS]
    if unknown or not parameters:
        raise ScatterLabError(f"unknown fit parameter(s) {', '.join(unknown) or '(none given)'}; "
                              f"choose from {', '.join(JUICE_PARAMETERS)}")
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
    renderer = JuiceRenderer(description, width=small.shape[1], height=small.shape[0], spp=spp, integrator=integrator)
    return analysis_by_synthesis(renderer, small, scaled, [JUICE_PARAMETERS[p] for p in parameters], method=method,
                                 seed=seed, progress=progress)


def plot_landscape(result: FitResult, path, *, overwrite: bool = False):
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
    if first == "concentration":
        ax.set_xscale("log")
    if first in result.uncertainty:
        ax.axvspan(*result.uncertainty[first], color="k", alpha=0.08, label="uncertainty")
    ax.set_xlabel(first)
    ax.set_ylabel("weighted RMSE over the region (noise-free estimate)")
    ax.legend(fontsize=8)
    return save_figure(fig, path, overwrite=overwrite)
