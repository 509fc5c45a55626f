"""Rendered images as files: sRGB PNG for display beside the linear EXR (``scatterlab.exr``), written atomically."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from scatterlab.color import working_to_srgb
from scatterlab.errors import ScatterLabError
from scatterlab import exr
from scatterlab.files import PREVIEW_KEY, PREVIEW_VALUE, check_writable, write_atomically

IMAGE_SUFFIXES = (".png", ".exr")


def output_pair(path: str | os.PathLike) -> tuple[Path, Path]:
    """The (PNG, EXR) pair written for ``--out FILE.png|FILE.exr``: same stem, both formats."""
    target = Path(path)
    if target.suffix.lower() not in IMAGE_SUFFIXES:
        raise ScatterLabError(f"output must end in .png or .exr, got {target.name!r}")
    return target.with_suffix(".png"), target.with_suffix(".exr")


def check_outputs(path: str | os.PathLike, *, overwrite: bool = False) -> tuple[Path, Path]:
    """Fail before rendering if either output exists (unless ``overwrite``) or cannot be written."""
    pair = output_pair(path)
    for target in pair:
        check_writable(target, overwrite=overwrite)
        if not os.access(target.parent, os.W_OK):
            raise ScatterLabError(f"cannot write to folder {target.parent}")
    return pair


def to_srgb8(image: np.ndarray) -> np.ndarray:
    """Working-space linear RGB → 8-bit sRGB for display."""
    return np.round(working_to_srgb(image) * 255.0).astype(np.uint8)


def write_png(path: str | os.PathLike, image: np.ndarray, *, overwrite: bool = False) -> Path:
    """Display PNG: working-space RGB converted to sRGB (white adapted to D65)."""
    import imageio.v3 as iio

    pixels = to_srgb8(image)
    return write_atomically(path, lambda tmp: iio.imwrite(tmp, pixels, extension=".png"), overwrite=overwrite)


def write_image_pair(path: str | os.PathLike, image: np.ndarray, *, overwrite: bool = False) -> tuple[Path, Path]:
    """Write ``FILE.png`` (sRGB) and ``FILE.exr`` (linear) for the same image."""
    png, exr_path = output_pair(path)
    return write_png(png, image, overwrite=overwrite), exr.write_exr(exr_path, image, overwrite=overwrite)


def preview_path(path: str | os.PathLike) -> Path:
    """Where a render written to ``path`` keeps its denoised preview: ``NAME.preview.png``."""
    png, _ = output_pair(path)
    return png.with_name(f"{png.stem}.preview.png")


def write_preview_png(path: str | os.PathLike, image: np.ndarray, *, overwrite: bool = False) -> Path:
    """A denoised preview as a display PNG, marked in a text chunk so that ``compare`` and ``fit`` refuse it."""
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    info.add_text(PREVIEW_KEY, PREVIEW_VALUE)
    pixels = to_srgb8(image)
    return write_atomically(path, lambda tmp: Image.fromarray(pixels).save(tmp, format="PNG", pnginfo=info),
                            overwrite=overwrite)
