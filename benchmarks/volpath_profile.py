"""Where one pass of ``volpath_mnee`` spends its time, on the glass of juice (or milk): the phases by ablation.

* **first pass**: Python tracing of the megakernel, LLVM code generation and compilation (or a cache
  hit: Dr.Jit keeps compiled kernels on disk), then execution — from Dr.Jit's kernel history;
* **steady passes**, interleaved round by round so that a drifting machine moves every figure alike:
  ``walk`` (``nee`` off: free flights, phase and BSDF sampling, roulette), ``+ connections`` (chain NEE
  with ``newton_iterations`` 0: the seed and one traced chain per attempt, the "shadow rays"), ``full``
  (Newton's solves too), and Mitsuba's ``volpathmis`` as the yardstick;
* **wavefront**: the same pass with Dr.Jit's symbolic loops off (each loop iteration its own kernels), at
  a small size;
* **chains**: solves a pass, the share that finds its chain, chains traced per solve.

    python benchmarks/volpath_profile.py [--liquid juice|milk] [--width 200 --height 150] [--rounds 8] [--json]
"""

from __future__ import annotations

import argparse
import inspect
import json
import statistics
import sys
import time

STAGES = {"walk": {"nee": False}, "+ connections": {"newton_iterations": 0}, "full": {}}


def _scene(description, width: int, height: int, integrator: str, extra: dict):
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.scenes.liquid_glass import scene_optics
    from scatterlab.render.scenes.liquid_glass.mitsuba_scene import scene_dict

    mi = mitsuba()
    spec = scene_dict(description, scene_optics(description), width=width, height=height, integrator=integrator,
                      max_depth=description.liquid.liquid().max_depth)
    spec["integrator"].update(extra)
    return mi.load_dict(spec)


def first_pass(renderer) -> dict:
    """Wall time of the first pass and Dr.Jit's own split of it (kernel history)."""
    import drjit as dr

    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()  # clears it
    start = time.perf_counter()
    renderer.render_pass()
    wall = time.perf_counter() - start
    kernels = [k for k in dr.kernel_history() if k.get("type") == dr.KernelType.JIT]
    dr.set_flag(dr.JitFlag.KernelHistory, False)
    codegen = sum(k.get("codegen_time", 0.0) for k in kernels) / 1e3
    backend = sum(k.get("backend_time", 0.0) for k in kernels) / 1e3
    execution = sum(k.get("execution_time", 0.0) for k in kernels) / 1e3
    return {"wall_s": wall, "kernels": len(kernels), "cache_hits": sum(bool(k.get("cache_hit")) for k in kernels),
            "codegen_s": codegen, "compile_s": backend, "execution_s": execution,
            "tracing_and_python_s": max(wall - codegen - backend - execution, 0.0)}


