"""ScatterLab's own Mitsuba integrators, registered as plugins when the variant is chosen.

``volpath_mnee``: volumetric path tracing with next-event estimation through chains of
smooth refractive interfaces (:mod:`.volpath_mnee`).
"""

from __future__ import annotations

from typing import Any

#: Plugin names this package registers with Mitsuba.
PLUGINS = ("volpath_mnee",)

#: Integrators the juice scenes, the CLI and the viewer offer; the first is the default
#: (fastest to converge behind glass, see benchmarks/RESULTS.md).
INTEGRATORS = ("volpath_mnee", "volpathmis", "volpath")
DEFAULT_INTEGRATOR = INTEGRATORS[0]


def register(mi: Any) -> None:
    """Register the plugins for the current variant (call after ``mi.set_variant``)."""
    from scatterlab.render.integrators.volpath_mnee import VolpathMNEE

    mi.register_integrator("volpath_mnee", lambda props: VolpathMNEE(props))
