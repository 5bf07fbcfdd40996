"""Ogive-nose projectile geometry: parameters, validation, nose length and exact volume.

Coordinates are the axisymmetric half-section ``(r, z)``, ``r >= 0``. The nose tip is at
``z = 0`` and the body extends to ``z = -length`` (the projectile points in +z, the flight
direction). All lengths in metres.

Tangent ogive (Forrestal et al. 1996): the nose profile is a circular arc of radius
``R = crh * d`` tangent to the shank at ``z = -L_n``; its centre is at
``(r_c, z_c) = (d/2 - R, -L_n)`` (on the far side of the axis for CRH > 0.5) and::

    L_n = sqrt(R**2 - (R - d/2)**2)                              (sharp tip on the axis)

Blunt tip (meplat): we keep the *same* tangent arc (same R, still tangent to the shank) and
truncate it where it reaches ``r = meplat_radius = a``; the flat disc of radius ``a`` is the
tip face at ``z = 0``. The nose is then shorter, the overall length stays ``length`` (so the
shank gets longer)::

    L_n = sqrt(R**2 - (R - d/2 + a)**2)                          (truncated tangent ogive)

The bore is a cylindrical hole on the axis, open at the rear face ``z = -length``, of diameter
``bore_diameter`` reaching to ``z = -length + bore_depth``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

from .errors import GeometryError

#: Nose shapes that :func:`meshes.mesh_projectile` can build.
NOSE_SHAPES = ("tangent",)
#: A blunt tip narrower than this fraction of the shank radius is refused (gmsh grades the mesh
#: down to the meplat width: 1e-12 m gives 16x the elements, 1e-15 m fails).
MIN_MEPLAT_FRACTION = 0.01
#: Upper bound on the triangles of a half-section, 2 length radius / size^2.
MAX_ELEMENTS = 2e6


@dataclass(frozen=True)
class OgiveParams:
    """An ogive-nose projectile with an optional blunt tip and rear bore (SI units).

    Attributes
    ----------
    length : overall length, tip to rear face [m]
    diameter : shank diameter d [m]
    crh : calibre radius head psi, the ogive radius in diameters, R = psi d [-] (>= 0.5)
    meplat_radius : radius of the flat blunt tip a [m] (0: sharp tip), 0 <= a < d/2
    bore_diameter : diameter of the rear bore [m] (0: no bore), < d
    bore_depth : depth of the rear bore from the rear face [m] (0: no bore), <= length - L_n
    nose : nose shape, one of :data:`NOSE_SHAPES`
    """

    length: float
    diameter: float
    crh: float
    meplat_radius: float = 0.0
    bore_diameter: float = 0.0
    bore_depth: float = 0.0
    nose: str = "tangent"

    @property
    def radius(self) -> float:
        """Shank radius d/2 [m]."""
        return 0.5 * self.diameter

    @property
    def ogive_radius(self) -> float:
        """Ogive arc radius R = crh * d [m]."""
        return self.crh * self.diameter

    @property
    def has_bore(self) -> bool:
        """True when the projectile has a rear bore (both bore values > 0)."""
        return self.bore_diameter > 0.0 and self.bore_depth > 0.0

    def as_dict(self) -> dict:
        """The parameters as a plain dict (for hashing, TOML and JSON)."""
        return asdict(self)

    def validate(self, size: float | None = None) -> None:
        """Raise :class:`GeometryError` (one line: parameter, value, allowed range) if invalid.

        ``size`` is the target element size [m]; when given it must be > 0 and <= d/2.
        """
        if self.nose not in NOSE_SHAPES:
            raise GeometryError(
                f"nose = {self.nose!r} is not a known nose shape: allowed are {', '.join(NOSE_SHAPES)}")
        for name in ("length", "diameter", "crh", "meplat_radius", "bore_diameter", "bore_depth"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise GeometryError(f"{name} = {value!r} is not a number: it must be a number "
                                    "(lengths in m, crh in diameters)")
        for name in ("length", "diameter"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise GeometryError(f"{name} = {value!r} is out of range: the {name} must be > 0 [m]")
        if not (math.isfinite(self.crh) and self.crh >= 0.5):
            raise GeometryError(f"crh = {self.crh!r} is out of range: the CRH must be >= 0.5")
        a, rad = self.meplat_radius, self.radius
        if not (math.isfinite(a) and 0.0 <= a < rad):
            raise GeometryError(
                f"meplat_radius = {a!r} is out of range: it must be >= 0 and < the radius {rad:g} m")
        if 0.0 < a < MIN_MEPLAT_FRACTION * rad:
            raise GeometryError(
                f"meplat_radius = {a!r} is out of range: it must be 0 (sharp tip) or >= "
                f"{MIN_MEPLAT_FRACTION:g} x the radius = {MIN_MEPLAT_FRACTION * rad:g} m")
        for name in ("bore_diameter", "bore_depth"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise GeometryError(f"{name} = {value!r} is out of range: it must be >= 0 [m]")
        if self.bore_diameter >= self.diameter:
            raise GeometryError(
                f"bore_diameter = {self.bore_diameter!r} is out of range: it must be < the diameter "
                f"{self.diameter:g} m")
        if (self.bore_diameter > 0.0) != (self.bore_depth > 0.0):
            raise GeometryError(
                f"bore_diameter = {self.bore_diameter!r} with bore_depth = {self.bore_depth!r}: "
                "give both > 0 for a bore or both = 0 for none")
        ln = nose_length(self)
        if not ln < self.length:
            raise GeometryError(
                f"length = {self.length!r} is out of range: it must be > the nose length {ln:g} m "
                f"(crh = {self.crh:g}, diameter = {self.diameter:g} m)")
        shank = self.length - ln
        if self.bore_depth > shank * (1.0 + 1e-12):
            raise GeometryError(
                f"bore_depth = {self.bore_depth!r} is out of range: it must be <= length - nose length "
                f"= {shank:g} m (the bore may not reach into the nose)")
        if size is not None:
            if not (math.isfinite(size) and size > 0.0):
                raise GeometryError(f"size = {size!r} is out of range: the element size must be > 0 [m]")
            smallest = math.sqrt(2.0 * self.length * rad / MAX_ELEMENTS)
            if size < smallest:
                raise GeometryError(
                    f"size = {size!r} is out of range: the element size must be >= {smallest:g} m "
                    f"(at most about {MAX_ELEMENTS:.0e} elements)")
            if size > rad:
                raise GeometryError(
                    f"size = {size!r} is out of range: the element size must be <= the radius {rad:g} m")


def forrestal_1996() -> OgiveParams:
    """The projectile of Forrestal et al. (1996), Int. J. Impact Engng 18(5):465-476.

    Tangent ogive, CRH 3.0, overall length 88.9 mm, shank diameter 12.9 mm, rear bore
    6.35 mm diameter x 50.8 mm deep, sharp tip. At 7850 kg/m^3 its mass is about 0.0686 kg
    (the experiment's 0.064 kg needs an effective density, see shared physics notes).
    """
    return OgiveParams(length=0.0889, diameter=0.0129, crh=3.0, meplat_radius=0.0,
                       bore_diameter=0.00635, bore_depth=0.0508, nose="tangent")


def nose_length(p: OgiveParams) -> float:
    """Axial length of the nose L_n [m], tip (or meplat face) to the shank tangency.

    ``L_n = sqrt(R^2 - (R - d/2 + a)^2)`` with ``R = crh d`` and ``a`` the meplat radius
    (``a = 0``: the classical tangent-ogive nose length).
    """
    big_r = p.ogive_radius
    c = big_r - p.radius + p.meplat_radius
    return math.sqrt(max(big_r * big_r - c * c, 0.0))


def arc_centre(p: OgiveParams) -> tuple[float, float]:
    """Centre (r_c, z_c) of the ogive arc [m]: ``(d/2 - R, -L_n)``."""
    return p.radius - p.ogive_radius, -nose_length(p)


def outer_radius(p: OgiveParams, z: np.ndarray) -> np.ndarray:
    """Outer profile r(z) [m] of the body of revolution for ``-length <= z <= 0``.

    Shank: ``r = d/2``; nose: ``r = r_c + sqrt(R^2 - (z - z_c)^2)``. Shape of ``z`` kept.
    """
    z = np.asarray(z, dtype=np.float64)
    rc, zc = arc_centre(p)
    big_r = p.ogive_radius
    nose = rc + np.sqrt(np.maximum(big_r**2 - (z - zc) ** 2, 0.0))
    return np.where(z <= zc, p.radius, nose)


def analytic_volume(p: OgiveParams) -> float:
    """Exact volume [m^3] of the body of revolution minus the bore.

    ``V = pi int_0^{L_n} r(s)^2 ds + pi (d/2)^2 (length - L_n) - pi (d_b/2)^2 h_b`` with the nose
    profile ``r(s) = sqrt(R^2 - s^2) - c``, ``c = R - d/2``, s measured from the shank tangency;
    in closed form::

        int_0^L r^2 ds = (R^2 + c^2) L - L^3/3 - c (L sqrt(R^2 - L^2) + R^2 asin(L/R))
    """
    big_r, ln = p.ogive_radius, nose_length(p)
    c = big_r - p.radius
    nose = (big_r**2 + c**2) * ln - ln**3 / 3.0 - c * (
        ln * math.sqrt(max(big_r**2 - ln**2, 0.0)) + big_r**2 * math.asin(min(ln / big_r, 1.0)))
    shank = p.radius**2 * (p.length - ln)
    bore = (0.5 * p.bore_diameter) ** 2 * p.bore_depth if p.has_bore else 0.0
    return math.pi * (nose + shank - bore)
