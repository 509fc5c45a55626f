"""Adaptive sampling: more passes where the image is noisy, by a plan fixed before the image's first sample.

A glass of juice is a small, slow and noisy part of its picture (at 400×300 the liquid is 8 % of the
pixels, about half of a pass's time, and nearly all of its visible noise); the table and the backdrop
converge long before it. :class:`AdaptiveRenderer` first renders a small **pilot** — a sparse grid of
pixels (every ``PILOT_STRIDE``-th row and column) in a few independent sub-passes — estimates from it
each tile's visible noise (the noise after the sRGB encoding of the display) and gives each tile a
period: the noisiest tiles are in every pass, a tile with half of their noise in every fourth, …, down
to one pass in ``max_period``. The rest is progressive rendering as :class:`ProgressiveRenderer` does it.

Why it stays unbiased (what adaptive samplers that stop a pixel on its own running variance are not:
a pixel that has not yet met its rare bright paths looks converged and stops low):
- the plan depends on the pilot's samples alone, and the pilot never enters the image;
- a pass renders the planned tiles *and* every pixel within the reconstruction filter's reach of them
  (:func:`~scatterlab.render.pixel_passes.filter_margin`), but adds only the planned tiles' sums, so each
  pass a pixel receives is distributed exactly as a full pass is there.
A pixel's value is thus the estimate a uniform render with that pixel's sample count gives
(``spp_map``), and ``spp`` counts the samples of the most-sampled tiles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.render.pixel_passes import check_sampling_integrator, filter_margin, render_pixel_sums
from scatterlab.render.progressive import ProgressiveRenderer

TILE = 16
PILOT_STRIDE = 4
PILOT_PASSES = 8
PILOT_SPP = 4
MAX_PERIOD = 16
_PILOT_SEED_OFFSET = 2**30  # the pilot's seeds never meet the passes' (seed, seed + 1, …)


@dataclass(frozen=True)
class SamplingPlan:
    """Each tile's period (a power of two: the tile is in every ``period``-th pass) and phase."""

    periods: np.ndarray
    phases: np.ndarray
    tile: int
    shape: tuple[int, int]

    def pixels_in_pass(self, index: int) -> np.ndarray:
        """(height, width) bool: the pixels whose tiles pass ``index`` renders (pass 0 renders all)."""
        tiles = np.ones_like(self.periods, dtype=bool) if index == 0 else (index + self.phases) % self.periods == 0
        height, width = self.shape
        return np.repeat(np.repeat(tiles, self.tile, axis=0), self.tile, axis=1)[:height, :width]

    def relative_cost(self) -> float:
        """The samples of a pass, averaged over a period, ÷ those of a full pass."""
        height, width = self.shape
        share = self.pixels_in_pass(0).astype(float)
        share *= np.repeat(np.repeat(1.0 / self.periods, self.tile, axis=0), self.tile, axis=1)[:height, :width]
        return float(share.mean())


def srgb_slope(linear: np.ndarray) -> np.ndarray:
    """d(sRGB encoding)/d(linear value) (IEC 61966-2-1): 12.92 in the linear toe, 1.055/2.4 · x^(1/2.4 − 1) above
    it, 0 at and above 1 (the display clips, so noise there is invisible)."""
    x = np.nan_to_num(np.asarray(linear, dtype=float), nan=0.0)
    power = 1.055 / 2.4 * np.maximum(x, 0.0031308) ** (1.0 / 2.4 - 1.0)
    return np.where(x >= 1.0, 0.0, np.where(x <= 0.0031308, 12.92, power))


