"""Algorithm 1 of paper III: the scattered radiosity at a surface point, from the K maps that see it.

For each map k with direction d_k: x̄ₒ = xₒ − ε_comb (nₒ − cos θ d_k) (cos θ = clamp(nₒ·d_k, 0, 1))
moves the point off the silhouette towards the inside, then the 2×2 texels around its
projection each count with their bilinear weight where the map saw a surface no nearer than
x̄ₒ's depth − ε_bias (multisampled shadow-map visibility v_k). B = Σ_k Σ_taps w v B_tap / Σ_k v_k:
the maps that see xₒ averaged, each weighted by how much of its footprint is visible.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss.maps.radiosity import RadiosityMaps
from scatterlab.render.sss.maps.views import opaque


class MapLookup:
    """Look-ups of two radiosity textures of the same maps at once (the frame's and the cached one)."""

    def __init__(self, maps: RadiosityMaps, bias_texels: float, comb_texels: float) -> None:
        views = maps.views
        self.count = len(views)
        self.resolution = maps.resolution
        self.texel = views[0].texel
        self.radius = opaque(mi.Float, views[0].radius)
        self.centre = opaque(mi.Point3f, views[0].centre)
        vectors = lambda name: mi.Vector3f(*np.array([getattr(v, name) for v in views]).T.astype(np.float32))  # noqa: E731
        self.directions, self.e1, self.e2 = vectors("towards"), vectors("e1"), vectors("e2")
        self.depth = maps.depth
        self.bias = opaque(mi.Float, bias_texels * self.texel)
        self.comb = opaque(mi.Float, comb_texels * self.texel)
        self.first = self.second = dr.zeros(mi.Color3f, maps.size)

    def bind(self, first: Any, second: Any) -> None:
        """The two textures :meth:`radiosity` reads (per-texel B, as :meth:`RadiosityMaps.mean`)."""
        self.first, self.second = first, second

    @dr.syntax
    def radiosity(self, xo: Any, no: Any, active: Any) -> tuple[Any, Any, Any]:
        """(B from the first texture, B from the second, Σ v_k) at points xₒ with normals nₒ."""
        first, second = mi.Color3f(0.0), mi.Color3f(0.0)
        weight = mi.Float(0.0)
        k = mi.UInt32(0)
        texel = opaque(mi.Float, self.texel)
        while active & (k < self.count):
            d = dr.gather(mi.Vector3f, self.directions, k)
            cos_theta = dr.clip(dr.dot(no, d), 0.0, 1.0)
            x = xo - self.comb * (no - cos_theta * d)
            offset = x - self.centre
            fa = (dr.dot(offset, dr.gather(mi.Vector3f, self.e1, k)) + self.radius) / texel - 0.5
            fb = (dr.dot(offset, dr.gather(mi.Vector3f, self.e2, k)) + self.radius) / texel - 0.5
            depth = 2.0 * self.radius - dr.dot(offset, d)
            a0, b0 = dr.floor(fa), dr.floor(fb)
            ta, tb = fa - a0, fb - b0
            for corner in range(4):
                da, db = corner % 2, corner // 2
                w = (ta if da else 1.0 - ta) * (tb if db else 1.0 - tb)
                index, seen = self._tap(k, a0 + da, b0 + db, depth, active)
                w = dr.select(seen, w, 0.0)
                first += w * dr.gather(mi.Color3f, self.first, index, seen)
                second += w * dr.gather(mi.Color3f, self.second, index, seen)
                weight += w
            k += 1
        scale = dr.select(weight > 0, dr.rcp(weight), 0.0)
        return first * scale, second * scale, weight

    def _tap(self, k: Any, a: Any, b: Any, depth: Any, active: Any) -> tuple[Any, Any]:
        """(texel index, visible) of integer texel (a, b) of map k for a point at ``depth``."""
        n = self.resolution
        inside = active & (a >= 0) & (b >= 0) & (a < n) & (b < n)
        index = k * (n * n) + mi.UInt32(dr.select(inside, b * n + a, 0))
        seen = inside & (depth <= dr.gather(mi.Float, self.depth, index, inside) + self.bias)
        return index, seen
