"""Frames of the scattered-radiosity-maps technique (paper III, Fig. 3), accumulated while only the camera moves.

One frame: (0) for a moving or deforming object, its new surface (the blob's marching cubes) and
its capture by the map views and the VPL rays; (1) light G-buffers — the main light's once per shape, the environment's directional
lights and the bounce lights (light reflected by the floor) drawn afresh; (2) N samples per band at every texel of the K maps; (3) B at the VPLs;
(4) the ``sss_maps`` composition with one sample per pixel. :meth:`MapsRenderer.update` keeps the
maps when only the camera moved (paper III §3.2: converged translucency with a free camera) and
restarts them when the object, the light or the material changed; nothing is precomputed per
mesh, so a deforming object (the blob) is simply re-captured every frame.

The image a fixed camera shows after F frames is the average of F compositions with jittered
pixel samples. The light through the object is composed from each frame's own map estimate, so
all F frames' samples weigh equally, plus — after a camera move at frame F₀ — the maps cached
until then with weight F₀/F: exactly B averaged over all F frames, with antialiasing.
"""

from __future__ import annotations

import time
from dataclasses import fields
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from scatterlab.errors import ScatterLabError
from scatterlab.render.progressive import ProgressiveRenderer
from scatterlab.render.scenes.translucent import (CAMERA_FIELDS, MOTION_FIELDS, TranslucentScene, light_geometry,
                                                  load_scene, object_mesh, sensor_dict)
from scatterlab.render.sss.reference.integrator import translucent_shapes
from scatterlab.render.sss.model import ModelEvaluator
from scatterlab.render.sss.sampling import RadiusSampler, sampling_sigma
from scatterlab.render.sss.maps.directions import halton_directions
from scatterlab.render.sss.maps.lights import (PointLightBuffer, bounce_lights, directional_light,
                                                  environment_lights, has_cavities)
from scatterlab.render.sss.maps.lookup import MapLookup
from scatterlab.render.sss.maps.options import MapsOptions
from scatterlab.render.sss.maps.radiosity import RadiosityMaps
from scatterlab.render.sss.maps.vpl import VirtualPointLights, VPLGather

#: The per-frame steps timed by :attr:`MapsRenderer.seconds`, in order.
STEPS = ("geometry", "light_gbuffers", "maps", "vpls", "composition")
#: The bounding sphere is this much larger than the bounding box's, so silhouettes stay inside every view.
BOUNDS_MARGIN = 1.02


