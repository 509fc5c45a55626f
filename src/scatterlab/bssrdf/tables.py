"""Tables of the simulated empirical BSSRDF: one dimensionless table for every material, built once, cached.

Lengths are in transport mean free paths 1/σt′, so a node depends on the reduced albedo α′, g, η and the
angle of incidence θᵢ alone. Nodes lie on a fixed grid (:data:`GRID`): t = (1 − α′)^{1/4} uniform (dense
near α′ = 1, where profiles change fastest), g, η and θᵢ on the listed values. A node holds the walk's ρ
per (radius, folded azimuth, outgoing-cosine) bin (:mod:`scatterlab.bssrdf.empirical`), its standard
errors, the walk's total escape, and its provenance. Nodes are built on demand, each stored once as
``.npz`` in the per-user cache (``$XDG_CACHE_HOME/scatterlab/bssrdf-tables``, or ``~/.cache/…``);
:func:`write_table` / :func:`import_table` move a set of nodes between machines as one file.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scatterlab.bssrdf.empirical import walk
from scatterlab.errors import ScatterLabError

FORMAT_VERSION = 1


@dataclass(frozen=True)
class Grid:
    """The table's nodes and bins (in transport mean free paths)."""

    t_nodes: np.ndarray  # t = (1 − α′)^{1/4}, uniform
    g_nodes: tuple[float, ...]
    eta_nodes: tuple[float, ...]
    theta_nodes: np.ndarray  # degrees, uniform
    r_min: float  # the inner disc's radius
    r_lin: float  # radius beyond which the bins become uniform in r
    du: float  # bin width in u = ln(r / r_min) + (r − r_min) / r_lin
    r_max: float
    azimuth_bins: int
    cos_bins: int

    @property
    def radius_edges(self) -> np.ndarray:
        """0, r_min, then edges uniform in u: logarithmic near the entry point, uniform (Δr ≈ Δu r_lin) far."""
        u_max = np.log(self.r_max / self.r_min) + (self.r_max - self.r_min) / self.r_lin
        u = np.arange(0.0, u_max + 0.5 * self.du, self.du)
        r = np.empty_like(u)
        guess = self.r_min * np.exp(u)
        for i, ui in enumerate(u):  # Newton on ln(r/r_min) + (r − r_min)/r_lin = u
            x = min(guess[i], self.r_min + ui * self.r_lin)
            for _ in range(60):
                x -= (np.log(x / self.r_min) + (x - self.r_min) / self.r_lin - ui) / (1.0 / x + 1.0 / self.r_lin)
            r[i] = x
        return np.concatenate([[0.0], r])

    def radius_index(self, r: np.ndarray) -> np.ndarray:
        """The continuous bin position of radius ``r`` (bin k's centre at k; the inner disc is bin 0)."""
        r = np.maximum(r, self.r_min)
        return (np.log(r / self.r_min) + (r - self.r_min) / self.r_lin) / self.du + 0.5

    @property
    def alpha_prime_nodes(self) -> np.ndarray:
        return 1.0 - self.t_nodes**4


GRID = Grid(
    t_nodes=np.linspace(0.1, 0.99**0.25, 16),  # α′ from 0.9999 down to 0.01
    g_nodes=(0.0, 0.3, 0.6, 0.8, 0.9, 0.95),
    eta_nodes=(1.0, 1.1, 1.2, 1.3, 1.33, 1.4, 1.5, 1.6, 1.8, 2.0),
    theta_nodes=np.linspace(0.0, 87.5, 8),
    r_min=0.01, r_lin=2.0, du=0.25, r_max=64.0, azimuth_bins=8, cos_bins=4,
)


@dataclass(frozen=True)
class Node:
    """One (α′, g, η, θᵢ) node: ρ per bin (n_r, n_φ, n_cos), single and multiple scattering, and provenance."""

    key: tuple[int, int, int, int]
    single: np.ndarray
    multiple: np.ndarray
    error: np.ndarray  # standard error of single + multiple per bin
    escaped: float  # the walk's total emergent power per transmitted power
    escaped_error: float
    provenance: dict

    @property
    def total(self) -> np.ndarray:
        return self.single + self.multiple


