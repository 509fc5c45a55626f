"""Temporal integration: reproject last frame's image and blend it in, with colour clamping.

output = α · current + (1 − α) · clamp(history, box of current's 3 × 3 neighbourhood). The box
is Patney et al. 2016's variance sampling by default (§5.3; Salvi 2016): μ ± γσ of the
neighbourhood's colours, γ = 1, the variant paper IV §6 uses; or Karis 2014's min/max. The
history is fetched where each pixel's surface point was in the previous frame (bilinear),
so it follows camera motion.
"""

from __future__ import annotations

import numpy as np

from scatterlab.stable_rt import names
from scatterlab.geometry.camera import PinholeCamera


def _neighbourhood(image: np.ndarray) -> np.ndarray:
    """The 3 × 3 neighbours of every pixel (edges replicated), (9, H, W, C)."""
    padded = np.pad(image, ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = image.shape[:2]
    return np.stack([padded[dy:dy + h, dx:dx + w] for dy in range(3) for dx in range(3)])


def neighbourhood_bounds(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel min and max over the 3 × 3 neighbourhood (Karis 2014)."""
    stack = _neighbourhood(image)
    return stack.min(axis=0), stack.max(axis=0)


def _footprint(image: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel positions (N, 2) (centres at +0.5) as texel coordinates clipped into the image, and
    whether each lies inside it: (x, y, valid)."""
    h, w = image.shape[:2]
    x, y = xy[:, 0] - 0.5, xy[:, 1] - 0.5
    valid = np.isfinite(x) & np.isfinite(y) & (x >= -0.5) & (x <= w - 0.5) & (y >= -0.5) & (y <= h - 0.5)
    return np.clip(np.nan_to_num(x), 0, w - 1), np.clip(np.nan_to_num(y), 0, h - 1), valid


def bilinear(image: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``image`` at pixel positions (N, 2) (pixel centres at +0.5); (values, valid)."""
    h, w = image.shape[:2]
    x, y, valid = _footprint(image, xy)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    top = image[y0, x0] * (1 - fx) + image[y0, x1] * fx
    bottom = image[y1, x0] * (1 - fx) + image[y1, x1] * fx
    return top * (1 - fy) + bottom * fy, valid


def _catmull_rom_weights(t: np.ndarray) -> np.ndarray:
    """The four Catmull–Rom weights of taps −1, 0, 1, 2 at fractional offsets ``t`` (N,), (N, 4)."""
    t2, t3 = t * t, t * t * t
    return np.stack([-0.5 * t3 + t2 - 0.5 * t, 1.5 * t3 - 2.5 * t2 + 1, -1.5 * t3 + 2 * t2 + 0.5 * t, 0.5 * t3 - 0.5 * t2],
                    axis=1)


def catmull_rom(image: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample ``image`` at pixel positions (N, 2) with the 4 × 4 Catmull–Rom kernel (edges replicated);
    (values, valid). The history filter of most TAA implementations (Karis 2014; Jimenez 2016): unlike
    bilinear sampling it does not blur the history a little more at every frame of sub-pixel motion."""
    h, w = image.shape[:2]
    x, y, valid = _footprint(image, xy)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    wx, wy = _catmull_rom_weights(x - x0), _catmull_rom_weights(y - y0)
    out = np.zeros((len(xy),) + image.shape[2:])
    for j in range(4):
        row = np.clip(y0 + j - 1, 0, h - 1)
        for i in range(4):
            column = np.clip(x0 + i - 1, 0, w - 1)
            out += (wx[:, i] * wy[:, j])[:, None] * image[row, column]
    return out, valid


#: History resampling filters of :class:`TemporalIntegrator` by name (:data:`scatterlab.stable_rt.names.HISTORY_FILTERS`).
HISTORY_FILTERS = dict(zip(names.HISTORY_FILTERS, (bilinear, catmull_rom)))


def variance_bounds(image: np.ndarray, gamma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel μ ± γσ of the 3 × 3 neighbourhood's colours (Patney et al. 2016, variance sampling)."""
    stack = _neighbourhood(image)
    mean, spread = stack.mean(axis=0), stack.std(axis=0)
    return mean - gamma * spread, mean + gamma * spread


#: The history clamps of :class:`TemporalIntegrator` by name (:data:`scatterlab.stable_rt.names.CLAMPS`).
CLAMPS = dict(zip(names.CLAMPS, (variance_bounds, neighbourhood_bounds)))


class TemporalIntegrator:
    """Exponential moving average over reprojected history (α = 0.1 by default), clamped by ``clamp``."""

    def __init__(self, alpha: float = 0.1, clamp: str = "variance", history: str = "bilinear") -> None:
        from scatterlab.errors import ScatterLabError

        if clamp not in CLAMPS or history not in HISTORY_FILTERS:
            raise ScatterLabError(f"clamp must be one of {', '.join(CLAMPS)} and history one of "
                                  f"{', '.join(HISTORY_FILTERS)}, got {clamp!r} and {history!r}")
        self.alpha, self.bounds, self.sample = alpha, CLAMPS[clamp], HISTORY_FILTERS[history]
        self.history: np.ndarray | None = None
        self.camera: PinholeCamera | None = None

    def __call__(self, current: np.ndarray, camera: PinholeCamera, pixel_points: np.ndarray) -> np.ndarray:
        """``pixel_points``: (H·W, 3) where each pixel's surface point was in the previous frame
        (world space; the same as now for static geometry), projected through the previous camera."""
        previous_xy = None if self.camera is None else self.camera.project(pixel_points)
        self.camera = camera
        return self.blend(current, previous_xy)

    def blend(self, current: np.ndarray, previous_xy: np.ndarray | None) -> np.ndarray:
        """One step given where each pixel's content was in the previous frame, (H·W, 2) screen positions
        (None on the first frame): a renderer's own motion vectors, e.g. stable ray tracing's."""
        if self.history is None or previous_xy is None:
            out = current
        else:
            previous, valid = self.sample(self.history, previous_xy)
            previous = previous.reshape(current.shape)
            low, high = self.bounds(current)
            clamped = np.clip(previous, low, high)
            out = np.where(valid.reshape(current.shape[:2])[..., None],
                           self.alpha * current + (1 - self.alpha) * clamped, current)
        self.history = out
        return out