def plan_from_pilot(values: np.ndarray, rows: np.ndarray, columns: np.ndarray, shape: tuple[int, int], *,
                    tile: int = TILE, max_period: int = MAX_PERIOD) -> SamplingPlan:
    """The plan from the pilot's pixel values ``values`` (sub-passes, pilot rows, pilot columns, RGB) at the
    image rows ``rows`` and columns ``columns`` of an image of ``shape`` (height, width).

    A pilot pixel's noise is the noise one sees: a sub-pass's standard deviation per channel times the slope
    of the sRGB encoding at the pixel's mean (0 where the display clips), RMS over the channels; a tile's is
    the median of its pilot pixels' (one firefly in the pilot does not make a tile noisy). To bring every
    tile to the same visible error, a tile needs samples ∝ its noise squared: periods ∝ (noisiest tile's ÷
    its own)², rounded to powers of two in log scale, 1 … ``max_period``; then each tile takes its
    neighbours' shortest period, so that the noisy region's edges, which the sparse pilot may miss, are
    sampled as densely as its inside.
    """
    if values.ndim != 4 or values.shape[0] < 2 or values.shape[1:3] != (rows.size, columns.size):
        raise ScatterLabError(f"pilot values of shape {values.shape} do not match {rows.size}×{columns.size} "
                              "pilot pixels with at least two sub-passes")
    if max_period < 1 or max_period & (max_period - 1):
        raise ScatterLabError(f"the longest period must be a power of two ≥ 1, got {max_period}")
    from scipy.ndimage import maximum_filter, median

    height, width = shape
    tiles = (-(-height // tile), -(-width // tile))
    visible = np.sqrt(np.mean((values.std(axis=0, ddof=1) * srgb_slope(values.mean(axis=0))) ** 2, axis=-1))
    labels = (rows[:, None] // tile) * tiles[1] + columns[None, :] // tile
    present = np.unique(labels)
    noise = np.full(tiles[0] * tiles[1], np.nan)
    noise[present] = median(np.nan_to_num(visible, nan=np.inf), labels, present)
    noise = noise.reshape(tiles)
    finite = np.isfinite(noise)
    top = float(noise[finite].max()) if finite.any() else 0.0
    if not top > 0.0:
        periods = np.ones(tiles, dtype=np.int64)
    else:
        # a tile without pilot pixels (or with undefined noise) is sampled in every pass
        rate = np.where(finite, noise / top, 1.0) ** 2
        rate = maximum_filter(rate, size=3, mode="nearest")
        exponent = np.clip(np.round(-np.log2(np.maximum(rate, 1e-30))), 0, np.log2(max_period))
        periods = (2 ** exponent).astype(np.int64)
    # spread each period's tiles evenly over its passes (Knuth's multiplicative hash of the tile index)
    phases = (np.arange(periods.size, dtype=np.uint64) * np.uint64(2654435761)) % np.uint64(2**32)
    phases = phases.reshape(tiles).astype(np.int64) % periods
    return SamplingPlan(periods, phases, tile, (height, width))


class AdaptiveRenderer(ProgressiveRenderer):
    """:class:`ProgressiveRenderer` whose passes follow a :class:`SamplingPlan` made from a discarded pilot.

    ``run`` and its stopping rules are the progressive renderer's; ``spp`` counts the most-sampled tiles'
    samples and ``spp_map`` every pixel's. Scenes with a sampling integrator only (the liquid glass, the
    tabletop, …): the passes go through :func:`~scatterlab.render.pixel_passes.render_pixel_sums`.
    """

    def __init__(self, scene: Any, *, spp_per_pass: int = 4, seed: int = 0, tile: int = TILE,
                 max_period: int = MAX_PERIOD) -> None:
        super().__init__(scene, spp_per_pass=spp_per_pass, seed=seed)
        check_sampling_integrator(scene)
        if not isinstance(tile, int) or tile < PILOT_STRIDE:
            raise ScatterLabError(f"tiles must be at least {PILOT_STRIDE} pixels wide, got {tile!r}")
        if not isinstance(max_period, int) or max_period < 1 or max_period & (max_period - 1):
            raise ScatterLabError(f"the longest period must be a power of two ≥ 1, got {max_period!r}")
        width, height = (int(v) for v in scene.sensors()[0].film().crop_size())
        self.shape = (height, width)
        self.tile, self.max_period = tile, max_period
        self.margin = filter_margin(scene)
        self.plan: SamplingPlan | None = None
        self._sums = np.zeros((height, width, 4))
        self._counts = np.zeros((height, width), dtype=np.int64)

    def reset(self) -> None:
        super().reset()
        self.plan = None
        self._sums[:] = 0.0
        self._counts[:] = 0

    @property
    def spp_map(self) -> np.ndarray | None:
        return None if self.passes == 0 else self._counts * self.spp_per_pass

    def make_plan(self) -> SamplingPlan:
        """Render the pilot (PILOT_PASSES sub-passes of PILOT_SPP samples on the sparse grid) and plan."""
        height, width = self.shape
        rows, columns = np.arange(PILOT_STRIDE // 2, height, PILOT_STRIDE), np.arange(PILOT_STRIDE // 2, width, PILOT_STRIDE)
        pixels = (rows[:, None] * width + columns[None, :]).ravel()
        values = []
        for k in range(PILOT_PASSES):
            sums = render_pixel_sums(self.scene, pixels, spp=PILOT_SPP, seed=self.seed + _PILOT_SEED_OFFSET + k)
            pilot = sums[rows][:, columns]
            values.append(pilot[..., :3] / pilot[..., 3:])
        return plan_from_pilot(np.array(values), rows, columns, self.shape, tile=self.tile, max_period=self.max_period)

    def _render(self) -> tuple[np.ndarray, np.ndarray]:
        if self.plan is None:
            self.plan = self.make_plan()
        planned = self.plan.pixels_in_pass(self.passes)
        rendered = planned
        if self.margin:
            from scipy.ndimage import maximum_filter

            rendered = maximum_filter(planned, size=2 * self.margin + 1, mode="constant")
        sums = render_pixel_sums(self.scene, np.flatnonzero(rendered), spp=self.spp_per_pass, seed=self.seed + self.passes)
        return planned, sums

    def _accumulate(self, rendered: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        planned, sums = rendered
        self.passes += 1
        self.spp += self.spp_per_pass
        self._sums[planned] += sums[planned]
        self._counts += planned
        with np.errstate(invalid="ignore", divide="ignore"):
            self._mean = (self._sums[..., :3] / self._sums[..., 3:]).astype(np.float32)
        return self._mean
