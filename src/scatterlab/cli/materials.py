"""``scatterlab materials list``, ``scatterlab bssrdf profile`` and ``scatterlab bssrdf tabulate``."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from scatterlab.bssrdf.models import MODELS
from scatterlab.cli._arguments import integer, number

CHANNELS = {"r": 0, "g": 1, "b": 2}


def register(groups: argparse._SubParsersAction) -> None:
    materials = groups.add_parser("materials", help="measured scattering parameters")
    commands = materials.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(materials))
    listing = commands.add_parser("list", help="list the measured materials (Jensen 2001, Narasimhan 2006)")
    listing.add_argument("--json", action="store_true", help="print JSON on stdout")
    listing.set_defaults(run=run_list)

    bssrdf = groups.add_parser("bssrdf", help="BSSRDF models and their Monte Carlo reference")
    commands = bssrdf.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=type(bssrdf))
    profile = commands.add_parser("profile", help="profiles in the plane of incidence: models vs Monte Carlo",
                                  description="Diffuse exitance per transmitted power along the plane of incidence "
                                              "for each model and, with --reference, a Monte Carlo simulation.")
    profile.add_argument("--material", required=True, help="a name from 'scatterlab materials list'")
    profile.add_argument("--channel", choices=tuple(CHANNELS), default="g", help="colour channel (default g)")
    profile.add_argument("--models", default="standard,better,directional,pbd",
                         help=f"comma-separated, from: {', '.join(MODELS)} (default: the four diffusion models)")
    profile.add_argument("--incidence", type=number(0, 89), default=0.0, metavar="DEG", help="angle of incidence (0–89°)")
    profile.add_argument("--scale", type=number(0, 1e9, low_open=True), default=1.0, help="multiply the coefficients")
    profile.add_argument("--reference", action="store_true", help="also run the Monte Carlo reference")
    profile.add_argument("--walks", type=integer(1000, 10**9), default=200_000, help="reference random walks")
    profile.add_argument("--seed", type=integer(0), default=0)
    profile.add_argument("--out", metavar="FILE.png", help="save a plot")
    profile.add_argument("--overwrite", action="store_true", help="allow --out to replace a file")
    profile.add_argument("--json", action="store_true", help="print JSON on stdout")
    profile.set_defaults(run=run_profile)
    tabulate = commands.add_parser(
        "tabulate", help="build the tabulated BSSRDF's table nodes for a medium (cached per user)",
        description="Walk the photons of every table node the tabulated model needs for a material (or an albedo, "
                    "g and eta), with progress; nodes are cached in $XDG_CACHE_HOME/scatterlab/bssrdf-tables "
                    "and, with --out, also written as one shareable .npz. Ctrl-C stops cleanly: finished nodes stay "
                    "cached, --out is not written.")
    source = tabulate.add_mutually_exclusive_group(required=True)
    source.add_argument("--material", help="a name from 'scatterlab materials list' (every channel)")
    source.add_argument("--albedo", type=albedo_list, metavar="A[,A,A]",
                        help="single-scattering albedo(s) σs/σt in [0, 1), one per channel")
    tabulate.add_argument("--g", type=number(0, 0.95), default=0.0, help="asymmetry with --albedo (default 0)")
    tabulate.add_argument("--eta", type=number(1, 2), default=1.3, help="relative index with --albedo (default 1.3)")
    tabulate.add_argument("--incidence", type=number(0, 89), metavar="DEG",
                          help="only the nodes around this incidence (default: every incidence, as renders need)")
    tabulate.add_argument("--walks", type=integer(100, 10**8), help="photons per node (default 40000)")
    tabulate.add_argument("--out", metavar="FILE.npz", help="also write the nodes as one table file")
    tabulate.add_argument("--overwrite", action="store_true", help="allow --out to replace a file")
    tabulate.set_defaults(run=run_tabulate)


def albedo_list(text: str) -> list[float]:
    """An argparse type: one to three comma-separated albedos in [0, 1)."""
    parse = number(0.0, 1.0)
    values = [parse(v) for v in text.split(",")]
    if not 1 <= len(values) <= 3 or any(v >= 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"need one to three albedos in [0, 1), got {text!r}")
    return values


def run_list(args: argparse.Namespace) -> int:
    from scatterlab.materials.measured import all_materials

    items = all_materials()
    if args.json:
        json.dump([m.to_dict() for m in items], sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"{'material':26} {'σs [1/m] (R, G, B)':>26} {'σa [1/m] (R, G, B)':>26} {'g (R, G, B)':>20} {'η':>5}  source")
    for m in items:
        fmt = lambda v, f: ", ".join(format(x, f) for x in v)  # noqa: E731
        print(f"{m.name:26} {fmt(m.sigma_s_per_m, '.4g'):>26} {fmt(m.sigma_a_per_m, '.4g'):>26} {fmt(m.g, '.3f'):>20} "
              f"{m.eta:5.2f}  {m.source}")
    return 0


def run_profile(args: argparse.Namespace) -> int:
    from scatterlab.bssrdf.profiles import annulus_profiles, profiles, reference_profile
    from scatterlab.files import check_writable
    from scatterlab.materials.measured import material

    measured = material(args.material)
    medium = measured.medium(args.scale).channel(CHANNELS[args.channel])
    names = [m.strip() for m in args.models.split(",") if m.strip()]
    if args.out:
        check_writable(args.out, overwrite=args.overwrite)
    if args.reference:
        print(f"simulating {args.walks} random walks …", file=sys.stderr)
    models, result = profiles(medium, names, args.incidence, reference=args.reference, walks=args.walks, seed=args.seed)
    reference = reference_profile(result) if result is not None else None
    if args.out:
        from scatterlab.plotting import plot_bssrdf_profiles

        title = f"{measured.name}, channel {args.channel}, incidence {args.incidence:g}°"
        path = plot_bssrdf_profiles(models, reference, args.out, title=title, overwrite=args.overwrite)
        print(f"plot written to {path}", file=sys.stderr)
    if args.json:
        doc = {"material": measured.name, "channel": args.channel, "incidence_deg": args.incidence,
               "unit": "exitance per transmitted power [m^-2]",
               "x_m": next(iter(models.values())).x_m.tolist() if models else [],
               "models": {k: v.exitance.tolist() for k, v in models.items()}}
        if reference is not None:
            doc["reference"] = {"x_m": reference.x_m.tolist(), "exitance": reference.exitance.tolist(),
                                "error": reference.error.tolist(), "walks": result.walks, "seconds": result.seconds}
            mean, error = result.exitance("total", azimuth_average=True)
            annuli = annulus_profiles(medium, names, args.incidence, result.radius_edges_m)
            doc["annuli"] = {"edges_m": result.radius_edges_m.tolist(), "models": {k: v.tolist() for k, v in annuli.items()},
                             "reference": mean.tolist(), "reference_error": error.tolist(),
                             "mean_free_path_m": 1.0 / float(medium.reduced_sigma_t)}
        json.dump(doc, sys.stdout)
        sys.stdout.write("\n")
    elif not args.out:
        print(f"{'x [mm]':>9} " + " ".join(f"{k:>12}" for k in models))
        x = next(iter(models.values())).x_m
        for i in range(0, len(x), 20):
            print(f"{x[i] * 1e3:9.3f} " + " ".join(f"{v.exitance[i]:12.4g}" for v in models.values()))
    if result is not None:
        total, error = result.diffuse_reflectance("total")
        print(f"reference: {result.walks} walks in {result.seconds:.1f} s; diffuse reflectance within "
              f"the binned disc {total:.4f} ± {error:.4f}", file=sys.stderr)
    return 0


def run_tabulate(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from scatterlab.bssrdf import tables
    from scatterlab.bssrdf.medium import Medium
    from scatterlab.bssrdf.tabulated import needed_nodes
    from scatterlab.files import check_writable
    from scatterlab.materials.measured import material

    if args.material:
        medium = material(args.material).medium()
    else:
        albedo = np.array(args.albedo)  # one channel per value (σt = 1; the table is dimensionless)
        medium = Medium(albedo, 1.0 - albedo, np.full(len(albedo), args.g), args.eta)
    if args.out:
        check_writable(args.out, overwrite=args.overwrite)
    settings = replace(tables.SETTINGS, walks=args.walks or tables.SETTINGS.walks)
    table = tables.Table(settings)
    keys = needed_nodes(medium, args.incidence)
    folder = settings.folder or tables.cache_folder()
    print(f"{len(keys)} table nodes, {settings.walks} walks each, cached in {folder}", file=sys.stderr)
    nodes = []
    try:
        for i, key in enumerate(keys):
            cached = table.path(key).exists()
            print(f"[{i + 1}/{len(keys)}]" + (" cached" if cached else ""), file=sys.stderr, end="\n" if cached else "",
                  flush=True)
            nodes.append(table.node(key))
    except KeyboardInterrupt:
        print(f"\ninterrupted: {len(nodes)} of {len(keys)} nodes are cached; --out was not written", file=sys.stderr)
        return 130
    seconds = sum(n.provenance["seconds"] for n in nodes)
    print(f"{len(nodes)} nodes ready ({seconds:.1f} s of walks in all)", file=sys.stderr)
    if args.out:
        path = tables.write_table(args.out, nodes, overwrite=args.overwrite)
        print(f"table written to {path} ({path.stat().st_size / 1e6:.2f} MB)", file=sys.stderr)
    return 0