def chain_statistics(description, width: int, height: int, spp: int, passes: int = 2) -> dict:
    """Per pass: chain solves (NEE attempts past the roulette and the MIS weights' re-solves), the share that
    finds its chain, and the chains traced per solve, from a recording wrapper around the integrator's
    ``solve_chain`` (which costs the kernel a few scatters, so these passes are not timed)."""
    import drjit as dr
    import mitsuba as mi

    from scatterlab.render.integrators import volpath_mnee
    from scatterlab.render.progressive import ProgressiveRenderer

    counts = dr.zeros(mi.Float, 4)  # solves, found, traces, traces of the failed solves
    solve = volpath_mnee.solve_chain

    signature = inspect.signature(solve)

    def recording(*args, **kwargs):
        solution = solve(*args, **kwargs)
        given = signature.bind(*args, **kwargs).arguments
        through = given["active"] & given["to_surface"]  # point and directional lights solve nothing
        traces = mi.Float(solution.traces)
        for slot, (value, mask) in enumerate(((1.0, through), (1.0, through & solution.found), (traces, through),
                                              (traces, through & ~solution.found))):
            dr.scatter_reduce(dr.ReduceOp.Add, counts, value, mi.UInt32(slot), mask)
        return solution

    volpath_mnee.solve_chain = recording
    try:
        renderer = ProgressiveRenderer(_scene(description, width, height, "volpath_mnee", {}), spp_per_pass=spp, seed=0)
        for _ in range(passes):
            renderer.render_pass()
        solves, found, traces, failed_traces = (float(c) for c in counts.numpy())
    finally:
        volpath_mnee.solve_chain = solve
    return {"solves_per_pass": solves / passes, "found_share": found / max(solves, 1.0),
            "traces_per_solve": traces / max(solves, 1.0),
            "traces_per_failed_solve": failed_traces / max(solves - found, 1.0)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--liquid", choices=("juice", "milk"), default="juice")
    parser.add_argument("--width", type=int, default=200)
    parser.add_argument("--height", type=int, default=150)
    parser.add_argument("--spp-per-pass", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--json", action="store_true", help="JSON lines on stdout")
    args = parser.parse_args()

    import drjit as dr

    from scatterlab.render.backend import choose_variant
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

    variant = choose_variant()
    description = LiquidGlassScene().with_liquid_model(args.liquid)
    head = {"benchmark": "volpath_profile", "liquid": args.liquid, "width": args.width, "height": args.height,
            "spp_per_pass": args.spp_per_pass, "variant": variant}
    emit = (lambda r: print(json.dumps({**head, **r}), flush=True)) if args.json else (lambda r: None)

    configs = {**{name: ("volpath_mnee", extra) for name, extra in STAGES.items()}, "volpathmis": ("volpathmis", {})}
    renderers, firsts = {}, {}
    for name, (integrator, extra) in configs.items():
        renderers[name] = ProgressiveRenderer(_scene(description, args.width, args.height, integrator, extra),
                                              spp_per_pass=args.spp_per_pass, seed=0)
        firsts[name] = first_pass(renderers[name])
        emit({"case": "first_pass", "config": name, **firsts[name]})
    times: dict[str, list[float]] = {name: [] for name in renderers}
    for _ in range(args.rounds):
        for name, renderer in renderers.items():
            start = time.perf_counter()
            renderer.render_pass()
            times[name].append(time.perf_counter() - start)
    steady = {name: statistics.median(t) for name, t in times.items()}
    full = steady["full"]
    phases = {"walk": steady["walk"], "connections (seed + one chain trace)": steady["+ connections"] - steady["walk"],
              "Newton iterations": full - steady["+ connections"]}
    emit({"case": "steady", "pass_s": steady, "phases_s": phases, "full_over_volpathmis": full / steady["volpathmis"]})

    small = (40, 30)

    def second_pass_s(symbolic: bool) -> float:
        dr.set_flag(dr.JitFlag.SymbolicLoops, symbolic)
        renderer = ProgressiveRenderer(_scene(description, *small, "volpath_mnee", {}), spp_per_pass=1, seed=0)
        renderer.render_pass()
        start = time.perf_counter()
        renderer.render_pass()
        dr.set_flag(dr.JitFlag.SymbolicLoops, True)
        return time.perf_counter() - start

    wavefront_s, megakernel_s = second_pass_s(False), second_pass_s(True)
    emit({"case": "wavefront", "size": small, "wavefront_pass_s": wavefront_s, "megakernel_pass_s": megakernel_s,
          "ratio": wavefront_s / megakernel_s})

    chains = chain_statistics(description, args.width, args.height, args.spp_per_pass)
    emit({"case": "chains", **chains})

    print(f"{args.liquid} {args.width}×{args.height}, {args.spp_per_pass} spp per pass, {variant}", file=sys.stderr)
    for name, record in firsts.items():
        print(f"  first pass {name:14} {record['wall_s']:6.2f} s: tracing {record['tracing_and_python_s']:.2f}, "
              f"codegen {record['codegen_s']:.2f}, compile {record['compile_s']:.2f} "
              f"({record['cache_hits']}/{record['kernels']} kernels cached), execution {record['execution_s']:.2f}",
              file=sys.stderr)
    for name, seconds in steady.items():
        print(f"  steady pass {name:14} {seconds:.3f} s", file=sys.stderr)
    for name, seconds in phases.items():
        print(f"  phase {name:38} {seconds:.3f} s ({100 * seconds / full:.0f} %)", file=sys.stderr)
    print(f"  full ÷ volpathmis: {full / steady['volpathmis']:.2f}×; wavefront ÷ megakernel at {small[0]}×{small[1]}: "
          f"{wavefront_s / megakernel_s:.0f}×", file=sys.stderr)
    print(f"  chain solves {chains['solves_per_pass']:.0f} a pass, {100 * chains['found_share']:.1f} % found, "
          f"{chains['traces_per_solve']:.2f} chains traced per solve ({chains['traces_per_failed_solve']:.2f} per "
          "failed one)", file=sys.stderr)


if __name__ == "__main__":
    main()
