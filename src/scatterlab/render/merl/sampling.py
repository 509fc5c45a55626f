"""Tabulated importance sampling of a MERL table over the half vector.

For each of a few dozen incidence angles θᵢ (with ωᵢ in the xz plane: the table is isotropic), a
2D table holds the product f(ωᵢ, ωₒ) cos θₒ (mean of the channels) times the Jacobian of the map
from the unit square to outgoing directions; :class:`mitsuba.MarginalContinuous2D1` samples it
and interpolates it bilinearly in the square and linearly in θᵢ, and its ``eval`` gives the same
density, so ``sample`` and ``pdf`` agree by construction. The map (u, v) → h uses the format's
own θ_h = (π/2) v² (resolution at the specular peak) and φ_h = π u on one half (the lobe is
symmetric about the plane of incidence; a coin picks the side), and ωₒ = 2(ωᵢ·h)h − ωᵢ:

    dω_h = sin θ_h · π v · π du dv,   dωₒ = 4 ∣ωₒ·h∣ dω_h,   p(ωₒ) = ½ p_uv / (4 ∣ωₒ·h∣ π² v sin θ_h).

In half-vector space a microfacet lobe stays at the normal whatever θᵢ is, so linear
interpolation in θᵢ is accurate. Each table is a mixture: a fraction :data:`DEFENSIVE_FRACTION`
is cos θₒ times the Jacobian — cosine-weighted directions (defensive sampling, Hesterberg 1995) —
so the density is positive over the whole hemisphere even where the nodes miss a narrow feature,
and one table look-up gives the density (no second distribution to mix in).
"""

from __future__ import annotations

from typing import Any, Callable

import drjit as dr
import mitsuba as mi
import numpy as np

#: The cosine-weighted (defensive) share of each table's mixture.
DEFENSIVE_FRACTION = 0.1
#: Incidence angles of the tables (uniform in θᵢ up to 89.5°), and each table's (v, u) nodes.
INCIDENCE_ANGLES = 32
GRID = (64, 32)


def _half_vector(uv: Any, theta_i: Any, phi_i_cos: Any, phi_i_sin: Any, mirror: Any) -> Any:
    theta_h = (dr.pi / 2) * uv.y * uv.y
    phi_h = dr.pi * uv.x
    sin_h = dr.sin(theta_h)
    local = mi.Vector3f(sin_h * dr.cos(phi_h), dr.select(mirror, -1.0, 1.0) * sin_h * dr.sin(phi_h), dr.cos(theta_h))
    return mi.Vector3f(phi_i_cos * local.x - phi_i_sin * local.y, phi_i_sin * local.x + phi_i_cos * local.y, local.z)


def _azimuth(wi: Any) -> tuple[Any, Any]:
    r = dr.safe_sqrt(wi.x * wi.x + wi.y * wi.y)
    ok = r > 1e-7
    return dr.select(ok, wi.x / dr.maximum(r, 1e-7), 1.0), dr.select(ok, wi.y / dr.maximum(r, 1e-7), 0.0)


def _jacobian(uv: Any, wo: Any, h: Any) -> Any:
    """dωₒ / (du dv) on one half of the domain."""
    return 4.0 * dr.abs(dr.dot(wo, h)) * dr.pi * dr.pi * uv.y * dr.sin((dr.pi / 2) * uv.y * uv.y)


def _unit_mean(tables: np.ndarray) -> np.ndarray:
    mean = tables.mean(axis=(1, 2), keepdims=True)
    return tables / np.where(mean > 0, mean, 1.0)


class HalfVectorSampler:
    """Sample and evaluate p(ωₒ | ωᵢ) ∝ f cos θₒ of a BRDF given as ``brdf(wi, wo) -> Color3f``."""

    def __init__(self, brdf: Callable[[Any, Any], Any]) -> None:
        rows, cols = GRID
        self.angles = np.linspace(0.0, np.radians(89.5), INCIDENCE_ANGLES)
        k, j, i = np.meshgrid(np.arange(INCIDENCE_ANGLES), np.arange(rows), np.arange(cols), indexing="ij")
        theta_i = mi.Float(self.angles[k].ravel())
        uv = mi.Point2f(mi.Float((i / (cols - 1)).ravel()), mi.Float((j / (rows - 1)).ravel()))
        wi = mi.Vector3f(dr.sin(theta_i), 0.0, dr.cos(theta_i))
        h = _half_vector(uv, theta_i, mi.Float(1.0), mi.Float(0.0), mi.Bool(False))
        wo = 2.0 * dr.dot(wi, h) * h - wi
        f = brdf(wi, wo)
        cosine = dr.maximum(wo.z, 0.0) * _jacobian(uv, wo, h)
        shape = (INCIDENCE_ANGLES, rows, cols)
        lobe = np.array((f.x + f.y + f.z) / 3.0 * cosine, dtype=np.float64).reshape(shape)
        cosine = np.array(cosine, dtype=np.float64).reshape(shape)
        data = (1.0 - DEFENSIVE_FRACTION) * _unit_mean(lobe) + DEFENSIVE_FRACTION * _unit_mean(cosine)
        self.distribution = mi.MarginalContinuous2D1(data.astype(np.float32), [self.angles.tolist()])

    def _theta_i(self, wi: Any) -> Any:
        return dr.clip(dr.safe_acos(wi.z), 0.0, float(self.angles[-1]))

    def sample(self, wi: Any, sample1: Any, sample2: Any, active: Any = True) -> tuple[Any, Any]:
        """(ωₒ, its density :meth:`pdf`); ``sample1`` picks the side. Below the horizon ωₒ is invalid."""
        theta_i = self._theta_i(wi)
        uv, density = self.distribution.sample(sample2, [theta_i], active)
        cos_phi, sin_phi = _azimuth(wi)
        h = _half_vector(uv, theta_i, cos_phi, sin_phi, sample1 < 0.5)
        wo = 2.0 * dr.dot(wi, h) * h - wi
        return wo, self._density(uv, density, wi, wo, h, active)

    @staticmethod
    def _density(uv: Any, density: Any, wi: Any, wo: Any, h: Any, active: Any) -> Any:
        jacobian = _jacobian(uv, wo, h)
        value = dr.select(jacobian > 1e-12, 0.5 * density / dr.maximum(jacobian, 1e-12), 0.0)
        return dr.select(active & (wi.z > 0) & (wo.z > 0), value, 0.0)

    def pdf(self, wi: Any, wo: Any, active: Any = True) -> Any:
        """The density per solid angle of ωₒ (0 below the horizon)."""
        h = dr.normalize(wi + wo)
        cos_phi, sin_phi = _azimuth(wi)
        local_x, local_y = cos_phi * h.x + sin_phi * h.y, -sin_phi * h.x + cos_phi * h.y
        uv = mi.Point2f(dr.abs(dr.atan2(local_y, local_x)) / dr.pi, dr.safe_sqrt(dr.safe_acos(h.z) * (2.0 / dr.pi)))
        density = self.distribution.eval(uv, [self._theta_i(wi)], active)
        return self._density(uv, density, wi, wo, h, active)
