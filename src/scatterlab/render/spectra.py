"""RGB values per lane as spectra at the path's wavelengths, for plugins whose data are RGB (MERL tables).

Spectral variants carry wavelength samples, not RGB. A value computed per lane in RGB (a MERL
table look-up) becomes a spectrum by a fixed *linear* basis: B_c(λ) is Jakob & Hanika's (2019)
sRGB-model spectrum of the primary c, normalised so that Σ_c B_c(λ) = 1 at every λ. The map is
linear (so filtering and MIS weights commute with it), keeps grey exactly flat (a white furnace
stays white), and maps [0, 1]³ into [0, 1] (no energy is created). In RGB variants it is the identity.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.render.backend import is_spectral


@lru_cache(maxsize=1)
def _primary_coefficients() -> tuple:
    """sRGB-model coefficients of the three primaries (Mitsuba's table is the same in every variant)."""
    return tuple(tuple(float(c) for c in mi.srgb_model_fetch(mi.ScalarColor3f(*primary)))
                 for primary in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))


def spectrum_from_rgb(rgb: Any, wavelengths: Any) -> Any:
    """``rgb`` (a Color3f per lane) as a Spectrum at ``wavelengths``: Σ_c rgb_c B_c(λ)."""
    if not is_spectral():
        return mi.Spectrum(rgb)
    basis = [mi.Spectrum(mi.srgb_model_eval(mi.Vector3f(*c), wavelengths))
             for c in _primary_coefficients()]
    total = basis[0] + basis[1] + basis[2]
    return (rgb[0] * basis[0] + rgb[1] * basis[1] + rgb[2] * basis[2]) / dr.maximum(total, 1e-8)
