"""What the thesis' RGB approximation costs: ΔE00 between spectral and RGB renders of the juice and milk
contact sheets (issue 23).

Each liquid's cells are rendered twice with the same seeds: in ``llvm_ad_rgb`` from the RGB band averages
of σs(λ), σa(λ) (thesis paper I, §4), and in ``llvm_ad_spectral`` from the spectra themselves (η and g are
one number in both: Mitsuba's dielectric and Henyey–Greenstein take one value). The colour compared is the
mean colour over the liquid's pixels (RGB: ScatterLab's working space; spectral: Mitsuba's linear sRGB,
both lit by equal-energy white and adapted to D65), in CIELAB with CIE ΔE00 (colour-science). Each cell
is rendered in independent passes; their spread gives each mean colour's standard error, and the ΔE00's
own uncertainty and the ΔE00 that noise alone would show come from perturbing the means by those errors
(the differences must stand above the latter). Each variant runs in its own process (a process holds
one Mitsuba variant).

    python benchmarks/spectral_vs_rgb.py --spp 256    # ≈ 25 min on 2 cores
    python benchmarks/spectral_vs_rgb.py --json       # JSON lines on stdout, the table on stderr
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

SHEETS = {
    "juice": ("concentration_g_per_l", [0.2, 0.8, 2.0], {"storage_days": 4.0}),
    "milk": ("fat_percent", [0.1, 1.5, 3.5], {}),
}
FIGURE = Path(__file__).resolve().parents[1] / "docs" / "images" / "spectral_vs_rgb.png"


PASSES = 8


def render_cells(variant: str, seed: int, width: int, height: int, spp: int) -> dict:
    """Per-pass mean liquid colours and the mean image of every cell, in this process's ``variant``."""
    from scatterlab.render.backend import choose_variant, render
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene, liquid_mask, load_scene, scene_optics, update_liquid

    choose_variant(variant)
    out = {}
    for liquid, (key, values, fixed) in SHEETS.items():
        base = LiquidGlassScene().with_liquid_model(liquid)
        cells = [base.with_liquid(**fixed, **{key: value}) for value in values]
        mask = liquid_mask(cells[0], width=width, height=height)
        depth = cells[0].liquid.liquid().max_depth
        scene = load_scene(cells[0], width=width, height=height, max_depth=depth, pixel_filter="box")
        for value, cell in zip(values, cells):
            optics = scene_optics(cell)
            update_liquid(scene, optics.liquid, spectral=optics.liquid_spectral)
            start = time.perf_counter()
            images = [np.asarray(render(scene, spp=max(spp // PASSES, 1), seed=seed + k)) for k in range(PASSES)]
            out[f"{liquid} {key}={value:g}"] = {"passes": [im[mask].mean(axis=0).tolist() for im in images],
                                                "image": np.mean(images, axis=0).tolist(),
                                                "seconds": time.perf_counter() - start}
            print(f"{variant}: {liquid} {key}={value:g} done", file=sys.stderr, flush=True)
    return out


D65 = np.array([0.3127, 0.3290])
EQUAL_ENERGY = np.array([1 / 3, 1 / 3])


def adapted_xyz(rgb: np.ndarray, space: str) -> np.ndarray:
    """CIE XYZ, white adapted to D65 (Bradford), of a linear colour: ScatterLab's working RGB (an RGB render)
    or Mitsuba's linear sRGB of a spectral render under equal-energy light — as the display adapts them, so
    both lights show white."""
    import colour

    from scatterlab.color.display import working_to_xyz, working_white_xy

    if space == "working":
        xyz, white = working_to_xyz(np.asarray(rgb, float)), working_white_xy()
    else:
        xyz, white = colour.sRGB_to_XYZ(np.asarray(rgb, float), apply_cctf_decoding=False), EQUAL_ENERGY
    return colour.chromatic_adaptation(xyz, colour.xy_to_XYZ(white), colour.xy_to_XYZ(D65), method="Von Kries",
                                       transform="Bradford")


def lab(rgb: np.ndarray, space: str) -> np.ndarray:
    """CIELAB (white D65, Y = 1) of a linear colour in ``space`` (see :func:`adapted_xyz`)."""
    import colour

    return colour.XYZ_to_Lab(adapted_xyz(rgb, space), D65)


def delta_e00(a: np.ndarray, a_space: str, b: np.ndarray, b_space: str) -> float:
    """CIE ΔE00 between two linear colours in their spaces (see :func:`lab`)."""
    import colour

    return float(colour.delta_E(lab(a, a_space), lab(b, b_space), method="CIE 2000"))


def _mean_and_error(passes: list) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(passes)
    return values.mean(axis=0), values.std(axis=0, ddof=1) / np.sqrt(len(values))


def _run_variant(variant: str, seed: int, args: argparse.Namespace) -> dict:
    command = [sys.executable, __file__, "--child", variant, "--seed", str(seed), "--width", str(args.width),
               "--height", str(args.height), "--spp", str(args.spp)]
    result = subprocess.run(command, stdout=subprocess.PIPE, text=True, env=os.environ, check=False)
    if result.returncode != 0:
        raise SystemExit(f"{variant} failed (its messages are above)")
    return json.loads(result.stdout.splitlines()[-1])


def _figure(rgb: dict, spectral: dict) -> None:
    """Left column RGB, right column spectral, one row per cell (display sRGB, whites adapted to D65)."""
    import colour
    from PIL import Image

    from scatterlab.color.display import working_to_srgb

    def spectral_display(image):
        linear = colour.XYZ_to_sRGB(adapted_xyz(image, "srgb"), apply_cctf_encoding=False)
        return colour.cctf_encoding(np.clip(linear, 0, 1))

    rows = [np.concatenate([working_to_srgb(np.asarray(rgb[k]["image"])), spectral_display(spectral[k]["image"])],
                           axis=1) for k in rgb]
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray((np.concatenate(rows, axis=0) * 255 + 0.5).astype(np.uint8)).save(FIGURE)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--width", type=int, default=120)
    parser.add_argument("--height", type=int, default=90)
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--figure", action="store_true", help=f"also write {FIGURE.name} (RGB | spectral)")
    args = parser.parse_args()
    if args.child:
        print(json.dumps(render_cells(args.child, args.seed, args.width, args.height, args.spp)))
        return
    rgb, spectral = (_run_variant(v, 0, args) for v in ("llvm_ad_rgb", "llvm_ad_spectral"))
    print(f"{'cell':32s} {'ΔE00 spectral−RGB':>20s} {'ΔE00 of noise alone':>20s}", file=sys.stderr)
    rng = np.random.default_rng(0)
    for cell in rgb:
        (a, sa), (b, sb) = (_mean_and_error(r[cell]["passes"]) for r in (rgb, spectral))
        value = delta_e00(a, "working", b, "srgb")
        spread = [delta_e00(a + rng.normal(0, sa), "working", b + rng.normal(0, sb), "srgb") for _ in range(200)]
        noise = [delta_e00(a + rng.normal(0, sa), "working", a + rng.normal(0, sa), "working") for _ in range(200)]
        row = {"cell": cell, "delta_e00": value, "delta_e00_error": float(np.std(spread)),
               "noise_delta_e00": float(np.mean(noise)), "rgb_mean": a.tolist(), "spectral_mean": b.tolist(),
               "spp": args.spp, "size": [args.width, args.height],
               "seconds_rgb": rgb[cell].get("seconds"), "seconds_spectral": spectral[cell].get("seconds")}
        print(f"{cell:32s} {value:13.2f} ± {row['delta_e00_error']:4.2f} {row['noise_delta_e00']:20.2f}",
              file=sys.stderr)
        if args.json:
            print(json.dumps(row))
    if args.figure:
        _figure(rgb, spectral)


if __name__ == "__main__":
    main()
