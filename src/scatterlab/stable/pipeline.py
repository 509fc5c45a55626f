"""Stable ray tracing frame by frame on Mitsuba ray casts (paper IV §4).

Phases of :meth:`StableRayTracer.frame`, each its own step:

1. reprojection of the cached points through the current camera into the sub-pixel
   bitmasks (:func:`scatterlab.stable.cache.reproject`);
2. analysis: density-driven additions and removals (:func:`~scatterlab.stable.cache.analyse`);
3. verification: a ray from the camera to every cached point marks it occluded or not;
   new samples are traced through their screen positions; a pixel whose last sample is
   occluded reuses the occluder's hit point;
4. shading of the visible points (glossy Blinn–Phong under a point light with a shadow ray);
5. reconstruction with a 3 × 3 truncated Gaussian over the irregular samples.

Cached points are stored in object space with a transform id (:class:`RigidMotion`), so
they follow rigidly moving shapes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from scatterlab.stable.cache import SUBPIXELS, analyse, reproject, slots
from scatterlab.stable.camera import PinholeCamera

BACKGROUND = np.array([0.05, 0.05, 0.06])
FAR_M = 1e4  # camera rays that miss the scene are cached as points this far along the ray
FILTER_SIGMA_PX = 0.5


@dataclass(frozen=True)
class Light:
    position: tuple[float, float, float]
    intensity: float = 10.0


@dataclass(frozen=True)
class Glossy:
    """Blinn–Phong: diffuse albedo and a normalised specular lobe. ``texture`` (optional)
    maps world points (N, 3) to a diffuse multiplier (N,), e.g. printed text on a plane."""

    diffuse: float = 0.5
    specular: float = 0.4
    exponent: float = 60.0
    texture: object = None

    def albedo(self, points: np.ndarray) -> np.ndarray:
        return self.diffuse * (self.texture(points) if self.texture is not None else np.ones(len(points)))


def add_time(timings: dict | None, phase: str, since: float, until: float | None = None) -> None:
    """Add the milliseconds from ``since`` to ``until`` (default now; ``time.perf_counter`` seconds) to
    ``timings[phase]``; nothing when ``timings`` is None."""
    if timings is not None:
        timings[phase] = timings.get(phase, 0.0) + ((time.perf_counter() if until is None else until) - since) * 1e3


def trace(scene, origins: np.ndarray, directions: np.ndarray, *, shapes: bool = False):
    """Closest hits: (hit mask, distance, position, normal[, shape address]) as numpy arrays."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    import drjit as dr

    o, d = np.asarray(origins, np.float32), np.asarray(directions, np.float32)
    si = scene.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
    valid, address = si.is_valid(), dr.reinterpret_array(mi.UInt32, si.shape)
    dr.eval(valid, si.t, si.p, si.sh_frame.n, address)  # one launch for every output (else one per field)
    result = (np.asarray(valid, dtype=bool), np.asarray(si.t, np.float64), np.asarray(si.p, np.float64).T,
              np.asarray(si.sh_frame.n, np.float64).T)
    return result + (np.asarray(address, dtype=np.int64),) if shapes else result


class RigidMotion:
    """Transform ids of a scene's shapes and their current object-to-world matrices.

    Id 0 is the static world; ``movable[k − 1]`` has id k. Cached samples keep object-space
    positions and their id, so they follow their object when its transform changes.
    """

    def __init__(self, scene, movable: tuple[str, ...] = ()) -> None:
        from scatterlab.render.backend import mitsuba

        mi = mitsuba()
        import drjit as dr

        self.scene, self.movable = scene, tuple(movable)
        shapes = {s.id(): s for s in scene.shapes()}
        missing = [n for n in self.movable if n not in shapes]
        if missing:
            from scatterlab.errors import ScatterLabError

            raise ScatterLabError(f"no shape named {', '.join(missing)} in the scene")
        self._address = np.array([int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(shapes[n]))[0]) for n in self.movable],
                                 dtype=np.int64)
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
        ids = np.zeros(len(addresses), dtype=np.int64)
        for k, address in enumerate(self._address, start=1):
            ids[addresses == address] = k
        return ids

    def to_world(self, points: np.ndarray, ids: np.ndarray, *, vectors: bool = False,
                 matrices: np.ndarray | None = None) -> np.ndarray:
        """World positions of object-space points (with the current matrices, or earlier ``matrices``)."""
        m = (self.matrices if matrices is None else matrices)[ids]
        out = np.einsum("nij,nj->ni", m[:, :3, :3], points)
        return out if vectors else out + m[:, :3, 3]

    def to_object(self, points: np.ndarray, ids: np.ndarray, *, vectors: bool = False) -> np.ndarray:
        inverse = np.linalg.inv(self.matrices)[ids]
        out = np.einsum("nij,nj->ni", inverse[:, :3, :3], points)
        return out if vectors else out + inverse[:, :3, 3]


