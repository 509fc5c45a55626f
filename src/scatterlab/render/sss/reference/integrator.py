"""``sss_reference``: a progressive path tracer for translucent objects with a BSSRDF boundary.

At a translucent object (a shape with the ``bssrdf`` BSDF, :mod:`~scatterlab.render.sss.material`) the path chooses
reflection with the Fresnel reflectance F(ωₒ) as probability (the thesis' reference note) and
continues specularly; otherwise the estimator (:mod:`~scatterlab.render.sss.reference.estimators`) picks points of incidence
xᵢ, adds the light samples' share of L_r(xₒ, ωₒ), and the path continues from one xᵢ in a
cosine-distributed direction weighted by S_d F_t π / pdf(xᵢ), so light that reaches xᵢ after
bounces (off the floor, say) enters the object too — the transmitted F_t(ωₒ) is the
roulette's complement, so no weight changes. Everywhere else it is a unidirectional path
tracer with next-event estimation and multiple importance sampling (as Mitsuba's ``path``).
Light leaving the object reaches the rest of the scene when a path from there hits it.

Any number of translucent shapes, each a closed object with its own medium and model (from
its BSDF); light enters and leaves the same shape. Each shape's estimator runs in the kernel
for every path vertex (masked), so the cost grows with their number.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.errors import ScatterLabError
from scatterlab.render.integrators.properties import path_depths
from scatterlab.render.sss import ESTIMATORS, INTEGRATOR_PLUGIN
from scatterlab.render.sss.reference.estimators import DEFAULT_SURFACE_SAMPLES, make_estimator
from scatterlab.render.sss.material import BSSRDFMaterial
from scatterlab.render.sss.sampling import power_heuristic


def translucent_shapes(scene: Any) -> list:
    """The scene's shapes with a ``bssrdf`` BSDF (each a closed object of its own)."""
    return [shape for shape in scene.shapes() if isinstance(shape.bsdf(), BSSRDFMaterial)]


