"""Shared sampling for the BSSRDF estimators: radii per colour band, tangent frames, direct light.

All three estimators (:mod:`~scatterlab.render.sss.reference.estimators`) estimate the same integral

    L_r(xₒ, ωₒ) = ∫_A ∫_Ω S_d(xᵢ, ωᵢ; xₒ) F_t(ωᵢ) L_i(xᵢ, ωᵢ) (nᵢ·ωᵢ) dωᵢ dA(xᵢ)

(the thesis' extended rendering equation, §2.2.5.2, with the outgoing F_t(ωₒ) taken by the
integrator's Fresnel roulette), and differ only in how they choose xᵢ. At xᵢ the incident
light is estimated like at any path vertex: a light sample with a shadow ray, and a
cosine-distributed direction along which the integrator continues the path (all light that
reaches xᵢ, also after bounces off the floor), combined by multiple importance sampling.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.bssrdf.medium import Medium


def sampling_sigma(medium: Medium, extent_m: float) -> np.ndarray:
    """σ of the radial pdf per channel: σtr (Jensen et al. 2001), at least 1/extent for clear media."""
    return np.maximum(np.asarray(medium.sigma_tr, dtype=float), 1.0 / extent_m)


class RadiusSampler:
    """p_c(r) = σ_c e^{−σ_c r} / (1 − e^{−σ_c R}) on [0, R], one per colour band c.

    The planar density of a point at distance r is p_c(r)/(2πr) (paper III, Eq. 11–12;
    Mertens et al. 2003). R is the object's bounding diameter, so no point of the object
    lies beyond it and the truncation loses nothing.
    """

    def __init__(self, sigma: np.ndarray, extent_m: float) -> None:
        # kernel inputs, not constants: a deforming object changes them every frame (no recompiles)
        self.sigma = [dr.opaque(mi.Float, float(s)) for s in sigma]
        self.extent = dr.opaque(mi.Float, float(extent_m))
        self.mass = [dr.opaque(mi.Float, float(-np.expm1(-s * extent_m))) for s in sigma]

    def sample(self, channel: Any, u: Any) -> Any:
        """r for the chosen channel (UInt32 in 0..2) by inverting the truncated exponential."""
        sigma, mass = self._pick(channel)
        return -dr.log(dr.maximum(1.0 - u * mass, 1e-30)) / sigma

    def planar_density(self, r: Any) -> Any:
        """(1/3) Σ_c p_c(r)/(2πr): the balance-heuristic density of choosing a band uniformly."""
        inside = r <= self.extent
        total = mi.Float(0.0)
        for sigma, mass in zip(self.sigma, self.mass):
            total += sigma * dr.exp(-sigma * r) / mass
        return dr.select(inside, total / (3.0 * dr.two_pi * dr.maximum(r, 1e-30)), 0.0)

    def _pick(self, channel: Any) -> tuple[Any, Any]:
        sigma = dr.select(channel == 0, self.sigma[0], 0.0)
        mass = dr.select(channel == 0, self.mass[0], 1.0)
        for c in (1, 2):
            sigma[channel == c] = self.sigma[c]
            mass[channel == c] = self.mass[c]
        return sigma, mass


def seeded_rng(index: Any, seed: int) -> Any:
    """A PCG32 stream per element, decorrelated by TEA from (element ``index``, ``seed``); the seed
    enters the kernel as an opaque value, so a new seed per frame does not recompile it."""
    state, sequence = mi.sample_tea_32(index, dr.opaque(mi.UInt32, int(seed) & 0xFFFFFFFF))
    return mi.PCG32(size=dr.width(index), initstate=mi.UInt64(state), initseq=mi.UInt64(sequence))


def pick_channel(u: Any) -> tuple[Any, Any]:
    """A colour band chosen uniformly, and u rescaled to [0, 1) for reuse."""
    scaled = u * 3.0
    channel = mi.UInt32(dr.minimum(dr.floor(scaled), 2.0))
    return channel, scaled - mi.Float(channel)


def surface_point(p: Any, n: Any, wavelengths: Any = None) -> Any:
    """An Interaction3f at p with normal n, for light sampling and ray offsets; in spectral variants it
    carries the path's ``wavelengths`` (emitters are evaluated, and spawned rays continue, at them)."""
    it = dr.zeros(mi.Interaction3f)
    it.p = p
    it.n = n
    it.t = 0.0
    if wavelengths is not None:
        it.wavelengths = wavelengths
    return it


def fresnel_transmittance(cos_theta: Any, eta: Any) -> Any:
    """1 − F(cos θ, η): the share of light crossing a smooth boundary into the medium of relative index η."""
    return 1.0 - mi.fresnel(cos_theta, eta)[0]


def power_heuristic(a: Any, b: Any) -> Any:
    """Veach's power heuristic a²/(a² + b²) (0 where a = 0)."""
    a2 = dr.square(a)
    return dr.detach(dr.select(a > 0, a2 / (a2 + dr.square(b)), 0.0))


def incident_light(scene: Any, point: Any, eta: float, sample: Any, active: Any) -> tuple[Any, Any]:
    """(ωᵢ, w F_t(ωᵢ) L_i (n·ωᵢ)/pdf(ωᵢ)): one light sample with a shadow ray at xᵢ (``point``, an
    Interaction3f from :func:`surface_point`).

    F_t is the Fresnel transmittance into the medium of relative index η (Jensen et al. 2001,
    Eq. 9's incoming factor); w the power-heuristic weight against the cosine-distributed
    continuation (:func:`cosine_direction`), 1 for delta lights.
    """
    ds, weight = scene.sample_emitter_direction(point, sample, True, active)
    cos_theta = dr.dot(ds.d, point.n)
    lit = active & (ds.pdf > 0) & (cos_theta > 0)
    transmittance = fresnel_transmittance(cos_theta, eta)
    mis = dr.select(ds.delta, 1.0, power_heuristic(ds.pdf, cos_theta * dr.inv_pi))
    value = dr.select(lit, weight * (transmittance * cos_theta * mis), 0.0)
    return ds.d, dr.select(dr.all(dr.isfinite(value)), value, 0.0)


def cosine_direction(n: Any, sample: Any) -> tuple[Any, Any]:
    """(ω, pdf) with pdf = (n·ω)/π on the hemisphere around n: where the path continues from xᵢ."""
    local = mi.warp.square_to_cosine_hemisphere(sample)
    return mi.Frame3f(n).to_world(local), mi.Frame3f.cos_theta(local) * dr.inv_pi
