"""``volpath_mnee``: a volumetric path tracer with next-event estimation through refraction chains.

Stock volumetric path tracers cannot light a medium vertex behind glass by next-event
estimation: the shadow ray stops at the smooth dielectric, so the juice in a glass is lit
only by paths that happen to hit the light. This integrator connects every medium
vertex and every rough surface vertex to the emitters *through* up to
``max_interfaces`` smooth dielectric or null interfaces (the juice/air surface, the
juice/glass/air wall, the floor seen through the glass): it samples a point y on an area
emitter as usual, then solves for the chain x₀ → y (refracting, or reflecting where total
internal reflection leaves no choice) with Newton's method
(:mod:`scatterlab.render.integrators.chains`, the shooting form of manifold next-event
estimation, Hanika et al. 2015), with Fresnel transmittance, the 1/η² radiance factors
and the homogeneous media's transmittance on the way. Design note:
``docs/notes/manifold-nee.md``.

**Unbiased MIS.** Each light path ending in a refraction chain can come from two
strategies: path sampling (phase function / BSDF, free flights, lobe choices) and chain
NEE. Both are weighted by the balance heuristic with densities in solid angle at x₀:
p_path = p_dir(ω₀) · Π P(no scattering) · Π P(refraction lobe), and
p_nee = q · p_A(y) · ∣det ∂y/∂ω₀∣ · 1[solver(x₀, y) finds this chain], q the
probability that NEE is attempted (Russian roulette, below). The indicator is
evaluated exactly — the solver is deterministic given (x₀, y), and a path-sampled chain
that reaches an emitter re-runs it — so Newton failures, missed solutions and multiple
chains only cost variance, never bias. The MIS denominator p_nee + p_path also keeps
near-caustic connections (∣det∣ → 0) bounded.

Free-flight distances are sampled from the scattering coefficient of one colour channel
chosen per path, with absorption as a weight, and the path is weighted by the mean of
all channels' path densities (hero-channel spectral MIS, Miller et al. 2019 §5): a clear
absorbing glass never terminates a path and chromatic media do not blow up the
variance of their clearest channel.

Limits: homogeneous media only (checked when the scene is first rendered); chains
through area emitters on rectangles, disks and meshes (whose positions are sampled by
area); point, directional and environment emitters get ordinary NEE, through null
interfaces only; the sensor must be outside any medium; RGB variants.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.errors import ScatterLabError
from scatterlab.render.integrators.properties import RR_WEIGHT, path_depths
from scatterlab.render.integrators.roulette import play, survival
from scatterlab.render.integrators.chains import (chain_event, direction_differential, escape_probability,
                                                   landing_jacobian, medium_coefficients, normal_differential,
                                                   seed_direction, solve_chain, straight_depth, transfer)

#: Two directions closer than this (1 − cos) are the same chain (≈ 4.5 mrad; distinct
#: solutions differ by tens of degrees, Newton's tolerance moves ω₀ by ≈ 1 mrad).
SAME_DIRECTION = 1e-5


def _channel(spectrum: Any, index: Any) -> Any:
    """Entry ``index`` of a Spectrum (an RGB channel, or a wavelength sample in spectral variants)."""
    value = mi.Float(spectrum[0])
    for i in range(1, dr.size_v(mi.Spectrum)):
        value[index == i] = spectrum[i]
    return value


#: Chain NEE from a vertex is attempted with probability q = q_phase · q_depth (Russian
#: roulette on vertices facing away from the light or deep in their medium, decided in two
#: stages before any chain is traced, so that the seed's reverse chain and Newton's solve run
#: only for survivors): q_phase = min(1, 4π p_phase(x₀ → y) / nee_threshold) along the straight
#: line (1 at surfaces), q_depth = min(1, exp(−σt,min · depth) / DEPTH_THRESHOLD) with depth the
#: straight line's run to its first surface (one preliminary ray, :func:`straight_depth`), in the
#: medium's clearest channel. Both are deterministic in (x₀, y), and the MIS weights include q,
#: so the estimator stays unbiased.
NEE_CONTRIBUTION_THRESHOLD = 1.0  # default of the integrator's ``nee_threshold``
DEPTH_THRESHOLD = 0.1


def _phase_probability(phase_ctx: Any, medium: Any, ref: Any, wi: Any, at_medium_vertex: Any, target: Any,
                       active: Any, threshold: float) -> Any:
    """q_phase of the attempt from ``ref`` towards ``target``."""
    mei = dr.zeros(mi.MediumInteraction3f)
    mei.p, mei.wi, mei.sh_frame, mei.medium = ref.p, wi, mi.Frame3f(wi), medium
    in_medium = active & at_medium_vertex & (medium != None)  # noqa: E711 - Dr.Jit pointer comparison
    _, phase_pdf = medium.phase_function().eval_pdf(phase_ctx, mei, dr.normalize(target - ref.p), in_medium)
    return dr.select(at_medium_vertex, dr.minimum(1.0, 4.0 * dr.pi * phase_pdf / threshold), 1.0)


def _depth_probability(medium: Any, ref: Any, depth: Any, active: Any) -> Any:
    """q_depth of the attempt from ``ref`` whose straight line runs ``depth`` through the vertex's medium."""
    _, sigma_t = medium_coefficients(medium, ref.p, ref.wavelengths, active & (medium != None))  # noqa: E711
    return dr.minimum(1.0, dr.exp(-dr.min(sigma_t) * depth) / DEPTH_THRESHOLD)


