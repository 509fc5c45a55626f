"""Environment light as order-2 spherical harmonics, for paper V's ambient term ρ · E(n)/π.

Ramamoorthi & Hanrahan 2001 ("An efficient representation for irradiance environment maps"):
the irradiance E(n) = ∫ L(ω) max(0, n·ω) dω of a distant environment is, to within a few per
cent, Σ_{l≤2} Â_l L_lm Y_lm(n) with Â₀ = π, Â₁ = 2π/3, Â₂ = π/4 and L_lm the environment's
projections on the nine real spherical harmonics Y_lm (their Eq. 3, 7 and 12). A surface of
bihemispherical reflectance ρ then reflects ρ E(n)/π under it (paper V §3: "standard spherical
harmonics multiplied by the bihemispherical reflectance ρ").

Maps are latitude–longitude images in ScatterLab's z-up world, as :func:`scatterlab.render.scenes.
building.environment_map` places them: row 0 is the zenith, a pixel at polar angle θ and column
angle φ looks along (sin θ sin φ, sin θ cos φ, cos θ). The projection is exact for the
piecewise-constant map: each basis function is integrated in closed form over each pixel's
band of z = cos θ and its range of φ (so a constant map gives E = πL to rounding).
"""

from __future__ import annotations

import numpy as np

from scatterlab.errors import ScatterLabError

#: Normalisation constants of the real spherical harmonics up to l = 2 (R&H 2001, Eq. 3: 0.282095,
#: 0.488603, 1.092548, 0.315392, 0.546274), in closed form so that a constant map gives E = πL exactly.
_C0, _C1, _C2 = 0.5 / np.sqrt(np.pi), np.sqrt(3 / (4 * np.pi)), np.sqrt(15 / (4 * np.pi))
_C3, _C4 = np.sqrt(5 / (16 * np.pi)), np.sqrt(15 / (16 * np.pi))
#: Â_l per coefficient, in the order of :func:`basis` (R&H 2001, Eq. 8).
CONVOLUTION = np.array([np.pi] + [2 * np.pi / 3] * 3 + [np.pi / 4] * 5)


def basis(directions: np.ndarray) -> np.ndarray:
    """The nine real spherical harmonics at unit ``directions`` (…, 3), shape (…, 9), in the order
    Y00, Y1−1 (y), Y10 (z), Y11 (x), Y2−2 (xy), Y2−1 (yz), Y20 (3z²−1), Y21 (xz), Y22 (x²−y²)."""
    d = np.asarray(directions, float)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([np.full_like(x, _C0), _C1 * y, _C1 * z, _C1 * x, _C2 * x * y, _C2 * y * z,
                     _C3 * (3 * z * z - 1), _C2 * x * z, _C4 * (x * x - y * y)], axis=-1)


def _band_integrals(height: int) -> np.ndarray:
    """∫ g(z) dz over each row's band of z = cos θ for the θ-parts g of the basis, shape (height, 6):
    1, z, s = √(1−z²), 1−z², z·s, 3z²−1 (closed-form antiderivatives)."""
    z = np.cos(np.linspace(0, np.pi, height + 1))
    s = np.sqrt(np.clip(1 - z * z, 0, None))
    anti = np.stack([z, z * z / 2, (z * s + np.arcsin(np.clip(z, -1, 1))) / 2, z - z**3 / 3, -(s**3) / 3, z**3 - z], -1)
    return anti[:-1] - anti[1:]  # z falls as θ grows: integrate from the band's lower z to its upper


def _column_integrals(width: int) -> np.ndarray:
    """∫ h(φ) dφ over each column for the φ-parts h of the basis, shape (width, 5):
    1, cos φ, sin φ, sin φ cos φ, cos 2φ."""
    p = np.linspace(0, 2 * np.pi, width + 1)
    anti = np.stack([p, np.sin(p), -np.cos(p), np.sin(p) ** 2 / 2, np.sin(2 * p) / 2], -1)
    return anti[1:] - anti[:-1]


def project(environment: np.ndarray) -> np.ndarray:
    """L_lm (9, 3): the order-2 projection of a latitude–longitude map (H, 2H, 3) of radiances,
    exact for the map taken as constant over each pixel."""
    env = np.asarray(environment, float)
    if env.ndim != 3 or env.shape[2] != 3 or env.shape[1] != 2 * env.shape[0] or env.shape[0] < 2:
        raise ScatterLabError(f"a latitude–longitude environment is (H, 2H, 3) RGB, twice as wide as high; got {env.shape}")
    if not np.all(np.isfinite(env)) or np.any(env < 0):
        raise ScatterLabError("environment radiances must be finite and ≥ 0")
    g, h = _band_integrals(env.shape[0]), _column_integrals(env.shape[1])
    one, z, s, one_z2, zs, p20 = (g[:, k] for k in range(6))
    const, cos, sin, sincos, cos2 = (h[:, k] for k in range(5))
    # each basis function as (θ-part, φ-part): x = s·sin φ, y = s·cos φ; x² − y² = −(1−z²) cos 2φ
    parts = [(_C0 * one, const), (_C1 * s, cos), (_C1 * z, const), (_C1 * s, sin), (_C2 * one_z2, sincos),
             (_C2 * zs, cos), (_C3 * p20, const), (_C2 * zs, sin), (-_C4 * one_z2, cos2)]
    return np.stack([np.einsum("i,j,ijc->c", rows, columns, env) for rows, columns in parts])


def irradiance(coefficients: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """E(n) (…, 3) from the projection :func:`project` (R&H 2001, Eq. 12)."""
    return np.einsum("...k,kc->...c", basis(normals), CONVOLUTION[:, None] * np.asarray(coefficients, float))


def ambient(coefficients: np.ndarray, normals: np.ndarray, reflectance: np.ndarray) -> np.ndarray:
    """Paper V's ambient radiance ρ · E(n)/π (…, 3) of a surface of bihemispherical reflectance ρ (3,)."""
    return np.asarray(reflectance, float) * irradiance(coefficients, normals) / np.pi


def shader_coefficients(coefficients: np.ndarray) -> list[list[float]]:
    """The nine RGB coefficients with Â_l/π folded in, as the page's shader sums them with :func:`basis`
    (so that ambient = ρ · Σ_k c_k Y_k(n))."""
    return (CONVOLUTION[:, None] / np.pi * np.asarray(coefficients, float)).tolist()


def world_directions(height: int) -> np.ndarray:
    """Unit directions (height, 2·height, 3) of a map's pixel centres in the z-up world (see the module):
    the map's own y-up directions turned +90° about x, as the renderer turns the map."""
    from scatterlab.capture.probe import map_directions

    local = map_directions(2 * height)
    return np.stack([local[..., 0], -local[..., 2], local[..., 1]], axis=-1)
