"""``scatterlab view``: the interactive appearance viewer in the browser."""

from __future__ import annotations

import argparse

from scatterlab.cli._arguments import integer
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS


def register(groups: argparse._SubParsersAction) -> None:
    parser = groups.add_parser("view", help="interactive viewer in the browser (progressive, live sliders)",
                               description="Start a local web server with a progressively refining rendering, "
                                           "sliders, camera orbit and photo comparison: the juice glass (path "
                                           "traced), or a translucent object (scattered-radiosity maps, with a "
                                           "material picker and a movable light).")
    parser.add_argument("--scene", default="juice", metavar="juice|NAME|FILE.json",
                        help="juice (default: the juice glass), a built-in translucent scene (marble, candle, blob, "
                             "...; see 'sss render --help'), or a JSON description of either")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; others need the printed token)")
    parser.add_argument("--port", type=integer(1, 65535), default=8000)
    parser.add_argument("--width", type=integer(16, 4096), default=400)
    parser.add_argument("--height", type=integer(12, 4096), default=300)
    parser.add_argument("--variant", choices=("cuda_ad_rgb", "llvm_ad_rgb"))
    parser.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR,
                        help=f"integrator (default {DEFAULT_INTEGRATOR})")
    parser.set_defaults(run=run_view)


def _scene(name: str):
    """The juice glass, a translucent preset, or a JSON file of either (told apart by its fields)."""
    import json
    from pathlib import Path

    from scatterlab.errors import ScatterLabError
    from scatterlab.render.scenes.description import load_json
    from scatterlab.render.scenes.juice_glass import JuiceGlassScene
    from scatterlab.render.scenes.translucent import PRESETS, TranslucentScene, preset

    if name == "juice":
        return JuiceGlassScene()
    if name in PRESETS:
        return preset(name)
    if not name.lower().endswith(".json"):
        raise ScatterLabError(f"unknown scene {name!r}; give juice, one of {', '.join(PRESETS)}, or a .json file")
    try:
        fields = json.loads(Path(name).read_text())
    except (OSError, ValueError):
        fields = {}  # load_json reports what is wrong with the file
    translucent = isinstance(fields, dict) and ("material" in fields or "shape" in fields)
    return load_json(TranslucentScene if translucent else JuiceGlassScene, name)


def run_view(args: argparse.Namespace) -> int:
    from scatterlab.viewer.server import serve

    scene = _scene(args.scene)
    serve(scene, host=args.host, port=args.port, width=args.width, height=args.height, variant=args.variant,
          integrator=args.integrator)
    return 0
