"""Wall particles alone (no penalty contact) stopping a column that strikes them head on.

A laterally confined column (axisymmetric, axis mirror and confined outer wall: uniaxial
strain) moves at -v0 onto three layers of wall particles below z = 0 (sph.wall, at rest, normal
+z). Behind the reflected wave the column is at rest and the wall carries the ring force
``rho c_L v0 pi W^2`` (the acoustic impedance times the particle velocity, exact for a linear
elastic column at small strain). The question for the penetration runs is whether the wall
alone keeps particle centres out of the body.
"""

import numba
import numpy as np
import pytest

from sph import Boundary, SPHNumerics, Target
from sph.materials import song_cai_2003
from tests.sph.helpers import block, flat_wall, paper_elastic

DX = 1e-3
W = 8 * DX          # column radius [m]
H = 40 * DX         # column length [m]
C_L = 3831.0        # the paper's elastic longitudinal wave speed [m/s] (helpers.paper_elastic)
#: the scenes' numerics, no wall viscosity (the wall alone must hold the column); every test
#: runs with both of the wall's stresses (sph.wall: the target particle's image, or the stress
#: extrapolated to the wall particle)
WALL_STRESSES = ("image", "extrapolated")


def _numerics(wall_stress):
    return SPHNumerics(viscosity_switch="cullen_dehnen", smoothing="density", wall_viscosity=0.0,
                       wall_stress=wall_stress)


def _strike(mat, v0, t_end, wall_stress):
    """Run the column onto the wall until t_end [s]; returns (target, ring forces on the
    wall (steps,) [N], the lowest particle z seen at any step [m])."""
    parts = block(W, H, DX, mat)
    parts.v[:, 1] = -v0
    wall = flat_wall(W, DX)
    tgt = Target(parts, mat, numerics=_numerics(wall_stress), boundary=Boundary(outer="confined"),
                 wall=wall)
    forces, zmin = [], np.inf
    while tgt.t < t_end:
        tgt.step()
        assert tgt.check_finite() is None
        forces.append(-float(tgt.wall_forces()[:, 1].sum()))
        zmin = min(zmin, float(tgt.state.x[:, 1].min()))
    return tgt, np.array(forces), zmin


@pytest.mark.parametrize("wall_stress", WALL_STRESSES)
def test_wall_stops_an_elastic_column_with_the_acoustic_traction(wall_stress):
    """50 m/s (strain 1.3 %): the mean wall force over the last fifth of the run (the wave has
    reflected and run 0.6 H back) within 2 % of rho c_L v0 pi W^2 (the small-strain answer; the
    finite strain and the front's ringing are each below 1.5 %); no centre closer to the wall
    than a quarter spacing; the column behind the wall at rest to 1 % of v0."""
    v0 = 50.0
    tgt, f, zmin = _strike(paper_elastic(), v0, 0.8 * H / C_L, wall_stress)
    ref = paper_elastic().rho0 * C_L * v0 * np.pi * W ** 2
    assert np.mean(f[int(0.8 * len(f)):]) == pytest.approx(ref, rel=0.02)
    assert zmin > 0.25 * DX
    x, v = tgt.state.x, tgt.state.v
    near = (x[:, 1] > 5 * DX) & (x[:, 1] < 15 * DX)
    assert abs(float(v[near, 1].mean())) < 0.01 * v0


@pytest.mark.parametrize("wall_stress", WALL_STRESSES)
def test_wall_alone_keeps_hjc_concrete_out_at_670(wall_stress):
    """The paper's HJC concrete at 670 m/s (about 5 GPa behind the reflected shock), the wall
    particles alone: no particle centre may cross the wall's surface z = 0. (With the
    normal-only wall pair of earlier versions the unbalanced hoop force drove particles next to
    the axis sideways at 300-700 m/s and through the wall, the lowest centre 5.5 dx inside it;
    the planar column was held. Now the lowest centre stays about 0.35 dx above the wall.)"""
    _, _, zmin = _strike(song_cai_2003(), 670.0, 0.8 * H / C_L, wall_stress)
    assert zmin > 0.0


@pytest.mark.parametrize("wall_stress", WALL_STRESSES)
def test_wall_row_balances_the_hoop_force(wall_stress):
    """A compressed elastic column at rest on the wall (uniform pressure p = 3.2 GPa, confined,
    axisymmetric): a uniform stress is an equilibrium, so the radial force on each ring is a
    discretisation error. The rings next to the wall must balance their hoop force
    p / (rho r) as the bulk does: the radial acceleration of each ring of the wall row at most a
    tenth of it (an error of that size at the nose is a tenth of the flow-diverting force;
    measured: 3-7 % with the free-slip image, 14-17 % with the normal-only wall pair of earlier
    versions, whose missing radial balance pushed the row outwards)."""
    mat = paper_elastic()
    parts = block(W, 20 * DX, DX, mat)
    parts.rho[:] *= 1.2
    parts.m[:] *= 1.2
    tgt = Target(parts, mat, numerics=_numerics(wall_stress), boundary=Boundary(outer="confined"),
                 wall=flat_wall(W, DX))
    tgt.step()                       # the first step sets the stress from the density
    t1, v1 = tgt.t, tgt.state.v.copy()
    tgt.step()
    a_r = (tgt.state.v[:, 0] - v1[:, 0]) / (tgt.t - t1)
    x, p, rho = tgt.state.x, tgt.state.p, tgt.state.rho
    row = x[:, 1] < DX
    hoop = p[row] / (rho[row] * x[row, 0])
    assert np.all(np.abs(a_r[row]) < 0.1 * hoop)


@pytest.mark.parametrize("wall_stress", WALL_STRESSES)
def test_wall_results_do_not_depend_on_thread_count(wall_stress):
    """40 steps of the HJC column striking the wall at 670 m/s with 1 and with 2 numba threads:
    bit-identical states and wall forces (the wall's loops write only their own rows)."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    old = numba.get_num_threads()
    out = []
    try:
        for nt in (1, 2):
            numba.set_num_threads(nt)
            parts = block(W, H, DX, song_cai_2003())
            parts.v[:, 1] = -670.0
            tgt = Target(parts, song_cai_2003(), numerics=_numerics(wall_stress),
                         boundary=Boundary(outer="confined"), wall=flat_wall(W, DX))
            tgt.serial_below = 0                 # use the threads even for this small target
            for _ in range(40):
                tgt.step()
            out.append((tgt.get_state(), tgt.wall_forces().copy()))
    finally:
        numba.set_num_threads(old)
    for k in out[0][0]:
        np.testing.assert_array_equal(out[0][0][k], out[1][0][k], err_msg=k)
    np.testing.assert_array_equal(out[0][1], out[1][1])
