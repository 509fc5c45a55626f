"""Denoised previews (Intel Open Image Denoise, ``pyoidn``) with guide images that suit a medium behind glass.

OIDN denoises better with an albedo and a normal image, but the first hit of a glass of liquid is the
glass: Mitsuba's ``aov`` integrator reports albedo 0 there (and the glass's normal), so the liquid, which
is what the image is about, has no guide at all. :func:`guides` follows each camera ray through smooth
interfaces (refraction, or reflection where total internal reflection leaves no choice, as the chain
NEE does) to the first thing that is not a smooth interface:

* a **medium**: its single-scattering albedo σs/σt, and the normal of the interface it was entered
  through (the liquid's surface). It is exact, noise-free and constant over a homogeneous liquid, so
  OIDN sees one material there and treats the grain as noise, not texture (the liquid's diffuse
  reflectance would be no better a guide: OIDN uses the albedo for edges and texture, not colour);
* a **rough surface**: its diffuse reflectance and shading normal (as OIDN's manual asks);
* nothing (the sky): albedo 1, normal facing the camera.

The preview is for looking only: :func:`scatterlab.render.io.write_preview_png` marks its PNG, and
``compare``/``fit`` refuse a marked file (:func:`scatterlab.files.refuse_preview`).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.integrators.chains import REFRACT_SAMPLE, medium_coefficients

#: Samples per pixel of the guide images (first-hit quantities converge fast).
GUIDE_SPP = 8
#: Smooth interfaces followed before giving up (air → glass → liquid is two).
MAX_INTERFACES = 8


def guides(scene: Any, *, spp: int = GUIDE_SPP, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(albedo, normal) images, (H, W, 3) float32 each, of ``scene``'s first sensor (see the module), in
    the variant the scene was loaded in."""
    sensor = scene.sensors()[0]
    width, height = (int(v) for v in sensor.film().crop_size())
    count = width * height * spp
    index = dr.arange(mi.UInt32, count)
    pixel = index // spp
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, count)
    position = (mi.Point2f(mi.Float(pixel % width), mi.Float(pixel // width)) + sampler.next_2d()) \
        / mi.ScalarVector2f(width, height)
    ray, _ = sensor.sample_ray(0.0, sampler.next_1d(), position, mi.Point2f(0.5))
    albedo, normal = _follow(scene, mi.Ray3f(ray), mi.Bool(True))
    if mi.is_spectral:
        albedo = mi.spectrum_to_srgb(mi.unpolarized_spectrum(albedo), ray.wavelengths)
    rgb = np.asarray(albedo, np.float64).reshape(3, -1).T  # Dr.Jit's 3-vectors convert as (3, N)
    n = np.asarray(normal, np.float64).reshape(3, -1).T
    shape = (height, width, spp, 3)
    albedo_image = np.clip(rgb.reshape(shape).mean(axis=2), 0.0, 1.0).astype(np.float32)
    normal_image = n.reshape(shape).mean(axis=2)
    normal_image /= np.maximum(np.linalg.norm(normal_image, axis=-1, keepdims=True), 1e-12)
    return albedo_image, normal_image.astype(np.float32)


@dr.syntax
def _follow(scene: Any, ray: Any, active: Any) -> tuple[Any, Any]:
    """Each ray through smooth interfaces to a medium, a rough surface or the sky: (albedo, normal)."""
    albedo = mi.Spectrum(1.0)
    normal = -ray.d
    crossed = mi.UInt32(0)
    ctx = mi.BSDFContext()
    while active:
        si = scene.ray_intersect(ray, active)
        hit = active & si.is_valid()
        bsdf = si.bsdf(ray)
        specular = ~mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)  # Mitsuba's Smooth: a non-delta lobe
        rough = hit & ~specular
        albedo[rough] = bsdf.eval_diffuse_reflectance(si, rough)
        normal[rough] = si.sh_frame.n
        follows = hit & specular & (crossed < MAX_INTERFACES)
        sample, _ = bsdf.sample(ctx, si, REFRACT_SAMPLE, mi.Point2f(0.5), follows)
        out = si.to_world(sample.wo)
        medium = si.target_medium(out)
        enters = follows & si.is_medium_transition() & (medium != None)  # noqa: E711 - Dr.Jit pointer
        sigma_s, sigma_t = medium_coefficients(medium, si.p, ray.wavelengths, enters)
        scatters = enters & dr.any(sigma_s > 0)
        albedo[scatters] = dr.select(sigma_t > 0, sigma_s / dr.maximum(sigma_t, 1e-30), 1.0)
        normal[scatters] = si.n * dr.sign(dr.dot(si.n, -ray.d))
        crossed += 1
        active = follows & ~scatters
        ray[active] = si.spawn_ray(out)
    return albedo, normal


def denoise(image: np.ndarray, albedo: np.ndarray | None = None, normal: np.ndarray | None = None) -> np.ndarray:
    """OIDN's HDR filter on ``image`` (H, W, 3, linear), guided by ``albedo`` and ``normal`` when given and
    of the image's size (a preview-resolution frame of the viewer is denoised without them)."""
    import pyoidn

    colour = np.ascontiguousarray(np.maximum(image, 0.0), dtype=np.float32)
    if albedo is None or normal is None or albedo.shape != colour.shape:
        return np.asarray(pyoidn.denoise(colour, hdr=True))
    return np.asarray(pyoidn.denoise(colour, np.ascontiguousarray(albedo, np.float32),
                                     np.ascontiguousarray(normal, np.float32), hdr=True))