def _free_flight(sampler: Any, medium: Any, ray: Any, si: Any, channel: Any, active: Any) -> tuple:
    """Sample the next event along ``ray`` in a homogeneous medium from the hero channel's σs.

    Returns (scatters, t, σs, σt, throughput factor, density ratios, escape probability):
    the throughput factor is the path's f/p for the hero channel, the ratios each
    channel's density over the hero's (hero-channel spectral MIS, Miller et al. 2019 §5).
    """
    in_medium = active & (medium != None)  # noqa: E711 - Dr.Jit pointer comparison
    sigma_s, sigma_t = medium_coefficients(medium, ray.o, ray.wavelengths, in_medium)
    sigma_hero = _channel(sigma_s, channel)
    u = sampler.next_1d(in_medium)
    t_scatter = dr.select(sigma_hero > 0, -dr.log(dr.maximum(1.0 - u, 1e-30)) / sigma_hero, dr.inf)
    scatters = in_medium & (t_scatter < si.t)
    t = dr.select(scatters, t_scatter, dr.minimum(si.t, 1e30))
    densities = dr.exp(-sigma_s * t) * dr.select(scatters, sigma_s, 1.0)
    density_hero = _channel(densities, channel)
    factor = dr.select(in_medium, dr.exp(-sigma_t * t) * dr.select(scatters, sigma_s, 1.0) / density_hero, 1.0)
    ratios = dr.select(in_medium, densities / density_hero, 1.0)
    escape = dr.select(in_medium & ~scatters, escape_probability(sigma_s, t), 1.0)
    return scatters, t, sigma_s, sigma_t, factor, ratios, escape


def _medium_interaction(ray: Any, t: Any, medium: Any, sigma_s: Any, sigma_t: Any) -> Any:
    mei = dr.zeros(mi.MediumInteraction3f)
    mei.t, mei.p, mei.wi = t, ray(t), -ray.d
    mei.sh_frame = mi.Frame3f(mei.wi)
    mei.time, mei.wavelengths, mei.medium = ray.time, ray.wavelengths, medium
    mei.sigma_s, mei.sigma_t = sigma_s, sigma_t
    return mei


def _area_density(scene: Any, ref: Any, si: Any, active: Any) -> Any:
    """p_A(y): density per unit emitter area of NEE choosing the point ``si`` from ``ref``."""
    ds = mi.DirectionSample3f(scene, si, ref)
    solid_angle = scene.pdf_emitter_direction(ref, ds, active)
    return solid_angle * dr.abs(dr.dot(ds.d, ds.n)) / dr.square(ds.dist)


