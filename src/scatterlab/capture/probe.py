"""Mirror-probe environment maps: a photographed chrome ball unwrapped to a latitude–longitude image
(paper II §3.H, after Debevec 1998's light probes).

Camera: ScatterLab's one pinhole model (:class:`scatterlab.geometry.camera.PinholeCamera`) in its
own frame — at the origin, x right, y down, looking along +z — with its pixel convention: the
centre of the top-left pixel at (½, ½), a centred principal point at (W/2, H/2) (OpenCV's values
convert with :func:`~scatterlab.geometry.camera.from_opencv_px`). The ball (radius R, centre o in
camera coordinates) is seen from c = 0. For each direction l of the map (paper II §3.H):

    v = (c − o)/‖c − o‖,  n = (v + l)/‖v + l‖,  p = o + R n,  p_proj = K p / p_z,

and l is not recoverable where n·v ≤ R/‖c − o‖ (the point lies beyond the silhouette). The
paper's v is the direction to the camera from the ball's *centre*; ``model="exact"`` refines n
by a few fixed-point steps with the view direction from p itself, u = (c − p)/‖c − p‖, so the
reflection law holds exactly at the point imaged (at close range the two differ by ~R/d).
``model="orthographic"`` is the distant-camera model: n from the image position within the
ball's circle alone, p_proj = centre + r_px (n projected on the image plane).

The photographed radiance is divided by chrome's Fresnel reflectance at the angle between c − p
and n: a complex index per channel, by default chromium from Palik's handbook (Mitsuba's
``data/ior/Cr.*.spd``) band-averaged to ScatterLab's RGB, or any index given.

Map convention: Mitsuba's latitude–longitude layout, rows = polar angle θ from the up axis
(top row the zenith), column u ↦ φ = 2πu with direction (sin θ sin φ, cos θ, −sin θ cos φ) in the
map's frame (x_m, y_m up, z_m). Without a pose, the map's frame is the camera's turned up:
(x_m, y_m, z_m) = (−x_c, −y_c, z_c), so the viewing direction is the map's centre column. With a
pose (the camera-to-world rotation into ScatterLab's z-up world), the map's frame is the world's
as :func:`scatterlab.render.scenes.building.environment_map` expects: (x_m, y_m, z_m) = (x, z, −y).
Directions that cannot be recovered are 0, and a validity weight comes with the map.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal, Sequence

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.geometry.camera import PinholeCamera

Model = Literal["exact", "pinhole", "orthographic"]
MODELS = ("exact", "pinhole", "orthographic")
#: Named metals: the Mitsuba data file stem of their index tables (Palik 1985 via luxpop.com).
METALS = {"chrome": "Cr", "silver": "Ag", "aluminium": "Al"}
_CAMERA_TO_MAP = np.diag([-1.0, -1.0, 1.0])
_WORLD_TO_MAP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class MirrorBall:
    """A ball of ``radius_m`` whose centre is at ``center_m`` in camera coordinates; seen at ``circle_px``
    (image centre x, y and radius, for the orthographic model)."""

    center_m: tuple[float, float, float]
    radius_m: float
    circle_px: tuple[float, float, float]

    @classmethod
    def from_image(cls, camera: PinholeCamera, center_px: tuple[float, float], radius_px: float,
                   distance_m: float, radius_m: float) -> MirrorBall:
        """The ball whose image circle is centred at ``center_px``, its centre ``distance_m`` from the camera."""
        if not (distance_m > radius_m > 0):
            raise ScatterLabError(f"need distance ({distance_m} m) > ball radius ({radius_m} m) > 0")
        x, y = center_px
        if not (0 <= x < camera.width and 0 <= y < camera.height) or radius_px <= 0:
            raise ScatterLabError(f"the probe circle centre ({x}, {y}) must lie inside the {camera.width}×"
                                  f"{camera.height} image, with a radius > 0")
        if x - radius_px < 0 or y - radius_px < 0 or x + radius_px > camera.width or y + radius_px > camera.height:
            raise ScatterLabError(f"the probe circle (centre {x}, {y}, radius {radius_px} px) leaves the image")
        centre = camera.directions(np.array([x, y])) * distance_m
        return cls(tuple(centre), float(radius_m), (float(x), float(y), float(radius_px)))


def level_camera(forward: np.ndarray) -> np.ndarray:
    """The camera-to-world rotation (columns: x right, y down, z forward) of a camera without roll looking
    along ``forward`` in ScatterLab's z-up world.

    Parameters
    ----------
    forward : array_like
        The viewing direction in the world, (3,).

    Returns
    -------
    ndarray
        (3, 3) camera-to-world rotation.
    """
    z = np.asarray(forward, dtype=float)
    z = z / np.linalg.norm(z)
    right = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-6:
        raise ScatterLabError("a camera looking straight up or down has no level pose: give a tilted direction")
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(z, right), z], axis=1)


def fit_circle(points: np.ndarray) -> tuple[float, float, float]:
    """(x, y, r) of the circle through edge points (≥ 3, not collinear), scikit-image's least squares.

    Parameters
    ----------
    points : array_like
        Points on the outline, pixels, (n, 2).

    Returns
    -------
    tuple of float
        Centre x, y and radius, pixels.
    """
    from skimage.measure import CircleModel

    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3:
        raise ScatterLabError("a circle fit needs at least three x,y edge points")
    if hasattr(CircleModel, "from_estimate"):  # scikit-image ≥ 0.26
        model = CircleModel.from_estimate(points)
        ok = bool(model)
        x, y, r = (*model.center, model.radius) if ok else (np.nan,) * 3
    else:
        model = CircleModel()
        ok = model.estimate(points)
        x, y, r = model.params if ok else (np.nan,) * 3
    x, y, r = float(x), float(y), float(r)
    if not ok or not np.all(np.isfinite([x, y, r])) or r <= 0:
        raise ScatterLabError("the edge points do not determine a circle (collinear?)")
    return x, y, r


@lru_cache(maxsize=8)
def metal_index(name: str) -> np.ndarray:
    """The complex index n + ik of a named metal per working-RGB channel (band-averaged n and k)."""
    from scatterlab.color.bands import band_average

    if name not in METALS:
        raise ScatterLabError(f"unknown metal {name!r}; choose one of {', '.join(METALS)} or give its index")
    folder = _mitsuba_folder() / "data" / "ior"
    if not folder.is_dir():
        raise ScatterLabError(f"Mitsuba's metal index tables are missing from {folder}")
    wavelengths = np.arange(400.0, 701.0, 5.0)
    parts = []
    for part in ("eta", "k"):
        table = np.loadtxt(folder / f"{METALS[name]}.{part}.spd", comments="#")
        parts.append(band_average(np.interp(wavelengths, table[:, 0], table[:, 1]), wavelengths))
    return parts[0] + 1j * parts[1]


def _mitsuba_folder() -> Path:
    """Mitsuba's package folder, found without importing it (the capture layer stays Mitsuba-free)."""
    module = sys.modules.get("mitsuba")
    origin = getattr(module, "__file__", None) if module is not None else None
    if origin is None:
        spec = importlib.util.find_spec("mitsuba")
        origin = spec.origin if spec is not None else None
    if origin is None:
        raise ScatterLabError("the metal index tables come with Mitsuba, which is not installed here")
    return Path(origin).parent


