"""Progressive rendering: passes of a few samples per pixel, averaged as they arrive.

Every pass uses a fresh seed, so the running mean converges to the rendered image;
stop at a sample count, a time limit or Ctrl-C — the mean is a valid image after any
completed pass.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np

from scatterlab.errors import ScatterLabError


@dataclass(frozen=True)
class RenderResult:
    """A converging image (H, W, 3) in linear working-space RGB, float32."""

    image: np.ndarray
    spp: int
    seconds: float
    passes: int
    interrupted: bool

    @property
    def samples_per_second(self) -> float:
        h, w = self.image.shape[:2]
        return h * w * self.spp / self.seconds if self.seconds > 0 else 0.0


class ProgressiveRenderer:
    """Accumulate ``mi.render`` passes of ``spp_per_pass`` samples with seeds ``seed, seed+1, …``.

    The scene's kernels are compiled on the first pass and reused afterwards (the seed is
    not baked into the kernel), so later passes cost only their samples.
    """

    def __init__(self, scene: Any, *, spp_per_pass: int = 4, seed: int = 0) -> None:
        if not isinstance(spp_per_pass, int) or spp_per_pass < 1:
            raise ScatterLabError(f"samples per pass must be a positive integer, got {spp_per_pass!r}")
        if not isinstance(seed, int) or not 0 <= seed < 2**31:
            raise ScatterLabError(f"seed must be an integer in [0, 2^31), got {seed!r}")
        self.scene = scene
        self.spp_per_pass = spp_per_pass
        self.seed = seed
        self._mean: np.ndarray | None = None
        self.spp = 0
        self.passes = 0

    @property
    def image(self) -> np.ndarray | None:
        """A copy of the current mean (None before the first pass)."""
        return None if self._mean is None else self._mean.copy()

    def reset(self) -> None:
        """Forget the accumulated image (after a scene change)."""
        self._mean, self.spp, self.passes = None, 0, 0

    def render_pass(self) -> np.ndarray:
        """Render one pass, fold it into the running mean and return the mean."""
        return self._accumulate(self._render())

    def _render(self) -> np.ndarray:
        from scatterlab.render.backend import render

        return np.asarray(render(self.scene, spp=self.spp_per_pass, seed=self.seed + self.passes), dtype=np.float32)

    def _accumulate(self, image: np.ndarray) -> np.ndarray:
        self.passes += 1
        self.spp += self.spp_per_pass
        if self._mean is None:
            self._mean = image
        else:
            self._mean += (image - self._mean) * np.float32(self.spp_per_pass / self.spp)
        return self._mean

    def run(self, *, spp: int | None = None, time_limit_s: float | None = None, progress: bool = True) -> RenderResult:
        """Render until ``spp`` samples per pixel or ``time_limit_s`` seconds, whichever first.

        Ctrl-C stops the pass in flight (it is discarded: Mitsuba cancels it) and returns
        the mean of the completed passes, marked ``interrupted``; a second Ctrl-C aborts at
        once. Without any completed pass, KeyboardInterrupt propagates.
        """
        if spp is None and time_limit_s is None:
            raise ScatterLabError("give a sample count, a time limit, or both")
        if spp is not None and (not isinstance(spp, int) or spp < 1):
            raise ScatterLabError(f"spp must be a positive integer, got {spp!r}")
        if time_limit_s is not None and not time_limit_s > 0:
            raise ScatterLabError(f"time limit must be > 0 seconds, got {time_limit_s!r}")
        bar = _ProgressBar(spp, time_limit_s, self.scene, enabled=progress)
        start = time.perf_counter()
        last_pass = 0.0
        interrupted = False
        try:
            with deferred_interrupt() as stop:
                while not stop.requested:
                    elapsed = time.perf_counter() - start
                    if spp is not None and self.spp >= spp:
                        break
                    if time_limit_s is not None and self.passes and elapsed + last_pass > time_limit_s:
                        break
                    tick = time.perf_counter()
                    image = self._render()
                    if stop.requested:  # Mitsuba cancels a launch on SIGINT: the pass may be incomplete
                        break
                    self._accumulate(image)
                    last_pass = time.perf_counter() - tick
                    bar.update(self.spp, time.perf_counter() - start)
                interrupted = stop.requested
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
        if self._mean is None:
            raise KeyboardInterrupt("interrupted before the first pass finished")
        return RenderResult(self._mean.copy(), self.spp, time.perf_counter() - start, self.passes, interrupted)


class StopRequest:
    requested = False


@contextlib.contextmanager
def deferred_interrupt() -> Iterator[StopRequest]:
    """Turn the first SIGINT into a stop request honoured between passes.

    A KeyboardInterrupt raised inside a Dr.Jit kernel launch would tear the pass apart
    (and surface as a RuntimeError), so the first Ctrl-C only sets a flag.
    """
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum, frame):  # noqa: ARG001 - signal handler signature
        if stop.requested:
            raise KeyboardInterrupt
        stop.requested = True
        print("\nscatterlab: stopping after the current step (Ctrl-C again to abort)", file=sys.stderr)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, previous)


class _ProgressBar:
    """samples/pixel, samples/s and ETA on stderr (tqdm)."""

    def __init__(self, spp: int | None, time_limit_s: float | None, scene: Any, *, enabled: bool) -> None:
        self._bar = None
        if not enabled:
            return
        from tqdm import tqdm

        width, height = (int(v) for v in scene.sensors()[0].film().crop_size())
        self._pixels = width * height
        self._time_limit = time_limit_s
        total = spp if spp is not None else None
        self._bar = tqdm(total=total, unit="spp", file=sys.stderr, dynamic_ncols=True, leave=True,
                         desc="rendering", bar_format="{desc}: {n_fmt}/{total_fmt} spp |{bar}| {elapsed}{postfix}"
                         if total else "{desc}: {n_fmt} spp {elapsed}{postfix}")

    def update(self, spp: int, elapsed: float) -> None:
        if self._bar is None:
            return
        rate = self._pixels * spp / elapsed if elapsed > 0 else 0.0
        remaining = []
        if self._bar.total:
            remaining.append((self._bar.total - spp) / spp * elapsed)
        if self._time_limit is not None:
            remaining.append(max(self._time_limit - elapsed, 0.0))
        eta = f", ETA {min(remaining):.0f} s" if remaining else ""
        self._bar.n = spp
        self._bar.set_postfix_str(f"{rate / 1e6:.2f} M samples/s{eta}")

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
