"""Virtual point lights on the translucent surface: emergent light for the rest of the scene (paper III, §3.4).

VPL v sits where a ray from far away along a fixed direction d_v towards the object's centre c
first meets the object — the outermost surface, sampled at a constant set of directions, so a
deforming object's VPLs move with its surface instead of jumping (the paper reads the same
points from a cube map around c). Each stands for the surface patch its direction cell covers,
A_v = (4π/N_vpl) ∣x_v − c∣² / ∣n_v·d_v∣ (the paper: A/N_vpl with A the bounding volume's area),
and emits radiance F_t(ω) B(x_v)/π (Eq. 16), B from the maps (Algorithm 1). A receiver gathers
f_r G_b V I_v over the VPLs (Eq. 15) with the geometry term bounded by d² ≥ A_v/π, the patch's
own radius. With the light inside the object (the candle), only VPLs the light does not reach
directly are kept (the paper's backlit-only placement, which stands in for visibility V).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss.sampling import fresnel_transmittance
from scatterlab.render.sss.maps.directions import halton_directions
from scatterlab.render.sss.maps.views import rays_from

#: The VPL directions' scrambling seed: fixed, so that every frame uses the same directions.
VPL_SEED = 20170101
#: ∣n_v·d_v∣ below this is clamped in A_v (a grazing patch would claim unbounded area).
MIN_PATCH_COSINE = 0.2


class VirtualPointLights:
    """Positions, normals and patch areas of the VPLs of the object's current shape."""

    def __init__(self, object_scene: Any, centre: np.ndarray, radius: float, count: int,
                 backlit_from: np.ndarray | None = None, scene: Any = None) -> None:
        self.count = 0
        if count == 0:
            self.positions_np = self.normals_np = np.zeros((0, 3))
            self.areas_np = np.zeros(0)
            return
        directions = halton_directions(count, seed=VPL_SEED)
        origins = np.asarray(centre) + 2.0 * radius * directions
        hit = object_scene.ray_intersect(rays_from(origins, -directions))
        valid = np.array(hit.is_valid())
        positions = np.array(hit.p, dtype=float).reshape(3, -1).T
        normals = np.array(hit.sh_frame.n, dtype=float).reshape(3, -1).T
        if backlit_from is not None and scene is not None:
            valid &= ~self._lit(scene, positions, normals, np.asarray(backlit_from), radius)
        cosine = np.maximum(np.abs(np.sum(normals * directions, axis=1)), MIN_PATCH_COSINE)
        areas = 4.0 * np.pi / count * np.sum((positions - centre) ** 2, axis=1) / cosine
        self.positions_np, self.normals_np, self.areas_np = positions[valid], normals[valid], areas[valid]
        self.count = int(valid.sum())
        self.positions = mi.Point3f(*self.positions_np.T.astype(np.float32))
        self.normals = mi.Normal3f(*self.normals_np.T.astype(np.float32))
        self.areas = mi.Float(self.areas_np.astype(np.float32))

    @staticmethod
    def _lit(scene: Any, positions: np.ndarray, normals: np.ndarray, light: np.ndarray, radius: float) -> np.ndarray:
        """Whether the point light at ``light`` reaches each surface point directly."""
        start = positions + normals * (1e-4 * radius)
        rays = rays_from(start, light - start)
        rays.maxt = 1.0 - 1e-4
        facing = np.sum(normals * (light - positions), axis=1) > 0
        return facing & ~np.array(scene.ray_test(rays))


class VPLGather:
    """Eq. 15 at receiving points, for two sets of VPL powers at once (as :class:`~scatterlab.render.sss.maps.lookup.MapLookup`)."""

    def __init__(self, vpls: VirtualPointLights, eta: float, shadows: bool, scale_m: float) -> None:
        self.vpls = vpls
        self.eta = float(eta)
        self.shadows = bool(shadows)
        self.offset = 1e-4 * float(scale_m)
        self.first = self.second = dr.zeros(mi.Color3f, max(vpls.count, 1))

    def bind(self, first_radiosity: Any, second_radiosity: Any) -> None:
        """B(x_v) of each VPL for both textures; the powers B A_v/π are what :meth:`gather` spreads."""
        self.first = first_radiosity * self.vpls.areas * dr.inv_pi
        self.second = second_radiosity * self.vpls.areas * dr.inv_pi
        dr.eval(self.first, self.second)

    def gather(self, scene: Any, si: Any, bsdf: Any, active: Any) -> tuple[Any, Any]:
        """(Σ_v f_r cos θₒ F_t(ω_v) cos θ_v/d_b² · power_v for the first powers, the same for the second)."""
        if self.vpls.count == 0:
            return mi.Spectrum(0.0), mi.Spectrum(0.0)
        return self._gather(scene, si, bsdf, active)

    @dr.syntax
    def _gather(self, scene: Any, si: Any, bsdf: Any, active: Any) -> tuple[Any, Any]:
        first, second = mi.Spectrum(0.0), mi.Spectrum(0.0)
        ctx = mi.BSDFContext()
        v = mi.UInt32(0)
        count = self.vpls.count
        while active & (v < count):
            xv = dr.gather(mi.Point3f, self.vpls.positions, v)
            nv = dr.gather(mi.Normal3f, self.vpls.normals, v)
            area = dr.gather(mi.Float, self.vpls.areas, v)
            to_vpl = xv - si.p
            distance2 = dr.squared_norm(to_vpl)
            direction = to_vpl * dr.rsqrt(distance2)
            cos_vpl = -dr.dot(nv, direction)
            ok = active & (cos_vpl > 0) & (dr.dot(si.n, direction) > 0)
            ok &= self._visible(scene, si, xv + nv * self.offset, ok)
            f = bsdf.eval(ctx, si, si.to_local(direction), ok)  # includes cos θₒ
            g = cos_vpl * fresnel_transmittance(cos_vpl, self.eta) / dr.maximum(distance2, area * dr.inv_pi)
            first += dr.select(ok, f * g * dr.gather(mi.Color3f, self.first, v, ok), 0.0)
            second += dr.select(ok, f * g * dr.gather(mi.Color3f, self.second, v, ok), 0.0)
            v += 1
        return first, second

    def _visible(self, scene: Any, si: Any, target: Any, active: Any) -> Any:
        if not self.shadows:
            return mi.Bool(True)
        return ~scene.ray_test(si.spawn_ray_to(target), active)
