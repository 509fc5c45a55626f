"""Analysis by synthesis: find scene parameters whose rendering best matches a photograph.

The renderer is any function ``render(params: dict, seed: int) -> image``; with
``render.render_many([(params, seed), …]) -> [image, …]`` and ``render.batch_size`` it renders
grid points, Jacobian points and noise-floor seeds that many at a time (on an executor's
workers, :mod:`scatterlab.distributed.fit`) — the same images, so the same estimate. For the
``gradient`` method it also offers ``render.cost_gradient(params, seed, names, adjoint) -> (k,)``, the
derivative of Σ adjoint·image with respect to the named parameters (reverse-mode
differentiable rendering). Each point is
rendered with two independent seeds, and the cost (:mod:`scatterlab.fit.cost`)
estimates the error of the *expected* rendering. Seeds are fixed — common random
numbers — so the cost varies smoothly with the parameters, and renders are cached.

1. A grid scan (the thesis' Table 2 / Fig. 4 / Fig. 11) picks the discrete parameters and
   a starting point: one render pair per point.
2. ``grid+refine`` and ``gradient`` then refine the continuous parameters by weighted least
   squares on the mean rendering (:mod:`scatterlab.fit.refine`): Gauss–Newton with
   Jacobians from central differences, or Newton steps along the renderer's own gradients —
   ``REFINE_REPLICATES`` times from the grid's best point, each with its own seed pair.

The result carries an uncertainty: after refinement the ±2σ interval of the replicates'
pooled covariance (their mean sandwich plus their spread); for a grid alone the range whose
cost lies within the noise floor of the best point (how much the cost moves when only the
seeds change). An interval spanning most of a parameter's bounds means the landscape is flat
along it — the parameter is not identifiable from this region — and strongly correlated
parameters trade off against each other; the result says so instead of reporting a falsely
precise value.
"""

from __future__ import annotations

import itertools
import math
import sys
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from scatterlab.fit.cost import DEFAULT_BLOCK, block_adjoint, block_means, cost, exposure_ratio, noise_weights
from scatterlab.fit.refine import combine, refine
from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError

Renderer = Callable[[dict, int], np.ndarray]
METHODS = ("grid", "grid+refine", "gradient")
FLAT_FRACTION = 0.5
#: |correlation| above which two refined parameters are reported as trading off.
TRADE_OFF_CORRELATION = 0.9
#: A refined estimate whose cost exceeds the best grid point's by this many noise floors has diverged.
DIVERGED_NOISE_FLOORS = 3.0
#: Seed pairs rendered at the estimate to measure the cost's noise floor.
NOISE_SEED_PAIRS = 4
#: Independent refinements (each with its own seed pair) pooled into the estimate and its interval.
REFINE_REPLICATES = 2


@dataclass(frozen=True)
class FitParameter:
    """A parameter to estimate: bounds, the grid to scan, and whether it only takes grid values.

    ``log_scale`` parameters (positive, spanning decades) are refined in log θ.
    """

    name: str
    low: float
    high: float
    grid: tuple[float, ...]
    discrete: bool = False
    log_scale: bool = False

    def __post_init__(self) -> None:
        if not self.low < self.high or not self.grid or any(not self.low <= g <= self.high for g in self.grid):
            raise ScatterLabError(f"parameter {self.name}: need low < high and grid values inside [{self.low}, {self.high}]")
        if self.log_scale and self.low <= 0:
            raise ScatterLabError(f"parameter {self.name}: a log-scale parameter needs low > 0")

    def to_unit(self, value: float) -> float:
        return math.log(value) if self.log_scale else float(value)

    def from_unit(self, unit: float) -> float:
        return math.exp(unit) if self.log_scale else float(unit)

    def unit_derivative(self, value: float) -> float:
        """d value / d unit."""
        return float(value) if self.log_scale else 1.0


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

    @property
    def parameter_names(self) -> list[str]:
        return list(self.estimate)

    def to_dict(self) -> dict:
        return {"estimate": self.estimate, "error": self.error, "table": self.table,
                "uncertainty": {k: list(v) for k, v in self.uncertainty.items()}, "noise_floor": self.noise_floor,
                "renders": self.renders, "method": self.method, "warnings": self.warnings}


