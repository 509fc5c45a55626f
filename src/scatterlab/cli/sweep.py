"""``scatterlab sweep render|sss|brdf|scene``: parameter studies of a liquid, a translucent object, a MERL
sphere or any scene kind, in-process or on Ray, into a resumable result store."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from scatterlab.cli._arguments import integer, positive_int, print_json
from scatterlab.cli._executors import add_executor_flags, executor_from
from scatterlab.cli._liquids import add_set_flag
from scatterlab.render.backend import VARIANTS
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS

STORE = ("Writes a result store (DIR: renders/*.exr|png, manifest.jsonl, sheet.png, summary.json); re-running the "
         "same command renders only what is missing or damaged, and Ctrl-C keeps every finished render. Runs on a "
         "local Ray cluster by default (--workers N), joins one with --address or RAY_ADDRESS, or runs in this "
         "process with --executor serial (docs/distributed.md).")


def register(groups: argparse._SubParsersAction) -> None:
    from scatterlab.render.scenes.registry import SCENE_KINDS, presets
    from scatterlab.render.scenes.translucent import PROGRESSIVE_METHODS
    from scatterlab.render.sss import ESTIMATORS

    group = groups.add_parser("sweep", help="parameter studies on many workers (Ray), resumable")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))
    render = commands.add_parser("render", help="a liquid in its glass over every combination of parameter values",
                                 description="Render the glass of a liquid at every combination of the --vary "
                                             "values. " + STORE)
    render.add_argument("--liquid", default="juice", metavar="NAME|RECIPE.json", help="the liquid (default juice)")
    render.add_argument("--vary", action="append", required=True, metavar="NAME=V1,V2,…",
                        help="a parameter of the liquid and its values; repeatable (the first two make the sheet)")
    add_set_flag(render)
    render.add_argument("--scene", metavar="FILE.json", help="scene description (geometry, light, camera, liquid)")
    render.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR)
    render.add_argument("--max-depth", type=integer(-1), default=None, metavar="N",
                        help="longest path, -1 for none (default: the liquid's)")
    _add_common_flags(render, width=160, height=120)
    render.set_defaults(run=run_sweep_render)

    sss = commands.add_parser("sss", help="a translucent object over every combination of scene field values",
                              description="Render a translucent scene (scatterlab sss render's) with its fields — "
                                          "material, material_scale, model, light.elevation_deg, … — set to every "
                                          "combination of the --vary values. " + STORE)
    sss.add_argument("--scene", default="marble", metavar="PRESET|FILE.json", help="a preset or a scene file")
    _add_field_flag(sss, "material_scale=0.5,1,2 or model=standard,directional")
    sss.add_argument("--method", choices=PROGRESSIVE_METHODS, default=PROGRESSIVE_METHODS[0],
                     help="reference: diffusion BSSRDF (default); volume: brute-force volume rendering")
    sss.add_argument("--estimator", choices=ESTIMATORS, default=ESTIMATORS[0])
    _add_common_flags(sss, width=128, height=96)
    sss.set_defaults(run=run_sweep_sss)

    brdf = commands.add_parser("brdf", help="a MERL sphere over every combination of scene field values",
                               description="Render the MERL preview sphere (scatterlab brdf render's) with its fields "
                                           "— material_file, light.elevation_deg, camera.azimuth_deg, … — set to "
                                           "every combination of the --vary values. " + STORE)
    brdf.add_argument("--material", metavar="FILE.binary", help="the MERL table (or vary material_file)")
    brdf.add_argument("--scene", metavar="FILE.json", help="a preview-sphere scene file")
    _add_field_flag(brdf, "material_file=a.binary,b.binary or light.elevation_deg=20,50")
    _add_common_flags(brdf, width=128, height=128)
    brdf.set_defaults(run=run_sweep_brdf)

    scene = commands.add_parser("scene", help="any scene kind over every combination of scene field values",
                                description="Render a built-in scene or a scene file of any kind ("
                                            f"{', '.join(SCENE_KINDS)}) with its fields set to every combination "
                                            "of the --vary values, with the kind's default options. " + STORE)
    scene.add_argument("--scene", required=True, metavar="NAME|FILE.json",
                       help=f"a built-in scene ({', '.join(presets())}) or a scene file")
    _add_field_flag(scene, "camera.azimuth_deg=0,90,180 or environment.rotation_deg=0,45")
    _add_common_flags(scene, width=128, height=96)
    scene.set_defaults(run=run_sweep_scene)


def _add_field_flag(parser: argparse.ArgumentParser, example: str) -> None:
    parser.add_argument("--vary", action="append", required=True, metavar="FIELD=V1,V2,…",
                        help=f"a scene field and its values, e.g. {example}; repeatable")


def _add_common_flags(parser: argparse.ArgumentParser, *, width: int, height: int) -> None:
    parser.add_argument("--spp", type=positive_int, default=64, metavar="N", help="samples per pixel (default 64)")
    parser.add_argument("--width", type=positive_int, default=width, metavar="W", help=f"image width (default {width})")
    parser.add_argument("--height", type=positive_int, default=height, metavar="H",
                        help=f"image height (default {height})")
    parser.add_argument("--seed", type=integer(0, 2**30), default=0, metavar="K", help="first random seed (default 0)")
    parser.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per pass")
    parser.add_argument("--variant", choices=VARIANTS, help="Mitsuba variant (default: CUDA if present)")
    parser.add_argument("--out", required=True, metavar="DIR", help="the result store (created, or resumed)")
    add_executor_flags(parser, default="ray")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print the JSON summary on stdout")


def run_sweep_render(args: argparse.Namespace) -> int:
    from scatterlab.cli._liquids import given_values, vary
    from scatterlab.cli.render import scene_description
    from scatterlab.distributed import sweep_tasks
    from scatterlab.materials import get_liquid

    liquid = get_liquid(args.liquid)
    description = scene_description(args.scene, liquid.name, given_values(args, liquid))
    axes = []
    for text in args.vary:
        key, values = vary(liquid, text)
        axes.append((key, liquid.parameter(key).flag, values))
    max_depth = args.max_depth if args.max_depth is not None else liquid.max_depth
    tasks = sweep_tasks(description, axes, width=args.width, height=args.height, spp=args.spp, seed=args.seed,
                        spp_per_pass=args.spp_per_pass, integrator=args.integrator, max_depth=max_depth)
    return _run(args, tasks, f"{liquid.title.lower()} sweep")


def run_sweep_sss(args: argparse.Namespace) -> int:
    from scatterlab.distributed.tasks import field_tasks
    from scatterlab.render.scenes.registry import read_scene

    description = read_scene(args.scene, kinds=("translucent",))
    tasks = field_tasks(description, _field_axes(args.vary), width=args.width, height=args.height, spp=args.spp,
                        seed=args.seed, spp_per_pass=args.spp_per_pass,
                        options={"method": args.method, "estimator": args.estimator})
    return _run(args, tasks, "translucent sweep")


def run_sweep_brdf(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scatterlab.brdf.merl import read_merl
    from scatterlab.distributed.tasks import field_tasks
    from scatterlab.errors import ScatterLabError
    from scatterlab.render.scenes.brdf_sphere import BRDFSphereScene
    from scatterlab.render.scenes.registry import read_scene

    description = read_scene(args.scene, kinds=("brdf_sphere",)) if args.scene else BRDFSphereScene()
    if args.material:
        description = replace(description, material_file=str(Path(args.material).resolve()))
    axes = _field_axes(args.vary)
    files = [v for name, values in axes if name == "material_file" for v in values]
    if not files and not description.material_file:
        raise ScatterLabError("give --material FILE.binary or --vary material_file=…")
    for file in files or [description.material_file]:
        read_merl(file)  # a clear error for a bad table before any worker starts
    tasks = field_tasks(description, axes, width=args.width, height=args.height, spp=args.spp,
                        seed=args.seed, spp_per_pass=args.spp_per_pass)
    return _run(args, tasks, "MERL sweep")


def run_sweep_scene(args: argparse.Namespace) -> int:
    from scatterlab.distributed.tasks import field_tasks
    from scatterlab.render.scenes.registry import kind_of, read_scene

    description = read_scene(args.scene)
    tasks = field_tasks(description, _field_axes(args.vary), width=args.width, height=args.height, spp=args.spp,
                        seed=args.seed, spp_per_pass=args.spp_per_pass)
    return _run(args, tasks, f"{kind_of(description).name} sweep")


def _field_axes(texts: list[str]) -> list[tuple[str, list]]:
    """``material_scale=0.5,1`` → ("material_scale", [0.5, 1.0]); integers, numbers, true/false or text
    (a field whose name ends in ``file`` holds paths, made absolute, since workers may run elsewhere)."""
    from scatterlab.errors import ScatterLabError

    axes = []
    for text in texts:
        name, sep, values = text.partition("=")
        items = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or not name.strip() or not items:
            raise ScatterLabError(f"--vary takes FIELD=V1,V2,…, got {text!r}")
        name = name.strip().replace("-", "_")
        parsed = [_value(v) for v in items]
        if name.rsplit(".", 1)[-1].endswith("file"):
            parsed = [str(Path(v).resolve()) for v in items]
        axes.append((name, parsed))
    return axes


def _value(text: str):
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _run(args: argparse.Namespace, tasks, title: str) -> int:
    from scatterlab.distributed import ResultStore
    from scatterlab.distributed.sweep import run_sweep

    store = ResultStore(args.out)
    executor = executor_from(args, args.variant)
    try:
        summary = run_sweep(tasks, store, executor, title=title, progress=not args.quiet)
    finally:
        executor.close()
    print(f"{summary['rendered']} rendered, {summary['skipped']} already in {store.folder}, {summary['failed']} failed "
          f"({summary['engine']}, {summary['workers']} workers, {summary['seconds']:.1f} s)", file=sys.stderr)
    for failure in summary["failures"]:
        print(f"scatterlab: failed {failure['parameters']}: {failure['error']}", file=sys.stderr)
    if summary["interrupted"]:
        print("scatterlab: interrupted; every finished render is kept — run the same command again to resume",
              file=sys.stderr)
    if args.json:
        print_json(summary)
    return 130 if summary["interrupted"] else (1 if summary["failed"] else 0)
