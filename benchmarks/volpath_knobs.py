"""Efficiency of integrator settings on the glass of liquid, side by side, interleaved pass by pass.

For each configuration (integrator properties, ``type`` naming another integrator), two independent
progressive renders: the variance per sample over the liquid is half the mean squared difference of
the two images times their samples per pixel, and the efficiency is 1 / (variance per sample × seconds
per sample). Every configuration renders one pass in turn, so that a drifting machine moves them alike;
ratios against the first configuration are what to read.

    python benchmarks/volpath_knobs.py                                     # default vs rr_weight 1 (pbrt's rule), nee off, volpathmis
    python benchmarks/volpath_knobs.py --configs '[{}, {"newton_iterations": 3}]' --passes 12
    python benchmarks/volpath_knobs.py --liquid milk --width 120 --height 90 --passes 4 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

DEFAULT_CONFIGS = [{}, {"rr_weight": 1.0}, {"nee": False}, {"type": "volpathmis"}]


def _scene(description, width: int, height: int, config: dict):
    """The scene with the configuration's integrator (``type``, default volpath_mnee) and its properties."""
    from scatterlab.render.integrators import DEFAULT_INTEGRATOR
    from scatterlab.render.scenes.liquid_glass import load_scene

    properties = dict(config)
    integrator = properties.pop("type", DEFAULT_INTEGRATOR)
    return load_scene(description, width=width, height=height, integrator=integrator,
                      max_depth=description.liquid.liquid().max_depth, integrator_properties=properties)


def main() -> None:
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--configs", type=json.loads, default=DEFAULT_CONFIGS,
                        help="JSON list of integrator property dicts (default: %(default)s)")
    parser.add_argument("--liquid", choices=("juice", "milk"), default="juice")
    parser.add_argument("--width", type=int, default=200)
    parser.add_argument("--height", type=int, default=150)
    parser.add_argument("--spp-per-pass", type=int, default=4)
    parser.add_argument("--passes", type=int, default=10, help="passes per render (two renders per configuration)")
    parser.add_argument("--json", action="store_true", help="JSON lines on stdout")
    args = parser.parse_args()

    description = LiquidGlassScene().with_liquid_model(args.liquid)
    mask = liquid_mask(description, width=args.width, height=args.height)
    runs = [{"config": config, "seconds": 0.0,
             "renders": [ProgressiveRenderer(_scene(description, args.width, args.height, config),
                                             spp_per_pass=args.spp_per_pass, seed=seed) for seed in (1000, 5000)]}
            for config in args.configs]
    for run in runs:  # compile, then start afresh
        for renderer in run["renders"]:
            renderer.render_pass()
            renderer.reset()
    for _ in range(args.passes):
        for run in runs:
            for renderer in run["renders"]:
                tick = time.perf_counter()
                renderer.render_pass()
                run["seconds"] += time.perf_counter() - tick
    baseline = None
    for run in runs:
        first, second = (np.asarray(r.image, float) for r in run["renders"])
        spp = run["renders"][0].spp
        difference = (first - second)[mask]
        variance = float(np.mean(difference ** 2) / 2 * spp)
        seconds_per_spp = run["seconds"] / (2 * spp)
        cost = variance * seconds_per_spp
        baseline = baseline or cost
        chroma = difference - difference.mean(axis=-1, keepdims=True)
        record = {"benchmark": "volpath_knobs", "liquid": args.liquid, "width": args.width, "height": args.height,
                  "config": run["config"], "spp": spp, "variance_per_sample": variance,
                  "seconds_per_spp": seconds_per_spp, "relative_efficiency": baseline / cost,
                  "chroma_share": float(np.mean(chroma ** 2) / np.mean(difference ** 2)),
                  "liquid_mean_rgb": ((first + second) / 2)[mask].mean(axis=0).round(4).tolist()}
        if args.json:
            print(json.dumps(record), flush=True)
        print(f"{json.dumps(run['config']):40s} variance/sample {variance:.4f}  s/spp {seconds_per_spp:.4f}  "
              f"efficiency ×{record['relative_efficiency']:.2f}  chroma {100 * record['chroma_share']:.0f} %  "
              f"mean {record['liquid_mean_rgb']}", file=sys.stderr)


if __name__ == "__main__":
    main()
