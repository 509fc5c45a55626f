"""A learned field of incident radiance in the scene's scattering media, for guiding walks.

The bounding box of the scattering media is cut into cells, and each cell's sphere of directions
into equal-area bins (z = cos θ and φ uniform). Light particles traced from the emitters (a
plain forward random walk: emitter rays, the BSDFs in importance mode, free flights and the phase
function) add their power at every scattering vertex to the bin of the direction they came
from: the collision estimator of the incident radiance L(x, ω) per cell and bin, up to a
constant that does not matter (Jensen 1996's photon map, binned; Herholz et al. 2019 learn the
same quantity for volume guiding). Only the field's shape within a cell is used, by
:class:`~scatterlab.render.integrators.volpath_guided.VolpathGuided`'s resampling, and any
positive field keeps the estimator unbiased: a field learned badly costs variance, never bias.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.integrators.chains import medium_coefficients
from scatterlab.render.integrators.roulette import play, survival

#: Share of a cell's mean added to each of its bins, and of the field's mean added everywhere:
#: a direction no particle came from keeps a positive value (resampling needs one; it also
#: bounds the resampling weight's spread where the learned field is noisy).
CELL_FLOOR = 0.05
GLOBAL_FLOOR = 1e-3


def scattering_bounds(scene: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(lower, upper) corners of the shapes bounding a scattering medium, or None where nothing scatters."""
    lower, upper = np.full(3, np.inf), np.full(3, -np.inf)
    for shape in scene.shapes():
        media = [m for m in (shape.interior_medium(), shape.exterior_medium()) if m is not None]
        if not any(_scatters(m) for m in media):
            continue
        box = shape.bbox()
        lower, upper = np.minimum(lower, np.array(box.min)), np.maximum(upper, np.array(box.max))
    return (lower, upper) if np.all(upper > lower) else None


def _scatters(medium: Any) -> bool:
    wavelengths = type(dr.zeros(mi.MediumInteraction3f).wavelengths)
    visible = dr.full(wavelengths, 550.0, 1) if dr.size_v(wavelengths) else dr.zeros(wavelengths, 1)
    sigma_s, _ = medium_coefficients(mi.MediumPtr(medium), dr.zeros(mi.Point3f, 1), visible, mi.Bool(True))
    return bool(dr.max(dr.ravel(sigma_s))[0] > 0)


