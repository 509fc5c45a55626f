"""The ``merl`` BSDF plugin: MERL tables on Dr.Jit textures (:mod:`~scatterlab.render.merl.lookup`), importance sampled by a
tabulated half-vector distribution (:mod:`~scatterlab.render.merl.sampling`), as a Mitsuba BSDF (:mod:`~scatterlab.render.merl.bsdf`)."""

#: The plugin's name in Mitsuba scenes (``<bsdf type="merl">``).
PLUGIN = "merl"
#: How the plugin samples outgoing directions (its ``sampling`` parameter).
SAMPLING = ("tabulated", "cosine")
#: How the plugin interpolates the table (its ``interpolation`` parameter; numpy's look-ups take the same).
INTERPOLATIONS = ("trilinear", "nearest")
#: What the file's RGB is taken to be (its ``rgb`` parameter): linear sRGB converted to the working RGB, or as is.
RGB_READINGS = ("srgb", "raw")
