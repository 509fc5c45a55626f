"""The painted model: a triangle mesh, one material label per vertex, the palette's names; the brush,
undo/redo, and the painting file (paper V §3: "we intersect a sphere with the vertices of the model
[and] write a material label on a per-vertex data structure").

A painting file is JSON (``format`` "scatterlab.painting", version 1): the palette (names, and the
MERL file or synthetic preset each came from), the mesh's vertex and face counts with a SHA-256 of
its vertex positions, and the labels as base64 of little-endian uint16. The mesh itself is written
next to it as PLY. Loading checks that the two belong together.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.files import write_atomically
from scatterlab.geometry.meshes import TriangleMesh

FORMAT, VERSION = "scatterlab.painting", 1
MAX_MATERIALS = 64


def checksum(mesh: TriangleMesh) -> str:
    """SHA-256 of the vertex positions as float32: what ties a painting file to its mesh."""
    return hashlib.sha256(np.ascontiguousarray(mesh.vertices, "<f4").tobytes()).hexdigest()


def _from_trimesh(mesh) -> TriangleMesh:
    return TriangleMesh(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32),
                        np.asarray(mesh.vertex_normals, np.float32))


def load_mesh(path: str | os.PathLike) -> TriangleMesh:
    """A triangle mesh from PLY, OBJ, glTF/GLB or STL (trimesh; a scene is merged into one mesh)."""
    import trimesh

    source = Path(path)
    if not source.is_file():
        raise ScatterLabError(f"mesh file {source} does not exist")
    try:
        loaded = trimesh.load(source, force="mesh", process=True)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many types for a bad file
        raise ScatterLabError(f"{source.name} is not a mesh trimesh can read: {exc}") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise ScatterLabError(f"{source.name} holds no triangles")
    return _from_trimesh(loaded)


def default_mesh() -> TriangleMesh:
    """The procedural bunny of :mod:`scatterlab.geometry.solids` (unit size, resting on z = 0)."""
    from scatterlab.geometry.solids import bunny

    mesh = bunny()
    return TriangleMesh(mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32), mesh.normals.astype(np.float32))


def brush_vertices(vertices: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Indices of the vertices inside the brush sphere (paper V §3), in object space."""
    if not radius > 0:
        raise ScatterLabError(f"the brush radius must be > 0, got {radius!r}")
    d = np.asarray(vertices, np.float64) - np.asarray(centre, np.float64)
    return np.flatnonzero(np.einsum("ij,ij->i", d, d) <= radius * radius)


