"""The one pinhole camera model: intrinsics in pixels, a pose, and one pixel convention.

**Pixel convention** (Mitsuba's film, OpenGL's, and the stable ray tracer's): image positions are
continuous, x right and y down from the image's top-left corner; pixel (i, j) — column i, row j —
covers [i, i + 1) × [j, j + 1), so its centre is (i + ½, j + ½) and a centred principal point is
(W/2, H/2). OpenCV and most calibration tools put pixel centres at integers (a centred principal
point is ((W − 1)/2, (H − 1)/2)): :meth:`PinholeCamera.from_opencv` and :func:`from_opencv_px`
convert their values once, where they enter, and :meth:`PinholeCamera.opencv_K` gives them back.

**Frames**: the camera looks along +z with x right and y down (OpenCV's camera frame); ``rotation``
maps world to camera directions (its rows are the camera's right, down and forward axes in world
coordinates) and ``eye`` is the camera centre, so x_cam = R (x_world − eye) and
x_px = f (x_cam / z_cam) + c (Hartley & Zisserman 2004, §6.1, with square pixels and no skew).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from scatterlab.errors import ScatterLabError

_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def from_opencv_px(xy: Sequence[float] | np.ndarray) -> np.ndarray:
    """OpenCV pixel positions (centres at integers) in ScatterLab's convention (centres at +½)."""
    return np.asarray(xy, float) + 0.5


def to_opencv_px(xy: Sequence[float] | np.ndarray) -> np.ndarray:
    """ScatterLab pixel positions in OpenCV's convention."""
    return np.asarray(xy, float) - 0.5


