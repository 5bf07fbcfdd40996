"""Point geometry: nose length, exact volume, mass, and every bad-geometry message."""

import dataclasses
import math

import pytest
from scipy.integrate import quad

from meshes import (GeometryError, OgiveParams, analytic_volume, arc_centre, forrestal_1996,
                    nose_length, outer_radius)

F = forrestal_1996()


def test_forrestal_dimensions():
    assert (F.length, F.diameter, F.crh) == (0.0889, 0.0129, 3.0)
    assert (F.bore_diameter, F.bore_depth, F.meplat_radius, F.nose) == (0.00635, 0.0508, 0.0, "tangent")
    with pytest.raises(dataclasses.FrozenInstanceError):
        F.length = 1.0


def test_nose_length_hand_value():
    # R = 3 * 12.9 = 38.7 mm, L_n = sqrt(38.7^2 - 32.25^2) mm = 21.3922 mm
    assert nose_length(F) == pytest.approx(math.sqrt(38.7**2 - 32.25**2) * 1e-3, rel=1e-12)
    assert nose_length(F) == pytest.approx(21.3922e-3, abs=1e-7)


def test_arc_passes_through_tip_and_is_tangent_to_shank():
    rc, zc = arc_centre(F)
    assert math.hypot(0.0 - rc, 0.0 - zc) == pytest.approx(F.ogive_radius, rel=1e-12)
    # tangency: the shank point (d/2, -L_n) is at distance R and level with the centre
    assert math.hypot(F.radius - rc, -nose_length(F) - zc) == pytest.approx(F.ogive_radius, rel=1e-12)
    assert zc == -nose_length(F)


def _quad_volume(p):
    """Independent volume: pi int r(z)^2 dz numerically, minus the bore cylinder."""
    zc = -nose_length(p)
    v = quad(lambda z: math.pi * float(outer_radius(p, z)) ** 2, -p.length, 0.0, points=[zc],
             epsabs=0.0, epsrel=1e-12, limit=200)[0]
    return v - math.pi * (0.5 * p.bore_diameter) ** 2 * p.bore_depth


@pytest.mark.parametrize("p", [
    F,
    dataclasses.replace(F, bore_diameter=0.0, bore_depth=0.0),
    dataclasses.replace(F, meplat_radius=0.002),
    dataclasses.replace(F, crh=1.0),
    dataclasses.replace(F, crh=6.0, length=0.2),
])
def test_analytic_volume_against_quadrature(p):
    assert analytic_volume(p) == pytest.approx(_quad_volume(p), rel=1e-9)


def test_hemisphere_limit():
    """CRH 0.5 is a hemispherical nose: (2/3) pi a^3 + pi a^2 (L - a)."""
    a, big_l = 0.01, 0.05
    p = OgiveParams(length=big_l, diameter=2 * a, crh=0.5)
    assert nose_length(p) == pytest.approx(a, rel=1e-12)
    assert analytic_volume(p) == pytest.approx(2 / 3 * math.pi * a**3 + math.pi * a**2 * (big_l - a),
                                               rel=1e-12)


def test_meplat_is_truncated_ogive():
    p = dataclasses.replace(F, meplat_radius=0.002)
    assert float(outer_radius(p, 0.0)) == pytest.approx(0.002, rel=1e-9)
    assert nose_length(p) < nose_length(F)


def test_forrestal_mass():
    # physics notes: these dimensions at 7850 kg/m^3 give about 0.0686 kg
    assert 7850.0 * analytic_volume(F) == pytest.approx(0.0686, rel=0.01)


BAD = [
    ("crh", dict(crh=0.3)),
    ("crh", dict(crh=float("nan"))),
    ("bore_diameter", dict(bore_diameter=0.0129)),
    ("bore_diameter", dict(bore_diameter=0.02)),
    ("bore_depth", dict(bore_depth=0.0889 - 0.0213)),       # reaches into the nose
    ("length", dict(length=0.02)),                            # nose longer than the body
    ("meplat_radius", dict(meplat_radius=0.00645)),
    ("meplat_radius", dict(meplat_radius=-1e-4)),
    ("length", dict(length=0.0)),
    ("length", dict(length=-0.1)),
    ("diameter", dict(diameter=0.0)),
    ("bore_diameter", dict(bore_diameter=-0.001)),
    ("bore_depth", dict(bore_depth=-0.001)),
    ("bore_diameter", dict(bore_depth=0.0)),                  # a bore without depth
    ("nose", dict(nose="parabolic")),
]


@pytest.mark.parametrize("name, change", BAD)
def test_bad_geometry_names_the_parameter(name, change):
    p = dataclasses.replace(F, **change)
    with pytest.raises(GeometryError, match=name) as info:
        p.validate(size=1e-3)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("size", [0.0, -1e-3, 0.007, float("inf")])
def test_bad_size(size):
    with pytest.raises(GeometryError, match="size"):
        F.validate(size=size)


def test_good_geometry_passes():
    F.validate(size=1e-3)
    F.validate(size=F.radius)
    dataclasses.replace(F, bore_depth=F.length - nose_length(F)).validate(size=1e-3)  # bore to the nose
    dataclasses.replace(F, bore_diameter=0.0, bore_depth=0.0, meplat_radius=0.003).validate()
