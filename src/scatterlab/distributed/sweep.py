"""A parameter study: render every task not yet in the store on an executor, then the contact sheet
and a summary. Re-running the same study renders only what is missing or invalid."""

from __future__ import annotations

import sys
import time
from typing import Sequence

from scatterlab.distributed.executors import Executor
from scatterlab.distributed.store import ResultStore
from scatterlab.distributed.tasks import RenderTask, shown

SHEET = "sheet.png"
SUMMARY = "summary.json"


def run_sweep(tasks: Sequence[RenderTask], store: ResultStore, executor: Executor, *, title: str = "",
              progress: bool = True, sheet=None, overwrite_sheet: bool = True) -> dict:
    """Render the tasks missing from ``store``; returns the summary (also written to ``summary.json``).
    The contact sheet goes to ``sheet`` (default: the store's ``sheet.png``).

    The first Ctrl-C stops scheduling and keeps every finished result (``interrupted`` in the
    summary; the same command resumes); a second one aborts at once.
    """
    from tqdm import tqdm

    from scatterlab.render.progressive import deferred_interrupt

    start, retried = time.perf_counter(), executor.retried
    done = {task.key: store.entry(task) for task in tasks}
    missing = [task for task in tasks if done[task.key] is None]
    failures = []
    with deferred_interrupt() as stop, tqdm(total=len(tasks), initial=len(tasks) - len(missing), unit="render",
                                            desc=f"sweep ({executor.engine}, {executor.workers} workers)",
                                            disable=not progress, file=sys.stderr, dynamic_ncols=True) as bar:
        for task, result in executor.results(missing, stop):
            if isinstance(result, Exception):
                failures.append({"parameters": task.parameters, "error": str(result)})
            else:
                done[task.key] = store.put(task, result["image"], spp=result["spp"], seconds=result["seconds"],
                                           worker=result["worker"])
            bar.update(1)
        interrupted = stop.requested
    results = [done[task.key] for task in tasks if done[task.key] is not None]
    summary = {"engine": executor.engine, "workers": executor.workers, "tasks": len(tasks),
               "rendered": len(results) - (len(tasks) - len(missing)), "skipped": len(tasks) - len(missing),
               "failed": len(failures), "retried": executor.retried - retried, "interrupted": interrupted,
               "seconds": time.perf_counter() - start,
               "store": str(store.folder), "sheet": None,
               "results": [{"parameters": e["parameters"], "exr": str(store.folder / e["exr"]),
                            "png": str(store.folder / e["png"]), "spp": e["spp"], "seed": e["seed"],
                            "seconds": e["seconds"], "worker": e["worker"]} for e in results],
               "failures": failures}
    written = write_sheet(tasks, store, done, title, sheet or store.folder / SHEET, overwrite=overwrite_sheet)
    summary["sheet"] = str(written) if written else None
    from scatterlab.files import write_json

    write_json(store.folder / SUMMARY, summary, overwrite=True)
    return summary


def write_sheet(tasks: Sequence[RenderTask], store: ResultStore, done: dict, title: str, out, *,
                overwrite: bool = True):
    """The contact sheet over the (at most two) varied parameters, cells not rendered grey; None for more
    (or for tasks that vary different parameters)."""
    from scatterlab.render.contact_sheet import save_sheet

    names = list(tasks[0].parameters) if tasks else []
    if len(names) > 2 or any(list(t.parameters) != names for t in tasks):
        return None
    columns = sorted({t.parameters[names[0]] for t in tasks}) if names else [None]
    rows = sorted({t.parameters[names[1]] for t in tasks}) if len(names) > 1 else [None]
    images = [None] * (len(columns) * len(rows))
    for task in tasks:
        if done.get(task.key) is None:
            continue
        column = columns.index(task.parameters[names[0]]) if names else 0
        row = rows.index(task.parameters[names[1]]) if len(names) > 1 else 0
        images[row * len(columns) + column] = store.image(done[task.key])

    def labels(name: str | None, values: list) -> list[str]:
        return [f"{name} = {shown(v)}" if name else "" for v in values]

    return save_sheet(images, (labels(names[0] if names else None, columns), labels(names[1] if len(names) > 1 else None, rows)),
               title, out, overwrite=overwrite)