def conductor_reflectance(cos_theta: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Unpolarised Fresnel reflectance of a conductor of complex index n + ik (per channel) in air,
    (…,) cosines → (…, 3) (Born & Wolf; the mean of the s and p reflectances).

    Parameters
    ----------
    cos_theta : array_like
        Cosines of the angle of incidence, (...,).
    index : array_like
        Complex index n + ik per channel, (3,).

    Returns
    -------
    ndarray
        The reflectance, (..., 3).

    References
    ----------
    M. Born and E. Wolf, *Principles of Optics*, §14.2 (metals).
    """
    cos = np.clip(np.asarray(cos_theta, dtype=float), 0.0, 1.0)[..., None]
    eta = np.asarray(index, dtype=complex)
    sin2 = 1.0 - cos**2
    cos_t = np.sqrt(eta**2 - sin2 + 0j) / eta
    r_s = (cos - eta * cos_t) / (cos + eta * cos_t)
    r_p = (eta * cos - cos_t) / (eta * cos + cos_t)
    return 0.5 * (np.abs(r_s) ** 2 + np.abs(r_p) ** 2)


def map_directions(width: int) -> np.ndarray:
    """Unit directions (width/2, width, 3) of a latitude–longitude map's pixel centres in its own frame.

    Parameters
    ----------
    width : int
        The map's width (even); its height is width/2.

    Returns
    -------
    ndarray
        (width/2, width, 3) unit directions.
    """
    height = width // 2
    theta = (np.arange(height) + 0.5) / height * np.pi
    phi = (np.arange(width) + 0.5) / width * 2 * np.pi
    t, p = np.meshgrid(theta, phi, indexing="ij")
    return np.stack([np.sin(t) * np.sin(p), np.cos(t), -np.sin(t) * np.cos(p)], axis=-1)


def solid_angles(width: int) -> np.ndarray:
    """Solid angle (sr) of each pixel of a latitude–longitude map (height width/2).

    Parameters
    ----------
    width : int
        The map's width (even).

    Returns
    -------
    ndarray
        (width/2, width) solid angles, sr; they sum to 4π.
    """
    height = width // 2
    edges = np.linspace(0, np.pi, height + 1)
    band = (np.cos(edges[:-1]) - np.cos(edges[1:])) * (2 * np.pi / width)
    return np.repeat(band[:, None], width, axis=1)


@dataclass(frozen=True)
class UnwrappedProbe:
    """The map (H, W, 3), its validity weight (H, W) in [0, 1] (0: not recoverable) and the model used."""

    image: np.ndarray
    weight: np.ndarray
    model: str


def _normals(l_cam: np.ndarray, ball: MirrorBall, model: str, iterations: int = 4) -> np.ndarray:
    o = np.asarray(ball.center_m, dtype=float)
    v = -o / np.linalg.norm(o)
    n = l_cam + v
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    if model == "exact":
        for _ in range(iterations):
            p = o + ball.radius_m * n
            u = -p / np.linalg.norm(p, axis=-1, keepdims=True)
            n = l_cam + u
            n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    return n


def unwrap(photo: np.ndarray, camera: PinholeCamera, ball: MirrorBall, *, width: int = 1024, model: Model = "exact",
           metal: str | None = "chrome", metal_index_rgb: np.ndarray | None = None,
           camera_to_world: np.ndarray | None = None) -> UnwrappedProbe:
    """Unwrap a linear probe photograph (H, W, 3) into a latitude–longitude map ``width`` × ``width/2``.

    Parameters
    ----------
    photo : array_like
        The linear photograph, (H, W, 3).
    camera : PinholeCamera
        Its camera (image size H × W).
    ball : MirrorBall
        The ball in the camera's frame.
    width : int
        The map's width (even), pixels.
    model : {"exact", "pinhole", "orthographic"}
        How the reflection point is found.
    metal : str, optional
        The ball's metal (its Fresnel reflectance is divided out); None: keep the photographed values.
    metal_index_rgb : array_like, optional
        The metal's complex index per channel, instead of ``metal``.
    camera_to_world : array_like, optional
        The camera's pose (:func:`level_camera`), for a map in the world's frame.

    Returns
    -------
    UnwrappedProbe
        The map (width/2, width, 3) and its validity weight.

    References
    ----------
    P. Debevec, "Rendering synthetic objects into real scenes", SIGGRAPH 1998 (light probes); the
    thesis, paper II §3.H.
    """
    from scipy.ndimage import map_coordinates

    photo = np.asarray(photo, dtype=float)
    if photo.ndim != 3 or photo.shape[2] < 3:
        raise ScatterLabError(f"the probe photograph must be an RGB image, got shape {photo.shape}")
    if photo.shape[:2] != (camera.height, camera.width):
        raise ScatterLabError(f"the photograph is {photo.shape[1]}×{photo.shape[0]}, the camera "
                              f"{camera.width}×{camera.height}")
    if model not in MODELS:
        raise ScatterLabError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    if not (isinstance(width, int) and 8 <= width <= 16384 and width % 2 == 0):
        raise ScatterLabError(f"the map width must be an even number of pixels in [8, 16384], got {width!r}")
    index = np.asarray(metal_index_rgb, dtype=complex) if metal_index_rgb is not None else (
        metal_index(metal) if metal else None)
    directions = map_directions(width)
    to_camera = (_WORLD_TO_MAP @ np.asarray(camera_to_world, float)).T if camera_to_world is not None else _CAMERA_TO_MAP.T
    l_cam = directions @ to_camera.T
    o = np.asarray(ball.center_m, dtype=float)
    distance = float(np.linalg.norm(o))
    v = -o / distance
    n = _normals(l_cam, ball, model)
    p = o + ball.radius_m * n
    visible = n @ v > ball.radius_m / distance
    if model == "orthographic":
        x0, y0, r_px = ball.circle_px
        right, down = (axis - (axis @ v) * v for axis in np.eye(3)[:2])  # the image axes, across the view
        right, down = right / np.linalg.norm(right), down / np.linalg.norm(down)
        pixel = np.stack([x0 + r_px * (n @ right), y0 + r_px * (n @ down)], axis=-1)
        visible = n @ v > 0
    else:
        pixel = camera.project(p)
    inside = (pixel[..., 0] >= 0.5) & (pixel[..., 0] <= camera.width - 0.5) & (pixel[..., 1] >= 0.5) & (
        pixel[..., 1] <= camera.height - 0.5)
    valid = visible & inside
    coords = [pixel[..., 1] - 0.5, pixel[..., 0] - 0.5]  # array indices: pixel centres sit at +½
    image = np.stack([map_coordinates(photo[..., c], coords, order=1, mode="nearest") for c in range(3)], axis=-1)
    u = -p / np.linalg.norm(p, axis=-1, keepdims=True)
    cos_view = np.sum(u * n, axis=-1)
    if index is not None:
        image = image / np.maximum(conductor_reflectance(cos_view, index), 1e-6)
    weight = np.where(valid, np.clip(cos_view, 0.0, 1.0), 0.0)
    image = np.where(valid[..., None], image, 0.0)
    return UnwrappedProbe(image.astype(np.float32), weight.astype(np.float32), model)


def merge_views(views: Sequence[UnwrappedProbe]) -> UnwrappedProbe:
    """Several unwrapped views (in one world frame) averaged with their validity weights (grazing views count
    less); the merged weight is the best view's.

    Parameters
    ----------
    views : sequence of UnwrappedProbe
        Maps of one size in one frame.

    Returns
    -------
    UnwrappedProbe
        The weighted mean map and the best view's weight.
    """
    if not views:
        raise ScatterLabError("give at least one unwrapped view")
    shapes = {v.image.shape for v in views}
    if len(shapes) != 1:
        raise ScatterLabError("the views' maps differ in size")
    weights = np.stack([v.weight for v in views])
    total = weights.sum(axis=0)
    merged = np.einsum("vhw,vhwc->hwc", weights, np.stack([v.image for v in views]))
    merged = np.divide(merged, total[..., None], out=np.zeros_like(merged), where=total[..., None] > 0)
    return UnwrappedProbe(merged.astype(np.float32), weights.max(axis=0).astype(np.float32), views[0].model)
