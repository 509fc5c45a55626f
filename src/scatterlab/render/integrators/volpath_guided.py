"""``volpath_guided``: ``volpath_mnee`` whose walks in a medium turn towards the light they will find.

At every medium vertex the phase function proposes M directions, and one is kept with
probability ∝ L̃(x, ω), a learned incident radiance (:mod:`~scatterlab.render.integrators.radiance_guide`):
resampled importance sampling (Talbot et al. 2005) of the product phase × L̃, the product a
zero-variance walk would sample (Herholz et al. 2019). The kept direction's weight is the
RIS contribution weight, f(ω)·W = (1/M) Σ_j L̃_j / L̃_kept for a phase function sampled
exactly (f/p = 1): unbiased for any positive L̃, and exactly 1 where L̃ is flat over the
candidates, so a deep vertex, where the light is diffuse, walks as before and a long walk
does not compound per-vertex weights (a fixed lobe would: ``docs/notes/dense-media.md``).
The MIS weights between path sampling and chain NEE keep the phase function's own density
for the path strategy: both strategies evaluate the same pair of densities, so the weights
still sum to one on every path (unbiased; only the weighting is no longer the balance
heuristic of the actual densities).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.errors import ScatterLabError
from scatterlab.render.integrators.radiance_guide import RadianceGuide, scattering_bounds
from scatterlab.render.integrators.volpath_mnee import VolpathMNEE


class VolpathGuided(VolpathMNEE):
    """``volpath_mnee`` with the walks' phase sampling resampled by a learned incident radiance.

    .. pluginparameters::

     * - candidates
       - |int|
       - Directions the phase function proposes per medium vertex, 1–64 (default 8; 1: ``volpath_mnee``'s walk)
     * - guide_particles
       - |int|
       - Light particles traced to learn the field, per pass, until ``guide_budget`` (default 65536)
     * - guide_budget
       - |int|
       - Light particles in all (default 1048576)
     * - guide_cells
       - |int|
       - Cells per side of the media's bounding box (default 16)

    and every parameter of ``volpath_mnee``.
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        self.candidates = int(props.get("candidates", 8))
        self.guide_particles = int(props.get("guide_particles", 1 << 16))
        self.guide_budget = int(props.get("guide_budget", 1 << 20))
        self.guide_cells = int(props.get("guide_cells", 16))
        if not 1 <= self.candidates <= 64 or self.guide_particles < 1 or self.guide_budget < 0 or self.guide_cells < 1:
            raise ScatterLabError("volpath_guided: candidates must be in [1, 64], guide_particles ≥ 1, "
                                  "guide_budget ≥ 0 and guide_cells ≥ 1")
        self.guide: RadianceGuide | None = None
        self._guided_scene: int | None = None

    def _prepare(self, scene: Any, seed: int) -> None:
        if self._guided_scene != id(scene):
            bounds = scattering_bounds(scene)
            self.guide = None if bounds is None else RadianceGuide(*bounds, cells=self.guide_cells)
            self._guided_scene = id(scene)
        if self.guide is not None and self.guide.particles < self.guide_budget:
            self.guide.learn(scene, min(self.guide_particles, self.guide_budget - self.guide.particles),
                             seed=0x5EED0000 ^ int(seed), max_depth=self.max_depth, rr_depth=self.rr_depth,
                             cap_depth=self.cap_depth)

    def render(self, scene: Any, sensor: Any = 0, seed: int = 0, spp: int = 0, develop: bool = True,
               evaluate: bool = True) -> Any:
        self._prepare(scene, int(seed[0]) if dr.is_array_v(seed) else int(seed))
        return super().render(scene, sensor, seed, spp, develop, evaluate)

    def _sample_phase(self, phase_ctx: Any, mei: Any, sampler: Any, scatter: Any) -> tuple[Any, Any, Any]:
        """RIS of the phase function by L̃: M proposals, one kept ∝ f/p · L̃ (Talbot et al. 2005, eq. 2.4)."""
        if self.guide is None or self.candidates == 1:
            return super()._sample_phase(phase_ctx, mei, sampler, scatter)
        phase = mei.medium.phase_function()
        channels = dr.size_v(mi.Spectrum)
        proposals = []
        total = mi.Float(0.0)
        for _ in range(self.candidates):
            direction, weight, pdf = phase.sample(phase_ctx, mei, sampler.next_1d(scatter), sampler.next_2d(scatter),
                                                  scatter)
            # the target p̂ = p · mean(f/p) · L̃ must be a scalar, so a spectral phase weight enters by its mean
            resampling = dr.select(pdf > 0, dr.sum(weight) / channels * self.guide.lookup(mei.p, direction, scatter),
                                   0.0)
            total += resampling
            proposals.append((direction, weight, resampling, pdf))
        threshold = sampler.next_1d(scatter) * total
        chosen, chosen_weight, chosen_resampling, chosen_pdf = proposals[0]
        running = mi.Float(0.0)
        for direction, weight, resampling, pdf in proposals:
            take = (running <= threshold) & (resampling > 0)
            chosen = dr.select(take, direction, chosen)
            chosen_weight = dr.select(take, weight, chosen_weight)
            chosen_resampling = dr.select(take, resampling, chosen_resampling)
            chosen_pdf = dr.select(take, pdf, chosen_pdf)
            running += resampling
        # f·W = (f/p)(ω) / p̂(ω)·p(ω) · (1/M) Σ_j p̂_j/p_j: for a phase function sampled exactly, Σ L̃_j / (M L̃(ω))
        found = total > 0
        weight = dr.select(found, chosen_weight * (total / (self.candidates * chosen_resampling)), 0.0)
        return chosen, weight, dr.select(found, chosen_pdf, 0.0)
