"""Compare renderings with photographs, scene-free: image loading, regions, metrics, error images
(analysis by synthesis, which drives the renderer, lives above it in :mod:`scatterlab.fit`)."""

from scatterlab.compare.images import image_size, load_image
from scatterlab.compare.metrics import METRICS, compare, exposure_scale
from scatterlab.compare.regions import Region

__all__ = ["METRICS", "Region", "compare", "exposure_scale", "image_size", "load_image"]
