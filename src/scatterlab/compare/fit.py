"""Analysis by synthesis: find scene parameters whose rendering best matches a photograph.

The renderer is any function ``render(params: dict, seed: int) -> image``. The cost is the
RMSE over a region between the photograph and the *expected* rendering, after matching
exposure over the whole image (the photograph's exposure is unknown; the scale is a ratio
of sums, as the thesis scales its light). Low-sample renders are noisy, and a plain RMSE
adds their variance to the cost — which grows with scattering and would bias the fit
towards clear media. Each point is therefore rendered twice with independent seeds and
the cost is √mean((s·r₁ − p)(s·r₂ − p)), whose expectation is the squared error of the
mean rendering. Seeds are fixed — common random numbers — so the cost varies smoothly
with the parameters, and renders are cached. A grid scan (the thesis' Table 2 /
Fig. 11) is optionally refined with a bounded derivative-free optimiser (scipy).

The result carries an uncertainty: the range of each parameter whose cost lies within
the noise floor of the best one (how much the cost at the best parameters moves when
the seeds change). A range spanning most of a parameter's bounds means the landscape
is flat along it — the parameter is not identifiable from this region — and the result
says so instead of reporting a falsely precise value.
"""

from __future__ import annotations

import itertools
import sys
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError

Renderer = Callable[[dict, int], np.ndarray]
FLAT_FRACTION = 0.5
#: Seed pairs rendered at the estimate to measure the cost's noise floor.
NOISE_SEED_PAIRS = 4


@dataclass(frozen=True)
class FitParameter:
    """A parameter to estimate: bounds, the grid to scan, and whether it only takes grid values."""

    name: str
    low: float
    high: float
    grid: tuple[float, ...]
    discrete: bool = False

    def __post_init__(self) -> None:
        if not self.low < self.high or not self.grid or any(not self.low <= g <= self.high for g in self.grid):
            raise ScatterLabError(f"parameter {self.name}: need low < high and grid values inside [{self.low}, {self.high}]")


@dataclass
class FitResult:
    estimate: dict[str, float]
    error: float
    table: list[dict]
    uncertainty: dict[str, tuple[float, float]]
    noise_floor: float
    renders: int
    method: str
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"estimate": self.estimate, "error": self.error, "table": self.table,
                "uncertainty": {k: list(v) for k, v in self.uncertainty.items()}, "noise_floor": self.noise_floor,
                "renders": self.renders, "method": self.method, "warnings": self.warnings}


class CachedRenderer:
    """Memoises renders by (rounded parameters, seed) and counts the real ones."""

    def __init__(self, render: Renderer) -> None:
        self._render = render
        self._cache: dict[tuple, np.ndarray] = {}
        self.renders = 0

    def __call__(self, params: dict, seed: int) -> np.ndarray:
        key = (tuple(sorted((k, round(float(v), 9)) for k, v in params.items())), seed)
        if key not in self._cache:
            self._cache[key] = np.asarray(self._render(dict(params), seed), dtype=np.float64)
            self.renders += 1
        return self._cache[key]


def block_means(image: np.ndarray, mask: np.ndarray, block: int) -> np.ndarray:
    """Means of the masked pixels over ``block``×``block`` tiles, (tiles, 3): averaging before
    comparing tames the heavy-tailed noise of low-sample volumetric renders."""
    height, width = mask.shape
    ty, tx = np.arange(height) // block, np.arange(width) // block
    tile = (ty[:, None] * (tx.max() + 1) + tx[None, :])[mask]
    counts = np.bincount(tile)
    sums = np.stack([np.bincount(tile, weights=image[..., c][mask]) for c in range(3)], axis=1)
    keep = counts > 0
    return sums[keep] / counts[keep, None]


