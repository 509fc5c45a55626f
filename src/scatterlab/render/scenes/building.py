"""Pieces every scene builder needs: homogeneous media in Mitsuba's RGB convention, dielectrics, orbits."""

from __future__ import annotations

import math

import numpy as np


def medium_values(sigma_s: np.ndarray, sigma_a: np.ndarray) -> tuple[list[float], list[float], float]:
    """(σt / scale, albedo, scale): Mitsuba's RGB values must lie in [0, 1], so σt is normalised."""
    sigma_t = np.asarray(sigma_s, float) + np.asarray(sigma_a, float)
    scale = float(sigma_t.max()) if sigma_t.max() > 0 else 1.0
    albedo = np.divide(np.asarray(sigma_s, float), sigma_t, out=np.zeros(3), where=sigma_t > 0)
    return (sigma_t / scale).tolist(), albedo.tolist(), scale


#: Mitsuba's spectral variants sample wavelengths in [360, 830] nm: a spectrum's end values are held to there.
MITSUBA_WAVELENGTH_RANGE_NM = (360.0, 830.0)


def spectral_medium_values(wavelength_nm: np.ndarray, sigma_s: np.ndarray,
                           sigma_a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(wavelengths, σt / scale, albedo, scale) of spectra, their end values extended to Mitsuba's range."""
    wavelength = np.asarray(wavelength_nm, float)
    low, high = MITSUBA_WAVELENGTH_RANGE_NM
    pad = lambda v: np.concatenate([[v[0]] if wavelength[0] > low else [], v,  # noqa: E731
                                    [v[-1]] if wavelength[-1] < high else []])
    sigma_s, sigma_a = np.asarray(sigma_s, float), np.asarray(sigma_a, float)
    sigma_t = sigma_s + sigma_a
    scale = float(sigma_t.max()) if sigma_t.max() > 0 else 1.0
    albedo = np.divide(sigma_s, sigma_t, out=np.zeros_like(sigma_t), where=sigma_t > 0)
    grid = pad(wavelength)
    grid[0], grid[-1] = min(grid[0], low), max(grid[-1], high)
    return grid, pad(sigma_t / scale), pad(albedo), scale


def homogeneous_medium(mi, sigma_s: np.ndarray, sigma_a: np.ndarray, g: float, wavelength_nm: np.ndarray | None = None):
    """Homogeneous medium with a Henyey–Greenstein phase function: RGB coefficients, or spectra on
    ``wavelength_nm`` (for a spectral variant: they feed its medium directly, no band averaging)."""
    if wavelength_nm is None:
        sigma_t, albedo, scale = medium_values(sigma_s, sigma_a)
        values = {"sigma_t": {"type": "rgb", "value": sigma_t}, "albedo": {"type": "rgb", "value": albedo}}
    else:
        grid, sigma_t, albedo, scale = spectral_medium_values(wavelength_nm, sigma_s, sigma_a)
        values = {name: {"type": "spectrum", "value": [(float(w), float(v)) for w, v in zip(grid, spectrum)]}
                  for name, spectrum in (("sigma_t", sigma_t), ("albedo", albedo))}
    return mi.load_dict({"type": "homogeneous", **values, "scale": scale, "phase": {"type": "hg", "g": float(g)}})


def volume_object(mi, sigma_s: np.ndarray, sigma_a: np.ndarray, g: float, eta: float) -> tuple:
    """(boundary BSDF, interior medium) of an object rendered as the volume ground truth: a homogeneous
    medium (σs, σa in m⁻¹, Henyey–Greenstein g) inside a smooth dielectric of relative index ``eta``."""
    return dielectric(mi, eta, 1.0), homogeneous_medium(mi, np.asarray(sigma_s, float), np.asarray(sigma_a, float), g)


def white_radiance(value: float) -> dict:
    """A white emitter's radiance: RGB (value, value, value) — the working space's equal-energy white — or, in
    a spectral variant, the same equal-energy (flat) spectrum (Mitsuba would turn RGB white into D65)."""
    from scatterlab.render.backend import is_spectral

    if is_spectral():
        return {"type": "spectrum", "value": float(value)}
    return {"type": "rgb", "value": [float(value)] * 3}


def dielectric(mi, inside: float, outside: float):
    """A smooth dielectric interface with indices ``inside`` / ``outside``."""
    return mi.load_dict({"type": "dielectric", "int_ior": float(inside), "ext_ior": float(outside)})


def environment_map(mi, filename: str, scale: float, rotation_deg: float = 0.0) -> dict:
    """A latitude–longitude EXR environment in ScatterLab's z-up world: Mitsuba's ``envmap`` has +y up,
    so it is turned +90° about x (the map's top row is the zenith, +z), then ``rotation_deg`` about z."""
    to_world = mi.ScalarTransform4f().rotate([0, 0, 1], float(rotation_deg)) @ mi.ScalarTransform4f().rotate([1, 0, 0], 90.0)
    return {"type": "envmap", "filename": str(filename), "scale": float(scale), "to_world": to_world}


def orbit(target: np.ndarray, distance: float, elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """A point ``distance`` from ``target`` at an elevation and an azimuth (0° looks along +y, from −y)."""
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    return target + distance * np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el), math.sin(el)])
