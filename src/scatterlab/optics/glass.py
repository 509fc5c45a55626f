"""Crown glass for drinking glasses: Schott N-K5 dispersion and the thesis' absorption."""

from __future__ import annotations

import numpy as np

from scatterlab.optics.dispersion import Sellmeier

#: Schott N-K5 data sheet (nd = 1.52249, νd = 59.48).
NK5_DISPERSION = Sellmeier(
    "Schott N-K5",
    b=(1.08511833, 0.199562005, 0.930511663),
    c=(0.00661099503, 0.024110866, 111.982777),
    range_nm=(310.0, 2325.0),
)

#: RGB absorption of crown glass computed from N-K5's n″ (thesis paper I, §3), m⁻¹.
CROWN_GLASS_SIGMA_A_PER_M = (1.87, 1.86, 3.01)
#: The thesis scales it by 8: a drinking glass is not transmittance-optimised optical glass.
DRINKING_GLASS_ABSORPTION_SCALE = 8.0


def nk5_index(wavelength_nm: np.ndarray) -> np.ndarray:
    """Real refractive index of Schott N-K5 crown glass (Sellmeier, data-sheet coefficients).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths in nm.

    Returns
    -------
    ndarray
        The real index.

    References
    ----------
    SCHOTT optical glass data sheet, N-K5 (Sellmeier coefficients B₁–₃, C₁–₃).
    """
    return NK5_DISPERSION(wavelength_nm)
