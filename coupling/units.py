"""SI unit constants and the parser for quantities written with units in scenes.

Inside the code everything is SI (m, kg, s, Pa, J). Conversions happen only at the edges:
``depth / mm`` on the way out, :func:`parse_quantity` on the way in.

>>> parse_quantity("14 MPa", "stress", "target.material.fc")
14000000.0
>>> parse_quantity("12.9 mm", "length", "projectile.diameter")
0.0129
"""

from __future__ import annotations

import math
import re

from .errors import SceneError

# --- SI multiples ------------------------------------------------------------------------
m = 1.0
mm = 1e-3
cm = 1e-2
um = 1e-6
km = 1e3
inch = 0.0254

s = 1.0
ms = 1e-3
us = 1e-6
ns = 1e-9

kg = 1.0
g = 1e-3

Pa = 1.0
kPa = 1e3
MPa = 1e6
GPa = 1e9

N = 1.0
kN = 1e3
J = 1.0
kJ = 1e3

rad = 1.0
deg = math.pi / 180.0

# --- accepted unit spellings per dimension (factor to SI) --------------------------------
_DENSITY = {
    "kg/m^3": 1.0, "kg/m3": 1.0, "kg/m**3": 1.0, "g/cm^3": 1e3, "g/cm3": 1e3, "g/cc": 1e3,
}

UNITS: dict[str, dict[str, float]] = {
    "length": {"m": m, "cm": cm, "mm": mm, "um": um, "km": km, "in": inch},
    "mass": {"kg": kg, "g": g},
    "time": {"s": s, "ms": ms, "us": us, "ns": ns},
    "velocity": {"m/s": 1.0, "km/s": 1e3, "mm/us": 1e3, "mm/ms": 1.0, "ft/s": 0.3048},
    "stress": {"Pa": Pa, "kPa": kPa, "MPa": MPa, "GPa": GPa},
    "density": _DENSITY,
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0},
    "energy": {"J": J, "kJ": kJ},
    "force": {"N": N, "kN": kN},
    "angle": {"rad": rad, "deg": deg},
    "strain_rate": {"1/s": 1.0, "1/ms": 1e3, "1/us": 1e6},
    "dimensionless": {"": 1.0},
}

_NUMBER_UNIT = re.compile(
    r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S*)\s*$"
)


def accepted_units(dimension: str) -> str:
    """The accepted unit spellings of ``dimension`` as a comma-separated string."""
    return ", ".join(u for u in UNITS[dimension] if u) or "(no unit)"


def parse_quantity(value: object, dimension: str, key: str) -> float:
    """Convert a scene value to SI.

    Parameters
    ----------
    value : a number (taken as SI already) or a string ``"<number> <unit>"``, e.g. ``"14 MPa"``,
        ``"670 m/s"``, ``"2440 kg/m^3"``, ``"1.5 ms"``. A string without a unit is SI.
    dimension : one of :data:`UNITS` (``"length"``, ``"mass"``, ``"time"``, ``"velocity"``,
        ``"stress"``, ``"density"``, ...).
    key : the scene key (``section.key``), named in the error message.

    Returns
    -------
    float : the value in SI units.

    Raises
    ------
    SceneError : a unit of the wrong dimension, an unknown unit (units are case-sensitive:
        ``"14 MPA"`` is an error), a malformed string, a bool, or a non-finite number.
    """
    if dimension not in UNITS:
        raise KeyError(f"unknown dimension {dimension!r}; known: {', '.join(UNITS)}")
    if isinstance(value, bool):
        raise SceneError(f"{key} = {value!r} is not a number: expected a {dimension}"
                         f" (a number in SI or a string with one of: {accepted_units(dimension)})")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        match = _NUMBER_UNIT.match(value)
        if match is None:
            raise SceneError(f"{key} = {value!r} is not a quantity: expected '<number> <unit>'"
                             f" with a {dimension} unit, one of: {accepted_units(dimension)}")
        number, unit = match.groups()
        table = {"": 1.0, **UNITS[dimension]}
        if unit not in table:
            other = [dim for dim, units in UNITS.items() if unit in units and dim != dimension]
            close = [u for u in table if u and u.lower() == unit.lower()]
            if other and unit:
                hint = f" ({unit!r} is a {other[0]} unit)"
            elif close:
                hint = f" (units are case-sensitive: did you mean {close[0]!r}?)"
            else:
                hint = ""
            raise SceneError(f"{key} = {value!r} has the wrong or an unknown unit{hint}:"
                             f" a {dimension} takes one of: {accepted_units(dimension)}")
        out = float(number) * table[unit]
    else:
        raise SceneError(f"{key} = {value!r} is not a number: expected a {dimension}"
                         f" (a number in SI or a string with one of: {accepted_units(dimension)})")
    if not math.isfinite(out):
        raise SceneError(f"{key} = {value!r} is not finite: expected a finite {dimension}")
    return out
