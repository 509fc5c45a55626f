"""Triangle meshes as plain arrays, and surfaces of revolution built from profiles."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from scatterlab.errors import ScatterLabError


@dataclass(frozen=True)
class TriangleMesh:
    """Vertices (V, 3) in metres, faces (F, 3) counter-clockwise seen from outside, unit normals (V, 3), and
    optionally texture coordinates (V, 2)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uv: np.ndarray | None = None

    def flipped(self) -> TriangleMesh:
        """The same surface facing the other way."""
        return TriangleMesh(self.vertices, self.faces[:, ::-1].copy(), -self.normals, self.uv)

    def __add__(self, other: TriangleMesh) -> TriangleMesh:
        offset = len(self.vertices)
        both_uv = self.uv is not None and other.uv is not None  # a part without them leaves the sum without
        return TriangleMesh(
            np.concatenate([self.vertices, other.vertices]),
            np.concatenate([self.faces, other.faces + offset]),
            np.concatenate([self.normals, other.normals]),
            np.concatenate([self.uv, other.uv]) if both_uv else None,
        )

    def face_normals(self) -> np.ndarray:
        """Unit geometric normals of the faces (from the winding)."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.linalg.norm(n, axis=1, keepdims=True)


def _profile_normals(profile: np.ndarray) -> np.ndarray:
    """2-D (r, z) normals to the right of the direction of travel, averaged at interior points."""
    d = np.diff(profile, axis=0)
    seg = np.stack([d[:, 1], -d[:, 0]], axis=1)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    n = np.empty_like(profile)
    n[0], n[-1] = seg[0], seg[-1]
    n[1:-1] = seg[:-1] + seg[1:]
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _revolve_smooth(profile: np.ndarray, segments: int) -> TriangleMesh:
    """Revolve one smooth (r, z) polyline about the z axis; normals to its right face outwards."""
    radial, height = profile[:, 0], profile[:, 1]
    normals_2d = _profile_normals(profile)
    phi = 2 * np.pi * np.arange(segments) / segments
    cos, sin = np.cos(phi), np.sin(phi)
    on_axis = radial <= 0.0
    vertices, normals, index = [], [], []
    for r, z, (nr, nz), axis in zip(radial, height, normals_2d, on_axis):
        first = sum(len(v) for v in vertices)
        count = 1 if axis else segments
        vertices.append(np.stack([r * cos[:count], r * sin[:count], np.full(count, z)], axis=1))
        normals.append(np.stack([nr * cos[:count], nr * sin[:count], np.full(count, nz)], axis=1))
        index.append(first + (np.zeros(segments, int) if axis else np.arange(segments)))
    faces = []
    j, k = np.arange(segments), (np.arange(segments) + 1) % segments
    for i in range(len(profile) - 1):
        a, b = index[i], index[i + 1]
        if not on_axis[i]:  # (i, j), (i, j+1), (i+1, j): its normal is the profile's right normal
            faces.append(np.stack([a[j], a[k], b[j]], axis=1))
        if not on_axis[i + 1]:
            faces.append(np.stack([b[j], a[k], b[k]], axis=1))
    n = np.concatenate(normals)
    return TriangleMesh(np.concatenate(vertices), np.concatenate(faces).astype(np.int64), n / np.linalg.norm(n, axis=1, keepdims=True))


def revolve(parts: Sequence[np.ndarray], segments: int = 128) -> TriangleMesh:
    """Surface of revolution of a profile given as smooth parts of (r, z) points.

    Each part is a polyline; consecutive parts meet at a crease (shared position,
    separate normals). The surface faces to the right of the direction of travel in
    the (r, z) half-plane, so a profile that runs anticlockwise around a solid's
    cross-section gives outward normals. Points with r = 0 lie on the axis.

    Parameters
    ----------
    parts : sequence of array_like
        Polylines of (r, z) points, (n, 2) each, r ≥ 0.
    segments : int
        Segments around the axis.

    Returns
    -------
    TriangleMesh
        The closed (where the profile is) surface with its normals.
    """
    if segments < 3:
        raise ScatterLabError(f"a surface of revolution needs at least 3 segments, got {segments}")
    meshes = []
    for part in parts:
        profile = np.asarray(part, dtype=float)
        if profile.ndim != 2 or profile.shape[1] != 2 or len(profile) < 2 or np.any(profile[:, 0] < 0):
            raise ScatterLabError("each profile part needs at least two (r, z) points with r ≥ 0")
        meshes.append(_revolve_smooth(profile, segments))
    mesh = meshes[0]
    for other in meshes[1:]:
        mesh = mesh + other
    return mesh
