"""A labelled contact sheet of juice renderings over two production parameters (thesis Fig. 3)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from scatterlab.render.integrators import DEFAULT_INTEGRATOR
from scatterlab.render.io import to_srgb8
from scatterlab.render.progressive import ProgressiveRenderer
from scatterlab.render.scenes.juice_glass import JuiceGlassScene, load_scene, scene_optics, update_juice


def render_juice_grid(description: JuiceGlassScene, concentrations: Sequence[float], storage_days: Sequence[float],
                      out: str | os.PathLike, *, width: int = 160, height: int = 120, spp: int = 64,
                      time_limit_s: float | None = None, spp_per_pass: int = 4, seed: int = 0,
                      integrator: str = DEFAULT_INTEGRATOR, max_depth: int = 256, variant: str | None = None,
                      progress: bool = True, overwrite: bool = False) -> tuple[Path, list[dict]]:
    """Render every (storage period, concentration) cell and save the sheet to ``out`` (PNG).

    One Mitsuba scene is loaded; each cell only changes the juice medium, so the kernels
    compile once. Ctrl-C stops early and saves the cells rendered so far.
    """
    cells = [(days, c) for days in storage_days for c in concentrations]
    variants = [description.with_juice(concentration_g_per_l=c, storage_days=d) for d, c in cells]
    optics = [scene_optics(v) for v in variants]  # validate every cell before rendering any
    scene = load_scene(variants[0], width=width, height=height, optics=optics[0], integrator=integrator,
                       max_depth=max_depth, variant=variant)
    images: list[np.ndarray | None] = [None] * len(cells)
    summary = []
    bar = _cell_bar(len(cells), progress)
    try:
        for i, ((days, c), cell_optics) in enumerate(zip(cells, optics)):
            update_juice(scene, cell_optics.juice)
            result = ProgressiveRenderer(scene, spp_per_pass=spp_per_pass, seed=seed).run(
                spp=spp, time_limit_s=time_limit_s, progress=False)
            images[i] = result.image
            summary.append({"concentration_g_per_l": c, "storage_days": days, "spp": result.spp,
                            "seconds": result.seconds})
            if bar is not None:
                bar.update(1)
            if result.interrupted:
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        print("scatterlab: interrupted; saving the cells rendered so far", file=sys.stderr)
    finally:
        if bar is not None:
            bar.close()
    path = _save_sheet(images, concentrations, storage_days, out, overwrite=overwrite)
    return path, summary


def _cell_bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="cell", desc="juice grid", file=sys.stderr, dynamic_ncols=True)


def _save_sheet(images: list[np.ndarray | None], concentrations: Sequence[float], storage_days: Sequence[float],
                out: str | os.PathLike, *, overwrite: bool) -> Path:
    from scatterlab.plotting import pyplot, save_figure

    plt = pyplot()
    rows, cols = len(storage_days), len(concentrations)
    height, width = next(img.shape[:2] for img in images if img is not None) if any(i is not None for i in images) else (120, 160)
    fig, axes = plt.subplots(rows, cols, figsize=(1.6 * cols * width / 160 + 0.6, 1.3 * rows * height / 120 + 0.6),
                             squeeze=False, constrained_layout=True)
    for index, ax in enumerate(axes.ravel()):
        image = images[index]
        ax.imshow(to_srgb8(image) if image is not None else np.full((height, width, 3), 128, np.uint8))
        ax.set_xticks([])
        ax.set_yticks([])
        r, c = divmod(index, cols)
        if r == 0:
            ax.set_title(f"{concentrations[c]:g} g/l", fontsize=9)
        if c == 0:
            ax.set_ylabel(f"{storage_days[r]:g} days", fontsize=9)
        if image is None:
            ax.text(0.5, 0.5, "not rendered", ha="center", va="center", transform=ax.transAxes, fontsize=8)
    fig.suptitle("apple juice: concentration × storage", fontsize=9)
    return save_figure(fig, out, dpi=110, overwrite=overwrite)
