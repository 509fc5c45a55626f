"""Scattered-radiosity maps: interactive directional subsurface scattering (paper III, §3–4).

Per frame, three steps (paper III, Fig. 3), here by ray casting where the paper rasterises:

1. ``lights`` — a G-buffer of the translucent object seen from each light (orthographic for a
   directional light, a cube map for a point light) in which points of incidence are looked up;
2. ``radiosity`` — K orthographic views of the object from Halton directions (``views``); every
   texel holds a Monte Carlo estimate of the scattered radiosity B(xₒ) (Eq. 9), accumulated
   over frames while only the camera moves;
3. ``lookup`` + ``integrator`` — the ``sss_maps`` composition: per camera pixel B from the maps
   that see xₒ (Algorithm 1), L_o = F_t(ωₒ) B/π, and the light the object sends to the rest of
   the scene through virtual point lights (``vpl``, Eq. 15–16).

``renderer.MapsRenderer`` runs the frames. ``options`` holds the user parameters and imports no
Mitsuba; the other modules do: import them after the variant is chosen.
"""
