"""The reference renderer of translucent objects (the thesis' appendix VII): the BSSRDF estimators
(:mod:`~scatterlab.render.sss.reference.estimators`) and the ``sss_reference`` path tracer
(:mod:`~scatterlab.render.sss.reference.integrator`). Both import Mitsuba at import time."""