class VolpathMNEE(mi.SamplingIntegrator):
    """Volumetric path tracing with manifold next-event estimation through smooth interfaces.

    From every medium scattering vertex and rough surface vertex, a point on an area light is
    sampled and the chain of refractions reaching it solved by Newton's method on the leaving
    direction (Hanika et al. 2015, shooting form after Walter et al. 2009); path sampling and
    chain NEE are combined by the balance heuristic. Homogeneous media, RGB variants.

    .. pluginparameters::

     * - max_depth
       - |int|
       - Longest path; −1: none (default 256, parsed by :func:`~scatterlab.render.integrators.properties.path_depths`)
     * - rr_depth
       - |int|
       - Depth at which Russian roulette starts (default 5)
     * - rr_weight
       - |float|
       - Roulette plays only below this weight, surviving with weight/rr_weight, in (0, 1] (default 0.5; 1: pbrt's and Mitsuba's rule)
     * - rr_cap_depth
       - |int|
       - Segments after which roulette survives with ≤ 0.95, so that every path ends, unbiased (default 65536, :mod:`~scatterlab.render.integrators.roulette`)
     * - max_interfaces
       - |int|
       - Refractions per chain, 0–16 (default 4)
     * - newton_iterations
       - |int|
       - Newton steps per chain (default 5)
     * - nee_threshold
       - |float|
       - NEE attempted with probability min(1, 4π p/threshold) (default 1)
     * - nee
       - |bool|
       - Chain NEE on (default); off: path sampling alone, unbiased too (a check, and the profile's walk-only pass)

    ``mi.load_dict({"type": "volpath_mnee", "max_depth": -1})`` after
    :func:`scatterlab.render.plugins.register`.
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        self.max_depth, self.rr_depth, self.cap_depth = path_depths(props, "volpath_mnee", max_depth=256)
        self.max_interfaces = int(props.get("max_interfaces", 4))
        self.newton_iterations = int(props.get("newton_iterations", 5))
        self.threshold = float(props.get("nee_threshold", NEE_CONTRIBUTION_THRESHOLD))
        self.rr_weight = float(props.get("rr_weight", RR_WEIGHT))
        self.nee = bool(props.get("nee", True))
        if (not 0 <= self.max_interfaces <= 16
                or self.newton_iterations < 0 or not self.threshold > 0 or not 0 < self.rr_weight <= 1):
            raise ScatterLabError("volpath_mnee: max_interfaces must be in [0, 16], newton_iterations ≥ 0, "
                                  "nee_threshold > 0 and rr_weight in (0, 1]")
        self._checked: set[int] = set()

    def _check_scene(self, scene: Any) -> None:
        if id(scene) in self._checked:
            return
        for shape in scene.shapes():
            for medium in (shape.interior_medium(), shape.exterior_medium()):
                if medium is not None and not medium.is_homogeneous():
                    raise ScatterLabError(f"volpath_mnee supports homogeneous media only; shape {shape.id()!r} "
                                          "bounds a heterogeneous medium (use volpathmis)")
        self._checked.add(id(scene))

    def _emission_weight(self, scene: Any, phase_ctx: Any, si: Any, emitter: Any, emitting: Any, chain: Any,
                         x0: Any, x0_wi: Any, x0_in_medium: Any, w0: Any, medium0: Any, p_path: Any,
                         dPa: Any, dPb: Any, bent: Any) -> Any:
        """MIS weight of emission reached by path sampling, against chain NEE from x₀ (1 without NEE: decided
        while tracing, so that the kernel then holds no chain code)."""
        if not self.nee:
            return mi.Float(1.0)
        area_hit = emitting & si.is_valid()
        p_area = _area_density(scene, x0, si, area_hit & chain)
        check = area_hit & chain & (p_area > 0)
        p_nee = self._chain_density(scene, phase_ctx, si, emitter, check, x0, x0_wi, x0_in_medium, w0, medium0,
                                    p_area, dPa, dPb)
        environment_hit = emitting & ~si.is_valid() & chain & ~bent
        ds_env = mi.DirectionSample3f(scene, si, x0)
        p_nee[environment_hit] = scene.pdf_emitter_direction(x0, ds_env, environment_hit)
        weight = dr.select(chain, p_path / (p_path + p_nee), 1.0)
        return dr.select(dr.isfinite(weight), weight, 0.0)

    @dr.syntax
    def _chain_density(self, scene: Any, phase_ctx: Any, si: Any, emitter: Any, check: Any, x0: Any, x0_wi: Any,
                       x0_in_medium: Any, w0: Any, medium0: Any, p_area: Any, dPa: Any, dPb: Any) -> Any:
        """p_nee of the emitter point ``si`` reached from x₀ through a chain: the chain is solved again, and
        counts only if NEE would have found this one. In a symbolic conditional, which packets without such a
        lane (a few per cent of the lanes reach a light through a chain) skip."""
        p_nee = mi.Float(0.0)
        if check:
            depth = straight_depth(scene, x0, si.p, check)
            attempted = (_phase_probability(phase_ctx, medium0, x0, x0_wi, x0_in_medium, si.p, check,
                                            self.threshold) * _depth_probability(medium0, x0, depth, check))
            seed, _ = seed_direction(scene, x0, si.p, si.n, self.max_interfaces, check)
            verify = solve_chain(scene, x0, seed, si.p, si.n, emitter, medium0, mi.Bool(True), mi.Float(dr.inf),
                                 self.max_interfaces, self.newton_iterations, check)
            same = check & verify.found & (dr.dot(verify.direction, w0) > 1.0 - SAME_DIRECTION)
            p_nee = dr.select(same, attempted * p_area * landing_jacobian(dPa, dPb, si.n), 0.0)
        return p_nee

    def _next_event(self, scene: Any, sampler: Any, ctx: Any, phase_ctx: Any, mei: Any, si: Any, bsdf: Any,
                    scatter: Any, rough: Any, medium: Any, vertex: Any) -> tuple[Any, Any]:
        """(contribution / throughput, connected) of chain NEE from a medium or rough surface vertex; nothing
        without NEE. The emitter sample and the phase stage run here, masked. All three random numbers are
        drawn for every ``vertex``, whatever the roulette stages decide: a stage's decision can flip with float
        rounding (math functions round differently at AVX2 and AVX-512 widths), and a draw that depended on it
        would shift the rest of the path's random stream — a different walk from then on, which made 30 of a
        16×12 juice's 576 values differ by up to 11 % between the two widths."""
        if not self.nee:
            return mi.Spectrum(0.0), mi.Bool(False)
        ref = dr.zeros(mi.Interaction3f)
        ref[scatter] = mei
        ref[rough] = si
        ds, emitter_weight = scene.sample_emitter_direction(ref, sampler.next_2d(vertex), False, vertex)
        attempt = vertex & (ds.pdf > 0)  # a new mask: the caller's stays as it was
        to_surface = mi.has_flag(ds.emitter.flags(), mi.EmitterFlags.Surface) & ~ds.delta
        vertex_medium = mi.MediumPtr(medium)
        vertex_medium[rough & si.is_medium_transition()] = si.target_medium(ds.d)
        phase_stage = dr.select(to_surface, _phase_probability(phase_ctx, vertex_medium, ref, mei.wi, scatter, ds.p,
                                                               attempt, self.threshold), 1.0)
        u_phase, u_depth = sampler.next_1d(vertex), sampler.next_1d(vertex)
        attempt = attempt & (u_phase < phase_stage)
        return self._connect(scene, ctx, phase_ctx, mei, si, bsdf, scatter, rough, ref, ds, emitter_weight,
                             to_surface, vertex_medium, phase_stage, attempt, u_depth)

    @dr.syntax
    def _connect(self, scene: Any, ctx: Any, phase_ctx: Any, mei: Any, si: Any, bsdf: Any, scatter: Any,
                 rough: Any, ref: Any, ds: Any, emitter_weight: Any, to_surface: Any, vertex_medium: Any,
                 phase_stage: Any, attempt: Any, u_depth: Any) -> tuple[Any, Any]:
        """Chain NEE past the phase stage in two symbolic conditionals: the depth stage's straight ray only in
        packets holding an attempt, the seed and Newton's solve only in packets where one survived it.
        Dr.Jit's LLVM backend skips a conditional's body in a packet with no active lane, where masked code
        runs in every packet: whole milk 1.23× faster a pass (its deep vertices rarely attempt), the juice
        1.07× (a third of its vertices attempt, so nearly every packet has one)."""
        contribution, connected = mi.Spectrum(0.0), mi.Bool(False)
        if attempt:
            # the depth stage before the seed: one straight ray decides, and only survivors trace the reverse chain
            depth = straight_depth(scene, ref, ds.p, attempt & to_surface)
            depth_stage = dr.select(to_surface, _depth_probability(vertex_medium, ref, depth, attempt), 1.0)
            attempt &= u_depth < depth_stage
            if attempt:
                seed, _ = seed_direction(scene, ref, ds.p, ds.n, self.max_interfaces, attempt & to_surface)
                attempted = phase_stage * depth_stage
                solution = solve_chain(scene, ref, dr.select(to_surface, seed, ds.d), ds.p, ds.n, ds.emitter,
                                       vertex_medium, to_surface, ds.dist * (1 - 1e-4), self.max_interfaces,
                                       self.newton_iterations, attempt)
                omega, lands = solution.direction, solution.chain
                phase_value, phase_pdf = mei.medium.phase_function().eval_pdf(phase_ctx, mei, omega,
                                                                              attempt & scatter)
                bsdf_value, bsdf_pdf = bsdf.eval_pdf(ctx, si, si.to_local(omega), attempt & rough)
                f = dr.select(scatter, mi.Spectrum(phase_value), bsdf_value)
                p_sampled = dr.select(scatter, phase_pdf, bsdf_pdf) * lands.sampling
                same_side = scatter | (dr.dot(omega, si.n) * dr.dot(ds.d, si.n) > 0)
                connected = attempt & solution.found & same_side
                p_light = _area_density(scene, ref, lands.end, connected & to_surface) * landing_jacobian(
                    lands.dPa, lands.dPb, lands.end.n)
                surface_light = lands.end.emitter(scene).eval(lands.end, connected & to_surface)
                through_chain = f * lands.transmittance * surface_light / (attempted * p_light + p_sampled)
                direct = f * lands.transmittance * emitter_weight * dr.select(ds.delta, 1.0,
                                                                              ds.pdf / (ds.pdf + p_sampled))
                value = dr.select(to_surface, through_chain, direct)
                contribution = dr.select(connected & dr.all(dr.isfinite(value)), value, 0.0)
        return contribution, connected

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> tuple:
        self._check_scene(scene)
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        L = mi.Spectrum(0.0)
        # Throughput over the hero channel's path density, and every channel's density over it:
        # the path's weight is throughput / mean(density) = hero / mean(ratios).
        hero = mi.Spectrum(1.0)
        ratios = mi.Spectrum(1.0)
        channels = dr.size_v(mi.Spectrum)  # 3 RGB channels, or the spectral variants' wavelength samples
        channel = mi.UInt32(dr.minimum(dr.floor(sampler.next_1d(active) * channels), channels - 1))
        eta_product = mi.Float(1.0)
        depth = mi.UInt32(0)
        segments = mi.UInt32(0)  # every ray segment, null crossings too: what the termination cap counts
        medium = dr.zeros(mi.MediumPtr) if medium is None else mi.MediumPtr(medium)
        # The chain the path is on since its last rough vertex x₀, for the MIS weights.
        chain = mi.Bool(False)
        x0 = dr.zeros(mi.Interaction3f)
        x0_wi = mi.Vector3f(0.0)
        x0_in_medium = mi.Bool(False)
        w0 = mi.Vector3f(0.0)
        medium0 = dr.zeros(mi.MediumPtr)
        p_path = mi.Float(1.0)
        dPa, dDa, dPb, dDb = mi.Vector3f(0), mi.Vector3f(0), mi.Vector3f(0), mi.Vector3f(0)
        bent = mi.Bool(False)
        crossed = mi.UInt32(0)
        ctx = mi.BSDFContext()
        phase_ctx = mi.PhaseFunctionContext(sampler)

        while active:
            si = scene.ray_intersect(ray, mi.RayFlags.All | mi.RayFlags.dNSdUV, False, active)
            scatter, t, sigma_s, sigma_t, factor, ratio, escape = _free_flight(sampler, medium, ray, si, channel,
                                                                               active)
            hero *= factor
            ratios *= ratio
            p_path *= escape
            beta = hero / dr.mean(ratios)
            moved = active & ~scatter & chain & si.is_valid()
            dPa[moved] = transfer(dPa, dDa, ray.d, si.t, si.n)
            dPb[moved] = transfer(dPb, dDb, ray.d, si.t, si.n)
            mei = _medium_interaction(ray, t, medium, sigma_s, sigma_t)

            # ---- emission reached by path sampling
            surface = active & ~scatter
            emitter = si.emitter(scene)
            emitting = surface & (emitter != None)  # noqa: E711 - Dr.Jit pointer comparison
            weight = self._emission_weight(scene, phase_ctx, si, emitter, emitting, chain, x0, x0_wi, x0_in_medium,
                                           w0, medium0, p_path, dPa, dPb, bent)
            L[emitting] = L + beta * emitter.eval(si, emitting) * weight

            # ---- next-event estimation through chains, from medium and rough surface vertices
            surface &= si.is_valid()
            bsdf = si.bsdf(ray)
            rough = surface & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            vertex = (scatter | rough) & (depth + 1 < self.max_depth)
            contribution, connected = self._next_event(scene, sampler, ctx, phase_ctx, mei, si, bsdf, scatter, rough,
                                                       medium, vertex)
            L[connected] = L + beta * contribution

            # ---- phase-function and BSDF sampling
            phase = mei.medium.phase_function()
            phase_sample, phase_weight, phase_pdf = phase.sample(phase_ctx, mei, sampler.next_1d(scatter),
                                                                 sampler.next_2d(scatter), scatter)
            scatter &= phase_pdf > 0
            hero[scatter] = hero * phase_weight
            depth[scatter] = depth + 1
            bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(surface), sampler.next_2d(surface), surface)
            surface &= bs.pdf > 0
            out = si.to_world(bs.wo)
            hero[surface] = hero * bsdf_weight
            eta_product[surface] = eta_product * bs.eta
            is_null = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)
            depth[surface & ~is_null] = depth + 1

            # ---- chain bookkeeping: continue through chain events, restart at rough vertices
            in_chain, reflects = chain_event(bs)
            continues = surface & chain & ~rough & (crossed < self.max_interfaces) & in_chain
            normal = si.sh_frame.n
            eta = dr.rcp(bs.eta)
            dDa[continues] = direction_differential(ray.d, out, normal, dDa, normal_differential(si, dPa), eta, reflects)
            dDb[continues] = direction_differential(ray.d, out, normal, dDb, normal_differential(si, dPb), eta, reflects)
            p_path[continues] = p_path * bs.pdf
            bent |= continues & ~is_null
            crossed[continues] = crossed + 1
            chain &= ~surface | continues
            starts = scatter | (rough & surface & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Smooth))
            new_direction = dr.select(scatter, phase_sample, out)
            chain |= starts
            x0[starts & scatter] = mei
            x0[starts & ~scatter] = si
            x0_wi[starts] = mei.wi
            x0_in_medium[starts] = scatter
            w0[starts] = new_direction
            p_path[starts] = dr.select(scatter, phase_pdf, bs.pdf)
            e1, e2 = mi.coordinate_system(new_direction)
            dPa[starts] = mi.Vector3f(0)
            dPb[starts] = mi.Vector3f(0)
            dDa[starts] = e1
            dDb[starts] = e2
            bent[starts] = False
            crossed[starts] = 0

            # ---- next ray, medium, termination
            ray[scatter | surface] = dr.select(scatter, mei.spawn_ray(phase_sample), si.spawn_ray(out))
            medium[surface & si.is_medium_transition()] = si.target_medium(out)
            medium0[starts] = medium
            beta = hero / dr.mean(ratios)
            active &= (scatter | surface) & (depth < self.max_depth) & dr.any(beta != 0.0) & dr.all(dr.isfinite(beta))
            # Roulette on the largest weight the path can still reach, max_c hero_c / ratio_c (≥ beta/3),
            # and never on a path that can still reach ≥ rr_weight: the MIS denominator mean(ratios) may
            # shrink later, and a capped survival probability (Mitsuba's 0.95) multiplies the weight
            # of a long walk by 1/0.95 per vertex — 10³ after the ~150 vertices of a dense juice.
            # Past rr_cap_depth segments survival is capped at 0.95 (roulette.py): a lossless trap ends.
            potential = dr.max(dr.select(ratios > 0, hero / ratios, 0.0))
            segments += 1
            active, boost = play(sampler, survival(potential * dr.square(eta_product) / self.rr_weight, depth,
                                                   segments, self.rr_depth, self.cap_depth), active)
            hero *= boost

        return L, mi.Bool(True), []

    def to_string(self) -> str:
        return (f"VolpathMNEE[max_depth={self.max_depth}, rr_weight={self.rr_weight}, rr_cap_depth={self.cap_depth}, "
                f"max_interfaces={self.max_interfaces}, newton_iterations={self.newton_iterations}, "
                f"nee_threshold={self.threshold}, nee={self.nee}]")
