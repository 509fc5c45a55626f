"""Turn numpy :class:`~scatterlab.geometry.TriangleMesh` objects into Mitsuba meshes."""

from __future__ import annotations

from typing import Any

import numpy as np

from scatterlab.geometry import TriangleMesh
from scatterlab.render.backend import mitsuba


def mitsuba_mesh(mesh: TriangleMesh, name: str, *, bsdf: Any, interior: Any = None, exterior: Any = None,
                 emitter: Any = None, offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Any:
    """A ``mi.Mesh`` with the given BSDF, media and emitter; normals as given (smooth shading), and the
    mesh's texture coordinates when it has them."""
    mi = mitsuba()
    props = mi.Properties()
    props["bsdf"] = bsdf
    if interior is not None:
        props["interior"] = interior
    if exterior is not None:
        props["exterior"] = exterior
    if emitter is not None:
        props["emitter"] = emitter
    result = mi.Mesh(name, len(mesh.vertices), len(mesh.faces), props=props, has_vertex_normals=True,
                     has_vertex_texcoords=mesh.uv is not None)
    params = mi.traverse(result)
    params["vertex_positions"] = mi.Float((mesh.vertices + np.asarray(offset_m)).astype(np.float32).ravel())
    params["vertex_normals"] = mi.Float(mesh.normals.astype(np.float32).ravel())
    params["faces"] = mi.UInt32(mesh.faces.astype(np.uint32).ravel())
    if mesh.uv is not None:
        params["vertex_texcoords"] = mi.Float(np.asarray(mesh.uv, np.float32).ravel())
    params.update()
    return result
