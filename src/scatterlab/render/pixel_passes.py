"""One pass of samples over a chosen set of the film's pixels, with the scene's own integrator.

``mi.render`` samples every pixel of the film alike; an adaptive renderer needs a pass over some of
them. :func:`render_pixel_sums` generates the camera rays of the listed pixels the way Mitsuba's
``SamplingIntegrator::render`` does (pixel offset, wavelength, aperture and shutter samples; Mitsuba
3.x ``src/render/integrator.cpp``), calls the integrator's ``sample`` and splats the results with the
film's reconstruction filter into an image block — but returns the block's *sums* (Σ w·RGB, Σ w), not
a developed image, so that passes over different pixels can be added before dividing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scatterlab.errors import ScatterLabError


def filter_margin(scene: Any) -> int:
    """How many pixels around a pixel its reconstruction filter reads samples from (0 for the box filter,
    whose samples Mitsuba splats at their pixel's integer position; ⌈radius⌉ otherwise)."""
    rfilter = scene.sensors()[0].film().rfilter()
    return 0 if rfilter.is_box_filter() else math.ceil(rfilter.radius())


def check_sampling_integrator(scene: Any) -> None:
    """A clear error for scenes whose integrator has no per-ray ``sample`` (they render whole films only)."""
    from scatterlab.render.backend import mitsuba

    integrator = scene.integrator()
    if not isinstance(integrator, mitsuba().SamplingIntegrator):
        raise ScatterLabError(f"a pass over chosen pixels needs a sampling integrator; this scene's is "
                              f"{integrator.class_name()}")


def render_pixel_sums(scene: Any, pixels: np.ndarray, *, spp: int, seed: int) -> np.ndarray:
    """``spp`` samples in each pixel of ``pixels`` (flat indices y·width + x of the film's crop); returns the
    filter's sums over the whole crop, (height, width, 4) float64: Σ w·R, Σ w·G, Σ w·B, Σ w.

    A pixel's sums come from the samples within the filter's reach (:func:`filter_margin`), so they equal
    a full pass's sums wherever all its neighbours within that margin were listed too.
    """
    import drjit as dr

    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    check_sampling_integrator(scene)
    pixels = np.asarray(pixels, dtype=np.uint32).ravel()
    sensor = scene.sensors()[0]
    film = sensor.film()
    width, height = (int(v) for v in film.crop_size())
    if pixels.size == 0:
        return np.zeros((height, width, 4))
    if int(pixels.max()) >= width * height:
        raise ScatterLabError(f"pixel index {int(pixels.max())} is outside the {width}×{height} film")
    sampler = sensor.sampler().clone()
    sampler.set_sample_count(spp)
    sampler.set_samples_per_wavefront(spp)
    lanes = pixels.size * spp
    if lanes >= 2**32:
        raise ScatterLabError(f"{lanes} samples in one pass exceed 2^32; use fewer samples per pass")
    sampler.seed(dr.opaque(mi.UInt32, seed), lanes)  # opaque: one kernel for every seed

    lane = dr.arange(mi.UInt32, lanes) // dr.opaque(mi.UInt32, spp)  # opaque: one kernel for every spp
    flat = dr.gather(mi.UInt32, mi.UInt32(pixels), lane)
    offset = mi.ScalarVector2i(film.crop_offset())
    pixel = mi.Vector2i(mi.Int32(flat % width), mi.Int32(flat // width)) + offset
    position = mi.Vector2f(pixel) + sampler.next_2d()
    time = mi.Float(sensor.shutter_open())
    if sensor.shutter_open_time() > 0:
        time += sampler.next_1d() * sensor.shutter_open_time()
    wavelength_sample = sampler.next_1d() if mi.is_spectral else mi.Float(0.5)
    aperture_sample = sampler.next_2d() if sensor.needs_aperture_sample() else mi.Point2f(0.5)
    scale = dr.rcp(mi.ScalarVector2f(width, height))
    ray, ray_weight = sensor.sample_ray_differential(time, wavelength_sample,
                                                     (position - mi.ScalarVector2f(offset)) * scale, aperture_sample)
    ray.scale_differential(1.0 / math.sqrt(spp))  # as Mitsuba's render: the footprint of one of spp samples
    spectrum, _, _ = scene.integrator().sample(scene, sampler, ray, sensor.get_medium(), True)
    spectrum = ray_weight * spectrum
    if mi.is_polarized:
        spectrum = mi.unpolarized_spectrum(spectrum)
    rgb = mi.spectrum_to_srgb(spectrum, ray.wavelengths) if mi.is_spectral else mi.Color3f(spectrum)

    rfilter = film.rfilter()
    block = mi.ImageBlock(film.crop_size(), film.crop_offset(), 4, rfilter, border=True)
    splat = mi.Vector2f(pixel) if rfilter.is_box_filter() else position  # Mitsuba's convention for the box
    block.put(splat, [rgb.x, rgb.y, rgb.z, mi.Float(1.0)])
    sums = np.array(block.tensor(), dtype=np.float64)
    border = (sums.shape[0] - height) // 2
    return sums[border:border + height, border:border + width]