class CachedRenderer:
    """Memoises renders by (rounded parameters, seed) and counts the real ones (derivatives included)."""

    def __init__(self, render: Renderer) -> None:
        self._render = render
        self._cache: dict[tuple, np.ndarray] = {}
        self.renders = 0

    @staticmethod
    def _key(params: dict, seed: int) -> tuple:
        return tuple(sorted((k, round(float(v), 9)) for k, v in params.items())), seed

    def __call__(self, params: dict, seed: int) -> np.ndarray:
        key = self._key(params, seed)
        if key not in self._cache:
            self._cache[key] = np.asarray(self._render(dict(params), seed), dtype=np.float64)
            self.renders += 1
        return self._cache[key]

    def prefetch(self, requests: Sequence[tuple[dict, int]]) -> None:
        """Render the uncached (params, seed) requests together when the renderer can (its ``render_many``,
        e.g. on several workers); otherwise they are rendered one by one when asked for."""
        many = getattr(self._render, "render_many", None)
        if many is None:
            return
        missing = {}
        for params, seed in requests:
            key = self._key(params, seed)
            if key not in self._cache:
                missing[key] = (dict(params), seed)
        for key, image in zip(missing, many(list(missing.values()))):
            self._cache[key] = np.asarray(image, dtype=np.float64)
            self.renders += 1

    def cost_gradient(self, params: dict, seed: int, names: Sequence[str], adjoint: np.ndarray) -> np.ndarray:
        self.renders += 1
        return np.asarray(self._render.cost_gradient(dict(params), seed, list(names), adjoint), dtype=np.float64)


