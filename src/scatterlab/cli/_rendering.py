"""The progressive render-and-write step shared by the rendering commands."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def render_and_write(scene: Any, args: argparse.Namespace, *, default_spp: int, label: str = "",
                     renderer: Any = None) -> tuple | None:
    """Render ``scene`` progressively (``--spp``/``--time-limit``, Ctrl-C keeps what is done) and write
    ``--out`` as PNG + EXR; returns (result, files), or None when stopped before the first pass.

    ``renderer`` replaces the default :class:`ProgressiveRenderer` of ``scene`` (e.g. the maps renderer).
    """
    from scatterlab.files import check_writable
    from scatterlab.render.io import preview_path, write_image_pair
    from scatterlab.render.progressive import ProgressiveRenderer

    denoise = getattr(args, "denoise", False)
    if denoise:
        check_writable(preview_path(args.out), overwrite=args.overwrite)
    spp = args.spp if args.spp is not None or args.time_limit is not None else default_spp
    if renderer is None:
        renderer = ProgressiveRenderer(scene, spp_per_pass=args.spp_per_pass, seed=args.seed)
    try:
        result = renderer.run(spp=spp, time_limit_s=args.time_limit, progress=not args.quiet)
    except KeyboardInterrupt:
        print("scatterlab: interrupted before the first pass finished; nothing written", file=sys.stderr)
        return None
    files = write_image_pair(args.out, result.image, overwrite=args.overwrite)
    state = "interrupted after" if result.interrupted else "rendered"
    how = label or f"{result.samples_per_second / 1e6:.2f} M samples/s"
    print(f"{state} {result.spp} spp in {result.seconds:.1f} s ({how}); wrote {files[0]} and {files[1]}",
          file=sys.stderr)
    if denoise:
        files = (*files, write_denoised_preview(scene, result.image, args))
    return result, files


def write_denoised_preview(scene: Any, image: Any, args: argparse.Namespace) -> Any:
    """``NAME.preview.png``: the image through Open Image Denoise with guides that see through the glass
    (:mod:`scatterlab.render.preview`); a preview, never an input to compare or fit."""
    from scatterlab.render.io import preview_path, write_preview_png
    from scatterlab.render.preview import denoise, guides

    albedo, normal = guides(scene, seed=args.seed)
    path = write_preview_png(preview_path(args.out), denoise(image, albedo, normal), overwrite=args.overwrite)
    print(f"wrote the denoised preview {path} (for looking only: compare and fit refuse it)", file=sys.stderr)
    return path


def render_and_report(scene: Any, args: argparse.Namespace, summary: dict | None = None) -> int:
    """:func:`render_and_write`, then the ``--json`` summary (``summary`` first); the exit code (130 when
    interrupted)."""
    from scatterlab.cli._arguments import print_json

    rendered = render_and_write(scene, args, default_spp=256)
    if rendered is None:
        return 130
    result, files = rendered
    if args.json:
        print_json({**(summary or {}), "spp": result.spp, "seconds": result.seconds,
                    "samples_per_second": result.samples_per_second, "interrupted": result.interrupted,
                    "files": [str(f) for f in files]})
    return 130 if result.interrupted else 0
