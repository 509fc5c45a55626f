"""Baselines for stable ray tracing: supersampling (fixed or jittered), supersampling + TAA,
and Martin et al. 2002 reprojection — measured in the same framework (paper IV §6)."""

from __future__ import annotations


import numpy as np

from scatterlab.stable_rt.cache import slots
from scatterlab.geometry.camera import PinholeCamera
from scatterlab.stable_rt.blinn_phong import Glossy, Materials, MaterialTable, material_table
from scatterlab.stable_rt.pipeline import RigidMotion, add_time, phase_clock, reconstruct
from scatterlab.stable_rt.rays import FAR_M, occluded_before, trace
from scatterlab.stable_rt.shading import BACKGROUND, Light, one_bounce, shade


def pixel_points(scene, camera: PinholeCamera, motion: RigidMotion | None = None,
                 previous_matrices: np.ndarray | None = None) -> np.ndarray:
    """World points seen through every pixel centre, (H·W, 3); misses lie far along the ray.

    With ``motion`` and the previous frame's object-to-world matrices, each point is moved
    back to where its object held it then — the motion vectors temporal reprojection needs.
    """
    xy = camera.pixel_centres()
    eye = np.broadcast_to(np.asarray(camera.eye, np.float64), (len(xy), 3))
    directions = camera.directions(xy)
    hit, _, points, _, addresses = trace(scene, eye, directions, shapes=True)
    points = np.where(hit[:, None], points, eye + directions * FAR_M)
    if motion is None or previous_matrices is None:
        return points
    ids = np.where(hit, motion.ids(addresses), 0)
    return motion.to_world(motion.to_object(points, ids), ids, matrices=previous_matrices)


def sample_pattern(spp: int) -> np.ndarray:
    """spp fixed positions in the unit pixel, (spp, 2): the centres of an n × n grid when spp is a
    square, else the Hammersley set (i + ½)/spp, Φ₂(i) — evenly spread for any count (32 included)."""
    n = int(round(np.sqrt(spp)))
    if n * n == spp:
        return (np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2) + 0.5) / n
    return np.array([[(i + 0.5) / spp, halton(i, 2)] for i in range(spp)])


def supersample(scene, camera: PinholeCamera, light: Light, materials: MaterialTable | Materials | Glossy = Glossy(), *,
                spp: int = 1, jitter: bool = True, rng: np.random.Generator | None = None,
                offsets: np.ndarray | None = None, indirect: bool = False, timings: dict | None = None) -> np.ndarray:
    """The baseline: spp camera rays per pixel on a fixed pattern (:func:`sample_pattern`), each
    jittered within its stratum when ``jitter``, reconstructed with SRT's filter.

    ``offsets`` (spp, 2) in [0, 1)² overrides the pattern (the same for every pixel), e.g.
    a per-frame Halton jitter for temporal antialiasing. ``indirect`` adds a fresh one-bounce estimate
    per sample (:func:`~scatterlab.stable_rt.shading.one_bounce`, directions from ``rng``: a generator that
    advances gives new noise each frame, a fresh fixed one the same noise, as a reference video wants).
    ``timings`` (ms) receives the phases "shading" (camera rays, shadow rays, shading) and
    "reconstruction", as in paper IV Table 1.
    """
    rng = rng or np.random.default_rng(0)
    width, height = camera.width, camera.height
    grid = sample_pattern(spp)
    if offsets is not None:
        grid, jitter = np.asarray(offsets, np.float64).reshape(-1, 2), False
    tick = phase_clock()
    ys, xs = np.mgrid[0:height, 0:width]
    base = np.stack([xs.ravel(), ys.ravel()], 1).astype(np.float64)
    offsets = np.repeat(grid[None], len(base), 0)
    if jitter:
        offsets = offsets + rng.uniform(-0.5, 0.5, offsets.shape) / np.sqrt(len(grid))
    xy = (base[:, None, :] + offsets).reshape(-1, 2)
    eye = np.asarray(camera.eye, np.float64)
    table = material_table(scene, materials)
    hit, _, points, normals, shapes = trace(scene, np.broadcast_to(eye, (len(xy), 3)), camera.directions(xy), shapes=True)
    colours = np.broadcast_to(BACKGROUND, (len(xy), 3)).copy()
    index = table.index(shapes[hit])
    points, normals = np.compress(hit, points, axis=0), np.compress(hit, normals, axis=0)  # (faster than points[hit])
    colours[hit] = shade(scene, points, normals, index, eye, light, table)
    if indirect:  # one pair of numbers per sample, drawn for all of them: a fixed generator gives fixed noise
        colours[hit] += one_bounce(scene, points, normals, index, eye, light, table, rng.random((len(xy), 2))[hit])
    shaded = phase_clock()
    image, _ = reconstruct(xy, colours, width, height)
    add_time(timings, "shading", tick, shaded)
    add_time(timings, "reconstruction", shaded)
    return image


def halton(index: int, base: int) -> float:
    """The radical inverse of ``index`` in ``base`` (Halton sequence)."""
    result, f = 0.0, 1.0
    while index > 0:
        f /= base
        result += f * (index % base)
        index //= base
    return result


