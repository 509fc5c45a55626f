"""The one place ScatterLab's Mitsuba plugins are registered.

``register(variant)`` chooses the variant (:mod:`scatterlab.render.backend`) and registers every
plugin for it, once per variant; it returns the ``mitsuba`` module. Scene builders that use a
plugin call it; so does ``import scatterlab.mitsuba`` for plain Mitsuba users. Choosing a
variant alone registers nothing, so the physics layers and the backend stay free of plugins.
Plain Mitsuba users call :func:`register_current` (``import scatterlab.mitsuba`` does) for the
variant they set themselves.

* ``volpath_mnee`` (integrator): :class:`~scatterlab.render.integrators.volpath_mnee.VolpathMNEE`
* ``sss_reference`` (integrator): :class:`~scatterlab.render.sss.reference.integrator.SSSReference`
* ``sss_maps`` (integrator): :class:`~scatterlab.render.sss.maps.integrator.SSSMaps`
* ``bssrdf`` (BSDF): :class:`~scatterlab.render.sss.material.BSSRDFMaterial`
* ``merl`` (BSDF): :class:`~scatterlab.render.merl.bsdf.MerlBSDF`
"""

from __future__ import annotations

import importlib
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


#: The modules whose classes derive from Mitsuba's plugin bases, in import order (the material before
#: the integrator that imports it).
PLUGIN_MODULES = ("scatterlab.render.integrators.volpath_mnee", "scatterlab.render.merl.bsdf",
                  "scatterlab.render.sss.material", "scatterlab.render.sss.reference.integrator",
                  "scatterlab.render.sss.maps.integrator")
_classes_variant: list[str] = []  # the variant the plugin classes were last defined under


def _plugin_modules(variant: str) -> list[ModuleType]:
    """The plugin modules, their classes defined for ``variant``: a class statement binds Mitsuba's base class
    of the variant current when it runs, so after a switch of variants the modules run again."""
    modules = [importlib.import_module(name) for name in PLUGIN_MODULES]
    if _classes_variant and _classes_variant[0] != variant:
        modules = [importlib.reload(module) for module in modules]
    _classes_variant[:] = [variant]
    return modules


def _register_all(mi: ModuleType) -> ModuleType:
    if mi.variant() in _registered and _classes_variant == [mi.variant()]:
        return mi
    volpath_mnee, merl, material, integrator, maps = _plugin_modules(mi.variant())
    mi.register_integrator("volpath_mnee", lambda props: volpath_mnee.VolpathMNEE(props))
    mi.register_integrator(INTEGRATOR_PLUGIN, lambda props: integrator.SSSReference(props))
    mi.register_integrator("sss_maps", lambda props: maps.SSSMaps(props))
    mi.register_bsdf(MATERIAL_PLUGIN, lambda props: material.BSSRDFMaterial(props))
    mi.register_bsdf(MERL_PLUGIN, lambda props: merl.MerlBSDF(props))
    _registered.add(mi.variant())
    return mi
