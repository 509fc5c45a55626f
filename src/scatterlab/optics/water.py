"""Complex refractive index of pure water."""

from __future__ import annotations

import numpy as np

from scatterlab.optics.dispersion import Sellmeier
from scatterlab.optics.spectra import tabulated

#: Daimon & Masumura 2007, Appl. Opt. 46(18):3811, 20 °C fit (absolute index, 182–1129 nm).
WATER_DISPERSION = Sellmeier(
    "water (Daimon & Masumura 2007, 20 °C)",
    b=(5.684027565e-1, 1.726177391e-1, 2.086189578e-2, 1.130748688e-1),
    c=(5.101829712e-3, 1.821153936e-2, 2.620722293e-2, 1.069792721e1),
    range_nm=(182.0, 1129.0),
)

#: Imaginary part of water's index, 375–775 nm in 25 nm steps
#: (Hale & Querry 1973 / Pope & Fry 1997, as collected in DATA.md).
WATER_IMAGINARY = tabulated(
    "water absorption (Hale & Querry 1973 / Pope & Fry 1997)",
    np.arange(375.0, 776.0, 25.0),
    [3.393e-10, 2.110e-10, 1.617e-10, 3.302e-10, 4.309e-10, 8.117e-10, 1.742e-9, 2.473e-9,
     3.532e-9, 1.062e-8, 1.410e-8, 1.759e-8, 2.406e-8, 3.476e-8, 8.591e-8, 1.474e-7, 1.486e-7],
)


def water_index_real(wavelength_nm: np.ndarray) -> np.ndarray:
    """Real part n′ of water's index at 20 °C (Daimon & Masumura 2007, Sellmeier form).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths in nm.

    Returns
    -------
    ndarray
        The real index n′.

    References
    ----------
    M. Daimon and A. Masumura, "Measurement of the refractive index of distilled water from the
    near-infrared region to the ultraviolet region", Applied Optics 46(18), 2007.
    """
    return WATER_DISPERSION(wavelength_nm)


def water_index(wavelength_nm: np.ndarray) -> np.ndarray:
    """Complex index n′ + i n″ of water (375–775 nm, where n″ is tabulated).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths in nm, within 375–775.

    Returns
    -------
    ndarray
        The complex index.

    References
    ----------
    M. Daimon and A. Masumura, Applied Optics 46(18), 2007 (n′); R. M. Pope and E. S. Fry, Applied
    Optics 36(33), 1997 (n″, through ``shared/reference/DATA.md``).
    """
    return water_index_real(wavelength_nm) + 1j * WATER_IMAGINARY(wavelength_nm)
