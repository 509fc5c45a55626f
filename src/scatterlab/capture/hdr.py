"""Merging an exposure stack into one linear HDR image (Debevec & Malik 1997, via colour-hdri).

Each exposure is read as values in [0, 1]: 16-bit or float TIFFs developed linearly from RAW
(``response="linear"``), or 8-bit JPEG/PNG through a camera response — the sRGB curve, or one
recovered from the stack itself (``"recover"``: Debevec 1997's g-solve on Grossberg 2003 samples,
colour-hdri's ``camera_response_functions_Debevec1997``). colour-hdri's ``image_stack_to_HDRI``
merges them with Debevec's hat weights, zero below the noise floor and above saturation, except
that the shortest exposure keeps its highlights and the longest its shadows. The result is
relative radiance: the linear pixel value per second of exposure (the same aperture and ISO
for every frame is assumed; give the times to compare stacks shot differently).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Literal, Sequence

import numpy as np

from scatterlab.errors import ScatterLabError

Response = Literal["linear", "srgb", "recover"]
RESPONSES = ("linear", "srgb", "recover")
_EXIF_IFD, _EXPOSURE_TIME = 0x8769, 33434


@dataclass(frozen=True)
class Exposure:
    """One frame: ``values`` (H, W, 3) in [0, 1] as stored (not yet linearised) and its exposure time."""

    values: np.ndarray
    exposure_time_s: float
    name: str = ""
    bits: int = 8

    def __post_init__(self) -> None:
        values = np.asarray(self.values, dtype=np.float64)
        if values.ndim != 3 or values.shape[2] != 3:
            raise ScatterLabError(f"{self.name or 'an exposure'}: expected an RGB image, got shape {values.shape}")
        if not (np.isfinite(self.exposure_time_s) and self.exposure_time_s > 0):
            raise ScatterLabError(f"{self.name or 'an exposure'}: exposure time must be > 0 s, got {self.exposure_time_s!r}")
        object.__setattr__(self, "values", np.clip(values, 0.0, 1.0))


def exif_exposure_time(path: str | os.PathLike) -> float | None:
    """The EXIF ExposureTime of an image file in seconds, or None when it has none.

    Parameters
    ----------
    path : str or PathLike
        A JPEG or TIFF with EXIF data.

    Returns
    -------
    float or None
        The exposure time, s.
    """
    from PIL import Image

    try:
        with Image.open(path) as image:
            exif = image.getexif()
            value = exif.get_ifd(_EXIF_IFD).get(_EXPOSURE_TIME, exif.get(_EXPOSURE_TIME))
    except (OSError, ValueError):
        return None
    if value is None:
        return None
    try:
        return float(Fraction(str(value))) if not isinstance(value, (int, float)) else float(value)
    except (ValueError, ZeroDivisionError):
        return None


def read_exposure(path: str | os.PathLike, exposure_time_s: float | None = None) -> Exposure:
    """Read an 8/16-bit or float RGB image; its exposure time given, or from EXIF.

    Parameters
    ----------
    path : str or PathLike
        An 8/16-bit or float RGB image.
    exposure_time_s : float, optional
        The exposure time, s (read from EXIF when not given).

    Returns
    -------
    Exposure
        The pixel values in [0, 1] (as stored) and the exposure time.
    """
    import imageio.v3 as iio

    source = Path(path)
    try:
        data = iio.imread(source)
    except (OSError, ValueError) as exc:
        raise ScatterLabError(f"cannot read image {source}: {exc}") from None
    if data.ndim == 3 and data.shape[2] == 4:
        data = data[..., :3]
    if data.ndim != 3 or data.shape[2] != 3:
        raise ScatterLabError(f"{source.name}: expected an RGB image, got shape {data.shape}")
    if np.issubdtype(data.dtype, np.integer):
        bits = 8 if data.dtype == np.uint8 else 16
        values = data.astype(np.float64) / np.iinfo(data.dtype).max
    else:
        bits, values = 32, data.astype(np.float64)
    time_s = exposure_time_s if exposure_time_s is not None else exif_exposure_time(source)
    if time_s is None:
        raise ScatterLabError(f"{source.name} has no EXIF exposure time: give the times (--times)")
    return Exposure(values, float(time_s), source.name, bits)


@dataclass(frozen=True)
class HDRResult:
    """The merged linear image (relative radiance), the response used (256 × 3, value → linear) and
    the fractions of pixels saturated in every frame or below the noise floor in every frame."""

    image: np.ndarray
    response: np.ndarray
    clipped_high_fraction: float
    clipped_low_fraction: float
    exposures: int


def _srgb_response(levels: int = 256) -> np.ndarray:
    import colour

    z = np.linspace(0.0, 1.0, levels)
    return np.repeat(colour.cctf_decoding(z, function="sRGB")[:, None], 3, axis=1)


def merge_exposures(exposures: Sequence[Exposure], *, response: Response | np.ndarray = "linear",
                    noise_floor: float = 0.01, saturation: float = 0.99) -> HDRResult:
    """Merge frames of one scene (same size, different exposure times) into relative radiance.

    Parameters
    ----------
    exposures : sequence of Exposure
        Frames of one scene, one size, different exposure times.
    response : {"linear", "debevec"} or array_like
        The camera response: linear (raw or linear TIFF), recovered from the stack (Debevec), or given.
    noise_floor, saturation : float
        Pixel values below or above which a frame is not trusted.

    Returns
    -------
    HDRResult
        Relative radiance (H, W, 3) and the fractions of pixels dark or saturated in every frame.

    References
    ----------
    P. E. Debevec and J. Malik, "Recovering high dynamic range radiance maps from photographs",
    SIGGRAPH 1997 (through colour-hdri).
    """
    import colour_hdri

    if len(exposures) < 1:
        raise ScatterLabError("give at least one exposure")
    shapes = {e.values.shape for e in exposures}
    if len(shapes) != 1:
        raise ScatterLabError(f"the exposures differ in size: {', '.join(str(s[:2]) for s in sorted(shapes))}")
    if not 0.0 <= noise_floor < saturation <= 1.0:
        raise ScatterLabError(f"need 0 ≤ noise floor < saturation ≤ 1, got {noise_floor} and {saturation}")
    ordered = sorted(exposures, key=lambda e: e.exposure_time_s)  # colour-hdri: shortest first
    stack = colour_hdri.ImageStack()
    for exposure in ordered:
        metadata = colour_hdri.Metadata(f_number=1.0, exposure_time=exposure.exposure_time_s, iso=1.0)
        stack.append(colour_hdri.Image(exposure.name, exposure.values, metadata))

    def weights(values):
        return colour_hdri.weighting_function_Debevec1997(values, noise_floor, saturation)

    if isinstance(response, np.ndarray):
        curve = np.asarray(response, dtype=np.float64)
        if curve.ndim != 2 or curve.shape[1] != 3 or curve.shape[0] < 2:
            raise ScatterLabError(f"a camera response is an n × 3 table, got shape {curve.shape}")
    elif response == "linear":
        curve = None
    elif response == "srgb":
        curve = _srgb_response()
    elif response == "recover":
        if len(ordered) < 2:
            raise ScatterLabError("recovering a camera response needs at least two exposures")
        curve = colour_hdri.camera_response_functions_Debevec1997(stack, weighting_function=weights)
    else:
        raise ScatterLabError(f"response must be one of {', '.join(RESPONSES)} or a table, got {response!r}")
    with warnings.catch_warnings():  # black pixels are normal in photographs; colour-hdri clips them to ε anyway
        warnings.filterwarnings("ignore", message=".*negative or equal to zero values.*")
        merged = colour_hdri.image_stack_to_HDRI(stack, weighting_function=weights, camera_response_functions=curve)
    merged = merged / colour_hdri.average_luminance(1.0, 1.0, 1.0)  # colour-hdri's k / (N² S): undo it
    peak = np.stack([e.values.max(axis=-1) for e in ordered])
    high = float(np.mean(peak.min(axis=0) >= saturation))
    low = float(np.mean(peak.max(axis=0) <= noise_floor))
    table = curve if curve is not None else np.repeat(np.linspace(0, 1, 256)[:, None], 3, axis=1)
    return HDRResult(merged.astype(np.float32), table, high, low, len(ordered))
