"""The label texture's secondary map: each texel's point on the model (paper V §3: "if a UV map is present,
we first generate a secondary texture that maps vertex coordinates to UVs and then write the labels into
a texture using the generated mapping").

The brush sphere then tests texels as it tests vertices, so paint follows the texture's resolution, not
the mesh's. Texel (i, j) — column i, row j — covers u ∈ [i/R, (i+1)/R), v ∈ [j/R, (j+1)/R): the page's
``texelFetch(floor(uv · R))`` and Mitsuba's nearest-filtered ``bitmap`` (row 0 at v = 0) agree on it.

A texel gets a point when its square may touch a triangle in UV space (conservative rasterisation: its
centre at most √2/2 texel beyond each edge's line), so every texel a fragment can fetch has one: the
centre's own point inside the triangle, or a triangle point near it, from the triangle the centre lies
least outside. Others are NaN and never painted.
"""

from __future__ import annotations

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.meshes import TriangleMesh

MIN_SIZE, MAX_SIZE = 8, 4096
_REACH = np.sqrt(0.5)  # a texel's half diagonal: its square touches what lies this close to its centre
_CANDIDATES_PER_CHUNK = 2_000_000


def check_uv(mesh: TriangleMesh) -> np.ndarray:
    """The mesh's texture coordinates, which must exist and lie in [0, 1]² (a label texture is not tiled)."""
    if mesh.uv is None:
        raise ScatterLabError("the mesh has no texture coordinates: paint its vertices instead")
    uv = np.asarray(mesh.uv, np.float64)
    if uv.shape != (len(mesh.vertices), 2) or not np.all(np.isfinite(uv)):
        raise ScatterLabError(f"texture coordinates must be (vertices, 2) finite numbers, got shape {uv.shape}")
    if uv.min() < 0 or uv.max() > 1:
        raise ScatterLabError(f"texture coordinates span [{uv.min():.3g}, {uv.max():.3g}]; a label texture "
                              "needs them in [0, 1] (tiled UVs would paint several places at once)")
    return uv


def texel_points(mesh: TriangleMesh, size: int) -> np.ndarray:
    """(size², 3) float32: the object-space point of each texel, row-major (row j = v), NaN where no
    triangle touches it."""
    if not MIN_SIZE <= size <= MAX_SIZE:
        raise ScatterLabError(f"a label texture is {MIN_SIZE} to {MAX_SIZE} texels a side, got {size!r}")
    uv = check_uv(mesh) * size
    faces = np.asarray(mesh.faces, np.int64)
    corners = uv[faces]  # (F, 3, 2) in texel units
    edges, scale = _edge_lines(corners)
    keep = np.isfinite(scale[:, 0])  # triangles of no area in UV space: their neighbours hold their texels
    faces, corners, edges, scale = faces[keep], corners[keep], edges[keep], scale[keep]
    lo = np.clip(np.ceil(corners.min(axis=1) - 0.5 - _REACH), 0, size - 1).astype(np.int64)
    hi = np.clip(np.floor(corners.max(axis=1) - 0.5 + _REACH), 0, size - 1).astype(np.int64)
    counts = np.prod(np.maximum(hi - lo + 1, 0), axis=1)
    best = np.full(size * size, np.inf)
    points = np.full((size * size, 3), np.nan, np.float32)
    corner_points = np.asarray(mesh.vertices, np.float64)[faces]  # (F, 3, 3)
    bounds = np.searchsorted(np.cumsum(counts), np.arange(1, counts.sum() // _CANDIDATES_PER_CHUNK + 1)
                             * _CANDIDATES_PER_CHUNK)
    for part in np.split(np.arange(len(faces)), np.unique(bounds)):  # chunks with a bounded number of candidates
        _claim(part, lo, hi, counts, edges, scale, corner_points, size, best, points)
    return points


def _edge_lines(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle (F, 3, 2), its three edge lines as (a, b, c) rows: a·x + b·y + c is the signed distance
    inside edge k (the one facing corner k); and each barycentric weight's scale, w_k = distance_k ·
    scale_k (inf for a triangle of no area)."""
    p0, p1, p2 = corners[:, 0], corners[:, 1], corners[:, 2]
    area = (p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (p2[:, 0] - p0[:, 0])
    starts, ends = np.stack([p1, p2, p0], axis=1), np.stack([p2, p0, p1], axis=1)  # edge k runs opposite corner k
    direction = ends - starts
    length = np.linalg.norm(direction, axis=2)
    sign = np.sign(area)[:, None]
    normal = np.stack([-direction[..., 1], direction[..., 0]], axis=2) * (sign / np.maximum(length, 1e-300))[..., None]
    offset = -np.einsum("fkd,fkd->fk", normal, starts)
    flat = np.abs(area) <= 1e-12
    scale = np.where(flat[:, None], np.inf, length / np.where(flat, 1.0, np.abs(area))[:, None])
    return np.concatenate([normal, offset[..., None]], axis=2), scale


def _claim(part, lo, hi, counts, edges, scale, corner_points, size, best, points) -> None:
    """Give each candidate texel of these triangles a point of the triangle its centre lies least outside —
    the centre's own point inside it, else the barycentric weights clipped to ≥ 0 — where no triangle
    before lay less outside."""
    counts = counts[part]
    triangle = np.repeat(part, counts)
    if not len(triangle):
        return
    offset = np.arange(len(triangle)) - np.repeat(np.cumsum(counts) - counts, counts)
    width = np.repeat(hi[part, 0] - lo[part, 0] + 1, counts)
    column = np.repeat(lo[part, 0], counts) + offset % width
    row = np.repeat(lo[part, 1], counts) + offset // width
    line = edges[triangle]  # (N, 3, 3)
    inside = line[..., 0] * (column + 0.5)[:, None] + line[..., 1] * (row + 0.5)[:, None] + line[..., 2]
    outside = np.maximum(-inside.min(axis=1), 0.0)  # past the farthest edge line: a lower bound of the distance
    near = outside <= _REACH
    texel, outside, triangle, inside = (row * size + column)[near], outside[near], triangle[near], inside[near]
    order = np.lexsort((outside, texel))  # per texel, the triangle it lies least outside first
    texel = texel[order]
    first = np.flatnonzero(np.diff(texel, prepend=-1))
    chosen, texel = order[first], texel[first]
    better = outside[chosen] < best[texel]
    texel, chosen = texel[better], chosen[better]
    best[texel] = outside[chosen]
    weights = np.maximum(inside[chosen], 0.0) * scale[triangle[chosen]]
    weights /= np.maximum(weights.sum(axis=1, keepdims=True), 1e-300)
    points[texel] = np.einsum("nk,nkd->nd", weights, corner_points[triangle[chosen]])
