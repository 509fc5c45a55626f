"""ScatterLab's own Mitsuba integrators, registered as plugins when the variant is chosen.

``volpath_mnee``: volumetric path tracing with next-event estimation through chains of
smooth refractive interfaces (:mod:`.volpath_mnee`); ``sss_reference`` with the ``bssrdf``
BSDF: translucent objects rendered with a diffusion BSSRDF (:mod:`scatterlab.render.sss`);
``sss_maps``: their composition from scattered-radiosity maps (:mod:`scatterlab.render.sss_maps`).
"""

from __future__ import annotations

from typing import Any

#: Plugin names this package registers with Mitsuba.
PLUGINS = ("volpath_mnee", "sss_reference", "sss_maps", "bssrdf")

#: Integrators the juice scenes, the CLI and the viewer offer; the first is the default
#: (fastest to converge behind glass, see benchmarks/RESULTS.md).
INTEGRATORS = ("volpath_mnee", "volpathmis", "volpath")
DEFAULT_INTEGRATOR = INTEGRATORS[0]


def register(mi: Any) -> None:
    """Register the plugins for the current variant (call after ``mi.set_variant``)."""
    from scatterlab.render.integrators.volpath_mnee import VolpathMNEE

    from scatterlab.render.sss import INTEGRATOR_PLUGIN, MATERIAL_PLUGIN
    from scatterlab.render.sss.integrator import SSSReference
    from scatterlab.render.sss.material import BSSRDFMaterial
    from scatterlab.render.sss_maps.integrator import SSSMaps

    mi.register_integrator("volpath_mnee", lambda props: VolpathMNEE(props))
    mi.register_integrator(INTEGRATOR_PLUGIN, lambda props: SSSReference(props))
    mi.register_integrator("sss_maps", lambda props: SSSMaps(props))
    mi.register_bsdf(MATERIAL_PLUGIN, lambda props: BSSRDFMaterial(props))
