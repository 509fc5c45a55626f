"""The tabulated BSSRDF: the simulated empirical BSSRDF of note VIII as a model, interpolated from tables.

S_d(xᵢ, ωᵢ; xₒ) = σt′² E(σt′ r, φ; α′, g, η, θᵢ) / (4π C_φ(1/η)), where E is the exitance per unit area
(in transport mean free paths) per unit transmitted power that the walk measures, single and multiple
scattering together — everything the volume carries, which the dipoles' diffusive S_d leaves out — and
4π C_φ(1/η) the hemispherical integral of the exit Fresnel factor the renderer applies (so that
π∫F_t S_d cos = the walk's exitance). r = ‖xₒ − xᵢ‖, φ the azimuth of xₒ − xᵢ in xᵢ's tangent plane from
the incident light's forward direction, θᵢ the angle of ωᵢ from nᵢ. The table is planar by construction
(a semi-infinite slab): on curved or thin objects it errs where the dipoles do.

E is interpolated linearly in log E over t = (1 − α′)^{1/4}, g and η (per channel, when the parameters
are prepared), then over θᵢ, the radius bin position and the folded azimuth (per evaluation, in numpy or
a Dr.Jit kernel alike). Below the grid's lowest albedo (α′ < 0.01, single scattering alone) E is scaled in
proportion to α′.
"""

from __future__ import annotations

import sys
from types import SimpleNamespace
from typing import Any

import numpy as np

from scatterlab.bssrdf.fresnel import c_phi
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.ops import NUMPY
from scatterlab.bssrdf.tables import GRID, Table, bracket
from scatterlab.errors import ScatterLabError

#: E below this (relative to the table's peak) is treated as this, so log E stays finite.
LOG_FLOOR = 1e-12

_TABLE: Table | None = None


def table() -> Table:
    """The process-wide table (nodes loaded from the cache or built once)."""
    global _TABLE
    if _TABLE is None:
        _TABLE = Table()
    return _TABLE


def reset_table(new: Table | None = None) -> None:
    """Use ``new`` (or a fresh :class:`Table` with the current settings) from now on."""
    global _TABLE
    _TABLE = new


def cell_areas() -> np.ndarray:
    """Area of each (radius, folded azimuth) cell in transport mean free paths², both halves of the plane."""
    r = GRID.radius_edges
    return (r[1:] ** 2 - r[:-1] ** 2)[:, None] * (np.pi / GRID.azimuth_bins) * np.ones(GRID.azimuth_bins)


def channel_corners(alpha_prime: float, g: float, eta: float) -> tuple[list[tuple[tuple[int, int, int], float]], float]:
    """Grid nodes (t, g, η indices) and weights around one channel's medium, and the scale below α′ = 0.01."""
    t = (1.0 - alpha_prime) ** 0.25
    scale = 1.0
    if t > GRID.t_nodes[-1]:
        scale, t = alpha_prime / float(GRID.alpha_prime_nodes[-1]), float(GRID.t_nodes[-1])
    if t < GRID.t_nodes[0] - 1e-9:
        raise ScatterLabError(f"the tabulated BSSRDF covers reduced albedos up to {GRID.alpha_prime_nodes[0]:g}, "
                              f"got {alpha_prime:.6g} (a medium that barely absorbs needs a longer walk)")
    corners = [((it, ig, ie), wt * wg * we) for it, wt in bracket(GRID.t_nodes, t, "t = (1 − α′)^¼")
               for ig, wg in bracket(GRID.g_nodes, g, "g") for ie, we in bracket(GRID.eta_nodes, eta, "η")]
    return corners, scale


def needed_nodes(m: Medium, incidence_deg: float | None = None) -> list[tuple[int, int, int, int]]:
    """The table nodes (t, g, η, θ indices) that evaluating ``m`` reads: every θ, or those around one incidence."""
    channels = m.each_channel()
    thetas = _theta_nodes(incidence_deg)
    keys = []
    for medium in channels:
        corners, _ = channel_corners(float(medium.reduced_albedo), float(medium.g), medium.eta)
        keys += [(*corner, ith) for corner, _ in corners for ith in thetas]
    return list(dict.fromkeys(keys))


def _theta_nodes(incidence_deg: float | None) -> list[int]:
    if incidence_deg is None:
        return list(range(len(GRID.theta_nodes)))
    theta = min(float(incidence_deg), float(GRID.theta_nodes[-1]))
    return [i for i, _ in bracket(GRID.theta_nodes, theta, "incidence")]