def occluded_before(scene, origins: np.ndarray, targets: np.ndarray, *, relative_epsilon: float = 1e-3) -> np.ndarray:
    """True where something lies between each origin and its target (shadow / verification rays)."""
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    delta = np.asarray(targets, np.float64) - np.asarray(origins, np.float64)
    distance = np.linalg.norm(delta, axis=1)
    d = delta / np.maximum(distance, 1e-30)[:, None]
    ray = mi.Ray3f(mi.Point3f(*np.asarray(origins, np.float32).T), mi.Vector3f(*d.astype(np.float32).T))
    ray.maxt = mi.Float((distance * (1 - relative_epsilon)).astype(np.float32))  # (the 3rd constructor argument is time)
    return np.asarray(scene.ray_test(ray), dtype=bool)


def shade(scene, points: np.ndarray, normals: np.ndarray, eye: np.ndarray, light: Light, material: Glossy) -> np.ndarray:
    """Outgoing radiance towards ``eye`` (one point, or one per point), grey, with a shadow ray per point."""
    to_light = np.asarray(light.position)[None, :] - points
    r2 = np.sum(to_light**2, axis=1)
    l = to_light / np.sqrt(r2)[:, None]
    v = np.broadcast_to(eye, points.shape) - points  # one eye, or one viewer per point (bounces)
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    n = normals * np.sign(np.sum(normals * v, axis=1))[:, None]  # face the viewer
    cos_l = np.maximum(np.sum(n * l, axis=1), 0.0)
    h = l + v
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    spec = material.specular * (material.exponent + 8) / (8 * np.pi) * np.maximum(np.sum(n * h, axis=1), 0) ** material.exponent
    offset = points + n * 1e-4
    visible = ~occluded_before(scene, offset, np.broadcast_to(light.position, points.shape)) if len(points) else np.zeros(0, bool)
    radiance = (material.albedo(points) / np.pi + spec) * light.intensity * cos_l / r2 * visible
    return np.repeat(radiance[:, None], 3, axis=1)


