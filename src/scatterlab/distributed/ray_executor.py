"""Render tasks on Ray actors: one long-lived :class:`SceneWorker` per actor (variant set once, scenes kept).

Mitsuba objects neither pickle nor survive threads, so each actor builds its scenes from the
tasks' plain descriptions (as Mitsuba's maintainers advise: one process per worker). The driver
hands each idle actor one task at a time. A task whose actor dies (killed, out of memory, a lost
node) goes back to the front of the queue for the next idle actor — usually another one; Ray
restarts the dead actor — up to ``MAX_ATTEMPTS`` times. Ctrl-C stops scheduling and kills the
actors; what was in flight is dropped, never stored half-done.
"""

from __future__ import annotations

import collections
import os
from typing import Any, Iterator, Sequence

from scatterlab.distributed.tasks import RenderTask
from scatterlab.distributed.worker import MIN_THREADS
from scatterlab.errors import ScatterLabError
from scatterlab.extras import import_extra
from scatterlab.render.progressive import StopRequest

#: Tries per task when actors die under it.
MAX_ATTEMPTS = 3
#: Restarts Ray grants each actor.
MAX_RESTARTS = 4
#: How often (s) the driver looks for Ctrl-C while it waits for results.
POLL_S = 0.25


class RayExecutor:
    engine = "ray"

    def __init__(self, *, workers: int | None = None, address: str | None = None, variant: str | None = None,
                 threads: int | None = None, gpus_per_worker: float | None = None) -> None:
        ray = import_extra("ray", "ray")

        from scatterlab.distributed.worker import SceneWorker
        from scatterlab.render.backend import choose_variant

        self.ray = ray
        variant = choose_variant(variant)  # the driver's choice travels to every worker
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        cores = os.cpu_count() or 1
        joining = address is not None
        if not ray.is_initialized():
            options = dict(include_dashboard=False, log_to_driver=False, logging_level="ERROR",
                           runtime_env={"env_vars": _forwarded_environment(local=not joining)})
            try:
                ray.init(address=address, **options) if joining else ray.init(num_cpus=workers or cores, **options)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ScatterLabError(f"cannot {'join the Ray cluster at ' + address if joining else 'start Ray'}: "
                                      f"{exc}") from None
        cluster_cpus = int(ray.cluster_resources().get("CPU", cores))
        self.workers = workers or max(1, cluster_cpus)
        if threads is None and not joining:
            threads = max(MIN_THREADS, cores // self.workers)  # share this machine's cores, not oversubscribe them
        gpus = gpus_per_worker if gpus_per_worker is not None else (1 if variant.startswith("cuda") else 0)
        actor = ray.remote(SceneWorker).options(max_restarts=MAX_RESTARTS, max_task_retries=0, num_cpus=1,
                                                num_gpus=gpus)
        self.actors = [actor.remote(variant, threads) for _ in range(self.workers)]
        self.retried = 0  # tasks handed out again after their worker died

    def results(self, tasks: Sequence[RenderTask], stop: StopRequest) -> Iterator[tuple[RenderTask, dict | Exception]]:
        ray = self.ray
        pending = collections.deque(tasks)
        attempts: collections.Counter = collections.Counter()
        idle = list(self.actors)
        running: dict = {}
        recovering: dict = {}  # a ping of each worker that died under a task: it takes tasks again once it answers
        while (pending or running) and not stop.requested:
            while idle and pending:
                worker, task = idle.pop(), pending.popleft()
                running[worker.run.remote(task.to_json())] = (task, worker)
            if pending and not (idle or running or recovering):
                for task in pending:
                    yield task, ScatterLabError(f"{task.label}: every worker died for good")
                break
            done, _ = ray.wait(list(running) + list(recovering), num_returns=1, timeout=POLL_S)
            for ref in done:
                if ref in recovering:
                    self._recovered(ref, recovering, idle)
                    continue
                task, worker = running.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayActorError as exc:  # the worker died under the task: Ray restarts it
                    recovering[worker.identity.remote()] = worker
                    attempts[task.key] += 1
                    if attempts[task.key] < MAX_ATTEMPTS:
                        pending.appendleft(task)  # to the next idle worker, not back to the restarting one
                        self.retried += 1
                        continue
                    result = ScatterLabError(f"{task.label}: its worker died {MAX_ATTEMPTS} times ({exc})")
                except ray.exceptions.RayTaskError as exc:
                    idle.append(worker)
                    result = exc.cause if isinstance(exc.cause, Exception) else exc
                else:
                    idle.append(worker)
                yield task, result
        if stop.requested:
            self.close()

    def _recovered(self, ping: Any, recovering: dict, idle: list) -> None:
        """A restarting worker's ping came back: idle again if it answered, pinged again while Ray still
        restarts it, dropped once it is dead for good (its restarts spent)."""
        worker = recovering.pop(ping)
        try:
            self.ray.get(ping)
        except self.ray.exceptions.ActorUnavailableError:
            recovering[worker.identity.remote()] = worker
        except self.ray.exceptions.RayActorError:
            return
        else:
            idle.append(worker)

    def close(self) -> None:
        for actor in self.actors:
            self.ray.kill(actor)
        self.actors = []


def _forwarded_environment(*, local: bool) -> dict[str, str]:
    """What a worker needs of the driver's environment: the libLLVM Dr.Jit must load (set by
    :func:`~scatterlab.render.backend.choose_variant`, which runs first). On a local cluster the
    workers also run at the driver's priority: Ray starts them at nice 15, and on a machine where
    anything else is busy they then get a few per cent of a core — a 10-render sweep at 32×24 took
    245 s instead of 3 s beside two busy processes on 2 cores (``benchmarks/RESULTS.md``). A joined
    cluster keeps its own setting."""
    environment = {"RAY_worker_niceness": str(os.nice(0))} if local else {}
    path = os.environ.get("DRJIT_LIBLLVM_PATH")
    return {**environment, "DRJIT_LIBLLVM_PATH": path} if path else environment
