"""``scatterlab view``: the interactive appearance viewer in the browser."""

from __future__ import annotations

import argparse

from scatterlab.cli._arguments import integer
from scatterlab.materials.liquids import names as liquid_names
from scatterlab.render.backend import VARIANTS
from scatterlab.render.integrators import DEFAULT_INTEGRATOR, INTEGRATORS
from scatterlab.render.scenes.registry import presets
from scatterlab.viewer.worker import SAMPLES_PER_PASS


def register(groups: argparse._SubParsersAction) -> None:
    parser = groups.add_parser("view", help="interactive viewer in the browser (progressive, live sliders)",
                               description="Start a local web server with a progressively refining rendering, "
                                           "sliders, camera orbit and photo comparison: the juice glass (path "
                                           "traced), or a translucent object (scattered-radiosity maps, with a "
                                           "material picker and a movable light).")
    parser.add_argument("--scene", default="juice", metavar="juice|NAME|FILE.json",
                        help="juice (default: the glass of liquid), a built-in translucent scene ("
                             f"{', '.join(n for n, (kind, _) in presets().items() if kind.name == 'translucent')}), "
                             "or a JSON description of either")
    parser.add_argument("--liquid", metavar="NAME|RECIPE.json",
                        help=f"the liquid in the glass: {', '.join(liquid_names())} or a recipe file (default: the "
                             "scene's, juice); the page's menu switches between the built-in ones")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--no-token", action="store_true",
                        help="serve without the token the printed URL carries (loopback only; any page in this "
                             "browser could then drive the viewer)")
    parser.add_argument("--port", type=integer(1, 65535), default=8000)
    parser.add_argument("--width", type=integer(16, 4096), default=400)
    parser.add_argument("--height", type=integer(12, 4096), default=300)
    parser.add_argument("--variant", choices=VARIANTS)
    parser.add_argument("--integrator", choices=INTEGRATORS, default=DEFAULT_INTEGRATOR,
                        help=f"integrator (default {DEFAULT_INTEGRATOR})")
    parser.add_argument("--spp-per-pass", type=integer(1, 4096), metavar="N",
                        help="samples per pixel of each progressive pass of the glass (default: about "
                             f"{SAMPLES_PER_PASS:,} samples a pass; fewer: more frequent frames of a dense liquid)")
    parser.set_defaults(run=run_view)


def _scene(name: str):
    """The juice glass, a translucent preset, or a JSON file of either."""
    from scatterlab.render.scenes.registry import read_scene
    from scatterlab.viewer.server import MODES

    return read_scene(name, kinds=tuple(MODES))


def run_view(args: argparse.Namespace) -> int:
    from scatterlab.viewer.server import serve

    from scatterlab.errors import ScatterLabError
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

    scene = _scene(args.scene)
    if args.liquid:
        if not isinstance(scene, LiquidGlassScene):
            raise ScatterLabError("--liquid fills the glass; a translucent scene has a --material instead")
        scene = scene.with_liquid_model(args.liquid)
    if args.spp_per_pass is not None and not isinstance(scene, LiquidGlassScene):
        raise ScatterLabError("--spp-per-pass sets the glass's passes; a translucent scene renders maps per frame")
    serve(scene, host=args.host, port=args.port, width=args.width, height=args.height, variant=args.variant,
          integrator=args.integrator, spp_per_pass=args.spp_per_pass, no_token=args.no_token)
    return 0
