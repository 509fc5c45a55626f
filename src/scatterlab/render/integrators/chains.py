"""Refraction chains: light paths from a vertex to an emitter through smooth interfaces.

A *chain* leaves a vertex x₀ (a medium scattering point or a rough surface) in direction
ω₀, refracts through up to ``max_interfaces`` smooth dielectric (or null) interfaces and
lands on an emitter. Two pieces make next-event estimation through such chains possible:

* :func:`trace_chain` follows ω₀ through the interfaces and carries ray differentials
  with respect to ω₀ (Igehy 1999, "Tracing ray differentials", Eqs. 10–18, with the
  interpolated shading normal's derivative from the mesh), giving the Jacobian
  ∂y/∂ω₀ of the landing point y: ∣det∣ is the area on the emitter per unit solid angle
  at x₀, the generalised geometry term of a specular chain (Hanika et al. 2015, §4).
* :func:`solve_chain` finds ω₀ such that the chain lands on a given emitter point y by
  Newton's method on that map — the shooting form of manifold next-event estimation
  (Walter et al. 2009 "Single scattering in refractive media with triangle mesh
  boundaries" §4; Hanika et al. 2015). The seed (:func:`seed_direction`) is traced from
  y towards x₀, and the result is deterministic given (x₀, y), which the integrator
  relies on for unbiased MIS.

Media along a chain must be homogeneous: their transmittance is evaluated in closed form.
All functions work on Dr.Jit arrays inside symbolic loops (one lane per path).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr
import mitsuba as mi

#: Largest float32 below 1: as the dielectric's lobe sample it selects refraction unless
#: the Fresnel reflectance is 1 (total internal reflection, see :func:`chain_event`).
REFRACT_SAMPLE = 0.99999994

#: Newton stops when the landing point is this close to the target, relative to ∣y − x₀∣.
RELATIVE_TOLERANCE = 1e-3

#: Largest Newton step on the unit sphere (radians): keeps the iteration in one basin.
MAX_STEP = 0.25

#: A failed Newton step is halved at most this many times.
MAX_HALVINGS = 4


def medium_coefficients(medium: Any, p: Any, wavelengths: Any, active: Any) -> tuple[Any, Any]:
    """(σs, σt) of a homogeneous medium at the path's ``wavelengths`` (zeros where there is none)."""
    mei = dr.zeros(mi.MediumInteraction3f)
    mei.p, mei.wavelengths = p, wavelengths
    sigma_s, _, sigma_t = medium.get_scattering_coefficients(mei, active)
    return dr.select(active, sigma_s, 0.0), dr.select(active, sigma_t, 0.0)


def escape_probability(sigma_s: Any, distance: Any) -> Any:
    """Probability that the integrator's free-flight sampling crosses ``distance`` unscattered.

    Distances are drawn from σs of a uniformly chosen colour channel or wavelength sample
    (absorption is a weight), so the probability is the channel mean of exp(−σs d) (one-sample
    MIS over the channels, as in Miller et al. 2019's spectral tracking).
    """
    return dr.mean(dr.exp(-sigma_s * distance))


def transfer(dP: Any, dD: Any, D: Any, t: Any, n: Any) -> Any:
    """Position differential after travelling t along D onto a surface of normal n (Igehy Eq. 10–11)."""
    moved = dP + t * dD
    return moved - dr.dot(moved, n) / dr.dot(D, n) * D


def normal_differential(si: Any, dP: Any) -> Any:
    """dN for a surface displacement dP: solve dP = ∂p/∂u du + ∂p/∂v dv, then ∂n/∂u du + ∂n/∂v dv."""
    a11, a12, a22 = dr.dot(si.dp_du, si.dp_du), dr.dot(si.dp_du, si.dp_dv), dr.dot(si.dp_dv, si.dp_dv)
    b1, b2 = dr.dot(dP, si.dp_du), dr.dot(dP, si.dp_dv)
    inv = dr.rcp(a11 * a22 - a12 * a12)
    du, dv = (a22 * b1 - a12 * b2) * inv, (a11 * b2 - a12 * b1) * inv
    return si.dn_du * du + si.dn_dv * dv


def refract_differential(D: Any, D_out: Any, N: Any, dD: Any, dN: Any, eta: Any) -> Any:
    """Direction differential through refraction D' = ηD + μN, η = n_incident/n_transmitted (Igehy Eq. 16–18).

    N may face either way; c = D·N and c' = D'·N then share their sign, and
    dc' = η² c dc / c' follows from ∣D'∣ = 1.
    """
    c, c_out = dr.dot(D, N), dr.dot(D_out, N)
    mu = c_out - eta * c
    dc = dr.dot(dD, N) + dr.dot(D, dN)
    dmu = (eta * eta * c / c_out - eta) * dc
    return eta * dD + dmu * N + mu * dN


