"""Image metrics over a region: RMSE, SSIM, FLIP, CIEDE2000 and mean relative error.

Inputs are linear working-space RGB (H, W, 3). RMSE and the relative error are computed
on linear values; SSIM and FLIP on the display (sRGB-encoded) images as they are meant
to be seen; ΔE₀₀ on CIELAB of the working white (scaled so the brightest of the two
images is white).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from scatterlab.color import working_to_srgb, working_to_xyz, working_white_xy
from scatterlab.compare.regions import Region
from scatterlab.errors import ScatterLabError


def _check(a: np.ndarray, b: np.ndarray) -> None:
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 3:
        raise ScatterLabError(f"images must both be (H, W, 3) of one size, got {a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ScatterLabError("images contain NaN or infinite pixels")


def rmse(reference: np.ndarray, test: np.ndarray, mask: np.ndarray) -> float:
    """Root-mean-square error over the masked pixels and the three channels."""
    return float(np.sqrt(np.mean((test[mask] - reference[mask]) ** 2)))


def mean_relative_error(reference: np.ndarray, test: np.ndarray, mask: np.ndarray) -> float:
    """mean ∣test − ref∣ / (ref + ε) with ε = 1 % of the reference's mean (avoids division by black)."""
    eps = 0.01 * float(np.mean(reference[mask])) + 1e-12
    return float(np.mean(np.abs(test[mask] - reference[mask]) / (np.abs(reference[mask]) + eps)))


def ssim(reference: np.ndarray, test: np.ndarray, mask: np.ndarray) -> float:
    """Mean SSIM over the masked pixels (Wang et al. 2004: Gaussian σ = 1.5, K₁ = 0.01, K₂ = 0.03)."""
    from skimage.metrics import structural_similarity

    _, full = structural_similarity(working_to_srgb(reference), working_to_srgb(test), channel_axis=-1, data_range=1.0,
                                    gaussian_weights=True, sigma=1.5, use_sample_covariance=False, full=True)
    return float(np.mean(full[mask]))


def flip(reference: np.ndarray, test: np.ndarray, mask: np.ndarray) -> float:
    """Mean LDR-FLIP error (Andersson et al. 2020, flip-evaluator) over the masked pixels."""
    import flip_evaluator

    error_map, _, _ = flip_evaluator.evaluate(working_to_srgb(reference).astype(np.float32),
                                              working_to_srgb(test).astype(np.float32), "LDR", inputsRGB=True,
                                              applyMagma=False, computeMeanError=False)
    error_map = np.asarray(error_map)
    return float(np.mean((error_map[..., 0] if error_map.ndim == 3 else error_map)[mask]))


def de2000(reference: np.ndarray, test: np.ndarray, mask: np.ndarray) -> float:
    """Mean CIEDE2000 colour difference (colour-science) over the masked pixels."""
    import colour

    white = float(max(working_to_xyz(reference)[..., 1].max(), working_to_xyz(test)[..., 1].max(), 1e-12))
    illuminant = working_white_xy()
    lab = [colour.XYZ_to_Lab(working_to_xyz(image[mask]) / white, illuminant) for image in (reference, test)]
    return float(np.mean(colour.delta_E(lab[0], lab[1], method="CIE 2000")))


METRICS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], float]] = {
    "rmse": rmse, "ssim": ssim, "flip": flip, "de2000": de2000, "relative": mean_relative_error,
}


def compare(reference: np.ndarray, test: np.ndarray, region: Region | None = None,
            metrics: tuple[str, ...] = ("rmse", "ssim", "flip", "de2000")) -> dict[str, float]:
    """The requested metrics over ``region``, plus the number of pixels it holds.

    Parameters
    ----------
    reference, test : array_like
        Linear RGB images of one size, (H, W, 3).
    region : Region, optional
        The pixels compared (all by default).
    metrics : tuple of str
        Names from :data:`~scatterlab.compare.metrics.METRICS`.

    Returns
    -------
    dict
        Each metric's value, and ``pixels``.
    """
    reference, test = np.asarray(reference, np.float64), np.asarray(test, np.float64)
    _check(reference, test)
    unknown = [m for m in metrics if m not in METRICS]
    if unknown:
        raise ScatterLabError(f"unknown metric(s) {', '.join(unknown)}; choose from {', '.join(METRICS)}")
    mask = (region or Region()).select(reference.shape)
    result = {name: METRICS[name](reference, test, mask) for name in metrics}
    result["pixels"] = int(mask.sum())
    return result


def exposure_scale(rendering: np.ndarray, reference: np.ndarray, region: Region | None = None) -> float:
    """Scale s minimising ‖s · rendering − reference‖² over the region (the thesis scales the
    light by a reference/rendering ratio; least squares is that ratio, noise-weighted).

    Parameters
    ----------
    rendering, reference : array_like
        Linear RGB images of one size, (H, W, 3).
    region : Region, optional
        The pixels used (all by default).

    Returns
    -------
    float
        s = Σ r·p / Σ r² over the region.
    """
    rendering, reference = np.asarray(rendering, np.float64), np.asarray(reference, np.float64)
    _check(reference, rendering)
    mask = (region or Region()).select(reference.shape)
    denominator = float(np.sum(rendering[mask] ** 2))
    if denominator <= 0:
        raise ScatterLabError("the rendering is black in the region; no exposure scale exists")
    return float(np.sum(rendering[mask] * reference[mask]) / denominator)
