"""Equal-time comparison of the maps with the reference renderer (paper III, Figs. 7–9).

Both render the same scene for the same wall-clock time (kernel compilation included, as a
user waits for it); each is measured by its RMSE against a converged reference render.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from scatterlab.compare import metrics
from scatterlab.errors import ScatterLabError
from scatterlab.render.progressive import ProgressiveRenderer, RenderResult
from scatterlab.render.scenes.translucent import TranslucentScene, load_scene
from scatterlab.render.sss.maps.options import MapsOptions
from scatterlab.render.sss.maps.renderer import MapsRenderer

#: Samples per pixel of the converged reference unless told otherwise.
CONVERGED_SPP = 1024


@dataclass(frozen=True)
class MethodResult:
    """One method's equal-time image and figures."""

    method: str
    image: np.ndarray
    rmse: float
    frames: int
    seconds: float
    steps_ms: dict[str, float] = field(default_factory=dict)

    @property
    def ms_per_frame(self) -> float:
        return 1e3 * self.seconds / max(self.frames, 1)

    def summary(self) -> dict[str, Any]:
        """The JSON entry: method, rmse, frames, ms_per_frame (and the maps' step breakdown)."""
        entry = {"method": self.method, "rmse": self.rmse, "frames": self.frames, "ms_per_frame": self.ms_per_frame,
                 "seconds": self.seconds}
        if self.steps_ms:
            entry["steps_ms"] = self.steps_ms
        return entry


def rmse(reference: np.ndarray, image: np.ndarray) -> float:
    """Root mean square of the difference over all pixels and colour bands (:func:`scatterlab.compare.metrics.rmse`)."""
    if reference.shape != image.shape:
        raise ScatterLabError(f"images differ in shape: {reference.shape} vs {image.shape}")
    everywhere = np.ones(reference.shape[:2], dtype=bool)
    return metrics.rmse(np.asarray(reference, np.float64), np.asarray(image, np.float64), everywhere)


def converged_reference(description: TranslucentScene, *, width: int, height: int, spp: int = CONVERGED_SPP,
                        seed: int = 1 << 20, progress: bool = False) -> RenderResult:
    """The reference renderer (probe estimator) run to ``spp`` samples per pixel.

    Its seeds start far from those of the equal-time runs, so its noise is independent of theirs.
    """
    scene = load_scene(description, method="reference", width=width, height=height)
    return ProgressiveRenderer(scene, spp_per_pass=16, seed=seed).run(spp=spp, progress=progress)


def equal_time(description: TranslucentScene, seconds: float, converged: np.ndarray, *,
               options: MapsOptions | None = None, estimator: str = "probe", seed: int = 0,
               progress: bool = False) -> list[MethodResult]:
    """Maps and reference, ``seconds`` each, measured against ``converged`` (H, W, 3)."""
    height, width = converged.shape[:2]
    maps = MapsRenderer(description, options, width=width, height=height, seed=seed)
    maps_run = maps.run(time_limit_s=seconds, progress=progress)
    steps = {name: round(value, 3) for name, value in maps.ms_per_frame().items()}
    scene = load_scene(description, method="reference", estimator=estimator, width=width, height=height)
    reference_run = ProgressiveRenderer(scene, spp_per_pass=1, seed=seed).run(time_limit_s=seconds, progress=progress)
    return [MethodResult("maps", maps_run.image, rmse(converged, maps_run.image), maps_run.spp, maps_run.seconds, steps),
            MethodResult("reference", reference_run.image, rmse(converged, reference_run.image), reference_run.spp,
                         reference_run.seconds)]
