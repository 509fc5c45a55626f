"""``scatterlab sss render``: translucent objects with a BSSRDF, or as a volume (the ground truth)."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import integer, number, positive_int

ESTIMATOR_HELP = ("probe: probe rays per colour band along three axes with MIS (default, fastest to converge); "
                  "camera: camera-space sampling (Mertens et al. 2003; misses points the viewer cannot see); "
                  "thesis: stored surface samples with probabilistic inclusion (the thesis' unbiased reference)")


def register(groups: argparse._SubParsersAction) -> None:
    group = groups.add_parser("sss", help="translucent objects: BSSRDF reference renderer and volume ground truth")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))
    render = commands.add_parser(
        "render", help="render a translucent object (progressive; Ctrl-C keeps what is rendered)",
        description="Render a translucent object from the materials database on a floor. --method reference "
                    "carries the subsurface light with a diffusion BSSRDF; --method volume renders the object as a "
                    "homogeneous medium in a smooth dielectric (brute force, the physical ground truth). Writes "
                    "FILE.png (sRGB) and FILE.exr (linear).")
    render.add_argument("--scene", default="marble", metavar="NAME|FILE.json",
                        help="a built-in scene (marble, sphere, torus, bunny, ketchup, skin, slab, candle) or a "
                             "JSON description (default marble)")
    render.add_argument("--method", choices=("reference", "volume"), default="reference",
                        help="reference: diffusion BSSRDF (default); volume: brute-force volume rendering")
    render.add_argument("--estimator", choices=("probe", "camera", "thesis"), default="probe", help=ESTIMATOR_HELP)
    render.add_argument("--model", choices=("directional", "better", "standard", "pbd"),
                        help="BSSRDF model (default: the scene's, directional)")
    render.add_argument("--material", help="a name from 'scatterlab materials list' (default: the scene's)")
    render.add_argument("--mesh", metavar="FILE.ply|FILE.obj", help="render this mesh instead of the scene's shape")
    render.add_argument("--scale", type=number(1e-4, 100), metavar="S",
                        help="object size in metres, its largest side (default: the scene's, 0.05); the thesis' "
                             "Fig. 9 uses 0.01, 0.1 and 1")
    render.add_argument("--light", choices=("directional", "point", "area", "environment"),
                        help="light type (default: the scene's)")
    render.add_argument("--spp", type=positive_int, metavar="N", help="samples per pixel (default 256 unless "
                                                                      "--time-limit is given)")
    render.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S", help="stop after about S seconds")
    render.add_argument("--width", type=positive_int, default=256, metavar="W")
    render.add_argument("--height", type=positive_int, default=192, metavar="H")
    render.add_argument("--surface-samples", type=integer(1, 1 << 16), metavar="M",
                        help="surface samples per pass of the thesis estimator (default 64)")
    render.add_argument("--seed", type=integer(0), default=0, metavar="K", help="first random seed (default 0)")
    render.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per progressive pass")
    render.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    render.add_argument("--save-scene", metavar="FILE.json", help="also write the scene description as JSON")
    render.add_argument("--variant", choices=("cuda_ad_rgb", "llvm_ad_rgb"), help="Mitsuba variant (default: CUDA if present)")
    render.add_argument("--overwrite", action="store_true", help="replace existing output files")
    render.add_argument("--quiet", action="store_true", help="no progress bar")
    render.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    render.set_defaults(run=run_render)


def _description(args: argparse.Namespace):
    from dataclasses import replace

    from scatterlab.render.scenes.description import load_json
    from scatterlab.render.scenes.translucent import TranslucentScene, preset

    description = load_json(TranslucentScene, args.scene) if args.scene.lower().endswith(".json") else preset(args.scene)
    changes = {key: value for key, value in (("model", args.model), ("material", args.material),
                                             ("size_m", args.scale), ("light", args.light)) if value is not None}
    if args.mesh:
        changes.update(shape="mesh", mesh_file=args.mesh)
    return replace(description, **changes) if changes else description


def run_render(args: argparse.Namespace) -> int:
    from scatterlab.cli._rendering import render_and_write
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.description import save_json
    from scatterlab.render.scenes.translucent import load_scene

    description = _description(args)
    check_outputs(args.out, overwrite=args.overwrite)
    if args.save_scene:
        save_json(description, args.save_scene, overwrite=args.overwrite)
    scene = load_scene(description, method=args.method, estimator=args.estimator, width=args.width,
                       height=args.height, surface_samples=args.surface_samples, variant=args.variant)
    how = args.method if args.method == "volume" else f"{description.model} dipole, {args.estimator} estimator"
    rendered = render_and_write(scene, args, default_spp=256, label=how)
    if rendered is None:
        return 130
    result, files = rendered
    if args.json:
        json.dump({"method": args.method, "estimator": args.estimator if args.method == "reference" else None,
                   "model": description.model, "material": description.material, "size_m": description.size_m,
                   "spp": result.spp, "seconds": result.seconds, "samples_per_second": result.samples_per_second,
                   "interrupted": result.interrupted, "files": [str(f) for f in files]}, sys.stdout)
        sys.stdout.write("\n")
    return 130 if result.interrupted else 0