def analysis_by_synthesis(render: Renderer, reference: np.ndarray, region: Region, parameters: Sequence[FitParameter],
                          *, method: str = "grid+refine", seed: int = 0, exposure_region: Region | None = Region(),
                          max_refine_iterations: int = 4, block: int = DEFAULT_BLOCK, progress: bool = True) -> FitResult:
    """Grid scan, then (``grid+refine`` / ``gradient``) least-squares refinement of the continuous parameters.

    ``exposure_region`` (default: the whole image; None: no exposure matching) is where the
    rendering's exposure is matched to the photograph's before the cost is taken over ``region``.
    The table lists, per grid point, the plain noise-free ``rmse`` (the thesis' Table 2) and
    the weighted ``cost`` (:func:`~scatterlab.fit.cost.noise_weights`) the scan ranks by.
    """
    if method not in METHODS:
        raise ScatterLabError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if method == "gradient" and not hasattr(render, "cost_gradient"):
        raise ScatterLabError("the gradient method needs a differentiable renderer (with cost_gradient)")
    reference = np.asarray(reference, dtype=np.float64)
    mask = region.select(reference.shape)
    exposure_mask = exposure_region.select(reference.shape) if exposure_region is not None else None
    cached = CachedRenderer(render)
    names = [p.name for p in parameters]

    def pair(values: dict, base: int = seed) -> tuple[np.ndarray, np.ndarray]:
        return cached(values, base), cached(values, base + 1)

    def prefetch(points: Sequence[dict], bases: Sequence[int] = (seed,)) -> None:
        cached.prefetch([(values, b + k) for values in points for b in bases for k in (0, 1)])

    grid = [dict(zip(names, point)) for point in itertools.product(*(p.grid for p in parameters))]
    points = _scan(pair, prefetch, grid, getattr(render, "batch_size", 1), progress)
    interrupted = len(points) < len(grid)
    weights = noise_weights([pair(values) for values in points], mask, block)

    def evaluate(values: dict, base: int = seed) -> float:
        return cost(*pair(values, base), reference, mask, exposure_mask=exposure_mask, block=block, weights=weights)

    table = [{**values, "rmse": cost(*pair(values), reference, mask, exposure_mask=exposure_mask, block=block),
              "cost": evaluate(values)} for values in points]
    best = min(table, key=lambda row: row["cost"])
    estimate = {n: float(best[n]) for n in names}
    refined = None
    if method != "grid" and not interrupted and any(not p.discrete for p in parameters):
        if progress:
            print(f"refining ({method}, {REFINE_REPLICATES} replicates of ≤ {max_refine_iterations} steps) …",
                  file=sys.stderr, flush=True)
        replicates = []
        for k in range(REFINE_REPLICATES):
            problem = _LeastSquares(pair, cached, reference, mask, exposure_mask, weights, block, seed + 2 * k)
            replicates.append(refine(problem.residuals, parameters, estimate, max_iterations=max_refine_iterations,
                                     gradients=problem.gradients if method == "gradient" else None,
                                     prefetch=lambda points, base=seed + 2 * k: prefetch(points, (base,))))
        refined = combine(replicates, parameters, estimate)
        estimate = refined.estimate
    prefetch([estimate], [seed + 2 * k for k in range(NOISE_SEED_PAIRS)])
    error, noise = _error_and_noise_floor(evaluate, estimate, seed)
    warnings = []
    if refined is not None and error > best["cost"] + DIVERGED_NOISE_FLOORS * noise:
        warnings.append(f"the {method} refinement ended at a clearly worse point ({_describe(estimate)}, cost "
                        f"{error:.4g} against {best['cost']:.4g}): kept the best grid point; the derivatives are "
                        f"too noisy at this sample count")
        estimate, refined = {n: float(best[n]) for n in names}, None
        error, noise = _error_and_noise_floor(evaluate, estimate, seed)
    samples = [({n: row[n] for n in names}, row["cost"]) for row in table]
    uncertainty = _noise_floor_ranges(parameters, samples + [(estimate, error)], error + noise)
    if refined is not None:
        uncertainty.update(refined.interval)
        if not refined.identifiable:
            warnings.append("the rendering changes less than its noise near the estimate: more samples per pixel "
                            "(--spp) or a larger region are needed to refine it")
        free = [p.name for p in parameters if not p.discrete]
        for i, j in itertools.combinations(range(len(free)), 2):
            if abs(refined.correlation[i, j]) >= TRADE_OFF_CORRELATION:
                warnings.append(f"{free[i]} and {free[j]} trade off (correlation {refined.correlation[i, j]:+.2f}): "
                                f"this region cannot tell them apart")
    if interrupted:
        warnings.insert(0, f"interrupted after {len(points)} grid points: the table and the estimate cover those "
                           f"only, without refinement")
    warnings = _flat_warnings(parameters, uncertainty) + warnings
    return FitResult(estimate, error, table, uncertainty, noise, cached.renders, method, warnings)


