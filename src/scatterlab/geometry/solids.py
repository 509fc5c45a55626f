"""Closed triangle meshes of unit size for translucent objects: sphere, torus, candle holder, bunny-like blob.

Every solid is centred on the z axis, rests on z = 0 and has its largest bounding-box side
equal to 1, so a scene scales it to the object size it wants (thesis Fig. 9: one material at
0.01, 0.1 and 1 m). Normals face outwards and faces wind counter-clockwise seen from outside.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.meshes import TriangleMesh, revolve


def normalised(mesh: TriangleMesh) -> TriangleMesh:
    """The mesh translated and scaled so its largest side is 1, centred in x, y, resting on z = 0."""
    low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    size = float(np.max(high - low))
    if not size > 0:
        raise ScatterLabError("the mesh has no extent")
    centre = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    return TriangleMesh((mesh.vertices - centre) / size, mesh.faces, mesh.normals, mesh.uv)


def sphere(segments: int = 96) -> TriangleMesh:
    """A UV sphere of diameter 1."""
    theta = np.linspace(0.0, np.pi, segments // 2 + 1)
    profile = np.stack([np.sin(theta), -np.cos(theta)], axis=1) * 0.5
    profile[[0, -1], 0] = 0.0
    return normalised(revolve([profile], segments))


def globe(segments: int = 96) -> TriangleMesh:
    """A sphere of diameter 1 with latitude–longitude texture coordinates: u = φ/2π east from +x, v = θ/π
    from the north pole; the seam's and the poles' vertices are repeated, one per u."""
    rows, columns = max(segments // 2, 2), max(segments, 3)
    theta, phi = np.meshgrid(np.linspace(0, np.pi, rows + 1), np.linspace(0, 2 * np.pi, columns + 1), indexing="ij")
    points = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1).reshape(-1, 3)
    uv = np.stack([phi / (2 * np.pi), theta / np.pi], axis=-1).reshape(-1, 2)
    index = np.arange(points.shape[0]).reshape(rows + 1, columns + 1)
    a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]
    upper = np.stack([a, c, b], axis=-1)[1:]  # (θ, φ) winds outwards; the pole rows' other half has no area
    lower = np.stack([b, c, d], axis=-1)[:-1]
    faces = np.concatenate([upper.reshape(-1, 3), lower.reshape(-1, 3)])
    used, faces = np.unique(faces, return_inverse=True)  # one pole vertex per pole row is in no triangle
    points = points[used]
    points[np.abs(points) < 1e-15] = 0.0
    return normalised(TriangleMesh(points * 0.5, faces.reshape(-1, 3), points.copy(), uv[used]))


def torus(tube_ratio: float = 0.4, segments: int = 96) -> TriangleMesh:
    """A torus lying on the floor; ``tube_ratio`` = tube radius / ring radius."""
    if not 0.05 <= tube_ratio < 1.0:
        raise ScatterLabError(f"tube ratio must be in [0.05, 1), got {tube_ratio}")
    t = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    profile = np.stack([1.0 + tube_ratio * np.cos(t), tube_ratio * np.sin(t)], axis=1)
    return normalised(revolve([profile], segments))


#: Candle holder: outer radius 0.5, height 1 (before normalising), wall and base thickness.
CANDLE_WALL = 0.08
CANDLE_BASE = 0.12
CANDLE_HEIGHT = 1.0


def candle_holder(segments: int = 96) -> TriangleMesh:
    """A thick-walled open cup (a candle holder): the point light goes into its cavity."""
    r_out, r_in = 0.5, 0.5 - CANDLE_WALL
    parts = [
        np.array([[0.0, 0.0], [r_out, 0.0]]),  # underside, outwards
        np.array([[r_out, 0.0], [r_out, CANDLE_HEIGHT]]),  # outer wall, up
        np.array([[r_out, CANDLE_HEIGHT], [r_in, CANDLE_HEIGHT]]),  # rim, inwards
        np.array([[r_in, CANDLE_HEIGHT], [r_in, CANDLE_BASE]]),  # inner wall, down
        np.array([[r_in, CANDLE_BASE], [0.0, CANDLE_BASE]]),  # cavity floor, to the axis
    ]
    parts = [np.stack([np.interp(np.linspace(0, 1, 12), [0, 1], p[:, 0]),
                       np.interp(np.linspace(0, 1, 12), [0, 1], p[:, 1])], axis=1) for p in parts]
    return normalised(revolve(parts, segments))


def candle_light_position() -> np.ndarray:
    """Where the candle's flame sits in the normalised holder: on the axis, in the cavity."""
    return np.array([0.0, 0.0, CANDLE_BASE + 0.35 * (CANDLE_HEIGHT - CANDLE_BASE)])


#: The bunny-like blob: (centre x, y, z, radii x, y, z) of its Gaussian lobes.
_BUNNY_LOBES = np.array([
    [0.00, 0.00, 0.32, 0.36, 0.28, 0.26],  # body
    [0.30, 0.00, 0.56, 0.17, 0.15, 0.15],  # head
    [0.28, -0.07, 0.82, 0.05, 0.035, 0.17],  # ear
    [0.24, 0.07, 0.80, 0.05, 0.035, 0.16],  # ear
    [-0.36, 0.00, 0.36, 0.09, 0.09, 0.09],  # tail
    [0.18, -0.14, 0.10, 0.12, 0.07, 0.08],  # front paw
    [0.18, 0.14, 0.10, 0.12, 0.07, 0.08],  # front paw
])


