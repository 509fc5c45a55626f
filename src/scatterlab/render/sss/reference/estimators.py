"""Three Monte Carlo estimators of the light a BSSRDF carries to an exit point xₒ.

They estimate the same integral (:mod:`~scatterlab.render.sss.sampling`) and differ in how they choose the point
of incidence xᵢ:

* ``thesis`` — the thesis' unbiased reference (note "Unbiased BSSRDF rendering", Eq. 1):
  a fresh set of M points per pass, uniform by area on the object, each with one light sample
  and flux Φ = E/pdf(xᵢ); every exit point gathers all M with probabilistic inclusion
  exp(−σ̄tr r) and weight e^{σ̄tr r} (σ̄tr the mean over the bands).
* ``camera`` — camera-space importance sampling (Mertens et al. 2003; the thesis' note):
  a radius r ~ σtr e^{−σtr r} in xₒ's tangent plane, projected onto the object along the ray
  from the viewing point, with the Jacobian (nₒ·−d)/(nᵢ·−d) · d²/d_tan². Points the viewer
  cannot see are never chosen: unbiased for convex objects only.
* ``probe`` — probe rays (pbrt-v3, ``SeparableBSSRDF::Sample_Sp``): a band, one of three axes
  of xₒ's frame (normal ½, tangents ¼ each) and a radius from that band's σtr give a chord
  through the object's bounding sphere around xₒ; *every* hit along it contributes, weighted
  by the balance heuristic over 3 bands × 3 axes. Counting all hits (not one at random) makes
  the density of a hit exact, so the estimator is unbiased for any closed shape.

Each returns the light samples' share of L_r and a *continuation*: a point of incidence and a
cosine-distributed direction from which the integrator traces the rest of the incident light
(the thesis estimator continues from a point found by probe rays).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.render.backend import is_spectral
from scatterlab.render.sss.coefficients import MediumField
from scatterlab.render.sss.model import ModelEvaluator, Profile
from scatterlab.render.sss.sampling import (RadiusSampler, cosine_direction, fresnel_transmittance, incident_light,
                                             pick_channel, sampling_sigma, surface_point)

#: Probe-ray axes: the normal and the two tangents of xₒ's frame (pbrt-v3's probabilities).
AXIS_PROBABILITIES = (0.5, 0.25, 0.25)
#: A probe chord meets a closed surface an even number of times; more than this many hits
#: are ignored (a bias only for shapes folded more than four times across one chord).
MAX_PROBE_HITS = 8
DEFAULT_SURFACE_SAMPLES = 64
#: A probe ray continues past a hit by this fraction of the object's extent (two hits closer
#: than that along one chord count once: a set of chords of negligible measure).
CHORD_STEP = 1e-5


class Estimator:
    """The model, its Dr.Jit parameters and the radial sampler shared by the estimators."""

    def __init__(self, field: MediumField, model: str, shape: Any, extent_m: float) -> None:
        self.medium = field.representative  # per band: chooses the sampling radii
        self.eta = field.eta
        self.model = ModelEvaluator(field, model)
        self.shape = shape
        self.object_scene = mi.load_dict({"type": "scene", "object": shape})
        self.radius = RadiusSampler(sampling_sigma(self.medium, extent_m), extent_m)
        self.extent = float(extent_m)

    def prepare(self, scene: Any, seed: int) -> None:
        """Work done once per pass before the image kernel (only the thesis estimator has some)."""

    def estimate(self, scene: Any, sampler: Any, si: Any, viewer: Any, active: Any) -> tuple:
        """(direct, continuation) at the surface interaction ``si`` seen from ``viewer`` (the previous vertex).

        ``direct``: L_r from light samples at the points of incidence; ``continuation``: where
        the path goes on to gather the rest of the incident light, from :meth:`_continuation`.
        """
        raise NotImplementedError

    def _continuation(self, sampler: Any, profile: Profile, x: Any, n: Any, xo: Any, no: Any, wo: Any, density: Any,
                      count: Any, wavelengths: Any, active: Any) -> tuple:
        """(interaction at xᵢ, ω, path weight, pdf(ω), valid) of a cosine-distributed continuation from xᵢ.

        The path weight S_d F_t(ω) (n·ω) / (pdf(ω) pdf(xᵢ)) · count = S_d F_t π count / pdf(xᵢ), with
        ``count`` the points of incidence this one stands for (the probe's hits).
        """
        active = active & (density > 0)
        direction, pdf = cosine_direction(n, sampler.next_2d(active))
        transmittance = fresnel_transmittance(dr.dot(direction, n), self.eta)
        weight = profile(x, n, direction, xo, no, wo) * (transmittance * dr.pi * count / dr.select(active, density, 1.0))
        valid = active & (pdf > 0) & dr.all(dr.isfinite(weight)) & dr.any(weight > 0)
        return surface_point(x, n, wavelengths), direction, dr.select(valid, weight, 0.0), pdf, valid

    def _contribution(self, scene: Any, sampler: Any, profile: Profile, xi: Any, ni: Any, xo: Any, no: Any, wo: Any,
                      density: Any, wavelengths: Any, active: Any) -> Any:
        """S_d F_t L_i cos / (pdf(ωᵢ) pdf(xᵢ)) for one point of incidence of area density ``density``."""
        active = active & (density > 0)
        wi, irradiance = incident_light(scene, surface_point(xi, ni, wavelengths), self.eta, sampler.next_2d(active),
                                        active)
        value = profile(xi, ni, wi, xo, no, wo) * irradiance / dr.select(active, density, 1.0)
        return dr.select(active & dr.all(dr.isfinite(value)), value, 0.0)


class CameraEstimator(Estimator):
    """Mertens et al. 2003: tangent-plane radius sampling, projected from the viewing point."""

    def estimate(self, scene: Any, sampler: Any, si: Any, viewer: Any, active: Any) -> Any:
        xo, no, wo = si.p, si.sh_frame.n, si.to_world(si.wi)
        profile = self.model.at(si, active)
        frame = mi.Frame3f(no)
        channel, u = pick_channel(sampler.next_1d(active))
        r = self.radius.sample(channel, u)
        phi = dr.two_pi * sampler.next_1d(active)
        on_plane = xo + (frame.s * dr.cos(phi) + frame.t * dr.sin(phi)) * r
        d = dr.normalize(on_plane - viewer)
        hit = self.object_scene.ray_intersect(mi.Ray3f(viewer, d), active)
        active = active & hit.is_valid()
        ni = hit.sh_frame.n
        # |dA_tan/dA| = (nᵢ·−d) d_tan² / ((nₒ·−d) d²): equal solid angles seen from the viewer
        jacobian = (dr.abs(dr.dot(ni, d)) * dr.squared_norm(on_plane - viewer)
                    / dr.maximum(dr.abs(dr.dot(no, d)) * dr.square(hit.t), 1e-30))
        density = self.radius.planar_density(r) * jacobian
        return (self._contribution(scene, sampler, profile, hit.p, ni, xo, no, wo, density, si.wavelengths, active),
                self._continuation(sampler, profile, hit.p, ni, xo, no, wo, density, 1.0, si.wavelengths, active))


class ProbeEstimator(Estimator):
    """Probe rays along three axes, per-band radii, every hit weighted by the balance heuristic."""

    @dr.syntax
    def estimate(self, scene: Any, sampler: Any, si: Any, viewer: Any, active: Any, light: bool = True,
                 profile: Profile | None = None) -> Any:
        """As :meth:`Estimator.estimate`; ``light=False`` skips the light samples (continuation only), and a
        caller that has the exit point's ``profile`` already passes it."""
        xo, no, wo = si.p, si.sh_frame.n, si.to_world(si.wi)
        profile = self.model.at(si, active) if profile is None else profile
        frame = mi.Frame3f(no)
        u_axis = sampler.next_1d(active)
        normal_axis = u_axis < AXIS_PROBABILITIES[0]
        s_axis = ~normal_axis & (u_axis < AXIS_PROBABILITIES[0] + AXIS_PROBABILITIES[1])
        axis = dr.select(normal_axis, frame.n, dr.select(s_axis, frame.s, frame.t))
        first = dr.select(normal_axis, frame.s, dr.select(s_axis, frame.t, frame.n))
        second = dr.cross(axis, first)
        channel, u = pick_channel(sampler.next_1d(active))
        r = self.radius.sample(channel, u)
        phi = dr.two_pi * sampler.next_1d(active)
        half = dr.sqrt(dr.maximum(dr.square(self.extent) - dr.square(r), 0.0))
        start = xo + (first * dr.cos(phi) + second * dr.sin(phi)) * r + axis * half
        ray = mi.Ray3f(start, -axis)
        total = mi.Spectrum(0.0)
        hits = mi.UInt32(0)
        chosen_p, chosen_n, chosen_density = mi.Point3f(0.0), mi.Normal3f(0.0, 0.0, 1.0), mi.Float(0.0)
        searching = mi.Bool(active)
        while searching & (hits < MAX_PROBE_HITS):
            hit = self.object_scene.ray_intersect(ray, searching)
            searching &= hit.is_valid()
            density = self._density(hit.p, hit.sh_frame.n, xo, frame)
            total += self._light_at_hit(scene, sampler, profile, hit, xo, no, wo, density, si.wavelengths, searching,
                                        light)
            # one hit, uniform among those found (reservoir sampling), continues the path for all of them
            hits[searching] = hits + 1
            pick = searching & (sampler.next_1d(searching) * mi.Float(hits) < 1.0)
            chosen_p[pick] = hit.p
            chosen_n[pick] = hit.sh_frame.n
            chosen_density[pick] = density
            # continue along the chord itself: spawn_ray's offset along the normal would bend the
            # chord off the sampled line and bias grazing chords (their two hits lie close together)
            ray.o = ray(hit.t + CHORD_STEP * self.extent)
        continuation = self._continuation(sampler, profile, chosen_p, chosen_n, xo, no, wo, chosen_density, mi.Float(hits),
                                          si.wavelengths, mi.Bool(active) & (hits > 0))
        return total, continuation

    def _light_at_hit(self, scene: Any, sampler: Any, profile: Profile, hit: Any, xo: Any, no: Any, wo: Any,
                      density: Any, wavelengths: Any, active: Any, light: bool) -> Any:
        if not light:
            return mi.Spectrum(0.0)
        return self._contribution(scene, sampler, profile, hit.p, hit.sh_frame.n, xo, no, wo, density, wavelengths,
                                  active)

    def _density(self, x: Any, n: Any, xo: Any, frame: Any) -> Any:
        """Σ_axes P(axis) (1/3)Σ_c p_c(r_axis)/(2π r_axis) |n·axis|: the hit's area density."""
        offset = x - xo
        density = mi.Float(0.0)
        for probability, axis in zip(AXIS_PROBABILITIES, (frame.n, frame.s, frame.t)):
            along = dr.dot(offset, axis)
            projected = dr.sqrt(dr.maximum(dr.squared_norm(offset) - dr.square(along), 0.0))
            density += probability * self.radius.planar_density(projected) * dr.abs(dr.dot(n, axis))
        return density


class ThesisEstimator(ProbeEstimator):
    """Stored surface samples with probabilistic inclusion (thesis, unbiased reference note).

    The stored points carry the direct light; the path continues from a point found by the
    probe rays of the parent class (a uniform point, as the stored ones, gave the continuation
    unusably heavy tails).
    """

    def __init__(self, field: MediumField, model: str, shape: Any, extent_m: float, *,
                 surface_samples: int = DEFAULT_SURFACE_SAMPLES, inclusion: bool = True) -> None:
        if is_spectral():
            raise ScatterLabError("the thesis estimator stores its light samples before the paths choose their "
                                  "wavelengths: use the probe or camera estimator in a spectral variant")
        super().__init__(field, model, shape, extent_m)
        self.count = int(surface_samples)
        self.inclusion = bool(inclusion)
        self.inclusion_sigma = float(np.mean(np.asarray(self.medium.sigma_tr)))
        self._points = self._normals = self._directions = self._flux = None

    def prepare(self, scene: Any, seed: int) -> None:
        """Phase one: M points uniform by area (pdf 1/A), one light sample each, Φ = E·A."""
        index = dr.arange(mi.UInt32, self.count)
        state, sequence = mi.sample_tea_32(dr.opaque(mi.UInt32, int(seed)), index)
        rng = mi.PCG32(size=self.count, initstate=mi.UInt64(state), initseq=mi.UInt64(sequence))
        ps = self.shape.sample_position(0.0, mi.Point2f(rng.next_float32(), rng.next_float32()))
        wi, irradiance = incident_light(scene, surface_point(ps.p, ps.n), self.eta,
                                        mi.Point2f(rng.next_float32(), rng.next_float32()), mi.Bool(True))
        self._points, self._normals, self._directions = ps.p, ps.n, wi
        self._flux = irradiance / ps.pdf
        dr.eval(self._points, self._normals, self._directions, self._flux)

    @dr.syntax
    def estimate(self, scene: Any, sampler: Any, si: Any, viewer: Any, active: Any) -> Any:
        xo, no, wo = si.p, si.sh_frame.n, si.to_world(si.wi)
        profile = self.model.at(si, active)
        total = mi.Spectrum(0.0)
        j = mi.UInt32(0)
        active = mi.Bool(active)
        while active & (j < self.count):
            xi = dr.gather(mi.Point3f, self._points, j, active)
            ni = dr.gather(mi.Normal3f, self._normals, j, active)
            wi = dr.gather(mi.Vector3f, self._directions, j, active)
            flux = dr.gather(mi.Spectrum, self._flux, j, active)
            weight = self._inclusion_weight(sampler, xo, xi, active)
            value = profile(xi, ni, wi, xo, no, wo) * flux * weight
            total += dr.select(weight > 0, value, 0.0)
            j += 1
        continuation = ProbeEstimator.estimate(self, scene, sampler, si, viewer, active, light=False, profile=profile)[1]
        return total / self.count, continuation

    def _inclusion_weight(self, sampler: Any, xo: Any, xi: Any, active: Any) -> Any:
        """V(ξ, e^{−σ̄tr r}) e^{σ̄tr r}: 1/P with probability P (thesis note), or 1 without inclusion."""
        if not self.inclusion:
            return mi.Float(1.0)
        keep = dr.exp(-self.inclusion_sigma * dr.norm(xo - xi))
        return dr.select(sampler.next_1d(active) < keep, dr.rcp(keep), 0.0)



def make_estimator(name: str, field: MediumField, model: str, shape: Any, extent_m: float, **options: Any) -> Estimator:
    """The estimator called ``name`` (one of :data:`scatterlab.render.sss.ESTIMATORS`) for a material's medium."""
    if name == "thesis":
        return ThesisEstimator(field, model, shape, extent_m, **options)
    return {"camera": CameraEstimator, "probe": ProbeEstimator}[name](field, model, shape, extent_m)
