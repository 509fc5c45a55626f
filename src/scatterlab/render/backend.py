"""Choose the Mitsuba variant once per process: CUDA when it works, else LLVM (CPU).

``SCATTERLAB_VARIANT`` or an explicit ``variant`` argument (the CLI's ``--variant``)
override the choice; ``SCATTERLAB_LLVM_TARGET`` (:mod:`~scatterlab.render.llvm_target`) the CPU kernels' vector width. Import Mitsuba through :func:`mitsuba` so the choice is made
before any scene is built.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType

from scatterlab.errors import BackendError, ScatterLabError
from scatterlab.render.llvm import INSTALL_HINT, find_libllvm
from scatterlab.render.llvm_target import apply_requested_target

VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb")
#: Spectral twins of :data:`VARIANTS` (four wavelengths per path, hero-wavelength sampling): ScatterLab's
#: plugins and the liquid scenes run in them (``render juice --spectral``); the other scenes are RGB.
SPECTRAL_VARIANTS = ("cuda_ad_spectral", "llvm_ad_spectral")
ALL_VARIANTS = VARIANTS + SPECTRAL_VARIANTS
_chosen: str | None = None


def spectral_twin(variant: str) -> str:
    """The spectral variant on the same backend as ``variant`` (itself when it is spectral)."""
    return variant.replace("_rgb", "_spectral")


def is_spectral() -> bool:
    """Whether the chosen variant carries wavelengths (mi.Spectrum holds wavelength samples, not RGB)."""
    import mitsuba as mi

    return "spectral" in (mi.variant() or "")


def _requested(variant: str | None) -> str | None:
    requested = variant or os.environ.get("SCATTERLAB_VARIANT") or None
    if requested is not None and requested not in ALL_VARIANTS:
        raise ScatterLabError(f"unknown Mitsuba variant {requested!r}; choose one of {', '.join(ALL_VARIANTS)}")
    return requested


def _cuda_works() -> bool:
    import drjit as dr

    try:
        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # noqa: BLE001 - a broken driver counts as no CUDA
        return False


def _default_variant() -> str:
    return "cuda_ad_rgb" if _cuda_works() else "llvm_ad_rgb"


def choose_variant(variant: str | None = None, *, spectral: bool = False) -> str:
    """Set (once) and return the Mitsuba variant; later calls must agree with the first.

    ``spectral`` asks for the spectral twin of ``variant`` (or of the default, CUDA when it works)."""
    global _chosen
    requested = _requested(variant)
    if spectral:
        requested = spectral_twin(requested or _chosen or _default_variant())
    if _chosen is not None:
        if requested is not None and requested != _chosen:
            raise ScatterLabError(f"the Mitsuba variant is already {_chosen}; it cannot change to {requested} in one process")
        return _chosen
    if not os.environ.get("DRJIT_LIBLLVM_PATH"):
        path = find_libllvm()
        if path:
            os.environ["DRJIT_LIBLLVM_PATH"] = path  # Dr.Jit reads it when it first loads LLVM
    import drjit as dr
    import mitsuba as mi

    preset = mi.variant()
    if requested is None and preset in ALL_VARIANTS:  # a Mitsuba user chose already: keep theirs (and their log)
        _chosen = preset
        if preset.startswith("llvm"):
            apply_requested_target()
        return preset
    if requested is None:
        requested = _default_variant()
    if requested.startswith("llvm") and not dr.has_backend(dr.JitBackend.LLVM):
        raise BackendError(f"no CUDA GPU and Dr.Jit's CPU backend could not load LLVM. {INSTALL_HINT}")
    if requested.startswith("cuda") and not _cuda_works():
        raise BackendError(f"{requested} was requested but no working CUDA device/driver was found; "
                           f"install the NVIDIA driver or choose {requested.replace('cuda', 'llvm')}")
    mi.set_variant(requested)
    if requested.startswith("llvm"):
        apply_requested_target()  # SCATTERLAB_LLVM_TARGET: before the first kernel is compiled
    _log_to_stderr(mi)
    _chosen = requested
    return requested


def _log_to_stderr(mi) -> None:
    """Send Mitsuba's log to stderr: stdout is reserved for results (``--json``)."""

    class StderrAppender(mi.Appender):
        def append(self, level, text):  # noqa: ARG002 - Appender interface
            print(text, file=sys.stderr)

        def log_progress(self, progress, name, formatted, eta, ptr=None):  # noqa: ARG002
            pass

    logger = mi.logger()
    logger.clear_appenders()
    logger.add_appender(StderrAppender())


def mitsuba(variant: str | None = None, *, spectral: bool = False) -> ModuleType:
    """The ``mitsuba`` module with the project's variant set (``spectral``: its spectral twin)."""
    choose_variant(variant, spectral=spectral)
    import mitsuba as mi

    return mi


def render(scene, *, spp: int, seed: int):
    """``mi.render``, re-raising a ScatterLabError from a plugin (Mitsuba wraps it) as itself."""
    mi = mitsuba()
    try:
        return mi.render(scene, spp=spp, seed=seed)
    except RuntimeError as exc:
        cause = exc.__cause__ or exc.__context__
        while cause is not None and not isinstance(cause, ScatterLabError):
            cause = cause.__cause__ or cause.__context__
        if cause is None:
            raise
        raise cause from None
