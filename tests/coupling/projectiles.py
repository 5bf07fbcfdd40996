"""Checks shared by the tests of the built-in scenes of measured shots (not a test module)."""

import pytest


def assert_solid_crh3_rod(p, diameter: float, mass: float, nose: float, shank: float,
                          tol: float) -> None:
    """The scene's projectile ``p`` (``coupling.sections.ProjectileSpec``) is the paper's rigid,
    solid CRH 3 tangent-ogive rod: diameter [m] and mass [kg] exactly, nose and shank lengths
    [m] to ``tol`` [m] (the precision the paper prints them to)."""
    assert (p.diameter, p.crh, p.nose, p.mass, p.model) == (diameter, 3.0, "tangent", mass, "rigid")
    assert p.bore_diameter == 0.0 and p.bore_depth == 0.0                   # solid
    assert p.nose_length() == pytest.approx(nose, abs=tol)
    assert p.length - p.nose_length() == pytest.approx(shank, abs=tol)
