"""Stable ray tracing frame by frame on Mitsuba ray casts (paper IV §4).

Phases of :meth:`StableRayTracer.frame`, each its own step:

1. reprojection of the cached points through the current camera into the sub-pixel
   bitmasks (:func:`scatterlab.stable_rt.cache.reproject`);
2. analysis: density-driven additions and removals (:func:`~scatterlab.stable_rt.cache.analyse`);
3. verification: a ray from the camera to every cached point marks it occluded or not;
   new samples are traced through their screen positions; a pixel whose last sample is
   occluded reuses the occluder's hit point;
4. shading of the visible points, each with its shape's material (:mod:`scatterlab.stable_rt.shading`),
   optionally with one-bounce indirect light averaged per sample;
5. reconstruction with a 3 × 3 truncated Gaussian over the irregular samples.

Cached points are stored in object space with their shape's address, whose transform id
(:class:`RigidMotion`) makes them follow rigidly moving shapes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from scatterlab.stable_rt.cache import SUBPIXELS, analyse, reproject, slots
from scatterlab.geometry.camera import PinholeCamera
from scatterlab.stable_rt.blinn_phong import Glossy, Materials, MaterialTable, material_table
from scatterlab.stable_rt.rays import FAR_M, index_of, shape_addresses
from scatterlab.stable_rt.shading import BACKGROUND, Light, one_bounce, shade

FILTER_SIGMA_PX = 0.5
FIXED_POINT = float(1 << 32)  # the reconstruction's sums: 32.32 fixed point


def phase_clock() -> float:
    """``time.perf_counter()`` once the thread's Dr.Jit kernels have finished (``dr.sync_thread()``), so
    a phase's time holds its kernels even where they run asynchronously (CUDA)."""
    import drjit as dr

    dr.sync_thread()
    return time.perf_counter()


def add_time(timings: dict | None, phase: str, since: float, until: float | None = None) -> None:
    """Add the milliseconds from ``since`` to ``until`` (default now; :func:`phase_clock` seconds) to
    ``timings[phase]``; nothing when ``timings`` is None."""
    if timings is not None:
        timings[phase] = timings.get(phase, 0.0) + ((phase_clock() if until is None else until) - since) * 1e3


class RigidMotion:
    """Transform ids of a scene's shapes and their current object-to-world matrices.

    Id 0 is the static world; ``movable[k − 1]`` has id k. Cached samples keep object-space
    positions and their id, so they follow their object when its transform changes.
    """

    def __init__(self, scene, movable: tuple[str, ...] = ()) -> None:
        from scatterlab.render.backend import mitsuba

        mi = mitsuba()
        self.scene, self.movable = scene, tuple(movable)
        self._address = shape_addresses(scene, self.movable)
        self.matrices = np.repeat(np.eye(4)[None], len(self.movable) + 1, axis=0)
        params = mi.traverse(scene)
        for k, name in enumerate(self.movable, start=1):
            self.matrices[k] = np.asarray(params[f"{name}.to_world"].matrix, np.float64).reshape(4, 4)

    def set(self, transforms: dict[str, np.ndarray]) -> None:
        """Move the named shapes (4 × 4 object-to-world matrices) in the scene and here."""
        if not transforms:
            return
        from scatterlab.render.backend import mitsuba

        mi = mitsuba()
        params = mi.traverse(self.scene)
        for name, matrix in transforms.items():
            k = self.movable.index(name) + 1
            self.matrices[k] = np.asarray(matrix, np.float64)
            params[f"{name}.to_world"] = mi.ScalarTransform4f(self.matrices[k].tolist())
        params.update()

    def ids(self, addresses: np.ndarray) -> np.ndarray:
        """Transform id of each hit shape address (0 for static shapes and misses)."""
        return index_of(addresses, self._address)

    def to_world(self, points: np.ndarray, ids: np.ndarray, *, vectors: bool = False,
                 matrices: np.ndarray | None = None) -> np.ndarray:
        """World positions (or directions) of object-space points (with the current matrices, or earlier ``matrices``)."""
        return _transform(self.matrices if matrices is None else matrices, points, ids, vectors)

    def to_object(self, points: np.ndarray, ids: np.ndarray, *, vectors: bool = False,
                  matrices: np.ndarray | None = None) -> np.ndarray:
        """Object-space positions (or directions) of world points: the inverse of :meth:`to_world`."""
        return _transform(np.linalg.inv(self.matrices if matrices is None else matrices), points, ids, vectors)