def reconstruct(screen_xy: np.ndarray, colours: np.ndarray, width: int, height: int, *, sigma: float = FILTER_SIGMA_PX):
    """3 × 3 truncated Gaussian over irregular samples; returns (image, weight sum per pixel)."""
    xy = np.asarray(screen_xy, np.float64)
    px, py = np.floor(xy[:, 0]).astype(np.int64), np.floor(xy[:, 1]).astype(np.int64)
    image = np.zeros((height * width, 3))
    weight = np.zeros(height * width)
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            tx, ty = px + ox, py + oy
            ok = (tx >= 0) & (tx < width) & (ty >= 0) & (ty < height)
            dx, dy = xy[ok, 0] - (tx[ok] + 0.5), xy[ok, 1] - (ty[ok] + 0.5)
            w = np.exp(-(dx * dx + dy * dy) / (2 * sigma * sigma))
            target = ty[ok] * width + tx[ok]
            weight += np.bincount(target, weights=w, minlength=height * width)
            for c in range(3):
                image[:, c] += np.bincount(target, weights=w * colours[ok, c], minlength=height * width)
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
    """Carries the sample cache from frame to frame: object-space points and normals with their
    transform id, whether they are background (a missed ray, cached far along it so it
    reprojects by direction) and their occlusion. ``movable`` names the shapes that the
    frames may move (``frame(…, transforms={name: 4×4})``)."""

    def __init__(self, scene, light: Light, material: Glossy = Glossy(), *, d_target: float = 1.0,
                 d_tolerance: float = 1.0, seed: int = 0, movable: tuple[str, ...] = (),
                 indirect_alpha: float | None = None) -> None:
        self.scene, self.light, self.material = scene, light, material
        self.d_target, self.d_tolerance = d_target, d_tolerance
        self.indirect_alpha = indirect_alpha
        self.rng = np.random.default_rng(seed)
        self.motion = RigidMotion(scene, movable)
        self.indirect = np.zeros((0, 3))
        self.local_points = np.zeros((0, 3))
        self.local_normals = np.zeros((0, 3))
        self.ids = np.zeros(0, dtype=np.int64)
        self.background = np.zeros(0, dtype=bool)
        self.occluded = np.zeros(0, dtype=bool)
        #: Where each pixel's content was in the previous frame, (H·W, 2), from its samples' motion
        #: (None before the second frame): the motion vectors temporal integration follows.
        self.previous_xy: np.ndarray | None = None
        self._last: tuple[PinholeCamera, np.ndarray] | None = None  # last frame's camera and object matrices

    @property
    def points(self) -> np.ndarray:
        """The cached points in world space, as the objects are placed now."""
        return self.motion.to_world(self.local_points, self.ids)

    def _indirect(self, points: np.ndarray, normals: np.ndarray, surface: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """One-bounce diffuse indirect light per stable sample, averaged over frames (EMA α).

        A cosine-weighted ray from each visible point; the point it hits is lit directly by
        the light (diffuse part, shadow ray). With cosine sampling the estimate of the
        reflected indirect radiance is albedo(x) · L(hit) (the thesis' Sponza application).
        """
        estimate = np.zeros_like(points)
        idx = np.nonzero(surface)[0]
        if len(idx):
            n = normals[idx] / np.linalg.norm(normals[idx], axis=1, keepdims=True)
            u1, u2 = self.rng.random(len(idx)), self.rng.random(len(idx))
            r, phi = np.sqrt(u1), 2 * np.pi * u2
            local = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1 - u1))], axis=1)
            t1 = np.cross(n, np.where(np.abs(n[:, :1]) > 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]]))
            t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
            t2 = np.cross(n, t1)
            directions = local[:, :1] * t1 + local[:, 1:2] * t2 + local[:, 2:] * n
            hit, _, hit_points, hit_normals = trace(self.scene, points[idx] + n * 1e-4, directions)
            bounce = np.zeros((len(idx), 3))
            if hit.any():
                diffuse_only = Glossy(self.material.diffuse, 0.0, 1.0, self.material.texture)
                bounce[hit] = shade(self.scene, hit_points[hit], hit_normals[hit], points[idx][hit], self.light, diffuse_only)
            estimate[idx] = self.material.albedo(points[idx])[:, None] * bounce
        fresh = np.isnan(previous[:, 0])
        return np.where(fresh[:, None], estimate, (1 - self.indirect_alpha) * np.nan_to_num(previous)
                        + self.indirect_alpha * estimate)

    def _verify(self, camera: PinholeCamera, cached_points: np.ndarray, added_xy: np.ndarray) -> dict:
        """One ray launch for the whole verification phase: eye-to-point rays for the cached
        samples (a hit before the point means occluded, and is the occluder reused when a
        pixel has nothing visible left), camera rays through the new samples' positions."""
        from scatterlab.render.backend import mitsuba

        mi = mitsuba()
        import drjit as dr

        eye = np.asarray(camera.eye, np.float64)
        delta = cached_points - eye
        distance = np.linalg.norm(delta, axis=1)
        new_directions = camera.directions(added_xy) if len(added_xy) else np.zeros((0, 3))
        directions = np.concatenate([delta / np.maximum(distance, 1e-30)[:, None], new_directions])
        maxt = np.concatenate([distance * (1 - 1e-3), np.full(len(added_xy), np.inf)])
        n_cached = len(cached_points)
        if not len(directions):
            empty = np.zeros((0, 3))
            return {"occluded": np.zeros(0, bool), "occluder_points": empty, "occluder_normals": empty,
                    "occluder_ids": np.zeros(0, np.int64), "new_points": empty, "new_normals": empty,
                    "new_background": np.zeros(0, bool), "new_ids": np.zeros(0, np.int64)}
        ray = mi.Ray3f(mi.Point3f(*np.broadcast_to(eye, directions.shape).astype(np.float32).T),
                       mi.Vector3f(*directions.astype(np.float32).T))
        ray.maxt = mi.Float(np.minimum(maxt, 3.4e38).astype(np.float32))
        si = self.scene.ray_intersect(ray)
        valid = si.is_valid()
        dr.eval(valid, si.p, si.sh_frame.n, si.shape)  # one launch for every output
        hit = np.asarray(valid, dtype=bool)
        p, n = np.asarray(si.p, np.float64).T, np.asarray(si.sh_frame.n, np.float64).T
        ids = np.where(hit, self.motion.ids(np.asarray(dr.reinterpret_array(mi.UInt32, si.shape), np.int64)), 0)
        new_hit = hit[n_cached:]
        far = eye + new_directions * FAR_M
        return {"occluded": hit[:n_cached], "occluder_points": p[:n_cached], "occluder_normals": n[:n_cached],
                "occluder_ids": ids[:n_cached], "new_points": np.where(new_hit[:, None], p[n_cached:], far),
                "new_normals": n[n_cached:], "new_background": ~new_hit, "new_ids": ids[n_cached:]}

    def _previous_positions(self, camera: PinholeCamera, points: np.ndarray, ids: np.ndarray,
                            xy: np.ndarray) -> np.ndarray | None:
        """Per pixel, its centre moved back by the longest motion vector of the samples it reconstructs
        (paper IV §4.4: motion vectors in the shading cache, the longest one picked during reconstruction);
        pixels without samples keep their centre."""
        last, self._last = self._last, (camera, self.motion.matrices.copy())
        if last is None:
            return None
        previous_camera, matrices = last
        local = self.motion.to_object(points, ids)
        motion = xy - previous_camera.project(self.motion.to_world(local, ids, matrices=matrices))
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

        tick = time.perf_counter()  # 1. reprojection
        world_points = self.points
        xy = camera.project(world_points)
        rep = reproject(xy, self.occluded, width, height)
        timings["reprojection"] = time.perf_counter() - tick

        tick = time.perf_counter()  # 2. analysis
        analysis = analyse(rep.masks, self.d_target, self.d_tolerance, self.rng)
        removed = np.isin(rep.pixel * SUBPIXELS + rep.subpixel, analysis.removed_pixel * SUBPIXELS + analysis.removed_subpixel)
        cached, pixel_of = rep.kept[~removed], rep.pixel[~removed]
        timings["analysis"] = time.perf_counter() - tick

        tick = time.perf_counter()  # 3. verification
        ids, background = self.ids[cached], self.background[cached]
        points = world_points[cached]
        normals = self.motion.to_world(self.local_normals[cached], ids, vectors=True)
        cached_xy = xy[cached]
        hits = self._verify(camera, points, analysis.added)
        occluded = hits["occluded"]
        new_points, new_normals, new_background, new_ids = (hits[k] for k in ("new_points", "new_normals",
                                                                                 "new_background", "new_ids"))
        covered = np.union1d(pixel_of[~occluded], analysis.added_pixel)
        reuse = occluded & ~np.isin(pixel_of, covered)  # all of the pixel's samples are occluded
        reuse_points, reuse_normals = hits["occluder_points"][reuse], hits["occluder_normals"][reuse]
        reuse_ids, reuse_background = hits["occluder_ids"][reuse], np.zeros(int(reuse.sum()), dtype=bool)
        timings["verification"] = time.perf_counter() - tick

        # the samples of this frame: visible cached ones, new ones, reused occluders
        visible = ~occluded
        frame_points = np.concatenate([points[visible], new_points, reuse_points])
        frame_normals = np.concatenate([normals[visible], new_normals, reuse_normals])
        frame_background = np.concatenate([background[visible], new_background, reuse_background])
        frame_xy = np.concatenate([cached_xy[visible], analysis.added, cached_xy[reuse]])

        tick = time.perf_counter()  # 4. shading
        colours = np.broadcast_to(BACKGROUND, frame_points.shape).copy()
        surface = ~frame_background
        colours[surface] = shade(self.scene, frame_points[surface], frame_normals[surface], eye, self.light, self.material)
        previous = np.concatenate([self.indirect[cached][visible], np.full((len(new_points) + len(reuse_points), 3), np.nan)])
        frame_indirect = previous
        if self.indirect_alpha is not None:
            frame_indirect = self._indirect(frame_points, frame_normals, surface, previous)
            colours[surface] += frame_indirect[surface]
        timings["shading"] = time.perf_counter() - tick

        tick = time.perf_counter()  # 5. reconstruction
        image, _ = reconstruct(frame_xy, colours, width, height)
        frame_ids = np.concatenate([ids[visible], new_ids, reuse_ids])
        self.previous_xy = self._previous_positions(camera, frame_points, frame_ids, frame_xy)
        timings["reconstruction"] = time.perf_counter() - tick

        # next frame's cache: every cached point (occluded ones stay, marked), the new ones, reused occluders
        all_ids = np.concatenate([ids, new_ids, reuse_ids])
        self.local_points = self.motion.to_object(np.concatenate([points, new_points, reuse_points]), all_ids)
        self.local_normals = self.motion.to_object(np.concatenate([normals, new_normals, reuse_normals]), all_ids,
                                                   vectors=True)
        self.ids = all_ids
        self.background = np.concatenate([background, new_background, reuse_background])
        kept_indirect = self.indirect[cached].copy()
        kept_indirect[visible] = frame_indirect[:int(visible.sum())]
        self.indirect = np.concatenate([kept_indirect, frame_indirect[int(visible.sum()):]])
        self.occluded = np.concatenate([occluded, np.zeros(len(new_points) + len(reuse_points), dtype=bool)])
        stats = FrameStats(len(frame_xy), len(analysis.added), int(removed.sum()), int(occluded.sum()),
                           {k: v * 1e3 for k, v in timings.items()})
        return image, stats
