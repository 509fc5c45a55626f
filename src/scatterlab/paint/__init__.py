"""Inspection and painting with measured BRDFs in the browser (paper V): the ambient and reflection terms,
materials packed for the GPU, the painting model, and the local web app."""
