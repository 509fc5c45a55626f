"""The label texture's set-up and brush cost (paper V §3, issue 20): seconds to build the texel → point
map (:func:`scatterlab.paint.texels.texel_points`) for a ~100 k-triangle globe at several texture
sizes, the brush's k-d tree over it, and milliseconds per dab of ``Painting.paint``, against a dab on
the same mesh's vertices, measured in the same run. (The page tests every site in JavaScript instead:
see ``paint_frame.py``'s pages.)

    python benchmarks/paint_texels.py [--sizes 256 512 1024 2048] [--segments 316] [--dabs 50]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from scatterlab.geometry.solids import globe
from scatterlab.paint.painting import Painting
from scatterlab.paint.texels import texel_points


def _dab_ms(painting: Painting, dabs: int, rng: np.random.Generator) -> float:
    centres = painting.mesh.vertices[rng.integers(len(painting.mesh.vertices), size=dabs)]
    if painting.paint(centres[0], 0.05, 1):  # a first dab builds the brush's k-d tree before the clock
        painting.undo()
    start = time.perf_counter()
    for k, centre in enumerate(centres):
        painting.paint(centre, 0.05, k % 2)
    return 1e3 * (time.perf_counter() - start) / dabs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[256, 512, 1024, 2048])
    parser.add_argument("--segments", type=int, default=316, help="globe segments (2 · s · s/2 triangles)")
    parser.add_argument("--dabs", type=int, default=50)
    args = parser.parse_args()
    mesh = globe(args.segments)
    rng = np.random.default_rng(0)
    vertex_ms = _dab_ms(Painting(mesh, ["a", "b"]), args.dabs, rng)
    rows = []
    for size in args.sizes:
        start = time.perf_counter()
        points = texel_points(mesh, size)
        build_s = time.perf_counter() - start
        painting = Painting(mesh, ["a", "b"], texture_size=size)
        painting._sites = points  # the map just timed
        start = time.perf_counter()
        painting.paint(mesh.vertices[0], 1e-6, 1)  # builds the k-d tree
        tree_s = time.perf_counter() - start
        row = {"benchmark": "paint_texels", "faces": len(mesh.faces), "texture_size": size, "build_s": build_s, "tree_s": tree_s,
               "covered": float(np.mean(~np.isnan(points[:, 0]))), "texel_dab_ms": _dab_ms(painting, args.dabs, rng),
               "vertex_dab_ms": vertex_ms, "vertices": len(mesh.vertices)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    print(f"\n{'size':>6} {'faces':>7} {'build s':>8} {'tree s':>7} {'texel dab ms':>13} {'vertex dab ms':>14}",
          file=sys.stderr)
    for r in rows:
        print(f"{r['texture_size']:6d} {r['faces']:7d} {r['build_s']:8.2f} {r['tree_s']:7.2f} {r['texel_dab_ms']:13.2f} "
              f"{r['vertex_dab_ms']:14.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
