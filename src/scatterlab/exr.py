"""Linear RGB OpenEXR files through the ``openexr`` package (the Academy Software Foundation's
bindings), so that the numpy floors read and write EXRs without Mitsuba.

Read: any scanline or tiled EXR whose first part holds R, G, B (A ignored), or a luminance Y
(repeated), in half, float or uint; layered names (``image.R``) are not RGB. Written: float32
RGB, ZIP compression (lossless), atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.files import write_atomically


__all__ = ["exr_size", "read_exr", "write_exr"]


def _openexr():
    import OpenEXR  # deferred: only EXR work pays for the import

    return OpenEXR


def exr_size(path: str | os.PathLike) -> tuple[int, int]:
    """An EXR's size from its header (its data window), without decoding a pixel.

    Parameters
    ----------
    path : str or PathLike
        An OpenEXR file.

    Returns
    -------
    tuple of int
        Width and height, pixels.
    """
    try:
        with _openexr().File(str(path), header_only=True) as exr:
            low, high = exr.header()["dataWindow"]
    except Exception as exc:  # noqa: BLE001 - any decoder failure is a bad file
        raise ScatterLabError(f"cannot read EXR {path}: {exc}") from None
    return int(high[0] - low[0] + 1), int(high[1] - low[1] + 1)


def read_exr(path: str | os.PathLike) -> np.ndarray:
    """An RGB (or luminance) EXR as a float32 (H, W, 3) array, values as stored (linear).

    Parameters
    ----------
    path : str or PathLike
        An OpenEXR file.

    Returns
    -------
    ndarray
        float32, (H, W, 3).
    """
    source = Path(path)
    if not source.is_file():
        raise ScatterLabError(f"no such image: {source}")
    openexr = _openexr()
    try:
        with openexr.File(str(source), separate_channels=True) as exr:
            channels = {name: channel.pixels for name, channel in exr.channels().items()}
    except Exception as exc:  # noqa: BLE001 - any decoder failure is a bad file
        raise ScatterLabError(f"cannot read EXR {source}: {exc}") from None
    if all(name in channels for name in "RGB"):
        planes = [channels[name] for name in "RGB"]
    elif "Y" in channels:
        planes = [channels["Y"]] * 3
    else:
        raise ScatterLabError(f"{source} has no R, G, B or Y channels (it has {', '.join(sorted(channels)) or 'none'})")
    if len({plane.shape for plane in planes}) != 1 or planes[0].ndim != 2:
        raise ScatterLabError(f"{source}: subsampled channels are not supported")
    return np.stack(planes, axis=-1).astype(np.float32)


def write_exr(path: str | os.PathLike, image: np.ndarray, *, overwrite: bool = False) -> Path:
    """Linear float32 RGB OpenEXR (an (H, W, 3) array); refuses to replace a file unless ``overwrite``.

    Parameters
    ----------
    path : str or PathLike
        Where to write.
    image : array_like
        (H, W, 3) linear RGB.
    overwrite : bool
        Replace an existing file.

    Returns
    -------
    Path
        The file written.
    """
    pixels = np.asarray(image, dtype=np.float32)
    if pixels.ndim != 3 or pixels.shape[2] != 3 or 0 in pixels.shape:
        raise ScatterLabError(f"an EXR image must be a non-empty (H, W, 3) array, got shape {pixels.shape}")
    openexr = _openexr()
    header = {"compression": openexr.ZIP_COMPRESSION, "type": openexr.scanlineimage}
    channels = {name: np.ascontiguousarray(pixels[..., k]) for k, name in enumerate("RGB")}

    def write(tmp: Path) -> None:
        with openexr.File(header, channels) as exr:
            exr.write(str(tmp))

    return write_atomically(path, write, overwrite=overwrite)
