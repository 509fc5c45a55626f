"""BSSRDF model evaluations per second (numpy and Dr.Jit LLVM kernels) and random walks per second.

The same formula code runs on both backends (scatterlab.bssrdf.ops); ratios are against
the numpy evaluation of the same model in the same run. Prints JSON lines, then a table.

    python benchmarks/bssrdf_eval.py [--points 1000000] [--walks 200000]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from scatterlab.bssrdf import MODELS, Medium
from scatterlab.bssrdf.models import PARAMETERS
from scatterlab.bssrdf.ops import drjit_ops, drjit_parameters
from scatterlab.bssrdf.reference import simulate
from scatterlab.materials.measured import material


def best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--walks", type=int, default=200_000)
    args = parser.parse_args()

    from scatterlab.render.backend import choose_variant, mitsuba

    variant = choose_variant()
    mi = mitsuba()
    import drjit as dr

    medium = material("marble").medium()
    rng = np.random.default_rng(0)
    n = args.points
    xo = np.concatenate([rng.normal(size=(n, 2)) * 2e-3, np.zeros((n, 1))], axis=1)
    theta, phi = np.radians(rng.uniform(0, 80, n)), rng.uniform(0, 2 * np.pi, n)
    wi = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=1)
    z = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (n, 3))
    xi = np.zeros((n, 3))
    vec = lambda a: mi.Vector3f(*np.asarray(a, np.float32).T)  # noqa: E731
    xi_d, z_d, wi_d, xo_d = vec(xi), vec(z), vec(wi), vec(xo)

    rows = []
    for name, model in MODELS.items():
        numpy_s = best_of(lambda: model(medium, xi, z, wi, xo, z))
        params = drjit_parameters(PARAMETERS[name](medium))

        def run(model=model, params=params):
            dr.eval(model(medium, xi_d, z_d, wi_d, xo_d, z_d, ops=drjit_ops(), params=params))
            dr.sync_thread()  # kernels run asynchronously; wait for the result

        run()  # compile
        kernel_s = best_of(run)
        row = {"benchmark": "bssrdf_eval", "model": name, "points": n, "channels": 3,
               "numpy_evals_per_s": n / numpy_s, "drjit_evals_per_s": n / kernel_s, "variant": variant}
        rows.append(row)
        print(json.dumps(row), flush=True)

    walk_rows = []
    for albedo in (0.9, 0.99, 0.999):
        m = Medium(1000.0 * albedo, 1000.0 * (1 - albedo), 0.0, 1.3)
        result = simulate(m, walks=args.walks, batches=8)
        row = {"benchmark": "bssrdf_walks", "albedo": albedo, "walks": result.walks, "seconds": result.seconds,
               "walks_per_minute": result.walks / result.seconds * 60}
        walk_rows.append(row)
        print(json.dumps(row), flush=True)

    print(f"\n{'model':12} {'numpy [M evals/s]':>18} {'Dr.Jit ' + variant + ' [M evals/s]':>30} {'ratio':>7}", file=sys.stderr)
    for r in rows:
        print(f"{r['model']:12} {r['numpy_evals_per_s'] / 1e6:18.2f} {r['drjit_evals_per_s'] / 1e6:30.2f} "
              f"{r['drjit_evals_per_s'] / r['numpy_evals_per_s']:6.1f}×", file=sys.stderr)
    for r in walk_rows:
        print(f"random walks, albedo {r['albedo']}: {r['walks_per_minute'] / 1e6:.2f} M walks/min", file=sys.stderr)


if __name__ == "__main__":
    main()