def cache_folder() -> Path:
    """The per-user table cache: ``$XDG_CACHE_HOME/scatterlab/bssrdf-tables`` (default ``~/.cache``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "scatterlab" / "bssrdf-tables"


@dataclass
class Settings:
    """How nodes are built: photons per node, batches, seed; the cache folder."""

    walks: int = 40_000
    batches: int = 8
    seed: int = 0
    folder: Path | None = None  # None: cache_folder()
    progress: bool = True


def _settings_from_environment() -> Settings:
    """Defaults, or ``SCATTERLAB_BSSRDF_TABLES`` (a folder) and ``SCATTERLAB_BSSRDF_TABLE_WALKS`` when set (a
    test session sets both, so that the processes it starts share its small tables and never the user's)."""
    settings = Settings()
    if os.environ.get("SCATTERLAB_BSSRDF_TABLES"):
        settings.folder = Path(os.environ["SCATTERLAB_BSSRDF_TABLES"])
    walks = os.environ.get("SCATTERLAB_BSSRDF_TABLE_WALKS")
    if walks:
        if not walks.isdigit() or int(walks) < 100:
            raise ScatterLabError(f"SCATTERLAB_BSSRDF_TABLE_WALKS must be an integer ≥ 100, got {walks!r}")
        settings.walks = int(walks)
    return settings


SETTINGS = _settings_from_environment()


@dataclass
class Table:
    """Nodes of :data:`GRID`, loaded from the cache or built (and cached) when first needed."""

    settings: Settings = field(default_factory=lambda: SETTINGS)
    nodes: dict = field(default_factory=dict)

    def path(self, key: tuple[int, int, int, int]) -> Path:
        s = self.settings
        name = "node_t{}_g{}_eta{}_th{}_w{}_s{}_v{}.npz".format(*key, s.walks, s.seed, FORMAT_VERSION)
        return (s.folder or cache_folder()) / name

    def node(self, key: tuple[int, int, int, int]) -> Node:
        """The node at grid indices (t, g, η, θ): from memory, the cache, or a new walk."""
        if key in self.nodes:
            return self.nodes[key]
        path = self.path(key)
        node = _load_node(path) if path.exists() else None
        if node is None:
            node = self.build(key)
            _save_nodes(path, [node])
        self.nodes[key] = node
        return node

    def build(self, key: tuple[int, int, int, int]) -> Node:
        """Walk the photons of one node (σt = 1; radii converted to transport mean free paths)."""
        it, ig, ie, ith = key
        alpha_p, g = float(GRID.alpha_prime_nodes[it]), GRID.g_nodes[ig]
        eta, theta = GRID.eta_nodes[ie], float(GRID.theta_nodes[ith])
        albedo = alpha_p / (1.0 - g + g * alpha_p)  # from α′ = (1 − g)α / (1 − gα)
        sigma_t_p = 1.0 - g * albedo  # σt′ when σt = 1
        s = self.settings
        start = time.perf_counter()
        if s.progress:
            print(f"  BSSRDF table node α′={alpha_p:.5f} g={g:g} η={eta:g} θ={theta:g}° ({s.walks} walks) ...",
                  file=sys.stderr, end="", flush=True)
        result = walk(albedo, g, eta, theta, GRID.radius_edges / sigma_t_p, azimuth_bins=GRID.azimuth_bins,
                      cos_bins=GRID.cos_bins, walks=s.walks, batches=s.batches,
                      seed=s.seed * 1_000_003 + hash_key(key))
        if s.progress:
            print(f" {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
        single, _ = result.mean_and_error(result.single)
        multiple, _ = result.mean_and_error(result.multiple)
        _, error = result.mean_and_error(result.total)
        escaped, escaped_error = result.mean_and_error(result.escaped)
        provenance = dict(alpha_prime=alpha_p, g=g, eta=eta, incidence_deg=theta, walks=result.walks,
                          batches=s.batches, seed=s.seed, events=result.events, seconds=result.seconds,
                          version=FORMAT_VERSION, estimator="connections (note VIII §1)")
        return Node(key, single, multiple, error, float(escaped), float(escaped_error), provenance)


def hash_key(key: tuple[int, int, int, int]) -> int:
    """A seed offset per node, so nodes are independent and reproducible."""
    it, ig, ie, ith = key
    return ((it * 31 + ig) * 31 + ie) * 31 + ith


def bracket(nodes: np.ndarray | tuple[float, ...], value: float, name: str) -> list[tuple[int, float]]:
    """(index, weight) of the nodes around ``value`` for linear interpolation (one node when on it)."""
    nodes = np.asarray(nodes, dtype=float)
    if not nodes[0] - 1e-9 <= value <= nodes[-1] + 1e-9:
        raise ScatterLabError(f"the tabulated BSSRDF covers {name} in [{nodes[0]:g}, {nodes[-1]:g}], got {value:g}")
    i = int(np.clip(np.searchsorted(nodes, value, side="right") - 1, 0, len(nodes) - 2))
    w = (value - nodes[i]) / (nodes[i + 1] - nodes[i])
    pairs = [(i, 1.0 - w), (i + 1, w)]
    return [(k, float(x)) for k, x in pairs if x > 1e-9]


def _node_arrays(node: Node) -> dict[str, np.ndarray]:
    """A node's arrays under its key's prefix (one .npz holds many nodes)."""
    prefix = "n{}_{}_{}_{}_".format(*node.key)
    out = {prefix + "single": node.single, prefix + "multiple": node.multiple, prefix + "error": node.error,
           prefix + "escaped": np.array([node.escaped, node.escaped_error]),
           prefix + "provenance": np.array(repr(sorted(node.provenance.items())))}
    return out


def _save_nodes(path: Path, nodes: list[Node], *, overwrite: bool = True) -> None:
    """Write nodes atomically (a temporary file renamed over the target)."""
    from scatterlab.files import write_atomically

    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"format_version": np.array(FORMAT_VERSION), "radius_edges": GRID.radius_edges}
    for node in nodes:
        arrays.update(_node_arrays(node))

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)

    write_atomically(path, write, overwrite=overwrite)


