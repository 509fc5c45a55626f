"""Scattered-radiosity maps (paper III): frame times, scaling in K, equal-time quality, break-even coverage.

Parts (``--part``, default all):

* ``breakdown`` — ms per frame and per step (geometry, light G-buffers, maps, VPLs, composition)
  for the marble, candle and (deforming every frame) blob scenes; the composition is also timed
  without VPLs, which splits the VPL gather from the camera pass (paper III, Fig. 12);
* ``scaling`` — ms per frame of the maps step for K = 2 … 32 map directions, a straight-line fit,
  and the share of the object's pixels no map sees (paper III, Fig. 13);
* ``scales`` — a marble bunny-like blob at 0.01, 0.1 and 1 m: RMSE of maps and reference after the
  same time against a converged reference (paper III, Fig. 9);
* ``coverage`` — the screen coverage above which caching in maps beats evaluating Eq. 9 per pixel
  with the same N (paper III, Fig. 11: 5.8 % of a 1024² image on a GTX 780 Ti).

    python benchmarks/sss_maps.py            # ≈ 6 min on 2 cores
    python benchmarks/sss_maps.py --quick    # ≈ 1.5 min
    python benchmarks/sss_maps.py --json     # JSON lines on stdout, tables on stderr
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace

import numpy as np

from scatterlab.render.backend import choose_variant, mitsuba
from scatterlab.render.scenes.translucent import preset

PARTS = ("breakdown", "scaling", "scales", "coverage")


def _emit(args, record: dict) -> None:
    if args.json:
        print(json.dumps(record), flush=True)


def _renderer(description, options, width, height):
    from scatterlab.render.sss.maps.renderer import MapsRenderer

    renderer = MapsRenderer(description, options, width=width, height=height)
    renderer.render_pass()  # compiles the kernels
    renderer.reset_timings()
    return renderer


def breakdown(args) -> None:
    from scatterlab.render.sss.maps.options import MapsOptions

    frames = 4 if args.quick else 12
    print(f"\nms per frame, {args.width}×{args.height}, default options (K = 16, N = 4, 128² maps, 64 VPLs)",
          file=sys.stderr)
    print(f"{'scene':10s} {'geometry':>9s} {'light':>7s} {'maps':>7s} {'vpls':>6s} {'compose':>8s} "
          f"{'(no VPL)':>9s} {'total':>7s} {'fps':>5s}", file=sys.stderr)
    for name in ("marble", "candle", "blob"):
        description = preset(name)
        row = {}
        for vpls in (64, 0):
            renderer = _renderer(description, MapsOptions(vpls=vpls), args.width, args.height)
            for k in range(frames):
                if name == "blob":  # fully flexible mode: the surface deforms every frame
                    renderer.update(replace(description, time_s=(k + 1) / 12))
                renderer.render_pass()
            row[vpls] = renderer.ms_per_frame()
        with_vpls, without = row[64], row[0]
        record = {"part": "breakdown", "scene": name, "width": args.width, "height": args.height, **with_vpls,
                  "composition_without_vpls": without["composition"]}
        _emit(args, record)
        print(f"{name:10s} {with_vpls['geometry']:9.1f} {with_vpls['light_gbuffers']:7.1f} {with_vpls['maps']:7.1f} "
              f"{with_vpls['vpls']:6.1f} {with_vpls['composition']:8.1f} {without['composition']:9.1f} "
              f"{with_vpls['total']:7.1f} {1e3 / with_vpls['total']:5.1f}", file=sys.stderr)


def scaling(args) -> None:
    import drjit as dr

    from scatterlab.render.sss.maps.options import MapsOptions

    mi = mitsuba()
    counts = (2, 4, 8, 16, 32) if not args.quick else (2, 8, 32)
    frames = 3 if args.quick else 6
    description = preset("bunny", material="potato")
    rows = []
    for k in counts:
        renderer = _renderer(description, MapsOptions(maps=k, samples=16, vpls=0, bounce_lights=0), args.width,
                             args.height)
        for _ in range(frames):
            renderer.render_pass()
        timings = renderer.ms_per_frame()
        # pixels of the object that no map sees (tearing, paper III Fig. 13)
        sensor = renderer.sensor
        y, x = np.mgrid[0:args.height, 0:args.width]
        film = mi.Point2f(((x + 0.5) / args.width).ravel(), ((y + 0.5) / args.height).ravel())
        ray, _ = sensor.sample_ray(0.0, 0.0, film, mi.Point2f(0.5, 0.5))
        hit = renderer.object_scene.ray_intersect(ray)
        _, _, weight = renderer.lookup.radiosity(hit.p, hit.sh_frame.n, hit.is_valid())
        seen = np.array(hit.is_valid())
        uncovered = float(np.mean(np.array(weight)[seen] <= 0)) if seen.any() else 0.0
        dr.eval()
        rows.append((k, timings["maps"], timings["total"], uncovered))
        _emit(args, {"part": "scaling", "maps": k, "maps_ms": timings["maps"], "total_ms": timings["total"],
                     "uncovered_pixels": uncovered})
    ks, maps_ms = np.array([r[0] for r in rows], float), np.array([r[1] for r in rows])
    slope, intercept = np.polyfit(ks, maps_ms, 1)
    fit = slope * ks + intercept
    r2 = 1 - np.sum((maps_ms - fit) ** 2) / np.sum((maps_ms - maps_ms.mean()) ** 2)
    print(f"\nK scaling (potato bunny, {args.width}×{args.height}, N = 16, 128² maps, direct light)", file=sys.stderr)
    for k, m, total, uncovered in rows:
        print(f"  K = {k:2d}: maps {m:7.1f} ms, frame {total:7.1f} ms, object pixels no map sees {100 * uncovered:5.2f} %",
              file=sys.stderr)
    print(f"  fit: {slope:.2f} ms per map + {intercept:.1f} ms, R² = {r2:.4f}", file=sys.stderr)
    _emit(args, {"part": "scaling_fit", "ms_per_map": slope, "intercept_ms": intercept, "r2": r2})


def scales(args) -> None:
    from scatterlab.render.sss.maps.comparison import converged_reference, equal_time
    from scatterlab.render.sss.maps.options import MapsOptions

    seconds = 3.0 if args.quick else 10.0
    spp = 256 if args.quick else 1024
    width, height = 128, 96
    print(f"\nequal time {seconds:g} s, marble bunny-like blob, {width}×{height}; RMSE against {spp} spp",
          file=sys.stderr)
    for size in (0.01, 0.1, 1.0):
        description = preset("bunny", material="marble", size_m=size)
        converged = converged_reference(description, width=width, height=height, spp=spp).image
        results = equal_time(description, seconds, converged, options=MapsOptions())
        line = ", ".join(f"{r.method} {r.rmse:.4f} ({r.frames} frames)" for r in results)
        print(f"  {size:5.2f} m: {line}", file=sys.stderr)
        for r in results:
            _emit(args, {"part": "scales", "size_m": size, "seconds": seconds, **r.summary()})


def coverage(args) -> None:
    """Per-pixel (uncached) Eq. 9 against maps + look-ups, at growing screen coverage."""
    import drjit as dr

    from scatterlab.render.sss.maps.options import MapsOptions
    from scatterlab.render.sss.sampling import seeded_rng
    from scatterlab.render.sss.maps.radiosity import scattered_radiosity

    mi = mitsuba()
    samples, k = 32, 10
    description = preset("blob", material="regular chocolate milk")
    side = 256
    options = MapsOptions(maps=k, samples=samples, vpls=0, bounce_lights=0)
    renderer = _renderer(description, options, side, side)
    repeats = 2 if args.quick else 4
    for _ in range(repeats):
        renderer.render_pass()
    maps_ms = renderer.ms_per_frame()["maps"]
    lights = [renderer.main_light]
    per_pixel, lookup = [], []
    for distance in (2.0, 3.2, 5.0):
        view = replace(description, camera=replace(description.camera, distance=distance))
        renderer.update(view)
        y, x = np.mgrid[0:side, 0:side]
        film = mi.Point2f(((x + 0.5) / side).ravel(), ((y + 0.5) / side).ravel())
        ray, _ = renderer.sensor.sample_ray(0.0, 0.0, film, mi.Point2f(0.5, 0.5))
        hit = renderer.object_scene.ray_intersect(ray)
        seen = dr.compress(hit.is_valid())
        p, n = dr.gather(mi.Point3f, hit.p, seen), dr.gather(mi.Normal3f, hit.sh_frame.n, seen)
        pixels = dr.width(seen)
        for label, work in (("uncached", lambda s: scattered_radiosity(p, n, lights, renderer.model,
                                                                      renderer.radius_sampler, samples,
                                                                      seeded_rng(dr.arange(mi.UInt32, pixels), s))),
                            ("lookup", lambda s: renderer.lookup.radiosity(p, n, mi.Bool(True))[0])):
            dr.eval(work(0))  # compile
            tick = time.perf_counter()
            for s in range(repeats):
                dr.eval(work(s + 1))
            dr.sync_thread()
            ms = 1e3 * (time.perf_counter() - tick) / repeats
            (per_pixel if label == "uncached" else lookup).append((pixels, ms))
    px = np.array([p for p, _ in per_pixel], float)
    uncached_per_px = np.polyfit(px, [m for _, m in per_pixel], 1)[0]
    lookup_per_px = np.polyfit(px, [m for _, m in lookup], 1)[0]
    break_even = maps_ms / max(uncached_per_px - lookup_per_px, 1e-12)
    share = break_even / 1024**2
    print(f"\nbreak-even coverage (chocolate-milk blob, K = {k}, N = {samples} per band, 128² maps)", file=sys.stderr)
    for (pixels, ms), (_, lms) in zip(per_pixel, lookup):
        print(f"  {pixels:6d} object pixels: per-pixel Eq. 9 {ms:7.1f} ms, map look-ups {lms:5.1f} ms", file=sys.stderr)
    print(f"  maps {maps_ms:.1f} ms per frame; per pixel {1e3 * uncached_per_px:.2f} µs uncached, "
          f"{1e3 * lookup_per_px:.3f} µs look-up", file=sys.stderr)
    print(f"  caching wins above {break_even:,.0f} object pixels = {100 * share:.1f} % of a 1024² image "
          f"(paper: 5.8 %)", file=sys.stderr)
    _emit(args, {"part": "coverage", "maps_ms": maps_ms, "uncached_us_per_pixel": 1e3 * uncached_per_px,
                 "lookup_us_per_pixel": 1e3 * lookup_per_px, "break_even_pixels": break_even,
                 "break_even_share_1024": share})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--part", choices=(*PARTS, "all"), default="all")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=192)
    args = parser.parse_args()
    print(f"variant {choose_variant()}", file=sys.stderr)
    mitsuba()
    for part in PARTS if args.part == "all" else (args.part,):
        globals()[part](args)


if __name__ == "__main__":
    main()
