"""Synthetic MERL-format tables from analytic BRDFs, so databases, tests and demos run without MERL data.

Each table is a Lambertian base plus one microfacet lobe (Walter et al. 2007):
f = k_d (1 − F₀)/π + D_GGX(h; α) G₂(ωᵢ, ωₒ; α) F_Schlick(ωᵢ·h; F₀) / (4 cos θᵢ cos θₒ), with
Smith's height-uncorrelated G₂ = G₁(ωᵢ) G₁(ωₒ). The diffuse part is scaled by (1 − F₀) so
that no channel reflects more than it receives (a test checks every table's albedo ≤ 1); F₀ = 0
means no lobe at all (Schlick's grazing term would otherwise add one). Bin centres below the
horizon are stored as unmeasured, as in measured tables: continuing the lobe there (with ∣cos θ∣)
put values of 1/(4 cos θᵢ cos θₒ) → ∞ next to grazing pairs and a polished metal's albedo at
85° came out 1.2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scatterlab.brdf.merl import MerlBRDF, tabulate
from scatterlab.errors import ScatterLabError

_MIN_COS = 1e-3


@dataclass(frozen=True)
class AnalyticBRDF:
    """Diffuse colour ``k_d``, specular colour ``f0`` (Schlick's F₀) and GGX roughness ``alpha``."""

    k_d: tuple[float, float, float]
    f0: tuple[float, float, float]
    alpha: float

    def __post_init__(self) -> None:
        for name in ("k_d", "f0"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (3,) or np.any(value < 0) or np.any(value > 1):
                raise ScatterLabError(f"{name} must be three values in [0, 1], got {getattr(self, name)!r}")
        if not 0.005 <= self.alpha <= 1.0:
            raise ScatterLabError(f"alpha must be in [0.005, 1], got {self.alpha!r}")

    def __call__(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """f(ωᵢ, ωₒ) in sr⁻¹, shape (…, 3); −1 below the horizon (unmeasured)."""
        wi, wo = np.asarray(wi, float), np.asarray(wo, float)
        cos_i = np.maximum(wi[..., 2], _MIN_COS)
        cos_o = np.maximum(wo[..., 2], _MIN_COS)
        h = wi + wo
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        cos_h = np.clip(np.abs(h[..., 2]), 0.0, 1.0)
        a2 = self.alpha**2
        d = a2 / (np.pi * ((a2 - 1.0) * cos_h**2 + 1.0) ** 2)
        g = self._g1(cos_i) * self._g1(cos_o)
        f0 = np.asarray(self.f0)
        fresnel = f0 + (1.0 - f0) * (1.0 - np.clip(np.sum(wi * h, axis=-1), 0.0, 1.0))[..., None] ** 5
        specular = (d * g / (4.0 * cos_i * cos_o))[..., None] * np.where(f0 > 0, fresnel, 0.0)
        value = np.asarray(self.k_d) * (1.0 - f0) / np.pi + specular
        below = (wi[..., 2] <= 0) | (wo[..., 2] <= 0)
        return np.where(below[..., None], -1.0, value)  # negative: unmeasured, in the table's convention

    def _g1(self, cos: np.ndarray) -> np.ndarray:
        tan2 = (1.0 - cos**2) / cos**2
        return 2.0 / (1.0 + np.sqrt(1.0 + self.alpha**2 * tan2))

    def table(self, name: str = "") -> MerlBRDF:
        return tabulate(self, name)


#: Named tables: from a matte white to a glossy coloured plastic and a rough metal.
PRESETS: dict[str, AnalyticBRDF] = {
    "white-lambert": AnalyticBRDF((0.8, 0.8, 0.8), (0.0, 0.0, 0.0), 1.0),
    "red-plastic": AnalyticBRDF((0.7, 0.08, 0.05), (0.04, 0.04, 0.04), 0.15),
    "blue-satin": AnalyticBRDF((0.05, 0.15, 0.6), (0.04, 0.04, 0.04), 0.4),
    "rough-gold": AnalyticBRDF((0.0, 0.0, 0.0), (1.0, 0.78, 0.34), 0.35),
    "polished-steel": AnalyticBRDF((0.0, 0.0, 0.0), (0.56, 0.57, 0.58), 0.05),
}


def family(count: int, seed: int = 0) -> list[tuple[str, AnalyticBRDF]]:
    """``count`` seeded random BRDFs, rough to glossy, dielectric-like and metal-like."""
    if not (isinstance(count, int) and 1 <= count <= 1000):
        raise ScatterLabError(f"a family has 1 to 1000 members, got {count!r}")
    rng = np.random.default_rng(seed)
    members = []
    for i in range(count):
        metal = rng.random() < 0.3
        alpha = float(np.exp(rng.uniform(np.log(0.03), np.log(0.8))))
        if metal:
            brdf = AnalyticBRDF((0.0, 0.0, 0.0), tuple(rng.uniform(0.4, 1.0, 3)), alpha)
        else:
            brdf = AnalyticBRDF(tuple(rng.uniform(0.02, 0.9, 3)), (0.04,) * 3, alpha)
        members.append((f"synthetic-{seed}-{i:03d}", brdf))
    return members
