"""A long-lived scene worker: sets the Mitsuba variant once, keeps each loaded scene, and between tasks
only updates the media that changed — so its kernels compile once per scene structure.

The same class runs in-process (the serial executor) and as a Ray actor; it holds no Ray code.
An image must not depend on which tasks a worker ran before — whatever the worker count, the
same seeds give the same images — which :class:`~scatterlab.render.scenes.registry.SceneCache`
guarantees, for every scene kind.
"""

from __future__ import annotations

import os
import socket
import time
from typing import Any

from scatterlab.distributed.tasks import RenderTask
from scatterlab.render.scenes.registry import SceneCache


#: Fewest Dr.Jit threads a worker may be given: with a one-thread pool, Mitsuba 3.9 / Dr.Jit 1.5 hang
#: loading an environment map (measured: ``dr.set_thread_count(1)``, then an ``envmap`` never returns).
MIN_THREADS = 2


class SceneWorker:
    """Renders :class:`RenderTask` s. ``threads`` caps Dr.Jit's CPU threads (None: all cores)."""

    def __init__(self, variant: str | None = None, threads: int | None = None, *, count_kernels: bool = False) -> None:
        import drjit as dr

        from scatterlab.render.backend import mitsuba

        self.mi = mitsuba(variant)
        if threads is not None:
            dr.set_thread_count(max(MIN_THREADS, int(threads)))
        self._scenes = SceneCache()
        self.count_kernels = count_kernels  # Dr.Jit's kernel history (for benchmarks: it keeps every kernel's IR)
        self._kernels: set = set()
        dr.set_flag(dr.JitFlag.KernelHistory, count_kernels)

    @property
    def scenes_loaded(self) -> int:
        return self._scenes.loaded

    def identity(self) -> dict:
        """Where this worker runs (for the manifest, and for tests that kill it)."""
        return {"worker": f"{socket.gethostname()}:{os.getpid()}", "pid": os.getpid(),
                "variant": self.mi.variant(), "scenes_loaded": self.scenes_loaded}

    def run(self, task: RenderTask | dict) -> dict:
        """Render the task; returns the image (float32, H×W×3) and how it went."""
        from scatterlab.render.progressive import ProgressiveRenderer

        task = RenderTask.from_json(task) if isinstance(task, dict) else task
        start = time.perf_counter()
        scene = self._scene(task)
        result = ProgressiveRenderer(scene, spp_per_pass=task.spp_per_pass, seed=task.seed).run(spp=task.spp,
                                                                                               progress=False)
        out = {"key": task.key, "image": result.image, "spp": result.spp, "seconds": time.perf_counter() - start,
               **self.identity()}
        if self.count_kernels:
            out["kernels_built"] = self._new_kernels()
        return out

    def _new_kernels(self) -> int:
        """Distinct generated kernels (not memsets or reductions) this worker launched for the first time."""
        import drjit as dr

        hashes = {k["hash"] for k in dr.kernel_history() if k.get("type") == dr.KernelType.JIT}
        new = hashes - self._kernels
        self._kernels |= hashes
        return len(new)

    def _scene(self, task: RenderTask) -> Any:
        """The task's loaded scene: one per structure of its kind, updated in place (the kernels compile once)."""
        return self._scenes.scene(task.description(), width=task.width, height=task.height, **task.options)