def gaussian_blob(lobes: np.ndarray, *, resolution: int = 64, level: float = 0.5) -> TriangleMesh:
    """Iso-surface f = level of f(x) = Σ exp(−|(x − c)/r|²), by marching cubes (scikit-image)."""
    from skimage.measure import marching_cubes

    lobes = np.asarray(lobes, dtype=float)
    low = (lobes[:, :3] - 2.5 * lobes[:, 3:]).min(axis=0)
    high = (lobes[:, :3] + 2.5 * lobes[:, 3:]).max(axis=0)
    axes = [np.linspace(a, b, resolution) for a, b in zip(low, high)]
    x, y, z = np.meshgrid(*axes, indexing="ij")

    def field(px: np.ndarray, py: np.ndarray, pz: np.ndarray) -> np.ndarray:
        total = np.zeros_like(px)
        for cx, cy, cz, rx, ry, rz in lobes:
            total += np.exp(-(((px - cx) / rx) ** 2 + ((py - cy) / ry) ** 2 + ((pz - cz) / rz) ** 2))
        return total

    values = field(x, y, z)
    if not values.max() > level:
        raise ScatterLabError("the blob's field never reaches its iso-level: no surface")
    spacing = tuple(float(a[1] - a[0]) for a in axes)
    vertices, faces, _, _ = marching_cubes(values, level, spacing=spacing)
    vertices += low
    normals = _gradient_normals(field, vertices, min(spacing) * 0.5)
    mesh = TriangleMesh(vertices, faces.astype(np.int64), normals)
    face_n = mesh.face_normals()
    if np.mean(np.sum(face_n * normals[faces].mean(axis=1), axis=1)) < 0:  # wind faces to match the normals
        mesh = TriangleMesh(vertices, faces[:, ::-1].copy(), normals)
    return mesh


def _gradient_normals(field: Callable, points: np.ndarray, step: float) -> np.ndarray:
    """Outward normals −∇f/|∇f| by central differences (f is larger inside)."""
    gradient = np.empty_like(points)
    for axis in range(3):
        offset = np.zeros(3)
        offset[axis] = step
        plus, minus = points + offset, points - offset
        gradient[:, axis] = field(*plus.T) - field(*minus.T)
    normals = -gradient
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)


def bunny(resolution: int = 64) -> TriangleMesh:
    """A procedural bunny-like shape: body, head, ears, tail and paws as Gaussian lobes."""
    return normalised(gaussian_blob(_BUNNY_LOBES, resolution=resolution))


def slab(thickness: float = 0.25) -> TriangleMesh:
    """A square slab (a material sample, nearly semi-infinite when large): flat faces, sharp edges."""
    if not 0.01 <= thickness <= 1.0:
        raise ScatterLabError(f"slab thickness must be in [0.01, 1] of its width, got {thickness}")
    vertices, normals, faces = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            u, v = np.roll(np.eye(3), 1, axis=0)[axis], np.roll(np.eye(3), 2, axis=0)[axis]
            corners = [normal * 0.5 + (a * u + b * v) * 0.5 for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            first = len(vertices)
            vertices += corners
            normals += [normal] * 4
            quad = [[first, first + 1, first + 2], [first, first + 2, first + 3]]
            faces += [face[::-1] for face in quad] if sign > 0 else quad  # u × v = −normal
    box = np.array(vertices) * np.array([1.0, 1.0, thickness])
    return normalised(TriangleMesh(box, np.array(faces, dtype=np.int64), np.array(normals)))


#: The animated blob (paper III, Fig. 10): per lobe (centre x, y, z, amplitude x, y, z, period s,
#: phase); centre(t) = centre + amplitude · sin(2π t / period + phase). Unequal periods make the
#: shape's own period long, so nothing about it can be precomputed.
BLOB_LOBES = np.array([
    [-0.20, 0.00, 0.42, 0.10, 0.08, 0.08, 2.3, 0.0],
    [0.20, 0.05, 0.50, 0.08, 0.12, 0.07, 3.1, 1.3],
    [0.00, -0.20, 0.38, 0.12, 0.08, 0.10, 3.7, 2.1],
    [0.02, 0.18, 0.58, 0.10, 0.08, 0.09, 4.3, 4.0],
])
BLOB_LOBE_RADIUS = 0.17


def animated_blob(time_s: float = 0.0, *, resolution: int = 48) -> TriangleMesh:
    """The iso-surface of a sum of four moving Gaussians at time ``time_s`` (paper III, §4, Fig. 10).

    φᵢ,ₜ(p) = exp(−|p − pᵢ(t)|²/r²) with periodic centres pᵢ(t). Unlike the other solids it is
    not renormalised: it keeps one frame for all t (under 0.9 units wide, between z = 0.1 and 0.85),
    so its motion is the lobes' and not a rescaling (hence not in :data:`SOLIDS`).
    """
    phase = 2.0 * np.pi * float(time_s) / BLOB_LOBES[:, 6] + BLOB_LOBES[:, 7]
    centres = BLOB_LOBES[:, :3] + BLOB_LOBES[:, 3:6] * np.sin(phase)[:, None]
    radii = np.full((len(centres), 3), BLOB_LOBE_RADIUS)
    return gaussian_blob(np.hstack([centres, radii]), resolution=resolution)


SOLIDS: dict[str, Callable[[], TriangleMesh]] = {"sphere": sphere, "torus": torus, "bunny": bunny,
                                                  "candle": candle_holder, "slab": slab}
