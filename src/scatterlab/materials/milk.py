"""Milk from its fat and protein contents (Frisvad, Christensen & Jensen 2007, §6).

Fat globules and casein micelles suspended in water that carries dissolved riboflavin:

* **host**: water (real index: Daimon & Masumura 2007; n″: Hale & Querry 1973, DATA.md) plus
  the absorption of riboflavin (vitamin B2), 0.17 mg per 100 g of milk (Fox & McSweeney 1998),
  molar mass 376.37 g/mol, molar absorption from the absorbance spectrum of Du et al. 1998
  (PhotochemCAD) scaled to 33 000 M⁻¹cm⁻¹ at 266.5 nm (Koziol 1966), σa = ln 10 · ε · c.
  As in Frisvad et al., the serum's real index is water's (dissolved lactose and minerals
  would raise it by ~0.01, which the published model neglects).
* **fat globules**: index spectrum of Michalski et al. 2001; a log-normal *volume*
  distribution of radii (0.005–10 µm, 0.05 µm bins) with mean r_vs and coefficient of
  variation 0.6. r_vs follows the homogenisation pressure p (MPa) through Frisvad et al.'s
  fits to Walstra's data: unhomogenised r₀(v) = 1.4186 v − 0.2528 v² (v < 2 wt-%) or
  1.4562 v^0.36, at 50 MPa r₅₀(v) = 7.4814·10⁻⁴ v² + 3.2040·10⁻² v + 0.11622 (µm), log-linear
  in log p between them, and r_vs = r(p)/(1 + 0.6²).
* **casein micelles**: n = 1.503; 76 % of the protein; a log-normal volume distribution of
  the transformed radius r/(150 nm − r) (radii 0–150 nm, 1 nm bins) with r_vs = 43 nm and
  standard deviation 0.23.
* **volume fractions** from weight percent with densities 0.915 (fat), 1.11 (casein) and
  1.030 g/ml (milk). Whey proteins (2–5 nm) scatter ~10⁻⁶ of the casein's light (Rayleigh,
  ∝ r⁶ per volume r³) and are left out, as in the paper.

The bins follow the paper's construction: the log-normal density is evaluated at the bin
centres of a uniform radius grid and normalised to the component's volume fraction.
"""

from __future__ import annotations

import math

import numpy as np

from scatterlab.color import THESIS_WAVELENGTHS_NM
from scatterlab.materials.liquids import LiquidModel, LiquidParameter
from scatterlab.optics import ParticleComponent, SpectralOptics, bulk_optical_properties, from_volume_weights, tabulated
from scatterlab.optics.mie import HostAbsorption
from scatterlab.optics.water import WATER_IMAGINARY, water_index_real

_TABLE_NM = np.arange(375.0, 776.0, 25.0)
#: Michalski et al. 2001 (Lait 81): milk fat n′ and n″, 375–775 nm in 25 nm steps (as used by Frisvad et al. 2007).
FAT_INDEX_REAL = [1.480, 1.476, 1.473, 1.470, 1.468, 1.466, 1.464, 1.463, 1.462, 1.461, 1.460, 1.459, 1.458,
                  1.457, 1.457, 1.456, 1.456]
FAT_INDEX_IMAG = [4.0e-6, 6.4e-6, 8.6e-6, 1.14e-5, 1.10e-5, 1.00e-5, 4.7e-6, 4.6e-6, 4.7e-6, 4.9e-6, 5.0e-6, 5.0e-6,
                  5.1e-6, 5.2e-6, 5.2e-6, 5.2e-6, 5.2e-6]
#: Du et al. 1998 (PhotochemCAD): riboflavin absorbance, 375–775 nm in 25 nm steps; 0.25654 at 266.5 nm.
RIBOFLAVIN_ABSORBANCE = [0.07117, 0.05934, 0.07215, 0.08300, 0.06379, 0.01962, 0.00950, 0.00957, 0.01198, 0.01047,
                         0.01046, 0.01061, 0.00671, 0.01034, 0.00589, 0.00886, 0.01015]