def log_exitance(corners, thetas, source: Table | None = None) -> np.ndarray:
    """log E over (θ nodes ``thetas``, radius bins, folded azimuth bins), blended over ``corners``."""
    source = source or table()
    missing = [(*c, ith) for c, _ in corners for ith in thetas
               if (*c, ith) not in source.nodes and not source.path((*c, ith)).exists()]
    if missing and source.settings.progress:
        print(f"the tabulated BSSRDF walks {len(missing)} table node(s) first (cached afterwards in "
              f"{source.path(missing[0]).parent}; 'scatterlab bssrdf tabulate' builds them ahead)",
              file=sys.stderr, flush=True)
    areas = cell_areas()
    out = np.zeros((len(thetas), len(areas), GRID.azimuth_bins))
    for (it, ig, ie), weight in corners:
        for k, ith in enumerate(thetas):
            e = source.node((it, ig, ie, ith)).total.sum(axis=2) / areas
            if GRID.theta_nodes[ith] == 0.0:  # normal incidence is symmetric in φ: the mean of the cells is exact
                e = np.broadcast_to(e.mean(axis=1, keepdims=True), e.shape)
            out[k] += weight * np.log(np.maximum(e, LOG_FLOOR * max(float(e.max()), 1e-300)))
    return out


def tabulated_parameters(m: Medium, *, incidence_deg: float | None = None,
                         source: Table | None = None) -> SimpleNamespace:
    """Per channel: log E over the θ nodes (built or loaded as needed), σt′ (m⁻¹) and the normalisation.

    With ``incidence_deg`` only the θ nodes around it are read (a profile at one incidence); the others
    are NaN, so an evaluation at another angle cannot pass unnoticed.
    """
    channels = m.each_channel()
    n_theta = len(GRID.theta_nodes)
    thetas = _theta_nodes(incidence_deg)
    grids, sigma = [], []
    for medium in channels:
        corners, scale = channel_corners(float(medium.reduced_albedo), float(medium.g), medium.eta)
        grid = np.full((n_theta, len(GRID.radius_edges) - 1, GRID.azimuth_bins), np.nan)
        grid[thetas] = log_exitance(corners, thetas, source) + np.log(scale)
        grids.append(grid)
        sigma.append(float(medium.reduced_sigma_t))
    grid = np.stack(grids)
    return SimpleNamespace(channels=m.channels, lanes=False, flat=grid.ravel(), kernel_tables=("flat",),
                           sigma_t_p=tuple(sigma), norm=float(1.0 / (4.0 * np.pi * c_phi(1.0 / m.eta))),
                           shape=grid.shape[1:])


def tabulated_lane_parameters(span: Medium, *, source: Table | None = None) -> SimpleNamespace:
    """For media that vary per lane (textures, spectra): log E on the sub-grid of t and g nodes around every
    channel of ``span`` (a medium whose channels sample the field), one node wider in t on each side, over
    every θ node, blended over η. Lanes outside it are clamped to its edge."""
    channels = span.each_channel()
    t_index, g_index = set(), set()
    for medium in channels:
        corners, _ = channel_corners(float(medium.reduced_albedo), float(medium.g), medium.eta)
        t_index.update(c[0][0] for c in corners)
        g_index.update(c[0][1] for c in corners)
    t_lo, t_hi = max(min(t_index) - 1, 0), min(max(t_index) + 1, len(GRID.t_nodes) - 1)
    g_lo, g_hi = min(g_index), max(g_index)
    etas = bracket(GRID.eta_nodes, span.eta, "η")
    thetas = list(range(len(GRID.theta_nodes)))
    grid = np.stack([np.stack([log_exitance([((it, ig, ie), w) for ie, w in etas], thetas, source)
                               for ig in range(g_lo, g_hi + 1)]) for it in range(t_lo, t_hi + 1)])
    return SimpleNamespace(channels=span.channels, lanes=True, flat=grid.ravel(), kernel_tables=("flat",),
                           norm=float(1.0 / (4.0 * np.pi * c_phi(1.0 / span.eta))), shape=grid.shape[2:],
                           t_first=float(GRID.t_nodes[t_lo]), t_step=float(GRID.t_nodes[1] - GRID.t_nodes[0]),
                           t_count=t_hi - t_lo + 1, g_nodes=tuple(GRID.g_nodes[g_lo:g_hi + 1]))


def _lerp_index(ops, f, n):
    """Lower index, upper index and weight of continuous position ``f`` clamped to [0, n − 1]."""
    f = ops.minimum(ops.maximum(f, 0.0), float(n - 1))
    i0 = ops.minimum(ops.floor(f), float(max(n - 2, 0)))
    w = f - i0
    return i0, ops.select(w > 0.0, ops.minimum(i0 + 1.0, float(n - 1)), i0), w  # weight 0 reads one node only


def _node_position(ops, value, nodes):
    """The continuous index of ``value`` among increasing ``nodes`` (piecewise linear, clamped)."""
    position = 0.0 * value
    for k in range(len(nodes) - 1):
        inside = value > nodes[k]
        step = ops.minimum((value - nodes[k]) * (1.0 / (nodes[k + 1] - nodes[k])), 1.0)
        position = position + ops.select(inside, step, 0.0)
    return position


