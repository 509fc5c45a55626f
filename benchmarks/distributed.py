"""The executor layer's costs: per-task overhead, 2 workers against 1, kernel builds per worker, and a
model of the wall time of 1,000 renders on 1–64 workers.

Per-task overhead = wall time per task on an executor minus the same tasks' render time inside
one in-process worker (scene update + render), measured on tiny tasks (32×24, 1 spp) where the
render is negligible: what scheduling, the task's trip, the result's transfer and the store cost.
Speed-up: the same realistic sweep (160×120, 64 spp, 8 cells) on 1 and 2 Ray workers. Kernels:
the distinct generated kernels (by hash) a worker launches in its first task and new ones in
all later tasks (should be 0: the scene is loaded once and only updated).

With ``--busy N``, instead: one sweep of 10 small renders (32×24, 16 spp; start-up included, as a user
meets it) in process and on 2 Ray workers, beside N processes that keep a core busy each — where Ray's
default worker priority (nice 15) starved the workers.

    python benchmarks/distributed.py           # ≈ 3 min on 2 cores
    python benchmarks/distributed.py --json    # JSON lines on stdout, the tables on stderr
    python benchmarks/distributed.py --busy 2  # beside two busy processes
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

import numpy as np

from scatterlab.distributed import ResultStore, SerialExecutor, make_executor, sweep_tasks
from scatterlab.distributed.sweep import run_sweep
from scatterlab.distributed.worker import SceneWorker
from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

CONCENTRATIONS = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0, 1.5, 2.0]


def tasks(count: int, *, width: int, height: int, spp: int):
    values = list(np.geomspace(0.05, 3.0, count))
    return sweep_tasks(LiquidGlassScene(), [("concentration_g_per_l", "concentration", values)], width=width,
                       height=height, spp=spp, spp_per_pass=min(spp, 4))


def sweep_seconds(task_list, executor) -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        summary = run_sweep(task_list, ResultStore(folder), executor, progress=False)
        assert summary["rendered"] == len(task_list) and not summary["failed"]
        return time.perf_counter() - start


def busy_machine(busy: int) -> list[dict]:
    """Wall time of a first sweep (executor made, 10 renders) in process and on 2 Ray workers, beside
    ``busy`` processes spinning on a core each."""
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    rows = []
    try:
        for engine, workers in (("serial", None), ("ray", 2)):
            start = time.perf_counter()
            executor = make_executor(engine, workers=workers)
            try:
                sweep_seconds(tasks(10, width=32, height=24, spp=16), executor)
                seconds = time.perf_counter() - start  # start-up and sweep, not the shutdown
            finally:
                executor.close()
            rows.append({"measure": "busy_machine", "busy_processes": busy, "engine": engine, "workers": workers or 1,
                         "seconds": seconds})
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--busy", type=int, metavar="N", help="only the sweep beside N busy processes")
    args = parser.parse_args()
    if args.busy is not None:
        if not 0 <= args.busy <= 64:
            parser.error("--busy must be in [0, 64]")
        for row in busy_machine(args.busy):
            print(f"beside {row['busy_processes']} busy processes: {row['engine']} ({row['workers']} worker(s)), "
                  f"10 renders of 32×24 at 16 spp with start-up: {row['seconds']:.1f} s", file=sys.stderr)
            if args.json:
                print(json.dumps(row), flush=True)
        return 0
    rows = []

    def report(row: dict, text: str) -> None:
        rows.append(row)
        print(text, file=sys.stderr)
        if args.json:
            print(json.dumps(row), flush=True)

    tiny = tasks(40, width=32, height=24, spp=1)
    worker = SceneWorker(count_kernels=True)
    first = worker.run(tiny[0])
    start = time.perf_counter()
    later = [worker.run(t) for t in tiny[1:]]
    render_ms = 1e3 * (time.perf_counter() - start) / len(later)
    report({"measure": "kernel_builds", "first_task": first["kernels_built"],
            "later_tasks": sum(r["kernels_built"] for r in later), "scenes_loaded": worker.scenes_loaded},
           f"distinct kernels: first task {first['kernels_built']}, new in the next {len(later)} tasks "
           f"{sum(r['kernels_built'] for r in later)}; scenes loaded {worker.scenes_loaded}")
    report({"measure": "in_process_task_ms", "ms": render_ms}, f"in-process worker, tiny task: {render_ms:.1f} ms")

    serial = SerialExecutor()
    sweep_seconds(tiny[:2], serial)  # compile
    serial_ms = 1e3 * sweep_seconds(tiny, serial) / len(tiny)
    report({"measure": "overhead_ms", "engine": "serial", "workers": 1, "ms_per_task": serial_ms,
            "overhead_ms": serial_ms - render_ms},
           f"serial executor: {serial_ms:.1f} ms per tiny task → store + sheet overhead {serial_ms - render_ms:.1f} ms")

    realistic = tasks(8, width=160, height=120, spp=64)
    serial_real = sweep_seconds(realistic, serial)
    report({"measure": "sweep_s", "engine": "serial", "workers": 1, "seconds": serial_real},
           f"serial, 8 × (160×120, 64 spp): {serial_real:.1f} s")
    for workers in (1, 2):
        start = time.perf_counter()
        executor = make_executor("ray", workers=workers)
        sweep_seconds(tiny[:2 * workers], executor)  # start the actors and compile their kernels
        startup = time.perf_counter() - start
        ray_ms = 1e3 * sweep_seconds(tiny, executor) / len(tiny)
        real = sweep_seconds(realistic, executor)
        executor.close()
        import ray

        ray.shutdown()
        report({"measure": "ray", "workers": workers, "startup_s": startup, "ms_per_tiny_task": ray_ms,
                "overhead_ms": ray_ms - render_ms / workers, "sweep_s": real, "speedup_vs_serial": serial_real / real},
               f"ray, {workers} worker(s): start-up + first kernels {startup:.1f} s; {ray_ms:.1f} ms per tiny task "
               f"(overhead ≈ {ray_ms - render_ms / workers:.1f} ms); 8 realistic renders {real:.1f} s "
               f"(×{serial_real / real:.2f} of serial)")
    one = next(r for r in rows if r.get("measure") == "ray" and r["workers"] == 1)
    two = next(r for r in rows if r.get("measure") == "ray" and r["workers"] == 2)
    per_render = one["sweep_s"] / len(realistic)
    fixed, overhead = one["startup_s"], one["overhead_ms"] / 1e3
    print("\nmodel of 1,000 realistic renders (fixed start-up + per-task overhead + render, perfect balance):",
          file=sys.stderr)
    for workers in (1, 2, 4, 8, 16, 32, 64):
        wall = fixed + 1000 * (per_render + overhead) / workers
        report({"measure": "model_1000", "workers": workers, "seconds": wall},
               f"  {workers:>2} workers: {wall / 60:7.1f} min")
    report({"measure": "speedup_2_over_1", "ratio": one["sweep_s"] / two["sweep_s"]},
           f"2 workers over 1 on this machine: ×{one['sweep_s'] / two['sweep_s']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
