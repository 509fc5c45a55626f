"""Wavelength grids (in vacuo, nanometres)."""

from __future__ import annotations

import numpy as np

from scatterlab._validate import finite_in_range
from scatterlab.errors import ScatterLabError

#: Visible range and step covered by the thesis' spectral data (paper I, Table 1).
VISIBLE_MIN_NM = 375.0
VISIBLE_MAX_NM = 775.0


def wavelength_grid(
    start_nm: float = VISIBLE_MIN_NM, stop_nm: float = VISIBLE_MAX_NM, step_nm: float = 25.0
) -> np.ndarray:
    """Evenly spaced wavelengths from ``start_nm`` to ``stop_nm`` inclusive.

    Parameters
    ----------
    start_nm, stop_nm : float
        The first and last wavelengths, nm.
    step_nm : float
        The spacing, nm; ``stop_nm − start_nm`` must be a whole number of steps.

    Returns
    -------
    ndarray
        The wavelengths, nm.

    Examples
    --------
    >>> wavelength_grid(400, 500, 50).tolist()
    [400.0, 450.0, 500.0]
    """
    start = finite_in_range("start wavelength", start_nm, 0.0, low_open=True, unit="nm")
    stop = finite_in_range("stop wavelength", stop_nm, start, unit="nm")
    step = finite_in_range("wavelength step", step_nm, 0.0, low_open=True, unit="nm")
    count = int(np.floor((stop - start) / step + 1e-9)) + 1
    if count > 100_000:
        raise ScatterLabError(f"wavelength grid would have {count} samples; use a step of at least {(stop - start) / 1e5:g} nm")
    return start + step * np.arange(count)


#: The thesis' grid: 375–775 nm in 25 nm steps (17 samples).
THESIS_WAVELENGTHS_NM = wavelength_grid()
THESIS_WAVELENGTHS_NM.setflags(write=False)


def parse_wavelength_range(text: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (nm) into a grid, e.g. ``"400:700:10"``.

    Parameters
    ----------
    text : str
        ``START:STOP:STEP`` in nm.

    Returns
    -------
    ndarray
        The wavelengths (:func:`wavelength_grid`), nm.
    """
    parts = text.split(":")
    if len(parts) != 3:
        raise ScatterLabError(f"wavelengths must be START:STOP:STEP in nm (e.g. 375:775:25), got {text!r}")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise ScatterLabError(f"wavelengths must be three numbers START:STOP:STEP in nm, got {text!r}") from None
    return wavelength_grid(start, stop, step)