@dataclass
class Painting:
    """Labels per vertex into ``materials`` (names of the palette's buckets), with an undo history of
    strokes: each stroke stores the indices it changed and their labels before."""

    mesh: TriangleMesh
    materials: list[str]
    labels: np.ndarray = None  # type: ignore[assignment]
    sources: list[str] = field(default_factory=list)
    _undo: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list, repr=False)
    _redo: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if not 1 <= len(self.materials) <= MAX_MATERIALS:
            raise ScatterLabError(f"a palette has 1 to {MAX_MATERIALS} materials, got {len(self.materials)}")
        self.set_labels(np.zeros(len(self.mesh.vertices), np.uint16) if self.labels is None else self.labels)
        self.sources = list(self.sources) or [""] * len(self.materials)

    def set_labels(self, labels: np.ndarray) -> None:
        """Replace every label (one per vertex, each in the palette), outside the undo history."""
        labels = np.asarray(labels)
        count = len(self.mesh.vertices)
        if labels.shape != (count,):
            raise ScatterLabError(f"one label per vertex is needed: {count} vertices, {labels.size} labels")
        if labels.size and int(labels.max()) >= len(self.materials):
            raise ScatterLabError(f"label {int(labels.max())} is not in the palette of {len(self.materials)}")
        self.labels = labels.astype(np.uint16)

    def paint(self, centre: np.ndarray, radius: float, label: int) -> int:
        """One dab of the brush: the vertices in the sphere take ``label``; returns how many changed."""
        if not 0 <= label < len(self.materials):
            raise ScatterLabError(f"bucket {label} is not in the palette (0 … {len(self.materials) - 1})")
        inside = brush_vertices(self.mesh.vertices, centre, radius)
        changed = inside[self.labels[inside] != label]
        if len(changed):
            self._undo.append((changed, self.labels[changed].copy(), np.full(len(changed), label, np.uint16)))
            self._redo.clear()
            self.labels[changed] = label
        return len(changed)

    def undo(self) -> bool:
        return self._step(self._undo, self._redo, 1)

    def redo(self) -> bool:
        return self._step(self._redo, self._undo, 2)

    def _step(self, source: list, target: list, column: int) -> bool:
        if not source:
            return False
        stroke = source.pop()
        self.labels[stroke[0]] = stroke[column]
        target.append(stroke)
        return True

    # ---- the file ----------------------------------------------------------------------
    def to_json(self, mesh_file: str) -> dict:
        return {"format": FORMAT, "version": VERSION, "mesh": mesh_file,
                "materials": [{"name": n, "source": s} for n, s in zip(self.materials, self.sources)],
                "vertex_count": len(self.mesh.vertices), "face_count": len(self.mesh.faces),
                "vertices_sha256": checksum(self.mesh),
                "labels": base64.b64encode(self.labels.astype("<u2").tobytes()).decode("ascii")}

    def save(self, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Write ``path`` (JSON) and the mesh beside it (same name, ``.ply``), atomically, never over an
        existing file unless ``overwrite``."""
        import trimesh

        target = Path(path)
        if target.suffix.lower() != ".json":
            raise ScatterLabError(f"a painting is saved as .json, got {target.name}")
        mesh_path = target.with_suffix(".ply")
        mesh = trimesh.Trimesh(self.mesh.vertices, self.mesh.faces, vertex_normals=self.mesh.normals, process=False)
        for file in (target, mesh_path):
            if file.exists() and not overwrite:
                raise ScatterLabError(f"{file} exists; pass overwrite to replace it")
        write_atomically(mesh_path, lambda tmp: tmp.write_bytes(mesh.export(file_type="ply")), overwrite=overwrite)
        text = json.dumps(self.to_json(mesh_path.name), indent=1)
        return write_atomically(target, lambda tmp: tmp.write_text(text, encoding="utf-8"), overwrite=overwrite)


def parse(data: object, mesh: TriangleMesh) -> Painting:
    """A painting from its JSON (already decoded) and its mesh, every field checked."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ScatterLabError(f"not a ScatterLab painting (its 'format' must be {FORMAT!r})")
    if data.get("version") != VERSION:
        raise ScatterLabError(f"painting version {data.get('version')!r} is not supported (this is {VERSION})")
    materials = data.get("materials")
    if not isinstance(materials, list) or not all(isinstance(m, dict) and isinstance(m.get("name"), str) for m in materials):
        raise ScatterLabError("'materials' must be a list of {\"name\": …, \"source\": …}")
    if data.get("vertex_count") != len(mesh.vertices) or data.get("vertices_sha256") != checksum(mesh):
        raise ScatterLabError(f"the painting was made on another mesh ({data.get('vertex_count')} vertices; "
                              f"this one has {len(mesh.vertices)}, or its vertices differ)")
    try:
        labels = np.frombuffer(base64.b64decode(data.get("labels", ""), validate=True), "<u2")
    except (ValueError, TypeError):
        raise ScatterLabError("'labels' must be base64 of uint16 values") from None
    return Painting(mesh, [m["name"] for m in materials], labels.copy(), [str(m.get("source", "")) for m in materials])


def load(path: str | os.PathLike) -> Painting:
    """Read a painting file and the mesh it names (relative to the file)."""
    source = Path(path)
    try:
        data = json.loads(source.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScatterLabError(f"cannot read painting {source}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ScatterLabError(f"{source.name} is not JSON: {exc}") from None
    mesh_name = data.get("mesh") if isinstance(data, dict) else None
    if not isinstance(mesh_name, str) or not mesh_name:
        raise ScatterLabError(f"{source.name} names no mesh file")
    return parse(data, load_mesh(source.parent / mesh_name))
