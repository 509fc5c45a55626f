"""A labelled contact sheet of liquid renderings over one or two production parameters (thesis Fig. 3)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.render.integrators import DEFAULT_INTEGRATOR
from scatterlab.render.io import to_srgb8
from scatterlab.render.progressive import ProgressiveRenderer
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, load_scene, scene_optics, update_liquid

#: (parameter key or CLI name, values) of one axis of the sheet.
Axis = tuple[str, Sequence[float]]


def render_grid(description: LiquidGlassScene, columns: Axis, rows: Axis | None, out: str | os.PathLike, *,
                width: int = 160, height: int = 120, spp: int = 64, time_limit_s: float | None = None,
                spp_per_pass: int = 4, seed: int = 0, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = 256,
                variant: str | None = None, progress: bool = True, overwrite: bool = False) -> tuple[Path, list[dict]]:
    """Render the scene's liquid at every (row, column) value pair and save the sheet to ``out`` (PNG).

    Any two parameters of the liquid (or one: ``rows=None``). One Mitsuba scene is loaded; each
    cell only changes the liquid medium, so the kernels compile once. Ctrl-C stops early and
    saves the cells rendered so far.
    """
    liquid = description.liquid.liquid()
    column = liquid.parameter(columns[0])
    row = liquid.parameter(rows[0]) if rows else None
    if row is not None and row.key == column.key:
        raise ScatterLabError(f"vary two different parameters, not {column.flag} twice")
    for parameter in (column, row):
        if parameter is not None and parameter.kind != "number":
            raise ScatterLabError(f"{parameter.flag} is on or off; vary a number parameter")
    row_values = list(rows[1]) if rows else [None]
    cells = [{column.key: c, **({row.key: r} if row else {})} for r in row_values for c in columns[1]]
    variants = [description.with_liquid(**cell) for cell in cells]
    optics = [scene_optics(v) for v in variants]  # validate every cell before rendering any
    scene = load_scene(variants[0], width=width, height=height, optics=optics[0], integrator=integrator,
                       max_depth=max_depth, variant=variant)
    images: list[np.ndarray | None] = [None] * len(cells)
    summary = []
    bar = _cell_bar(len(cells), progress, liquid.title.lower())
    try:
        for i, (cell, cell_optics) in enumerate(zip(cells, optics)):
            update_liquid(scene, cell_optics.liquid, spectral=cell_optics.liquid_spectral)
            result = ProgressiveRenderer(scene, spp_per_pass=spp_per_pass, seed=seed).run(
                spp=spp, time_limit_s=time_limit_s, progress=False)
            images[i] = result.image
            summary.append({**cell, "spp": result.spp, "seconds": result.seconds})
            if bar is not None:
                bar.update(1)
            if result.interrupted:
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        print("scatterlab: interrupted; saving the cells rendered so far", file=sys.stderr)
    finally:
        if bar is not None:
            bar.close()
    labels = ([f"{c:g} {column.unit}".strip() for c in columns[1]],
              [f"{r:g} {row.unit}".strip() for r in row_values] if row else [""])
    title = f"{liquid.title.lower()}: {column.label}" + (f" × {row.label}" if row else "")
    path = save_sheet(images, labels, title, out, overwrite=overwrite)
    return path, summary


def _cell_bar(total: int, enabled: bool, name: str):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="cell", desc=f"{name} grid", file=sys.stderr, dynamic_ncols=True)


def save_sheet(images: list[np.ndarray | None], labels: tuple[list[str], list[str]], title: str,
                out: str | os.PathLike, *, overwrite: bool) -> Path:
    from scatterlab.plotting import pyplot, save_figure

    plt = pyplot()
    column_labels, row_labels = labels
    rows, cols = len(row_labels), len(column_labels)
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
            ax.set_title(column_labels[c], fontsize=9)
        if c == 0:
            ax.set_ylabel(row_labels[r], fontsize=9)
        if image is None:
            ax.text(0.5, 0.5, "not rendered", ha="center", va="center", transform=ax.transAxes, fontsize=8)
    fig.suptitle(title, fontsize=9)
    return save_figure(fig, out, dpi=110, overwrite=overwrite)