def reflect_differential(D: Any, N: Any, dD: Any, dN: Any) -> Any:
    """Direction differential through mirror reflection D' = D − 2(D·N)N (Igehy Eq. 14–15)."""
    dc = dr.dot(dD, N) + dr.dot(D, dN)
    return dD - 2.0 * (dc * N + dr.dot(D, N) * dN)


def chain_event(bs: Any) -> tuple[Any, Any]:
    """(belongs to a chain, is a total internal reflection) for a sampled delta BSDF event.

    A chain refracts where it can and reflects only where refraction is impossible (total
    internal reflection, whose lobe has probability 1): a deterministic rule that the
    solver and the path sampler's bookkeeping share. Light guided in a glass wall is
    covered; partial Fresnel reflections are not (path sampling carries them).
    """
    reflects = mi.has_flag(bs.sampled_type, mi.BSDFFlags.DeltaReflection) & (bs.pdf >= REFRACT_SAMPLE)
    passes = (mi.has_flag(bs.sampled_type, mi.BSDFFlags.DeltaTransmission)
              | mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null))
    return (passes | reflects) & (bs.pdf > 0), reflects


def direction_differential(D: Any, D_out: Any, N: Any, dD: Any, dN: Any, eta: Any, reflects: Any) -> Any:
    """dD' through a chain event: refraction (η = n_i/n_t) or total internal reflection."""
    return dr.select(reflects, reflect_differential(D, N, dD, dN), refract_differential(D, D_out, N, dD, dN, eta))


def landing_jacobian(dPa: Any, dPb: Any, n: Any) -> Any:
    """∣det ∂y/∂ω₀∣: emitter area per unit solid angle at the chain's start."""
    return dr.abs(dr.dot(dr.cross(dPa, dPb), n))


@dataclass
class Chain:
    """What :func:`trace_chain` found (per lane)."""

    landed: Any        # Bool: reached the target without a non-chain event
    end: Any           # SurfaceInteraction3f where it landed (emitter surface)
    transmittance: Any  # Spectrum: Fresnel transmission, 1/η² radiance factors and media
    sampling: Any      # Float: probability that path sampling follows it (escapes × lobe pdfs)
    dPa: Any           # Vector3f: ∂y/∂a at the landing point
    dPb: Any           # Vector3f: ∂y/∂b
    bent: Any          # Bool: at least one interface changed the direction
    aimed: Any         # Bool: the last segment meets the target plane (front side)
    aim: Any           # Point3f: where, even when the chain hit something else or escaped
    aim_dPa: Any       # Vector3f: its differentials, which steer Newton's method
    aim_dPb: Any


