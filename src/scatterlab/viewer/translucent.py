"""The viewer's translucent-object mode: scattered-radiosity maps with material and BSSRDF-model pickers and a movable light.

The worker renders with :class:`~scatterlab.render.sss.maps.renderer.MapsRenderer`. Orbiting the
camera keeps the maps (view independence, paper III §3.2): the image stays converged and goes on
refining; moving the light or picking a material restarts them at interactive rates.
"""

from __future__ import annotations

import queue
import time
from dataclasses import dataclass, replace
from typing import ClassVar

from scatterlab.bssrdf.models import MODELS
from scatterlab.materials.measured import names as material_names
from scatterlab.render.scenes.translucent import TranslucentScene
from scatterlab.viewer.state import EditableState

RANGES = {
    "size_m": (0.002, 2.0, "m"), "light_azimuth_deg": (-360.0, 360.0, "°"), "light_elevation_deg": (-10.0, 89.0, "°"),
    "azimuth_deg": (-360.0, 360.0, "°"), "elevation_deg": (-30.0, 89.0, "°"), "distance": (0.8, 20.0),
}


@dataclass(frozen=True)
class TranslucentViewState(EditableState):
    """Material, object size, light direction and orbiting camera (distance in object sizes)."""

    material: str = "marble"
    size_m: float = 0.05
    light_azimuth_deg: float = 60.0
    light_elevation_deg: float = 45.0
    azimuth_deg: float = 0.0
    elevation_deg: float = 20.0
    distance: float = 3.2
    model: str = "directional"

    RANGES: ClassVar[dict[str, tuple]] = RANGES
    CHOICES: ClassVar[dict[str, tuple[str, ...]]] = {"material": tuple(material_names()), "model": tuple(MODELS)}
    DISTANCE: ClassVar[str] = "distance"

    @classmethod
    def from_scene(cls, scene: TranslucentScene) -> TranslucentViewState:
        return cls(scene.material, scene.size_m, scene.light.azimuth_deg, scene.light.elevation_deg,
                   scene.camera.azimuth_deg, scene.camera.elevation_deg, scene.camera.distance, scene.model)

    def apply(self, scene: TranslucentScene) -> TranslucentScene:
        return replace(scene, material=self.material, size_m=self.size_m, model=self.model,
                       light=replace(scene.light, azimuth_deg=self.light_azimuth_deg,
                                     elevation_deg=self.light_elevation_deg),
                       camera=replace(scene.camera, azimuth_deg=self.azimuth_deg, elevation_deg=self.elevation_deg,
                                      distance=self.distance))


def run(commands, frames, scene: dict, width: int, height: int, variant: str | None) -> None:
    """The worker loop (its own process): apply state changes, render a frame, send it."""
    from scatterlab.render.backend import mitsuba
    from scatterlab.render.scenes.description import from_dict
    from scatterlab.viewer.frames import jpeg, put_frame, send_snapshot

    try:
        mitsuba(variant)
        from scatterlab.render.sss.maps.renderer import MapsRenderer

        base = from_dict(TranslucentScene, scene)
        state = TranslucentViewState.from_scene(base)
        renderer = MapsRenderer(base, width=width, height=height)
    except Exception as exc:  # noqa: BLE001 - report to the server, which reports to the page
        frames.put(("error", f"the render worker could not start: {exc}"))
        return
    version, started, kept = 0, time.perf_counter(), "none"
    while True:
        try:
            while True:
                command = commands.get_nowait()
                if command[0] == "stop":
                    return
                if command[0] == "state":
                    new = TranslucentViewState.from_dict(command[1])
                    if new != state:
                        kept = renderer.update(new.apply(base))
                        state, version, started = new, version + 1, time.perf_counter()
                elif command[0] == "snapshot":
                    send_snapshot(frames, command[1], renderer, state.apply(base))
        except queue.Empty:
            pass
        except Exception as exc:  # noqa: BLE001 - keep serving; the page shows the message
            put_frame(frames, ("error", str(exc)))
            continue
        tick = time.perf_counter()
        image = renderer.render_pass()
        seconds = time.perf_counter() - tick
        h, w = image.shape[:2]
        stats = {"version": version, "spp": renderer.spp, "preview": False, "width": w, "height": h,
                 "samples_per_second": w * h / max(seconds, 1e-9), "elapsed_s": time.perf_counter() - started,
                 "map_frames": renderer.maps.frames, "kept": kept, "ms_per_frame": 1e3 * seconds}
        put_frame(frames, ("frame", stats, jpeg(image)))
