"""``--executor``, ``--workers``, ``--address``, ``--threads-per-worker``: where renders run (sweep, fit)."""

from __future__ import annotations

import argparse

from scatterlab.cli._arguments import integer, positive_int
from scatterlab.distributed.executors import EXECUTORS
from scatterlab.distributed.worker import MIN_THREADS


def add_executor_flags(parser: argparse.ArgumentParser, *, default: str) -> None:
    parser.add_argument("--executor", choices=EXECUTORS, default=default,
                        help=f"ray (a local cluster, or the one at --address) or serial (this process); default {default}")
    parser.add_argument("--workers", type=positive_int, default=None, metavar="N",
                        help="Ray workers (default: the machine's cores, or the cluster's CPUs)")
    parser.add_argument("--address", metavar="HOST:PORT|auto",
                        help="join this Ray cluster (default: RAY_ADDRESS, else start a local one)")
    parser.add_argument("--threads-per-worker", type=integer(MIN_THREADS), default=None, metavar="N",
                        help="Dr.Jit threads per worker (default: local workers share the cores, a joined "
                             "cluster's use all of theirs); images do not depend on it")


def on_workers(args: argparse.Namespace) -> bool:
    """Whether a command that also runs in-process (fit, render grid) should use an executor: with
    ``--executor ray``, or with Ray-only flags (which :func:`executor_from` then refuses for serial)."""
    return args.executor != "serial" or bool(args.workers or args.address)


def executor_from(args: argparse.Namespace, variant: str | None = None):
    """The executor the flags ask for."""
    from scatterlab.distributed import make_executor

    return make_executor(args.executor, workers=args.workers, address=args.address, variant=variant,
                         threads=args.threads_per_worker)
