"""``sss_maps``: the composition pass of the scattered-radiosity maps (step 3 of paper III, Fig. 3).

Per camera ray: at the translucent object L_o = F_t(ωₒ) B(xₒ)/π (Eq. 5) with B from the maps
(Algorithm 1, :mod:`~scatterlab.render.sss.maps.lookup`), plus the Fresnel-reflected ray (followed up to ``max_depth``
reflections, so the environment and the floor show in the boundary); at any other surface the
direct light of the scene's emitters (one light sample) and the emergent light of the VPLs
(Eq. 15, :mod:`~scatterlab.render.sss.maps.vpl`). Nothing else: like the paper, no interreflections.

The light that comes through the object is linear in the radiosity texture, so the integrator
returns it separately for two textures (AOVs ``first.*`` and ``second.*``) and everything else as
its image: :class:`~scatterlab.render.sss.maps.renderer.MapsRenderer` weights a frame's own estimate against the cached
maps so that a fixed camera averages every frame's samples uniformly.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from scatterlab.errors import ScatterLabError
from scatterlab.render.integrators.properties import path_depths
from scatterlab.render.integrators.roulette import play, survival

AOVS = ["first.R", "first.G", "first.B", "second.R", "second.G", "second.B"]


class SSSMaps(mi.SamplingIntegrator):
    """Composition with cached scattered radiosity (paper III, Algorithm 1); :meth:`attach` gives it
    the maps and VPLs to read, so it runs inside :class:`~scatterlab.render.sss.maps.renderer.MapsRenderer`.

    .. pluginparameters::

     * - max_depth
       - |int|
       - Fresnel reflections followed; −1: none (default 4)
     * - rr_cap_depth
       - |int|
       - Reflections after which each further one is followed with probability 0.95, its weight compensated, so that every path ends (default 65536, :mod:`~scatterlab.render.integrators.roulette`)
    """

    def __init__(self, props: Any) -> None:
        super().__init__(props)
        self.max_depth, _, self.cap_depth = path_depths(props, "sss_maps", max_depth=4)
        self.shape = self.lookup = self.vpls = None
        self.eta = 1.0

    def attach(self, shape: Any, eta: float, lookup: Any, vpls: Any) -> None:
        """The translucent shape, its relative index, a bound :class:`~scatterlab.render.sss.maps.lookup.MapLookup` and :class:`~scatterlab.render.sss.maps.vpl.VPLGather`."""
        self.shape, self.eta, self.lookup, self.vpls = shape, float(eta), lookup, vpls

    def aov_names(self) -> list[str]:
        return list(AOVS)

    def render(self, scene: Any, sensor: Any = 0, seed: Any = 0, spp: int = 0, develop: bool = True,
               evaluate: bool = True) -> Any:
        if self.lookup is None:
            raise ScatterLabError("sss_maps renders through scatterlab.render.sss.maps.MapsRenderer, which "
                                  "computes the radiosity maps first")
        if isinstance(sensor, int):  # resolve here: the C++ overload would call this override again
            sensor = scene.sensors()[sensor]
        return super().render(scene, sensor, seed, spp, develop, evaluate)

    @dr.syntax
    def sample(self, scene: Any, sampler: Any, ray: Any, medium: Any = None, active: Any = True) -> tuple:
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        L, first, second = mi.Spectrum(0.0), mi.Spectrum(0.0), mi.Spectrum(0.0)
        beta = mi.Spectrum(1.0)
        depth = mi.UInt32(0)
        ctx = mi.BSDFContext()
        while active:
            si = scene.ray_intersect(ray, active)
            L += beta * si.emitter(scene).eval(si, active)
            active &= si.is_valid()
            translucent = active & (si.shape == mi.ShapePtr(self.shape))
            cos_out = mi.Frame3f.cos_theta(si.wi)
            reflectance = mi.fresnel(cos_out, self.eta)[0]
            outside = translucent & (cos_out > 0)
            b_first, b_second, _ = self.lookup.radiosity(si.p, si.sh_frame.n, outside)
            through = beta * ((1.0 - reflectance) * dr.inv_pi)
            first += dr.select(outside, through * b_first, 0.0)
            second += dr.select(outside, through * b_second, 0.0)

            ordinary = active & ~translucent
            bsdf = si.bsdf(ray)
            ordinary &= mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            ds, weight = scene.sample_emitter_direction(si, sampler.next_2d(ordinary), True, ordinary)
            value = bsdf.eval(ctx, si, si.to_local(ds.d), ordinary)
            L += dr.select(ordinary & (ds.pdf > 0), beta * value * weight, 0.0)
            g_first, g_second = self.vpls.gather(scene, si, bsdf, ordinary)
            first += beta * g_first
            second += beta * g_second

            beta *= reflectance
            ray = si.spawn_ray(si.to_world(mi.reflect(si.wi)))
            depth += 1
            active = outside & (depth < self.max_depth) & dr.any(beta > 0)
            active, boost = play(sampler, survival(1.0, depth, depth, 0, self.cap_depth), active)
            beta *= boost
        return L, mi.Bool(True), [first.x, first.y, first.z, second.x, second.y, second.z]

    def to_string(self) -> str:
        return f"SSSMaps[max_depth={self.max_depth}, rr_cap_depth={self.cap_depth}]"
