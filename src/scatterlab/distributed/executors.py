"""Executors run render tasks and yield results as they finish: in this process, or on Ray workers.

An executor's ``results(tasks, stop)`` yields ``(task, result)`` with ``result`` the worker's dict
(image, spp, seconds, worker) or the exception that failed the task; it stops scheduling once
``stop.requested`` (Ctrl-C) is set and yields no partial result. Both paths run the same
:class:`~scatterlab.distributed.worker.SceneWorker`, so the same seeds give the same images, bit
for bit, whatever the worker count or threads per worker (tested; the tasks' box pixel filter
is what makes that hold, see :class:`~scatterlab.distributed.tasks.RenderTask`).
"""

from __future__ import annotations

import os
from typing import Iterator, Protocol, Sequence

from scatterlab.distributed.tasks import RenderTask
from scatterlab.distributed.worker import MIN_THREADS
from scatterlab.errors import ScatterLabError
from scatterlab.render.progressive import StopRequest

#: Executor names for the CLI's ``--executor``.
EXECUTORS = ("ray", "serial")


class Executor(Protocol):
    engine: str
    workers: int
    retried: int

    def results(self, tasks: Sequence[RenderTask],
                stop: StopRequest) -> Iterator[tuple[RenderTask, dict | Exception]]: ...

    def close(self) -> None: ...


class SerialExecutor:
    """Today's path: one in-process worker, tasks in order."""

    engine = "serial"
    workers = 1
    retried = 0

    def __init__(self, variant: str | None = None, threads: int | None = None) -> None:
        from scatterlab.distributed.worker import SceneWorker

        self.worker = SceneWorker(variant, threads)

    def results(self, tasks: Sequence[RenderTask], stop: StopRequest) -> Iterator[tuple[RenderTask, dict | Exception]]:
        for task in tasks:
            if stop.requested:
                return
            try:
                result = self.worker.run(task)
            except ScatterLabError as exc:
                yield task, exc
                continue
            except KeyboardInterrupt:  # Ctrl-C before the render's first pass finished
                stop.requested = True
                return
            if result["spp"] < task.spp:  # Ctrl-C inside the render: a partial image is not a result
                stop.requested = True
                return
            yield task, result

    def close(self) -> None:
        pass


def make_executor(name: str = "ray", *, workers: int | None = None, address: str | None = None,
                  variant: str | None = None, threads: int | None = None,
                  gpus_per_worker: float | None = None) -> Executor:
    """``serial``, or ``ray``: a local cluster of ``workers`` (default: the cores) unless ``address`` or
    ``RAY_ADDRESS`` names one to join; ``threads`` Dr.Jit threads per worker (default: the serial
    worker and a joined cluster's use all their machine's cores, local Ray workers share them)."""
    if threads is not None and threads < MIN_THREADS:
        raise ScatterLabError(f"threads per worker must be ≥ {MIN_THREADS} (Dr.Jit's one-thread pool hangs loading "
                              f"an environment map), got {threads}")
    if name == "serial":
        if address or (workers not in (None, 1)):
            raise ScatterLabError("--workers and --address need --executor ray")
        return SerialExecutor(variant, threads)
    if name != "ray":
        raise ScatterLabError(f"unknown executor {name!r}; choose from {', '.join(EXECUTORS)}")
    if workers is not None and workers < 1:
        raise ScatterLabError(f"--workers must be ≥ 1, got {workers}")
    from scatterlab.distributed.ray_executor import RayExecutor

    return RayExecutor(workers=workers, address=address or os.environ.get("RAY_ADDRESS") or None, variant=variant,
                       threads=threads, gpus_per_worker=gpus_per_worker)