@dr.syntax
def trace_chain(scene: Any, origin: Any, direction: Any, medium: Any, to_surface: Any, max_distance: Any,
                max_interfaces: int, active: Any, target: Any = None, target_normal: Any = None) -> Chain:
    """Follow ``direction`` from ``origin`` (an Interaction3f) through smooth interfaces.

    Lanes with ``to_surface`` land on the first emitter shape they hit; the others (point,
    directional and environment emitters) land when nothing is hit within
    ``max_distance``, and only null interfaces may be crossed on the way. Where the chain
    ends (landed, escaped or stopped on a rough surface), its last segment is also
    intersected with the plane through ``target`` with normal ``target_normal``: a chain
    that misses the emitter still tells Newton's method which way to turn.
    """
    target = mi.Point3f(0) if target is None else target
    target_normal = mi.Vector3f(0, 0, 1) if target_normal is None else target_normal
    ray = origin.spawn_ray(direction)
    ray.maxt = dr.select(to_surface, dr.inf, max_distance)
    e1, e2 = mi.coordinate_system(direction)
    dPa, dDa, dPb, dDb = mi.Vector3f(0), mi.Vector3f(e1), mi.Vector3f(0), mi.Vector3f(e2)
    transmittance = mi.Spectrum(1.0)
    sampling = mi.Float(1.0)
    end = dr.zeros(mi.SurfaceInteraction3f)
    landed = mi.Bool(False)
    bent = mi.Bool(False)
    going = mi.Bool(active)
    crossed = mi.UInt32(0)
    aimed, aim, aim_dPa, aim_dPb = mi.Bool(False), mi.Point3f(0), mi.Vector3f(0), mi.Vector3f(0)
    medium = mi.MediumPtr(medium)
    ctx = mi.BSDFContext()
    while going:
        si = scene.ray_intersect(ray, mi.RayFlags.All | mi.RayFlags.dNSdUV, False, going)
        in_medium = going & (medium != None)  # noqa: E711 - Dr.Jit pointer comparison
        sigma_s, sigma_t = medium_coefficients(medium, ray.o, ray.wavelengths, in_medium)
        length = dr.select(si.is_valid(), si.t, dr.minimum(ray.maxt, 1e30))
        transmittance[in_medium] = transmittance * dr.exp(-sigma_t * length)
        sampling[in_medium] = sampling * escape_probability(sigma_s, length)

        hit_emitter = si.is_valid() & (si.shape.emitter() != None)  # noqa: E711
        landed_here = going & dr.select(to_surface, hit_emitter, ~si.is_valid())
        bsdf = si.bsdf(ray)
        rough = mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        ends = going & (landed_here | ~si.is_valid() | rough)
        facing = dr.dot(ray.d, target_normal)
        to_plane = dr.dot(target - ray.o, target_normal) / facing
        aimed[ends] = (facing < 0) & (to_plane > 0)
        aim[ends] = ray(to_plane)
        aim_dPa[ends] = transfer(dPa, dDa, ray.d, to_plane, target_normal)
        aim_dPb[ends] = transfer(dPb, dDb, ray.d, to_plane, target_normal)
        moved = going & si.is_valid()
        dPa[moved] = transfer(dPa, dDa, ray.d, si.t, si.n)
        dPb[moved] = transfer(dPb, dDb, ray.d, si.t, si.n)
        end[landed_here] = si
        landed |= landed_here
        going &= si.is_valid() & ~landed_here & ~rough
        bs, weight = bsdf.sample(ctx, si, REFRACT_SAMPLE, mi.Point2f(0.5), going)
        is_null = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)
        in_chain, reflects = chain_event(bs)
        going &= in_chain & (is_null | to_surface) & (crossed < max_interfaces)
        out = si.to_world(bs.wo)
        normal = si.sh_frame.n
        eta = dr.rcp(bs.eta)
        dDa[going] = direction_differential(ray.d, out, normal, dDa, normal_differential(si, dPa), eta, reflects)
        dDb[going] = direction_differential(ray.d, out, normal, dDb, normal_differential(si, dPb), eta, reflects)
        transmittance[going] = transmittance * weight * bs.pdf
        sampling[going] = sampling * bs.pdf
        bent |= going & ~is_null
        crossed[going] = crossed + 1
        medium[going & si.is_medium_transition()] = si.target_medium(out)
        next_ray = si.spawn_ray(out)
        next_ray.maxt = dr.select(to_surface, dr.inf, ray.maxt - si.t)
        ray[going] = next_ray
    return Chain(landed, end, transmittance, sampling, dPa, dPb, bent, aimed, aim, aim_dPa, aim_dPb)


@dr.syntax
def seed_direction(scene: Any, origin: Any, target: Any, target_normal: Any, max_interfaces: int,
                   active: Any) -> tuple[Any, Any]:
    """A seed for Newton's method traced from the emitter: y → x₀ refracted through the interfaces.

    The straight line x₀ → y often meets an interface beyond its critical angle (light
    leaving a juice at 45° must leave it steeper than that). Light *entering* a denser
    medium never reflects totally, so the chain is traced backwards from y towards x₀
    until it passes x₀, and the seed is the reverse of its last direction: for a flat
    interface that chain's parallel twin through x₀ refracts to a point near y.
    Deterministic in (x₀, y), as the integrator's MIS requires. Returns (seed, depth): depth
    is the distance from x₀ to the last interface the reverse chain crossed (to y if none),
    an estimate of how far the chain runs in x₀'s medium.
    """
    ray = mi.Ray3f(target + 1e-4 * dr.norm(origin.p - target) * target_normal, dr.normalize(origin.p - target))
    going = mi.Bool(active)
    crossed = mi.UInt32(0)
    ctx = mi.BSDFContext()
    while going:
        si = scene.ray_intersect(ray, mi.RayFlags.All, False, going)
        passes = dr.dot(origin.p - ray.o, ray.d)
        going &= si.is_valid() & (si.t < passes) & (crossed < max_interfaces)
        bsdf = si.bsdf(ray)
        going &= ~mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
        bs, _ = bsdf.sample(ctx, si, REFRACT_SAMPLE, mi.Point2f(0.5), going)
        in_chain, reflects = chain_event(bs)
        going &= in_chain & ~reflects  # the reverse chain stops at a total internal reflection
        crossed[going] = crossed + 1
        ray[going] = si.spawn_ray(si.to_world(bs.wo))
    return -ray.d, dr.norm(ray.o - origin.p)


