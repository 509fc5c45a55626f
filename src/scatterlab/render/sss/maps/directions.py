"""Fixed direction sets on the unit sphere: the maps' viewing directions and the VPLs' (paper III, §3.2, §3.4)."""

from __future__ import annotations

import numpy as np
from scipy.stats import qmc


def halton_directions(count: int, *, seed: int | None = None) -> np.ndarray:
    """(count, 3) unit vectors from the 2-D Halton sequence mapped to the sphere by area.

    Archimedes' equal-area map (:func:`square_to_sphere`) makes a low-discrepancy set in the
    square one on the sphere. ``seed`` scrambles the sequence (None: the plain sequence, as the paper's
    map cameras); a fixed seed gives the same set every frame, which keeps VPLs stable.
    """
    sampler = qmc.Halton(d=2, scramble=seed is not None, seed=seed)
    if seed is None:
        sampler.fast_forward(1)  # the point (0, 0) would put the first direction exactly at the pole
    return square_to_sphere(sampler.random(count))


def square_to_sphere(points: np.ndarray) -> np.ndarray:
    """Points (n, 2) of the unit square to unit vectors, uniform by area: z = 1 − 2u, φ = 2πv."""
    u, v = np.asarray(points, dtype=float).T
    z = 1.0 - 2.0 * u
    s = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    return np.stack([s * np.cos(2 * np.pi * v), s * np.sin(2 * np.pi * v), z], axis=1)


def stratified_square(count: int, seed: int) -> np.ndarray:
    """(count, 2) points: u jittered in ``count`` strata, v a randomly shifted golden-ratio sequence.

    A fresh ``seed`` per frame gives a fresh, well-spread set (light directions resampled per frame).
    """
    rng = np.random.default_rng(seed)
    u = (np.arange(count) + rng.random(count)) / count
    v = (rng.random() + np.arange(count) * 0.618033988749895) % 1.0
    return np.stack([u, v], axis=1)


def tangent_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``direction`` to a right-handed orthonormal frame (Duff et al. 2017)."""
    x, y, z = (float(c) for c in direction)
    sign = 1.0 if z >= 0 else -1.0
    a = -1.0 / (sign + z)
    b = x * y * a
    return np.array([1.0 + sign * x * x * a, sign * b, -sign * x]), np.array([b, sign + y * y * a, -y])
