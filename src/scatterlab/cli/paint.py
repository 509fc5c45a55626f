"""``scatterlab paint``: inspect and paint a model with measured BRDFs in the browser (paper V)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from scatterlab.cli._arguments import integer


def register(groups: argparse._SubParsersAction) -> None:
    from scatterlab.brdf.synthetic import PRESETS
    from scatterlab.paint.painting import DEFAULT_TEXTURE_SIZE, LABELS_ON, builtin_meshes
    from scatterlab.paint.texels import MAX_SIZE, MIN_SIZE

    parser = groups.add_parser(
        "paint", help="paint a model with measured BRDFs in the browser (WebGL2; WebXR when a headset is there)",
        description="Start a local web page that renders a mesh with MERL BRDFs (evaluated per fragment from the "
                    "measured tables), a movable point light, SH ambient light and a reflection map, and paints "
                    "materials with a brush onto the mesh's vertices, or into a label texture when it has UVs. "
                    "Paintings are saved as JSON + PLY.")
    parser.add_argument("--mesh", metavar="FILE.ply|.obj|.glb|NAME",
                        help=f"the model: a mesh file, or built in: {', '.join(builtin_meshes())} (default bunny)")
    parser.add_argument("--materials", nargs="+", metavar="DIR|FILE.binary|PRESET",
                        help="MERL .binary files, folders of them, or synthetic presets "
                             f"({', '.join(PRESETS)}; the default is all of them)")
    parser.add_argument("--env", metavar="FILE.exr", help="a latitude–longitude environment (EXR or HDR), besides "
                                                           "the built-in studio")
    parser.add_argument("--labels", choices=("auto", *LABELS_ON), default="auto",
                        help="where paint goes: a label texture for a mesh with UVs in [0, 1] and vertices otherwise "
                             "(auto, the default), or always one of them")
    parser.add_argument("--texture-size", type=integer(MIN_SIZE, MAX_SIZE), default=DEFAULT_TEXTURE_SIZE, metavar="R",
                        help=f"the label texture's side in texels (default {DEFAULT_TEXTURE_SIZE})")
    parser.add_argument("--painting", metavar="FILE.json", help="start from a saved painting (its mesh and labels)")
    parser.add_argument("--save-dir", default="paintings", metavar="DIR",
                        help="where the page saves paintings (default ./paintings)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--no-token", action="store_true",
                        help="serve without the token the printed URL carries (loopback only; any page in this "
                             "browser could then drive the page)")
    parser.add_argument("--port", type=integer(1, 65535), default=8010)
    parser.set_defaults(run=run_paint)


def run_paint(args: argparse.Namespace) -> int:
    from scatterlab.errors import ScatterLabError
    from scatterlab.paint import painting as paintings
    from scatterlab.paint.environment import default_environment, load_environment
    from scatterlab.paint.palette import palette
    from scatterlab.paint.server import PaintApp, serve

    if args.painting and args.mesh:
        raise ScatterLabError("--painting brings its own mesh; give --painting or --mesh, not both")
    # every file an option names is read and checked before the palette's tables are built (seconds)
    loaded = paintings.load(args.painting) if args.painting else None
    mesh = loaded.mesh if loaded else paintings.model(args.mesh)
    environments = [default_environment()] + ([load_environment(args.env)] if args.env else [])
    materials, sources = palette(args.materials)
    app = PaintApp(materials, sources, mesh, environments, Path(args.save_dir), labels_on=args.labels,
                   texture_size=args.texture_size)
    if loaded:
        app.adopt(loaded)
    if app.painting.texture_size:  # before the page asks for it: seconds on a large mesh
        start = time.perf_counter()
        app.painting.sites  # noqa: B018 - computed and kept
        size = app.painting.texture_size
        print(f"label texture {size}×{size}: its texels mapped onto the model in {time.perf_counter() - start:.1f} s",
              file=sys.stderr)
    serve(app, host=args.host, port=args.port, no_token=args.no_token)
    return 0
