"""Free flights in chromatic media with the colour channel chosen per flight, in proportion to the path's
throughput × single-scattering albedo (Chiang, Kutz & Burley 2016, "Practical and controllable
subsurface scattering for production path tracing", §5; as Cycles does).

A homogeneous medium whose σs differs per channel (milk: σs doubles from red to blue) has one
free-flight density per channel. Sampling one channel for a whole path (hero-channel spectral MIS) and
weighting by the mean of every channel's path density is unbiased, but after the hundreds of events of a
dense walk the channels' path densities differ by orders of magnitude, and each walk carries mostly one
band: colour speckle. Here every flight draws its channel c with probability P_c and its distance from
σs_c, and the flight is weighted by the one-sample balance heuristic over channels (Veach 1997 §9.2.4;
Miller, Georgiev & Jarosz 2019 §5), i.e. divided by the mixture density

    p(t) = Σ_c P_c σs_c exp(−σs_c t)   (a scattering event at t),   P(escape t) = Σ_c P_c exp(−σs_c t),

so a channel whose throughput has grown is sampled more and its weight pulled back. P_c ∝ β_c α_c,
β the throughput at the path's last vertex and α = σs/σt of that vertex's medium, mixed with a uniform
share :data:`UNIFORM_SHARE` so that no channel with throughput is starved (the weight of a channel is at
most n/share times its own f/p). P depends only on the path before the flight, so the estimator stays
unbiased; it is held from one scattering (or rough) vertex to the next, so that the chain NEE from a vertex
evaluates path sampling's density of its chain with the same P.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.render.integrators.chains import escape_probability, medium_coefficients

#: Share of the channel probabilities spread uniformly (defensive mixture, Hesterberg 1995).
UNIFORM_SHARE = 0.1


def uniform_probabilities() -> Any:
    """P_c = 1/n: the choice before the path's first vertex (the camera ray)."""
    return mi.Spectrum(1.0 / dr.size_v(mi.Spectrum))


def channel_probabilities(throughput: Any, albedo: Any) -> Any:
    """P_c ∝ abs(β_c) α_c (Chiang et al. 2016 §5.1), with :data:`UNIFORM_SHARE` spread uniformly."""
    n = dr.size_v(mi.Spectrum)
    weight = dr.abs(throughput) * albedo
    total = dr.sum(weight)
    adaptive = dr.select(total > 0, weight / dr.maximum(total, 1e-30), 1.0 / n)
    return (1.0 - UNIFORM_SHARE) * adaptive + UNIFORM_SHARE / n


def medium_albedo(medium: Any, p: Any, wavelengths: Any, active: Any) -> Any:
    """Single-scattering albedo σs/σt of ``medium`` at ``p`` (1 where there is no medium or no extinction)."""
    sigma_s, sigma_t = medium_coefficients(medium, p, wavelengths, active & (medium != None))  # noqa: E711
    return dr.select(sigma_t > 0, sigma_s / dr.maximum(sigma_t, 1e-30), 1.0)


def pick_channel(probabilities: Any, u: Any) -> Any:
    """The channel index whose cumulative probability first exceeds ``u``."""
    channel = mi.UInt32(0)
    cumulative = mi.Float(0.0)
    for i in range(dr.size_v(mi.Spectrum) - 1):
        cumulative += probabilities[i]
        channel[u >= cumulative] = i + 1
    return channel


def _entry(spectrum: Any, index: Any) -> Any:
    value = mi.Float(spectrum[0])
    for i in range(1, dr.size_v(mi.Spectrum)):
        value[index == i] = spectrum[i]
    return value


def free_flight(sampler: Any, medium: Any, ray: Any, surface_t: Any, probabilities: Any, active: Any) -> tuple:
    """The next event along ``ray`` in a homogeneous medium, before the surface ``surface_t`` away (inf if
    none): a channel drawn from ``probabilities``, a distance from its σs, absorption as a weight.

    Returns (scatters, t, σs, σt, weight, escape): ``weight`` is f/p per channel with the mixture density
    p above; ``escape`` the probability of crossing to the surface (1 outside media), the factor of path
    sampling's density that the chain NEE's MIS weights use.
    """
    in_medium = active & (medium != None)  # noqa: E711 - Dr.Jit pointer comparison
    sigma_s, sigma_t = medium_coefficients(medium, ray.o, ray.wavelengths, in_medium)
    channel = pick_channel(probabilities, sampler.next_1d(in_medium))
    sigma_chosen = _entry(sigma_s, channel)
    u = sampler.next_1d(in_medium)
    t_scatter = dr.select(sigma_chosen > 0, -dr.log(dr.maximum(1.0 - u, 1e-30)) / sigma_chosen, dr.inf)
    scatters = in_medium & (t_scatter < surface_t)
    t = dr.select(scatters, t_scatter, dr.minimum(surface_t, 1e30))
    density = dr.sum(probabilities * dr.exp(-sigma_s * t) * dr.select(scatters, sigma_s, 1.0))
    f = dr.exp(-sigma_t * t) * dr.select(scatters, sigma_s, 1.0)
    weight = dr.select(in_medium, dr.select(density > 0, f / dr.maximum(density, 1e-30), 0.0), 1.0)
    escape = dr.select(in_medium & ~scatters, escape_probability(sigma_s, t, probabilities), 1.0)
    return scatters, t, sigma_s, sigma_t, weight, escape
