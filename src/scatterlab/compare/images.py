"""Load photographs and renderings as linear working-space RGB."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

import numpy as np

from scatterlab.color import srgb_to_working
from scatterlab.errors import ScatterLabError
from scatterlab.files import refuse_preview

Encoding = Literal["auto", "linear", "srgb"]
LINEAR_SUFFIXES = (".exr", ".hdr")


def image_size(path: str | os.PathLike) -> tuple[int, int]:
    """An image file's size, from its header alone (no pixels decoded: a check before the work).

    Parameters
    ----------
    path : str or PathLike
        An EXR, HDR, PNG, JPEG or TIFF file.

    Returns
    -------
    tuple of int
        Width and height, pixels.
    """
    source = Path(path)
    try:
        if source.suffix.lower() == ".exr":
            from scatterlab.exr import exr_size

            return exr_size(source)
        import imageio.v3 as iio

        shape = iio.improps(source).shape
    except Exception as exc:  # noqa: BLE001 - any header failure is a bad file
        raise ScatterLabError(f"cannot read image {source}: {exc}") from None
    return int(shape[1]), int(shape[0])


def load_image(path: str | os.PathLike, *, assume: Encoding = "auto") -> np.ndarray:
    """An image as float32 (H, W, 3) linear working-space RGB.

    ``auto``: EXR/HDR are linear, 8/16-bit PNG/JPEG/TIFF are sRGB-encoded (decoded and
    converted from sRGB primaries to the working space). ``linear`` takes the stored values
    as linear working-space RGB, as ScatterLab's EXRs are; ``srgb`` forces sRGB decoding.
    Values are not clipped; NaN or infinite pixels are an error.

    Parameters
    ----------
    path : str or PathLike
        An EXR, HDR, PNG, JPEG or TIFF file.
    assume : {"auto", "linear", "srgb"}
        How the stored values are encoded.

    Returns
    -------
    ndarray
        float32, (H, W, 3).
    """
    source = Path(path)
    if not source.is_file():
        raise ScatterLabError(f"no such image: {source}")
    if assume not in ("auto", "linear", "srgb"):
        raise ScatterLabError("assume must be 'auto', 'linear' or 'srgb'")
    refuse_preview(source)
    suffix = source.suffix.lower()
    if suffix == ".exr":
        from scatterlab.exr import read_exr

        pixels, encoded = read_exr(source), False
    else:
        import imageio.v3 as iio

        try:
            raw = iio.imread(source)
        except Exception as exc:  # noqa: BLE001 - any decoder failure is a bad file
            raise ScatterLabError(f"cannot read image {source}: {exc}") from None
        if raw.dtype.kind in "ui":
            pixels = raw.astype(np.float64) / np.iinfo(raw.dtype).max
            encoded = True
        else:
            pixels, encoded = raw.astype(np.float64), suffix not in LINEAR_SUFFIXES
        if pixels.ndim == 2:
            pixels = np.repeat(pixels[..., None], 3, axis=2)
        if pixels.ndim != 3 or pixels.shape[2] not in (3, 4):
            raise ScatterLabError(f"{source} is not an RGB image (shape {raw.shape})")
        pixels = pixels[..., :3]
    if assume != "auto":
        encoded = assume == "srgb"
    if not np.all(np.isfinite(pixels)):
        raise ScatterLabError(f"{source} contains NaN or infinite pixels")
    linear = srgb_to_working(pixels) if encoded else np.asarray(pixels, dtype=np.float64)
    return linear.astype(np.float32)


def match_size(image: np.ndarray, shape: tuple[int, int], *, resize: bool, name: str = "test image") -> np.ndarray:
    """``image`` at ``shape`` (H, W): unchanged if it already fits, resampled if ``resize``."""
    if image.shape[:2] == tuple(shape):
        return image
    if not resize:
        raise ScatterLabError(f"{name} is {image.shape[1]}×{image.shape[0]} but the reference is "
                              f"{shape[1]}×{shape[0]}; pass --resize to resample it")
    from skimage.transform import resize as sk_resize

    return sk_resize(image, (shape[0], shape[1], image.shape[2]), order=1, anti_aliasing=True,
                     preserve_range=True).astype(np.float32)
