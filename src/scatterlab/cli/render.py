"""``scatterlab render <liquid>`` (one command per registered liquid), ``render recipe``, ``render grid``
and ``render juice-grid``: a glass of liquid, progressively; ``render scene``: any scene kind."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import integer, number, number_list, positive_int
from scatterlab.cli._executors import add_executor_flags, on_workers
from scatterlab.cli._liquids import (add_parameter_flags, add_recipe_command, add_set_flag, for_each_liquid,
                                     given_values, vary)
from scatterlab.render.backend import VARIANTS
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS
from scatterlab.render.integrators.properties import RR_WEIGHT


def register(groups: argparse._SubParsersAction) -> None:
    group = groups.add_parser("render", help="render scenes with Mitsuba 3 (progressive)")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))

    def build(parser: argparse.ArgumentParser, liquid) -> None:
        parser.description = (f"Progressively render a glass of {liquid.title.lower()}; writes FILE.png (sRGB) and "
                              "FILE.exr (linear). Ctrl-C stops and keeps what is rendered.")
        add_parameter_flags(parser, liquid, lists=False, default="the scene's")
        _add_single_flags(parser)

    for_each_liquid(commands, build, help_text=lambda liquid: f"a glass of {liquid.title.lower()}")
    _add_single_flags(add_recipe_command(commands, help_text="a glass of your own liquid (a recipe file)",
                                         description="Progressively render a glass of the liquid a recipe JSON file "
                                                     "describes; --set NAME=VALUE changes a component's amount."))

    grid = commands.add_parser("grid", help="contact sheet of any liquid over one or two of its parameters",
                               description="Render one small image per value (pair) of --vary and assemble a "
                                           "labelled contact sheet: the first --vary runs across, the second down.")
    grid.add_argument("--liquid", metavar="NAME|RECIPE.json",
                      help="a built-in liquid or a recipe file (default: the scene's liquid, juice)")
    grid.add_argument("--vary", action="append", required=True, metavar="NAME=V1,V2,…",
                      help="a parameter and its values (e.g. fat-percent=0.1,1.5,3.5); once or twice")
    add_set_flag(grid)
    _add_grid_flags(grid)
    grid.set_defaults(run=run_grid)

    from scatterlab.render.scenes.registry import SCENE_KINDS, presets

    any_scene = commands.add_parser("scene", help="any scene kind: a built-in scene or a scene file",
                                    description="Progressively render a built-in scene ("
                                                f"{', '.join(presets())}) or a scene file of any kind "
                                                f"({', '.join(SCENE_KINDS)}, docs/scenes.md) with the kind's "
                                                "default options; writes FILE.png (sRGB) and FILE.exr (linear). "
                                                "Ctrl-C stops and keeps what is rendered.")
    any_scene.add_argument("name", metavar="NAME|FILE.json", help="a built-in scene or a scene file")
    any_scene.add_argument("--spp", type=positive_int, default=None, metavar="N",
                           help="samples per pixel (default 256 unless --time-limit is given)")
    any_scene.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S", help="stop after about S seconds")
    any_scene.add_argument("--seed", type=integer(0), default=0, metavar="K", help="first random seed (default 0)")
    any_scene.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per progressive pass")
    any_scene.add_argument("--width", type=positive_int, default=320, metavar="W")
    any_scene.add_argument("--height", type=positive_int, default=240, metavar="H")
    any_scene.add_argument("--variant", choices=VARIANTS, help="Mitsuba variant (default: CUDA if present)")
    any_scene.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    any_scene.add_argument("--overwrite", action="store_true", help="replace existing output files")
    any_scene.add_argument("--quiet", action="store_true", help="no progress bar")
    any_scene.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    _add_denoise_flag(any_scene)
    any_scene.set_defaults(run=run_scene)

    juice_grid = commands.add_parser("juice-grid", help="contact sheet over concentrations × storage periods (Fig. 3)",
                                     description="Render one small image per (concentration, storage period) and "
                                                 "assemble a labelled contact sheet (render grid with the thesis' axes).")
    juice_grid.add_argument("--concentrations", type=number_list(number(0, 100)), default=[0, 0.1, 0.2, 0.5, 1, 2],
                            metavar="C1,C2,…", help="concentrations in g/l (default 0,0.1,0.2,0.5,1,2)")
    juice_grid.add_argument("--storage-days", type=number_list(number(4, 27)), default=[4, 9.5, 27], metavar="D1,D2,…",
                            help="storage periods in days, 4–27 (default 4,9.5,27)")
    juice_grid.add_argument("--soluble-solids", type=number(0, 40), metavar="X",
                            help="soluble solids in g/dl (default 11.25)")
    _add_grid_flags(juice_grid)
    juice_grid.set_defaults(run=run_juice_grid)


def _add_single_flags(parser: argparse.ArgumentParser) -> None:
    _add_common_flags(parser)
    parser.add_argument("--spp", type=positive_int, default=None, metavar="N",
                        help="samples per pixel (default 256 unless --time-limit is given)")
    parser.add_argument("--width", type=positive_int, default=400, metavar="W")
    parser.add_argument("--height", type=positive_int, default=300, metavar="H")
    parser.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    parser.add_argument("--save-scene", metavar="FILE.json", help="also write the scene description as JSON")
    parser.add_argument("--rr-weight", type=number(0, 1, low_open=True), default=None, metavar="W",
                        help=f"volpath_mnee's roulette plays only once a path's weight is below W (default "
                             f"{RR_WEIGHT}: the juice ~1.3× lower error at equal time than 1, pbrt's rule)")
    _add_denoise_flag(parser)
    parser.set_defaults(run=run_liquid)


def _add_denoise_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--denoise", action="store_true",
                        help="also write NAME.preview.png: the image through Open Image Denoise, guided by the "
                             "albedo and normal seen through the glass (a preview: compare and fit refuse it)")


def _add_grid_flags(parser: argparse.ArgumentParser) -> None:
    _add_common_flags(parser)
    parser.add_argument("--spp", type=positive_int, default=64, metavar="N", help="samples per pixel per cell (default 64)")
    parser.add_argument("--width", type=positive_int, default=160, metavar="W", help="cell width (default 160)")
    parser.add_argument("--height", type=positive_int, default=120, metavar="H", help="cell height (default 120)")
    parser.add_argument("--out", required=True, metavar="FILE.png")
    add_executor_flags(parser, default="serial")


def _add_common_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", metavar="FILE.json", help="scene description (geometry, light, camera, liquid)")
    parser.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S",
                        help="stop after about S seconds (per cell for the grid)")
    parser.add_argument("--seed", type=integer(0), default=0, metavar="K", help="first random seed (default 0)")
    parser.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per progressive pass")
    parser.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR,
                        help=f"integrator (default {DEFAULT_INTEGRATOR}: next-event estimation through the glass; "
                             "volpathmis/volpath: Mitsuba's stock volumetric path tracers)")
    parser.add_argument("--max-depth", type=integer(-1), default=None, metavar="N",
                        help="longest path, -1 for none (default: the liquid's, 256 for juice; dense liquids "
                             "such as milk need longer paths)")
    parser.add_argument("--variant", choices=VARIANTS, help="Mitsuba variant (default: CUDA if present)")
    parser.add_argument("--spectral", action="store_true",
                        help="render in the variant's spectral twin: the liquid's σs(λ), σa(λ) feed the medium "
                             "directly, without RGB band averages (η and g stay one number)")
    parser.add_argument("--overwrite", action="store_true", help="replace existing output files")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def _variant(args: argparse.Namespace) -> str | None:
    """The variant asked for: with ``--spectral`` its spectral twin, chosen now."""
    if not args.spectral:
        return args.variant
    from scatterlab.render.backend import choose_variant

    return choose_variant(args.variant, spectral=True)


def scene_description(scene: str | None, model: str | None, changes: dict):
    """The scene (the ``scene`` file or the default) holding liquid ``model`` (the scene's own if None) with ``changes``."""
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
    from scatterlab.render.scenes.registry import read_scene

    description = read_scene(scene, kinds=("liquid",)) if scene else LiquidGlassScene()
    if model is not None:
        description = description.with_liquid_model(model)
    return description.with_liquid(**changes) if changes else description


def _max_depth(args: argparse.Namespace, description) -> int:
    return args.max_depth if args.max_depth is not None else description.liquid.liquid().max_depth


def run_liquid(args: argparse.Namespace) -> int:
    from scatterlab.cli._rendering import render_and_report
    from scatterlab.errors import ScatterLabError
    from scatterlab.materials import get_liquid
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.liquid_glass import load_scene, scene_optics
    from scatterlab.render.scenes.registry import save_scene

    if args.rr_weight is not None and args.integrator != "volpath_mnee":
        raise ScatterLabError(f"--rr-weight is a property of volpath_mnee, not of {args.integrator}")
    liquid = args.liquid_model or get_liquid(args.recipe)
    description = scene_description(args.scene, liquid.name, given_values(args, liquid))
    optics = scene_optics(description)  # validates the liquid's parameters before any rendering
    check_outputs(args.out, overwrite=args.overwrite)
    if args.save_scene:
        save_scene(description, args.save_scene, overwrite=args.overwrite)
    # OIDN needs each pixel's noise to be its own: a Gaussian filter spreads every sample over its neighbours
    scene = load_scene(description, width=args.width, height=args.height, optics=optics, integrator=args.integrator,
                       max_depth=_max_depth(args, description), variant=_variant(args),
                       pixel_filter="box" if args.denoise else "gaussian",
                       integrator_properties=None if args.rr_weight is None else {"rr_weight": args.rr_weight})
    return render_and_report(scene, args)


def run_scene(args: argparse.Namespace) -> int:
    from scatterlab.cli._rendering import render_and_report
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.registry import kind_of, read_scene

    description = read_scene(args.name)
    kind = kind_of(description)
    check_outputs(args.out, overwrite=args.overwrite)
    mitsuba(args.variant)
    box = {"pixel_filter": "box"} if args.denoise and "pixel_filter" in kind.options else {}  # as run_liquid
    scene = kind.build(description, args.width, args.height, **box)
    return render_and_report(scene, args, {"kind": kind.name})


def run_grid(args: argparse.Namespace) -> int:
    from scatterlab.errors import ScatterLabError
    from scatterlab.materials import get_liquid

    if len(args.vary) > 2:
        raise ScatterLabError("--vary at most twice (columns, then rows)")
    liquid = get_liquid(args.liquid or scene_description(args.scene, None, {}).liquid.model)
    axes = [vary(liquid, text) for text in args.vary]
    return _grid(args, scene_description(args.scene, liquid.name, given_values(args, liquid)), axes[0],
                 axes[1] if len(axes) > 1 else None)


def run_juice_grid(args: argparse.Namespace) -> int:
    changes = {} if args.soluble_solids is None else {"soluble_solids_g_per_dl": args.soluble_solids}
    return _grid(args, scene_description(args.scene, "juice", changes), ("concentration_g_per_l", args.concentrations),
                 ("storage_days", args.storage_days))


def _grid(args: argparse.Namespace, description, columns, rows) -> int:
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable
    from scatterlab.render.contact_sheet import render_grid

    if not args.out.lower().endswith(".png"):
        raise ScatterLabError(f"the contact sheet is a PNG; --out must end in .png, got {args.out!r}")
    check_writable(args.out, overwrite=args.overwrite)
    if on_workers(args):
        if args.spectral:
            raise ScatterLabError("--spectral renders in this process; leave out --executor ray")
        path, cells = _grid_on_workers(args, description, columns, rows)
    else:
        path, cells = render_grid(description, columns, rows, args.out, width=args.width, height=args.height,
                                  spp=args.spp, time_limit_s=args.time_limit, spp_per_pass=args.spp_per_pass,
                                  seed=args.seed, integrator=args.integrator,
                                  max_depth=_max_depth(args, description), variant=_variant(args),
                                  progress=not args.quiet, overwrite=args.overwrite)
    print(f"wrote {path} ({len(cells)} cells)", file=sys.stderr)
    if args.json:
        json.dump({"file": str(path), "cells": cells}, sys.stdout)
        sys.stdout.write("\n")
    return 0


def _grid_on_workers(args: argparse.Namespace, description, columns, rows):
    """The contact sheet's cells as tasks on Ray workers (through a temporary result store)."""
    import tempfile

    from scatterlab.cli._executors import executor_from
    from scatterlab.distributed import ResultStore, sweep_tasks
    from scatterlab.distributed.sweep import run_sweep
    from scatterlab.errors import ScatterLabError

    if args.time_limit is not None:
        raise ScatterLabError("--time-limit works in this process only; give --spp for a grid on workers")
    liquid = description.liquid.liquid()
    axes = [(key, liquid.parameter(key).flag, list(values)) for key, values in ([columns, rows] if rows else [columns])]
    tasks = sweep_tasks(description, axes, width=args.width, height=args.height, spp=args.spp, seed=args.seed,
                        spp_per_pass=args.spp_per_pass, integrator=args.integrator,
                        max_depth=_max_depth(args, description), pixel_filter="gaussian")
    executor = executor_from(args, args.variant)
    try:
        with tempfile.TemporaryDirectory() as folder:
            store = ResultStore(folder)
            summary = run_sweep(tasks, store, executor, title=f"{liquid.title.lower()} grid", progress=not args.quiet,
                                sheet=args.out, overwrite_sheet=args.overwrite)
    finally:
        executor.close()
    return summary["sheet"], [{**r["parameters"], "spp": r["spp"], "seconds": r["seconds"], "worker": r["worker"]}
                  for r in summary["results"]]
