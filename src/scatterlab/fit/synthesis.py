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

Coarse to fine (refining methods): a renderer with an ``spp`` attribute that takes
``render(params, seed, spp=n)`` is scanned with ``COARSE_SHARE`` of its samples. A coarse pair's
cost is unbiased like a full one, only noisier, so it can rule out what lies clearly above the
best: of the points within ``CANDIDATE_NOISE_FLOORS`` coarse noise floors of the best coarse
cost, the best of each combination of discrete values is rendered again with full samples (the
refinement finds the continuous ones). The table says which rows are coarse (its ``spp``); the
best point, the refinement, the error and the noise floor use full-sample renders only. A grid
alone is scanned at full samples: its interval is read from its rows.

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
from functools import partial
from typing import Callable, Sequence

import numpy as np

from scatterlab.fit.cost import DEFAULT_BLOCK, block_adjoint, block_means, cost, exposure_ratio, noise_weights
from scatterlab.fit.refine import combine, refine
from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError

Renderer = Callable[[dict, int], np.ndarray]
METHODS = ("grid", "grid+refine", "gradient")
FLAT_FRACTION = 0.5
#: ∣correlation∣ above which two refined parameters are reported as trading off.
TRADE_OFF_CORRELATION = 0.9
#: A refined estimate whose cost exceeds the best grid point's by this many noise floors has diverged.
DIVERGED_NOISE_FLOORS = 3.0
#: Seed pairs rendered at the best grid point to measure the cost's noise floor.
NOISE_SEED_PAIRS = 4
#: Independent refinements (each with its own seed pair) pooled into the estimate and its interval.
REFINE_REPLICATES = 2
#: Share of the samples per pixel of the coarse scan.
COARSE_SHARE = 0.25
#: Grid points whose coarse cost is within this many coarse noise floors of the best are rendered in full.
CANDIDATE_NOISE_FLOORS = 2.0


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
    #: Samples per pixel rendered in all (coarse renders count their share): what the fit cost.
    samples: int = 0

    @property
    def parameter_names(self) -> list[str]:
        return list(self.estimate)

    def to_dict(self) -> dict:
        return {"estimate": self.estimate, "error": self.error, "table": self.table,
                "uncertainty": {k: list(v) for k, v in self.uncertainty.items()}, "noise_floor": self.noise_floor,
                "renders": self.renders, "samples": self.samples, "method": self.method, "warnings": self.warnings}


