"""The ``merl`` BSDF: a measured (or tabulated) isotropic BRDF from a MERL ``.binary`` file."""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.brdf.merl import read_merl
from scatterlab.errors import ScatterLabError
from scatterlab.render.merl import SAMPLING
from scatterlab.render.merl.lookup import TableLookup
from scatterlab.render.merl.sampling import HalfVectorSampler
from scatterlab.render.spectra import spectrum_from_rgb


class MerlBSDF(mi.BSDF):
    """A MERL table (Matusik et al. 2003) as a one-sided reflecting material; wrap it in ``twosided``
    for both sides. Vectorised on Dr.Jit (a texture look-up per evaluation, no Python per ray), in
    every ScatterLab variant; importance sampled over the half vector (:mod:`~scatterlab.render.merl.sampling`).

    .. pluginparameters::

     * - filename
       - |string|
       - The MERL ``.binary`` file (required)
     * - interpolation
       - |string|
       - ``trilinear`` (default; over the measured neighbours) or ``nearest``
     * - sampling
       - |string|
       - ``tabulated`` (default: half-vector tables) or ``cosine``
     * - rgb
       - |string|
       - ``srgb`` (default): the file's RGB is linear sRGB, converted to the working RGB; ``raw``: used as stored (× the format's scale factors)

    XML: ``<bsdf type="merl"><string name="filename" value="gold.binary"/></bsdf>``;
    Python: ``{"type": "merl", "filename": "gold.binary"}`` (after
    :func:`scatterlab.render.plugins.register`).
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        if "filename" not in props:
            raise ScatterLabError("the merl BSDF needs a filename (a MERL .binary file)")
        self.filename = str(props["filename"])
        self.interpolation = str(props.get("interpolation", "trilinear"))
        self.sampling = str(props.get("sampling", SAMPLING[0]))
        if self.sampling not in SAMPLING:
            raise ScatterLabError(f"merl sampling must be one of {', '.join(SAMPLING)}, got {self.sampling!r}")
        self.rgb = str(props.get("rgb", "srgb"))
        table = read_merl(self.filename)
        self.lookup = TableLookup(table, interpolation=self.interpolation, rgb=self.rgb)
        self.sampler = HalfVectorSampler(self.lookup) if self.sampling == "tabulated" else None
        self.m_flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
        self.m_components = [self.m_flags]

    def _pdf(self, wi: Any, wo: Any, active: Any) -> Any:
        if self.sampler is not None:
            return self.sampler.pdf(wi, wo, active)
        return dr.select(active & (wi.z > 0) & (wo.z > 0), mi.warp.square_to_cosine_hemisphere_pdf(wo), 0.0)

    def sample(self, ctx: Any, si: Any, sample1: Any, sample2: Any, active: Any = True) -> tuple:
        wi = si.wi
        active = mi.Bool(active) & (wi.z > 0)
        if self.sampler is not None:
            wo, pdf = self.sampler.sample(wi, sample1, sample2, active)
        else:
            wo = mi.warp.square_to_cosine_hemisphere(sample2)
            pdf = self._pdf(wi, wo, active)
        active &= (wo.z > 0) & (pdf > 0)
        bs = dr.zeros(mi.BSDFSample3f)
        bs.wo = wo
        bs.pdf = dr.select(active, pdf, 0.0)
        bs.eta = 1.0
        bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
        bs.sampled_component = 0
        value = self.lookup(wi, wo, active) * (wo.z / dr.maximum(pdf, 1e-30))
        return bs, dr.select(active, spectrum_from_rgb(value, si.wavelengths), 0.0)

    def eval(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> Any:
        return spectrum_from_rgb(self.lookup(si.wi, wo, active) * dr.maximum(wo.z, 0.0), si.wavelengths)

    def pdf(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> Any:
        return self._pdf(si.wi, wo, mi.Bool(active))

    def eval_pdf(self, ctx: Any, si: Any, wo: Any, active: Any = True) -> tuple:
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def traverse(self, callback: Any) -> None:
        pass

    def to_string(self) -> str:
        return (f"MerlBSDF[filename={self.filename!r}, interpolation={self.interpolation}, "
                f"sampling={self.sampling}, rgb={self.rgb}]")