@dataclass(frozen=True)
class PinholeCamera:
    """Focal length and principal point in pixels (ScatterLab's convention), the image size (None where
    only projection matters, as for triangulation), and the pose: ``rotation`` (world → camera, rows
    right/down/forward) and the centre ``eye``. The default pose is the camera frame itself."""

    focal_px: float
    principal_px: tuple[float, float]
    width: int | None
    height: int | None
    rotation: tuple[tuple[float, float, float], ...] = _IDENTITY
    eye: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.focal_px) and self.focal_px > 0):
            raise ScatterLabError(f"the focal length must be > 0 pixels, got {self.focal_px!r}")
        sized = (self.width, self.height) != (None, None)
        if sized and not all(isinstance(v, (int, np.integer)) and v > 0 for v in (self.width, self.height)):
            raise ScatterLabError(f"the image size must be positive whole numbers, got {self.width}×{self.height}")
        R = np.asarray(self.rotation, float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ScatterLabError("a camera's rotation must be a rotation (orthonormal, determinant +1)")
        if np.shape(self.principal_px) != (2,) or np.shape(self.eye) != (3,):
            raise ScatterLabError("a camera needs a principal point (x, y) and an eye (x, y, z)")
        object.__setattr__(self, "_axes", tuple(tuple(float(v) for v in row) for row in R))
        object.__setattr__(self, "_inv_focal", 1.0 / float(self.focal_px))

    # ---- constructors

    @classmethod
    def look_at(cls, eye: Sequence[float], target: Sequence[float], fov_deg: float, width: int, height: int,
                up: Sequence[float] = (0.0, 0.0, 1.0)) -> PinholeCamera:
        """A camera at ``eye`` looking at ``target`` with ``up`` upwards; horizontal field of view in degrees."""
        forward = np.subtract(target, eye).astype(float)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.asarray(up, float))
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        if not 0 < fov_deg < 180:
            raise ScatterLabError(f"the field of view must be in (0°, 180°), got {fov_deg!r}")
        focal = 1.0 / (math.tan(math.radians(fov_deg) / 2) / (width / 2))
        return cls(focal, (width / 2, height / 2), width, height, tuple(map(tuple, (right, down, forward))),
                   tuple(float(v) for v in eye))

    @classmethod
    def from_opencv(cls, K: np.ndarray, R: np.ndarray, t: np.ndarray, width: int | None = None,
                    height: int | None = None) -> PinholeCamera:
        """The camera of a calibration x = K [R | t] X in OpenCV's convention (square pixels, no skew)."""
        K, R, t = (np.asarray(v, dtype=float) for v in (K, R, t))
        if K.shape != (3, 3) or R.shape != (3, 3) or t.shape != (3,):
            raise ScatterLabError("a calibration needs K and R as 3 × 3 matrices and t as three numbers")
        if abs(K[0, 0] - K[1, 1]) > 1e-3 * K[0, 0] or abs(K[0, 1]) > 1e-9 * abs(K[0, 0]):
            raise ScatterLabError("ScatterLab's cameras have square pixels and no skew (K[0,0] = K[1,1], K[0,1] = 0)")
        return cls(float(K[0, 0]), tuple(from_opencv_px(K[:2, 2]).tolist()), width, height,
                   tuple(map(tuple, R)), tuple((-R.T @ t).tolist()))

    # ---- what it is

    @property
    def R(self) -> np.ndarray:
        return np.asarray(self.rotation, float)

    @property
    def t(self) -> np.ndarray:
        return -self.R @ np.asarray(self.eye, float)

    @property
    def K(self) -> np.ndarray:
        """The intrinsic matrix in ScatterLab's pixel convention."""
        return np.array([[self.focal_px, 0.0, self.principal_px[0]], [0.0, self.focal_px, self.principal_px[1]],
                         [0.0, 0.0, 1.0]])

    @property
    def projection(self) -> np.ndarray:
        """P = K [R | t], 3 × 4: x_px ∝ P (X, 1)."""
        return self.K @ np.hstack([self.R, self.t[:, None]])

    @property
    def opencv_K(self) -> np.ndarray:
        """The intrinsic matrix in OpenCV's convention."""
        cx, cy = to_opencv_px(self.principal_px)
        return np.array([[self.focal_px, 0.0, cx], [0.0, self.focal_px, cy], [0.0, 0.0, 1.0]])

    @property
    def fov_deg(self) -> float:
        """The horizontal field of view (for a centred principal point)."""
        self._need_size()
        return math.degrees(2 * math.atan(self.width / (2 * self.focal_px)))

    def _need_size(self) -> None:
        if self.width is None or self.height is None:
            raise ScatterLabError("this camera has no image size")

    # ---- pixels and rays

    def pixel_centres(self) -> np.ndarray:
        """The centre of every pixel, (H·W, 2), row by row."""
        self._need_size()
        ys, xs = np.mgrid[0:self.height, 0:self.width]
        return np.stack([xs.ravel() + 0.5, ys.ravel() + 0.5], axis=1).astype(np.float64)

    def directions(self, xy: np.ndarray) -> np.ndarray:
        """Unit world directions of the rays through image positions (…, 2)."""
        xy = np.asarray(xy, dtype=np.float64)
        right, down, forward = (np.asarray(a) for a in self._axes)
        u = (xy[..., 0] - self.principal_px[0]) * self._inv_focal
        v = (xy[..., 1] - self.principal_px[1]) * self._inv_focal
        d = forward + u[..., None] * right + v[..., None] * down
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Image positions (…, 2) of world points (…, 3), in the points' precision (float32 stays float32);
        points behind the camera give NaN. Column by column with Python-float coefficients: several times
        faster than matrix products of rows, and no float64 copy of float32 points."""
        points = np.asarray(points)
        points = points if points.dtype in (np.float32, np.float64) else points.astype(np.float64)
        shape = points.shape[:-1]
        flat = points.reshape(-1, 3)
        right, down, forward = self._axes
        x, y, z = (flat[:, i] - e for i, e in enumerate(map(float, self.eye)))
        depth = x * forward[0] + y * forward[1] + z * forward[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = 1.0 / (depth * self._inv_focal)
            xy = np.empty((len(flat), 2), flat.dtype)
            xy[:, 0] = (x * right[0] + y * right[1] + z * right[2]) * s + self.principal_px[0]
            xy[:, 1] = (x * down[0] + y * down[1] + z * down[2]) * s + self.principal_px[1]
        xy[depth <= 1e-9] = np.nan
        return xy.reshape(*shape, 2)
