"""The simulated empirical BSSRDF of the thesis' note VIII: a random walk under a smooth Fresnel boundary.

A photon enters a semi-infinite homogeneous medium at the origin along the refracted incident direction
ω₁₂, flies exponential free paths (σt = 1: every length is in mean free paths), scatters by
Henyey–Greenstein, loses weight by the albedo (Russian roulette once light), and at the surface reflects
with probability R₂₁ or leaves (note VIII, steps 1–6).

With ``connections`` (the note's §1) every scattering event at x_p is also connected to points x′ₒ on the
surface, each reached through a sampled direction ω (one from the phase function, one cosine-weighted over
the upper hemisphere). The flux the event sends to the surface element around x′ₒ per solid angle is
w α p(ω_p · ω) e^{−σt d} T₂₁(ω · n) (the note's three-point form, d = ‖x′ₒ − x_p‖), and each sample adds it
divided by the sum of the two directions' densities (the balance heuristic, Veach 1997, Eq. 9.4). (The
note's exit points uniform in each bin had more variance than tallying exits: the 1/d² near the event is
left unsampled.) The exits themselves are then not tallied (they would count twice); the walk still
reflects with R₂₁.
Without connections a walk's weight is tallied where it actually leaves (the note's step 6b).

Tallies are ρ(A_o, Ω_o), emergent power per transmitted power, in bins of exit radius (the given edges),
azimuth folded onto [0, π] (φ = 0 forward, along ω₂₁'s tangential part; the medium is symmetric in the
plane of incidence) and the cosine of the *outgoing* direction (after refraction), uniform in [0, 1]; the
BSSRDF of a bin is S = ρ / (A_o Ω_o (Ω_o · n_o)) (note VIII, Eq. 1). Single scattering (the first event)
and multiple scattering are kept apart, each with standard errors from independent batches.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from scatterlab._validate import finite_in_range
from scatterlab.bssrdf.fresnel import fresnel_reflectance
from scatterlab.errors import ScatterLabError

ROULETTE_WEIGHT = 0.05
ROULETTE_SURVIVAL = 0.5


@dataclass(frozen=True)
class WalkResult:
    """ρ per (batch, radius, folded azimuth, outgoing cosine) bin, and the walk's total escape."""

    single: np.ndarray
    multiple: np.ndarray
    escaped: np.ndarray  # (batches,) emergent power per transmitted power, anywhere on the surface
    radius_edges: np.ndarray  # in mean free paths 1/σt
    azimuth_bins: int
    cos_bins: int
    walks: int
    events: int
    seconds: float

    @property
    def total(self) -> np.ndarray:
        return self.single + self.multiple

    @staticmethod
    def mean_and_error(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return batch_mean_and_error(counts)


def batch_mean_and_error(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over independent batches (axis 0) and its standard error."""
    return counts.mean(axis=0), counts.std(axis=0, ddof=1) / np.sqrt(counts.shape[0])


def henyey_greenstein(g: float, cos_theta: np.ndarray) -> np.ndarray:
    """p(cos θ) = (1 − g²) / (4π (1 + g² − 2g cos θ)^{3/2}) per steradian (Henyey & Greenstein 1941)."""
    return (1.0 - g * g) / (4.0 * np.pi * (1.0 + g * g - 2.0 * g * cos_theta) ** 1.5)


def sample_henyey_greenstein(g: float, u: np.ndarray) -> np.ndarray:
    """cos θ distributed by :func:`henyey_greenstein` (the inverse of its CDF)."""
    if abs(g) < 1e-3:
        return 1.0 - 2.0 * u
    s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u)
    return np.clip((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0)


def rotate(d: np.ndarray, cos_t: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Directions at (θ, φ) around unit vectors ``d``; the orthonormal basis of Duff et al. 2017."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    sign = np.where(z >= 0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    t1 = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    t2 = np.stack([b, sign + y * y * a, -y], axis=1)
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    return t1 * (sin_t * np.cos(phi))[:, None] + t2 * (sin_t * np.sin(phi))[:, None] + d * cos_t[:, None]


class _Bins:
    """Flat bin indices of surface points and their exit directions."""

    def __init__(self, radius_edges: np.ndarray, azimuth_bins: int, cos_bins: int, eta: float) -> None:
        self.edges, self.n_phi, self.n_cos, self.eta = radius_edges, azimuth_bins, cos_bins, eta
        self.n_r = len(radius_edges) - 1
        self.cells = self.n_r * azimuth_bins * cos_bins

    def index(self, x: np.ndarray, y: np.ndarray, cos_inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(flat index, inside the binned disc) of exits at (x, y) whose inner direction has ``cos_inside``."""
        ri = np.searchsorted(self.edges, np.hypot(x, y), side="right") - 1
        phi = np.abs(np.arctan2(y, x))  # folded onto [0, π]
        pi_ = np.minimum((phi / np.pi * self.n_phi).astype(np.int64), self.n_phi - 1)
        cos_out = np.sqrt(np.maximum(0.0, 1.0 - self.eta * self.eta * (1.0 - cos_inside * cos_inside)))
        ci = np.minimum((cos_out * self.n_cos).astype(np.int64), self.n_cos - 1)
        inside = (ri >= 0) & (ri < self.n_r)
        return (np.clip(ri, 0, self.n_r - 1) * self.n_phi + pi_) * self.n_cos + ci, inside


def walk(
    albedo: float,
    g: float,
    eta: float,
    incidence_deg: float,
    radius_edges: np.ndarray,
    *,
    azimuth_bins: int = 8,
    cos_bins: int = 4,
    walks: int = 20_000,
    batches: int = 8,
    seed: int = 0,
    connections: bool = True,
    max_events: int = 100_000,
) -> WalkResult:
    """Run ``walks`` photon random walks for one (albedo, g, η, θᵢ) and bin their emergence (σt = 1).

    Parameters
    ----------
    albedo, g, eta : float
        Single-scattering albedo σs/σt, Henyey–Greenstein asymmetry, relative index n_inside/n_outside.
    incidence_deg : float
        Angle of the incident light from the normal, outside the medium.
    radius_edges : array_like
        Exit-radius bin edges in mean free paths, increasing from 0.
    azimuth_bins, cos_bins : int
        Bins over the folded azimuth [0, π] and over the outgoing cosine [0, 1].
    walks, batches, seed : int
        Photons, independent batches (for standard errors), and the random seed.
    connections : bool
        Use the connection estimator of note VIII §1 (default) instead of tallying actual exits.
    max_events : int
        A safety cap on events per walk (never reached for albedo < 1 in practice).

    Returns
    -------
    WalkResult
        Tallies per unit transmitted power.

    References
    ----------
    The thesis, note VIII (the random walk, its §1 connections, Eq. 1); L. Wang, S. L. Jacques and
    L. Zheng, "MCML", Comput. Methods Programs Biomed. 47, 1995 (the walk).
    """
    albedo = finite_in_range("albedo", albedo, 0.0, 1.0)
    g = finite_in_range("g", g, -0.99, 0.99)
    eta = finite_in_range("eta", eta, 1.0, 4.0)
    theta = np.radians(finite_in_range("incidence", incidence_deg, 0.0, 89.9, unit="°"))
    edges = np.asarray(radius_edges, dtype=float)
    if edges.ndim != 1 or len(edges) < 2 or edges[0] != 0.0 or np.any(np.diff(edges) <= 0):
        raise ScatterLabError("radius edges must increase from 0")
    if batches < 2 or walks < batches:
        raise ScatterLabError(f"need at least {max(batches, 2)} walks in ≥ 2 batches")
    bins = _Bins(edges, azimuth_bins, cos_bins, eta)
    rng = np.random.default_rng(seed)
    sin_t = np.sin(theta) / eta
    w12 = np.array([sin_t, 0.0, -np.sqrt(1.0 - sin_t * sin_t)])  # light from −x travels towards +x

    per_batch, start = walks // batches, time.perf_counter()
    tallies = _Tallies(2 * batches * bins.cells)  # single, multiple; every batch in one pass
    escaped = np.zeros(batches)
    events = 0
    # all batches walk together (one Python loop for every photon); each photon carries its batch
    pos = np.zeros((per_batch * batches, 3))
    dirs = np.tile(w12, (len(pos), 1))
    weight = np.ones(len(pos))
    order = np.zeros(len(pos), dtype=np.int64)
    batch = np.repeat(np.arange(batches), per_batch)
    for _ in range(max_events):
        if len(pos) == 0:
            break
        s = -np.log1p(-rng.random(len(pos)))
        up = dirs[:, 2] > 0
        to_surface = np.where(up, -pos[:, 2] / np.where(up, dirs[:, 2], 1.0), np.inf)
        hits = s >= to_surface
        reflect = hits & (rng.random(len(pos)) < fresnel_reflectance(dirs[:, 2], 1.0 / eta))
        pos = pos + dirs * np.where(hits, to_surface, s)[:, None]
        pos[hits, 2] = 0.0
        leave = hits & ~reflect
        escaped += np.bincount(batch[leave], weights=weight[leave], minlength=batches)
        if not connections and leave.any():
            x, y = pos[leave, 0], pos[leave, 1]
            flat, inside = bins.index(x, y, dirs[leave, 2])
            tallies.add(bins, batch[leave], flat, inside, weight[leave], order[leave] == 1)
        dirs[reflect, 2] *= -1.0
        keep = ~leave
        scatter = keep & ~hits
        weight = np.where(scatter, weight * albedo, weight)
        order = order + scatter
        idx = np.nonzero(scatter)[0]
        events += len(idx)
        if connections and len(idx):
            _connect(tallies, bins, rng, batch[idx], pos[idx], dirs[idx], weight[idx], order[idx] == 1, g, eta)
        dirs[idx] = rotate(dirs[idx], sample_henyey_greenstein(g, rng.random(len(idx))), 2 * np.pi * rng.random(len(idx)))
        light = keep & (weight < ROULETTE_WEIGHT)
        survive = rng.random(len(pos)) < ROULETTE_SURVIVAL
        weight = np.where(light & survive, weight / ROULETTE_SURVIVAL, weight)
        keep &= ~(light & ~survive)
        pos, dirs, weight, order, batch = pos[keep], dirs[keep], weight[keep], order[keep], batch[keep]
    shape = (batches, bins.n_r, azimuth_bins, cos_bins)
    norm = 1.0 / per_batch
    tallies = tallies.total().reshape(2, -1)
    return WalkResult((tallies[0] * norm).reshape(shape), (tallies[1] * norm).reshape(shape), escaped * norm,
                      edges, azimuth_bins, cos_bins, per_batch * batches, events, time.perf_counter() - start)


class _Tallies:
    """Deposits kept as (cell, value) lists and binned in chunks: one bincount per many events instead of a
    full-size one per deposit (most events late in a walk are a few photons' among thousands of cells)."""

    CHUNK = 1 << 20

    def __init__(self, size: int) -> None:
        self.sums, self.cells, self.values, self.pending = np.zeros(size), [], [], 0

    def add(self, bins, batch, flat, inside, value, first) -> None:
        """Deposit ``value`` into the single- or multiple-scattering tally of each photon's batch."""
        cell = (~first).astype(np.int64) * (len(self.sums) // 2) + batch * bins.cells + flat
        self.cells.append(cell[inside])
        self.values.append(value[inside])
        self.pending += int(inside.sum())
        if self.pending > self.CHUNK:
            self._flush()

    def _flush(self) -> None:
        if self.cells:
            self.sums += np.bincount(np.concatenate(self.cells), weights=np.concatenate(self.values),
                                     minlength=len(self.sums))
        self.cells, self.values, self.pending = [], [], 0

    def total(self) -> np.ndarray:
        self._flush()
        return self.sums


def _connect(tallies, bins, rng, batch, pos, dirs, weight, first, g, eta) -> None:
    """Note VIII §1 with the exit point sampled through a direction: one from the phase function, one
    cosine-weighted over the upper hemisphere, combined by the balance heuristic (Veach 1997, Eq. 9.4)."""
    n = len(pos)
    depth = -pos[:, 2]
    from_phase = rotate(dirs, sample_henyey_greenstein(g, rng.random(n)), 2 * np.pi * rng.random(n))
    u, v = rng.random(n), 2 * np.pi * rng.random(n)
    sin_t = np.sqrt(u)
    cosine = np.stack([sin_t * np.cos(v), sin_t * np.sin(v), np.sqrt(1.0 - u)], axis=1)
    for w in (from_phase, cosine):
        up = w[:, 2] > 0
        cos_inside = np.where(up, w[:, 2], 1.0)
        d = depth / cos_inside
        x, y = pos[:, 0] + w[:, 0] * d, pos[:, 1] + w[:, 1] * d
        phase = henyey_greenstein(g, np.sum(w * dirs, axis=1))
        transmit = 1.0 - fresnel_reflectance(cos_inside, 1.0 / eta)
        value = np.where(up, weight * phase * np.exp(-d) * transmit / (phase + cos_inside / np.pi), 0.0)
        flat, inside = bins.index(x, y, cos_inside)
        tallies.add(bins, batch, flat, inside & up, value, first)
