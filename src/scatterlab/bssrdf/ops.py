"""A tiny array namespace so each BSSRDF formula has one implementation for numpy and Dr.Jit.

This module holds the numpy namespace; its Dr.Jit twin lives on the render side
(:mod:`scatterlab.render.sss.model`), so the physics layer never imports Dr.Jit.

Formulas are written against :class:`Ops`: per-point quantities (distances, dot products)
are "point scalars"; medium parameters may carry colour channels. ``channel`` lifts a
point scalar so it broadcasts against channel values — numpy appends an axis, Dr.Jit
broadcasts ``Float`` against ``Color3f`` by itself.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np


def _np_dot(a, b):
    return np.sum(np.asarray(a) * np.asarray(b), axis=-1)


def _np_stack_channels(values, channels):
    return np.stack(values, axis=-1) if channels else values[0]


def _np_tangents(n):
    """Two unit tangents completing ``n`` to an orthonormal frame (Duff et al. 2017, branchless)."""
    n = np.asarray(n, dtype=float)
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    sign = np.copysign(1.0, z)
    a = -1.0 / (sign + z)
    b = x * y * a
    return (np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=-1),
            np.stack([b, sign + y * y * a, -y], axis=-1))


def _np_fold(count, body, total):
    """``total = body(k, total)`` for k = 0 … count − 1 (Dr.Jit's twin is one symbolic loop)."""
    for k in range(count):
        total = body(k, total)
    return total


NUMPY = SimpleNamespace(
    name="numpy",
    exp=np.exp,
    log=np.log,
    acos=np.arccos,
    floor=np.floor,
    minimum=np.minimum,
    gather=lambda table, index: np.asarray(table)[np.asarray(index).astype(np.int64)],
    stack_channels=_np_stack_channels,
    sqrt=lambda x: np.sqrt(np.maximum(x, 0.0)),
    select=np.where,
    maximum=np.maximum,
    dot=_np_dot,
    cross=lambda a, b: np.cross(a, b),
    scale=lambda v, s: np.asarray(v) * np.asarray(s)[..., None],
    channel=lambda x, channels: np.asarray(x)[..., None] if channels else np.asarray(x),
    tangents=_np_tangents,
    fold=_np_fold,
)
