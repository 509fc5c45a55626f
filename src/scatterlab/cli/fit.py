"""``scatterlab fit juice``: production parameters of a juice from a photograph."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import add_image_flags, image_encoding, integer, region_from


def register(groups: argparse._SubParsersAction) -> None:
    group = groups.add_parser("fit", help="estimate material parameters from a photograph (analysis by synthesis)")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))
    juice = commands.add_parser(
        "juice", help="concentration, storage period or glass absorption of the juice glass",
        description="Render the juice glass over a grid of parameters (two seeds per point, exposure matched "
                    "over the whole image), refine, and report the estimate with its ±2σ uncertainty and "
                    "warnings when the photograph cannot pin a parameter down. The photograph must show the "
                    "scene's framing (see --scene).")
    juice.add_argument("photo", metavar="PHOTO", help="photograph or rendering (PNG/JPEG/TIFF sRGB, EXR linear)")
    add_image_flags(juice, region_required=True, whose="photograph")
    juice.add_argument("--scene", metavar="FILE.json", help="scene description (default: the built-in juice glass)")
    juice.add_argument("--params", default="concentration,storage-days",
                       help="comma-separated: concentration, storage-days, glass-absorption (a scale of the "
                            "crown glass's absorption), glass-red, glass-green, glass-blue (one channel's "
                            "absorption coefficient in 1/m); default the first two")
    juice.add_argument("--method", choices=("grid", "grid+refine", "gradient"), default="grid+refine",
                       help="grid scan only; then Gauss–Newton with finite differences (default); or then "
                            "Newton steps along prbvolpath's gradients (concentration and glass channels)")
    juice.add_argument("--width", type=integer(16, 1024), default=64, help="render width of the fit (default 64)")
    juice.add_argument("--spp", type=integer(1, 65536), default=128,
                       help="samples per pixel per render (default 128: the concentration within ~10 %%)")
    juice.add_argument("--seed", type=integer(0, 2**30), default=0)
    juice.add_argument("--plot", metavar="FILE.png", help="write the error landscape")
    juice.add_argument("--overwrite", action="store_true", help="allow --plot to replace a file")
    juice.add_argument("--json", action="store_true", help="print JSON on stdout")
    juice.set_defaults(run=run_fit_juice)


def run_fit_juice(args: argparse.Namespace) -> int:
    from scatterlab.compare import load_image
    from scatterlab.compare.juice_fit import fit_juice, plot_landscape
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable
    from scatterlab.render.scenes.description import load_json
    from scatterlab.render.scenes.juice_glass import JuiceGlassScene

    if args.plot:
        check_writable(args.plot, overwrite=args.overwrite)
    names = {"concentration": "concentration", "storage-days": "storage_days",
             "glass-absorption": "glass_absorption_scale", "glass-red": "glass_sigma_a_red_per_m",
             "glass-green": "glass_sigma_a_green_per_m", "glass-blue": "glass_sigma_a_blue_per_m"}
    requested = [p.strip() for p in args.params.split(",") if p.strip()]
    unknown = [p for p in requested if p not in names]
    if unknown or not requested:
        raise ScatterLabError(f"unknown --params {', '.join(unknown) or '(none)'}; choose from {', '.join(names)}")
    photo = load_image(args.photo, assume=image_encoding(args))
    region = region_from(args)
    description = load_json(JuiceGlassScene, args.scene) if args.scene else JuiceGlassScene()
    result = fit_juice(photo, region, description=description, parameters=[names[p] for p in requested],
                       method=args.method, width=args.width, spp=args.spp, seed=args.seed, progress=not args.json)
    if args.plot:
        print(f"error landscape written to {plot_landscape(result, args.plot, overwrite=args.overwrite)}",
              file=sys.stderr)
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        json.dump(result.to_dict(), sys.stdout)
        sys.stdout.write("\n")
        return 0
    keys = result.parameter_names
    print("  ".join(f"{k:>24}" for k in keys) + f"  {'rmse':>10}  {'cost':>10}")
    for row in result.table:
        print("  ".join(f"{row[k]:>24.4g}" for k in keys) + f"  {row['rmse']:>10.5f}  {row['cost']:>10.5f}")
    print()
    for name, value in result.estimate.items():
        low, high = result.uncertainty[name]
        print(f"{name}: {value:.4g}  (uncertainty: {low:.4g} – {high:.4g})")
    print(f"error {result.error:.5f}, noise floor {result.noise_floor:.5f}, {result.renders} renders ({result.method})")
    return 0
