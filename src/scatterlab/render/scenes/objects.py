"""Objects a scene places on its floor or table: the built-in solids, the animated blob, or a user's
PLY/OBJ mesh, scaled so that the largest side is ``size_m``, turned about the vertical and moved."""

from __future__ import annotations

import math
import warnings
from functools import lru_cache
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry import TriangleMesh
from scatterlab.geometry.solids import SOLIDS, animated_blob

SHAPES = (*SOLIDS, "blob", "mesh")
#: An object floats this far (in its sizes) above the floor, so no faces coincide.
FLOOR_GAP = 1e-3


@lru_cache(maxsize=8)
def solid(name: str) -> TriangleMesh:
    """A built-in solid of unit size, standing on z = 0."""
    return SOLIDS[name]()


def object_height(shape: str) -> float:
    """An object's height in its sizes (1 for a mesh and the blob)."""
    if shape in ("mesh", "blob"):
        return 1.0
    return float(solid(shape).vertices[:, 2].max())


def posed(vertices: np.ndarray, normals: np.ndarray, faces: np.ndarray, *, turn_deg: float,
          offset_m: Sequence[float]) -> TriangleMesh:
    """Turned by ``turn_deg`` about the vertical axis, then moved by ``offset_m`` (a rigid motion)."""
    angle = math.radians(turn_deg)
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return TriangleMesh(vertices @ turn.T + np.asarray(offset_m, float), faces, normals @ turn.T)


def solid_mesh(shape: str, size_m: float, *, time_s: float = 0.0, turn_deg: float = 0.0,
               offset_m: Sequence[float] = (0.0, 0.0, 0.0)) -> TriangleMesh:
    """A built-in solid (or the blob at ``time_s``) in metres, posed."""
    if shape == "mesh":
        raise ScatterLabError("solid_mesh builds the built-in solids; a user mesh is read by user_mesh")
    mesh = animated_blob(time_s) if shape == "blob" else solid(shape)
    return posed(mesh.vertices * size_m, mesh.normals, mesh.faces, turn_deg=turn_deg, offset_m=offset_m)


def user_mesh(mi: Any, path: str | Path, size_m: float, bsdf: Any, interior: Any = None, *, shape_id: str = "object",
              turn_deg: float = 0.0, offset_m: Sequence[float] = (0.0, 0.0, 0.0)) -> Any:
    """A PLY/OBJ file as a Mitsuba shape, fitted like the built-in solids (largest side = ``size_m``,
    centred on the vertical axis, its bottom at z = 0), then posed."""
    path = Path(path)
    if not path.is_file():
        raise ScatterLabError(f"mesh file {path} does not exist")
    entry = {"type": path.suffix.lower().lstrip("."), "filename": str(path), "bsdf": bsdf, "id": shape_id}
    if interior is not None:
        entry["interior"] = interior
    try:
        mesh = mi.load_dict(entry)
    except RuntimeError as exc:
        raise ScatterLabError(f"cannot read mesh {path}: {str(exc).splitlines()[-1]}") from None
    params = mi.traverse(mesh)
    vertices = np.array(params["vertex_positions"], dtype=float).reshape(-1, 3)
    faces = np.array(params["faces"], dtype=np.int64).reshape(-1, 3)
    extent = float(np.max(np.ptp(vertices, axis=0))) if len(faces) else 0.0
    if not math.isfinite(extent) or extent <= 0:
        raise ScatterLabError(f"mesh {path} has no triangles with any extent")
    _check_closed(vertices, faces, path)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    # fit in place (a uniform scale and a shift leave the normals as they are)
    centre = np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])
    normals = np.array(params["vertex_normals"], dtype=float).reshape(-1, 3)
    fitted = posed((vertices - centre) * (size_m / extent), normals, faces, turn_deg=turn_deg, offset_m=offset_m)
    params["vertex_positions"] = mi.Float(fitted.vertices.astype(np.float32).ravel())
    if len(normals):
        params["vertex_normals"] = mi.Float(fitted.normals.astype(np.float32).ravel())
    params.update()
    return mesh


def _check_closed(vertices: np.ndarray, faces: np.ndarray, path: Path) -> None:
    """Warn when a user mesh has open edges or faces wound inwards: the BSSRDF (and the volume
    render) assume a closed object whose normals face outwards."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    open_edges = int(np.sum(counts != 2))
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    signed_volume = float(np.sum(np.einsum("ij,ij->i", a, np.cross(b, c)))) / 6.0
    if open_edges:
        warnings.warn(f"{path.name} is not closed ({open_edges} edges not shared by exactly two faces): "
                      "light may leak where the surface is open", stacklevel=4)
    elif signed_volume < 0:
        warnings.warn(f"{path.name} has its faces wound inwards: flip them, or the object renders black",
                      stacklevel=4)
