"""The user parameters of the scattered-radiosity-maps technique (paper III, §5 "Discussion")."""

from __future__ import annotations

from dataclasses import dataclass

from scatterlab._validate import check_fields
from scatterlab.errors import ScatterLabError

_COUNTS = ("maps", "samples", "map_resolution", "light_resolution", "vpls", "environment_lights", "bounce_lights", "cavity_layers", "filter_radius")


@dataclass(frozen=True)
class MapsOptions:
    """Parameters of :class:`~scatterlab.render.sss.maps.renderer.MapsRenderer`.

    ``maps``: K map directions; ``samples``: N, samples per colour band per texel per frame;
    ``map_resolution``/``light_resolution``: texels per side of a radiosity map and of a light's
    G-buffer (each cube face for a point light); ``vpls``: N_vpl virtual point lights carrying
    emergent light to the rest of the scene (0: none); ``environment_lights``: directional lights
    drawn afresh each frame from the environment (paper III, Fig. 15); ``bounce_lights``: directions
    per frame from which the light other surfaces (the floor) reflect into the object is gathered
    (0: direct light only, as the paper); ``cavity_layers``: how many layers behind the outer
    surface also receive the light the object sends to itself (a cavity's far wall; 0: none); ``bias_texels`` and
    ``comb_texels``: ε_bias and ε_comb of Algorithm 1 in map texels; ``filter_radius``: a
    depth-aware box filter of this many texels on the maps (0: none); ``vpl_shadows``: trace a
    shadow ray to every VPL (the paper approximates visibility by placing VPLs on backlit
    surfaces only).
    """

    maps: int = 16
    samples: int = 4
    map_resolution: int = 128
    light_resolution: int = 256
    vpls: int = 64
    environment_lights: int = 4
    bounce_lights: int = 4
    cavity_layers: int = 1
    bias_texels: float = 2.0
    comb_texels: float = 1.0
    filter_radius: int = 0
    vpl_shadows: bool = False

    def __post_init__(self) -> None:
        for name in _COUNTS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScatterLabError(f"maps.{name} must be an integer, got {value!r}")
        check_fields(self, "maps", {
            "maps": (1, 256), "samples": (1, 4096), "map_resolution": (8, 4096), "light_resolution": (8, 8192),
            "vpls": (0, 4096), "environment_lights": (0, 256), "bounce_lights": (0, 256), "cavity_layers": (0, 8),
            "bias_texels": (0.0, 1e3), "comb_texels": (0.0, 1e3),
            "filter_radius": (0, 8),
        })
