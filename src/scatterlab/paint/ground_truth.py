"""The painting path traced by Mitsuba with the ``merl`` plugin: the ground truth the page's real-time
shading is compared against (paper V: "an inspection tool to debug physically based materials"), and
``scatterlab brdf render --painting``.

Labels on vertices: each face takes the label of its last vertex — WebGL's provoking vertex for the
page's ``flat`` labels — so both show the same faces in each material. Labels in a texture: one mesh
whose BSDF picks each hit's material from the label texture, nearest texel as the page's
``texelFetch``: a chain of Mitsuba ``blendbsdf`` with one 0/1 mask per material. The path tracer sees everything the page
approximates: the point light with shadows, the whole environment (not its SH projection and one
mirror direction), and interreflections.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.meshes import TriangleMesh
from scatterlab.paint.environment import Environment
from scatterlab.paint.brdf_atlas import PaintMaterial
from scatterlab.paint.painting import Painting


#: The ranges a page's view is checked against (the paint server's documented limits).
FOV_Y_DEG = (1.0, 150.0)
IMAGE_SIDE_PX = (16, 4096)
LIGHT_INTENSITY_W_PER_SR = (0.0, 1e9)


@dataclass(frozen=True)
class PageView:
    """What the page shows: a pinhole camera (vertical field of view), the object's 4 × 4 placement
    (row-major), the point light, and the image size."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov_y_deg: float = 35.0
    width: int = 320
    height: int = 240
    object_to_world: tuple[float, ...] = tuple(np.eye(4).ravel())
    light_position: tuple[float, float, float] = (2.0, -2.0, 2.0)
    light_intensity: float = 8.0

    def __post_init__(self) -> None:
        for name in ("eye", "target", "up", "light_position"):
            value = np.asarray(getattr(self, name), float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ScatterLabError(f"view.{name} must be three finite numbers")
        if np.allclose(self.eye, self.target):
            raise ScatterLabError("view.eye and view.target must differ")
        low, high = FOV_Y_DEG
        if not low <= self.fov_y_deg <= high:
            raise ScatterLabError(f"view.fov_y_deg must be in [{low:g}, {high:g}], got {self.fov_y_deg!r}")
        low, high = IMAGE_SIDE_PX
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ScatterLabError(f"view.{name} must be a whole number of pixels, {low} to {high}, got {value!r}")
        matrix = np.asarray(self.object_to_world, float)
        if matrix.shape != (16,) or not np.all(np.isfinite(matrix)) or abs(np.linalg.det(matrix.reshape(4, 4)[:3, :3])) < 1e-12:
            raise ScatterLabError("view.object_to_world must be 16 finite numbers of an invertible placement")
        low, high = LIGHT_INTENSITY_W_PER_SR
        if not low <= self.light_intensity <= high:
            raise ScatterLabError(f"view.light_intensity must be in [{low:g}, {high:g}], got {self.light_intensity!r}")

    @classmethod
    def from_dict(cls, data: object) -> "PageView":
        if not isinstance(data, dict):
            raise ScatterLabError("a view is a JSON object")
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise ScatterLabError(f"unknown view fields {', '.join(sorted(unknown))}; known: {', '.join(sorted(known))}")
        try:
            values = {k: (tuple(float(x) for x in v) if isinstance(v, list) else v) for k, v in data.items()}
            return cls(**values)
        except (TypeError, ValueError) as exc:
            raise ScatterLabError(f"bad view: {exc}") from None

    @classmethod
    def orbit(cls, mesh: TriangleMesh, *, elevation_deg: float, azimuth_deg: float, light_elevation_deg: float,
              light_azimuth_deg: float, light_intensity: float, width: int, height: int) -> "PageView":
        """Camera and light orbiting ``mesh`` (azimuth 0 looks along +y): the camera at 3.4 bounding radii,
        the light at 2.5 as the page's light sliders place it (three.js' bounding sphere: the box's centre,
        the farthest vertex's distance)."""
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        centre = (lo + hi) / 2
        radius = float(np.max(np.linalg.norm(np.asarray(mesh.vertices, float) - centre, axis=1)))

        def around(distance, elevation, azimuth):
            el, az = math.radians(elevation), math.radians(azimuth)
            return tuple(centre + distance * np.array([math.sin(az) * math.cos(el), -math.cos(az) * math.cos(el),
                                                       math.sin(el)]))

        return cls(eye=around(3.4 * radius, elevation_deg, azimuth_deg), target=tuple(centre), width=width, height=height,
                   light_position=around(2.5 * radius, light_elevation_deg, light_azimuth_deg),
                   light_intensity=light_intensity)


def face_labels(painting: Painting) -> np.ndarray:
    """Each face's material: its last vertex's label (WebGL's provoking vertex)."""
    if painting.texture_size:
        raise ScatterLabError("this painting's labels are in a texture: a face can hold several materials")
    return painting.labels[np.asarray(painting.mesh.faces)[:, 2]]


@dataclass
class SceneFiles:
    """The files a painting's Mitsuba scene loads: MERL tables for the ``merl`` plugin (a palette entry's
    own file when it has one, else its table written out) and the environment as an EXR, in a temporary
    folder that lives as long as this object — keep it until the scene is loaded."""

    _folder: Any = field(default_factory=lambda: tempfile.TemporaryDirectory(prefix="scatterlab-paint-"))
    _files: dict[str, str] = field(default_factory=dict)

    def material(self, material: PaintMaterial, source: str = "") -> str:
        from scatterlab.brdf.merl import write_merl

        if source and Path(source).is_file():
            return source
        if material.name not in self._files:
            path = Path(self._folder.name) / f"{len(self._files)}.binary"
            self._files[material.name] = str(write_merl(material.table, path))
        return self._files[material.name]

    def environment(self, environment: Environment) -> str:
        """The map as an EXR in the working RGB (the renderer's), written once per environment name."""
        from scatterlab.color.display import srgb_to_working
        from scatterlab.exr import write_exr

        path = Path(self._folder.name) / f"environment-{environment.name}.exr"
        if not path.exists():
            write_exr(path, srgb_to_working(environment.image, encoded=False))
        return str(path)


def scene_dict(painting: Painting, palette: list[PaintMaterial], view: PageView, environment: Environment | str | float,
               files: SceneFiles, *, sources: list[str] | None = None, max_depth: int = 4) -> dict:
    """The Mitsuba scene: the painted model (two-sided ``merl`` BSDFs; one mesh per material, or one mesh
    with a label texture), the point light, and the environment (an :class:`Environment`, an EXR file in
    working RGB, or a constant radiance)."""
    from scatterlab.render.plugins import register
    from scatterlab.render.scenes.building import environment_map
    from scatterlab.render.shapes import mitsuba_mesh

    mi = register()
    by_name = {m.name: m for m in palette}
    missing = [n for n in painting.materials if n not in by_name]
    if missing:
        raise ScatterLabError(f"the painting uses materials not in the palette: {', '.join(missing)}")
    sources = sources or painting.sources
    matrix = np.asarray(view.object_to_world, float).reshape(4, 4)
    normal_matrix = np.linalg.inv(matrix[:3, :3]).T
    vertices = np.asarray(painting.mesh.vertices, float) @ matrix[:3, :3].T + matrix[:3, 3]
    normals = np.asarray(painting.mesh.normals, float) @ normal_matrix.T
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    scene: dict[str, Any] = {
        "type": "scene", "integrator": {"type": "path", "max_depth": max_depth},
        "sensor": {"type": "perspective", "fov": view.fov_y_deg, "fov_axis": "y",
                   "to_world": mi.ScalarTransform4f().look_at(origin=list(view.eye), target=list(view.target), up=list(view.up)),
                   "film": {"type": "hdrfilm", "width": view.width, "height": view.height, "pixel_format": "rgb",
                            "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": 4}},
    }

    def bsdf(label: int):
        source = sources[label] if label < len(sources) else ""
        material = by_name[painting.materials[label]]
        return mi.load_dict({"type": "twosided", "bsdf": {"type": "merl", "filename": files.material(material, source)}})

    if painting.texture_size:
        model = TriangleMesh(vertices, painting.mesh.faces, normals, painting.mesh.uv)
        scene["painting"] = mitsuba_mesh(model, "painting", bsdf=_label_texture_bsdf(mi, painting.label_texture(), bsdf))
    else:
        labels = face_labels(painting)
        for label in np.unique(labels):
            faces = np.asarray(painting.mesh.faces)[labels == label]
            used, inverse = np.unique(faces, return_inverse=True)
            part = TriangleMesh(vertices[used], inverse.reshape(-1, 3).astype(np.uint32), normals[used])
            scene[f"material_{label}"] = mitsuba_mesh(part, f"material_{label}", bsdf=bsdf(int(label)))
    if view.light_intensity > 0:
        scene["light"] = {"type": "point", "position": list(view.light_position), "intensity": view.light_intensity}
    if isinstance(environment, Environment):
        scene["environment"] = environment_map(mi, files.environment(environment), 1.0)
    elif isinstance(environment, str):
        scene["environment"] = environment_map(mi, environment, 1.0)
    elif environment > 0:
        scene["environment"] = {"type": "constant", "radiance": float(environment)}
    return scene


def _label_texture_bsdf(mi, texture: np.ndarray, bsdf):
    """One BSDF for a label texture: ``blendbsdf`` chained over the materials it uses, each weighted by its
    0/1 mask (nearest texel, clamped at the edges; Mitsuba's bitmap rows run from v = 0 as the texture's)."""
    used = np.unique(texture)
    chained = bsdf(int(used[0]))
    for label in used[1:]:
        mask = mi.TensorXf((texture == label).astype(np.float32)[..., None])
        weight = {"type": "bitmap", "data": mask, "raw": True, "filter_type": "nearest", "wrap_mode": "clamp"}
        chained = mi.load_dict({"type": "blendbsdf", "weight": weight, "bsdf_0": chained, "bsdf_1": bsdf(int(label))})
    return chained
