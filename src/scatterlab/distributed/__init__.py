"""Renders that outgrow one process: plain task descriptions, long-lived scene workers, a result store
that survives crashes and interruptions, and executors that run the tasks in-process or on Ray.

Floors: above ``render`` and ``fit`` (it builds their scenes and renderers), below ``cli``. Ray is
imported by :mod:`scatterlab.distributed.ray_executor` only, when a Ray executor is asked for.
"""

from scatterlab.distributed.executors import EXECUTORS, SerialExecutor, make_executor
from scatterlab.distributed.store import ResultStore
from scatterlab.distributed.tasks import RenderTask, sweep_tasks

__all__ = ["EXECUTORS", "RenderTask", "ResultStore", "SerialExecutor", "make_executor", "sweep_tasks"]
