"""``scatterlab compare REFERENCE TEST``: metrics and error images."""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.cli._arguments import add_image_flags, image_encoding, region_from


def register(groups: argparse._SubParsersAction) -> None:
    parser = groups.add_parser("compare", help="compare a rendering with a photograph (metrics, error map)",
                               description="Metrics between two images over the whole image, a patch or a mask. "
                                           "PNG/JPEG/TIFF are decoded from sRGB, EXR is linear.")
    parser.add_argument("reference")
    parser.add_argument("test")
    add_image_flags(parser, region_required=False, whose="reference")
    parser.add_argument("--metrics", default="rmse,ssim,flip,de2000", help="comma-separated: rmse,ssim,flip,de2000,relative")
    parser.add_argument("--error-map", metavar="FILE.png", help="write test | reference | log-error panel")
    parser.add_argument("--resize", action="store_true", help="resample the test image to the reference's size")
    parser.add_argument("--match-exposure", action="store_true", help="scale the test image to the reference first")
    parser.add_argument("--overwrite", action="store_true", help="allow --error-map to replace a file")
    parser.add_argument("--json", action="store_true", help="print JSON on stdout")
    parser.set_defaults(run=run_compare)


def run_compare(args: argparse.Namespace) -> int:
    from scatterlab.compare import compare, exposure_scale, load_image
    from scatterlab.compare.images import match_size
    from scatterlab.files import check_writable

    assume = image_encoding(args)
    if args.error_map:
        check_writable(args.error_map, overwrite=args.overwrite)
    reference = load_image(args.reference, assume=assume)
    test = match_size(load_image(args.test, assume=assume), reference.shape[:2], resize=args.resize)
    region = region_from(args)
    region.select(reference.shape)
    scale = exposure_scale(test, reference, region) if args.match_exposure else 1.0
    metrics = tuple(m.strip() for m in args.metrics.split(",") if m.strip())
    result = compare(reference, test * scale, region, metrics)
    if args.match_exposure:
        result["exposure_scale"] = scale
    if args.error_map:
        from scatterlab.compare.error_maps import save_error_panel

        path = save_error_panel(test * scale, reference, args.error_map, region=region, labels=("test", "reference"),
                                overwrite=args.overwrite)
        print(f"error map written to {path}", file=sys.stderr)
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        for key, value in result.items():
            print(f"{key:>15}: {value:.6g}" if isinstance(value, float) else f"{key:>15}: {value}")
    return 0