class SSSReference(mi.SamplingIntegrator):
    """Path tracing with a diffusion BSSRDF at every shape whose BSDF is ``bssrdf``.

    A path that meets a translucent boundary ends there with the estimator's estimate of the
    light leaving it (points of incidence on the same shape, the library model between them)
    and continues from the point of incidence, so light from the floor enters the object.

    .. pluginparameters::

     * - estimator
       - |string|
       - ``probe`` (default), ``camera`` or ``thesis`` (:data:`scatterlab.render.sss.ESTIMATORS`)
     * - max_depth
       - |int|
       - Longest path in surface bounces; −1: none (default 16)
     * - rr_depth
       - |int|
       - Depth at which Russian roulette starts (default 5)
     * - surface_samples
       - |int|
       - Stored surface samples per pass, thesis estimator (default 64)
     * - inclusion
       - |bool|
       - Thesis estimator's probabilistic inclusion (default true)
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        self.estimator_name = str(props.get("estimator", ESTIMATORS[0]))
        self.max_depth, self.rr_depth, _ = path_depths(props, INTEGRATOR_PLUGIN, max_depth=16)  # roulette ≤ 0.95: no cap
        self.surface_samples = int(props.get("surface_samples", DEFAULT_SURFACE_SAMPLES))
        self.inclusion = bool(props.get("inclusion", True))
        if self.estimator_name not in ESTIMATORS:
            raise ScatterLabError(f"unknown BSSRDF estimator {self.estimator_name!r}; choose one of "
                                  f"{', '.join(ESTIMATORS)}")
        if self.surface_samples < 1:
            raise ScatterLabError("sss_reference: surface_samples must be ≥ 1")
        self._estimators: dict[int, Any] = {}
        self._objects: list = []  # (shape, estimator) of the scene being rendered

    def render(self, scene: Any, sensor: Any = 0, seed: Any = 0, spp: int = 0, develop: bool = True,
               evaluate: bool = True) -> Any:
        if isinstance(sensor, int):  # resolve here: the C++ overload would call this override again
            sensor = scene.sensors()[sensor]
        self._prepare(scene, int(seed if isinstance(seed, int) else seed[0]))
        return super().render(scene, sensor, seed, spp, develop, evaluate)

    def _prepare(self, scene: Any, seed: int) -> None:
        """Find the translucent shapes, build (once per shape) their estimators, run the pass's phase one."""
        self._objects = []
        for shape in translucent_shapes(scene):
            # keyed by the shape's id: the cached estimator holds the shape, so the id cannot be reused
            if id(shape) not in self._estimators:
                material = shape.bsdf()
                box = shape.bbox()
                options = ({"surface_samples": self.surface_samples, "inclusion": self.inclusion}
                           if self.estimator_name == "thesis" else {})
                self._estimators[id(shape)] = make_estimator(self.estimator_name, material.field, material.model,
                                                             shape, float(dr.norm(box.max - box.min)), **options)
            estimator = self._estimators[id(shape)]
            estimator.prepare(scene, seed)
            self._objects.append((shape, estimator))

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> tuple:
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        L = mi.Spectrum(0.0)
        beta = mi.Spectrum(1.0)
        depth = mi.UInt32(0)
        prev_si = dr.zeros(mi.Interaction3f)
        prev_pdf = mi.Float(1.0)
        prev_delta = mi.Bool(True)
        ctx = mi.BSDFContext()

        while active:
            si = scene.ray_intersect(ray, mi.RayFlags.All, depth == 0, active)

            # ---- emission reached by path sampling, MIS against NEE
            ds = mi.DirectionSample3f(scene, si, prev_si)
            emitter_pdf = scene.pdf_emitter_direction(prev_si, ds, ~prev_delta)
            L += beta * power_heuristic(prev_pdf, emitter_pdf) * ds.emitter.eval(si, active & (prev_pdf > 0))
            active &= si.is_valid() & (depth + 1 < self.max_depth)

            # ---- the translucent boundary: Fresnel roulette between reflection and the BSSRDF
            hits, translucent, eta = self._boundary(si, active)
            cos_out = mi.Frame3f.cos_theta(si.wi)
            reflectance = mi.fresnel(cos_out, eta)[0]
            reflects = translucent & (sampler.next_1d(translucent) < reflectance) & (cos_out > 0)
            enters = translucent & ~reflects & (cos_out > 0)
            direct, (entry, entry_direction, entry_weight, entry_pdf, continues) = self._subsurface(
                scene, sampler, si, ray.o, hits, enters)
            L += beta * direct

            # ---- ordinary surfaces: next-event estimation and BSDF sampling
            ordinary = active & ~translucent
            bsdf = si.bsdf(ray)
            nee = ordinary & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            ds, emitter_weight = scene.sample_emitter_direction(si, sampler.next_2d(nee), True, nee)
            wo = si.to_local(ds.d)
            bsdf_value, bsdf_pdf = bsdf.eval_pdf(ctx, si, wo, nee)
            weight = dr.select(ds.delta, 1.0, power_heuristic(ds.pdf, bsdf_pdf))
            L += dr.select(nee & (ds.pdf > 0), beta * weight * bsdf_value * emitter_weight, 0.0)
            bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(ordinary), sampler.next_2d(ordinary), ordinary)
            ordinary &= bs.pdf > 0

            # ---- next ray: reflected, BSDF-sampled, or on from the point of incidence xᵢ
            direction = dr.select(reflects, si.to_world(mi.reflect(si.wi)), si.to_world(bs.wo))
            ray = si.spawn_ray(direction)
            beta[ordinary] = beta * bsdf_weight
            prev_si = mi.Interaction3f(si)
            prev_pdf = dr.select(reflects, 1.0, bs.pdf)
            prev_delta = reflects | mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            continues &= enters
            ray[continues] = entry.spawn_ray(entry_direction)
            beta[continues] = beta * entry_weight
            prev_si[continues] = entry
            prev_pdf[continues] = entry_pdf
            prev_delta &= ~continues
            depth[reflects | ordinary | continues] = depth + 1
            active = (reflects | ordinary | continues) & dr.any(beta != 0.0)

            # ---- Russian roulette on the throughput
            survive = dr.minimum(dr.max(beta), 0.95)
            roulette = active & (depth >= self.rr_depth)
            active &= ~roulette | (sampler.next_1d(roulette) < survive)
            beta[roulette] = beta / survive

        return L, mi.Bool(True), []

    def _boundary(self, si: Any, active: Any) -> tuple[list, Any, Any]:
        """(per translucent object: hit it, hit any of them, the hit one's relative index η; 1 elsewhere)."""
        hits = [active & (si.shape == mi.ShapePtr(shape)) for shape, _ in self._objects]
        translucent, eta = mi.Bool(False), mi.Float(1.0)
        for here, (_, estimator) in zip(hits, self._objects):
            translucent |= here
            eta[here] = estimator.eta
        return hits, translucent, eta

    def _subsurface(self, scene: Any, sampler: Any, si: Any, viewer: Any, hits: list, active: Any) -> tuple:
        """(direct L_r, continuation) from the estimator of the object the path entered (where ``active``)."""
        direct = mi.Spectrum(0.0)
        entry, direction = dr.zeros(mi.Interaction3f), mi.Vector3f(0.0, 0.0, 1.0)
        weight, pdf, valid = mi.Spectrum(0.0), mi.Float(0.0), mi.Bool(False)
        for hit, (_, estimator) in zip(hits, self._objects):
            here = active & hit
            light, (point, out, factor, density, ok) = estimator.estimate(scene, sampler, si, viewer, here)
            direct += dr.select(here, light, 0.0)
            entry[here] = point
            direction[here] = out
            weight[here] = factor
            pdf[here] = density
            valid |= here & ok
        return direct, (entry, direction, weight, pdf, valid)

    def to_string(self) -> str:
        return f"SSSReference[estimator={self.estimator_name}, max_depth={self.max_depth}]"
