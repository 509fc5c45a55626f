"""``scatterlab sss``: translucent objects — BSSRDF reference, scattered-radiosity maps, volume ground truth."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scatterlab.bssrdf.models import MODEL_LABELS, MODELS
from scatterlab.cli._arguments import integer, number, positive_int
from scatterlab.files import output_folder
from scatterlab.render.backend import VARIANTS
from scatterlab.render.scenes.translucent import LIGHTS, METHODS, PRESETS
from scatterlab.render.sss import ESTIMATOR_DESCRIPTIONS, ESTIMATORS

ESTIMATOR_HELP = "; ".join(f"{name}: {text}" for name, text in ESTIMATOR_DESCRIPTIONS.items())
SCENES = ", ".join(PRESETS)


def register(groups: argparse._SubParsersAction) -> None:
    group = groups.add_parser("sss", help="translucent objects: BSSRDF reference, radiosity maps, volume ground truth")
    commands = group.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(group))
    render = commands.add_parser(
        "render", help="render a translucent object (progressive; Ctrl-C keeps what is rendered)",
        description="Render a translucent object from the materials database on a floor. --method reference "
                    "carries the subsurface light with a diffusion BSSRDF; --method maps uses scattered-radiosity maps "
                    "(interactive, view independent; paper III); --method volume renders the object as a homogeneous "
                    "medium in a smooth dielectric (brute force, the physical ground truth). Writes FILE.png (sRGB) "
                    "and FILE.exr (linear).")
    _scene_arguments(render)
    render.add_argument("--method", choices=METHODS, default=METHODS[0],
                        help="reference: diffusion BSSRDF, path traced (default); maps: scattered-radiosity maps; "
                             "volume: brute-force volume rendering")
    render.add_argument("--estimator", choices=ESTIMATORS, default=ESTIMATORS[0], help=ESTIMATOR_HELP)
    render.add_argument("--spp", type=positive_int, metavar="N", help="samples per pixel; frames for --method maps "
                                                                      "(default 256 unless --time-limit is given)")
    render.add_argument("--time-limit", type=number(0, 1e7, low_open=True), metavar="S", help="stop after about S seconds")
    render.add_argument("--surface-samples", type=integer(1, 1 << 16), metavar="M",
                        help="surface samples per pass of the thesis estimator (default 64)")
    render.add_argument("--spp-per-pass", type=positive_int, default=4, metavar="N", help="samples per progressive pass")
    _maps_arguments(render)
    render.add_argument("--out", required=True, metavar="FILE.png|FILE.exr")
    render.add_argument("--save-scene", metavar="FILE.json", help="also write the scene description as JSON")
    render.add_argument("--variant", choices=VARIANTS, help="Mitsuba variant (default: CUDA if present)")
    _common_output(render)
    render.set_defaults(run=run_render)

    compare = commands.add_parser(
        "compare", help="equal-time comparison of the radiosity maps and the reference renderer",
        description="Render a scene with the scattered-radiosity maps and with the reference renderer for the same "
                    "time, and measure both against a converged reference render (paper III, Figs. 7-9). Writes "
                    "DIR/{maps,reference,converged}.{png,exr}, DIR/error_{maps,reference}.png and DIR/summary.json.")
    _scene_arguments(compare)
    compare.add_argument("--time", type=number(0, 1e5, low_open=True), required=True, metavar="S",
                         help="seconds for each method")
    compare.add_argument("--estimator", choices=ESTIMATORS, default=ESTIMATORS[0], help=ESTIMATOR_HELP)
    compare.add_argument("--reference-spp", type=positive_int, default=1024, metavar="N",
                         help="samples per pixel of the converged reference (default 1024)")
    compare.add_argument("--converged", metavar="FILE.exr", help="use this converged reference instead of rendering one")
    _maps_arguments(compare)
    compare.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    _common_output(compare)
    compare.set_defaults(run=run_compare)

    animate = commands.add_parser(
        "animate", help="render the object moving or deforming (the blob), maps recomputed every frame",
        description="Render frames of an animation with scattered-radiosity maps: the blob's Gaussians move (its "
                    "surface is extracted anew each frame) and --spin turns any built-in object. Nothing is "
                    "precomputed: every frame recaptures the light buffer, the maps and the VPLs. Writes "
                    "DIR/frame_0000.png ...")
    _scene_arguments(animate, default_scene="blob")
    animate.add_argument("--duration", type=number(0, 1e4, low_open=True), default=2.0, metavar="S",
                         help="animation seconds (default 2)")
    animate.add_argument("--fps", type=number(0, 240, low_open=True), default=12.0, help="frames per second (default 12)")
    animate.add_argument("--spin", type=number(-3600, 3600), default=0.0, metavar="DEG_PER_S",
                         help="turn the object about the vertical axis")
    animate.add_argument("--frames-per-step", type=integer(1, 4096), default=1, metavar="F",
                         help="map frames accumulated per animation frame (default 1: fully flexible mode)")
    _maps_arguments(animate)
    animate.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    _common_output(animate)
    animate.set_defaults(run=run_animate)


def _scene_arguments(parser: argparse.ArgumentParser, default_scene: str = "marble") -> None:
    parser.add_argument("--scene", default=default_scene, metavar="NAME|FILE.json",
                        help=f"a built-in scene ({SCENES}) or a JSON description (default {default_scene})")
    parser.add_argument("--model", choices=tuple(MODELS),
                        help="BSSRDF model (default: the scene's, directional)")
    parser.add_argument("--material", help="a name from 'scatterlab materials list' (default: the scene's)")
    parser.add_argument("--mesh", metavar="FILE.ply|FILE.obj", help="render this mesh instead of the scene's shape")
    parser.add_argument("--scale", type=number(1e-4, 100), metavar="S",
                        help="object size in metres, its largest side (default: the scene's, 0.05); the thesis' "
                             "Fig. 9 uses 0.01, 0.1 and 1")
    parser.add_argument("--light", choices=LIGHTS,
                        help="the main light's kind (default: the scene's; none: the environment alone)")
    parser.add_argument("--animation-time", type=number(0, 1e6), metavar="T",
                        help="pose the object at animation time T seconds (the blob deforms over time)")
    parser.add_argument("--width", type=positive_int, default=256, metavar="W")
    parser.add_argument("--height", type=positive_int, default=192, metavar="H")
    parser.add_argument("--seed", type=integer(0), default=0, metavar="K", help="first random seed (default 0)")


def _maps_arguments(parser: argparse.ArgumentParser) -> None:
    maps = parser.add_argument_group("scattered-radiosity maps (--method maps, compare, animate)")
    maps.add_argument("--maps", type=integer(1, 256), default=16, metavar="K", help="map directions (default 16)")
    maps.add_argument("--samples", type=integer(1, 4096), default=4, metavar="N",
                      help="samples per colour band per texel per frame (default 4)")
    maps.add_argument("--map-resolution", type=integer(8, 4096), default=128, metavar="R",
                      help="texels per side of each map (default 128)")
    maps.add_argument("--light-resolution", type=integer(8, 8192), default=256, metavar="R",
                      help="texels per side of a light's G-buffer (default 256)")
    maps.add_argument("--vpls", type=integer(0, 4096), default=64, metavar="V",
                      help="virtual point lights carrying emergent light to the scene (default 64; 0: none)")
    maps.add_argument("--environment-lights", type=integer(0, 256), default=4, metavar="E",
                      help="directional lights drawn from the environment per frame (default 4)")
    maps.add_argument("--bounce-lights", type=integer(0, 256), default=4, metavar="B",
                      help="directions per frame gathering light the floor reflects into the object (default 4; "
                           "0: direct light only, as the paper)")
    maps.add_argument("--cavity-layers", type=integer(0, 8), default=1, metavar="L",
                      help="layers behind the outer surface that also receive the light the object sends to itself "
                           "(a cavity's far wall; default 1; 0: none)")
    maps.add_argument("--filter", type=integer(0, 8), default=0, metavar="T",
                      help="depth-aware box filter of T texels on the maps (default 0: none)")
    maps.add_argument("--vpl-shadows", action="store_true", help="trace a shadow ray to every VPL")


def _common_output(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--overwrite", action="store_true", help="replace existing output files")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--json", action="store_true", help="print a JSON summary on stdout")


def _description(args: argparse.Namespace):
    from dataclasses import replace

    from scatterlab.render.scenes.registry import read_scene

    description = read_scene(args.scene, kinds=("translucent",))
    changes = {key: value for key, value in (("model", args.model), ("material", args.material),
                                             ("size_m", args.scale),
                                             ("time_s", args.animation_time)) if value is not None}
    if args.light is not None:
        changes["light"] = replace(description.light, kind=args.light)
    if args.mesh:
        changes.update(shape="mesh", mesh_file=args.mesh)
    return replace(description, **changes) if changes else description


def _maps_options(args: argparse.Namespace):
    from scatterlab.render.sss.maps.options import MapsOptions

    return MapsOptions(maps=args.maps, samples=args.samples, map_resolution=args.map_resolution,
                       light_resolution=args.light_resolution, vpls=args.vpls,
                       environment_lights=args.environment_lights, bounce_lights=args.bounce_lights,
                       cavity_layers=args.cavity_layers,
                       filter_radius=args.filter, vpl_shadows=args.vpl_shadows)


def _dump(summary: object) -> None:
    json.dump(summary, sys.stdout)
    sys.stdout.write("\n")


def run_render(args: argparse.Namespace) -> int:
    from scatterlab.cli._rendering import render_and_write
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.io import check_outputs
    from scatterlab.render.scenes.registry import save_scene
    from scatterlab.render.scenes.translucent import load_scene

    description = _description(args)
    options = _maps_options(args)
    check_outputs(args.out, overwrite=args.overwrite)
    if args.save_scene:
        save_scene(description, args.save_scene, overwrite=args.overwrite)
    renderer = scene = None
    if args.method == "maps":
        mitsuba(args.variant)
        from scatterlab.render.sss.maps.renderer import MapsRenderer

        renderer = MapsRenderer(description, options, width=args.width, height=args.height, seed=args.seed)
        how = f"scattered-radiosity maps, {MODEL_LABELS[description.model]}, {options.maps} maps; 1 spp = 1 frame"
    else:
        scene = load_scene(description, method=args.method, estimator=args.estimator, width=args.width,
                           height=args.height, surface_samples=args.surface_samples, variant=args.variant)
        how = args.method if args.method == "volume" else f"{MODEL_LABELS[description.model]}, {args.estimator} estimator"
    rendered = render_and_write(scene, args, default_spp=256, label=how, renderer=renderer)
    if rendered is None:
        return 130
    result, files = rendered
    if args.json:
        summary = {"method": args.method, "estimator": args.estimator if args.method == "reference" else None,
                   "model": description.model, "material": description.material, "size_m": description.size_m,
                   "spp": result.spp, "seconds": result.seconds, "samples_per_second": result.samples_per_second,
                   "interrupted": result.interrupted, "files": [str(f) for f in files]}
        if renderer is not None:
            summary["ms_per_frame"] = renderer.ms_per_frame()
        _dump(summary)
    return 130 if result.interrupted else 0


def run_compare(args: argparse.Namespace) -> int:
    from scatterlab.compare.error_maps import save_error_panel
    from scatterlab.files import write_json
    from scatterlab.render.backend import mitsuba
    from scatterlab.exr import read_exr
    from scatterlab.render.io import write_image_pair

    description = _description(args)
    options = _maps_options(args)
    names = [f"{stem}.{ext}" for stem in ("maps", "reference", "converged") for ext in ("png", "exr")]
    folder = output_folder(args.out, names + ["error_maps.png", "error_reference.png", "summary.json"],
                            args.overwrite)
    mitsuba()
    from scatterlab.render.sss.maps.comparison import converged_reference, equal_time

    if args.converged:
        converged = _read_converged(read_exr, args)
    else:
        print(f"rendering the converged reference ({args.reference_spp} spp) ...", file=sys.stderr)
        converged = converged_reference(description, width=args.width, height=args.height, spp=args.reference_spp,
                                        progress=not args.quiet).image
    results = equal_time(description, args.time, converged, options=options, estimator=args.estimator,
                         seed=args.seed, progress=not args.quiet)
    write_image_pair(folder / "converged.png", converged, overwrite=args.overwrite)
    for result in results:
        write_image_pair(folder / f"{result.method}.png", result.image, overwrite=args.overwrite)
        save_error_panel(result.image, converged, folder / f"error_{result.method}.png",
                         labels=(f"{result.method}, {args.time:g} s", "converged reference"), overwrite=args.overwrite)
    summary = [result.summary() for result in results]
    write_json(folder / "summary.json", summary, overwrite=args.overwrite)
    for result in results:
        print(f"{result.method:9s}  RMSE {result.rmse:.4f}  {result.frames:5d} frames  "
              f"{result.ms_per_frame:8.1f} ms/frame", file=sys.stderr)
    print(f"wrote {folder}/", file=sys.stderr)
    if args.json:
        _dump(summary)
    return 0


def _read_converged(read_exr, args: argparse.Namespace):
    from scatterlab.errors import ScatterLabError

    path = Path(args.converged)
    if not path.is_file():
        raise ScatterLabError(f"converged reference {path} does not exist")
    image = read_exr(path)
    if image.shape[:2] != (args.height, args.width):
        raise ScatterLabError(f"converged reference {path} is {image.shape[1]}x{image.shape[0]}, not the requested "
                              f"{args.width}x{args.height} (set --width/--height to match)")
    return image[..., :3]


def run_animate(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scatterlab.render.backend import mitsuba
    from scatterlab.render.io import write_png

    description = replace(_description(args), spin_deg_per_s=args.spin)
    options = _maps_options(args)
    count = max(1, int(round(args.duration * args.fps)))
    names = [f"frame_{i:04d}.png" for i in range(count)]
    folder = output_folder(args.out, names, args.overwrite)
    mitsuba()
    from scatterlab.render.sss.maps.renderer import MapsRenderer

    renderer = MapsRenderer(description, options, width=args.width, height=args.height, seed=args.seed)
    renderer.render_pass()  # the first frame compiles the kernels: not timed
    renderer.reset_timings()
    written = 0
    try:
        for i, name in enumerate(names):
            renderer.update(replace(description, time_s=description.time_s + i / args.fps))
            for _ in range(args.frames_per_step):
                renderer.render_pass()
            write_png(folder / name, renderer.image, overwrite=args.overwrite)
            written += 1
            if not args.quiet:
                print(f"\rframe {written}/{count}", end="", file=sys.stderr)
    except KeyboardInterrupt:
        print("\nscatterlab: interrupted; the frames written so far are kept", file=sys.stderr)
    if not args.quiet:
        print(file=sys.stderr)
    timings = renderer.ms_per_frame()
    steps = ", ".join(f"{name} {value:.1f}" for name, value in timings.items() if name != "total")
    print(f"wrote {written} frames to {folder}/; {timings['total']:.1f} ms per map frame ({steps} ms)",
          file=sys.stderr)
    if args.json:
        _dump({"frames": written, "ms_per_frame": timings, "folder": str(folder)})
    return 0 if written == count else 130
