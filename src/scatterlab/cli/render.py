"""``scatterlab render juice`` and ``scatterlab render juice-grid``."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import integer, number, number_list, positive_int
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS


def register(groups: argparse._SubParsersAction) -> None:
    group = groups.add_parser("render", help="render scenes with Mitsuba 3 (progressive)")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))

    juice = commands.add_parser("juice", help="a glass of cloudy apple juice (thesis paper I)",
                                description="Progressively render the juice glass; writes FILE.png (sRGB) and "
                                            "FILE.exr (linear). Ctrl-C stops and keeps what is rendered.")
    _add_juice_flags(juice, lists=False)
    juice.add_argument("--spp", type=positive_int, default=None, metavar="N",
                       help="samples per pixel (default 256 unless --time-limit is given)")
    juice.add_argument("--width", type=positive_int, default=400, metavar="W")
    juice.add_argument("--height", type=positive_int, default=300, metavar="H")
    juice.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    juice.add_argument("--save-scene", metavar="FILE.json", help="also write the scene description as JSON")
    juice.set_defaults(run=run_juice)

    grid = commands.add_parser("juice-grid", help="contact sheet over concentrations × storage periods (Fig. 3)",
                               description="Render one small image per (concentration, storage period) and "
                                           "assemble a labelled contact sheet.")
    _add_juice_flags(grid, lists=True)
    grid.add_argument("--spp", type=positive_int, default=64, metavar="N", help="samples per pixel per cell (default 64)")
    grid.add_argument("--width", type=positive_int, default=160, metavar="W", help="cell width (default 160)")
    grid.add_argument("--height", type=positive_int, default=120, metavar="H", help="cell height (default 120)")
    grid.add_argument("--out", required=True, metavar="FILE.png")
    grid.set_defaults(run=run_grid)


def _add_juice_flags(parser: argparse.ArgumentParser, *, lists: bool) -> None:
    concentration = number(0, 100)
    days = number(4, 27)
    if lists:
        parser.add_argument("--concentrations", type=number_list(concentration), default=[0, 0.1, 0.2, 0.5, 1, 2],
                            metavar="C1,C2,…", help="concentrations in g/l (default 0,0.1,0.2,0.5,1,2)")
        parser.add_argument("--storage-days", type=number_list(days), default=[4, 9.5, 27], metavar="D1,D2,…",
                            help="storage periods in days, 4–27 (default 4,9.5,27)")
    else:
        parser.add_argument("--concentration", type=concentration, metavar="G_PER_L",
                            help="particle concentration in g/l, 0–100 (default 0.8)")
        parser.add_argument("--storage-days", type=days, metavar="D", help="storage period in days, 4–27 (default 4)")
        parser.add_argument("--peeled", action="store_true", help="apples peeled before pressing (9.5 days only)")
    parser.add_argument("--soluble-solids", type=number(0, 40), metavar="X", help="soluble solids in g/dl (default 11.25)")
    parser.add_argument("--scene", metavar="FILE.json", help="scene description (geometry, light, camera, juice)")
    parser.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S",
                        help="stop after about S seconds (per cell for the grid)")
    parser.add_argument("--seed", type=integer(0), default=0, metavar="K", help="first random seed (default 0)")
    parser.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per progressive pass")
    parser.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR,
                        help=f"integrator (default {DEFAULT_INTEGRATOR}: next-event estimation through the glass; "
                             "volpathmis/volpath: Mitsuba's stock volumetric path tracers)")
    parser.add_argument("--max-depth", type=positive_int, default=256, metavar="N", help="longest path (default 256)")
    parser.add_argument("--variant", choices=("cuda_ad_rgb", "llvm_ad_rgb"), help="Mitsuba variant (default: CUDA if present)")
    parser.add_argument("--overwrite", action="store_true", help="replace existing output files")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def _description(args: argparse.Namespace):
    from scatterlab.render.scenes.description import load_json
    from scatterlab.render.scenes.juice_glass import JuiceGlassScene

    description = load_json(JuiceGlassScene, args.scene) if args.scene else JuiceGlassScene()
    changes = {}
    for flag, key in (("concentration", "concentration_g_per_l"), ("storage_days", "storage_days"),
                      ("soluble_solids", "soluble_solids_g_per_dl")):
        value = getattr(args, flag, None)
        if value is not None and not isinstance(value, list):
            changes[key] = value
    if getattr(args, "peeled", False):
        changes["peeled"] = True
    return description.with_juice(**changes) if changes else description


def run_juice(args: argparse.Namespace) -> int:
    from scatterlab.cli._rendering import render_and_write
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.description import save_json
    from scatterlab.render.scenes.juice_glass import load_scene, scene_optics

    description = _description(args)
    optics = scene_optics(description)  # validates the juice parameters before any rendering
    check_outputs(args.out, overwrite=args.overwrite)
    if args.save_scene:
        save_json(description, args.save_scene, overwrite=args.overwrite)
    scene = load_scene(description, width=args.width, height=args.height, optics=optics, integrator=args.integrator,
                       max_depth=args.max_depth, variant=args.variant)
    rendered = render_and_write(scene, args, default_spp=256)
    if rendered is None:
        return 130
    result, files = rendered
    if args.json:
        json.dump({"spp": result.spp, "seconds": result.seconds, "samples_per_second": result.samples_per_second,
                   "interrupted": result.interrupted, "files": [str(f) for f in files]}, sys.stdout)
        sys.stdout.write("\n")
    return 130 if result.interrupted else 0


def run_grid(args: argparse.Namespace) -> int:
    from scatterlab.files import check_writable
    from scatterlab.render.contact_sheet import render_juice_grid

    if not args.out.lower().endswith(".png"):
        from scatterlab.errors import ScatterLabError

        raise ScatterLabError(f"the contact sheet is a PNG; --out must end in .png, got {args.out!r}")
    check_writable(args.out, overwrite=args.overwrite)
    description = _description(args)
    path, cells = render_juice_grid(description, args.concentrations, args.storage_days, args.out,
                                    width=args.width, height=args.height, spp=args.spp, time_limit_s=args.time_limit,
                                    spp_per_pass=args.spp_per_pass, seed=args.seed, integrator=args.integrator,
                                    max_depth=args.max_depth, variant=args.variant, progress=not args.quiet,
                                    overwrite=args.overwrite)
    print(f"wrote {path} ({len(cells)} cells)", file=sys.stderr)
    if args.json:
        json.dump({"file": str(path), "cells": cells}, sys.stdout)
        sys.stdout.write("\n")
    return 0
