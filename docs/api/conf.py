"""Sphinx configuration of ScatterLab's API reference (``make docs``; numpydoc sections; warnings are errors)."""

import os
import sys

sys.path.insert(0, os.path.abspath("_ext"))

project = "ScatterLab"
author = "ScatterLab developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "numpydoc", "sphinx.ext.mathjax",
              "pluginparameters"]
autosummary_generate = True
autosummary_imported_members = False
# A package documents what it defines; what it re-exports is documented where it is defined.
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False,
                           "ignore-module-all": True}
autodoc_typehints = "description"
autodoc_member_order = "bysource"
# Mitsuba, Dr.Jit and the web stack are imported lazily by the modules that render; the reference is
# built from docstrings alone, so none of them is needed (and none is imported here).
autodoc_mock_imports = ["mitsuba", "drjit", "ray", "aiohttp", "trimesh"]
numpydoc_show_class_members = False  # autodoc lists the members; numpydoc's own tables would repeat them
numpydoc_validation_checks: set[str] = set()  # tests/test_docs.py validates the numpy floors' API
nitpicky = False
templates_path = ["_templates"]
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_static_path: list[str] = []
# The parameter types of Mitsuba's plugin tables (as Mitsuba's own documentation writes them).
rst_prolog = "\n".join(f".. |{name}| replace:: *{name}*" for name in (
    "int", "float", "string", "bool", "texture", "spectrum", "bsdf", "transform", "tensor"))
