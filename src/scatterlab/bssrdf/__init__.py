"""BSSRDF models (standard, better, directional dipole, photon beam diffusion, forward scattering dipole, tabulated),
Fresnel moments, a Monte Carlo reference.

>>> import numpy as np
>>> from scatterlab.bssrdf import Medium, directional_dipole
>>> m = Medium(sigma_s=1000.0, sigma_a=10.0, g=0.0, eta=1.3)
>>> z = np.array([0.0, 0.0, 1.0])
>>> float(directional_dipole(m, np.zeros(3), z, z, np.array([1e-3, 0, 0]), z)) > 0
True
"""

from scatterlab.bssrdf.dipoles import (
    better_dipole,
    directional_dipole,
    photon_beam_diffusion,
    standard_dipole,
)
from scatterlab.bssrdf.forward import forward_dipole
from scatterlab.bssrdf.fresnel import (
    boundary_a,
    boundary_a_jensen,
    c_e,
    c_phi,
    diffuse_fresnel_reflectance_jensen,
    fresnel_moment,
    fresnel_reflectance,
    fresnel_transmittance,
)
from scatterlab.bssrdf.medium import Medium
from scatterlab.bssrdf.models import MODELS, bssrdf
from scatterlab.bssrdf.tabulated import tabulated_bssrdf
from scatterlab.bssrdf.reflectance import total_diffuse_reflectance

__all__ = [
    "MODELS",
    "Medium",
    "better_dipole",
    "boundary_a",
    "boundary_a_jensen",
    "bssrdf",
    "c_e",
    "c_phi",
    "diffuse_fresnel_reflectance_jensen",
    "directional_dipole",
    "forward_dipole",
    "fresnel_moment",
    "fresnel_reflectance",
    "fresnel_transmittance",
    "photon_beam_diffusion",
    "standard_dipole",
    "tabulated_bssrdf",
    "total_diffuse_reflectance",
]
