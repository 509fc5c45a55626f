"""``scatterlab view``: the interactive appearance viewer in the browser."""

from __future__ import annotations

import argparse

from scatterlab.cli._arguments import integer
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS


def register(groups: argparse._SubParsersAction) -> None:
    parser = groups.add_parser("view", help="interactive viewer in the browser (progressive, live sliders)",
                               description="Start a local web server with the progressively refining juice "
                                           "rendering, sliders, camera orbit and photo comparison.")
    parser.add_argument("--scene", default="juice", metavar="juice|FILE.json", help="scene (default: the juice glass)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; others need the printed token)")
    parser.add_argument("--port", type=integer(1, 65535), default=8000)
    parser.add_argument("--width", type=integer(16, 4096), default=400)
    parser.add_argument("--height", type=integer(12, 4096), default=300)
    parser.add_argument("--variant", choices=("cuda_ad_rgb", "llvm_ad_rgb"))
    parser.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR,
                        help=f"integrator (default {DEFAULT_INTEGRATOR})")
    parser.set_defaults(run=run_view)


def run_view(args: argparse.Namespace) -> int:
    from scatterlab.render.scenes.description import load_json
    from scatterlab.render.scenes.juice_glass import JuiceGlassScene
    from scatterlab.viewer.server import serve

    scene = JuiceGlassScene() if args.scene == "juice" else load_json(JuiceGlassScene, args.scene)
    serve(scene, host=args.host, port=args.port, width=args.width, height=args.height, variant=args.variant,
          integrator=args.integrator)
    return 0