class CachedRenderer:
    """Memoises renders by (rounded parameters, seed, samples per pixel) and counts the real ones (derivatives
    included) and their samples. ``spp=None`` is the renderer's own sample count."""

    def __init__(self, render: Renderer) -> None:
        self._render = render
        self._cache: dict[tuple, np.ndarray] = {}
        self.renders = 0
        self.samples = 0
        #: The renderer's samples per pixel, when it can render with fewer (``render(params, seed, spp=n)``).
        self.spp: int | None = getattr(render, "spp", None)

    def coarse_spp(self, share: float) -> int | None:
        """The coarse level's samples per pixel, or None where the renderer has one sample count only."""
        if not isinstance(self.spp, int) or self.spp < 2:
            return None
        coarse = max(1, int(round(share * self.spp)))
        return coarse if coarse < self.spp else None

    def _normal(self, spp: int | None) -> int | None:
        return None if spp == self.spp else spp

    @staticmethod
    def _key(params: dict, seed: int, spp: int | None) -> tuple:
        return _values_key(params), seed, spp

    def _count(self, spp: int | None) -> None:
        self.renders += 1
        self.samples += spp if spp is not None else (self.spp or 1)

    def __call__(self, params: dict, seed: int, spp: int | None = None) -> np.ndarray:
        spp = self._normal(spp)
        key = self._key(params, seed, spp)
        if key not in self._cache:
            extra = {} if spp is None else {"spp": spp}
            self._cache[key] = np.asarray(self._render(dict(params), seed, **extra), dtype=np.float64)
            self._count(spp)
        return self._cache[key]

    def prefetch(self, requests: Sequence[tuple[dict, int, int | None]]) -> None:
        """Render the uncached (params, seed, spp) requests together when the renderer can (its ``render_many``,
        e.g. on several workers); otherwise they are rendered one by one when asked for."""
        many = getattr(self._render, "render_many", None)
        if many is None:
            return
        missing = {}
        for params, seed, spp in requests:
            spp = self._normal(spp)
            key = self._key(params, seed, spp)
            if key not in self._cache:
                missing[key] = (dict(params), seed, spp)
        for key, image in zip(missing, many(list(missing.values()))):
            self._cache[key] = np.asarray(image, dtype=np.float64)
            self._count(key[2])

    def cost_gradient(self, params: dict, seed: int, names: Sequence[str], adjoint: np.ndarray) -> np.ndarray:
        self._count(None)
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
    coarse = cached.coarse_spp(COARSE_SHARE) if method != "grid" else None  # a grid alone is read from its rows
    names = [p.name for p in parameters]
    batch = getattr(render, "batch_size", 1)

    def pair(values: dict, base: int = seed, spp: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        return cached(values, base, spp), cached(values, base + 1, spp)

    def prefetch(points: Sequence[dict], bases: Sequence[int] = (seed,), spp: int | None = None) -> None:
        cached.prefetch([(values, b + k, spp) for values in points for b in bases for k in (0, 1)])

    grid = [dict(zip(names, point)) for point in itertools.product(*(p.grid for p in parameters))]
    points = _scan(partial(pair, spp=coarse), partial(prefetch, spp=coarse), grid, batch, progress,
                   "grid" if coarse is None else f"grid at {coarse} spp")
    interrupted = len(points) < len(grid)
    weights = noise_weights([pair(values, spp=coarse) for values in points], mask, block)

    def evaluate(values: dict, base: int = seed, spp: int | None = None, weighted: bool = True) -> float:
        return cost(*pair(values, base, spp), reference, mask, exposure_mask=exposure_mask, block=block,
                    weights=weights if weighted else None)

    full = points
    if coarse is not None and not interrupted:
        noise_seeds = [seed + 2 * k for k in range(1, NOISE_SEED_PAIRS)]
        discrete = [p.name for p in parameters if p.discrete]
        full = _candidates(points, partial(evaluate, spp=coarse), seed,
                           lambda best: prefetch([best], noise_seeds, spp=coarse), discrete)
        done = _scan(pair, prefetch, full, batch, progress, f"near the optimum at {cached.spp} spp", minimum=0)
        interrupted, full = len(done) < len(full), done
    in_full = {_values_key(values) for values in full}

    def row(values: dict) -> dict:
        spp = None if _values_key(values) in in_full else coarse
        return {**values, "rmse": evaluate(values, spp=spp, weighted=False), "cost": evaluate(values, spp=spp),
                "spp": cached.spp if spp is None else spp}

    table = [row(values) for values in points]
    best = min([r for r in table if _values_key(r) in in_full] or table, key=lambda r: r["cost"])
    start = {n: float(best[n]) for n in names}
    estimate = dict(start)
    refined = None
    if method != "grid" and not interrupted and any(not p.discrete for p in parameters):
        refined = _refine(method, parameters, start, pair, prefetch, cached, reference, mask, exposure_mask,
                          weights, block, seed, max_refine_iterations, progress)
        estimate = refined.estimate
    # The noise floor is the cost's spread over seed pairs at the best grid point, where the scan and every
    # replicate's first step rendered pairs already; the error is the estimate's own.
    prefetch([start], [seed + 2 * k for k in range(NOISE_SEED_PAIRS)])
    prefetch([estimate])
    _, noise = _error_and_noise_floor(evaluate, start, seed)
    error = evaluate(estimate)
    warnings = []
    if refined is not None and error > best["cost"] + DIVERGED_NOISE_FLOORS * noise:
        warnings.append(f"the {method} refinement ended at a clearly worse point ({_describe(estimate)}, cost "
                        f"{error:.4g} against {best['cost']:.4g}): kept the best grid point; the derivatives are "
                        f"too noisy at this sample count")
        estimate, refined, error = start, None, evaluate(start)
    samples = [({n: r[n] for n in names}, r["cost"]) for r in table]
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
        warnings.insert(0, f"interrupted after {len(points)} grid points ({len(full)} of them with full samples): "
                           f"the table and the estimate cover those only, without refinement")
    warnings = _flat_warnings(parameters, uncertainty) + warnings
    return FitResult(estimate, error, table, uncertainty, noise, cached.renders, method, warnings, cached.samples)


def _values_key(values: dict) -> tuple:
    """Parameter values, rounded, as a key (a table row's own columns left out)."""
    return tuple(sorted((k, round(float(v), 9)) for k, v in values.items() if k not in ("rmse", "cost", "spp")))


def _candidates(points: list[dict], coarse_cost: Callable[..., float], seed: int, prefetch_noise: Callable[[dict], None],
                discrete: Sequence[str]) -> list[dict]:
    """The grid points a refinement may start from, best first, to render with full samples: the best of each
    combination of the ``discrete`` parameters' values, if its coarse cost is within ``CANDIDATE_NOISE_FLOORS``
    coarse noise floors (the cost's spread over seed pairs at the best coarse point) of the best coarse cost."""
    costs = [coarse_cost(values) for values in points]
    order = np.argsort(costs, kind="stable")
    prefetch_noise(points[order[0]])
    _, noise = _error_and_noise_floor(coarse_cost, points[order[0]], seed)
    best_of: dict[tuple, int] = {}
    for k in order:
        if costs[k] <= costs[order[0]] + CANDIDATE_NOISE_FLOORS * noise:
            best_of.setdefault(tuple(points[k][n] for n in discrete), k)
    return [points[k] for k in best_of.values()]


def _refine(method: str, parameters: Sequence[FitParameter], start: dict, pair: Callable, prefetch: Callable,
            cached: CachedRenderer, reference: np.ndarray, mask: np.ndarray, exposure_mask: np.ndarray | None,
            weights: np.ndarray, block: int, seed: int, max_iterations: int, progress: bool):
    """``REFINE_REPLICATES`` refinements from ``start`` at full samples, each with its own seed pair, pooled
    by :func:`~scatterlab.fit.refine.combine`."""
    if progress:
        print(f"refining ({method}, {REFINE_REPLICATES} replicates of ≤ {max_iterations} steps) …",
              file=sys.stderr, flush=True)
    replicates = []
    for k in range(REFINE_REPLICATES):
        base = seed + 2 * k
        problem = _LeastSquares(pair, cached, reference, mask, exposure_mask, weights, block, base)
        replicates.append(refine(problem.residuals, parameters, start, max_iterations=max_iterations,
                                 gradients=problem.gradients if method == "gradient" else None,
                                 prefetch=partial(prefetch, bases=(base,))))
    return combine(replicates, parameters, start)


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
          progress: bool, label: str = "grid", minimum: int = 2) -> list[dict]:
    """Render every grid point's pair, ``batch`` points at a time (with a progress bar). The first Ctrl-C
    stops the scan after the current batch — the points done so far are returned, if there are
    ``minimum`` — and a second one aborts."""
    from tqdm import tqdm

    from scatterlab.render.progressive import deferred_interrupt

    done = []
    with deferred_interrupt() as stop, tqdm(total=len(points), desc=label, unit="point", disable=not progress,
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
    if len(done) < minimum and len(done) < len(points):
        raise KeyboardInterrupt(f"interrupted before {minimum} grid points were rendered")
    return done


def _error_and_noise_floor(evaluate: Callable[[dict, int], float], estimate: dict, seed: int) -> tuple[float, float]:
    """The cost at a point, and how far it moves when only the seeds change (spread over ``NOISE_SEED_PAIRS``)."""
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
