"""The ``bssrdf`` BSDF plugin: a smooth dielectric boundary whose transmitted light a BSSRDF carries.

A translucent object is a closed shape with this BSDF. It stores the medium (σs, σa, g per
RGB channel in m⁻¹, one relative index η) and the diffusion model; the ``sss_reference``
integrator reads them and evaluates the model (:mod:`scatterlab.bssrdf.dipoles`). Any other
integrator sees only the Fresnel reflection of the smooth boundary (a black interior), so a
scene stays renderable, and the subsurface light is simply missing.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.bssrdf.models import check_model
from scatterlab.errors import ScatterLabError
from scatterlab.render.sss.coefficients import MediumField, Value


class BSSRDFMaterial(mi.BSDF):
    """The boundary of a translucent object: smooth Fresnel reflection; the light under it is the
    ``sss_reference`` / ``sss_maps`` integrator's, through the medium and model it carries.

    .. pluginparameters::

     * - material
       - |string|
       - A measured material by name (``scatterlab materials list``: Jensen 2001, Narasimhan 2006), instead of the four below
     * - scale
       - |float|
       - With ``material``: multiplies σs and σa (default 1)
     * - albedo
       - |texture|
       - An artist's diffuse albedo (the model's R_d), with ``mfp``
     * - mfp
       - |texture|
       - Diffuse mean free path 1/σ_tr in metres (Jensen & Buhler 2002; inverted per texel, :mod:`scatterlab.render.sss.coefficients`)
     * - sigma_s
       - |texture|
       - Scattering coefficient per metre
     * - sigma_a
       - |texture|
       - Absorption coefficient per metre
     * - g
       - |texture|
       - Henyey–Greenstein asymmetry (default 0)
     * - eta
       - |float|
       - Relative index of refraction (default 1.3)
     * - model
       - |string|
       - ``directional`` (default), ``better``, ``standard``, ``pbd``, ``forward`` (it reads the viewing direction) or ``tabulated`` (:data:`scatterlab.bssrdf.models.MODELS`)

    Each "texture" is a float, an ``rgb``, a ``spectrum`` or any Mitsuba texture (``bitmap``…);
    the exit point's texel drives the profile. In spectral variants every value is evaluated at
    the path's wavelengths (an RGB constant through the sRGB spectral model, scaled).
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        self.model = str(props.get("model", "directional"))
        check_model(self.model)
        self.field = _field(props, self.model)
        self.medium = self.field.representative
        self.m_flags = mi.BSDFFlags.DeltaReflection | mi.BSDFFlags.FrontSide
        self.m_components = [self.m_flags]

    def sample(self, ctx: Any, si: Any, sample1: Any, sample2: Any, active: Any = True) -> tuple:
        cos_theta = mi.Frame3f.cos_theta(si.wi)
        active = mi.Bool(active) & (cos_theta > 0)
        bs = dr.zeros(mi.BSDFSample3f)
        bs.wo = mi.reflect(si.wi)
        bs.pdf = dr.select(active, 1.0, 0.0)
        bs.eta = 1.0
        bs.sampled_type = mi.UInt32(+mi.BSDFFlags.DeltaReflection)
        bs.sampled_component = 0
        reflectance = mi.fresnel(cos_theta, self.medium.eta)[0]
        return bs, dr.select(active, mi.Spectrum(reflectance), 0.0)

    def eval(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> Any:
        return mi.Spectrum(0.0)

    def pdf(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> Any:
        return mi.Float(0.0)

    def eval_pdf(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> tuple:
        return mi.Spectrum(0.0), mi.Float(0.0)

    def traverse(self, callback: Any) -> None:
        pass

    def to_string(self) -> str:
        m = self.medium
        return (f"BSSRDFMaterial[model={self.model}, sigma_s={list(m.sigma_s)}, sigma_a={list(m.sigma_a)}, "
                f"g={list(m.g)}, eta={m.eta}]")


def _field(props: Any, model: str) -> MediumField:
    """The medium the properties describe: a database material, an artist's albedo and mean free path, or
    coefficients — exactly one of them; each value a constant or a texture."""
    given = [name for name, keys in (("material", ("material",)), ("albedo and mfp", ("albedo", "mfp")),
                                     ("sigma_s and sigma_a", ("sigma_s", "sigma_a"))) if any(k in props for k in keys)]
    if len(given) > 1:
        raise ScatterLabError(f"bssrdf material: give one of a material name, albedo and mfp, or sigma_s and "
                              f"sigma_a — not {' and '.join(given)}")
    eta = float(props.get("eta", 1.3))  # checked by the field's medium
    if "material" in props:
        from scatterlab.materials.measured import material

        if any(key in props for key in ("sigma_s", "sigma_a", "g", "eta")):
            raise ScatterLabError("bssrdf material: give a material name or sigma_s, sigma_a, g and eta, not both")
        medium = material(str(props["material"])).medium(float(props.get("scale", 1.0)))
        values = {"sigma_s": medium.sigma_s, "sigma_a": medium.sigma_a, "g": medium.g}
        return MediumField("coefficients", {k: Value(k, v) for k, v in values.items()}, model, medium.eta)
    kind, keys = ("artist", ("albedo", "mfp")) if "albedo" in props or "mfp" in props else \
        ("coefficients", ("sigma_s", "sigma_a"))
    missing = [key for key in keys if key not in props]
    if missing:
        raise ScatterLabError(f"bssrdf material: give {' and '.join(keys)} (missing {', '.join(missing)})")
    values = {key: _value(props, key) for key in keys}
    values["g"] = _value(props, "g") if "g" in props else Value("g", 0.0)
    return MediumField(kind, values, model, eta)


def _value(props: Any, key: str) -> Value:
    """A property as a constant or a texture (a ``<spectrum>`` becomes one, so spectral variants keep its shape)."""
    if props.type(key) == mi.Properties.Type.Spectrum:
        return Value(key, props.get_unbounded_texture(key))
    return Value(key, props.get(key))
