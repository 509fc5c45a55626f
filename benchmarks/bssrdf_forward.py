"""The forward scattering dipole (Frederickx & Dutré 2017): accuracy per annulus, quadrature error, cost.

Part ``accuracy``: the exit-averaged model (the exitance it predicts) against an independent walk
(``bssrdf.reference.simulate``, 400 000 walks, the tabulated benchmark's seeds) per annulus 0.5–8 transport
mean free paths, green channel of marble, skin1 and potato, at 0° and 45° incidence, next to the diffusion
models. Part ``quadrature``: the path-length and exit-cosine rules (the numpy default and the render kernels')
against a converged one (96 × 24 nodes) over random media points, 0.05–20 mfp and 0–85°. Part ``cost``:
numpy microseconds per evaluation, with ωₒ and exit-averaged, next to the directional dipole. Part ``exit``: the
share of the emergent power per exit-cosine bin (five bins of cos θₒ) per annulus — what the walk bins, what
the forward dipole predicts from S_d(ωₒ), and F_t(ωₒ) cos θₒ, the distribution every other model assumes —
for skin1 (g = 0 and, at the same σs′, g = 0.9) and marble, normal incidence.

    python benchmarks/bssrdf_forward.py            # ≈ 7 min on 2 cores
    python benchmarks/bssrdf_forward.py --json     # JSON lines on stdout
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bssrdf_tabulated import emitter  # a sibling script: benchmarks/ is on the path when run as one

from scatterlab.bssrdf import Medium, forward
from scatterlab.bssrdf.fresnel import fresnel_transmittance
from scatterlab.bssrdf.models import ANALYTIC, MODELS
from scatterlab.bssrdf.profiles import annulus_profiles
from scatterlab.bssrdf.reference import simulate
from scatterlab.materials.measured import material

MATERIALS = ("marble", "skin1", "potato")
Z = np.array([0.0, 0.0, 1.0])


def accuracy(emit) -> None:
    for name in MATERIALS:
        m = material(name).medium().channel(1)
        mfp = 1 / float(m.reduced_sigma_t)
        edges = np.arange(0.5, 8.01, 0.5) * mfp
        for incidence in (0.0, 45.0):
            start = time.perf_counter()
            ref = simulate(m, incidence_deg=incidence, walks=400_000, radius_edges_m=np.concatenate([[0.0], edges]),
                           batches=16, seed=77)
            mean, error = (v[1:] for v in ref.exitance("total", azimuth_average=True))
            reference_seconds = time.perf_counter() - start
            models = annulus_profiles(m, ("forward", *ANALYTIC), incidence, edges)
            emit({"part": "accuracy", "material": name, "incidence_deg": incidence,
                  "alpha_prime": float(m.reduced_albedo), "g": float(m.g), "eta": m.eta,
                  "reference_seconds": reference_seconds, "reference_max_rel_error": float((error / mean).max()),
                  "max_deviation": {k: float(np.abs(v / mean - 1).max()) for k, v in models.items()},
                  "ratio": {k: (v / mean).round(4).tolist() for k, v in models.items()}})


def _random_points(m, count: int, rng):
    mfp = 1 / float(m.reduced_sigma_t)
    r = np.exp(rng.uniform(np.log(0.05), np.log(20.0), count)) * mfp
    phi = rng.uniform(0, 2 * np.pi, count)
    theta = np.radians(rng.uniform(0, 85, count))
    xo = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros(count)], axis=1)
    wi = np.stack([np.sin(theta), np.zeros(count), np.cos(theta)], axis=1)
    return np.zeros((count, 3)), np.broadcast_to(Z, (count, 3)), wi, xo


def quadrature(emit) -> None:
    rng = np.random.default_rng(3)
    for name in (*MATERIALS, "ketchup"):
        m = material(name).medium().channel(1)
        xi, n, wi, xo = _random_points(m, 3000, rng)
        converged = forward.forward_dipole(m, xi, n, wi, xo, n, params=forward.forward_dipole_parameters(m, 96, 24))
        for label, params in (("numpy", forward.forward_dipole_parameters(m)),
                              ("kernel", forward.forward_dipole_kernel_parameters(m))):
            deviation = np.abs(forward.forward_dipole(m, xi, n, wi, xo, n, params=params) / converged - 1)
            emit({"part": "quadrature", "material": name, "rule": label, "path_nodes": params.path_count,
                  "exit_cosine_nodes": len(params.exit_cosines), "max_deviation": float(deviation.max()),
                  "p99_deviation": float(np.quantile(deviation, 0.99))})


def cost(emit) -> None:
    rng = np.random.default_rng(4)
    m = material("skin1").medium()
    count = 20_000
    xi, n, wi, xo = _random_points(m.channel(1), count, rng)
    wo = np.broadcast_to(Z, (count, 3))
    for label, call in (("forward, with wo", lambda: MODELS["forward"](m, xi, n, wi, xo, n, wo)),
                        ("forward, exit-averaged", lambda: MODELS["forward"](m, xi, n, wi, xo, n)),
                        ("directional", lambda: MODELS["directional"](m, xi, n, wi, xo, n))):
        start = time.perf_counter()
        call()
        emit({"part": "cost", "model": label, "channels": 3,
              "microseconds_per_evaluation": (time.perf_counter() - start) / count * 1e6})


def _exit_shares(m, edges_m, cos_edges) -> np.ndarray:
    """The forward dipole's share of the emergent power per exit-cosine bin, per annulus (normal incidence):
    ∫ dA ∫ F_t(μ) μ S_d(ωₒ) dωₒ over each bin, by quadrature (4 radii × 16 azimuths × 4 cosines × 12 exit
    azimuths)."""
    y, v = np.polynomial.legendre.leggauss(4)
    exit_azimuths = (np.arange(12) + 0.5) * 2 * np.pi / 12
    shares = []
    for lo, hi in zip(edges_m[:-1], edges_m[1:]):
        r = np.sqrt(lo * lo + (np.arange(4) + 0.5) / 4 * (hi * hi - lo * lo))
        radius, azimuth = np.meshgrid(r, (np.arange(16) + 0.5) * 2 * np.pi / 16)
        xo = np.stack([(radius * np.cos(azimuth)).ravel(), (radius * np.sin(azimuth)).ravel(),
                       np.zeros(radius.size)], axis=1)
        power = []
        for c0, c1 in zip(cos_edges[:-1], cos_edges[1:]):
            mu, phi = np.meshgrid(c0 + (c1 - c0) * (y + 1) / 2, exit_azimuths, indexing="ij")
            weight = (np.outer(v * (c1 - c0) / 2, np.full(12, 2 * np.pi / 12)).ravel()
                      * fresnel_transmittance(mu.ravel(), m.eta) * mu.ravel())
            wo = np.stack([np.sqrt(1 - mu**2) * np.cos(phi), np.sqrt(1 - mu**2) * np.sin(phi), mu], -1).reshape(-1, 3)
            count = len(xo) * len(wo)
            many = lambda a: np.broadcast_to(a, (count, 3))  # noqa: E731
            s_d = forward.forward_dipole(m, many(np.zeros(3)), many(Z), many(Z), np.repeat(xo, len(wo), axis=0),
                                         many(Z), np.tile(wo, (len(xo), 1)))
            power.append(np.sum(s_d * np.tile(weight, len(xo))))
        shares.append(np.array(power) / np.sum(power))
    return np.array(shares)


def exit_directions(emit) -> None:
    for name, g in (("skin1", 0.0), ("skin1", 0.9), ("marble", 0.0)):
        base = material(name).medium().channel(1)
        m = Medium(float(base.reduced_sigma_s) / (1 - g), float(base.sigma_a), g, base.eta)
        mfp = 1 / float(m.reduced_sigma_t)
        edges = np.array([0.25, 0.5, 1.0, 2.0, 4.0, 8.0]) * mfp
        ref = simulate(m, walks=200_000, radius_edges_m=np.concatenate([[0.0], edges]), batches=16, seed=77)
        counts = (ref.single + ref.multiple).sum(axis=2)[:, 1:, :]  # (batches, annulus, exit cosine)
        walk_shares = counts / counts.sum(axis=2, keepdims=True)
        cosine = ref.cos_edges
        y, v = np.polynomial.legendre.leggauss(64)
        diffuse = np.array([np.sum(v * (c1 - c0) / 2 * fresnel_transmittance(c0 + (c1 - c0) * (y + 1) / 2, m.eta)
                                   * (c0 + (c1 - c0) * (y + 1) / 2)) for c0, c1 in zip(cosine[:-1], cosine[1:])])
        emit({"part": "exit", "material": name, "g": g, "cos_edges": cosine.tolist(),
              "annuli_mfp": (edges / mfp).tolist(),
              "walk": walk_shares.mean(axis=0).round(4).tolist(),
              "walk_error": (walk_shares.std(axis=0, ddof=1) / np.sqrt(len(walk_shares))).max().round(4).item(),
              "forward": _exit_shares(m, edges, cosine).round(4).tolist(),
              "fresnel_cosine": (diffuse / diffuse.sum()).round(4).tolist()})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("all", "accuracy", "quadrature", "cost", "exit"), default="all")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    emit = emitter(args.json)
    for part, run in (("accuracy", accuracy), ("quadrature", quadrature), ("cost", cost), ("exit", exit_directions)):
        if args.part in ("all", part):
            run(emit)


if __name__ == "__main__":
    main()
