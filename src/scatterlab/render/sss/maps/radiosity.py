"""Scattered-radiosity maps (step 2 of paper III, Fig. 3): B(xₒ) per texel of K orthographic views.

B(xₒ) = π ∫_A ∫ S_d(xᵢ, ωᵢ; xₒ) L_i F_t(ωᵢ) cos θᵢ dωᵢ dAᵢ (paper III, Eq. 4) is estimated per
texel with N samples per colour band from p_c(r, α) = σtr,c e^{−σtr,c r}/(2π) (Eq. 11–12;
truncated to the object's diameter, :class:`~scatterlab.render.sss.sampling.RadiusSampler`),
each looked up in every light's G-buffer (Eq. 9, :mod:`~scatterlab.render.sss.maps.lights`). The paper uses a band's
samples for that band only; here every sample counts for all three bands, weighted by the
balance heuristic (Veach 1997) — the same 3N samples, never worse, and still no colour shift,
because each band keeps its own N samples near its own scale.

The maps hold running sums; :meth:`RadiosityMaps.update` adds one frame and returns that frame's
estimate alone (the composition uses it so that a fixed camera averages frames uniformly).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.render.sss.model import Profile
from scatterlab.render.sss.sampling import RadiusSampler, fresnel_transmittance, seeded_rng
from scatterlab.render.sss.maps.views import OrthographicView, capture, rays_from


def scattered_radiosity(xo: Any, no: Any, lights: list, model: Profile, radius: RadiusSampler,
                        samples_per_band: int, rng: Any) -> Any:
    """B_N(xₒ) of Eq. 9 with 3N samples (N per band, balance heuristic), summed over ``lights``."""
    total = mi.Spectrum(0.0)
    j = mi.UInt32(0)
    count = 3 * int(samples_per_band)
    return _radiosity_loop(xo, no, lights, model, radius, rng, total, j, count) / count


@dr.syntax
def _radiosity_loop(xo: Any, no: Any, lights: list, model: Profile, radius: RadiusSampler, rng: Any,
                    total: Any, j: Any, count: int) -> Any:
    while j < count:
        channel = j % 3
        r = radius.sample(channel, rng.next_float32())
        alpha = dr.two_pi * rng.next_float32()
        total += _light_samples(xo, no, lights, model, r, alpha, radius.planar_density(r))
        j += 1
    return total


def _light_samples(xo: Any, no: Any, lights: list, model: Profile, r: Any, alpha: Any, density: Any) -> Any:
    """Σ over lights of π S_d F_t(ωᵢ) scale / p(r, α) for one radial sample."""
    total = mi.Spectrum(0.0)
    for light in lights:
        xi, ni, wi, scale, valid = light.incidence(xo, no, r, alpha)
        cos_in = dr.dot(ni, wi)
        valid &= (cos_in > 0) & (density > 0)
        value = model(xi, ni, wi, xo, no) * (dr.pi * fresnel_transmittance(cos_in, model.eta)) * scale
        value /= dr.select(valid, density, 1.0)
        total += dr.select(valid & dr.all(dr.isfinite(value)), value, 0.0)
    return total


class RadiosityMaps:
    """K orthographic views of the object with a running sum of B per texel (all maps in one array).

    Texel t of map k has index k·res² + t. ``capture`` (re)casts the views — after the object
    moved or deformed — and clears the sums; ``update`` adds one frame of estimates.
    """

    def __init__(self, directions: np.ndarray, centre: np.ndarray, radius: float, resolution: int) -> None:
        self.views = [OrthographicView(d, centre, radius, resolution) for d in directions]
        self.resolution = int(resolution)
        self.size = len(self.views) * self.resolution**2
        self.frames = 0
        self.sum = self.latest = self.positions = self.normals = self.depth = self.valid = None
        self._texels = None

    def capture(self, object_scene: Any, shape: Any) -> None:
        """Ray-cast every map's view of the object (position, normal, depth) and clear the sums."""
        origins, directions = zip(*(view.ray_arrays() for view in self.views))
        seen = capture(object_scene, rays_from(np.concatenate(origins), np.concatenate(directions)), shape)
        self.positions, self.normals, self.depth, self.valid = seen.positions, seen.normals, seen.depth, seen.valid
        self._texels = dr.compress(self.valid)
        self.sum = dr.zeros(mi.Color3f, self.size)
        self.latest = dr.zeros(mi.Color3f, self.size)
        self.frames = 0

    def update(self, lights: list, model: Profile, radius: RadiusSampler, samples_per_band: int,
               seed: int) -> None:
        """One frame: N samples per band at every texel; seeds from the texel, map and frame (paper III §3.2)."""
        texels = self._texels
        xo = dr.gather(mi.Point3f, self.positions, texels)
        no = dr.gather(mi.Normal3f, self.normals, texels)
        value = scattered_radiosity(xo, no, lights, model, radius, samples_per_band, seeded_rng(texels, seed))
        latest = dr.zeros(mi.Color3f, self.size)
        dr.scatter(latest, value, texels)
        self.latest = latest
        self.sum = self.sum + latest
        self.frames += 1
        dr.eval(self.latest, self.sum)

    def mean(self) -> Any:
        """B per texel averaged over the frames so far (0 before the first)."""
        return self.sum / max(self.frames, 1)

    def as_images(self, values: Any) -> np.ndarray:
        """(K, res, res, 3) numpy view of per-texel values (for filtering, tests and pictures)."""
        n = self.resolution
        return np.array(values, dtype=np.float32).reshape(3, -1).T.reshape(len(self.views), n, n, 3)

    def filtered(self, values: Any, radius_texels: int, bias_m: float) -> Any:
        """A depth-aware box filter (the paper's cheap mipmap smoothing, without mixing surfaces).

        Each texel averages the valid texels within ``radius_texels`` whose depth differs from its
        own by less than ``bias_m`` per texel of offset; invalid texels stay 0.
        """
        if radius_texels <= 0:
            return values
        n, k = self.resolution, len(self.views)
        image = self.as_images(values)
        depth = np.array(self.depth, dtype=np.float32).reshape(k, n, n)
        valid = np.array(self.valid).reshape(k, n, n)
        depth_padded = np.pad(np.where(valid, depth, np.inf), ((0, 0), (radius_texels,) * 2, (radius_texels,) * 2),
                              constant_values=np.inf)
        image_padded = np.pad(image, ((0, 0), (radius_texels,) * 2, (radius_texels,) * 2, (0, 0)))
        total = np.zeros_like(image)
        weight = np.zeros(depth.shape, dtype=np.float32)
        for dy in range(-radius_texels, radius_texels + 1):
            for dx in range(-radius_texels, radius_texels + 1):
                window = (slice(None), slice(radius_texels + dy, radius_texels + dy + n),
                          slice(radius_texels + dx, radius_texels + dx + n))
                close = np.abs(depth_padded[window] - depth) < bias_m * (1 + max(abs(dx), abs(dy)))
                total += np.where(close[..., None], image_padded[window], 0.0)
                weight += close
        result = np.where(valid[..., None], total / np.maximum(weight, 1)[..., None], 0.0)
        return mi.Color3f(*result.reshape(-1, 3).T.astype(np.float32))