def _transform(matrices: np.ndarray, points: np.ndarray, ids: np.ndarray, vectors: bool) -> np.ndarray:
    """Each point by its id's 4 × 4 matrix, one matrix product per id (most points are on the static
    world, whose identity is skipped; with nothing to apply, ``points`` is returned as it is)."""
    out = points  # the input itself while no matrix applies: callers only read the result
    for k, m in enumerate(matrices):
        chosen = ids == k
        if np.array_equal(m, np.eye(4)) or not chosen.any():
            continue
        out = np.array(out, np.float64) if out is points else out
        out[chosen] = points[chosen] @ m[:3, :3].T + (0.0 if vectors else m[:3, 3])
    return out


def reconstruct(screen_xy: np.ndarray, colours: np.ndarray, width: int, height: int, *, sigma: float = FILTER_SIGMA_PX):
    """3 × 3 truncated Gaussian over irregular samples, each weighted equally (paper IV §4.5); returns
    (image, weight sum per pixel). One Dr.Jit kernel of scatter-adds (atomics on CUDA), not numpy.

    The sums are accumulated in 32.32 fixed point (UInt64): integer atomics add up the same in any
    order, so a frame is bit-for-bit reproducible (float atomics are not), as the stable static view
    needs. ``colours`` are radiances, ≥ 0.
    """
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    import drjit as dr

    xy = np.asarray(screen_xy, np.float32).reshape(-1, 2)
    if not len(xy):  # (Dr.Jit has no empty kernels)
        return np.broadcast_to(BACKGROUND, (height, width, 3)).copy(), np.zeros((height, width))
    x, y = mi.Float(xy[:, 0]), mi.Float(xy[:, 1])
    rgb = [mi.Float(c) for c in np.maximum(np.asarray(colours, np.float32), 0).T]
    finite = dr.isfinite(x) & dr.isfinite(y)
    px, py = mi.Int32(dr.floor(dr.select(finite, x, -2.0))), mi.Int32(dr.floor(dr.select(finite, y, -2.0)))
    weight = dr.zeros(mi.UInt64, width * height)
    image = [dr.zeros(mi.UInt64, width * height) for _ in range(3)]
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            tx, ty = px + ox, py + oy
            inside = finite & (tx >= 0) & (tx < width) & (ty >= 0) & (ty < height)
            dx, dy = x - (mi.Float(tx) + 0.5), y - (mi.Float(ty) + 0.5)
            w = dr.exp(-(dx * dx + dy * dy) / (2 * sigma * sigma))
            target = mi.UInt32(dr.select(inside, ty * width + tx, 0))
            dr.scatter_reduce(dr.ReduceOp.Add, weight, mi.UInt64(w * FIXED_POINT), target, active=inside)
            for channel, value in zip(image, rgb):
                dr.scatter_reduce(dr.ReduceOp.Add, channel, mi.UInt64(w * value * FIXED_POINT), target, active=inside)
    dr.eval(weight, *image)
    weight = np.asarray(weight, np.float64) / FIXED_POINT
    image = np.stack([np.asarray(channel, np.float64) for channel in image], axis=1) / FIXED_POINT
    image = np.where(weight[:, None] > 0, image / np.maximum(weight, 1e-30)[:, None], BACKGROUND)
    return image.reshape(height, width, 3), weight.reshape(height, width)


@dataclass
class FrameStats:
    samples: int
    added: int
    removed: int
    occluded: int
    phases_ms: dict = field(default_factory=dict)


