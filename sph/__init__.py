"""Axisymmetric (and planar) SPH for the concrete target (Song & Cai 2003).

Public API (docs/design.md)::

    from sph import Particles, Target, SPHNumerics, Boundary, lattice, materials, ParameterError
    from sph.concrete import hjc_from_fc        # every HJC constant from fc and rho0

Only numpy and numba are imported here.
"""

from . import concrete, lattice, materials
from .boundaries import Boundary
from .errors import ParameterError
from .particles import Particles
from .target import SPHNumerics, Target

__all__ = ["Particles", "Target", "SPHNumerics", "Boundary", "concrete", "lattice", "materials",
           "ParameterError"]