RIBOFLAVIN_REFERENCE_ABSORBANCE = 0.25654
RIBOFLAVIN_MOLAR_ABSORPTION_PER_M_PER_M = 3.3e6  # 33 000 M⁻¹ cm⁻¹ at 266.5 nm (Koziol 1966), per metre
RIBOFLAVIN_MG_PER_100G = 0.17
RIBOFLAVIN_MOLAR_MASS_G_PER_MOL = 376.3682
CASEIN_INDEX = 1.503
CASEIN_SHARE_OF_PROTEIN = 0.76
FAT_DENSITY_G_PER_ML, CASEIN_DENSITY_G_PER_ML, MILK_DENSITY_G_PER_ML = 0.915, 1.11, 1.030
FAT_VARIATION = 0.6
CASEIN_R_VS_M, CASEIN_SPREAD, CASEIN_MAX_RADIUS_M = 43e-9, 0.23, 150e-9
#: A milk "homogenised" at up to 1 MPa keeps its raw globules (r(p) = r₀ at p = 1).
RAW_PRESSURE_MPA = 1.0


def fat_volume_to_surface_radius_m(fat_percent: float, pressure_mpa: float) -> float:
    """r_vs of the fat globules (Frisvad et al. 2007, §6, fits to Walstra 1975's data)."""
    v = fat_percent
    if v <= 0:
        return 0.0
    raw = -0.2528033794 * v * v + 1.418606759 * v if v < 2.0 else 1.456189142 * v**0.36
    if pressure_mpa <= RAW_PRESSURE_MPA:
        radius_um = raw
    else:
        at_50 = 7.481403922e-4 * v * v + 3.203991829e-2 * v + 0.1162155667
        beta = math.log10(raw)
        alpha = (beta - math.log10(at_50)) / math.log10(50.0)
        radius_um = 10.0 ** (beta - alpha * math.log10(pressure_mpa))
    return radius_um / (FAT_VARIATION**2 + 1.0) * 1e-6


def _lognormal_volume_weights(transformed: np.ndarray, mean: float, spread: float) -> np.ndarray:
    """Log-normal density with the given mean and standard deviation, at ``transformed`` radii."""
    beta2 = math.log(spread**2 / mean**2 + 1.0)
    alpha = math.log(mean) - 0.5 * beta2
    z = (np.log(transformed) - alpha) / math.sqrt(beta2)
    return np.exp(-0.5 * z * z) / (transformed * math.sqrt(2 * math.pi * beta2))


def fat_sizes(fat_percent: float, pressure_mpa: float):
    """Fat globule size distribution for a fat content (wt-%) and homogenisation pressure (MPa)."""
    r_vs_um = fat_volume_to_surface_radius_m(fat_percent, pressure_mpa) * 1e6
    dr = 0.05e-6
    radius = np.arange(0.005e-6 + dr / 2, 10e-6, dr)
    phi = fat_percent / FAT_DENSITY_G_PER_ML / (100.0 / MILK_DENSITY_G_PER_ML)
    weights = _lognormal_volume_weights(radius * 1e6, r_vs_um, r_vs_um * FAT_VARIATION) if phi > 0 else np.ones_like(radius)
    return from_volume_weights(2 * radius, weights, phi)


def casein_sizes(protein_percent: float):
    """Casein micelle size distribution for a protein content (wt-%)."""
    dr = 1e-9
    radius = np.arange(dr / 2, CASEIN_MAX_RADIUS_M, dr)
    transform = lambda r: r / (CASEIN_MAX_RADIUS_M - r)  # noqa: E731 - the paper's bounded variable
    phi = CASEIN_SHARE_OF_PROTEIN * protein_percent / CASEIN_DENSITY_G_PER_ML / (100.0 / MILK_DENSITY_G_PER_ML)
    weights = _lognormal_volume_weights(transform(radius), transform(CASEIN_R_VS_M), CASEIN_SPREAD)
    return from_volume_weights(2 * radius, weights, phi)


