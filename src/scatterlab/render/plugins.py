"""The one place ScatterLab's Mitsuba plugins are registered.

``register(variant)`` chooses the variant (:mod:`scatterlab.render.backend`) and registers every
plugin for it, once per variant; it returns the ``mitsuba`` module. Scene builders that use a
plugin call it; so does ``import scatterlab.mitsuba`` for plain Mitsuba users. Choosing a
variant alone registers nothing, so the physics layers and the backend stay free of plugins.
Plain Mitsuba users call :func:`register_current` (``import scatterlab.mitsuba`` does) for the
variant they set themselves.

| plugin          | kind       | class                                                        |
|-----------------|------------|--------------------------------------------------------------|
| ``volpath_mnee``| integrator | :class:`~scatterlab.render.integrators.volpath_mnee.VolpathMNEE` |
| ``sss_reference``| integrator| :class:`~scatterlab.render.sss.integrator.SSSReference`       |
| ``sss_maps``    | integrator | :class:`~scatterlab.render.sss_maps.integrator.SSSMaps`       |
| ``bssrdf``      | BSDF       | :class:`~scatterlab.render.sss.material.BSSRDFMaterial`       |
| ``merl``        | BSDF       | :class:`~scatterlab.render.merl.bsdf.MerlBSDF`                |
"""

from __future__ import annotations

from types import ModuleType

from scatterlab.errors import ScatterLabError
from scatterlab.render.backend import ALL_VARIANTS, mitsuba
from scatterlab.render.merl import PLUGIN as MERL_PLUGIN
from scatterlab.render.sss import INTEGRATOR_PLUGIN, MATERIAL_PLUGIN

#: Plugin names this package registers with Mitsuba.
PLUGINS = ("volpath_mnee", INTEGRATOR_PLUGIN, "sss_maps", MATERIAL_PLUGIN, MERL_PLUGIN)
_registered: set[str] = set()


def load_error(exc: RuntimeError) -> ScatterLabError:
    """A clear error from Mitsuba's failure to load a scene: a plugin's own ScatterLabError message
    (Mitsuba wraps it in its parser's traceback), or Mitsuba's message."""
    message = str(exc)
    marker = "ScatterLabError: "
    return ScatterLabError(message.rsplit(marker, 1)[1].strip() if marker in message else message)


def register(variant: str | None = None) -> ModuleType:
    """Choose the variant (once per process) and register every plugin for it; returns ``mitsuba``."""
    return _register_all(mitsuba(variant))


def register_current() -> ModuleType:
    """Register every plugin for the variant a Mitsuba user has already set (``mi.set_variant``); call it
    again after switching variants. ScatterLab's plugins run in the vectorised RGB and spectral variants."""
    import mitsuba as mi

    variant = mi.variant()
    if variant is None:
        raise ScatterLabError("set a Mitsuba variant first, e.g. mi.set_variant('llvm_ad_rgb'), then register "
                              "ScatterLab's plugins")
    if variant not in ALL_VARIANTS:
        raise ScatterLabError(f"ScatterLab's plugins run in {', '.join(ALL_VARIANTS)}; the current variant is {variant}")
    return _register_all(mi)


def _register_all(mi: ModuleType) -> ModuleType:
    if mi.variant() in _registered:
        return mi
    from scatterlab.render.integrators.volpath_mnee import VolpathMNEE
    from scatterlab.render.merl.bsdf import MerlBSDF
    from scatterlab.render.sss.integrator import SSSReference
    from scatterlab.render.sss.material import BSSRDFMaterial
    from scatterlab.render.sss_maps.integrator import SSSMaps

    mi.register_integrator("volpath_mnee", lambda props: VolpathMNEE(props))
    mi.register_integrator(INTEGRATOR_PLUGIN, lambda props: SSSReference(props))
    mi.register_integrator("sss_maps", lambda props: SSSMaps(props))
    mi.register_bsdf(MATERIAL_PLUGIN, lambda props: BSSRDFMaterial(props))
    mi.register_bsdf(MERL_PLUGIN, lambda props: MerlBSDF(props))
    _registered.add(mi.variant())
    return mi
