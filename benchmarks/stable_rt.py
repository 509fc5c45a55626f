"""Paper IV's Table 1 on this machine: stable ray tracing's per-phase time against supersampling.

The hairball with an orbiting camera; SRT at d_target = 1, 2, 4 (d_tolerance = 1) against
fixed-pattern supersampling at 1–6 spp, measured in the same run after a warm-up run that
compiles the kernels. Prints JSON lines, then Table 1's columns (SRT's verification and shading
together, as in the paper), each phase's share of SRT's total, and the ratio to supersampling
at the same samples per pixel.

    python benchmarks/stable_rt.py [--width 192 --height 144 --frames 8]
"""

from __future__ import annotations

import argparse
import json
import sys

from scatterlab.stable.runner import run
from scatterlab.stable.scenes import hairball


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=192)
    parser.add_argument("--height", type=int, default=144)
    parser.add_argument("--frames", type=int, default=8)
    args = parser.parse_args()
    sequence = hairball(frames=args.frames, width=args.width, height=args.height)
    warm = hairball(frames=2, width=args.width, height=args.height)
    run(warm, "srt")  # compile the ray-casting kernels once
    rows = []
    for spp in range(1, 7):
        result = run(sequence, "supersampling", spp=spp, jitter=False)
        rows.append({"benchmark": "stable_rt", "technique": "supersampling", "spp": spp, "ms_per_frame": result.ms_per_frame,
                     "phases_ms": result.phases_ms, "width": args.width, "height": args.height})
        print(json.dumps(rows[-1]), flush=True)
    for density in (1, 2, 4):
        result = run(sequence, "srt", target_density=float(density), tolerance=1.0)
        rows.append({"benchmark": "stable_rt", "technique": "srt", "d_target": density, "ms_per_frame": result.ms_per_frame,
                     "phases_ms": result.phases_ms, "width": args.width, "height": args.height})
        print(json.dumps(rows[-1]), flush=True)
    baseline = {r["spp"]: r["ms_per_frame"] for r in rows if r["technique"] == "supersampling"}
    print(f"\n{'technique':26} {'reproj':>7} {'analysis':>8} {'verif/shade':>11} {'recon':>7} {'total':>8} {'vs SS':>6}"
          f"   shares (reproj / analysis / verif+shade / recon)", file=sys.stderr)
    for r in rows:
        p = r["phases_ms"]
        cells = [p.get("reprojection"), p.get("analysis"), p.get("verification", 0.0) + p.get("shading", 0.0),
                 p.get("reconstruction")]
        text = " ".join(f"{v:{w}.1f}" if v is not None else " " * w for v, w in zip(cells, (7, 8, 11, 7)))
        if r["technique"] == "supersampling":
            print(f"{'supersampling, ' + str(r['spp']) + ' spp':26} {text} {r['ms_per_frame']:8.1f}", file=sys.stderr)
        else:
            shares = " / ".join(f"{100 * v / r['ms_per_frame']:.0f} %" for v in cells)
            print(f"{'stable, d_target = ' + str(r['d_target']):26} {text} {r['ms_per_frame']:8.1f} "
                  f"{r['ms_per_frame'] / baseline[r['d_target']]:5.2f}×   {shares}", file=sys.stderr)


if __name__ == "__main__":
    main()
