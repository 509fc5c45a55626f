"""A denoised preview for the viewer: :mod:`scatterlab.render.preview` (Open Image Denoise with guides that
see the medium through the glass) on the frames shown on the page.

Only the frames shown on the page are denoised, and the page labels them so; every
snapshot the server uses (save EXR/PNG, compare with a photograph) and everything
``render``, ``compare`` and ``fit`` compute is the raw, unbiased accumulation.
The guides are rendered once per state change and cached.

OIDN expects each pixel's noise to be its own: the viewer's scenes therefore use the box
pixel filter (a Gaussian reconstruction filter spreads every sample over neighbouring pixels,
and OIDN then keeps the correlated speckle as texture: on milk at 8 spp it removed nothing;
with the box filter it cut the pixel noise 4×).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class Denoiser:
    """``denoiser(image) → denoised image`` for the scene's current state."""

    def __init__(self, scene: Any) -> None:
        self.scene = scene
        self._guides: tuple[np.ndarray, np.ndarray] | None = None

    def invalidate(self) -> None:
        """The scene changed (camera, media): render the guides again on the next call."""
        self._guides = None

    def __call__(self, image: np.ndarray) -> np.ndarray:
        from scatterlab.render.preview import denoise, guides

        if self._guides is None:
            self._guides = guides(self.scene)
        return denoise(image, *self._guides)
