"""Light G-buffers (step 1 of paper III, Fig. 3): where each light enters the translucent object.

A light buffer answers one question for the radiosity estimator (:mod:`.radiosity`): given an
exit point xₒ and a radial sample (r, α) of the planar density p(r, α), which point of
incidence xᵢ does it select, and with which factor ``scale`` the sample's contribution is
π S_d F_t(ωᵢ) · scale / p(r, α).

Points of incidence are not snapped to texel centres: the look-up ray (through the exact plane
point, or along the exact direction) is intersected with the texel's tangent plane, so the
diffusion profile is sampled at the drawn distance even where a texel is as large as the
diffusion length (the paper's "pearling", its §5).

* Directional light of irradiance E: (r, α) offsets xₒ's projection in the light's view plane
  (Eq. 8–9). A texel of area dA_plane covers surface of area dA_plane/cos θᵢ receiving
  E cos θᵢ, so E dA_plane is the power entering it and ``scale`` = E: Eq. 9's cos θ_ℓ is the
  Jacobian of this change of variables and cancels (Eq. 9 keeps it, counting the cosine twice).
* Point light of intensity I: (r, α) offsets xₒ in its tangent plane to x_j, and the
  stereographic correction (Eq. 13–14) maps x_j to the look-up direction. That map is the
  central projection from the antipode P₀ = 2x_ℓ − xₒ onto the sphere through xₒ around x_ℓ,
  so its density is known exactly: dω/dA_j = |s − P₀|² cos θ_j / (R² |x_j − P₀|² cos θ_s), and
  since E dA = I dω for the first surface the light sees, ``scale`` = I dω/dA_j.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss_maps.directions import square_to_sphere, stratified_square
from scatterlab.render.sss_maps.views import CubeView, OrthographicView, capture, opaque


class DirectionalLightBuffer:
    """An orthographic G-buffer of the object seen from a directional light (a translucent shadow map).

    The G-buffer is cast into ``scene``, so other objects (the floor) shadow the light.
    """

    def __init__(self, scene: Any, shape: Any, towards: np.ndarray, irradiance: Any, centre: np.ndarray,
                 radius: float, resolution: int) -> None:
        self.view = OrthographicView(towards, centre, radius, resolution)
        self.towards = opaque(mi.Vector3f, self.view.towards)
        self.irradiance = irradiance
        self.buffer = capture(scene, self.view.rays(), shape)

    def incidence(self, xo: Any, no: Any, r: Any, alpha: Any) -> tuple:
        """(xᵢ, nᵢ, ωᵢ towards the light, scale, valid) for the sample (r, α) around xₒ."""
        a, b = self.view.plane(xo)
        a, b = a + r * dr.cos(alpha), b + r * dr.sin(alpha)
        index, inside = self.view.nearest(a, b)
        valid = inside & dr.gather(mi.Bool, self.buffer.valid, index, inside)
        centre = dr.gather(mi.Point3f, self.buffer.positions, index, valid)
        ni = dr.gather(mi.Normal3f, self.buffer.normals, index, valid)
        # the ray through (a, b) meets the texel's tangent plane here
        shift = self.view.offset_from_texel(a, b)
        along = dr.dot(shift, ni) / dr.maximum(dr.dot(self.towards, ni), 1e-3)
        xi = centre + shift - self.towards * along
        return xi, ni, self.towards, self._scale(index, valid), valid

    def _scale(self, index: Any, valid: Any) -> Any:
        return self.irradiance


class PointLightBuffer:
    """A cube-map G-buffer of the object seen from a point light (omnidirectional shadow map)."""

    def __init__(self, scene: Any, shape: Any, position: np.ndarray, intensity: Any, resolution: int) -> None:
        self.view = CubeView(position, resolution)
        self.position = opaque(mi.Point3f, self.view.position)
        self.intensity = intensity
        self.buffer = capture(scene, self.view.rays(), shape)

    def incidence(self, xo: Any, no: Any, r: Any, alpha: Any) -> tuple:
        frame = mi.Frame3f(no)
        xj = xo + (frame.s * dr.cos(alpha) + frame.t * dr.sin(alpha)) * r
        a = self.position - xo
        ell = dr.normalize((xj - self.position) - a)  # Eq. 14
        towards_sphere = a - 2.0 * dr.dot(a, ell) * ell  # Eq. 13: x_stereo − x_ℓ, of length R = |a|
        radius2 = dr.squared_norm(a)
        antipode = self.position + a
        on_sphere = self.position + towards_sphere
        cos_plane = dr.abs(dr.dot(no, ell))
        cos_sphere = dr.abs(dr.dot(towards_sphere, ell)) * dr.rsqrt(radius2)
        solid_angle_per_area = (dr.squared_norm(on_sphere - antipode) * cos_plane
                                / dr.maximum(radius2 * dr.squared_norm(xj - antipode) * cos_sphere, 1e-30))
        index = self.view.nearest(towards_sphere)
        valid = dr.gather(mi.Bool, self.buffer.valid, index) & (cos_sphere > 1e-6)
        centre = dr.gather(mi.Point3f, self.buffer.positions, index, valid)
        ni = dr.gather(mi.Normal3f, self.buffer.normals, index, valid)
        # the ray from the light along the drawn direction meets the texel's tangent plane here
        direction = towards_sphere * dr.rsqrt(radius2)
        distance = dr.dot(centre - self.position, ni) / dr.minimum(dr.dot(direction, ni), -1e-3)
        xi = self.position + direction * distance
        wi = dr.normalize(self.position - xi)
        return xi, ni, wi, self.intensity * solid_angle_per_area, valid


class BounceLightBuffer(DirectionalLightBuffer):
    """Light reflected onto the object by the rest of the scene from one direction (beyond the paper).

    The paper's maps carry direct light only, and miss the light the floor sends back into the
    object (its Fig. 8: "missing interreflections"). A bounce light is a directional light
    whose radiance varies per texel: the object is captured along −ω (no occluders), and from
    each texel's xᵢ a ray along ω finds what xᵢ sees there; where it is an ordinary surface, one
    light sample gives the radiance it reflects towards xᵢ. Rays that escape are left to the
    environment lights (whose G-buffers see exactly those texels), so nothing counts twice.
    The texels are the object's outermost surface along −ω, so the ray from xᵢ never meets the
    object itself: light the object sends to itself (the candle's cavity) stays missing. With
    ``count`` directions uniform on the sphere, scale = L(xᵢ, ω) · 4π / count.
    """

    def __init__(self, scene: Any, object_scene: Any, shape: Any, towards: np.ndarray, count: int, seed: int,
                 centre: np.ndarray, radius: float, resolution: int) -> None:
        super().__init__(object_scene, shape, towards, None, centre, radius, resolution)
        self.radiance = self._reflected(scene, shape, seed) * (4.0 * dr.pi / count)
        dr.eval(self.radiance)

    def _reflected(self, scene: Any, shape: Any, seed: int) -> Any:
        valid = self.buffer.valid
        it = dr.zeros(mi.Interaction3f, dr.width(valid))
        it.p, it.n = self.buffer.positions, self.buffer.normals
        hit = scene.ray_intersect(it.spawn_ray(self.towards), valid)
        other = valid & hit.is_valid() & (hit.shape != mi.ShapePtr(shape))
        bsdf = hit.bsdf()
        other &= mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        state, sequence = mi.sample_tea_32(dr.arange(mi.UInt32, dr.width(valid)),
                                           dr.opaque(mi.UInt32, int(seed) & 0xFFFFFFFF))
        rng = mi.PCG32(size=dr.width(valid), initstate=mi.UInt64(state), initseq=mi.UInt64(sequence))
        ds, weight = scene.sample_emitter_direction(hit, mi.Point2f(rng.next_float32(), rng.next_float32()), True,
                                                    other)
        value = bsdf.eval(mi.BSDFContext(), hit, hit.to_local(ds.d), other) * weight
        return dr.select(other & (ds.pdf > 0) & dr.all(dr.isfinite(value)), value, 0.0)

    def _scale(self, index: Any, valid: Any) -> Any:
        return dr.gather(mi.Color3f, self.radiance, index, valid)


def bounce_lights(scene: Any, object_scene: Any, shape: Any, count: int, seed: int, centre: np.ndarray,
                  radius: float, resolution: int) -> list[BounceLightBuffer]:
    """``count`` bounce lights in stratified directions uniform on the sphere, rotated per frame."""
    if count == 0:
        return []
    directions = square_to_sphere(stratified_square(count, seed))
    return [BounceLightBuffer(scene, object_scene, shape, d, count, seed + k, centre, radius, resolution)
            for k, d in enumerate(directions)]


def environment_lights(scene: Any, shape: Any, count: int, seed: int, centre: np.ndarray, radius: float,
                       resolution: int) -> list[DirectionalLightBuffer]:
    """``count`` directional lights drawn from the scene's environment (paper III, Fig. 15; Pharr & Humphreys).

    Directions are the emitter's importance samples at a stratified, per-frame rotated set of
    points; each light's irradiance E_k = L(ω_k) / (count · pdf(ω_k)), so their sum is an
    unbiased estimate of the environment's light, and fresh directions every frame make the
    accumulated maps converge to it. The floor and other objects shadow them in the G-buffer.
    """
    emitter = scene.environment()
    if emitter is None or count == 0:
        return []
    u = stratified_square(count, seed)
    it = dr.zeros(mi.Interaction3f, count)
    it.p = mi.Point3f(*np.asarray(centre).tolist())
    ds, weight = emitter.sample_direction(it, mi.Point2f(*u.T.astype(np.float32)))
    directions = np.array(ds.d, dtype=float).reshape(3, -1).T
    weights = np.array(weight, dtype=float).reshape(3, -1).T / count
    return [DirectionalLightBuffer(scene, shape, d, opaque(mi.Color3f, w), centre, radius, resolution)
            for d, w in zip(directions, weights) if np.all(np.isfinite(w)) and np.max(w) > 0]
