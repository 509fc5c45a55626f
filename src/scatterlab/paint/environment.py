"""The paint page's environment: a latitude–longitude map in the z-up world (see :mod:`~scatterlab.paint.ambient`),
its order-2 SH projection, and a smaller copy for the page's background and reflections."""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.paint.ambient import project, world_directions

PAGE_HEIGHT = 128  # the page's copy: 128 × 256 texels, enough for a blurred-looking mirror


def studio(height: int = 128) -> np.ndarray:
    """The default environment (height, 2·height, 3), linear sRGB: a soft sky (0.8 at the zenith,
    1.0 at the horizon) over a darker floor (0.15), and a warm window of radiance 8 at 30° elevation."""
    d = world_directions(height)
    z = d[..., 2]
    env = np.where(z >= 0, 1.0 - 0.2 * z, 0.15)[..., None] * np.array([0.9, 0.95, 1.0])
    window = np.array([np.cos(np.radians(30)) * np.sin(np.radians(-60)), np.cos(np.radians(30)) * np.cos(np.radians(-60)),
                       np.sin(np.radians(30))])
    env[d @ window > np.cos(np.radians(12))] = np.array([8.0, 7.2, 6.0])
    return env


@dataclass(frozen=True)
class Environment:
    """A map (H, 2H, 3) of radiances in linear sRGB, its name and its SH projection (9, 3)."""

    name: str
    image: np.ndarray
    coefficients: np.ndarray

    @classmethod
    def from_image(cls, name: str, image: np.ndarray) -> "Environment":
        return cls(name, np.asarray(image, np.float64), project(image))

    @cached_property
    def page_image(self) -> np.ndarray:
        """(PAGE_HEIGHT, 2·PAGE_HEIGHT, 4) float32 RGBA for the page: box-filtered down (never up); computed
        once, as the state and the map's route both need it."""
        from skimage.transform import resize

        h = min(PAGE_HEIGHT, self.image.shape[0])
        small = resize(self.image, (h, 2 * h), order=1, anti_aliasing=h < self.image.shape[0], preserve_range=True)
        return np.concatenate([small, np.ones((*small.shape[:2], 1))], axis=-1).astype(np.float32)


def default_environment() -> Environment:
    return Environment.from_image("studio", studio())


def load_environment(path: str | os.PathLike) -> Environment:
    """An EXR/HDR latitude–longitude map (ScatterLab's working RGB, as its EXRs are) → linear sRGB."""
    from pathlib import Path

    from scatterlab.color.display import working_to_srgb
    from scatterlab.compare.images import load_image

    source = Path(path)
    if source.suffix.lower() not in (".exr", ".hdr"):
        raise ScatterLabError(f"an environment is an .exr or .hdr latitude–longitude map, got {source.name}")
    image = load_image(source, assume="linear")
    if image.shape[1] != 2 * image.shape[0]:
        raise ScatterLabError(f"{source.name} is {image.shape[1]}×{image.shape[0]}: a latitude–longitude map is "
                              "twice as wide as high")
    return Environment.from_image(source.stem, np.clip(working_to_srgb(image, encode=False, clip=False), 0, None))
