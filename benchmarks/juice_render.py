"""Convergence of the glass of liquid: MSE over the liquid against time, per integrator.

Renders the default glass scene (juice, or whole milk with ``--liquid milk``) progressively with
``volpath_mnee`` (next-event estimation through the glass) and Mitsuba's stock ``volpathmis`` and
``volpath``, all in the same run — and, with ``--previous REV``, the ``volpath_mnee`` of an earlier
commit, run from a git worktree of it — and records the mean squared error over the liquid region
(pixels whose straight camera ray crosses the liquid) against a long reference rendered first — and,
beside it, the MSE outside the liquid and that of the displayed picture (sRGB) over the whole image, so
that a change which helps the liquid at the rest's expense shows. The
reference's own noise is estimated from the difference of its two independent halves and subtracted,
so the figures are MSEs against the converged image. Each MSE is split into luminance (the error of
the RGB mean) and chroma (RGB minus its mean; the colour speckle): MSE = luma + chroma exactly. Also
reports where the time goes: kernel compilation (first pass), steady passes, the cost of long paths.

    python benchmarks/juice_render.py                # 400×300, 60 s per integrator (≈ 15 min)
    python benchmarks/juice_render.py --quick        # 200×150, 15 s per integrator (≈ 3 min)
    python benchmarks/juice_render.py --liquid milk  # whole milk, 120×90, 30 s each, 240 s reference
    python benchmarks/juice_render.py --json --plot benchmarks/juice_render.png --previous 88402dc

With ``--json`` it prints JSON lines; the last one holds ``mse_ratio_vs_stock`` (the best stock
integrator's MSE ÷ volpath_mnee's, at the budget) and ``mse_ratio_vs_previous``. Tables go to stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from scatterlab.render.backend import choose_variant
from scatterlab.render.progressive import ProgressiveRenderer
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene

NEW = "volpath_mnee"
STOCK = ("volpathmis", "volpath")
CHECKPOINTS = (2, 4, 8, 15, 30, 60, 120, 240)


def mse(image: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float:
    return float(np.mean((image[mask] - reference[mask]) ** 2))


def mse_split(image: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    """(luminance, chroma) parts of the MSE: the error of the RGB mean, and of RGB minus its mean
    (their sum is the MSE, since the chroma part has zero mean over the channels)."""
    error = image[mask] - reference[mask]
    luma = error.mean(axis=-1, keepdims=True)
    return float(np.mean(np.broadcast_to(luma, error.shape) ** 2)), float(np.mean((error - luma) ** 2))


def display_mse(image: np.ndarray, reference: np.ndarray) -> float:
    """The MSE of the displayed pictures (sRGB-encoded, clipped, in [0, 1]) over the whole image: the noise
    one sees, wherever it is."""
    from scatterlab.color.display import working_to_srgb

    return float(np.mean((working_to_srgb(image) - working_to_srgb(reference)) ** 2))


def render_reference(description, args, mask) -> tuple[np.ndarray, np.ndarray, dict]:
    """Two independent halves of a long volpath_mnee render: (mean, the mean's noise, record). The noise holds the
    MSE's over the liquid, its luma and chroma parts, outside the liquid, and of the displayed picture."""
    halves, spp = [], 0
    tick = time.perf_counter()
    for seed in (1_000_000, 2_000_000):
        scene = load_scene(description, width=args.width, height=args.height, integrator=NEW)
        renderer = ProgressiveRenderer(scene, spp_per_pass=args.spp_per_pass, seed=seed)
        result = renderer.run(time_limit_s=args.reference_seconds / 2, progress=not args.json)
        halves.append(result.image)
        spp += result.spp
    # each half has twice the mean's noise variance: E|h1 − h2|² = 4 var(mean)
    noise = np.array([mse(halves[0], halves[1], mask), *mse_split(halves[0], halves[1], mask),
                      mse(halves[0], halves[1], ~mask), display_mse(halves[0], halves[1])]) / 4
    record = {"case": "reference", "integrator": NEW, "spp": spp, "seconds": time.perf_counter() - tick,
              "noise_mse": noise[0], "noise_luma_chroma": noise[1:3].tolist(),
              "noise_mse_outside_liquid": noise[3], "noise_display_mse_image": noise[4]}
    return (halves[0] + halves[1]) / 2, noise, record


def convergence(description, integrator: str, args, reference, noise, mask) -> dict:
    scene = load_scene(description, width=args.width, height=args.height, integrator=integrator)
    renderer = ProgressiveRenderer(scene, spp_per_pass=args.spp_per_pass, seed=0)
    start = time.perf_counter()
    renderer.render_pass()
    first_pass = time.perf_counter() - start
    tick = time.perf_counter()
    renderer.render_pass()
    steady_pass = time.perf_counter() - tick
    curve, pending = [], [c for c in CHECKPOINTS if c < args.budget] + [args.budget]
    while pending:
        image = renderer.render_pass()
        elapsed = time.perf_counter() - start
        if elapsed >= pending[0]:
            liquid = np.array([mse(image, reference, mask), *mse_split(image, reference, mask)])
            errors = np.maximum(liquid - noise[:3], 0)
            curve.append((round(elapsed, 2), renderer.spp, *map(float, errors)))
            pending.pop(0)
    seconds = time.perf_counter() - start
    return {"case": "convergence", "integrator": integrator, "first_pass_s": first_pass, "steady_pass_s": steady_pass,
            "samples_per_s": args.width * args.height * renderer.spp / seconds, "mse_at_budget": curve[-1][2],
            # the rest of the picture (table, backdrop, glass) and the displayed picture as a whole, noise subtracted
            "mse_outside_liquid_at_budget": mse(image, reference, ~mask) - noise[3],
            "display_mse_image_at_budget": display_mse(image, reference) - noise[4],
            "chroma_share_at_budget": curve[-1][4] / max(curve[-1][2], 1e-30),
            "spp_at_budget": curve[-1][1], "curve_seconds_spp_mse_luma_chroma": curve}


def previous_convergence(revision: str, args, reference, noise, mask) -> dict:
    """The convergence of ``volpath_mnee`` as commit ``revision`` has it: this script, run with the package
    of a temporary git worktree of that commit, against this run's reference."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory(prefix="scatterlab-previous-") as folder:
        tree = Path(folder) / "tree"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", str(tree), revision], check=True,
                       capture_output=True)
        try:
            np.savez(Path(folder) / "reference.npz", reference=reference, noise=noise, mask=mask)
            command = [sys.executable, __file__, "--curve-against", str(Path(folder) / "reference.npz"),
                       "--liquid", args.liquid, "--width", str(args.width), "--height", str(args.height),
                       "--budget", str(args.budget), "--spp-per-pass", str(args.spp_per_pass)]
            env = {**os.environ, "PYTHONPATH": str(tree / "src")}
            out = subprocess.run(command, check=True, capture_output=True, text=True, env=env).stdout
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(tree)], check=False,
                           capture_output=True)
    return {**json.loads(out.strip().splitlines()[-1]), "integrator": f"{NEW}@{revision}"}


def depth_costs(description, args) -> list[dict]:
    records = []
    for integrator in (NEW, STOCK[0]):
        for depth in (8, 32, 256):
            scene = load_scene(description, width=args.width, height=args.height, integrator=integrator,
                               max_depth=depth)
            renderer = ProgressiveRenderer(scene, spp_per_pass=args.spp_per_pass)
            renderer.render_pass()  # compile
            tick = time.perf_counter()
            for _ in range(3):
                renderer.render_pass()
            records.append({"case": "max_depth", "integrator": integrator, "max_depth": depth,
                            "pass_s": (time.perf_counter() - tick) / 3, "spp_per_pass": args.spp_per_pass})
    return records


def plot(curves: dict, path: str, title: str) -> None:
    from scatterlab.plotting import pyplot, save_figure

    fig, ax = pyplot().subplots(figsize=(6.4, 4.4), constrained_layout=True)
    for (integrator, curve), colour in zip(curves.items(), ("C0", "C1", "C2", "C3")):
        t, _, e, _, chroma = np.array(curve).T
        ax.loglog(t, np.maximum(e, 1e-12), "o-", color=colour, label=integrator)
        ax.loglog(t, np.maximum(chroma, 1e-12), ":", color=colour, alpha=0.7)
    ax.set_xlabel("wall-clock time [s]")
    ax.set_ylabel("MSE over the liquid (linear RGB); dotted: its chroma part")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    save_figure(fig, path, overwrite=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="200×150, 15 s per integrator, 120 s reference")
    parser.add_argument("--liquid", choices=("juice", "milk"), default="juice",
                        help="milk: whole milk, 120×90, 30 s per integrator, 240 s reference")
    parser.add_argument("--previous", metavar="REV", help="also run volpath_mnee as commit REV has it (git worktree)")
    parser.add_argument("--curve-against", metavar="FILE.npz", help=argparse.SUPPRESS)  # --previous's worker
    parser.add_argument("--width", type=int)
    parser.add_argument("--height", type=int)
    parser.add_argument("--budget", type=float, help="seconds per integrator (default 60, quick 15)")
    parser.add_argument("--reference-seconds", type=float, help="reference render time (default 600, quick 120)")
    parser.add_argument("--spp-per-pass", type=int, default=4)
    parser.add_argument("--json", action="store_true", help="JSON lines on stdout")
    parser.add_argument("--plot", metavar="FILE.png", help="write the MSE-vs-time curves")
    args = parser.parse_args()
    quick, milk = args.quick, args.liquid == "milk"
    args.width = args.width or (200 if quick else 120 if milk else 400)
    args.height = args.height or (150 if quick else 90 if milk else 300)
    args.budget = args.budget or (15.0 if quick else 30.0 if milk else 60.0)
    args.reference_seconds = args.reference_seconds or (120.0 if quick else 240.0 if milk else 600.0)

    variant = choose_variant()
    description = LiquidGlassScene().with_liquid_model(args.liquid)
    if args.curve_against:
        saved = np.load(args.curve_against)
        print(json.dumps(convergence(description, NEW, args, saved["reference"], saved["noise"], saved["mask"])))
        return
    mask = liquid_mask(description, width=args.width, height=args.height)
    size = {"benchmark": "juice_render", "liquid": args.liquid, "width": args.width, "height": args.height,
            "variant": variant}
    emit = (lambda record: print(json.dumps({**size, **record}), flush=True)) if args.json else (lambda record: None)

    reference, noise, reference_record = render_reference(description, args, mask)
    emit(reference_record)
    results = {}
    for integrator in (NEW, *STOCK):
        results[integrator] = convergence(description, integrator, args, reference, noise, mask)
        emit(results[integrator])
    if args.previous:
        previous = previous_convergence(args.previous, args, reference, noise, mask)
        results[previous["integrator"]] = previous
        emit(previous)
    for record in depth_costs(description, args):
        emit(record)
    best_stock = min(STOCK, key=lambda name: results[name]["mse_at_budget"])
    ratio = results[best_stock]["mse_at_budget"] / max(results[NEW]["mse_at_budget"], 1e-30)
    summary = {"case": "summary", "budget_s": args.budget, "best_stock": best_stock,
               "mse_new": results[NEW]["mse_at_budget"], "mse_stock": results[best_stock]["mse_at_budget"],
               "mse_ratio_vs_stock": ratio, "chroma_share_new": results[NEW]["chroma_share_at_budget"]}
    if args.previous:
        summary["mse_ratio_vs_previous"] = previous["mse_at_budget"] / max(results[NEW]["mse_at_budget"], 1e-30)
        summary["chroma_share_previous"] = previous["chroma_share_at_budget"]
    emit(summary)

    title = (f"{args.liquid} glass {args.width}×{args.height}, {variant}\nreference {reference_record['spp']} spp "
             f"{NEW} (its noise MSE {noise[0]:.1e} subtracted)")
    if args.plot:
        plot({k: v["curve_seconds_spp_mse_luma_chroma"] for k, v in results.items()}, args.plot, title)
    print(f"\nMSE over the liquid region vs time — {title.replace(chr(10), '; ')}:", file=sys.stderr)
    for integrator, result in results.items():
        points = "  ".join(f"{t:5.1f}s/{n}spp: {e:.2e}" for t, n, e, _, _ in result["curve_seconds_spp_mse_luma_chroma"])
        print(f"  {integrator:12} {result['samples_per_s'] / 1e6:5.2f} M samples/s  first pass "
              f"{result['first_pass_s']:.2f} s  chroma {100 * result['chroma_share_at_budget']:.0f} % | {points}",
              file=sys.stderr)
    print(f"equal-time MSE ratio at {args.budget:.0f} s, {best_stock} ÷ {NEW}: {ratio:.2f}×", file=sys.stderr)
    if args.previous:
        print(f"equal-time MSE ratio, {NEW}@{args.previous} ÷ {NEW}: {summary['mse_ratio_vs_previous']:.2f}×",
              file=sys.stderr)
    print("reference noise subtracted, at the budget: MSE outside the liquid | of the displayed picture (sRGB):",
          file=sys.stderr)
    for integrator, result in results.items():
        print(f"  {integrator:12} {result['mse_outside_liquid_at_budget']:.2e} | "
              f"{result['display_mse_image_at_budget']:.2e}", file=sys.stderr)


if __name__ == "__main__":
    main()