class StableRayTracer:
    """Carries the sample cache from frame to frame: object-space points and normals with the
    address of their shape (from which come their transform id and their material), whether they
    are background (a missed ray, cached far along it so it reprojects by direction) and their
    occlusion. ``movable`` names the shapes that the frames may move (``frame(…, transforms={name:
    4×4})``); ``materials`` gives each shape its material (one :class:`Glossy` for all, or
    :class:`Materials`); ``indirect_alpha`` adds one-bounce diffuse indirect light, averaged per
    stable sample with that EMA weight (paper IV §6.1: 0.1)."""

    def __init__(self, scene, light: Light, materials: MaterialTable | Materials | Glossy = Glossy(), *, d_target: float = 1.0,
                 d_tolerance: float = 1.0, seed: int = 0, movable: tuple[str, ...] = (),
                 indirect_alpha: float | None = None) -> None:
        self.scene, self.light = scene, light
        self.table = material_table(scene, materials)
        self.d_target, self.d_tolerance = d_target, d_tolerance
        self.indirect_alpha = indirect_alpha
        self.rng = np.random.default_rng(seed)
        self.motion = RigidMotion(scene, movable)
        self.indirect = np.zeros((0, 3))
        self.local_points = np.zeros((0, 3), np.float32)  # float32 as Mitsuba's hits: half the memory traffic
        self.local_normals = np.zeros((0, 3), np.float32)
        self.shapes = np.zeros(0, dtype=np.int64)
        self.background = np.zeros(0, dtype=bool)
        self.occluded = np.zeros(0, dtype=bool)
        self._last: tuple[PinholeCamera, np.ndarray] | None = None  # last frame's camera and object matrices
        self._motion: tuple | None = None  # this frame's samples and the last frame's camera: previous_xy's input

    @property
    def ids(self) -> np.ndarray:
        """The cached samples' transform ids."""
        return self.motion.ids(self.shapes)

    @property
    def points(self) -> np.ndarray:
        """The cached points in world space, as the objects are placed now."""
        return self.motion.to_world(self.local_points, self.ids)

    def _indirect(self, points: np.ndarray, normals: np.ndarray, index: np.ndarray, eye: np.ndarray,
                  previous: np.ndarray) -> np.ndarray:
        """This frame's one-bounce estimate (:func:`~scatterlab.stable_rt.shading.one_bounce`) per surface
        sample, blended into the sample's running average: the exponential moving average with
        weight α of paper IV §6.1 (Nehab et al. 2007); new samples (NaN history) start from theirs."""
        estimate = one_bounce(self.scene, points, normals, index, eye, self.light, self.table,
                              self.rng.random((len(points), 2)))
        fresh = np.isnan(previous[:, 0])
        return np.where(fresh[:, None], estimate, (1 - self.indirect_alpha) * np.nan_to_num(previous)
                        + self.indirect_alpha * estimate)

    def _verify(self, camera: PinholeCamera, cached_points: np.ndarray, added_xy: np.ndarray) -> dict:
        """One ray launch for the whole verification phase: eye-to-point rays for the cached
        samples (a hit before the point means occluded, and is the occluder reused when a
        pixel has nothing visible left), camera rays through the new samples' positions.
        The rays are built in the kernel from their targets, and only the hits come back."""
        from scatterlab.render.backend import mitsuba

        mi = mitsuba()
        import drjit as dr

        eye = np.asarray(camera.eye, np.float64)
        n_cached, n_new = len(cached_points), len(added_xy)
        new_directions = camera.directions(added_xy) if n_new else np.zeros((0, 3))
        far = eye + new_directions * FAR_M
        count = n_cached + n_new
        p, n = np.zeros((count, 3), np.float32), np.zeros((count, 3), np.float32)
        shapes, hit = np.zeros(count, np.int64), np.zeros(count, bool)
        if count:
            targets = np.concatenate([cached_points, far]).astype(np.float32)
            origin = mi.Point3f(*(dr.opaque(mi.Float, float(c)) for c in eye))  # opaque: a new eye does not recompile
            delta = mi.Point3f(*targets.T) - origin
            distance = dr.norm(delta)
            ray = mi.Ray3f(origin, delta / distance)
            cached = dr.arange(mi.UInt32, count) < dr.opaque(mi.UInt32, n_cached)  # (a literal count would recompile)
            ray.maxt = dr.select(cached, distance * (1 - 1e-3), dr.largest(mi.Float))
            si = self.scene.ray_intersect(ray)
            valid, address = si.is_valid(), dr.reinterpret_array(mi.UInt32, si.shape)
            dr.eval(valid, si.p, si.sh_frame.n, address)  # trace once, for every output
            index = dr.compress(valid)  # then copy back the hits only
            found = [dr.gather(type(v), v, index) for v in (si.p, si.sh_frame.n)]
            address = dr.gather(mi.UInt32, address, index)
            dr.eval(*found, address)
            at = np.asarray(index, np.int64)
            hit[at] = True
            p[at], n[at] = (np.asarray(v, np.float32).T for v in found)
            shapes[at] = np.asarray(address, np.int64)
        new_hit = hit[n_cached:]
        return {"occluded": hit[:n_cached], "occluder_points": p[:n_cached], "occluder_normals": n[:n_cached],
                "occluder_shapes": shapes[:n_cached], "new_points": np.where(new_hit[:, None], p[n_cached:], far),
                "new_normals": n[n_cached:], "new_background": ~new_hit, "new_shapes": shapes[n_cached:]}

    @property
    def previous_xy(self) -> np.ndarray | None:
        """Where each pixel's content was in the previous frame, (H·W, 2), from its samples' motion (None
        before the second frame): the motion vectors temporal integration follows. Computed when asked,
        so that SRT without temporal integration does not pay for it (paper IV §4.4: motion vectors in the
        shading cache, the longest of a pixel's samples picked); pixels without samples keep their centre."""
        if self._motion is None:
            return None
        camera, points, shapes, xy, matrices, (previous_camera, previous_matrices) = self._motion
        ids = self.motion.ids(shapes)
        local = self.motion.to_object(points, ids, matrices=matrices)
        motion = xy - previous_camera.project(self.motion.to_world(local, ids, matrices=previous_matrices))
        length = np.where(np.isfinite(motion).all(axis=1), np.hypot(*motion.T), -1.0)
        inside, pixel, _ = slots(xy, camera.width, camera.height)
        order = np.lexsort((length, pixel))
        order = order[inside[order] & (length[order] >= 0)]
        last_of_pixel = np.ones(len(order), dtype=bool)
        last_of_pixel[:-1] = pixel[order][1:] != pixel[order][:-1]
        longest = order[last_of_pixel]
        previous = camera.pixel_centres()
        previous[pixel[longest]] -= motion[longest]
        return previous

    def frame(self, camera: PinholeCamera, *, transforms: dict | None = None,
              light: Light | None = None) -> tuple[np.ndarray, FrameStats]:
        """Render one frame; ``transforms`` moves movable shapes first, ``light`` replaces the light."""
        width, height = camera.width, camera.height
        eye = np.asarray(camera.eye, np.float64)
        self.motion.set(transforms or {})
        self.light = light or self.light
        timings = {}

        tick = phase_clock()  # 1. reprojection
        xy = camera.project(self.points)
        rep = reproject(xy, self.occluded, width, height)
        add_time(timings, "reprojection", tick)

        tick = phase_clock()  # 2. analysis
        analysis = analyse(rep.masks, self.d_target, self.d_tolerance, self.rng)
        removed_slot = np.zeros(width * height * SUBPIXELS, dtype=bool)  # lookup tables, not sorting (np.isin)
        removed_slot[analysis.removed_pixel * SUBPIXELS + analysis.removed_subpixel] = True
        removed = removed_slot[rep.pixel * SUBPIXELS + rep.subpixel]
        cached, pixel_of = rep.kept[~removed], rep.pixel[~removed]
        add_time(timings, "analysis", tick)

        tick = phase_clock()  # 3. verification
        shapes, background = self.shapes[cached], self.background[cached]
        ids = self.motion.ids(shapes)
        # (np.take and np.compress gather rows several times faster than fancy indexing)
        local_points, local_normals = np.take(self.local_points, cached, axis=0), np.take(self.local_normals, cached, axis=0)
        points = self.motion.to_world(local_points, ids)  # (no copy for the static world)
        cached_xy = np.take(xy, cached, axis=0)
        hits = self._verify(camera, points, analysis.added)
        occluded = hits["occluded"]
        new_points, new_normals, new_background, new_shapes = (hits[k] for k in ("new_points", "new_normals",
                                                                                    "new_background", "new_shapes"))
        covered = np.zeros(width * height, dtype=bool)
        covered[pixel_of[~occluded]] = covered[analysis.added_pixel] = True
        reuse = occluded & ~covered[pixel_of]  # all of the pixel's samples are occluded
        reuse_points, reuse_normals = (np.compress(reuse, hits[k], axis=0) for k in ("occluder_points", "occluder_normals"))
        reuse_shapes, reuse_background = hits["occluder_shapes"][reuse], np.zeros(int(reuse.sum()), dtype=bool)
        add_time(timings, "verification", tick)

        # the samples of this frame: visible cached ones, new ones, reused occluders
        visible = ~occluded
        normals = self.motion.to_world(np.compress(visible, local_normals, axis=0), ids[visible], vectors=True)
        frame_points = np.concatenate([np.compress(visible, points, axis=0), new_points, reuse_points], dtype=np.float64)
        frame_normals = np.concatenate([normals, new_normals, reuse_normals], dtype=np.float64)
        frame_background = np.concatenate([background[visible], new_background, reuse_background])
        frame_shapes = np.concatenate([shapes[visible], new_shapes, reuse_shapes])
        frame_xy = np.concatenate([np.compress(visible, cached_xy, axis=0), analysis.added,
                                   np.compress(reuse, cached_xy, axis=0)])

        tick = phase_clock()  # 4. shading
        colours = np.broadcast_to(BACKGROUND, frame_points.shape).copy()
        surface = ~frame_background
        index = self.table.index(frame_shapes[surface])
        colours[surface] = shade(self.scene, np.compress(surface, frame_points, axis=0),
                                 np.compress(surface, frame_normals, axis=0), index, eye, self.light, self.table)
        if self.indirect_alpha is not None:
            frame_indirect = np.concatenate([self.indirect[cached][visible],
                                             np.full((len(new_points) + len(reuse_points), 3), np.nan)])
            frame_indirect[surface] = self._indirect(frame_points[surface], frame_normals[surface], index, eye,
                                                     frame_indirect[surface])
            colours[surface] += frame_indirect[surface]
        add_time(timings, "shading", tick)

        tick = phase_clock()  # 5. reconstruction
        image, _ = reconstruct(frame_xy, colours, width, height)
        last, self._last = self._last, (camera, self.motion.matrices.copy())
        self._motion = None if last is None else (camera, frame_points, frame_shapes, frame_xy, self._last[1], last)
        add_time(timings, "reconstruction", tick)

        # next frame's cache: every cached point (occluded ones stay, marked), the new ones, reused occluders
        # (the cached ones keep their object-space coordinates; only the new ones are transformed)
        fresh_shapes = np.concatenate([new_shapes, reuse_shapes])
        fresh_ids = self.motion.ids(fresh_shapes)
        self.local_points = np.concatenate([local_points, self.motion.to_object(
            np.concatenate([new_points, reuse_points]), fresh_ids)], dtype=np.float32)
        self.local_normals = np.concatenate([local_normals, self.motion.to_object(
            np.concatenate([new_normals, reuse_normals]), fresh_ids, vectors=True)], dtype=np.float32)
        self.shapes = np.concatenate([shapes, fresh_shapes])
        self.background = np.concatenate([background, new_background, reuse_background])
        if self.indirect_alpha is not None:  # each sample's running average of its indirect light
            kept_indirect = self.indirect[cached].copy()
            kept_indirect[visible] = frame_indirect[:int(visible.sum())]
            self.indirect = np.concatenate([kept_indirect, frame_indirect[int(visible.sum()):]])
        self.occluded = np.concatenate([occluded, np.zeros(len(new_points) + len(reuse_points), dtype=bool)])
        stats = FrameStats(len(frame_xy), len(analysis.added), int(removed.sum()), int(occluded.sum()),
                           timings)
        return image, stats
