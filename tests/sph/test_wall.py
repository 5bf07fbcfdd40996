"""Wall particles alone (no penalty contact) stopping a column that strikes them head on.

A laterally confined column (axisymmetric, axis mirror and confined outer wall: uniaxial
strain) moves at -v0 onto three layers of wall particles below z = 0 (sph.wall, at rest, normal
+z). Behind the reflected wave the column is at rest and the wall carries the ring force
``rho c_L v0 pi W^2`` (the acoustic impedance times the particle velocity, exact for a linear
elastic column at small strain). The question for the penetration runs is whether the wall
alone keeps particle centres out of the body.
"""

import numpy as np
import pytest

from sph import Boundary, SPHNumerics, Target
from sph.materials import song_cai_2003
from tests.sph.helpers import block, flat_wall, paper_elastic

DX = 1e-3
W = 8 * DX          # column radius [m]
H = 40 * DX         # column length [m]
C_L = 3831.0        # the paper's elastic longitudinal wave speed [m/s] (helpers.paper_elastic)


def _strike(mat, v0, t_end):
    """Run the column onto the wall until t_end [s]; returns (target, ring forces on the
    wall (steps,) [N], the lowest particle z seen at any step [m])."""
    parts = block(W, H, DX, mat)
    parts.v[:, 1] = -v0
    wall = flat_wall(W, DX)
    num = SPHNumerics(viscosity_switch="cullen_dehnen", smoothing="density", wall_viscosity=0.0)
    tgt = Target(parts, mat, numerics=num, boundary=Boundary(outer="confined"), wall=wall)
    forces, zmin = [], np.inf
    while tgt.t < t_end:
        tgt.step()
        assert tgt.check_finite() is None
        forces.append(-float(tgt.wall_forces()[:, 1].sum()))
        zmin = min(zmin, float(tgt.state.x[:, 1].min()))
    return tgt, np.array(forces), zmin


def test_wall_stops_an_elastic_column_with_the_acoustic_traction():
    """50 m/s (strain 1.3 %): the mean wall force over the last fifth of the run (the wave has
    reflected and run 0.6 H back) within 2 % of rho c_L v0 pi W^2 (the small-strain answer; the
    finite strain and the front's ringing are each below 1.5 %); no centre closer to the wall
    than a quarter spacing; the column behind the wall at rest to 1 % of v0."""
    v0 = 50.0
    tgt, f, zmin = _strike(paper_elastic(), v0, 0.8 * H / C_L)
    ref = paper_elastic().rho0 * C_L * v0 * np.pi * W ** 2
    assert np.mean(f[int(0.8 * len(f)):]) == pytest.approx(ref, rel=0.02)
    assert zmin > 0.25 * DX
    x, v = tgt.state.x, tgt.state.v
    near = (x[:, 1] > 5 * DX) & (x[:, 1] < 15 * DX)
    assert abs(float(v[near, 1].mean())) < 0.01 * v0


@pytest.mark.xfail(strict=True, reason="known limit (docs/results.md, 'Who stops the "
                   "projectile'): crushed HJC concrete compacts 15 % at 0.8 GPa, so the kernel "
                   "barrier of fixed wall particles is passed before the pressure builds; the "
                   "penetration runs rely on the penalty backstop there")
def test_wall_alone_keeps_hjc_concrete_out_at_670():
    """The paper's HJC concrete at 670 m/s, the wall particles alone: no particle centre may
    cross the wall's surface z = 0 (measured: the lowest centre reaches -5.5 dx)."""
    _, _, zmin = _strike(song_cai_2003(), 670.0, 0.8 * H / C_L)
    assert zmin > 0.0
