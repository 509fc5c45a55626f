"""Light G-buffers (step 1 of paper III, Fig. 3): where each light enters the translucent object.

A light buffer answers one question for the radiosity estimator (:mod:`~scatterlab.render.sss.maps.radiosity`): given an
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
  so its density is known exactly: dω/dA_j = ∣s − P₀∣² cos θ_j / (R² ∣x_j − P₀∣² cos θ_s), and
  since E dA = I dω for the first surface the light sees, ``scale`` = I dω/dA_j.
"""

from __future__ import annotations

from typing import Any, Callable

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss.sampling import fresnel_transmittance, seeded_rng
from scatterlab.render.sss.maps.directions import square_to_sphere, stratified_square
from scatterlab.render.sss.maps.views import Capture, CubeView, OrthographicView, capture, opaque


class DirectionalLightBuffer:
    """An orthographic G-buffer of the object seen from a directional light (a translucent shadow map)."""

    def __init__(self, view: OrthographicView, buffer: Capture, irradiance: Any) -> None:
        self.view, self.buffer, self.irradiance = view, buffer, irradiance
        self.towards = opaque(mi.Vector3f, view.towards)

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


def directional_light(scene: Any, shape: Any, towards: np.ndarray, irradiance: Any, centre: np.ndarray,
                      radius: float, resolution: int) -> DirectionalLightBuffer:
    """The G-buffer cast into ``scene``, so that other objects (the floor) shadow the light."""
    view = OrthographicView(towards, centre, radius, resolution)
    return DirectionalLightBuffer(view, capture(scene, view.rays(), shape), irradiance)


class RadianceLightBuffer(DirectionalLightBuffer):
    """A directional light whose radiance varies per texel (bounce lights and cavity layers)."""

    def _scale(self, index: Any, valid: Any) -> Any:
        return dr.gather(mi.Color3f, self.irradiance, index, valid)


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


def bounce_lights(scene: Any, object_scene: Any, shape: Any, count: int, seed: int, centre: np.ndarray,
                  radius: float, resolution: int, eta: float, object_radiosity: Callable[[Any, Any, Any], Any],
                  cavity_layers: int = 1) -> list[RadianceLightBuffer]:
    """Light other surfaces and the object itself send into the object, from ``count`` directions (beyond the paper).

    The paper's maps carry direct light only and miss the light the floor sends back into the
    object (its Fig. 8: "missing interreflections"). For each direction ω (stratified, uniform on
    the sphere, rotated per frame) the object is captured along −ω *through* its surface:

    * the outermost layer receives what xᵢ sees along ω: where it is an ordinary surface, one
      light sample gives the radiance it reflects towards xᵢ; rays that escape are left to the
      environment lights, whose G-buffers see exactly those texels, so nothing counts twice;
    * up to ``cavity_layers`` further front-facing layers (the far wall of a cavity) receive the
      radiance the object's previous layer emits towards it, F_t B/π, with B from the maps of the frames so
      far (``object_radiosity``) — interreflections build up over frames as in progressive
      radiosity.

    Each layer is a light sheet of its own (a surface point facing ω lies on exactly one);
    scale = L(xᵢ, ω) · 4π / count.
    """
    if count == 0:
        return []
    lights = []
    for k, towards in enumerate(square_to_sphere(stratified_square(count, seed))):
        view = OrthographicView(towards, centre, radius, resolution)
        outer, *inner = _layers(object_scene, view.rays(), shape, 1e-5 * radius, cavity_layers)
        reflected = _reflected(scene, shape, outer[0], view.towards, seed + k)
        lights.append(RadianceLightBuffer(view, outer[0], reflected * (4.0 * dr.pi / count)))
        for layer, previous_p, previous_n in inner:
            cos_out = dr.abs(dr.dot(previous_n, mi.Vector3f(*view.towards.tolist())))
            emitted = object_radiosity(previous_p, previous_n, layer.valid) * (
                fresnel_transmittance(cos_out, eta) * (4.0 / count))  # F_t B/π · 4π/count
            lights.append(RadianceLightBuffer(view, layer, dr.select(layer.valid, emitted, 0.0)))
    return lights


def has_cavities(object_scene: Any, shape: Any, directions: np.ndarray, centre: np.ndarray, radius: float,
                 resolution: int = 64) -> bool:
    """Whether rays along any of ``directions`` meet the object's surface again behind its outer side."""
    for towards in directions:
        view = OrthographicView(towards, centre, radius, resolution)
        if _layers(object_scene, view.rays(), shape, 1e-5 * radius, 1)[1][0].count:
            return True
    return False


def _layers(object_scene: Any, rays: Any, shape: Any, step: float, inner: int) -> list[tuple[Capture, Any, Any]]:
    """(front-facing hits, the hit before them) along each ray: the first, then ``inner`` more behind back faces.

    Always 1 + ``inner`` layers (empty ones where no ray meets that many), so that the kernels
    that read them keep one shape from frame to frame and are compiled once.
    """
    layers = []
    active = mi.Bool(True)
    previous_p, previous_n, previous_back = mi.Point3f(0.0), mi.Normal3f(0.0, 0.0, 1.0), mi.Bool(False)
    for j in range(2 + 2 * inner):
        hit = object_scene.ray_intersect(rays, active)
        ok = active & hit.is_valid() & (hit.shape == mi.ShapePtr(shape))
        front = ok & (dr.dot(hit.sh_frame.n, rays.d) < 0)
        if j % 2 == 0:  # entering hits (1 in 2 along a ray through a closed surface)
            valid = front if j == 0 else front & previous_back
            layer = Capture(hit.p, hit.sh_frame.n, dr.select(valid, hit.t, -dr.inf), valid)
            dr.eval(layer.positions, layer.normals, layer.depth, layer.valid)
            layers.append((layer, previous_p, previous_n))
        previous_p, previous_n, previous_back = hit.p, hit.sh_frame.n, ok & ~front
        rays = mi.Ray3f(hit.p + rays.d * step, rays.d)  # on along the ray (see estimators.CHORD_STEP)
        active = ok
        dr.eval(previous_p, previous_n, previous_back, rays.o, active)
    return layers


def _reflected(scene: Any, shape: Any, buffer: Capture, towards: np.ndarray, seed: int) -> Any:
    """Radiance an ordinary surface seen from each texel along ω reflects back to it (one light sample)."""
    valid = buffer.valid
    it = dr.zeros(mi.Interaction3f, dr.width(valid))
    it.p, it.n = buffer.positions, buffer.normals
    hit = scene.ray_intersect(it.spawn_ray(opaque(mi.Vector3f, towards)), valid)
    other = valid & hit.is_valid() & (hit.shape != mi.ShapePtr(shape))
    bsdf = hit.bsdf()
    other &= mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
    rng = seeded_rng(dr.arange(mi.UInt32, dr.width(valid)), seed)
    ds, weight = scene.sample_emitter_direction(hit, mi.Point2f(rng.next_float32(), rng.next_float32()), True, other)
    value = bsdf.eval(mi.BSDFContext(), hit, hit.to_local(ds.d), other) * weight
    return dr.select(other & (ds.pdf > 0) & dr.all(dr.isfinite(value)), value, 0.0)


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
    # a constant sky returns one weight for all directions: broadcast it
    weights = np.broadcast_to(np.array(weight, dtype=float).reshape(3, -1).T, (count, 3)) / count
    weights = np.where(np.isfinite(weights), weights, 0.0)  # keep every light: a fixed count, one kernel
    return [directional_light(scene, shape, d, opaque(mi.Color3f, w), centre, radius, resolution)
            for d, w in zip(directions, weights)]
