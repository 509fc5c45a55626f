"""A library BSSRDF model evaluated on Dr.Jit arrays, shared by the estimators and the radiosity maps."""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.bssrdf.dipoles import MODELS, PARAMETERS
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.ops import drjit_ops, drjit_parameters


class ModelEvaluator:
    """S_d(xᵢ, ωᵢ; xₒ) of ``model`` for ``medium``, with its parameters converted to Dr.Jit once."""

    def __init__(self, medium: Medium, model: str) -> None:
        self.medium = medium
        self.eta = medium.eta
        self._model = MODELS[model]
        with np.errstate(divide="ignore", invalid="ignore"):  # α′ = 0 makes d_e infinite: masked below
            self._params = drjit_parameters(PARAMETERS[model](medium))
        self._scatters = mi.Color3f(*(float(a > 0) for a in np.asarray(medium.reduced_albedo)))
        self._ops = drjit_ops()

    def __call__(self, xi: Any, ni: Any, wi: Any, xo: Any, no: Any) -> Any:
        """S_d in m⁻² sr⁻¹ (no Fresnel factors; ωᵢ points away from the surface); 0 in a band that does not scatter."""
        value = self._model(self.medium, xi, ni, wi, xo, no, ops=self._ops, params=self._params)
        return dr.select(self._scatters > 0, value, 0.0)
