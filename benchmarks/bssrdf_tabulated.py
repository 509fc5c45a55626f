"""The tabulated BSSRDF (note VIII): the connections' variance gain, table cost, and accuracy per annulus.

Part 1: for three albedos, the walk with and without the connection estimator at equal walks: the variance
of the ρ per 0.5-mfp annulus (median ratio) and the time, so the efficiency gain = variance ratio / time ratio.
Part 3 (``interpolation``): media between the nodes in g, η and θᵢ (and α′) against a walk at the exact
medium, per annulus. Part 2: the tabulated model (tables of ``--walks`` photons per node, built into ``--cache``) against an
independent walk (``bssrdf.reference.simulate``, 400 000 walks) per annulus 0.5–8 transport mean free paths at
normal incidence, green channel of marble, skin1 and potato, next to the analytic models; node build times
and file sizes.

    python benchmarks/bssrdf_tabulated.py --walks 200000 --cache /tmp/tables    # ≈ 15 min on 2 cores
    python benchmarks/bssrdf_tabulated.py --json                                # JSON lines on stdout
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from scatterlab.bssrdf import tables
from scatterlab.bssrdf.empirical import walk
from scatterlab.bssrdf.models import ANALYTIC
from scatterlab.bssrdf.profiles import annulus_profiles
from scatterlab.bssrdf.reference import simulate
from scatterlab.bssrdf.tabulated import needed_nodes, reset_table
from scatterlab.materials.measured import material


def estimators(emit) -> None:
    edges = np.linspace(0.0, 8.0, 17)
    for albedo in (0.84, 0.987, 0.9984):
        out = {}
        for connections in (True, False):
            r = walk(albedo, 0.0, 1.3, 0.0, edges, walks=40_000, batches=16, seed=1, connections=connections)
            _, error = r.mean_and_error(r.total.sum(axis=(2, 3)))
            out[connections] = (error, r.seconds)
        variance = float(np.median(out[False][0] ** 2 / out[True][0] ** 2))
        time_ratio = out[True][1] / out[False][1]
        emit({"part": "estimators", "albedo": albedo, "variance_gain": variance, "time_ratio": time_ratio,
              "efficiency_gain": variance / time_ratio, "seconds_connections": out[True][1],
              "seconds_exits": out[False][1]})


def accuracy(emit, walks: int, cache: Path) -> None:
    tables.SETTINGS.walks, tables.SETTINGS.folder = walks, cache
    reset_table()
    for name in ("marble", "skin1", "potato"):
        m = material(name).medium().channel(1)
        mfp = 1 / float(m.reduced_sigma_t)
        edges = np.arange(0.5, 8.01, 0.5) * mfp
        start = time.perf_counter()
        ref = simulate(m, walks=400_000, radius_edges_m=np.concatenate([[0.0], edges]), batches=16, seed=77)
        mean, error = (v[1:] for v in ref.exitance("total", azimuth_average=True))
        ref_seconds = time.perf_counter() - start
        keys = needed_nodes(m, 0.0)
        start = time.perf_counter()
        models = annulus_profiles(m, ("tabulated", *ANALYTIC), 0.0, edges)
        table_seconds = time.perf_counter() - start
        size = sum(tables.Table().path(k).stat().st_size for k in keys)
        emit({"part": "accuracy", "material": name, "alpha_prime": float(m.reduced_albedo), "eta": m.eta,
              "walks_per_node": walks, "nodes": len(keys), "table_seconds": table_seconds, "node_bytes": size,
              "reference_seconds": ref_seconds, "reference_max_rel_error": float((error / mean).max()),
              "max_deviation": {k: float(np.abs(v / mean - 1).max()) for k, v in models.items()},
              "ratio": {k: (v / mean).round(4).tolist() for k, v in models.items()}})


#: Media between the table's nodes: (reduced albedo, g, η, incidence in degrees), σt′ = 1000 m⁻¹.
OFF_NODE = ((0.9, 0.45, 1.3, 0.0), (0.95, 0.0, 1.45, 0.0), (0.97, 0.7, 1.33, 0.0), (0.9, 0.0, 1.3, 31.25))


def interpolation(emit, walks: int, cache: Path) -> None:
    """The model between nodes (in g, η, θᵢ; α′ too) against a walk at the exact medium, per annulus."""
    from scatterlab.bssrdf import Medium

    tables.SETTINGS.walks, tables.SETTINGS.folder = walks, cache
    reset_table()
    for alpha_p, g, eta, incidence in OFF_NODE:
        albedo = alpha_p / (1 - g + g * alpha_p)
        sigma_t = 1000.0 / (1 - g * albedo)
        m = Medium(albedo * sigma_t, (1 - albedo) * sigma_t, g, eta)
        edges = np.arange(0.5, 8.01, 0.5) * 1e-3
        ref = simulate(m, incidence_deg=incidence, walks=400_000, radius_edges_m=np.concatenate([[0.0], edges]),
                       batches=16, seed=78)
        mean, error = (v[1:] for v in ref.exitance("total", azimuth_average=True))
        model = annulus_profiles(m, ("tabulated",), incidence, edges)["tabulated"]
        emit({"part": "interpolation", "alpha_prime": alpha_p, "g": g, "eta": eta, "incidence_deg": incidence,
              "walks_per_node": walks, "max_deviation": float(np.abs(model / mean - 1).max()),
              "rms_deviation": float(np.sqrt(np.mean((model / mean - 1) ** 2))),
              "reference_max_rel_error": float((error / mean).max()), "ratio": (model / mean).round(4).tolist()})


def emitter(as_json: bool):
    """A row printer: JSON lines on stdout, or rounded rows (without the per-annulus ratios) on stderr."""

    def emit(row: dict) -> None:
        if as_json:
            print(json.dumps(row), flush=True)
        else:
            print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items() if k != "ratio"},
                  file=sys.stderr)

    return emit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--walks", type=int, default=200_000, help="photons per table node")
    parser.add_argument("--cache", type=Path, default=tables.cache_folder(), help="table node folder")
    parser.add_argument("--part", choices=("all", "estimators", "accuracy", "interpolation"), default="all")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    emit = emitter(args.json)
    if args.part in ("all", "estimators"):
        estimators(emit)
    if args.part in ("all", "accuracy"):
        accuracy(emit, args.walks, args.cache)
    if args.part in ("all", "interpolation"):
        interpolation(emit, args.walks, args.cache)


if __name__ == "__main__":
    main()
