"""Spectral → RGB band averages with the Stiles & Burch 1959 10° RGB CMFs."""

from __future__ import annotations

from functools import lru_cache
from typing import Literal

import numpy as np

from scatterlab._validate import positive_array
from scatterlab.errors import ScatterLabError

#: colour-science dataset used as channel weights (Stiles & Burch 1959, 10° observer).
CMFS_NAME = "Stiles & Burch 1959 10 Degree RGB CMFs"

Quantity = Literal["coefficient", "asymmetry", "index"]


@lru_cache(maxsize=1)
def _cmfs():
    import colour  # deferred: colour-science takes ~1 s to import

    return colour.MSDS_CMFS[CMFS_NAME]


def cmf_weights(wavelength_nm: np.ndarray) -> np.ndarray:
    """RGB colour-matching function values at the given wavelengths, shape ``(N, 3)``.

    The 5 nm dataset (390–830 nm) is interpolated to the grid by colour-science;
    outside its domain its end values are held constant (they are ~1e-3 of the peak).

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths in nm, (N,).

    Returns
    -------
    ndarray
        The r̄, ḡ, b̄ values, (N, 3).

    References
    ----------
    W. S. Stiles and J. M. Burch, "N.P.L. colour-matching investigation: final report (1958)",
    Optica Acta 6 (1959), through colour-science's ``MSDS_CMFS``.
    """
    wl = positive_array("wavelength_nm", wavelength_nm)
    return np.atleast_2d(np.asarray(_cmfs()[wl.ravel()], dtype=float))


def band_average(spectrum: np.ndarray, wavelength_nm: np.ndarray) -> np.ndarray:
    """Per-channel CMF-weighted mean of ``spectrum`` over its last axis.

    ``RGB_c = Σ_λ w_c(λ) f(λ) / Σ_λ w_c(λ)`` (thesis paper I, §4; DESIGN.md), so a
    constant spectrum gives the same constant in every channel. Weights keep their
    sign (the r̄ function is negative in the blue-green). Returns shape ``(..., 3)``.

    Parameters
    ----------
    spectrum : array_like
        Values on the wavelength grid along the last axis, (..., N).
    wavelength_nm : array_like
        The grid in nm, (N,).

    Returns
    -------
    ndarray
        The band averages, (..., 3).

    References
    ----------
    The thesis, paper I (an appearance model of unfiltered apple juice for progressive rendering), §4.
    """
    values = np.asarray(spectrum, dtype=float)
    weights = cmf_weights(wavelength_nm)
    if values.shape[-1:] != (weights.shape[0],):
        raise ScatterLabError(
            f"spectrum has {values.shape[-1] if values.ndim else 1} samples on its last axis "
            f"but there are {weights.shape[0]} wavelengths"
        )
    return values @ weights / weights.sum(axis=0)


def spectrum_to_rgb(spectrum: np.ndarray, wavelength_nm: np.ndarray, quantity: Quantity = "coefficient") -> np.ndarray:
    """Band-average a spectral quantity and clamp it to its physical range.

    ``coefficient`` (σs, σa, σt …) clamps negatives to 0; ``asymmetry`` (g) clamps to
    [−1, 1]; ``index`` (η) is returned as averaged.

    Parameters
    ----------
    spectrum : array_like
        Values on the wavelength grid along the last axis, (..., N).
    wavelength_nm : array_like
        The grid in nm, (N,).
    quantity : {"coefficient", "asymmetry", "index"}
        What the spectrum is, which decides its physical range.

    Returns
    -------
    ndarray
        The band averages, clamped, (..., 3).
    """
    rgb = band_average(spectrum, wavelength_nm)
    if quantity == "coefficient":
        return np.maximum(rgb, 0.0)
    if quantity == "asymmetry":
        return np.clip(rgb, -1.0, 1.0)
    if quantity == "index":
        return rgb
    raise ScatterLabError(f"quantity must be 'coefficient', 'asymmetry' or 'index', got {quantity!r}")