def straight_depth(scene: Any, origin: Any, target: Any, active: Any) -> Any:
    """Distance from ``origin`` along the straight line to ``target`` before the first surface (at most the
    whole way): one preliminary ray, the cheap estimate of how far a chain runs in the origin's medium
    that decides whether its NEE is attempted, before the seed's reverse chain is traced."""
    direction = target - origin.p
    distance = dr.norm(direction)
    ray = origin.spawn_ray(direction / dr.maximum(distance, 1e-30))
    hit = scene.ray_intersect_preliminary(ray, False, active)
    return dr.minimum(hit.t, distance)


@dataclass
class Solution:
    """A converged chain from x₀ to a target point (per lane)."""

    found: Any       # Bool
    direction: Any   # Vector3f ω₀
    chain: Chain
    traces: Any      # UInt32: chains traced (1 where the seed lands, or where its chain misses the target's plane)


@dr.syntax
def solve_chain(scene: Any, origin: Any, seed: Any, target: Any, target_normal: Any, target_emitter: Any,
                medium: Any, to_surface: Any, max_distance: Any, max_interfaces: int, iterations: int,
                active: Any) -> Solution:
    """Find ω₀ whose chain from ``origin`` lands on ``target`` (on ``target_emitter``, surface
    normal ``target_normal``) by Newton's method from ``seed`` on where the chain meets the
    target's plane. Lanes without ``to_surface`` only trace ``seed`` (a straight connection).
    """
    distance = dr.norm(target - origin.p)
    direction = mi.Vector3f(seed)
    tolerance = RELATIVE_TOLERANCE * distance
    found = mi.Bool(False)
    iterate = mi.Bool(active)
    step = mi.UInt32(0)
    end = dr.zeros(mi.SurfaceInteraction3f)
    transmittance, sampling = mi.Spectrum(0.0), mi.Float(0.0)
    dPa, dPb, bent = mi.Vector3f(0), mi.Vector3f(0), mi.Bool(False)
    # Damped Newton: a step that loses the target plane or increases the residual is halved.
    base, move = mi.Vector3f(direction), mi.Vector3f(0)
    base_error = mi.Float(dr.inf)
    halvings = mi.UInt32(0)
    while iterate:
        chain = trace_chain(scene, origin, direction, medium, to_surface, max_distance, max_interfaces, iterate,
                            target, target_normal)
        end[iterate] = chain.end
        transmittance[iterate] = chain.transmittance
        sampling[iterate] = chain.sampling
        dPa[iterate] = chain.dPa
        dPb[iterate] = chain.dPb
        bent[iterate] = chain.bent
        right_emitter = chain.landed & (~to_surface | (chain.end.shape.emitter() == target_emitter))
        found |= iterate & right_emitter & (~to_surface | (dr.norm(target - chain.end.p) < tolerance))
        step += 1
        residual = target - chain.aim
        error = dr.norm(residual)
        better = chain.aimed & (error < base_error)
        # A step is halved only after an advance: a first trace that misses the target's plane has no step to
        # halve, and retrying it would trace the same chain again (it did, four times, in 8 % of the juice's solves).
        iterate &= to_surface & ~found & (step <= iterations) & (better | ((halvings < MAX_HALVINGS)
                                                                             & dr.isfinite(base_error)))
        retreat = iterate & ~better
        move[retreat] = 0.5 * move
        halvings[retreat] = halvings + 1
        direction[retreat] = dr.normalize(base + move)

        advance = iterate & better
        t1, t2 = mi.coordinate_system(target_normal)
        j11, j12 = dr.dot(chain.aim_dPa, t1), dr.dot(chain.aim_dPb, t1)
        j21, j22 = dr.dot(chain.aim_dPa, t2), dr.dot(chain.aim_dPb, t2)
        r1, r2 = dr.dot(residual, t1), dr.dot(residual, t2)
        inv = dr.rcp(j11 * j22 - j12 * j21)
        da, db = (j22 * r1 - j12 * r2) * inv, (j11 * r2 - j21 * r1) * inv
        shrink = dr.minimum(1.0, MAX_STEP * dr.rsqrt(dr.maximum(da * da + db * db, 1e-30)))
        e1, e2 = mi.coordinate_system(direction)
        base[advance] = direction
        base_error[advance] = error
        move[advance] = shrink * (da * e1 + db * e2)
        halvings[advance] = 0
        direction[advance] = dr.normalize(direction + move)
        iterate &= dr.isfinite(direction.x)
    return Solution(found, direction, Chain(found, end, transmittance, sampling, dPa, dPb, bent,
                                            found, target, dPa, dPb), step)
