"""A library BSSRDF model evaluated on Dr.Jit arrays, shared by the estimators and the radiosity maps.

The formulas are the library's (:mod:`scatterlab.bssrdf.dipoles`), written once against the array
namespace of :mod:`scatterlab.bssrdf.ops`; :func:`drjit_ops` is that namespace over Dr.Jit arrays.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.bssrdf.models import FIELD_PARAMETERS, MODELS, PARAMETERS
from scatterlab.bssrdf.medium import Medium


def drjit_ops() -> SimpleNamespace:
    """The namespace of :data:`scatterlab.bssrdf.ops.NUMPY` over Dr.Jit arrays (mi.Vector3f points, mi.Color3f channels)."""
    return SimpleNamespace(
        name="drjit",
        exp=dr.exp,
        log=dr.log,
        acos=dr.acos,
        floor=dr.floor,
        minimum=dr.minimum,
        gather=lambda table, index: dr.gather(mi.Float, table, mi.UInt32(index)),
        stack_channels=lambda values, channels: mi.Spectrum(*values) if len(values) > 1 else values[0],
        sqrt=lambda x: dr.sqrt(dr.maximum(x, 0.0)),
        select=dr.select,
        maximum=dr.maximum,
        dot=dr.dot,
        cross=dr.cross,
        scale=lambda v, s: v * s,
        channel=lambda x, channels: x,
        tangents=mi.coordinate_system,
        fold=_fold,
    )


def _fold(count: int, body: Any, total: Any) -> Any:
    """``total = body(k, total)`` for k = 0 … count − 1 as one symbolic loop (not ``count`` unrolled copies)."""
    kind = type(total)  # arithmetic on a Spectrum gives its base array type; the loop state keeps one type
    _, total = dr.while_loop((mi.UInt32(0), total), lambda k, t: k < count, lambda k, t: (k + 1, kind(body(k, t))))
    return total


def drjit_parameters(params: SimpleNamespace) -> SimpleNamespace:
    """Model parameters (from ``*_parameters(medium)``) as Dr.Jit values: RGB arrays → ``mi.Color3f``."""

    tables = getattr(params, "kernel_tables", ())  # arrays a kernel gathers from

    def convert(name, value):
        if name in tables:
            return mi.Float(np.asarray(value, dtype=np.float32))
        if isinstance(value, np.ndarray) and value.shape == (3,):
            colour = mi.Color3f(*(float(v) for v in value))
            return colour > 0 if value.dtype == bool else colour  # a per-band mask stays a mask
        if isinstance(value, (np.ndarray, np.generic)) and np.ndim(value) == 0:
            return bool(value) if value.dtype == bool else float(value)
        return value

    return SimpleNamespace(**{k: convert(k, v) for k, v in vars(params).items()})


class ModelEvaluator:
    """S_d(xᵢ, ωᵢ; xₒ) of ``model`` for a medium: a constant :class:`~scatterlab.bssrdf.medium.Medium` (its
    parameters converted to Dr.Jit once) or a :class:`~scatterlab.render.sss.coefficients.MediumField`
    (textures, spectra: parameters per lane from the exit point's medium, :meth:`at`)."""

    def __init__(self, medium: Medium | Any, model: str) -> None:
        self.field = None if isinstance(medium, Medium) else medium
        self.medium = medium if self.field is None else medium.representative
        self.eta = self.medium.eta
        self._name = model
        self._model = MODELS[model]
        self._ops = drjit_ops()
        self.constant: Profile | None = None  # the one profile of a constant medium
        if self.field is None or self.field.constant:
            with np.errstate(divide="ignore", invalid="ignore"):  # α′ = 0 makes d_e infinite: masked below
                params = drjit_parameters(PARAMETERS[model](self.medium))
            scatters = mi.Color3f(*(float(a > 0) for a in np.asarray(self.medium.reduced_albedo))) > 0
            self.constant = Profile(self._model, self.medium, params, scatters, self._ops)
        elif model in FIELD_PARAMETERS:  # prepared once for the whole field, read per lane
            self._field_params = drjit_parameters(FIELD_PARAMETERS[model](self.field.span))

    def at(self, si: Any, active: Any = True) -> Profile:
        """The profile for exit points ``si``: their medium (texel, wavelengths) with the model's parameters."""
        if self.constant is not None:
            return self.constant
        lanes = self.field.at(si, active)
        params = (self._field_params if self._name in FIELD_PARAMETERS
                  else drjit_parameters(PARAMETERS[self._name](lanes)))  # per lane; fixed tables as arrays
        return Profile(self._model, lanes, params, lanes.reduced_albedo > 0, self._ops)


class Profile:
    """S_d for one set of exit points; 0 in a band (or wavelength) that does not scatter."""

    def __init__(self, model: Any, medium: Any, params: SimpleNamespace, scatters: Any, ops: SimpleNamespace) -> None:
        self._model, self._medium, self._params, self._scatters, self._ops = model, medium, params, scatters, ops
        self.eta = medium.eta

    def __call__(self, xi: Any, ni: Any, wi: Any, xo: Any, no: Any, wo: Any = None) -> Any:
        """S_d in m⁻² sr⁻¹ (no Fresnel factors; ωᵢ points away from the surface, ωₒ towards the viewer;
        without ωₒ a model that depends on it gives its exit average)."""
        value = self._model(self._medium, xi, ni, wi, xo, no, wo, ops=self._ops, params=self._params)
        return mi.Spectrum(dr.select(self._scatters, value, 0.0))
