"""The demo's image and its denoised preview against long references, at the demo's budget.

``make demo`` renders the default juice at 400×300 for 110 s with ``--denoise``: the film then uses the
box pixel filter (OIDN needs each pixel's noise to be its own) and ``out/juice.preview.png`` is the
image through Open Image Denoise. This script measures, over the liquid and over the whole image, the
RMSE of (a) the raw image with the Gaussian filter (the demo before ``--denoise``), (b) the raw image
with the box filter, (c) its preview with the guides of :mod:`scatterlab.render.preview`, and (d) the
preview without guides — each against a long reference with the same pixel filter, whose own noise
(from its two independent halves) is subtracted.

    python benchmarks/demo_preview.py [--budget 110] [--reference-seconds 300] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def _rmse(image: np.ndarray, reference: np.ndarray, mask: np.ndarray, noise: float) -> float:
    return float(np.sqrt(max(np.mean((image[mask] - reference[mask]) ** 2) - noise, 0.0)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=400)
    parser.add_argument("--height", type=int, default=300)
    parser.add_argument("--budget", type=float, default=110.0, help="seconds per raw image (the demo's)")
    parser.add_argument("--reference-seconds", type=float, default=300.0, help="per reference (two halves)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    from scatterlab.render.backend import choose_variant
    from scatterlab.render.preview import denoise, guides
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene

    variant = choose_variant()
    description = LiquidGlassScene()
    liquid = liquid_mask(description, width=args.width, height=args.height)
    whole = np.ones_like(liquid)
    record = {"benchmark": "demo_preview", "width": args.width, "height": args.height, "budget_s": args.budget,
              "reference_seconds": args.reference_seconds, "variant": variant}
    for pixel_filter in ("gaussian", "box"):
        def scene():
            return load_scene(description, width=args.width, height=args.height, pixel_filter=pixel_filter)

        halves = [ProgressiveRenderer(scene(), spp_per_pass=4, seed=seed).run(
            time_limit_s=args.reference_seconds / 2, progress=False).image for seed in (1_000_000, 2_000_000)]
        reference = (halves[0] + halves[1]) / 2
        noise = {name: float(np.mean((halves[0] - halves[1])[m] ** 2) / 4) for name, m in
                 (("liquid", liquid), ("image", whole))}
        demo_scene = scene()
        raw = ProgressiveRenderer(demo_scene, spp_per_pass=4, seed=0).run(time_limit_s=args.budget, progress=False)
        images = {f"raw ({pixel_filter})": raw.image}
        if pixel_filter == "box":
            albedo, normal = guides(demo_scene)
            images["preview (guided)"] = denoise(raw.image, albedo, normal)
            images["preview (no guides)"] = denoise(raw.image)
        for name, image in images.items():
            record[name] = {"spp": raw.spp, **{f"rmse_{where}": _rmse(image, reference, m, noise[where])
                                               for where, m in (("liquid", liquid), ("image", whole))}}
        record[f"reference_noise_rmse_liquid ({pixel_filter})"] = float(np.sqrt(noise["liquid"]))
    if args.json:
        print(json.dumps(record))
    print(f"juice {args.width}×{args.height}, {args.budget:g} s, {variant}; RMSE against {args.reference_seconds:g} s "
          "references (their noise subtracted):", file=sys.stderr)
    for name, value in record.items():
        if isinstance(value, dict):
            print(f"  {name:22} {value['spp']:5d} spp  liquid {value['rmse_liquid']:.4f}  image {value['rmse_image']:.4f}",
                  file=sys.stderr)


if __name__ == "__main__":
    main()
