"""How precisely could a juice fit know the concentration? The Cramér–Rao bound against the fit's spread.

For the fit's comparison — 4×4-pixel block means over a region, the rendering's exposure matched to
the photograph's over the whole image (``scatterlab.fit.cost``) — the Fisher information about log c
is Σ J² / v over blocks and channels, with J the block means' derivative and v their noise. J is a
central difference over ±``--step`` in log c from ``--renders`` renders on each side (its own noise,
v·2/(renders·(2·step)²), is subtracted from J², so the bound is not inflated by it); v is one render's
block variance, pooled over both sides. A replicate of the fit compares the mean of a render pair
with a photograph of 4× the samples, so its noise is ¾ v; two replicates share the photograph:
σ² = (¼ + ¼) v / info. That bound treats the blocks' noise as independent; the exposure ratio
(a sum over the whole image) ties them together, so the script also measures what an estimator with
this exact Jacobian achieves: ``--renders`` renders at c, in pairs, each pair's one Gauss–Newton step
against the mean of the others as the photograph — the spread of those steps is the floor a
refinement with a noise-free Jacobian would reach for one render pair (photograph noise aside). Last,
the same steps with each pair's own Jacobian, as the refinement takes it: central differences at
±``--fit-step`` under common random numbers, each render's Jacobian weighting the other's residual.
Set them beside the fit's measured spread (``docs/notes/analysis-by-synthesis.md``, "The 2-D juice test's
power").

    python benchmarks/fit_information.py                          # the 2-D fit test's truth, 24 renders a side
    python benchmarks/fit_information.py --concentration 1.2 --renders 12
"""

from __future__ import annotations

import argparse
import math

import numpy as np

WIDTH, HEIGHT = 64, 48
#: The glass and its shadow on the table, in the 64×48 framing (x, y, width, height): the fit tests' region.
PATCH = (18, 8, 36, 36)


def main() -> None:
    from scatterlab.compare import Region
    from scatterlab.fit.cost import DEFAULT_BLOCK, block_means
    from scatterlab.fit.liquid_glass import LiquidRenderer
    from scatterlab.render.scenes.liquid_glass import LiquidGlassScene

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--concentration", type=float, default=0.6407660550793848, help="g/l (the fit test's truth)")
    parser.add_argument("--storage-days", type=float, default=4.0)
    parser.add_argument("--spp", type=int, default=128, help="the fit's samples per pixel")
    parser.add_argument("--renders", type=int, default=24, help="renders on each side of the difference")
    parser.add_argument("--step", type=float, default=math.log(1.5), help="half the difference, in log c")
    parser.add_argument("--fit-step", type=float, default=0.2798,
                        help="the refinement's half difference in log c (the juice grid's: 0.28)")
    args = parser.parse_args()
    if args.renders < 4 or args.spp < 1 or not args.step > 0 or not args.fit_step > 0 or not args.concentration > 0:
        parser.error("need --renders ≥ 4, --spp ≥ 1, --step and --fit-step > 0 and --concentration > 0")

    mask = Region(patch=PATCH).select((HEIGHT, WIDTH, 3))

    def blocks(concentration: float, first_seed: int) -> np.ndarray:
        scene = LiquidGlassScene().with_liquid(concentration_g_per_l=concentration, storage_days=args.storage_days)
        render = LiquidRenderer(scene, width=WIDTH, height=HEIGHT, spp=args.spp)
        images = (render({}, first_seed + k) for k in range(args.renders))
        return np.array([block_means(image / image.sum(), mask, DEFAULT_BLOCK) for image in images])

    low, high = (blocks(args.concentration * math.exp(s * args.step), 700) for s in (-1, 1))
    jacobian = (high.mean(0) - low.mean(0)) / (2 * args.step)
    variance = 0.5 * (low.var(0, ddof=1) + high.var(0, ddof=1))
    jacobian_noise = variance * 2 / args.renders / (2 * args.step) ** 2
    information = float(np.sum((jacobian ** 2 - jacobian_noise) / variance))
    print(f"concentration {args.concentration:.4g} g/l, {args.storage_days:g} days, {args.spp} spp, "
          f"{args.renders} renders at each of ×{math.exp(-args.step):.3g} and ×{math.exp(args.step):.3g}")
    print(f"information about log c per render-variance: {information:.1f} "
          f"(the Jacobian's noise took {np.sum(jacobian_noise / variance):.1f} off)")
    if information <= 0:
        print("the difference is below its noise: render more (--renders) or widen --step")
        return
    print(f"σ(log c) bound for independent blocks: one replicate {math.sqrt(0.75 / information):.4f}, "
          f"two replicates pooled (or one render pair against a noise-free photograph) "
          f"{math.sqrt(0.5 / information):.4f}")
    centre = blocks(args.concentration, 900)
    up, down = (blocks(args.concentration * math.exp(s * args.fit_step), 900) for s in (1, -1))
    weights = 1.0 / variance
    exact, own = [], []
    for a in range(0, args.renders - 1, 2):
        b = a + 1
        photograph = np.delete(centre, [a, b], axis=0).mean(axis=0)
        r_a, r_b = centre[a] - photograph, centre[b] - photograph
        j_a, j_b = ((up[k] - down[k]) / (2 * args.fit_step) for k in (a, b))
        exact.append(-float(np.sum(weights * jacobian * (r_a + r_b) / 2) / np.sum(weights * jacobian ** 2)))
        own.append(-float(np.sum(weights * (j_a * r_b + j_b * r_a)) / np.sum(weights * (j_a * j_b + j_b * j_a))))
    print(f"measured over {len(exact)} render pairs, one Gauss–Newton step each against the mean of the other "
          f"renders: σ(log c) {np.std(exact, ddof=1):.4f} with the exact Jacobian, {np.std(own, ddof=1):.4f} "
          f"with the pair's own")


if __name__ == "__main__":
    main()
