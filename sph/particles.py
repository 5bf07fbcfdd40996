"""Particle state of the SPH target: a NamedTuple of arrays (docs/design.md).

Axisymmetric particles are rings: particle i at (r_i, z_i) with area A_i in the r-z plane carries
the ring mass ``m_i = rho_i 2 pi r_i A_i`` [kg] (the total over 2 pi). Planar (plane-strain)
particles carry ``m_i = rho_i A_i`` per unit thickness [kg/m]. The mass is fixed; the current area
follows from the density, ``A_i = m_i / (rho_i 2 pi r_i)`` (planar ``m_i / rho_i``), and the
smoothing length from the area (sph.kernel.half_h), so h follows each particle's own volume.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .errors import ParameterError

GEOMETRIES = ("axisymmetric", "planar")


class Particles(NamedTuple):
    """State of N target particles; mutated in place only by the stepper (sph.target.Target)."""

    x: np.ndarray       # (N, 2) position (r, z) [m]
    v: np.ndarray       # (N, 2) velocity (u, v) [m/s]; half a step behind x in the leapfrog
    a: np.ndarray       # (N, 2) acceleration of the last compute_rates (+ add_forces) [m/s^2]
    m: np.ndarray       # (N,)   ring mass (planar: mass per unit thickness) [kg] ([kg/m])
    rho: np.ndarray     # (N,)   density [kg/m^3]
    e: np.ndarray       # (N,)   specific internal energy [J/kg]
    p: np.ndarray       # (N,)   pressure, positive in compression [Pa]
    s: np.ndarray       # (N, 4) deviatoric stress rr, zz, tt, rz [Pa]
    damage: np.ndarray  # (N,)   HJC damage D in [0, 1] [-]
    eps_p: np.ndarray   # (N,)   equivalent plastic strain [-]
    mu_max: np.ndarray  # (N,)   largest compression mu = rho/rho0 - 1 reached [-]
    c: np.ndarray       # (N,)   sound speed [m/s]
    dx0: np.ndarray     # (N,)   initial lattice spacing [m]

    @property
    def n(self) -> int:
        """Number of particles."""
        return self.x.shape[0]

    @classmethod
    def from_lattice(cls, lat, material_or_rho0, geometry: str = "axisymmetric") -> "Particles":
        """Particles at rest and unstressed on a lattice (sph.lattice.Lattice: x, area, dx).

        material_or_rho0: a material dataclass (its ``rho0`` and ``sound_speed`` are used) or a
        reference density [kg/m^3] (then c = 0 until the first material update).
        geometry: "axisymmetric" (ring mass rho0 2 pi r A) or "planar" (rho0 A per unit thickness).
        """
        if geometry not in GEOMETRIES:
            raise ParameterError(f"geometry = {geometry!r} is not known: use one of {GEOMETRIES}")
        if hasattr(material_or_rho0, "rho0"):
            rho0 = float(material_or_rho0.rho0)
            c0 = float(getattr(material_or_rho0, "sound_speed", 0.0))
        else:
            rho0 = float(material_or_rho0)
            c0 = 0.0
        if not (math.isfinite(rho0) and rho0 > 0.0):
            raise ParameterError(f"rho0 = {rho0} is out of range: it must be a finite number > 0")
        x = np.array(lat.x, dtype=np.float64, copy=True).reshape(-1, 2)
        area = np.array(lat.area, dtype=np.float64, copy=True).reshape(-1)
        n = x.shape[0]
        if area.shape != (n,) or not np.all(area > 0.0):
            raise ParameterError("lattice area: every particle needs an area > 0 (shape (N,))")
        if geometry == "axisymmetric":
            if np.any(x[:, 0] <= 0.0):
                raise ParameterError(
                    f"lattice r = {float(x[:, 0].min())} is out of range: axisymmetric particles need r > 0")
            m = rho0 * 2.0 * math.pi * x[:, 0] * area
        else:
            m = rho0 * area
        dx = getattr(lat, "dx", None)
        dx0 = np.sqrt(area) if dx is None else np.array(dx, dtype=np.float64, copy=True).reshape(-1)
        z = np.zeros(n)
        return cls(x=x, v=np.zeros((n, 2)), a=np.zeros((n, 2)), m=m, rho=np.full(n, rho0),
                   e=z.copy(), p=z.copy(), s=np.zeros((n, 4)), damage=z.copy(), eps_p=z.copy(),
                   mu_max=z.copy(), c=np.full(n, c0), dx0=dx0)

    def copy(self) -> "Particles":
        """Deep copy (every array copied)."""
        return Particles(*(np.array(f, copy=True) for f in self))


def particle_area(p: Particles, geometry: str, r_floor: np.ndarray | None = None) -> np.ndarray:
    """Current area A_i in the r-z plane [m^2] (N,): m/(rho 2 pi max(r, r_floor)) or m/rho (planar)."""
    if geometry == "planar":
        return p.m / p.rho
    r = p.x[:, 0] if r_floor is None else np.maximum(p.x[:, 0], r_floor)
    return p.m / (p.rho * 2.0 * math.pi * r)
