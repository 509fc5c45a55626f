"""Monte Carlo reference BSSRDF of a semi-infinite medium under a smooth Fresnel boundary.

Random walks as in the thesis note on simulated BSSRDFs: photons refract into the
medium at the origin, fly exponential free paths, scatter with the Henyey–Greenstein
phase function, lose weight by the albedo (Russian roulette once light), and at the
boundary reflect with probability R₂₁ or leave. Variance reduction by connections (the
note's §1): after every scattering event the expected emergence along the sampled
direction, weight · e^{−σt d} · T₂₁, is deposited in the bin where that ray meets the
surface, so no walk is needed to actually escape for its exit to be counted.

Results are per unit power *transmitted* into the medium, binned by exit radius,
azimuth (φ = 0 is the forward direction of the refracted incident ray) and exit
direction cosine, separately for single and multiple scattering, with standard errors
from independent batches.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from scatterlab._validate import finite_in_range
from scatterlab.bssrdf.empirical import batch_mean_and_error, rotate, sample_henyey_greenstein
from scatterlab.bssrdf.fresnel import c_phi, fresnel_reflectance
from scatterlab.bssrdf.medium import Medium
from scatterlab.errors import ScatterLabError

ROULETTE_WEIGHT = 0.05
ROULETTE_SURVIVAL = 0.5


@dataclass(frozen=True)
class ReferenceResult:
    """Emergent power per transmitted power in (radius, azimuth, exit-cosine) bins."""

    medium: Medium
    incidence_deg: float
    radius_edges_m: np.ndarray
    azimuth_edges: np.ndarray
    cos_edges: np.ndarray
    single: np.ndarray  # (batches, n_r, n_phi, n_cos)
    multiple: np.ndarray
    walks: int
    seconds: float

    def _counts(self, kind: str) -> np.ndarray:
        if kind not in ("single", "multiple", "total"):
            raise ScatterLabError("kind must be 'single', 'multiple' or 'total'")
        return self.single + self.multiple if kind == "total" else getattr(self, kind)

    @property
    def bin_areas_m2(self) -> np.ndarray:
        """Area of each (radius, azimuth) cell on the surface."""
        r = self.radius_edges_m
        return 0.5 * (r[1:, None] ** 2 - r[:-1, None] ** 2) * np.diff(self.azimuth_edges)[None, :]

    def exitance(self, kind: str = "multiple", *, azimuth_average: bool = False):
        """Emergent power per area per transmitted power, (n_r, n_phi) or (n_r,): (mean, error)."""
        per_cell = self._counts(kind).sum(axis=3)
        if azimuth_average:
            areas = self.bin_areas_m2.sum(axis=1)
            return batch_mean_and_error(per_cell.sum(axis=2) / areas)
        return batch_mean_and_error(per_cell / self.bin_areas_m2)

    def diffuse_reflectance(self, kind: str = "total"):
        """Total emergent power per transmitted power inside the binned disc: (mean, error)."""
        return batch_mean_and_error(self._counts(kind).sum(axis=(1, 2, 3)))

    def model_exitance(self, s_d: np.ndarray) -> np.ndarray:
        """What a model's S_d predicts for :meth:`exitance`: 4π C_φ(1/η) S_d (Fresnel-weighted exit)."""
        return 4.0 * np.pi * c_phi(1.0 / self.medium.eta) * s_d

    @property
    def radius_centres_m(self) -> np.ndarray:
        return 0.5 * (self.radius_edges_m[1:] + self.radius_edges_m[:-1])

    @property
    def azimuth_centres(self) -> np.ndarray:
        return 0.5 * (self.azimuth_edges[1:] + self.azimuth_edges[:-1])


