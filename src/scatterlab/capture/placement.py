"""Placing scanned objects in a photographed scene from markers (paper II §3.F).

Markers seen in two or more calibrated views are triangulated — the direct linear transform
(Hartley & Zisserman 2004, §12.2) refined by least squares on the reprojection error (scipy) —
views whose reprojection error exceeds a threshold are dropped as outliers and the point is
re-estimated. The object's pose is then the rigid transform (optionally with one uniform
scale) that takes its markers' model coordinates onto the triangulated ones: Kabsch's rotation
by scipy's ``Rotation.align_vectors`` (a proper rotation: a reflection is never returned),
Umeyama's (1991) scale, per piece, with the residual of every marker.

Cameras are :class:`scatterlab.geometry.camera.PinholeCamera` s (x ∝ K [R | t] X, pixel x right, y down,
its pixel convention; a calibration's OpenCV K converts with ``PinholeCamera.from_opencv``), and so
are the pixel positions of the markers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.camera import PinholeCamera


def _dlt(views: Sequence[PinholeCamera], pixels: np.ndarray) -> np.ndarray:
    rows = []
    for view, (x, y) in zip(views, pixels):
        P = view.projection
        rows += [x * P[2] - P[0], y * P[2] - P[1]]
    _, _, vt = np.linalg.svd(np.asarray(rows))
    X = vt[-1]
    if abs(X[3]) < 1e-12:
        raise ScatterLabError("a marker triangulates to infinity: its views are (nearly) parallel")
    return X[:3] / X[3]


def _refine(views: Sequence[PinholeCamera], pixels: np.ndarray, start: np.ndarray) -> np.ndarray:
    from scipy.optimize import least_squares

    def residual(X):
        return np.concatenate([v.project(X) - p for v, p in zip(views, pixels)])

    return least_squares(residual, start, method="lm").x


@dataclass(frozen=True)
class Triangulated:
    """A marker's position (m), its RMS reprojection error (px) and the views kept and dropped."""

    position: np.ndarray
    rms_px: float
    kept: tuple[int, ...]
    dropped: tuple[int, ...]


def triangulate(views: Sequence[PinholeCamera], pixels: Sequence[np.ndarray | None], *, outlier_px: float = 3.0) -> Triangulated:
    """One marker from its pixel positions in each view (None where it is not seen).

    Parameters
    ----------
    views : sequence of PinholeCamera
        The calibrated cameras.
    pixels : sequence of array_like or None
        The marker's image position in each view (ScatterLab's pixel convention), or None.
    outlier_px : float
        Reprojection error above which a view is dropped.

    Returns
    -------
    Triangulated
        The position (m), its RMS reprojection error (px) and the views dropped.

    References
    ----------
    R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., 2004, §12.2.
    """
    seen = [i for i, p in enumerate(pixels) if p is not None]
    if len(seen) < 2:
        raise ScatterLabError(f"a marker needs two or more views, it is seen in {len(seen)}")
    kept = list(seen)
    while True:
        chosen = [views[i] for i in kept]
        observed = np.array([pixels[i] for i in kept], dtype=float)
        position = _refine(chosen, observed, _dlt(chosen, observed))
        errors = np.linalg.norm(np.array([v.project(position) for v in chosen]) - observed, axis=1)
        if errors.max() <= outlier_px or len(kept) <= 2:
            break
        kept.pop(int(np.argmax(errors)))  # drop the worst view and re-estimate
    return Triangulated(position, float(np.sqrt(np.mean(errors**2))), tuple(kept),
                        tuple(i for i in seen if i not in kept))


@dataclass(frozen=True)
class RigidTransform:
    """x_world = scale · R x_model + t, and the residual (m) of every marker used."""

    rotation: np.ndarray
    translation: np.ndarray
    scale: float
    residuals_m: dict[str, float]

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points, float) @ self.rotation.T + self.translation

    @property
    def rms_m(self) -> float:
        return float(np.sqrt(np.mean(np.square(list(self.residuals_m.values())))))

    def summary(self) -> dict:
        return {"rotation": self.rotation.tolist(), "translation_m": self.translation.tolist(), "scale": self.scale,
                "rms_m": self.rms_m, "residuals_m": self.residuals_m}


def fit_rigid(model: Mapping[str, np.ndarray], world: Mapping[str, np.ndarray], *, with_scale: bool = False) -> RigidTransform:
    """The rigid transform (rotation, translation, optionally a uniform scale) taking ``model`` markers onto
    ``world`` ones, matched by name; at least three markers, not collinear.

    Parameters
    ----------
    model : mapping of str to array_like
        Markers in the object's model coordinates, m.
    world : mapping of str to array_like
        The same markers in the world, m.
    with_scale : bool
        Also fit one uniform scale.

    Returns
    -------
    RigidTransform
        Rotation, translation, scale and the residual of every marker.

    References
    ----------
    W. Kabsch, Acta Cryst. A32, 1976; S. Umeyama, IEEE TPAMI 13(4), 1991.
    """
    from scipy.spatial.transform import Rotation

    names = sorted(set(model) & set(world))
    if len(names) < 3:
        raise ScatterLabError(f"a rigid fit needs three or more markers in both sets, they share {len(names)}")
    a = np.array([model[n] for n in names], dtype=float)
    b = np.array([world[n] for n in names], dtype=float)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    a0, b0 = a - ca, b - cb
    if np.linalg.matrix_rank(a0, tol=1e-9 * max(np.abs(a0).max(), 1e-12)) < 2:
        raise ScatterLabError("the markers are collinear: their rotation about that line is undetermined")
    rotation, _ = Rotation.align_vectors(b0, a0)
    R = rotation.as_matrix()
    scale = float(np.sum((a0 @ R.T) * b0) / np.sum(a0 * a0)) if with_scale else 1.0
    if scale <= 0:
        raise ScatterLabError("the fitted scale is not positive: are the markers matched correctly?")
    t = cb - scale * ca @ R.T
    residuals = np.linalg.norm(scale * a @ R.T + t - b, axis=1)
    return RigidTransform(R, t, scale, {n: float(r) for n, r in zip(names, residuals)})
