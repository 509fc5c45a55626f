"""Russian roulette that ends every path, without bias.

A lossless scene can hold a path forever: a ray in a glass wall at a grazing angle is
totally reflected at both faces, the spawn offsets (outwards at one face, inwards at the
other) keep it there, and roulette on the path's weight never fires, since the weight stays
1. Which sample lands in which lane, and so which packet of lanes runs on, depends on the
CPU's vector width (8 lanes with AVX2, 16 with AVX-512): the hang showed on one machine and
not on another.

The guarantee: after ``cap_depth`` segments a path survives each further segment with
probability at most :data:`CAP_SURVIVAL`, and its weight is divided by the probability it
survived with, as in any roulette, so the estimator's expectation is unchanged (Arvo & Kirk
1990; pbrt-v4 §2.2.4). The chance that a path runs more than ``cap_depth + k`` segments is at
most ``CAP_SURVIVAL**k``: among 10⁹ paths, none runs 850 segments past the cap except with
probability 10⁻¹⁰. Only paths that would naturally be longer than the cap pay in variance; the
default cap (:data:`~scatterlab.render.integrators.properties.CAP_DEPTH`, 2¹⁶ segments) is 12 times the mean number of events
before absorption in whole milk's clearest band (σs/σa ≈ 5 200), the longest walks of any
built-in liquid.
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

#: Survival probability per segment beyond the cap.
CAP_SURVIVAL = 0.95


def survival(potential: Any, depth: Any, segments: Any, rr_depth: int, cap_depth: int) -> Any:
    """Probability that a path survives this segment's roulette.

    1 up to ``rr_depth`` (in the plugin's own depth, e.g. scattering events), then
    min(``potential``, 1); after ``cap_depth`` ``segments`` never above :data:`CAP_SURVIVAL`.
    """
    survive = dr.select(depth > rr_depth, dr.minimum(potential, 1.0), 1.0)
    return dr.select(segments > cap_depth, dr.minimum(survive, CAP_SURVIVAL), survive)


def play(sampler: Any, survive: Any, active: Any) -> tuple[Any, Any]:
    """Roulette with survival probability ``survive``: (the paths still alive, the factor 1/p for their weight).

    Paths with ``survive`` ≥ 1 draw no random number, so their sample sequence is unchanged.
    """
    playing = mi.Bool(active) & (survive < 1.0)
    alive = mi.Bool(active) & (~playing | (sampler.next_1d(playing) < survive))
    return alive, dr.select(playing, dr.rcp(survive), 1.0)
