"""Tabulated spectra and their interpolation to a wavelength grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scatterlab._validate import positive_array
from scatterlab.errors import ScatterLabError


@dataclass(frozen=True)
class TabulatedSpectrum:
    """Positive values tabulated against wavelength, interpolated log-linearly.

    Absorption spectra span orders of magnitude, so interpolation is linear in
    log(value); the table's range is never extrapolated.
    """

    name: str
    wavelength_nm: np.ndarray
    values: np.ndarray

    def __call__(self, wavelength_nm: np.ndarray) -> np.ndarray:
        wl = positive_array("wavelength_nm", wavelength_nm)
        lo, hi = self.wavelength_nm[0], self.wavelength_nm[-1]
        if wl.min() < lo - 1e-9 or wl.max() > hi + 1e-9:
            raise ScatterLabError(
                f"{self.name} is tabulated for {lo:g}–{hi:g} nm; "
                f"wavelengths {wl.min():g}–{wl.max():g} nm are outside it"
            )
        return np.exp(np.interp(wl, self.wavelength_nm, np.log(self.values)))


def tabulated(name: str, wavelength_nm: object, values: object) -> TabulatedSpectrum:
    """Build a :class:`TabulatedSpectrum` from increasing wavelengths and positive values.

    Parameters
    ----------
    name : str
        What the spectrum is (for errors and plots).
    wavelength_nm : array_like
        Strictly increasing wavelengths, nm.
    values : array_like
        Positive values at those wavelengths.

    Returns
    -------
    TabulatedSpectrum
        The spectrum, interpolated linearly between its samples.
    """
    wl = positive_array(f"{name} wavelengths", wavelength_nm)
    v = positive_array(f"{name} values", values)
    if wl.shape != v.shape or wl.ndim != 1 or np.any(np.diff(wl) <= 0):
        raise ScatterLabError(f"{name}: wavelengths must increase strictly and match the values in length")
    wl.setflags(write=False)
    v.setflags(write=False)
    return TabulatedSpectrum(name, wl, v)