def host_index(wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM) -> np.ndarray:
    """Water with milk's riboflavin: n′ of water, n″ of water plus σa,B2 λ/(4π)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    absorbance = tabulated("riboflavin absorbance (Du et al. 1998)", _TABLE_NM, RIBOFLAVIN_ABSORBANCE)(wl)
    epsilon = RIBOFLAVIN_MOLAR_ABSORPTION_PER_M_PER_M * absorbance / RIBOFLAVIN_REFERENCE_ABSORBANCE
    molar = (RIBOFLAVIN_MG_PER_100G / RIBOFLAVIN_MOLAR_MASS_G_PER_MOL) / (100.0 / MILK_DENSITY_G_PER_ML)  # mmol/ml = M
    sigma_a = math.log(10.0) * epsilon * molar
    return water_index_real(wl) + 1j * (WATER_IMAGINARY(wl) + sigma_a * wl * 1e-9 / (4 * math.pi))


def fat_index(wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM) -> np.ndarray:
    """Complex index of milk fat (Michalski et al. 2001)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    return (np.interp(wl, _TABLE_NM, FAT_INDEX_REAL)
            + 1j * tabulated("milk fat n″ (Michalski et al. 2001)", _TABLE_NM, FAT_INDEX_IMAG)(wl))


def milk_optics(fat_percent: float = 3.5, protein_percent: float = 3.4, homogenisation_mpa: float = 20.0, *,
                wavelength_nm: np.ndarray = THESIS_WAVELENGTHS_NM,
                host_absorption: HostAbsorption = "separate") -> SpectralOptics:
    """Spectral σs, σa, g and η of milk (Frisvad et al. 2007).

    Parameters
    ----------
    fat_percent : float
        Fat content, wt-%.
    protein_percent : float
        Protein content, wt-% (casein micelles and whey).
    homogenisation_mpa : float
        Homogenisation pressure, MPa (smaller fat globules at higher pressure).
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
    J. R. Frisvad, N. J. Christensen and H. W. Jensen, "Computing the scattering properties of
    participating media using Lorenz–Mie theory", ACM TOG 26(3), 2007, §6 (milk).

    Examples
    --------
    >>> milk = milk_optics(3.5, 3.4)
    >>> bool(milk.to_rgb().sigma_s_per_m[2] > milk.to_rgb().sigma_s_per_m[0])
    True
    """
    values = LIQUID.validate({"fat_percent": fat_percent, "protein_percent": protein_percent,
                              "homogenisation_mpa": homogenisation_mpa})
    wl = np.asarray(wavelength_nm, dtype=float)
    components = [ParticleComponent(fat_index(wl), fat_sizes(values["fat_percent"], values["homogenisation_mpa"]),
                                    "fat globules"),
                  ParticleComponent(CASEIN_INDEX, casein_sizes(values["protein_percent"]), "casein micelles")]
    return bulk_optical_properties(wl, host_index(wl), components, host_absorption=host_absorption,
                                   parameters={**values, "host_absorption": host_absorption})


LIQUID = LiquidModel(
    name="milk",
    title="Milk",
    reference="Frisvad, Christensen & Jensen 2007",
    parameters=(
        LiquidParameter("fat_percent", "fat-percent", "fat", "wt-%", 3.5, "milk fat content (skim 0.1, whole 3.5)",
                        0.0, 15.0, fit_grid=(0.1, 0.5, 1.0, 1.5, 2.0, 3.0, 3.5, 4.5, 6.0)),
        LiquidParameter("protein_percent", "protein-percent", "protein", "wt-%", 3.4,
                        "protein content (76 % of it casein)", 0.0, 10.0, fit_grid=(2.0, 2.6, 3.0, 3.4, 3.8, 4.5)),
        LiquidParameter("homogenisation_mpa", "homogenisation-mpa", "homogenised at", "MPa", 20.0,
                        "homogenisation pressure; at most 1 MPa means not homogenised (raw globules)", 0.0, 100.0,
                        fit_grid=(0.0, 5.0, 10.0, 20.0, 35.0, 50.0)),
    ),
    compute=lambda wavelength_nm, *, host_absorption, fat_percent, protein_percent, homogenisation_mpa: milk_optics(
        fat_percent, protein_percent, homogenisation_mpa, wavelength_nm=wavelength_nm, host_absorption=host_absorption),
)