def _read_nodes(path: Path) -> list[Node]:
    import ast

    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ScatterLabError(f"{path}: not a BSSRDF table ({exc})") from None
    with data:
        if "format_version" not in data or int(data["format_version"]) != FORMAT_VERSION:
            raise ScatterLabError(f"{path}: not a version-{FORMAT_VERSION} BSSRDF table")
        if not np.array_equal(data["radius_edges"], GRID.radius_edges):
            raise ScatterLabError(f"{path}: its radius bins differ from this version's grid")
        nodes = []
        for name in data.files:
            if not name.endswith("_single"):
                continue
            prefix = name[: -len("single")]
            key = tuple(int(k) for k in prefix[1:-1].split("_"))
            escaped = data[prefix + "escaped"]
            nodes.append(Node(key, data[prefix + "single"], data[prefix + "multiple"], data[prefix + "error"],
                              float(escaped[0]), float(escaped[1]),
                              dict(ast.literal_eval(str(data[prefix + "provenance"])))))
    return nodes


def _load_node(path: Path) -> Node | None:
    try:
        nodes = _read_nodes(path)
    except ScatterLabError:
        return None  # a stale or damaged cache entry is rebuilt
    return nodes[0] if len(nodes) == 1 else None


def write_table(path: str | Path, nodes: list[Node], *, overwrite: bool = False) -> Path:
    """Write ``nodes`` as one shareable ``.npz`` (with each node's provenance)."""
    path = Path(path)
    _save_nodes(path, nodes, overwrite=overwrite)
    return path


def import_table(path: str | Path, table: Table | None = None) -> list[Node]:
    """Read a table file written by :func:`write_table` into the cache (and ``table``'s memory)."""
    table = table or Table()
    nodes = _read_nodes(Path(path))
    for node in nodes:
        walks = node.provenance.get("walks")
        settings = Settings(walks=int(walks), seed=int(node.provenance.get("seed", 0)),
                            folder=table.settings.folder)
        _save_nodes(Table(settings).path(node.key), [node])
        if walks == table.settings.walks and node.provenance.get("seed") == table.settings.seed:
            table.nodes[node.key] = node
    return nodes
