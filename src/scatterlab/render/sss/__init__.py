"""Rendering subsurface scattering: the home of the thesis' translucent-object renderers.

The models themselves are numpy, in :mod:`scatterlab.bssrdf` (the dipoles, their profiles and the
Monte Carlo reference of note VII), so that they run without Mitsuba. Here, on the Mitsuba floor:

* the BSSRDF as a Mitsuba material — ``material`` (the ``bssrdf`` BSDF: a smooth Fresnel boundary
  carrying the medium and the model), ``coefficients`` (its medium per lane: constants, textures,
  spectra), ``model`` (the models on Dr.Jit arrays), ``sampling`` (radial sampling per colour band,
  direct light at the point of incidence);
* :mod:`~scatterlab.render.sss.reference` — the reference renderer (appendix VII): the thesis',
  camera-space (Mertens et al.) and probe-ray estimators, and the ``sss_reference`` path tracer;
* :mod:`~scatterlab.render.sss.maps` — paper III's interactive scattered-radiosity maps.

The submodules import Mitsuba at import time: import them after the variant is chosen
(:func:`scatterlab.render.backend.mitsuba`); this package module itself does not.
"""
from __future__ import annotations

from scatterlab.bssrdf.models import check_model
from scatterlab.bssrdf.medium import Medium
from scatterlab.errors import ScatterLabError

MATERIAL_PLUGIN = "bssrdf"
INTEGRATOR_PLUGIN = "sss_reference"
#: The BSSRDF estimators (:mod:`~scatterlab.render.sss.reference.estimators`), the default first: the registry the CLI's choices and help come from.
ESTIMATOR_DESCRIPTIONS = {
    "probe": "probe rays per colour band along three axes with MIS (default, fastest to converge)",
    "camera": "camera-space sampling (Mertens et al. 2003; misses points the viewer cannot see)",
    "thesis": "stored surface samples with probabilistic inclusion (the thesis' unbiased reference)",
}
ESTIMATORS = tuple(ESTIMATOR_DESCRIPTIONS)


def plugin_dict(medium: Medium, model: str) -> dict:
    """The ``load_dict`` entry of the ``bssrdf`` BSDF for a three-channel medium and a model name."""
    from scatterlab.render.backend import mitsuba

    check_model(model)
    if medium.channels != 3:
        raise ScatterLabError("a translucent object needs an RGB medium (three channels)")
    mi = mitsuba()
    colour = lambda values: mi.ScalarColor3f(*(float(v) for v in values))  # noqa: E731
    return {"type": MATERIAL_PLUGIN, "sigma_s": colour(medium.sigma_s), "sigma_a": colour(medium.sigma_a),
            "g": colour(medium.g), "eta": medium.eta, "model": model}
