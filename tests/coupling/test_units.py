"""Quantity parsing: SI numbers pass through, strings with units are converted, bad units fail."""

import pytest

from coupling import units
from coupling.errors import SceneError
from coupling.units import parse_quantity


@pytest.mark.parametrize("text, dimension, si", [
    ("14 MPa", "stress", 14e6),
    ("12.9 mm", "length", 0.0129),
    ("670 m/s", "velocity", 670.0),
    ("0.064 kg", "mass", 0.064),
    ("64 g", "mass", 0.064),
    ("2440 kg/m^3", "density", 2440.0),
    ("2.44 g/cm^3", "density", 2440.0),
    ("1.5 ms", "time", 1.5e-3),
    ("200 GPa", "stress", 200e9),
    ("1.126 km/s", "velocity", 1126.0),
    ("3e-3 m", "length", 3e-3),
    ("0.5", "length", 0.5),             # a bare number string is SI
])
def test_strings_with_units_convert_to_si(text, dimension, si):
    assert parse_quantity(text, dimension, "k") == pytest.approx(si, rel=1e-12)


def test_numbers_are_si():
    assert parse_quantity(670, "velocity", "impact.velocity") == 670.0
    assert parse_quantity(0.0129, "length", "projectile.diameter") == 0.0129


def test_constants():
    assert 14 * units.MPa == 14e6 and 12.9 * units.mm == pytest.approx(0.0129)
    assert units.us == 1e-6 and units.g == 1e-3 and units.GPa == 1e9


@pytest.mark.parametrize("value, message", [
    ("14 MPA", "did you mean 'MPa'"),     # case typo
    ("14 mm", "'mm' is a length unit"),   # wrong dimension
    ("14 furlongs", "Pa, kPa, MPa, GPa"),  # unknown unit lists the accepted ones
    ("fourteen MPa", "not a quantity"),
    (True, "not a number"),
    ([14], "not a number"),
])
def test_bad_quantities_name_the_key_and_accepted_units(value, message):
    with pytest.raises(SceneError) as info:
        parse_quantity(value, "stress", "target.material.fc")
    text = str(info.value)
    assert text.startswith("target.material.fc = ") and message in text
    assert "\n" not in text


def test_infinite_is_rejected():
    with pytest.raises(SceneError, match="not finite"):
        parse_quantity(float("inf"), "length", "target.dx")
