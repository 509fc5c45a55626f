"""Measured BRDFs, in numpy only.

MERL tables (:mod:`~scatterlab.brdf.merl`: the format, half/difference angles, look-ups),
synthetic tables from analytic BRDFs (:mod:`~scatterlab.brdf.synthetic`), their reflectance (:mod:`~scatterlab.brdf.analysis`),
pictures (:mod:`~scatterlab.brdf.plots`), and a PCA basis with reconstruction from sparse observations (:mod:`~scatterlab.brdf.pca`).
The Mitsuba material is :mod:`scatterlab.render.merl`."""

from scatterlab.brdf.merl import MerlBRDF, read_merl, tabulate, write_merl

__all__ = ["MerlBRDF", "read_merl", "tabulate", "write_merl"]