class RadianceGuide:
    """Incident radiance per cell of a box and per equal-area direction bin, learned from light particles."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, cells: int = 16, theta_bins: int = 8,
                 phi_bins: int = 16) -> None:
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.cells, self.theta_bins, self.phi_bins = int(cells), int(theta_bins), int(phi_bins)
        self.bins = self.theta_bins * self.phi_bins
        self.counts = np.zeros(self.cells ** 3 * self.bins)
        self.particles = 0
        self.table = mi.Float(np.ones(self.counts.size, dtype=np.float32))

    def index(self, p: Any, d: Any) -> tuple[Any, Any]:
        """(flat index of the cell holding ``p`` and the bin of direction ``d``, whether ``p`` lies in the box)."""
        lower = mi.Point3f(*map(float, self.lower))
        size = mi.Vector3f(*map(float, self.upper - self.lower))
        relative = (p - lower) / size * self.cells
        inside = dr.all((relative >= 0) & (relative < self.cells))
        cell = mi.Vector3u(dr.clip(dr.floor(relative), 0, self.cells - 1))
        theta = mi.UInt32(dr.clip(dr.floor((d.z + 1) * 0.5 * self.theta_bins), 0, self.theta_bins - 1))
        phi = mi.UInt32(dr.clip(dr.floor((dr.atan2(d.y, d.x) * dr.inv_two_pi + 0.5) * self.phi_bins), 0,
                                self.phi_bins - 1))
        flat = ((cell.x * self.cells + cell.y) * self.cells + cell.z) * self.bins + theta * self.phi_bins + phi
        return flat, inside

    def lookup(self, p: Any, d: Any, active: Any) -> Any:
        """L̃(p, d): the learned incident radiance from direction ``d`` (1 outside the box)."""
        flat, inside = self.index(p, d)
        return dr.select(inside, dr.gather(mi.Float, self.table, flat, active & inside), 1.0)

    def learn(self, scene: Any, particles: int, seed: int, max_depth: int, rr_depth: int, cap_depth: int) -> None:
        """Trace ``particles`` light particles and add their deposits; the lookup table is rebuilt."""
        counts = dr.zeros(mi.Float, self.counts.size)
        _trace_particles(scene, self, counts, particles, seed, max_depth, rr_depth, cap_depth)
        self.counts += counts.numpy()
        self.particles += particles
        per_cell = self.counts.reshape(-1, self.bins)
        floor = CELL_FLOOR * per_cell.mean(axis=1, keepdims=True) + GLOBAL_FLOOR * max(per_cell.mean(), 1e-30)
        self.table = mi.Float((per_cell + floor).ravel().astype(np.float32))


@dr.syntax
def _trace_particles(scene: Any, guide: RadianceGuide, counts: Any, particles: int, seed: int, max_depth: int,
                     rr_depth: int, cap_depth: int) -> None:
    """A forward random walk from the emitters, depositing each scattering vertex's power into ``counts``."""
    from scatterlab.render.integrators.volpath_mnee import _free_flight, _medium_interaction

    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, particles)
    active = mi.Bool(True)
    ray, power, _emitter = scene.sample_emitter_ray(0.0, sampler.next_1d(), sampler.next_2d(), sampler.next_2d(), active)
    channels = dr.size_v(mi.Spectrum)
    channel = mi.UInt32(dr.minimum(dr.floor(sampler.next_1d(active) * channels), channels - 1))
    power = dr.sum(power) / channels
    hero, ratios = mi.Spectrum(1.0), mi.Spectrum(1.0)
    medium = dr.zeros(mi.MediumPtr)
    depth, segments = mi.UInt32(0), mi.UInt32(0)
    ctx = mi.BSDFContext(mi.TransportMode.Importance)
    phase_ctx = mi.PhaseFunctionContext(sampler)
    active &= power > 0
    while active:
        si = scene.ray_intersect(ray, active)
        scatter, t, sigma_s, sigma_t, factor, ratio, _ = _free_flight(sampler, medium, ray, si, channel, active)
        hero *= factor
        ratios *= ratio
        beta = hero / dr.mean(ratios)
        mei = _medium_interaction(ray, t, medium, sigma_s, sigma_t)
        flat, inside = guide.index(mei.p, -ray.d)
        dr.scatter_reduce(dr.ReduceOp.Add, counts, power * dr.sum(beta) / channels, flat, scatter & inside)

        phase_sample, phase_weight, phase_pdf = mei.medium.phase_function().sample(
            phase_ctx, mei, sampler.next_1d(scatter), sampler.next_2d(scatter), scatter)
        scatter &= phase_pdf > 0
        hero[scatter] = hero * phase_weight
        depth[scatter] = depth + 1
        surface = active & ~scatter & si.is_valid()
        bsdf = si.bsdf(ray)
        bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(surface), sampler.next_2d(surface), surface)
        surface &= bs.pdf > 0
        out = si.to_world(bs.wo)
        hero[surface] = hero * bsdf_weight
        depth[surface & ~mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)] = depth + 1
        ray[scatter | surface] = dr.select(scatter, mei.spawn_ray(phase_sample), si.spawn_ray(out))
        medium[surface & si.is_medium_transition()] = si.target_medium(out)
        beta = hero / dr.mean(ratios)
        active &= (scatter | surface) & (depth < max_depth) & dr.all(dr.isfinite(beta)) & dr.any(beta != 0.0)
        segments += 1
        potential = dr.max(dr.select(ratios > 0, hero / ratios, 0.0))
        active, boost = play(sampler, survival(potential, depth, segments, rr_depth, cap_depth), active)
        hero *= boost
    dr.eval(counts)