class TemporalAntialiasing:
    """Supersampling + TAA: spp stratified samples per pixel, all shifted each frame by the
    frame's Halton (2, 3) point within their stratum, blended over time with colour clamping
    (paper IV §6: α = 0.1, "full temporal antialiasing by including sample jittering")."""

    def __init__(self, scene, light: Light, materials: MaterialTable | Materials | Glossy = Glossy(), *, spp: int = 1,
                 alpha: float = 0.1, motion: RigidMotion | None = None, clamp: str = "variance",
                 history: str = "bilinear", indirect: bool = False, seed: int = 0) -> None:
        from scatterlab.stable_rt.temporal import TemporalIntegrator

        self.scene, self.light, self.spp = scene, light, spp
        self.table = material_table(scene, materials)
        self.indirect, self.rng = indirect, np.random.default_rng(seed)
        self.integrate = TemporalIntegrator(alpha, clamp, history)
        self.motion = motion  # when objects move: whoever moves them updates this
        self.previous = None if motion is None else motion.matrices.copy()
        self.index = 0

    def offsets(self) -> np.ndarray:
        """This frame's sample positions in the pixel, (spp, 2)."""
        pattern = sample_pattern(self.spp)
        cell = 1.0 / np.sqrt(self.spp)
        shift = (np.array([halton(self.index, 2), halton(self.index, 3)]) - 0.5) * cell
        return np.clip(pattern + shift, 0.0, np.nextafter(1.0, 0.0))

    def frame(self, camera: PinholeCamera, *, timings: dict | None = None) -> np.ndarray:
        self.index += 1
        current = supersample(self.scene, camera, self.light, self.table, offsets=self.offsets(), indirect=self.indirect,
                              rng=self.rng, timings=timings)
        tick = phase_clock()
        history_at = pixel_points(self.scene, camera, self.motion, self.previous)
        if self.motion is not None:
            self.previous = self.motion.matrices.copy()
        out = self.integrate(current, camera, history_at)
        add_time(timings, "temporal", tick)
        return out


class MartinReprojection:
    """Martin, Reinhard, Shirley, Parker & Thompson 2002 ("Temporally coherent interactive ray
    tracing"): one cached point per pixel, reprojected with the closest one winning, holes and
    occluded points re-traced through the pixel centre, re-shaded, then a 3-frame box filter."""

    def __init__(self, scene, light: Light, materials: MaterialTable | Materials | Glossy = Glossy(), *,
                 movable: tuple[str, ...] = (), indirect: bool = False, seed: int = 0) -> None:
        self.scene, self.light = scene, light
        self.table = material_table(scene, materials)
        self.indirect, self.rng = indirect, np.random.default_rng(seed)
        self.motion = RigidMotion(scene, movable)
        self.local_points = np.zeros((0, 3))
        self.ids = np.zeros(0, dtype=np.int64)
        self.recent: list[np.ndarray] = []

    def frame(self, camera: PinholeCamera, *, transforms: dict | None = None) -> np.ndarray:
        self.motion.set(transforms or {})
        width, height = camera.width, camera.height
        eye = np.asarray(camera.eye, np.float64)
        points = self.motion.to_world(self.local_points, self.ids)
        xy = camera.project(points)
        inside, pixel, _ = slots(xy, width, height)
        order = np.lexsort((np.linalg.norm(points - eye, axis=1), pixel))  # closest first within each pixel
        order = order[inside[order]]
        first = np.ones(len(order), dtype=bool)
        first[1:] = pixel[order][1:] != pixel[order][:-1]
        kept = order[first]
        kept = kept[~occluded_before(self.scene, np.broadcast_to(eye, (len(kept), 3)), points[kept])] if len(kept) else kept
        covered = np.zeros(width * height, dtype=bool)
        covered[pixel[kept]] = True
        ys, xs = np.divmod(np.nonzero(~covered)[0], width)
        holes = np.stack([xs + 0.5, ys + 0.5], axis=1).astype(np.float64)
        eyes = np.broadcast_to(eye, (len(holes), 3))
        directions = camera.directions(holes) if len(holes) else np.zeros((0, 3))
        hit, _, hole_points, _, addresses = trace(self.scene, eyes, directions, shapes=True) if len(holes) else (
            np.zeros(0, bool), None, np.zeros((0, 3)), None, np.zeros(0, np.int64))
        hole_points = np.where(hit[:, None], hole_points, eyes + directions * FAR_M)
        hole_ids = np.where(hit, self.motion.ids(addresses), 0)
        # shade every pixel's point (normals re-fetched along the camera ray)
        all_points = np.concatenate([points[kept], hole_points])
        all_ids = np.concatenate([self.ids[kept], hole_ids])
        all_xy = np.concatenate([xy[kept], holes])
        rays = all_points - eye
        surface_hit, _, surface, normals, shapes = trace(self.scene, np.broadcast_to(eye, all_points.shape),
                                                         rays / np.linalg.norm(rays, axis=1, keepdims=True), shapes=True)
        colours = np.broadcast_to(BACKGROUND, all_points.shape).copy()
        hit_points, hit_normals = surface[surface_hit], normals[surface_hit]
        index = self.table.index(shapes[surface_hit])
        colours[surface_hit] = shade(self.scene, hit_points, hit_normals, index, eye, self.light, self.table)
        if self.indirect:
            colours[surface_hit] += one_bounce(self.scene, hit_points, hit_normals, index, eye, self.light, self.table,
                                               self.rng.random((len(hit_points), 2)))
        image = np.broadcast_to(BACKGROUND, (height * width, 3)).copy()
        _, flat, _ = slots(all_xy, width, height)
        image[flat] = colours
        self.local_points, self.ids = self.motion.to_object(all_points, all_ids), all_ids
        self.recent = (self.recent + [image.reshape(height, width, 3)])[-3:]
        return np.mean(self.recent, axis=0)