class MapsRenderer(ProgressiveRenderer):
    """Render a :class:`TranslucentScene` with scattered-radiosity maps; ``run`` as :class:`ProgressiveRenderer`.

    One "sample per pixel" of the inherited interface is one frame.
    """

    def __init__(self, description: TranslucentScene, options: MapsOptions | None = None, *, width: int = 256,
                 height: int = 192, seed: int = 0) -> None:
        super().__init__(None, spp_per_pass=1, seed=seed)
        self.options = options or MapsOptions()
        self.width, self.height = int(width), int(height)
        self.seconds = dict.fromkeys(STEPS, 0.0)
        self.frames_rendered = 0
        self._timed_frames = 0
        self._build(description)

    # ---- scene changes

    def update(self, description: TranslucentScene) -> str:
        """Apply a changed description; returns what it kept: "maps" (only the camera moved), "scene" (the
        object moved or deformed: same Mitsuba scene, new maps) or "none" (rebuilt)."""
        changed = {f.name for f in fields(TranslucentScene)
                   if getattr(description, f.name) != getattr(self.description, f.name)}
        if not changed:
            return "maps"
        if changed <= set(CAMERA_FIELDS):
            self.description = description
            self.sensor = mi.load_dict(sensor_dict(description, self.width, self.height))
            self._camera_moved()
            return "maps"
        if changed <= set(CAMERA_FIELDS) | set(MOTION_FIELDS) and description.shape != "mesh":
            tick = time.perf_counter()
            self.description = description
            self.sensor = mi.load_dict(sensor_dict(description, self.width, self.height))
            self._move_object()
            self._step("geometry", tick)
            return "scene"
        self._build(description)
        return "none"

    def _build(self, description: TranslucentScene) -> None:
        self.description = description
        self.scene = load_scene(description, method="maps", width=self.width, height=self.height)
        self.sensor = self.scene.sensors()[0]
        shapes = translucent_shapes(self.scene)
        if len(shapes) != 1:
            raise ScatterLabError(f"the maps method renders one translucent object; the scene has {len(shapes)}")
        self.shape = shapes[0]
        material = self.shape.bsdf()
        if not material.field.constant:
            raise ScatterLabError("the maps method renders constant RGB media; a textured or spectral bssrdf "
                                  "material renders with sss_reference")
        self.medium = material.medium
        self.model = ModelEvaluator(material.medium, material.model).constant
        self.object_scene = mi.load_dict({"type": "scene", "object": self.shape})
        self._object_changed()

    def _move_object(self) -> None:
        """Pose the built-in solid at the new time in place (no kernel recompiles) and re-capture everything."""
        mesh = object_mesh(self.description)
        for scene, key in ((self.scene, "object"), (self.object_scene, "object")):
            params = mi.traverse(scene)
            params[f"{key}.vertex_positions"] = mi.Float(mesh.vertices.astype(np.float32).ravel())
            params[f"{key}.vertex_normals"] = mi.Float(mesh.normals.astype(np.float32).ravel())
            params[f"{key}.faces"] = mi.UInt32(mesh.faces.astype(np.uint32).ravel())
            params.update()
        self._object_changed()

    def _object_changed(self) -> None:
        """Light G-buffer, map views and VPLs of the object's current shape; the maps restart."""
        o = self.options
        box = self.shape.bbox()
        low, high = np.array(box.min, dtype=float), np.array(box.max, dtype=float)
        self.centre = (low + high) / 2
        self.bound = float(np.linalg.norm(high - low)) / 2 * BOUNDS_MARGIN
        extent = 2 * self.bound
        self.radius_sampler = RadiusSampler(sampling_sigma(self.medium, extent), extent)
        self.maps = RadiosityMaps(halton_directions(o.maps), self.centre, self.bound, o.map_resolution)
        self.maps.capture(self.object_scene, self.shape)
        self.lookup = MapLookup(self.maps, o.bias_texels, o.comb_texels)
        self.self_lookup = MapLookup(self.maps, o.bias_texels, o.comb_texels)
        self.main_light = self._main_light()
        # a convex object has no cavity layers: do not make every texel evaluate empty ones
        directions = np.array([view.towards for view in self.maps.views[:6]])
        concave = o.cavity_layers > 0 and has_cavities(self.object_scene, self.shape, directions, self.centre,
                                                       self.bound)
        self.cavity_layers = o.cavity_layers if concave else 0
        inside = self.description.light_inside and self.main_light is not None
        self.vpls = VirtualPointLights(self.object_scene, self.centre, self.bound, o.vpls,
                                       backlit_from=self.main_light.view.position if inside else None,
                                       scene=self.scene)
        self.gather = VPLGather(self.vpls, self.medium.eta, o.vpl_shadows, self.description.size_m)
        self.scene.integrator().attach(self.shape, self.medium.eta, self.lookup, self.gather)
        self._cached, self._cached_frames = dr.zeros(mi.Color3f, self.maps.size), 0
        self._restart_image()

    def _main_light(self) -> Any:
        main = light_geometry(self.description)
        if main is None:
            return None
        kind, where, strength = main
        resolution = self.options.light_resolution
        if kind == "directional":
            return directional_light(self.scene, self.shape, where, mi.Color3f(float(strength)), self.centre,
                                     self.bound, resolution)
        if kind == "point":
            return PointLightBuffer(self.scene, self.shape, where, mi.Color3f(float(strength)), resolution)
        raise ScatterLabError("the maps method lights the object with directional, point and environment "
                              f"lights, not {kind!r} lights")

    def _camera_moved(self) -> None:
        """Keep the maps: from now on the cached mean stands for the frames so far."""
        self._cached = self._filtered(self.maps.mean())
        self._cached_frames = self.maps.frames
        dr.eval(self._cached)
        self._restart_image()

    def _restart_image(self) -> None:
        self.reset()
        self._sums = None

    # ---- frames

    def _render(self) -> np.ndarray:
        o, frame_seed = self.options, self.seed * 1_000_003 + self.frames_rendered
        tick = time.perf_counter()
        lights = [] if self.main_light is None else [self.main_light]
        lights += environment_lights(self.scene, self.shape, o.environment_lights, frame_seed, self.centre,
                                     self.bound, o.light_resolution)
        lights += bounce_lights(self.scene, self.object_scene, self.shape, o.bounce_lights, frame_seed + 1,
                                self.centre, self.bound, o.light_resolution, self.medium.eta, self._radiosity_so_far,
                                self.cavity_layers)
        if not lights:
            raise ScatterLabError("the maps method needs a light that reaches the object")
        tick = self._step("light_gbuffers", tick)
        self.maps.update(lights, self.model, self.radius_sampler, o.samples, frame_seed)
        latest = self._filtered(self.maps.latest)
        self.lookup.bind(latest, self._cached)
        dr.eval(latest)
        tick = self._step("maps", tick)
        if self.vpls.count:
            b_first, b_second, _ = self.lookup.radiosity(self.vpls.positions, self.vpls.normals, mi.Bool(True))
            self.gather.bind(b_first, b_second)
        tick = self._step("vpls", tick)
        image = np.asarray(mi.render(self.scene, sensor=self.sensor, spp=1, seed=frame_seed), dtype=np.float32)
        self._step("composition", tick)
        self.frames_rendered += 1
        self._timed_frames += 1
        return image

    def _radiosity_so_far(self, p: Any, n: Any, active: Any) -> Any:
        """B at surface points from the maps' mean over the frames so far (light the object sends to itself)."""
        mean = self.maps.mean()
        self.self_lookup.bind(mean, mean)
        return self.self_lookup.radiosity(p, n, active)[0]

    def _step(self, name: str, tick: float) -> float:
        dr.sync_thread()
        now = time.perf_counter()
        self.seconds[name] += now - tick
        return now

    def _filtered(self, values: Any) -> Any:
        o = self.options
        return self.maps.filtered(values, o.filter_radius, o.bias_texels * self.lookup.texel)

    def _accumulate(self, image: np.ndarray) -> np.ndarray:
        """Fold a frame (direct | through-object with this frame's maps | with the cached maps) into the image."""
        self.passes += 1
        self.spp += 1
        parts = image[..., :3], image[..., 3:6], image[..., 6:9]
        self._sums = list(parts) if self._sums is None else [s + p for s, p in zip(self._sums, parts)]
        direct, own, cached = self._sums
        m, f0 = self.passes, self._cached_frames
        self._mean = direct / m + (own + cached * (f0 / m)) / (f0 + m)
        return self._mean

    # ---- what it holds

    def radiosity_maps(self) -> np.ndarray:
        """(K, res, res, 3) mean scattered radiosity B (W/m²) of every texel; 0 where a map misses the object."""
        return self.maps.as_images(self.maps.mean())

    def ms_per_frame(self) -> dict[str, float]:
        """Mean milliseconds per frame of each step of :data:`STEPS`, and ``total``."""
        frames = max(self._timed_frames, 1)
        steps = {name: 1e3 * seconds / frames for name, seconds in self.seconds.items()}
        return {**steps, "total": sum(steps.values())}

    def reset_timings(self) -> None:
        """Forget the step timings (e.g. after the first, compiling frame)."""
        self.seconds = dict.fromkeys(STEPS, 0.0)
        self._timed_frames = 0
