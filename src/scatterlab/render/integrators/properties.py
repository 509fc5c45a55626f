"""Path-length properties every ScatterLab integrator plugin parses alike.

``max_depth`` follows Mitsuba's convention: the longest path in segments, −1 for no limit
(Russian roulette alone ends paths). ``rr_depth`` is the depth at which roulette starts.
``rr_cap_depth`` is the number of segments after which roulette's survival is capped below 1,
so that every path ends even where nothing absorbs (:mod:`~scatterlab.render.integrators.roulette`). The defaults differ by
plugin because their paths differ: ``volpath_mnee`` walks inside dense media (256, enough for
juice; the glass scene passes −1 for milk), ``sss_reference`` ends a walk at the translucent
boundary with the BSSRDF (16 surface bounces; its roulette survives with at most 0.95 from
``rr_depth`` on, so it needs no cap), ``sss_maps`` only follows Fresnel reflections (4).
``volpath_mnee``'s roulette weight window :data:`RR_WEIGHT` is here too, so that the CLI can name its
default without importing Mitsuba.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from scatterlab.errors import ScatterLabError

#: What −1 (no limit) becomes inside the kernels' depth comparisons.
NO_LIMIT = 2**31 - 1
#: Default ``rr_cap_depth``: segments after which roulette's survival is capped (:mod:`~scatterlab.render.integrators.roulette`).
CAP_DEPTH = 1 << 16


#: Default of ``volpath_mnee``'s ``rr_weight``: roulette plays only on paths whose weight has fallen below it
#: (a weight window's lower bound), surviving with weight / rr_weight. At 1 (pbrt's and Mitsuba's rule) a juice
#: path plays at nearly every vertex once absorption has taken a per cent and dies at the absorption rate; 0.5
#: keeps it until it has lost half its weight: the juice's variance per sample −32 % for +16 % time, 1.3× more
#: efficient; milk unchanged (``docs/notes/dense-media.md``).
RR_WEIGHT = 0.5


class PathDepths(NamedTuple):
    max_depth: int
    rr_depth: int
    cap_depth: int


def path_depths(props: Any, plugin: str, *, max_depth: int, rr_depth: int = 5) -> PathDepths:
    """(max_depth, rr_depth, rr_cap_depth) from a plugin's properties, −1 mapped to :data:`NO_LIMIT`; bad values raise."""
    depth = int(props.get("max_depth", max_depth))
    roulette = int(props.get("rr_depth", rr_depth))
    cap = int(props.get("rr_cap_depth", CAP_DEPTH))
    if depth == 0 or depth < -1 or roulette < 1 or cap < 1:
        raise ScatterLabError(f"{plugin}: max_depth must be ≥ 1 or −1 (no limit), rr_depth ≥ 1 and rr_cap_depth ≥ 1, "
                              f"got max_depth={depth}, rr_depth={roulette}, rr_cap_depth={cap}")
    return PathDepths(NO_LIMIT if depth == -1 else depth, roulette, cap)