def simulate(
    medium: Medium,
    *,
    incidence_deg: float = 0.0,
    walks: int = 1_000_000,
    radius_edges_m: np.ndarray | None = None,
    azimuth_bins: int = 12,
    cos_bins: int = 5,
    batches: int = 16,
    seed: int = 0,
    max_events: int = 100_000,
) -> ReferenceResult:
    """Run ``walks`` random walks (scalar medium) and bin their emergence.

    Default radius bins: 40 linear bins out to 10 transport mean free paths (1/σt′).
    """
    if medium.channels:
        raise ScatterLabError("simulate one colour channel at a time (Medium.channel(i))")
    theta = np.radians(finite_in_range("incidence", incidence_deg, 0.0, 89.0, unit="°"))
    if not isinstance(walks, int) or walks < batches or batches < 2:
        raise ScatterLabError(f"need at least {max(batches, 2)} walks in ≥ 2 batches")
    sigma_t, albedo, g, eta = float(medium.sigma_t), float(medium.albedo), float(medium.g), medium.eta
    if radius_edges_m is None:
        radius_edges_m = np.linspace(0.0, 10.0 / float(medium.reduced_sigma_t), 41)
    r_edges = np.asarray(radius_edges_m, dtype=float)
    phi_edges = np.linspace(0.0, 2 * np.pi, azimuth_bins + 1)
    cos_edges = np.linspace(0.0, 1.0, cos_bins + 1)
    n_r, shape = len(r_edges) - 1, (len(r_edges) - 1, azimuth_bins, cos_bins)
    cells = n_r * azimuth_bins * cos_bins
    rng = np.random.default_rng(seed)

    # refracted incident direction: light from the −x side travels towards +x
    sin_t = np.sin(theta) / eta
    w12 = np.array([sin_t, 0.0, -np.sqrt(1.0 - sin_t * sin_t)])

    single = np.zeros((batches, cells))
    multiple = np.zeros((batches, cells))
    start = time.perf_counter()
    per_batch = walks // batches
    for batch in range(batches):
        pos = np.zeros((per_batch, 3))
        dirs = np.tile(w12, (per_batch, 1))
        weight = np.ones(per_batch)
        order = np.zeros(per_batch, dtype=np.int64)
        for _ in range(max_events):
            if len(pos) == 0:
                break
            # free flight
            s = -np.log1p(-rng.random(len(pos))) / sigma_t
            up = dirs[:, 2] > 0
            to_surface = np.where(up, -pos[:, 2] / np.where(up, dirs[:, 2], 1.0), np.inf)
            hits = s >= to_surface
            # boundary: reflect with R21 (the exit itself was deposited by the connection)
            reflect = hits & (rng.random(len(pos)) < fresnel_reflectance(dirs[:, 2], 1.0 / eta))
            step = np.where(hits, to_surface, s)
            pos = pos + dirs * step[:, None]
            pos[hits, 2] = 0.0
            dirs[reflect, 2] *= -1.0
            keep = ~hits | reflect
            scatter = keep & ~hits
            # scattering: albedo weight, then a new direction
            weight = np.where(scatter, weight * albedo, weight)
            order = order + scatter
            idx = np.nonzero(scatter)[0]
            cos = sample_henyey_greenstein(g, rng.random(len(idx)))
            dirs[idx] = rotate(dirs[idx], cos, 2 * np.pi * rng.random(len(idx)))
            # connection: expected emergence along the new direction
            go_up = idx[dirs[idx, 2] > 0]
            if len(go_up):
                dz = dirs[go_up, 2]
                d = -pos[go_up, 2] / dz
                exit_xy = pos[go_up, :2] + dirs[go_up, :2] * d[:, None]
                value = weight[go_up] * np.exp(-sigma_t * d) * (1.0 - fresnel_reflectance(dz, 1.0 / eta))
                cos_out = np.sqrt(np.maximum(0.0, 1.0 - eta * eta * (1.0 - dz * dz)))
                r = np.hypot(exit_xy[:, 0], exit_xy[:, 1])
                phi = np.mod(np.arctan2(exit_xy[:, 1], exit_xy[:, 0]), 2 * np.pi)
                ri = np.searchsorted(r_edges, r, side="right") - 1
                inside = (ri >= 0) & (ri < n_r) & (value > 0)
                pi_ = np.minimum((phi / (2 * np.pi) * azimuth_bins).astype(np.int64), azimuth_bins - 1)
                ci = np.minimum((cos_out * cos_bins).astype(np.int64), cos_bins - 1)
                flat = (ri * azimuth_bins + pi_) * cos_bins + ci
                first = order[go_up] == 1
                for target, mask in ((single, inside & first), (multiple, inside & ~first)):
                    target[batch] += np.bincount(flat[mask], weights=value[mask], minlength=cells)
            # Russian roulette on light walks
            light = keep & (weight < ROULETTE_WEIGHT)
            survive = rng.random(len(pos)) < ROULETTE_SURVIVAL
            weight = np.where(light & survive, weight / ROULETTE_SURVIVAL, weight)
            keep &= ~(light & ~survive)
            pos, dirs, weight, order = pos[keep], dirs[keep], weight[keep], order[keep]
    norm = 1.0 / per_batch
    return ReferenceResult(medium, float(incidence_deg), r_edges, phi_edges, cos_edges,
                           (single * norm).reshape((batches,) + shape), (multiple * norm).reshape((batches,) + shape),
                           per_batch * batches, time.perf_counter() - start)
