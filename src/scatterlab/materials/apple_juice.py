"""Cloudy apple juice appearance model (thesis paper I, Dal Corso et al. 2016).

Unfiltered press juice modelled as browned apple-flesh particles in clarified juice:

* host: n′ = n′_water + 0.0016 dl/g · X for soluble solids X (Genovese & Lozano 2006),
  n″ from the absorbance of browned clarified juice (Beveridge et al. 1986, blended
  into water toward the red), per storage period (paper I, Table 1);
* particles: n′ = 1.487 (Benitez et al. 2007), n″ of bruised apple tissue
  (Lu et al. 2010 / Saeys et al. 2008; Table 1);
* sizes: the bimodal volume distribution of a centrifuged juice (Zimmer et al. 1994,
  Beveridge 2002) on 40 bins of log₁₀ D ∈ [−1, 2] (D in µm), fine fraction carrying
  117/315 of the particle volume; volume fraction φ = C / (1.25 g/ml).

Storage periods between the table's columns interpolate the host's n″ linearly in
days (4 → 9.5 → 27 days); the peeled variant exists only at 9.5 days.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from scatterlab._validate import finite_in_range
from scatterlab.color import THESIS_WAVELENGTHS_NM
from scatterlab.errors import ScatterLabError
from scatterlab.materials.liquids import LiquidModel, LiquidParameter
from scatterlab.optics import (
    ParticleComponent,
    SizeDistribution,
    SpectralOptics,
    bulk_optical_properties,
    from_volume_weights,
    tabulated,
    water_index_real,
)
from scatterlab.optics.mie import HostAbsorption

_TABLE_NM = np.arange(375.0, 776.0, 25.0)
# Paper I, Table 1: n″ of the host per storage period and of the particles.
_HOST_IMAG = {
    4.0: [1.58e-6, 1.69e-6, 6.78e-7, 4.47e-7, 4.08e-7, 3.97e-7, 3.51e-7, 2.53e-7, 1.67e-7,
          1.06e-7, 6.78e-8, 4.74e-8, 3.70e-8, 3.48e-8, 8.59e-8, 1.47e-7, 1.49e-7],
    9.5: [1.03e-6, 1.10e-6, 8.92e-7, 8.25e-7, 7.18e-7, 5.50e-7, 3.65e-7, 2.43e-7, 1.67e-7,
          1.13e-7, 8.22e-8, 6.23e-8, 4.63e-8, 3.48e-8, 8.59e-8, 1.47e-7, 1.49e-7],
    27.0: [3.20e-6, 3.41e-6, 2.78e-6, 2.68e-6, 2.19e-6, 1.44e-6, 8.71e-7, 5.05e-7, 3.09e-7,
           1.90e-7, 1.18e-7, 7.22e-8, 4.58e-8, 3.48e-8, 8.59e-8, 1.47e-7, 1.49e-7],
}
_HOST_IMAG_PEELED = [2.20e-6, 2.35e-6, 1.39e-6, 1.17e-6, 9.79e-7, 7.33e-7, 5.06e-7, 3.04e-7, 1.84e-7,
                     1.13e-7, 7.64e-8, 5.24e-8, 3.91e-8, 3.48e-8, 8.59e-8, 1.47e-7, 1.49e-7]
_PARTICLE_IMAG = [1.14e-5, 1.02e-5, 1.08e-5, 1.15e-5, 9.83e-6, 8.36e-6, 3.59e-6, 2.54e-6, 1.92e-6,
                  1.52e-6, 1.41e-6, 1.47e-6, 1.78e-6, 6.13e-7, 2.08e-7, 1.78e-7, 1.58e-7]

STORAGE_DAYS = tuple(sorted(_HOST_IMAG))
PEELED_STORAGE_DAYS = 9.5
PARTICLE_INDEX_REAL = 1.487  # Benitez et al. 2007
SOLUBLE_SOLIDS_INDEX_SLOPE = 0.0016  # dl/g, Genovese & Lozano 2006 (paper I, §2)
DEFAULT_SOLUBLE_SOLIDS_G_PER_DL = 11.25
APPLE_TISSUE_DENSITY_G_PER_ML = 1.25
FINE_VOLUME_SHARE = 117.0 / (117.0 + 198.0)
MAX_CONCENTRATION_G_PER_L = 100.0  # φ = 8 %: beyond it independent scattering fails
MAX_SOLUBLE_SOLIDS_G_PER_DL = 40.0


def _host_table(storage_days: float, peeled: bool):
    if peeled:
        if storage_days != PEELED_STORAGE_DAYS:
            raise ScatterLabError(f"the peeled variant is only measured at {PEELED_STORAGE_DAYS:g} storage days, got {storage_days:g}")
        return tabulated("apple juice host n″ (9.5 days, peeled)", _TABLE_NM, _HOST_IMAG_PEELED)
    days = finite_in_range("storage period", storage_days, STORAGE_DAYS[0], STORAGE_DAYS[-1], unit="days")
    upper = next(d for d in STORAGE_DAYS[1:] if days <= d)
    lower = STORAGE_DAYS[STORAGE_DAYS.index(upper) - 1]
    t = (days - lower) / (upper - lower)
    values = (1 - t) * np.array(_HOST_IMAG[lower]) + t * np.array(_HOST_IMAG[upper])
    return tabulated(f"apple juice host n″ ({days:g} days)", _TABLE_NM, values)


def host_index(
    wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM,
    *,
    storage_days: float = 4.0,
    peeled: bool = False,
    soluble_solids_g_per_dl: float = DEFAULT_SOLUBLE_SOLIDS_G_PER_DL,
) -> np.ndarray:
    """Complex index of clarified apple juice (paper I, §2 and Table 1)."""
    x = finite_in_range("soluble solids", soluble_solids_g_per_dl, 0.0, MAX_SOLUBLE_SOLIDS_G_PER_DL, unit="g/dl")
    imag = _host_table(float(storage_days), peeled)(wavelength_nm)
    return water_index_real(wavelength_nm) + SOLUBLE_SOLIDS_INDEX_SLOPE * x + 1j * imag


def particle_index(wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM) -> np.ndarray:
    """Complex index of browned apple flesh (paper I, §2 and Table 1)."""
    return PARTICLE_INDEX_REAL + 1j * _particle_imag()(wavelength_nm)


@lru_cache(maxsize=1)
def _particle_imag():
    return tabulated("apple particle n″", _TABLE_NM, _PARTICLE_IMAG)


def _fine_weights(log_d: np.ndarray) -> np.ndarray:
    return 0.133 * np.exp(-0.5 * ((log_d + 0.32 + np.log(log_d + 1.32)) / 0.46447) ** 2)


def _coarse_weights(log_d: np.ndarray) -> np.ndarray:
    return 0.108 * np.exp(-0.5 * ((log_d - 1.147) / 0.284384) ** 2)


def volume_fraction(concentration_g_per_l: float) -> float:
    """Particle volume fraction φ = C · 10⁻³ / 1.25 for C in g/l."""
    c = finite_in_range("particle concentration", concentration_g_per_l, 0.0, MAX_CONCENTRATION_G_PER_L, unit="g/l")
    return c * 1e-3 / APPLE_TISSUE_DENSITY_G_PER_ML


def size_distribution(concentration_g_per_l: float) -> SizeDistribution:
    """Bimodal apple-particle distribution (fine + coarse) for a concentration in g/l."""
    phi = volume_fraction(concentration_g_per_l)
    log_d = np.linspace(-1.0, 2.0, 40)
    diameter_m = 10.0**log_d * 1e-6
    fine = from_volume_weights(diameter_m, _fine_weights(log_d), phi * FINE_VOLUME_SHARE)
    coarse = from_volume_weights(diameter_m, _coarse_weights(log_d), phi * (1.0 - FINE_VOLUME_SHARE))
    return fine + coarse


def apple_juice_optics(
    concentration_g_per_l: float = 1.0,
    storage_days: float = 4.0,
    *,
    peeled: bool = False,
    soluble_solids_g_per_dl: float = DEFAULT_SOLUBLE_SOLIDS_G_PER_DL,
    wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM,
    host_absorption: HostAbsorption = "separate",
) -> SpectralOptics:
    """Spectral σs, σa, g and η of cloudy apple juice; ``.to_rgb()`` gives RGB values.

    Parameters
    ----------
    concentration_g_per_l : float
        Cloud particles (pectin, proteins, cell-wall fragments), g/l.
    storage_days : float
        Days the apples were stored before pressing (the thesis' 4 to 27.5).
    peeled : bool
        Juice of peeled apples.
    soluble_solids_g_per_dl : float
        Sugars and acids dissolved in the host, g/dl.
    wavelength_nm : array_like
        Wavelengths, nm.
    host_absorption : {"separate", "full"}
        How the host's absorption enters the Mie computation.

    Returns
    -------
    SpectralOptics
        σs, σa (m⁻¹), g and η per wavelength.

    References
    ----------
    The thesis, paper I (the cloudy apple juice model) and its Table 1 (host absorption, after
    Beveridge et al. 1986, Fig. 4A, [BFH86] in the paper).

    Examples
    --------
    >>> juice = apple_juice_optics(0.5, 4)
    >>> juice.to_rgb().sigma_s_per_m.shape
    (3,)
    """
    n_host = host_index(wavelength_nm, storage_days=storage_days, peeled=peeled, soluble_solids_g_per_dl=soluble_solids_g_per_dl)
    particles = ParticleComponent(particle_index(wavelength_nm), size_distribution(concentration_g_per_l), "apple flesh")
    parameters = {
        "concentration_g_per_l": float(concentration_g_per_l),
        "storage_days": float(storage_days),
        "peeled": bool(peeled),
        "soluble_solids_g_per_dl": float(soluble_solids_g_per_dl),
        "host_absorption": host_absorption,
    }
    return bulk_optical_properties(wavelength_nm, n_host, [particles], host_absorption=host_absorption, parameters=parameters)


def _juice_caption(values: dict) -> str:
    return (f"{values['concentration_g_per_l']:g} g/l, {values['storage_days']:g} days"
            + (" peeled" if values["peeled"] else ""))


LIQUID = LiquidModel(
    name="juice",
    title="Cloudy apple juice",
    reference="Dal Corso et al. 2016 (thesis paper I)",
    parameters=(
        LiquidParameter("concentration_g_per_l", "concentration", "particles", "g/l", 1.0,
                        "apple particle concentration", 0.0, MAX_CONCENTRATION_G_PER_L,
                        fit_grid=(0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.8, 1.2, 2.0, 4.0), log_scale=True),
        LiquidParameter("storage_days", "storage-days", "storage", "days", 4.0,
                        "apple storage period; between 4, 9.5 and 27 days the host absorption is interpolated "
                        "linearly", STORAGE_DAYS[0], STORAGE_DAYS[-1], fit_grid=STORAGE_DAYS, discrete=True),
        LiquidParameter("peeled", "peeled", "peeled", "", False, "apples peeled before pressing (only at 9.5 days)",
                        kind="flag"),
        LiquidParameter("soluble_solids_g_per_dl", "soluble-solids", "soluble solids", "g/dl",
                        DEFAULT_SOLUBLE_SOLIDS_G_PER_DL, "soluble solids (sugars) in the host", 0.0,
                        MAX_SOLUBLE_SOLIDS_G_PER_DL),
    ),
    compute=lambda wavelength_nm, *, host_absorption, concentration_g_per_l, storage_days, peeled,
    soluble_solids_g_per_dl: apple_juice_optics(concentration_g_per_l, storage_days, peeled=peeled,
                                                soluble_solids_g_per_dl=soluble_solids_g_per_dl,
                                                wavelength_nm=wavelength_nm, host_absorption=host_absorption),
    label=_juice_caption,
    max_depth=256,  # the thesis' and every juice figure's limit (benchmarks/RESULTS.md)
)
