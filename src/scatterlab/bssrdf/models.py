"""The BSSRDF model registry: every model's function, label and parameter preparation, by name.

A model is ``model(m, xi, ni, wi, xo, no, wo=None, *, ops=NUMPY, params=None) -> S_d`` (see
:mod:`scatterlab.bssrdf.dipoles`); its parameters are prepared once per medium by ``PARAMETERS[name](m)``
and evaluated in a kernel as ``model(m, …, ops=drjit_ops(), params=drjit_parameters(PARAMETERS[name](m)))``.
A new model is one module plus one line in each dictionary here.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from scatterlab.bssrdf.dipoles import (
    better_dipole,
    better_dipole_parameters,
    directional_dipole,
    directional_dipole_parameters,
    photon_beam_diffusion,
    photon_beam_diffusion_parameters,
    standard_dipole,
    standard_dipole_parameters,
)
from scatterlab.bssrdf.forward import forward_dipole, forward_dipole_kernel_parameters
from scatterlab.bssrdf.fresnel import fresnel_transmittance
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.tabulated import tabulated_bssrdf, tabulated_lane_parameters, tabulated_parameters
from scatterlab.errors import ScatterLabError

MODELS: dict[str, Callable] = {
    "standard": standard_dipole,
    "better": better_dipole,
    "directional": directional_dipole,
    "pbd": photon_beam_diffusion,
    "forward": forward_dipole,
    "tabulated": tabulated_bssrdf,
}

#: Each model's name in plots and tables.
MODEL_LABELS: dict[str, str] = {
    "standard": "standard dipole",
    "better": "better dipole",
    "directional": "directional dipole",
    "pbd": "photon beam diffusion",
    "forward": "forward scattering dipole",
    "tabulated": "tabulated (simulated)",
}

#: Each model's parameter preparation, to evaluate it in a kernel.
PARAMETERS: dict[str, Callable] = {
    "standard": standard_dipole_parameters,
    "better": better_dipole_parameters,
    "directional": directional_dipole_parameters,
    "pbd": photon_beam_diffusion_parameters,
    "forward": forward_dipole_kernel_parameters,
    "tabulated": tabulated_parameters,
}

#: Models whose parameters for a medium that varies per lane (textures, spectra) are prepared once from a
#: medium whose channels span the field (the others prepare them per lane from ``PARAMETERS``).
FIELD_PARAMETERS: dict[str, Callable] = {
    "tabulated": tabulated_lane_parameters,
}

#: The closed-form diffusion models (the tabulated model reads tables that walks build).
ANALYTIC: tuple[str, ...] = ("standard", "better", "directional", "pbd")


def model_parameters(name: str, m: Medium, incidence_deg: float | None = None):
    """``PARAMETERS[name](m)`` for evaluations at one incidence: the tabulated model then reads only the table
    nodes around it; None (prepared on the fly) for the closed forms."""
    return tabulated_parameters(m, incidence_deg=incidence_deg) if name == "tabulated" else None


def check_model(name: str) -> str:
    """``name`` if it is a registered model, else a clear error listing them."""
    if name not in MODELS:
        raise ScatterLabError(f"unknown BSSRDF model {name!r}; choose one of {', '.join(MODELS)}")
    return name


def bssrdf(model: str | Callable, m: Medium, xi, ni, wi, xo, no, wo) -> np.ndarray:
    """Full BSSRDF S = F_t(η, ωₒ) S_d(xᵢ, ωᵢ; xₒ) F_t(η, ωᵢ) (numpy), in m⁻² sr⁻¹.

    Parameters
    ----------
    model : str or callable
        A model's name (:data:`MODELS`) or its function.
    m : Medium
        The medium.
    xi, ni, wi : array_like
        Point of incidence (m), its normal and the direction towards the light, (..., 3).
    xo, no, wo : array_like
        Point of emergence (m), its normal and the direction towards the viewer, (..., 3).

    Returns
    -------
    ndarray
        S in m⁻² sr⁻¹, (..., channels).

    References
    ----------
    H. W. Jensen et al., SIGGRAPH 2001, Eq. 5 (the Fresnel transmission at both ends).
    """
    if isinstance(model, str):
        model = MODELS[check_model(model)]
    s_d = model(m, xi, ni, wi, xo, no, np.asarray(wo, dtype=float))
    t_in = fresnel_transmittance(np.sum(np.asarray(wi) * np.asarray(ni), axis=-1), m.eta)
    t_out = fresnel_transmittance(np.sum(np.asarray(wo) * np.asarray(no), axis=-1), m.eta)
    factor = t_in * t_out
    return s_d * (factor[..., None] if m.channels else factor)
