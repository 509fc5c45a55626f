"""ScatterLab's own Mitsuba integrators (registered by :func:`scatterlab.render.plugins.register`).

``volpath_mnee``: volumetric path tracing with next-event estimation through chains of
smooth refractive interfaces (:mod:`~scatterlab.render.integrators.volpath_mnee`); ``sss_reference`` with the ``bssrdf``
BSDF: translucent objects rendered with a diffusion BSSRDF (:mod:`scatterlab.render.sss`);
``sss_maps``: their composition from scattered-radiosity maps (:mod:`scatterlab.render.sss.maps`).
"""

from __future__ import annotations

#: Integrators the juice scenes, the CLI and the viewer offer; the first is the default
#: (fastest to converge behind glass, see benchmarks/RESULTS.md).
INTEGRATORS = ("volpath_mnee", "volpathmis", "volpath")
DEFAULT_INTEGRATOR = INTEGRATORS[0]

