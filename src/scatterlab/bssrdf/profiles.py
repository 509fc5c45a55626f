"""Profiles in the plane of incidence: what each model predicts, and what the reference measures.

Profiles are diffuse exitance per unit power transmitted into the medium (m⁻²), the
quantity the Monte Carlo reference bins: 4π C_φ(1/η) S_d for a model. The signed
coordinate x runs along the plane of incidence, x > 0 being forward (away from the light).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from scatterlab.bssrdf.models import MODELS, model_parameters
from scatterlab.bssrdf.fresnel import c_phi
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.reference import ReferenceResult, simulate
from scatterlab.errors import ScatterLabError


@dataclass(frozen=True)
class PlaneProfile:
    x_m: np.ndarray
    exitance: np.ndarray
    error: np.ndarray | None = None


def incident_direction(incidence_deg: float) -> np.ndarray:
    """ωᵢ towards a light in the x–z plane on the −x side, ``incidence_deg`` from the normal."""
    theta = np.radians(incidence_deg)
    return np.array([-np.sin(theta), 0.0, np.cos(theta)])


def model_profiles(medium: Medium, models: Sequence[str], incidence_deg: float, x_m: np.ndarray) -> dict[str, PlaneProfile]:
    """Model exitance along the plane of incidence (scalar medium)."""
    unknown = [m for m in models if m not in MODELS]
    if unknown:
        raise ScatterLabError(f"unknown BSSRDF model(s) {', '.join(unknown)}; choose from {', '.join(MODELS)}")
    n = np.array([0.0, 0.0, 1.0])
    xo = np.stack([x_m, np.zeros_like(x_m), np.zeros_like(x_m)], axis=1)
    wi = incident_direction(incidence_deg)
    factor = 4.0 * np.pi * c_phi(1.0 / medium.eta)
    out = {}
    for name in models:
        params = model_parameters(name, medium, incidence_deg)
        s_d = MODELS[name](medium, np.zeros(3), n, wi, xo, np.broadcast_to(n, xo.shape), params=params)
        out[name] = PlaneProfile(x_m, factor * s_d)
    return out


def cell_profiles(medium: Medium, models: Sequence[str], incidence_deg: float, edges_m: np.ndarray,
                  azimuth_bins: int = 1, *, points: int = 64) -> dict[str, np.ndarray]:
    """Each model's exitance averaged over the cells of the reference's polar grid around xᵢ: radii
    ``edges_m`` × ``azimuth_bins`` equal sectors from φ = 0 (forward); (n_r, n_φ). A midpoint rule in r²
    and in φ (32 azimuths per full turn, at least 4 per sector)."""
    n = np.array([0.0, 0.0, 1.0])
    wi = incident_direction(incidence_deg)
    u = (np.arange(points) + 0.5) / points
    per_sector = max(4, 32 // azimuth_bins)
    factor = 4.0 * np.pi * c_phi(1.0 / medium.eta)
    out = {}
    for name in models:
        params = model_parameters(name, medium, incidence_deg)
        means = np.zeros((len(edges_m) - 1, azimuth_bins))
        for i, (lo, hi) in enumerate(zip(edges_m[:-1], edges_m[1:])):
            for j in range(azimuth_bins):
                phi = (j + (np.arange(per_sector) + 0.5) / per_sector) * (2 * np.pi / azimuth_bins)
                r, p = np.meshgrid(np.sqrt(lo * lo + u * (hi * hi - lo * lo)), phi)
                xo = np.stack([(r * np.cos(p)).ravel(), (r * np.sin(p)).ravel(), np.zeros(r.size)], axis=1)
                means[i, j] = np.mean(MODELS[name](medium, np.zeros(3), n, wi, xo, np.broadcast_to(n, xo.shape),
                                                   params=params))
        out[name] = factor * means
    return out


def annulus_profiles(medium: Medium, models: Sequence[str], incidence_deg: float, edges_m: np.ndarray,
                     *, points: int = 64) -> dict[str, np.ndarray]:
    """Each model's exitance averaged over the annuli ``edges_m`` around xᵢ (what the reference's
    azimuth-averaged bins measure)."""
    return {k: v[:, 0] for k, v in cell_profiles(medium, models, incidence_deg, edges_m, 1, points=points).items()}


def reference_profile(result: ReferenceResult, kind: str = "total") -> PlaneProfile:
    """The reference's exitance in the forward (φ ≈ 0) and backward (φ ≈ π) azimuth bins."""
    mean, error = result.exitance(kind)
    bins = len(result.azimuth_edges) - 1
    if bins % 2:
        raise ScatterLabError("plane-of-incidence profiles need an even number of azimuth bins")
    forward, backward = 0, bins // 2
    r = result.radius_centres_m
    x = np.concatenate([-r[::-1], r])
    return PlaneProfile(x, np.concatenate([mean[::-1, backward], mean[:, forward]]),
                        np.concatenate([error[::-1, backward], error[:, forward]]))


def profiles(medium: Medium, models: Sequence[str], incidence_deg: float, *, extent_mfp: float = 8.0,
             reference: bool = False, walks: int = 200_000, seed: int = 0):
    """Model profiles on a fine grid and, optionally, a reference simulated for the same medium."""
    mfp = 1.0 / float(medium.reduced_sigma_t)
    x = np.linspace(-extent_mfp * mfp, extent_mfp * mfp, 401)
    x = x[np.abs(x) > 1e-3 * mfp]
    result = None
    if reference:
        edges = np.linspace(0.0, extent_mfp * mfp, int(2 * extent_mfp) + 1)
        result = simulate(medium, incidence_deg=incidence_deg, walks=walks, radius_edges_m=edges,
                          azimuth_bins=16, batches=16, seed=seed)
    return model_profiles(medium, models, incidence_deg, x), result
