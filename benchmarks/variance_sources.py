"""Where ``volpath_mnee``'s variance comes from on the glass of liquid: its estimate split into the light
each of its strategies carries, with each part's share of the mean and of the variance per sample.

The estimate is a sum over the path's vertices of two kinds of terms, and this script renders each kind
alone (a subclass that zeroes the others, same seeds, so the parts sum to the full estimate — checked):
- ``nee_surface`` / ``nee_medium``: chain NEE from a rough surface vertex (the table, the backdrop), or
  from a scattering vertex in a medium (the liquid);
- emission reached by path sampling, by what NEE knew of it: ``hits_found`` (a chain NEE would also
  have found: weighted by the balance heuristic), ``hits_unfound`` (on a chain from a rough or medium
  vertex, but one that NEE's seed and Newton solve do not find, so weight 1 — e.g. the chain leaving
  through the wall where the straight line to the light leaves through the liquid's top), and
  ``hits_unchained`` (no chain since the last rough vertex: seen from the camera through smooth
  interfaces only, after a partial Fresnel reflection, or past ``max_interfaces``).

For each part, and for the groups of :data:`GROUPS`: its share of the liquid's mean radiance, its share
of the per-sample variance summed over the channels (the parts' covariances make up the difference to
100 %), the share of that part's squared deviation carried by its top 1 % of samples (heavy tails:
fireflies), and "if exact": the full variance ÷ the variance left were that part known exactly — the most
a better estimator of that part alone could give at equal cost. One-sample passes with a box filter, so
that each pixel's samples are independent.

    python benchmarks/variance_sources.py                      # juice 200×150, 128 samples (≈ 6 min)
    python benchmarks/variance_sources.py --liquid milk --width 120 --height 90 --plot variance_sources.png
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

PARTS = ("nee_surface", "nee_medium", "hits_found", "hits_unfound", "hits_unchained")
#: Sums of parts reported too: the light the emitter sends into the liquid through the glass (every part but
#: NEE at the studio's surfaces), and what path sampling alone carries.
GROUPS = {"emitter_into_liquid": PARTS[1:], "hits": PARTS[2:]}


def _part_integrator(mi, part: str, max_depth: int):
    """``volpath_mnee`` keeping only ``part`` of its estimate (same random numbers as the full one)."""
    import drjit as dr

    from scatterlab.render.integrators.volpath_mnee import VolpathMNEE

    class PartOfVolpathMNEE(VolpathMNEE):
        def _chain_density(self, *args, **kwargs):
            p_nee = super()._chain_density(*args, **kwargs)
            self._found = p_nee > 0  # read by _emission_weight of the same vertex, while tracing
            return p_nee

        def _emission_weight(self, scene, phase_ctx, si, emitter, emitting, chain, *args):
            weight = super()._emission_weight(scene, phase_ctx, si, emitter, emitting, chain, *args)
            found = self.__dict__.pop("_found")  # a loop variable must not outlive the loop's recording
            keep = {"hits_found": chain & found, "hits_unfound": chain & ~found,
                    "hits_unchained": ~chain}.get(part, mi.Bool(False))
            return dr.select(keep, weight, 0.0)

        def _next_event(self, scene, sampler, ctx, phase_ctx, mei, si, bsdf, scatter, rough, medium, vertex):
            contribution, connected = super()._next_event(scene, sampler, ctx, phase_ctx, mei, si, bsdf, scatter,
                                                          rough, medium, vertex)
            keep = {"nee_medium": scatter, "nee_surface": ~scatter}.get(part, mi.Bool(False))
            return dr.select(keep, contribution, 0.0), connected

    name = f"volpath_mnee_{part}"
    mi.register_integrator(name, lambda props: PartOfVolpathMNEE(props))
    return mi.load_dict({"type": name, "max_depth": max_depth})


def _samples(mi, scene, integrator, samples: int) -> np.ndarray:
    """(samples, height, width, 3): one-sample passes with seeds 0, 1, … ."""
    return np.stack([np.asarray(mi.render(scene, integrator=integrator, spp=1, seed=seed))[..., :3]
                     for seed in range(samples)]).astype(np.float64)


def _squared_deviations(images: np.ndarray) -> np.ndarray:
    """(samples, height, width): each sample's squared deviation from its pixel's mean, summed over the channels."""
    return ((images - images.mean(0)) ** 2).sum(-1)


def _variance_map(images: np.ndarray) -> np.ndarray:
    """(height, width): the per-sample variance of each pixel, summed over the channels."""
    return _squared_deviations(images).mean(0)


def _variance(images: np.ndarray, mask: np.ndarray) -> float:
    """Per-sample variance over the masked pixels, summed over the channels."""
    return float(_variance_map(images)[mask].mean())


def _tail_share(images: np.ndarray, mask: np.ndarray, fraction: float = 0.01) -> float:
    deviations = _squared_deviations(images)[:, mask].ravel()
    top = np.sort(deviations)[::-1][:max(1, int(fraction * deviations.size))]
    return float(top.sum() / max(deviations.sum(), 1e-300))


def _plot(path: str, parts: dict, mask: np.ndarray, title: str) -> None:
    from scatterlab.plotting import pyplot, save_figure

    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(11, 5.6), constrained_layout=True)
    maps = {name: _variance_map(parts[name]) for name in ("all", *PARTS)}
    top = max(np.log10(variance.max() + 1e-12) for variance in maps.values())
    for ax, (name, variance) in zip(axes.ravel(), maps.items()):
        shown = ax.imshow(np.log10(variance + 1e-6), vmin=top - 5, vmax=top, cmap="magma")
        ax.contour(mask, [0.5], colors="w", linewidths=0.5)
        ax.set_title(f"{name}: {variance[mask].mean():.3g} over the liquid", fontsize=9)
        ax.set_axis_off()
    fig.colorbar(shown, ax=axes, shrink=0.8, label="log₁₀ variance per sample (RGB summed)")
    fig.suptitle(title, fontsize=10)
    save_figure(fig, path, overwrite=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--liquid", choices=("juice", "milk"), default="juice")
    parser.add_argument("--width", type=int, default=200)
    parser.add_argument("--height", type=int, default=150)
    parser.add_argument("--samples", type=int, default=128, help="one-sample passes per part (default 128)")
    parser.add_argument("--plot", help="write the parts' variance maps to this PNG")
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    args = parser.parse_args()
    if min(args.width, args.height) < 8 or args.samples < 16:
        parser.error("--width and --height must be ≥ 8 and --samples ≥ 16")

    from scatterlab.render.backend import choose_variant
    from scatterlab.render.plugins import register
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene

    mi = register(choose_variant(None))
    description = LiquidGlassScene().with_liquid_model(args.liquid)
    max_depth = description.liquid.liquid().max_depth
    scene = load_scene(description, width=args.width, height=args.height, max_depth=max_depth, pixel_filter="box")
    mask = liquid_mask(description, width=args.width, height=args.height)
    tick = time.perf_counter()
    parts = {"all": _samples(mi, scene, None, args.samples)}
    for part in PARTS:
        parts[part] = _samples(mi, scene, _part_integrator(mi, part, max_depth), args.samples)
        print(f"{part}: rendered ({time.perf_counter() - tick:.0f} s)", file=sys.stderr, flush=True)
    total = parts["all"]
    mismatch = float(np.abs(sum(parts[p] for p in PARTS) - total).max())
    if mismatch > 1e-4 * max(float(np.abs(total).max()), 1.0):
        sys.exit(f"the parts do not sum to volpath_mnee's estimate (largest difference {mismatch:.3g}): "
                 "the subclass no longer matches VolpathMNEE's hooks")
    mean = float(total.mean(0)[mask].mean())
    variance = _variance(total, mask)
    rows = {}
    for name, members in {**{p: (p,) for p in PARTS}, **GROUPS}.items():
        images = sum(parts[p] for p in members)
        rest = _variance(total - images, mask)
        rows[name] = {"mean_share": float(images.mean(0)[mask].mean()) / mean,
                      "variance_share": _variance(images, mask) / variance,
                      "top_1pc_share": _tail_share(images, mask), "if_exact": variance / max(rest, 1e-300)}
    record = {"benchmark": "variance_sources", "liquid": args.liquid, "width": args.width, "height": args.height,
              "samples": args.samples, "variant": mi.variant(), "mean_radiance": mean,
              "variance_per_sample": variance, "parts_sum_max_abs_error": mismatch, "parts": rows,
              "seconds": time.perf_counter() - tick}
    print(f"\n{args.liquid} {args.width}×{args.height}, {args.samples} one-sample passes, {mi.variant()}: mean "
          f"radiance {mean:.4f}, variance per sample {variance:.4g} (RGB summed); parts sum to the whole "
          f"within {mismatch:.2g}", file=sys.stderr)
    print(f"{'part':19s} {'mean':>7s} {'variance':>9s} {'top 1 %':>8s} {'if exact':>9s}", file=sys.stderr)
    for part, row in rows.items():
        print(f"{part:19s} {100 * row['mean_share']:6.1f}% {100 * row['variance_share']:8.1f}% "
              f"{100 * row['top_1pc_share']:7.1f}% {row['if_exact']:8.2f}×", file=sys.stderr)
    if args.plot:
        _plot(args.plot, parts, mask, f"{args.liquid} {args.width}×{args.height}: where volpath_mnee's variance is")
    if args.json:
        print(json.dumps(record))


if __name__ == "__main__":
    main()
