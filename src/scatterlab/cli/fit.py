"""``scatterlab fit <liquid>`` (one command per registered liquid) and ``fit recipe``: production
parameters of a liquid in its glass from a photograph."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import add_image_flags, image_encoding, integer, region_from
from scatterlab.cli._executors import add_executor_flags, executor_from, on_workers
from scatterlab.cli._liquids import add_recipe_command, for_each_liquid
from scatterlab.fit.synthesis import METHODS


def register(groups: argparse._SubParsersAction) -> None:
    from scatterlab.fit.liquid_glass import GLASS_FLAGS

    group = groups.add_parser("fit", help="estimate material parameters from a photograph (analysis by synthesis)")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))

    def build(parser: argparse.ArgumentParser, liquid) -> None:
        numbers = [p.flag for p in liquid.parameters if p.kind == "number"]
        parser.description = (f"Render the glass of {liquid.title.lower()} over a grid of parameters (two seeds per "
                              "point, exposure matched over the whole image), refine, and report the estimate with "
                              "its ±2σ uncertainty and warnings when the photograph cannot pin a parameter down. The "
                              "photograph must show the scene's framing (see --scene).")
        _add_fit_flags(parser, numbers, GLASS_FLAGS)

    for_each_liquid(commands, build, help_text=lambda liquid: f"parameters of {liquid.title.lower()} in its glass, "
                                                              "or the glass's absorption")
    recipe = add_recipe_command(commands, help_text="the amounts of a recipe's components, or the glass's absorption",
                                description="As 'fit juice', for the liquid of a recipe file: --params names its "
                                            "parameters (e.g. oil-volume-fraction).", settable=False)
    _add_fit_flags(recipe, None, GLASS_FLAGS)


def _add_fit_flags(parser: argparse.ArgumentParser, numbers: list[str] | None, glass: dict) -> None:
    parser.add_argument("photo", metavar="PHOTO", help="photograph or rendering (PNG/JPEG/TIFF sRGB, EXR linear)")
    add_image_flags(parser, region_required=True, whose="photograph")
    parser.add_argument("--scene", metavar="FILE.json", help="scene description (default: the built-in glass)")
    names = ", ".join(numbers) if numbers else "the recipe's parameters"
    parser.add_argument("--params", default=",".join(numbers[:2]) if numbers else None,
                        help=f"comma-separated: {names}; glass-absorption (a scale of the crown glass's "
                             "absorption), glass-red, glass-green, glass-blue (one channel's absorption coefficient "
                             "in 1/m)" + (f"; default {','.join(numbers[:2])}" if numbers else ""))
    parser.add_argument("--method", choices=METHODS, default="grid+refine",
                        help="grid scan only; then Gauss–Newton with finite differences (default); or then "
                             "Newton steps along prbvolpath's gradients (continuous liquid parameters and glass channels)")
    parser.add_argument("--width", type=integer(16, 1024), default=64, help="render width of the fit (default 64)")
    parser.add_argument("--spp", type=integer(1, 65536), default=128,
                        help="samples per pixel per render (default 128: the juice's concentration within ~10 %%)")
    parser.add_argument("--seed", type=integer(0, 2**30), default=0)
    add_executor_flags(parser, default="serial")
    parser.add_argument("--plot", metavar="FILE.png", help="write the error landscape")
    parser.add_argument("--overwrite", action="store_true", help="allow --plot to replace a file")
    parser.add_argument("--json", action="store_true", help="print JSON on stdout")
    parser.set_defaults(run=run_fit)


def run_fit(args: argparse.Namespace) -> int:
    from scatterlab.compare import load_image
    from scatterlab.errors import ScatterLabError
    from scatterlab.files import check_writable
    from scatterlab.fit.liquid_glass import GLASS_FLAGS, fit_liquid, fit_parameters, plot_landscape
    from scatterlab.materials import get_liquid
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene
    from scatterlab.render.scenes.registry import read_scene

    if args.plot:
        check_writable(args.plot, overwrite=args.overwrite)
    liquid = args.liquid_model or get_liquid(args.recipe)
    names = {**{p.flag: p.name for p in liquid.parameters if p.kind == "number"}, **GLASS_FLAGS}
    requested = [p.strip() for p in (args.params or "").split(",") if p.strip()]
    unknown = [p for p in requested if p not in names]
    if unknown or not requested:
        raise ScatterLabError(f"unknown --params {', '.join(unknown) or '(none)'}; choose from {', '.join(names)}")
    photo = load_image(args.photo, assume=image_encoding(args))
    region = region_from(args)
    description = (read_scene(args.scene, kinds=("liquid",)) if args.scene else LiquidGlassScene()).with_liquid_model(
        liquid.name)
    parameters = [names[p] for p in requested]
    options = dict(description=description, parameters=parameters, method=args.method, width=args.width,
                   spp=args.spp, seed=args.seed, progress=not args.json)
    if not on_workers(args):
        result = fit_liquid(photo, region, **options)
    else:
        from scatterlab.distributed.fit import fit_liquid_on

        executor = executor_from(args)
        try:
            result = fit_liquid_on(executor, photo, region, **options)
        finally:
            executor.close()
    if args.plot:
        log_x = fit_parameters(liquid)[parameters[0]].log_scale
        path = plot_landscape(result, args.plot, log_x=log_x, overwrite=args.overwrite)
        print(f"error landscape written to {path}", file=sys.stderr)
    for warning in result.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        json.dump(result.to_dict(), sys.stdout)
        sys.stdout.write("\n")
        return 0
    keys = result.parameter_names
    print("  ".join(f"{k:>24}" for k in keys) + f"  {'rmse':>10}  {'cost':>10}  {'spp':>5}")
    for row in result.table:
        print("  ".join(f"{row[k]:>24.4g}" for k in keys) + f"  {row['rmse']:>10.5f}  {row['cost']:>10.5f}"
              f"  {row['spp']:>5}")
    print()
    for name, value in result.estimate.items():
        low, high = result.uncertainty[name]
        print(f"{name}: {value:.4g}  (uncertainty: {low:.4g} – {high:.4g})")
    print(f"error {result.error:.5f}, noise floor {result.noise_floor:.5f}, {result.renders} renders "
          f"({result.samples} spp in all; {result.method})")
    return 0