@dataclass
class _LeastSquares:
    """Weighted residuals √w·(s·rᵢ − p) of each render of a pair, and the gradients of their products."""

    pair: Callable
    cached: CachedRenderer
    reference: np.ndarray
    mask: np.ndarray
    exposure_mask: np.ndarray | None
    weights: np.ndarray
    block: int
    seed: int

    def __post_init__(self) -> None:
        self.target = block_means(self.reference, self.mask, self.block)

    def _scale(self, first: np.ndarray, second: np.ndarray) -> float:
        return exposure_ratio(first, second, self.reference, self.exposure_mask) if self.exposure_mask is not None else 1.0

    def residuals(self, values: dict) -> tuple[np.ndarray, np.ndarray]:
        first, second = self.pair(values, self.seed)
        scale = self._scale(first, second)
        return self._residual(first, scale).ravel(), self._residual(second, scale).ravel()

    def _residual(self, image: np.ndarray, scale: float) -> np.ndarray:
        return np.sqrt(self.weights) * (scale * block_means(image, self.mask, self.block) - self.target)

    def gradients(self, values: dict, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Jᵢᵀ r_other for each render i of the pair, by reverse-mode rendering with seed i.

        d(s·rᵢ)/dθ = s·(drᵢ − rᵢ·Σₑdm/Σₑm): the exposure is re-matched at every θ, so the adjoint
        image also carries a constant over the exposure pixels.
        """
        pair = self.pair(values, self.seed)
        scale = self._scale(*pair)
        residuals = [self._residual(image, scale) for image in pair]
        total = 0.5 * (pair[0] + pair[1])[self.exposure_mask].sum() if self.exposure_mask is not None else None
        result = []
        for k, image in enumerate(pair):
            weighted = np.sqrt(self.weights) * scale * residuals[1 - k]
            adjoint = block_adjoint(weighted, self.mask, self.block)
            if total is not None:
                adjoint[self.exposure_mask] -= float((weighted * block_means(image, self.mask, self.block)).sum()) / total
            result.append(self.cached.cost_gradient(values, self.seed + k, names, adjoint))
        return result[0], result[1]


def _scan(pair: Callable[[dict], tuple], prefetch: Callable[[Sequence[dict]], None], points: list[dict], batch: int,
          progress: bool) -> list[dict]:
    """Render every grid point's pair, ``batch`` points at a time (with a progress bar). The first Ctrl-C
    stops the scan after the current batch — the points done so far are returned, if there are two —
    and a second one aborts."""
    from tqdm import tqdm

    from scatterlab.render.progressive import deferred_interrupt

    done = []
    with deferred_interrupt() as stop, tqdm(total=len(points), desc="grid", unit="point", disable=not progress,
                                            file=sys.stderr) as bar:
        for start in range(0, len(points), max(1, batch)):
            chunk = points[start:start + max(1, batch)]
            prefetch(chunk)
            for values in chunk:
                pair(values)
                done.append(values)
                bar.update(1)
            if stop.requested:
                break
    if len(done) < 2 and len(done) < len(points):
        raise KeyboardInterrupt("interrupted before two grid points were rendered")
    return done


def _error_and_noise_floor(evaluate: Callable[[dict, int], float], estimate: dict, seed: int) -> tuple[float, float]:
    """The cost at the estimate, and how far it moves when only the seeds change (spread over seed pairs)."""
    error = evaluate(estimate, seed)
    others = [evaluate(estimate, seed + 2 * k) for k in range(1, NOISE_SEED_PAIRS)]
    return error, float(np.std([error] + others, ddof=1))


def _describe(values: dict) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in values.items())


def _noise_floor_ranges(parameters: Sequence[FitParameter], samples: list[tuple[dict, float]], threshold: float):
    """Per parameter, the values whose cost lies within the threshold — for a continuous parameter widened to
    the next grid values outside them, since the grid cannot say where between them the landscape rises."""
    ranges = {}
    for p in parameters:
        within = [values[p.name] for values, e in samples if e <= threshold]
        if not within:
            ranges[p.name] = (p.low, p.high)
            continue
        low, high = min(within), max(within)
        if not p.discrete:
            low = max([g for g in p.grid if g < low], default=p.low)
            high = min([g for g in p.grid if g > high], default=p.high)
        ranges[p.name] = (float(low), float(high))
    return ranges


def _flat_warnings(parameters: Sequence[FitParameter], uncertainty: dict[str, tuple[float, float]]) -> list[str]:
    warnings = []
    for p in parameters:
        low, high = uncertainty[p.name]
        span = (p.to_unit(high) - p.to_unit(low)) / (p.to_unit(p.high) - p.to_unit(p.low))
        if span >= FLAT_FRACTION:
            warnings.append(f"the error landscape is flat along {p.name}: values {low:g}–{high:g} fit within the "
                            f"noise, so {p.name} is not identifiable from this region")
    return warnings