def _entries(ops, p, m):
    """Per channel (or lane entry): σt′, the grid corners [(flat offset, weight)] and a scale factor."""
    slab = int(np.prod(p.shape))
    if not p.lanes:
        return [(float(sigma), [(c * slab, 1.0)], 1.0) for c, sigma in enumerate(p.sigma_t_p)]
    out = []
    n_g = len(p.g_nodes)
    albedos, gs, sigmas = m.reduced_albedo, m.g, m.reduced_sigma_t
    try:
        count = len(albedos)  # channels, or a Dr.Jit spectrum's entries (RGB bands, wavelengths)
    except TypeError:
        albedos, gs, sigmas, count = [albedos], [gs], [sigmas], 1
    for j in range(count):
        alpha_p, g = albedos[j], gs[j]
        t = ops.sqrt(ops.sqrt(ops.maximum(1.0 - alpha_p, 0.0)))
        t_max = float(GRID.t_nodes[-1])
        scale = ops.select(t > t_max, alpha_p * (1.0 / float(GRID.alpha_prime_nodes[-1])), 1.0)
        t0, t1, wt = _lerp_index(ops, (ops.minimum(t, t_max) - p.t_first) * (1.0 / p.t_step), p.t_count)
        g0, g1, wg = _lerp_index(ops, _node_position(ops, g, p.g_nodes), n_g)
        corners = [((ti * n_g + gi) * slab, tw * gw) for ti, tw in ((t0, 1.0 - wt), (t1, wt))
                   for gi, gw in ((g0, 1.0 - wg), (g1, wg))]
        out.append((sigmas[j], corners, scale))
    return out


def tabulated_bssrdf(m: Medium, xi, ni, wi, xo, no, wo=None, *, ops: SimpleNamespace = NUMPY, params: Any = None):
    """The tabulated BSSRDF's S_d (module docstring), in m⁻² sr⁻¹, per channel.

    Parameters
    ----------
    m : Medium
        The medium: σs, σa (m⁻¹), g and the relative index η, per channel (or per lane in a kernel).
    xi, ni, wi : array_like
        Point of incidence (m), its outward normal and the direction towards the light, (..., 3).
    xo, no : array_like
        Point of emergence (m) and its outward normal, (..., 3).
    wo : array_like, optional
        Direction towards the viewer at xₒ: not used (the exit is F_t(ωₒ) times S_d).
    ops : SimpleNamespace, optional
        The array operations (numpy by default; the renderer passes Dr.Jit's).
    params : SimpleNamespace, optional
        :func:`tabulated_parameters` of the medium (or :func:`tabulated_lane_parameters` of a field), prepared once.

    Returns
    -------
    ndarray
        The spatial part S_d in m⁻², (..., channels).

    References
    ----------
    The thesis, note VIII (the simulated empirical BSSRDF, Eq. 1); its walk in :mod:`scatterlab.bssrdf.empirical`.
    """
    p = params or tabulated_parameters(m)
    n_theta, n_r, n_phi = p.shape
    x = xo - xi
    cos_i = ops.minimum(ops.maximum(ops.dot(wi, ni), 0.0), 1.0)
    theta_deg = ops.acos(cos_i) * (180.0 / np.pi)
    t0, t1, wt = _lerp_index(ops, theta_deg / float(GRID.theta_nodes[1] - GRID.theta_nodes[0]), n_theta)
    # the light's forward direction in the tangent plane, and xₒ − xᵢ there
    forward = ops.scale(ni, cos_i) - wi
    x_t = x - ops.scale(ni, ops.dot(x, ni))
    norm = ops.sqrt(ops.dot(forward, forward) * ops.dot(x_t, x_t))
    cos_phi = ops.select(norm > 1e-30, ops.dot(forward, x_t) / ops.select(norm > 1e-30, norm, 1.0), 1.0)
    phi = ops.acos(ops.minimum(ops.maximum(cos_phi, -1.0), 1.0))
    f0, f1, wf = _lerp_index(ops, phi * (n_phi / np.pi) - 0.5, n_phi)
    r = ops.sqrt(ops.dot(x, x))
    values = []
    for sigma, corners, scale in _entries(ops, p, m):
        rt = ops.maximum(r * sigma, GRID.r_min)
        position = (ops.log(rt * (1.0 / GRID.r_min)) + (rt - GRID.r_min) * (1.0 / GRID.r_lin)) * (1.0 / GRID.du) + 0.5
        r0, r1, wr = _lerp_index(ops, position, n_r)
        beyond = position > float(n_r) - 0.5  # past the last bin (64 transport mean free paths): no table, 0
        total = 0.0
        for base, cw in corners:
            for ti, tw in ((t0, 1.0 - wt), (t1, wt)):
                for ri, rw in ((r0, 1.0 - wr), (r1, wr)):
                    for fi, fw in ((f0, 1.0 - wf), (f1, wf)):
                        index = base + (ti * n_r + ri) * n_phi + fi
                        total = total + cw * tw * rw * fw * ops.gather(p.flat, index)
        values.append(ops.select(beyond, 0.0, ops.exp(total) * (sigma * sigma * p.norm) * scale))
    return ops.stack_channels(values, p.channels)
