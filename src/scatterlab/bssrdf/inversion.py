"""From an artist's parameters to coefficients: a diffuse albedo and a mean free path → σs, σa.

The total diffuse reflectance R_d of every model depends on the reduced albedo α′ = σs′/σt′ and
the relative index η alone (all lengths scale with 1/σt′; tested for g too), and rises
monotonically with α′. :func:`reduced_albedo` inverts it from a table of each model's own R_d
(closed forms for the standard and better dipoles, quadrature for the directional dipole and
photon beam diffusion, :mod:`scatterlab.bssrdf.reflectance`) on nodes uniform in u = √(1 − α′)
by monotone cubic (PCHIP) interpolation of u against R_d. The table spans α′ from 10⁻³ to 0.99999:
the directional dipole's R_d does not fall to 0 with the albedo (0.148 at α′ = 10⁻³, η = 1.3), so
darker albedos have no directional-dipole medium; the error says which range a model covers. Jensen & Buhler (2002, §4) then fix the
scale by the diffuse mean free path ℓ_d = 1/σ_tr: σ_tr = √(3 σa σt′) gives
σt′ = 1/(ℓ_d √(3(1 − α′))), σs′ = α′σt′, σa = (1 − α′)σt′, and σs = σs′/(1 − g).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from scatterlab.bssrdf.models import ANALYTIC, check_model
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.reflectance import analytic_diffuse_reflectance, total_diffuse_reflectance
from scatterlab.errors import ScatterLabError

#: Table nodes: α′ = 1 − u² for u uniform in [U_MIN, U_MAX] (dense where R_d climbs steeply near α′ = 1).
NODES, U_MIN, U_MAX = 96, 3e-3, 1.0 - 5e-4
#: Nodes of the render kernels' table, uniform in R_d, interpolated linearly (round trip within 10⁻⁴, tested).
KERNEL_NODES = 2048


def reflectance_of_albedo(model: str, alpha_prime: np.ndarray, eta: float) -> np.ndarray:
    """R_d of ``model`` for reduced albedos ``alpha_prime`` (σt′ = 1, g = 0) at relative index ``eta``."""
    alpha = np.atleast_1d(np.asarray(alpha_prime, dtype=float))
    medium = Medium(sigma_s=alpha, sigma_a=1.0 - alpha, g=np.zeros_like(alpha), eta=float(eta))
    if model in ("standard", "better"):
        return analytic_diffuse_reflectance(model, medium)
    return total_diffuse_reflectance(model, medium)


@lru_cache(maxsize=32)
def reflectance_table(model: str, eta: float) -> tuple[np.ndarray, np.ndarray]:
    """(α′ nodes, R_d at them), increasing; cached per model and index."""
    if model not in ANALYTIC:
        check_model(model)
        raise ScatterLabError(f"an artist's albedo and mfp are inverted through a closed-form model's R_d "
                              f"({', '.join(ANALYTIC)}); give the {model} model sigma_s, sigma_a and g")
    u = np.linspace(U_MIN, U_MAX, NODES)
    alpha = (1.0 - u**2)[::-1]
    rd = reflectance_of_albedo(model, alpha, eta)
    if np.any(np.diff(rd) <= 0):
        raise ScatterLabError(f"the {model} model's R_d does not rise with the albedo at η = {eta}: no inversion")
    return alpha, rd


def reduced_albedo(reflectance: np.ndarray, model: str, eta: float) -> np.ndarray:
    """α′ whose total diffuse reflectance under ``model`` is ``reflectance`` (per value)."""
    from scipy.interpolate import PchipInterpolator

    alpha, rd = reflectance_table(model, float(eta))
    target = np.asarray(reflectance, dtype=float)
    if np.any(~np.isfinite(target)) or np.any(target < rd[0]) or np.any(target > rd[-1]):
        raise ScatterLabError(f"a diffuse albedo under the {model} model must lie in [{rd[0]:.4g}, {rd[-1]:.4g}] "
                              f"at η = {eta:g}, got {np.asarray(reflectance).tolist()}")
    u = PchipInterpolator(rd, np.sqrt(1.0 - alpha))(target)
    return 1.0 - u**2


def kernel_table(model: str, eta: float, nodes: int = KERNEL_NODES) -> tuple[float, float, np.ndarray]:
    """(R_d at the first node, R_d at the last, u = √(1 − α′) on ``nodes`` values of R_d uniform between them):
    the inversion as a table a render kernel interpolates linearly per texel."""
    _, rd = reflectance_table(model, float(eta))
    grid = np.linspace(rd[0], rd[-1], int(nodes))
    return float(rd[0]), float(rd[-1]), np.sqrt(1.0 - reduced_albedo(grid, model, eta))


def artist_coefficients(alpha_prime, mean_free_path_m, g, sqrt=np.sqrt) -> tuple:
    """(σs, σa) of reduced albedo α′, diffuse mean free path ℓ_d = 1/σ_tr and asymmetry g (Jensen & Buhler
    2002 §4: σ_tr = √(3σa σt′) gives σt′ = 1/(ℓ_d √(3(1 − α′)))); any array type with its ``sqrt``."""
    reduced_t = 1.0 / (mean_free_path_m * sqrt(3.0 * (1.0 - alpha_prime)))
    return alpha_prime * reduced_t / (1.0 - g), (1.0 - alpha_prime) * reduced_t


def artist_medium(albedo: np.ndarray, mean_free_path_m: np.ndarray, *, model: str = "directional", eta: float = 1.3,
                  g: np.ndarray | float = 0.0) -> Medium:
    """The medium whose ``model`` R_d is ``albedo`` and whose diffuse mean free path 1/σ_tr is ``mean_free_path_m``
    (per channel), with asymmetry ``g`` (Jensen & Buhler 2002 §4)."""
    albedo = np.atleast_1d(np.asarray(albedo, dtype=float))
    path = np.broadcast_to(np.asarray(mean_free_path_m, dtype=float), albedo.shape)
    g = np.broadcast_to(np.asarray(g, dtype=float), albedo.shape)
    if np.any(~np.isfinite(path)) or np.any(path <= 0):
        raise ScatterLabError(f"the mean free path must be > 0 m, got {np.asarray(mean_free_path_m).tolist()}")
    if np.any(np.abs(g) >= 1):
        raise ScatterLabError(f"g must lie in (−1, 1), got {g.tolist()}")
    sigma_s, sigma_a = artist_coefficients(reduced_albedo(albedo, model, eta), path, g)
    return Medium(sigma_s=sigma_s, sigma_a=sigma_a, g=np.array(g), eta=float(eta))
