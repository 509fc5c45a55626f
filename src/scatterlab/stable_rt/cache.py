"""The sample cache of stable ray tracing: reprojection into sub-pixel bitmasks, and analysis.

Each pixel is split into M × M sub-pixels (M = 4). Its 32-bit mask holds the occupancy
bits of the sub-pixels (bits 0 … M²−1) and their occlusion bits (bits M² … 2M²−1), as in
paper IV §4.1 and Algorithm 1. At most one cached sample lives in a sub-pixel; when
several land in one, an unoccluded sample wins over an occluded one (the paper's eviction
policy). The paper resolves ties by whichever GPU thread writes first; here the winner is
decided by a reduction on packed keys (slot, occluded, source index), so the result is
race-free and deterministic.

Analysis (§4.2) counts the unoccluded samples N in a 2 × 2-pixel window, d = N / A, and
adds or removes ΔN = sgn(d_target − d)⌈|d_target − d|⌉ unoccluded samples in the pixel when
∣d_target − d∣ ≥ d_tolerance (Eq. 1), removing from the fullest of the pixel's four strata
and adding to the emptiest (ties broken at random), new samples near the stratum's centre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scatterlab.errors import ScatterLabError

M = 4
SUBPIXELS = M * M
OCCUPANCY_BITS = (1 << SUBPIXELS) - 1


@dataclass(frozen=True)
class Reprojected:
    """Where each kept sample landed and the per-pixel bitmasks of one frame."""

    masks: np.ndarray  # (height, width) uint32
    kept: np.ndarray  # indices into the source samples that survived, in slot order
    pixel: np.ndarray  # (len(kept),) flat pixel index
    subpixel: np.ndarray  # (len(kept),) 0 … M²−1, row-major inside the pixel


def slots(screen_xy: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(inside, flat pixel index, sub-pixel index) of screen positions in pixels (x right, y down)."""
    xy = np.asarray(screen_xy, dtype=np.float64)
    inside = np.all(np.isfinite(xy), axis=1) & (xy[:, 0] >= 0) & (xy[:, 0] < width) & (xy[:, 1] >= 0) & (xy[:, 1] < height)
    safe = np.where(inside[:, None], xy, 0.0)
    px, py = np.floor(safe[:, 0]).astype(np.int64), np.floor(safe[:, 1]).astype(np.int64)
    sx = np.minimum(((safe[:, 0] - px) * M).astype(np.int64), M - 1)
    sy = np.minimum(((safe[:, 1] - py) * M).astype(np.int64), M - 1)
    return inside, py * width + px, sy * M + sx


