"""The render worker: its own process (spawned), Mitsuba imported there only.

It loads the scene once at full and at preview resolution and then only updates media
and camera through ``mi.traverse`` — the compiled kernels are reused for every change.
While the camera moves it renders cheap preview passes; when still, it accumulates the
full-resolution image progressively. Commands arrive on ``commands``; frames (JPEG bytes
plus statistics) leave on ``frames``, dropping frames the server has not taken yet.
"""

from __future__ import annotations

import io
import multiprocessing as mp
import queue
import time
from typing import Any

PREVIEW_HOLD_S = 0.3  # keep previewing this long after the last camera change
SAMPLES_PER_PASS = 120_000  # ≈ 0.1 s on 2 CPU cores: frequent frames, little per-pass overhead


def passes_for(width: int, height: int) -> int:
    """Samples per pixel per pass so that one pass holds about SAMPLES_PER_PASS samples."""
    return max(1, SAMPLES_PER_PASS // (width * height))


def start(scene: dict, width: int, height: int, *, variant: str | None = None, preview_factor: int = 4,
          spp_per_pass: int | None = None, integrator: str | None = None,
          translucent: bool = False) -> tuple[Any, Any, Any]:
    """Spawn the worker (the juice glass's, or with ``translucent`` the radiosity maps');
    returns (process, commands queue, frames queue)."""
    context = mp.get_context("spawn")
    commands, frames = context.Queue(), context.Queue(maxsize=3)
    if translucent:
        from scatterlab.viewer import translucent as mode

        target, args = mode.run, (commands, frames, scene, width, height, variant)
    else:
        target, args = run, (commands, frames, scene, width, height, variant, preview_factor, spp_per_pass, integrator)
    process = context.Process(target=target, args=args, daemon=True, name="scatterlab-render-worker")
    process.start()
    return process, commands, frames


def jpeg(image) -> bytes:
    """Linear working-space image → sRGB JPEG bytes (quality 90) for the page."""
    import imageio.v3 as iio

    from scatterlab.render.io import to_srgb8

    buffer = io.BytesIO()
    iio.imwrite(buffer, to_srgb8(image), extension=".jpg", quality=90)
    return buffer.getvalue()


def send_snapshot(frames, request: int, renderer: Any, description: Any) -> None:
    """The current accumulation (one pass first if there is none yet) for a snapshot request."""
    image = renderer.image if renderer.passes else renderer.render_pass().copy()
    frames.put(("snapshot", request, image, description, renderer.spp))


def put_frame(frames, item) -> None:
    try:
        frames.put_nowait(item)
    except queue.Full:  # the page is behind: this frame is superseded by the next one
        pass


def run(commands, frames, scene: dict, width: int, height: int, variant: str | None, preview_factor: int,
        spp_per_pass: int | None, integrator: str | None = None) -> None:
    from scatterlab.render.progressive import ProgressiveRenderer
    from scatterlab.render.scenes.description import from_dict
    from scatterlab.render.scenes.juice_glass import (
        JuiceGlassScene,
        load_scene,
        scene_optics,
        update_camera,
        update_glass_absorption,
        update_juice,
    )
    from scatterlab.viewer.state import ViewState

    sizes = {"full": (width, height), "preview": (max(8, width // preview_factor), max(6, height // preview_factor))}
    try:
        base = from_dict(JuiceGlassScene, scene)
        state = ViewState.from_scene(base)
        chosen = {"integrator": integrator} if integrator else {}
        scenes = {k: load_scene(base, width=w, height=h, variant=variant, **chosen) for k, (w, h) in sizes.items()}
    except Exception as exc:  # noqa: BLE001 - report to the server, which reports to the page
        frames.put(("error", f"the render worker could not start: {exc}"))
        return
    # a preview pass takes as many samples per pixel as a full pass, on 1/factor² of the pixels
    per_pass = spp_per_pass or passes_for(width, height)
    renderers = {k: ProgressiveRenderer(s, spp_per_pass=per_pass) for k, s in scenes.items()}
    version, last_move, started = 0, 0.0, time.perf_counter()

    def apply(new: ViewState, old: ViewState) -> None:
        description = new.apply(base)
        optics = scene_optics(description)
        for s in scenes.values():
            if (new.concentration, new.storage_days, new.soluble_solids) != (old.concentration, old.storage_days, old.soluble_solids):
                update_juice(s, optics.juice)
            if new.glass_absorption_scale != old.glass_absorption_scale:
                update_glass_absorption(s, optics.glass_sigma_a_per_m)
            if (new.azimuth_deg, new.elevation_deg, new.distance_m) != (old.azimuth_deg, old.elevation_deg, old.distance_m):
                update_camera(s, description.camera)
        for r in renderers.values():
            r.reset()

    while True:
        try:
            while True:
                command = commands.get_nowait()
                kind = command[0]
                if kind == "stop":
                    return
                if kind == "state":
                    new = ViewState(**command[1])
                    if new != state:
                        apply(new, state)
                        state, version, started = new, version + 1, time.perf_counter()
                    if command[2]:
                        last_move = time.perf_counter()
                elif kind == "snapshot":
                    send_snapshot(frames, command[1], renderers["full"], state.apply(base))
        except queue.Empty:
            pass
        except Exception as exc:  # noqa: BLE001 - keep serving; the page shows the message
            put_frame(frames, ("error", str(exc)))
            continue
        moving = time.perf_counter() - last_move < PREVIEW_HOLD_S
        key = "preview" if moving else "full"
        renderer = renderers[key]
        if moving:
            renderer.reset()
        tick = time.perf_counter()
        image = renderer.render_pass()
        seconds = time.perf_counter() - tick
        h, w = image.shape[:2]
        stats = {"version": version, "spp": renderer.spp, "preview": moving, "width": w, "height": h,
                 "samples_per_second": w * h * renderer.spp_per_pass / max(seconds, 1e-9),
                 "elapsed_s": time.perf_counter() - started}
        put_frame(frames, ("frame", stats, jpeg(image)))
