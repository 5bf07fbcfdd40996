"""Boundary conditions of the SPH target: axis mirror, outer radius, rear face.

- ``axis="mirror"`` (default): r = 0 is a symmetry line. Mirror particles (r -> -r, u -> -u,
  s_rz -> -s_rz, same mass, density, stress and area) enter the rates of real particles
  (sph.rates); a particle that crosses r < 0 is reflected. Axisymmetric geometry needs it;
  planar geometry may use ``"free"`` (no mirror: a free body anywhere in the plane).
- ``outer="free"``: the outer face r = R is a free surface (nothing is done).
  ``outer="confined"``: a rigid frictionless wall at R (``radius``, by default the outer edge
  of the initial lattice, max(r_i + dx0_i / 2), which is off by up to ~dx/40 where the edge cells
  are not square: give the lattice's radius when it is known):
  mirror particles across r = R (2R - r, u -> -u, s_rz -> -s_rz) enter the rates, and a
  particle that crosses r > R is reflected. u -> 0 at the wall, z-sliding is free, and the
  interior kernel sums stay complete next to the wall (no half-kernel softening there).
- ``rear="free"``: the face z = thickness is free. ``rear="fixed"``: the last particle row
  (z_i + dx0_i / 2 at the rear edge) is held at rest (v = 0); those particles still carry stress.
- The struck face z = 0 is always free.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

OUTER = ("free", "confined")
REAR = ("free", "fixed")
AXIS = ("mirror", "free")


@dataclass(frozen=True)
class Boundary:
    """Boundary choices of a target (see the module docstring); radius [m] of a confined
    outer wall (None: the lattice's outer edge)."""

    outer: str = "free"
    rear: str = "free"
    axis: str = "mirror"
    radius: float | None = None

    def validate(self, geometry: str = "axisymmetric") -> None:
        """Raise ParameterError naming the first bad field."""
        if self.outer not in OUTER:
            raise ParameterError(f"boundary outer = {self.outer!r} is not known: use one of {OUTER}")
        if self.rear not in REAR:
            raise ParameterError(f"boundary rear = {self.rear!r} is not known: use one of {REAR}")
        if self.axis not in AXIS:
            raise ParameterError(f"boundary axis = {self.axis!r} is not known: use one of {AXIS}")
        if self.radius is not None and not (np.isfinite(self.radius) and self.radius > 0.0):
            raise ParameterError(f"boundary radius = {self.radius!r} is out of range: it must be a "
                                 "finite number > 0 (or None: the lattice's outer edge)")
        if geometry == "axisymmetric" and self.axis != "mirror":
            raise ParameterError(
                f"boundary axis = {self.axis!r} is out of range: axisymmetric targets need 'mirror'")


def outer_radius(x: np.ndarray, dx0: np.ndarray) -> float:
    """Outer edge of a lattice, max_i (r_i + dx0_i / 2) [m]."""
    return float(np.max(x[:, 0] + 0.5 * dx0))


def rear_mask(x: np.ndarray, dx0: np.ndarray) -> np.ndarray:
    """Particles of the last row: z_i + dx0_i/2 within dx0_i/4 of max_j (z_j + dx0_j/2). (N,) bool.

    The tolerance is a quarter spacing because the cells at a lattice edge need not be square
    (dx0 = sqrt(area) then differs from the row height), while the next row is a whole spacing back.
    """
    edge = x[:, 1] + 0.5 * dx0
    return edge >= edge.max() - 0.25 * dx0
