"""ScatterLab's Mitsuba 3 plugins for your own scenes: ``import scatterlab.mitsuba`` after ``mi.set_variant``.

Registers, for the current variant (call :func:`register` again after switching variants):

============== ========== ==================================================================
plugin         kind       what it is (its class docstring is its manual)
============== ========== ==================================================================
``volpath_mnee`` integrator volumetric path tracing with next-event estimation through smooth
                          dielectrics (:class:`~scatterlab.render.integrators.volpath_mnee.VolpathMNEE`)
``sss_reference`` integrator a diffusion BSSRDF's subsurface light under ``bssrdf`` boundaries
                          (:class:`~scatterlab.render.sss.reference.integrator.SSSReference`)
``bssrdf``     BSDF       a translucent object's boundary: a database material or σs, σa, g, η
                          (:class:`~scatterlab.render.sss.material.BSSRDFMaterial`)
``merl``       BSDF       a MERL measured BRDF table (:class:`~scatterlab.render.merl.bsdf.MerlBSDF`)
``sss_maps``   integrator registered, but only ScatterLab's maps renderer can drive it (it needs the
                          scattered-radiosity maps attached each frame)
============== ========== ==================================================================

    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import scatterlab.mitsuba
    scene = mi.load_file("examples/translucent_marble.xml")
"""

from __future__ import annotations

from scatterlab.render.plugins import PLUGINS
from scatterlab.render.plugins import register_current as register

__all__ = ["PLUGINS", "register"]

register()