def reproject(screen_xy: np.ndarray, occluded: np.ndarray, width: int, height: int) -> Reprojected:
    """Store reprojected samples into the sub-pixel grid, one per sub-pixel (Algorithm 1), as one
    Dr.Jit kernel: the slot of each sample, a minimum scatter of the packed key (occluded, source
    index) per sub-pixel slot picks each slot's winner, an OR scatter of the winners' bits builds
    the masks.

    ``screen_xy``: (N, 2) positions of the cached samples in the current frame, already
    transformed by their object's current transform and the current camera; off-screen
    or non-finite positions are clipped. ``occluded``: (N,) the samples' occlusion state.
    ``kept`` lists the winners in slot order (pixel by pixel, row-major; sub-pixels in order):
    a cache kept in that order is traced and reconstructed as coherently as a regular grid.
    """
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    import drjit as dr

    occluded = np.asarray(occluded, dtype=bool)
    xy = np.asarray(screen_xy, np.float32).reshape(-1, 2)
    if len(occluded) != len(xy):
        raise ScatterLabError("one occlusion flag per sample is needed")
    if len(occluded) >= 1 << 31:
        raise ScatterLabError("at most 2³¹ − 1 cached samples fit the packed keys")
    empty = np.zeros(0, np.int64)
    if not len(xy):  # (Dr.Jit has no empty kernels)
        return Reprojected(np.zeros((height, width), np.uint32), empty, empty, empty)
    x, y = mi.Float(xy[:, 0]), mi.Float(xy[:, 1])
    # the slot (pixel · M² + sub-pixel) of each sample, as slots() computes it
    active = dr.isfinite(x) & dr.isfinite(y) & (x >= 0) & (x < width) & (y >= 0) & (y < height)
    px, py = mi.UInt32(dr.select(active, x, 0)), mi.UInt32(dr.select(active, y, 0))
    sx = dr.minimum(mi.UInt32((dr.select(active, x, 0) - mi.Float(px)) * M), M - 1)
    sy = dr.minimum(mi.UInt32((dr.select(active, y, 0) - mi.Float(py)) * M), M - 1)
    slot = (py * width + px) * SUBPIXELS + sy * M + sx
    key = dr.arange(mi.UInt32, len(occluded)) | dr.select(mi.Bool(occluded), mi.UInt32(1 << 31), mi.UInt32(0))
    best = dr.full(mi.UInt32, 0xFFFFFFFF, width * height * SUBPIXELS)
    dr.scatter_reduce(dr.ReduceOp.Min, best, key, slot, active=active)
    dr.eval(best)
    kept_slot = dr.compress(best != 0xFFFFFFFF)  # the occupied slots, in slot order
    winner = dr.gather(mi.UInt32, best, kept_slot)
    sub = kept_slot % SUBPIXELS
    bits = (mi.UInt32(1) << sub) | dr.select(winner >= (1 << 31), mi.UInt32(1) << (sub + SUBPIXELS), mi.UInt32(0))
    masks = dr.zeros(mi.UInt32, width * height)
    dr.scatter_reduce(dr.ReduceOp.Or, masks, bits, kept_slot // SUBPIXELS)
    kept = winner & 0x7FFFFFFF
    dr.eval(masks, kept)
    kept_slot = np.asarray(kept_slot, np.int64)
    return Reprojected(np.asarray(masks, np.uint32).reshape(height, width), np.asarray(kept, np.int64),
                       kept_slot // SUBPIXELS, kept_slot % SUBPIXELS)


def popcount(values: np.ndarray) -> np.ndarray:
    """Number of set bits of each uint32."""
    return np.bitwise_count(np.asarray(values, dtype=np.uint32)).astype(np.int64)


def unoccluded(masks: np.ndarray) -> np.ndarray:
    """Occupancy bits of the sub-pixels that hold an unoccluded sample."""
    masks = np.asarray(masks, dtype=np.uint32)
    return (masks & np.uint32(OCCUPANCY_BITS)) & ~(masks >> np.uint32(SUBPIXELS))


def density(masks: np.ndarray) -> np.ndarray:
    """d = N / A: unoccluded samples per pixel over the 2 × 2 window from each pixel to its
    right and lower neighbours (clipped at the image border)."""
    counts = popcount(unoccluded(masks)).astype(np.float64)
    padded = np.pad(counts, ((0, 1), (0, 1)))
    area = np.pad(np.ones_like(counts), ((0, 1), (0, 1)))
    window = lambda a: a[:-1, :-1] + a[1:, :-1] + a[:-1, 1:] + a[1:, 1:]  # noqa: E731
    return window(padded) / window(area)


def delta_n(d: np.ndarray, d_target: float, d_tolerance: float) -> np.ndarray:
    """Eq. 1: ΔN = sgn(d_target − d)⌈∣d_target − d∣⌉ where ∣d_target − d∣ ≥ d_tolerance, else 0."""
    if not d_target > 0 or d_tolerance < 0:
        raise ScatterLabError("need d_target > 0 and d_tolerance ≥ 0")
    gap = d_target - np.asarray(d, dtype=np.float64)
    return np.where(np.abs(gap) >= d_tolerance, np.sign(gap) * np.ceil(np.abs(gap)), 0.0).astype(np.int64)


# the four strata of a pixel: its 2 × 2 blocks of sub-pixels
STRATA = np.array([[sy * M + sx for sy in range(b // 2 * 2, b // 2 * 2 + 2) for sx in range(b % 2 * 2, b % 2 * 2 + 2)]
                   for b in range(4)])
STRATUM_BITS = np.array([sum(1 << int(s) for s in stratum) for stratum in STRATA], dtype=np.uint32)


@dataclass(frozen=True)
class Analysis:
    masks: np.ndarray  # updated masks (removed bits cleared, added bits set)
    added: np.ndarray  # (K, 2) new sample positions in pixels
    added_pixel: np.ndarray  # (K,)
    added_subpixel: np.ndarray  # (K,)
    removed_pixel: np.ndarray  # (R,)
    removed_subpixel: np.ndarray  # (R,)
    delta: np.ndarray  # (height, width) ΔN that was asked for


def analyse(masks: np.ndarray, d_target: float, d_tolerance: float, rng: np.random.Generator,
            *, jitter: float = 0.2) -> Analysis:
    """Add or remove unoccluded samples per pixel to bring the local density within bounds.

    ΔN (Eq. 1) in numpy, then one Dr.Jit kernel, a thread per pixel that needs a change, which
    adds or removes one sample per pass (∣ΔN∣ passes): it picks the fullest stratum
    to remove from or the emptiest to add to, and a sub-pixel in it, ties broken at random by the
    thread's PCG32 stream (seeded from ``rng``). The bits that changed are the removals and
    additions. ``jitter`` (< 0.5, in sub-pixels) is the random offset of a new sample from the
    centre of its sub-pixel, so the position always falls in the sub-pixel whose bit is set.
    """
    initial = np.asarray(masks, dtype=np.uint32).reshape(-1)
    height, width = np.shape(masks)
    delta = delta_n(density(masks), d_target, d_tolerance)
    flat_masks = initial.copy()
    pending = np.nonzero(delta.reshape(-1))[0]
    if len(pending):
        flat_masks[pending] = _change_samples(initial[pending], delta.reshape(-1)[pending], rng)
    occupancy = np.uint32(OCCUPANCY_BITS)
    added_pixel, added_sub = _set_bits(flat_masks & ~initial & occupancy)
    removed_pixel, removed_sub = _set_bits(initial & ~flat_masks & occupancy)
    sy, sx = np.divmod(added_sub, M)
    py, px = np.divmod(added_pixel, width)
    offset = rng.uniform(-jitter, jitter, size=(len(added_pixel), 2))
    added = np.stack([px + (sx + 0.5 + offset[:, 0]) / M, py + (sy + 0.5 + offset[:, 1]) / M], axis=1)
    return Analysis(flat_masks.reshape(height, width), added.reshape(-1, 2), added_pixel, added_sub, removed_pixel,
                    removed_sub, delta)


def _set_bits(bits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pixel, sub-pixel) of every set occupancy bit of per-pixel masks."""
    pixels = np.nonzero(bits)[0]
    row, sub = np.nonzero((bits[pixels, None] >> np.arange(SUBPIXELS, dtype=np.uint32)[None, :]) & np.uint32(1))
    return pixels[row].astype(np.int64), sub.astype(np.int64)


def _change_samples(masks: np.ndarray, delta: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The kernel of :func:`analyse`: each pixel's mask after |ΔN| additions (ΔN > 0) or removals.
    A symbolic loop, so the kernel is traced and compiled once whatever the largest ∣ΔN∣."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    import drjit as dr

    count = len(masks)
    steps, remove = mi.Int32(np.abs(delta).astype(np.int32)), mi.Bool(delta < 0)
    random = mi.PCG32(size=count, initstate=mi.UInt64(rng.integers(0, 2**63, count, dtype=np.uint64)),
                      initseq=mi.UInt64(np.arange(count, dtype=np.uint64)))

    def one_change(step, m, random):
        unoccluded_bits = m & OCCUPANCY_BITS & ~(m >> SUBPIXELS)
        available = dr.select(remove, unoccluded_bits, ~m & OCCUPANCY_BITS)
        # fullest stratum to remove from, emptiest to add to; random tie-breaks
        best_score, candidates = mi.Float(-1e9), mi.UInt32(0)
        for stratum in STRATUM_BITS.tolist():
            filled = mi.Float(dr.popcnt(unoccluded_bits & stratum))
            score = dr.select(remove, filled, -filled) + 0.5 * random.next_float32()
            better = ((available & stratum) != 0) & (score > best_score)
            best_score, candidates = dr.select(better, score, best_score), dr.select(better, available & stratum, candidates)
        # a uniformly chosen one of the stratum's candidate sub-pixels: clear the lowest set bit k times
        k = mi.UInt32(dr.minimum(random.next_float32() * mi.Float(dr.popcnt(candidates)), 3.0))
        for i in range(3):
            candidates = dr.select(k > i, candidates & (candidates - 1), candidates)
        bit = candidates & (~candidates + 1)  # its lowest set bit; 0 when nothing is left to remove or free
        m = dr.select(remove, m & ~bit, m | bit)
        return step + 1, m, random

    _, m, _ = dr.while_loop(state=(mi.Int32(0), mi.UInt32(masks.astype(np.uint32)), random),
                            cond=lambda step, m, random: step < steps, body=one_change)
    dr.eval(m)
    return np.asarray(m, np.uint32)
