"""Ray-cast views of a scene: orthographic grids and cube maps, with their texel look-ups.

They replace the paper's rasterised G-buffers (paper III, §3.2): a view casts one ray per texel
centre, keeps the first hit when it is the translucent object, and maps points or directions
back to texels, so the light G-buffers, the radiosity maps and the VPL placement share them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss.maps.directions import tangent_basis


def opaque(cls: Any, values: Any) -> Any:
    """A width-1 Dr.Jit value of type ``cls`` whose contents are kernel inputs, not constants.

    Values that change between frames (light directions, a deforming object's bounds) would
    otherwise be baked into the kernels and recompile them every frame.
    """
    return cls(*(dr.opaque(mi.Float, float(x)) for x in np.atleast_1d(values)))


def rays_from(origins: np.ndarray, directions: np.ndarray) -> Any:
    """A ``mi.Ray3f`` batch from (n, 3) numpy origins and directions."""
    return mi.Ray3f(mi.Point3f(*np.asarray(origins).T.astype(np.float32)),
                    mi.Vector3f(*np.asarray(directions).T.astype(np.float32)))


@dataclass
class Capture:
    """What a view saw per texel: the object's position, shading normal and depth along the ray (−∞ where invalid)."""

    positions: Any
    normals: Any
    depth: Any
    valid: Any

    @property
    def count(self) -> int:
        return int(dr.count(self.valid)[0])


def capture(scene: Any, rays: Any, shape: Any) -> Capture:
    """Cast ``rays`` into ``scene``; a texel is valid where the first hit is ``shape``, from outside."""
    hit = scene.ray_intersect(rays)
    valid = hit.is_valid() & (hit.shape == mi.ShapePtr(shape)) & (dr.dot(hit.sh_frame.n, rays.d) < 0)
    result = Capture(hit.p, hit.sh_frame.n, dr.select(valid, hit.t, -dr.inf), valid)
    dr.eval(result.positions, result.normals, result.depth, result.valid)
    return result


class OrthographicView:
    """Parallel rays along −``towards`` through a square of side 2R around a bounding sphere (centre, R).

    Plane coordinates (a, b) = ((x − c)·e₁, (x − c)·e₂); texel (i, j) covers a, b of
    −R + [i, i+1) h with h = 2R/resolution; depth is measured from the plane c + 2R·towards.
    """

    def __init__(self, towards: np.ndarray, centre: np.ndarray, radius: float, resolution: int) -> None:
        self.towards = np.asarray(towards, dtype=float) / np.linalg.norm(towards)
        self.e1, self.e2 = tangent_basis(self.towards)
        self.centre = np.asarray(centre, dtype=float)
        self.radius = float(radius)
        self.resolution = int(resolution)
        self.texel = 2.0 * self.radius / self.resolution
        self._kernel_values = (opaque(mi.Point3f, self.centre), opaque(mi.Vector3f, self.e1),
                               opaque(mi.Vector3f, self.e2), opaque(mi.Float, self.radius),
                               opaque(mi.Float, self.texel))

    def ray_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(origins, directions), each (res², 3): one ray per texel centre, row-major (b, then a)."""
        h, n = self.texel, self.resolution
        a = -self.radius + (np.arange(n) + 0.5) * h
        aa, bb = np.meshgrid(a, a)
        origins = (self.centre + 2.0 * self.radius * self.towards + aa.reshape(-1, 1) * self.e1
                   + bb.reshape(-1, 1) * self.e2)
        return origins, np.broadcast_to(-self.towards, origins.shape)

    def rays(self) -> Any:
        """One ray per texel centre, row-major (b, then a)."""
        return rays_from(*self.ray_arrays())

    def plane(self, x: Any) -> tuple[Any, Any]:
        """(a, b) of world points ``x``."""
        centre, e1, e2, _, _ = self._kernel_values
        offset = x - centre
        return dr.dot(offset, e1), dr.dot(offset, e2)

    def offset_from_texel(self, a: Any, b: Any) -> Any:
        """The world-space offset of plane point (a, b) from the centre of its texel."""
        _, e1, e2, radius, texel = self._kernel_values
        da = a - ((dr.floor((a + radius) / texel) + 0.5) * texel - radius)
        db = b - ((dr.floor((b + radius) / texel) + 0.5) * texel - radius)
        return e1 * da + e2 * db

    def nearest(self, a: Any, b: Any) -> tuple[Any, Any]:
        """(texel index, inside the view) of plane coordinates, nearest texel."""
        radius, texel = self._kernel_values[3:]
        i = dr.floor((a + radius) / texel)
        j = dr.floor((b + radius) / texel)
        inside = (i >= 0) & (j >= 0) & (i < self.resolution) & (j < self.resolution)
        return mi.UInt32(dr.select(inside, j * self.resolution + i, 0)), inside


class CubeView:
    """Rays from a point through the texel centres of six faces (omnidirectional shadow maps, paper III §3.3).

    Face 2·axis + (direction negative) holds directions whose largest component is that axis;
    (s, t) ∈ [−1, 1]² are the next two components (cyclically) divided by it.
    """

    def __init__(self, position: np.ndarray, resolution: int) -> None:
        self.position = np.asarray(position, dtype=float)
        self.resolution = int(resolution)

    def rays(self) -> Any:
        """One ray per texel centre, face by face, row-major (t, then s)."""
        n = self.resolution
        s = -1.0 + (np.arange(n) + 0.5) * 2.0 / n
        ss, tt = (grid.ravel() for grid in np.meshgrid(s, s))
        directions = []
        for face in range(6):
            axis, sign = divmod(face, 2)
            d = np.empty((n * n, 3))
            d[:, axis] = -1.0 if sign else 1.0
            d[:, (axis + 1) % 3] = ss
            d[:, (axis + 2) % 3] = tt
            directions.append(d / np.linalg.norm(d, axis=1, keepdims=True))
        d = np.concatenate(directions)
        return rays_from(np.broadcast_to(self.position, d.shape), d)

    def nearest(self, d: Any) -> Any:
        """The texel index of directions ``d`` (any length)."""
        ax, ay, az = dr.abs(d.x), dr.abs(d.y), dr.abs(d.z)
        use_x = (ax >= ay) & (ax >= az)
        use_y = ~use_x & (ay >= az)
        major = dr.select(use_x, ax, dr.select(use_y, ay, az))
        axis = dr.select(use_x, 0, dr.select(use_y, 1, 2))
        negative = dr.select(use_x, d.x < 0, dr.select(use_y, d.y < 0, d.z < 0))
        s = dr.select(use_x, d.y, dr.select(use_y, d.z, d.x)) / major
        t = dr.select(use_x, d.z, dr.select(use_y, d.x, d.y)) / major
        n = self.resolution
        i = dr.clip(dr.floor((s + 1.0) * 0.5 * n), 0, n - 1)
        j = dr.clip(dr.floor((t + 1.0) * 0.5 * n), 0, n - 1)
        face = mi.UInt32(axis) * 2 + dr.select(negative, mi.UInt32(1), mi.UInt32(0))
        return (face * n + mi.UInt32(j)) * n + mi.UInt32(i)