def exposure_ratio(first: np.ndarray, second: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float:
    """Reference / rendering ratio of the sums over ``mask`` (the thesis' exposure scaling)."""
    return float(reference[mask].sum() / max(0.5 * (first[mask].sum() + second[mask].sum()), 1e-30))


def cost(first: np.ndarray, second: np.ndarray, reference: np.ndarray, mask: np.ndarray, *,
         exposure_mask: np.ndarray | None = None, block: int = 4) -> float:
    """Noise-free RMSE over the mask (at ``block``-pixel resolution) from two independent renders.

    With ``exposure_mask`` the renders are first scaled to the reference's exposure over those
    pixels — over the whole image or the background, never over the region being fitted
    alone, or the scale would absorb the very brightness change the fit must detect.
    """
    scale = exposure_ratio(first, second, reference, exposure_mask) if exposure_mask is not None else 1.0
    a, b, p = (block_means(image, mask, block) for image in (first, second, reference))
    mse = float(np.mean((scale * a - p) * (scale * b - p)))  # unbiased, so it may dip below 0 by noise
    return float(np.copysign(np.sqrt(abs(mse)), mse))


def analysis_by_synthesis(render: Renderer, reference: np.ndarray, region: Region, parameters: Sequence[FitParameter],
                          *, method: str = "grid+refine", seed: int = 0, exposure_region: Region | None = Region(),
                          max_refine_renders: int = 24, progress: bool = True) -> FitResult:
    """Grid scan, then (``grid+refine``) bounded refinement of the continuous parameters.

    ``exposure_region`` (default: the whole image; None: no exposure matching) is where the
    rendering's exposure is matched to the photograph's before the cost is taken over ``region``.
    """
    if method not in ("grid", "grid+refine"):
        raise ScatterLabError(f"method must be 'grid' or 'grid+refine' here, got {method!r}")
    reference = np.asarray(reference, dtype=np.float64)
    mask = region.select(reference.shape)
    exposure_mask = exposure_region.select(reference.shape) if exposure_region is not None else None
    cached = CachedRenderer(render)
    names = [p.name for p in parameters]

    def evaluate(values: dict, base: int = seed) -> float:
        return cost(cached(values, base), cached(values, base + 1), reference, mask, exposure_mask=exposure_mask)

    table = []
    points = list(itertools.product(*(p.grid for p in parameters)))
    for i, point in enumerate(points):
        values = dict(zip(names, point))
        table.append({**values, "rmse": evaluate(values)})
        if progress:
            print(f"\rgrid {i + 1}/{len(points)}", end="", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    best = min(table, key=lambda row: row["rmse"])
    estimate = {n: float(best[n]) for n in names}
    evaluations = [(dict(estimate), best["rmse"])]
    if method == "grid+refine":
        estimate, extra = _refine(evaluate, parameters, estimate, max_refine_renders)
        evaluations += extra
    error = evaluate(estimate)
    # How far the cost moves when only the seeds change: the spread over independent seed pairs.
    noise = float(np.std([error] + [evaluate(estimate, seed + 2 * k) for k in range(1, NOISE_SEED_PAIRS)], ddof=1))
    samples = [({n: row[n] for n in names}, row["rmse"]) for row in table] + evaluations
    uncertainty, warnings = _uncertainty(parameters, samples, error, noise)
    return FitResult(estimate, error, table, uncertainty, noise, cached.renders, method, warnings)


def _refine(evaluate: Callable[[dict], float], parameters: Sequence[FitParameter], start: dict, budget: int):
    from scipy import optimize

    free = [p for p in parameters if not p.discrete]
    if not free:
        return start, []
    seen: list[tuple[dict, float]] = []

    def local_bounds(p: FitParameter) -> tuple[float, float]:
        grid = sorted(p.grid)
        i = grid.index(start[p.name]) if start[p.name] in grid else None
        if i is None:
            return p.low, p.high
        return (grid[i - 1] if i > 0 else p.low), (grid[i + 1] if i + 1 < len(grid) else p.high)

    def f(x: np.ndarray) -> float:
        values = {**start, **{p.name: float(v) for p, v in zip(free, np.atleast_1d(x))}}
        e = evaluate(values)
        seen.append((values, e))
        return e

    bounds = [local_bounds(p) for p in free]
    if len(free) == 1:  # bounded Brent between the best grid point's neighbours
        low, high = bounds[0]
        optimize.minimize_scalar(f, bounds=(low, high), method="bounded",
                                 options={"maxiter": budget, "xatol": 1e-3 * (high - low)})
    else:
        optimize.minimize(f, x0=[start[p.name] for p in free], method="Powell", bounds=bounds,
                          options={"maxfev": budget, "xtol": 1e-3})
    best_values, _ = min(seen + [(start, evaluate(start))], key=lambda item: item[1])
    return {k: float(v) for k, v in best_values.items()}, seen


def _uncertainty(parameters: Sequence[FitParameter], samples: list[tuple[dict, float]], error: float, noise: float):
    threshold = error + noise
    ranges, warnings = {}, []
    for p in parameters:
        within = [values[p.name] for values, e in samples if e <= threshold]
        low, high = (min(within), max(within)) if within else (p.low, p.high)
        ranges[p.name] = (float(low), float(high))
        span = (high - low) / (p.high - p.low)
        if span >= FLAT_FRACTION:
            warnings.append(f"the error landscape is flat along {p.name}: values {low:g}–{high:g} fit within the "
                            f"noise floor, so {p.name} is not identifiable from this region")
    return ranges, warnings
