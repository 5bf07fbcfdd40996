"""The Target stepper: elastic wave, patch tests, axis, conservation, checkpoints, errors."""

import math

import numba
import numpy as np
import pytest

from sph import Boundary, ParameterError, SPHNumerics, Target

from .helpers import (RHO_PAPER, block, join, paper_elastic, rear_wave_run, row_profile)


# ----------------------------------------------------------------------------- elastic wave
@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_uniaxial_strain_wave_speed_and_amplitude(geometry):
    """Arrival at c_L = sqrt((K + 4G/3)/rho) = 3831 m/s within 2 %; sigma_zz = -rho c_L v0 within 5 %.

    A laterally confined column (axis mirror + confined outer wall) moving at v0 = 10 m/s is
    stopped at its fixed rear row; the front (v_z = v0/2) is tracked over ~130 mm of travel.
    """
    mat = paper_elastic()
    c_l = mat.sound_speed
    assert c_l == pytest.approx(3831.1, abs=0.1)
    v0, dx, length = 10.0, 1e-3, 0.2
    tgt, t, zf = rear_wave_run(geometry, dx=dx, length=length, v0=v0)
    speed = -np.polyfit(t[2:], zf[2:], 1)[0]
    assert abs(speed / c_l - 1.0) < 0.02, speed
    # behind the front (away from it and from the fixed rear rows): uniform uniaxial stress
    z = tgt.state.x[:, 1]
    behind = (z > zf[-1] + 15 * dx) & (z < length - 15 * dx)
    assert behind.sum() > 100
    szz = tgt.state.s[behind, 1] - tgt.state.p[behind]
    expected = -RHO_PAPER * c_l * v0
    assert abs(szz.mean() / expected - 1.0) < 0.05
    assert np.abs(tgt.state.v[behind, 1]).max() < 0.05 * v0   # brought to rest
    # lateral stress of uniaxial strain: sigma_rr = sigma_tt = (K - 2G/3)/(K + 4G/3) sigma_zz
    k, g = mat.bulk_modulus, mat.shear_modulus
    srr = tgt.state.s[behind, 0] - tgt.state.p[behind]
    assert srr.mean() == pytest.approx((k - 2 * g / 3) / (k + 4 * g / 3) * szz.mean(), rel=0.05)


# ----------------------------------------------------------------------------- patch tests
@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_constant_stress_patch_has_zero_interior_acceleration(geometry):
    """A uniform stress (sigma_rr = sigma_tt, sigma_rz = 0 in axisymmetry; any in planar) is in
    equilibrium: interior accelerations vanish to round-off, next to the axis too."""
    mat = paper_elastic()
    dx = 1e-3
    if geometry == "axisymmetric":       # axis mirror and confined wall: a complete stencil
        parts = block(10 * dx, 20 * dx, dx, mat, geometry)
        tgt = Target(parts, mat, boundary=Boundary(outer="confined"), geometry=geometry)
        rlo, rhi = -1.0, 11.0
    else:                                # a free planar block (a shear stress breaks mirrors)
        parts = block(20 * dx, 20 * dx, dx, mat, geometry)
        tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry=geometry)
        rlo, rhi = 4.0, 16.0
    st = tgt.state
    st.p[:] = 1e8
    st.s[:, 0] = 1e7
    st.s[:, 1] = -2e7
    st.s[:, 2] = 1e7
    if geometry == "planar":
        st.s[:, 3] = 3e7
    tgt.compute_rates()
    zi, ri = st.x[:, 1] / dx, st.x[:, 0] / dx
    # particles whose neighbours all have the bulk gradient correction
    interior = (zi > 4) & (zi < 16) & (ri > rlo) & (ri < rhi)
    scale = 1e8 / (RHO_PAPER * dx)        # acceleration of a 1e8 Pa jump over one spacing
    away = interior & (ri > 3) & (ri < 7)  # outside the axis and wall images' reach
    assert np.abs(st.a[away]).max() < 1e-12 * scale
    # next to the axis (and the wall) the conjugate operators leave a small radial residual (the
    # image pairs carry no force for an isotropic stress): measured 0.025 (r = dx/2), 0.008
    # (3 dx/2), 0.001 (wall) of scale,
    # i.e. a static strain error ~ 0.025 p / (rho c^2); the z-component stays exact
    assert np.abs(st.a[interior, 0]).max() < 0.03 * scale
    assert np.abs(st.a[interior, 1]).max() < 1e-12 * scale
    # and a linear pressure p = p0 (1 + z / L): a_z = -dp/dz / rho (within the lattice constant)
    st.s[:] = 0.0
    st.p[:] = 1e8 * (1.0 + st.x[:, 1] / (20 * dx))
    tgt.compute_rates()
    exact = -1e8 / (20 * dx) / RHO_PAPER
    np.testing.assert_allclose(st.a[interior, 1], exact, rtol=1e-3)   # the axis included
    np.testing.assert_allclose(st.a[away, 0], 0.0, atol=1e-9 * abs(exact))


def test_rigid_rotation_gives_no_strain_rate_and_no_stress():
    """Planar rigid rotation u = -W z, v = W x: d = 0 in the interior, spin w_rz = -W, and the
    stress stays zero over 50 steps (the Jaumann rate adds nothing to a zero stress)."""
    mat = paper_elastic()
    dx = 1e-3
    parts = block(20 * dx, 20 * dx, dx, mat, "planar", origin=(-10 * dx, -10 * dx))
    om = 200.0                                      # [1/s]
    parts.v[:, 0] = -om * parts.x[:, 1]
    parts.v[:, 1] = om * parts.x[:, 0]
    tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry="planar")
    d, w = tgt.strain_rates()
    rad = np.hypot(parts.x[:, 0], parts.x[:, 1])
    interior = rad < 6 * dx
    assert np.abs(d[interior]).max() < 1e-10 * om
    np.testing.assert_allclose(w[interior], -om, rtol=1e-10)
    for _ in range(50):
        tgt.step(1e-8)
    inner = np.hypot(tgt.state.x[:, 0], tgt.state.x[:, 1]) < 6 * dx
    sig = max(np.abs(tgt.state.s[inner]).max(), np.abs(tgt.state.p[inner]).max())
    # scale: the shear stress of a shear strain equal to the rotation angle, G W t = 1.5 MPa. The
    # particles fly straight (no centripetal force), a true strain W^2 t^2 / 2 ~ 5e-9: ~100 Pa.
    assert sig < 1e-3 * mat.shear_modulus * om * tgt.t


def test_expanding_cylinder_hoop_and_radial_rates():
    """u = a r, v = 0 (axisymmetric): e_tt = a exactly, e_rr = a (lattice constant) both next to the
    axis and away from it; e_zz = e_rz = 0 and no spin in the interior."""
    mat = paper_elastic()
    dx = 1e-3
    parts = block(12 * dx, 12 * dx, dx, mat, "axisymmetric")
    a = 100.0
    parts.v[:, 0] = a * parts.x[:, 0]
    tgt = Target(parts, mat)
    tgt.compute_rates()                     # the hoop factors g_i of the current positions
    d, w = tgt.strain_rates()
    r, z = parts.x[:, 0] / dx, parts.x[:, 1] / dx
    interior = (z > 3) & (z < 9) & (r < 9)
    near_axis = interior & (r < 2)
    away = interior & (r > 4)
    np.testing.assert_allclose(d[interior, 2], a, rtol=1e-12)
    np.testing.assert_allclose(d[interior, 0], a, rtol=1e-12)
    # the mirror particles make the axis region see the same complete stencil
    assert np.ptp(d[interior, 0]) < 1e-9 * a
    assert near_axis.sum() > 0 and away.sum() > 0
    assert np.abs(d[interior, 1]).max() < 1e-9 * a
    assert np.abs(d[interior, 3]).max() < 1e-9 * a
    assert np.abs(w[interior]).max() < 1e-9 * a


# ----------------------------------------------------------------------------- axis
def test_quiescent_cylinder_stays_at_rest():
    """An unstressed axisymmetric cylinder at rest stays at rest (max |v| < 1e-6 m/s, 300 steps)."""
    mat = paper_elastic()
    dx = 1e-3
    tgt = Target(block(10 * dx, 15 * dx, dx, mat), mat)
    for _ in range(300):
        tgt.step()
    assert np.abs(tgt.state.v).max() < 1e-6
    assert tgt.check_finite() is None


def test_uniform_axial_compression_has_no_axial_jet():
    """A free cylinder (R = 12 dx) moving at v0 stopped by its fixed rear row: the compression
    wave runs up the cylinder and the free outer face releases it, so v_z varies with r
    physically. The axis column must follow the smooth radial trend of its neighbours (a fit
    v_z = a + b r^2 over columns 2-6, v_z being even in r): no axial jet, |v_axis - trend| < 4 %
    of v0 in every row at 4, 8 and 12 us (measured 2.7 %, 1.2 %, 1.2 %)."""
    mat = paper_elastic()
    dx, v0 = 1e-3, 10.0
    parts = block(12 * dx, 60 * dx, dx, mat)
    parts.v[:, 1] = v0
    tgt = Target(parts, mat, boundary=Boundary(outer="free", rear="fixed"))
    r = (np.arange(6) + 0.5) * dx
    fit = np.c_[np.ones(5), r[1:] ** 2]
    for t_check in (4e-6, 8e-6, 12e-6):
        while tgt.t < t_check:
            tgt.step()
        st = tgt.state
        col = np.round(st.x[:, 0] / dx - 0.5).astype(int)
        prof = np.array([row_profile(st.x[col == c], st.v[col == c, 1], dx)[1] for c in range(6)])
        coef = np.linalg.lstsq(fit, prof[1:], rcond=None)[0]
        trend = coef[0] + coef[1] * r[0] ** 2
        jet = np.abs(prof[0] - trend).max()
        assert jet < 0.04 * v0, (t_check, jet)
    assert np.abs(tgt.state.v[:, 0]).max() < 0.3 * v0
    assert tgt.check_finite() is None


# ----------------------------------------------------------------------------- conservation
def _two_blocks(dx=1e-3, v0=200.0):
    """Two elastic axisymmetric blocks, the lower one moving at +v0 towards the upper one."""
    mat = paper_elastic()
    a = block(6 * dx, 6 * dx, dx, mat)
    b = block(8 * dx, 8 * dx, dx, mat, origin=(0.0, 6.6 * dx))
    a.v[:, 1] = v0
    b.v[:, 0] = 0.0
    return mat, join(a, b)


def test_free_impact_conserves_axial_momentum_to_round_off():
    """Free impact of two elastic blocks (axisymmetric, viscosity on): sum m v_z constant to 1e-12
    relative (of sum m |v_z|), with and without artificial stress."""
    for ti in ("none", "artificial_stress"):
        mat, parts = _two_blocks()
        tgt = Target(parts, mat, numerics=SPHNumerics(tensile_instability=ti))
        p0 = tgt.momentum()[1]
        scale = float(np.dot(parts.m, np.abs(parts.v[:, 1])))
        for _ in range(250):
            tgt.step()
        assert tgt.viscous_work() > 0.0                    # the impact was violent enough
        assert abs(tgt.momentum()[1] - p0) < 1e-12 * scale
        assert tgt.check_finite() is None


SWITCHES = ["none", "balsara", "cullen_dehnen", "morris_monaghan", "cullen_dehnen/balsara"]


def _switch_numerics(switch):
    """SPHNumerics of a SWITCHES entry: 'name' or 'name/balsara' (with alpha_floor = 'balsara')."""
    name, _, floor = switch.partition("/")
    return SPHNumerics(viscosity_switch=name, alpha_floor=floor or "constant")


@pytest.mark.parametrize("switch", SWITCHES)
def test_results_do_not_depend_on_thread_count(switch):
    """60 steps of the two-block impact with 1 and with 2 numba threads: bit-identical states
    (with each viscosity switch; the time-dependent alpha is part of the state)."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    old = numba.get_num_threads()
    out = []
    try:
        for nt in (1, 2):
            numba.set_num_threads(nt)
            mat, parts = _two_blocks()
            tgt = Target(parts, mat, numerics=_switch_numerics(switch))
            tgt.serial_below = 0                 # use the threads even for this small target
            for _ in range(60):
                tgt.step()
            out.append(tgt.get_state())
    finally:
        numba.set_num_threads(old)
    for k in out[0]:
        np.testing.assert_array_equal(out[0][k], out[1][k], err_msg=k)


@pytest.mark.parametrize("switch", SWITCHES)
def test_checkpoint_continuation_is_bit_identical(switch):
    """get_state after 40 steps, 40 more steps; a fresh target set_state'd and run 40 steps
    ends bit-identical (each viscosity switch)."""
    mat, parts = _two_blocks()
    nm = _switch_numerics(switch)
    tgt = Target(parts.copy(), mat, numerics=nm)
    for _ in range(40):
        tgt.step()
    snap = tgt.get_state()
    for _ in range(40):
        tgt.step()
    other = Target(parts.copy(), mat, numerics=nm)
    other.set_state(snap)
    for _ in range(40):
        other.step()
    a, b = tgt.get_state(), other.get_state()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_elastic_energy_is_conserved():
    """Elastic two-block impact without viscosity (c_l = c_q = 0), small velocity: the total
    kinetic + internal energy drifts by < 1 % of the initial kinetic energy over 400 steps."""
    mat, parts = _two_blocks(v0=5.0)
    tgt = Target(parts, mat, numerics=SPHNumerics(c_l=0.0, c_q=0.0))
    e0 = tgt.kinetic_energy()
    energies = []
    for _ in range(400):
        tgt.step()
        energies.append(tgt.kinetic_energy() + tgt.internal_energy())
    drift = np.abs(np.array(energies) - e0).max() / e0
    assert drift < 0.01, drift


def test_energies_and_tallies():
    """Kinetic energy, momentum of a uniformly moving planar block; viscous work zero for rigid
    motion; plastic work zero for an elastic material."""
    mat = paper_elastic()
    dx = 1e-3
    parts = block(5 * dx, 5 * dx, dx, mat, "planar")
    parts.v[:, 1] = 3.0
    tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry="planar")
    mass = parts.m.sum()
    assert mass == pytest.approx(RHO_PAPER * 25 * dx * dx)
    assert tgt.kinetic_energy() == pytest.approx(0.5 * mass * 9.0)
    np.testing.assert_allclose(tgt.momentum(), [0.0, 3.0 * mass])
    for _ in range(5):
        tgt.step()
    assert tgt.viscous_work() == 0.0
    assert tgt.plastic_work() == 0.0
    np.testing.assert_allclose(tgt.momentum(), [0.0, 3.0 * mass], rtol=1e-13)


def test_add_forces_is_ring_total():
    """add_forces(f): a += f/m with m the ring mass; a ring-total force F on one particle over dt
    changes the total axial momentum by F dt exactly."""
    mat = paper_elastic()
    tgt = Target(block(4e-3, 4e-3, 1e-3, mat), mat)
    tgt.compute_rates()
    f = np.zeros_like(tgt.state.a)
    f[5, 1] = 100.0
    p0 = tgt.momentum()[1]
    tgt.add_forces(f)
    tgt.advance(1e-8)
    assert tgt.momentum()[1] - p0 == pytest.approx(100.0 * 1e-8, rel=1e-9)


def test_ring_mass_and_area():
    """Ring mass rho0 2 pi r A (axisymmetric), rho0 A (planar); sum = rho0 pi R^2 T."""
    mat = paper_elastic()
    p = block(0.01, 0.02, 1e-3, mat)
    assert p.m.sum() == pytest.approx(RHO_PAPER * math.pi * 0.01 ** 2 * 0.02, rel=1e-12)
    np.testing.assert_allclose(p.m, RHO_PAPER * 2 * math.pi * p.x[:, 0] * 1e-6)
    assert np.all(p.c == mat.sound_speed)


def test_check_finite_names_the_particle():
    mat = paper_elastic()
    tgt = Target(block(4e-3, 4e-3, 1e-3, mat), mat)
    assert tgt.check_finite() is None
    tgt.state.p[7] = np.nan
    msg = tgt.check_finite()
    assert "particle 7" in msg and "p" in msg


def test_stable_dt_is_the_cfl_limit():
    mat = paper_elastic()
    dx = 1e-3
    tgt = Target(block(4 * dx, 4 * dx, dx, mat), mat, numerics=SPHNumerics(cfl=0.3))
    h = 2.0 * dx / math.sqrt(math.pi)
    assert tgt.stable_dt() == pytest.approx(0.3 * h / mat.sound_speed, rel=1e-9)
    tgt.state.v[3, 1] = 1000.0
    assert tgt.stable_dt() == pytest.approx(0.3 * h / (mat.sound_speed + 1000.0), rel=1e-9)


@pytest.mark.parametrize("kwargs, name", [
    (dict(cfl=0.0), "cfl"), (dict(cfl=1.5), "cfl"), (dict(c_l=-1.0), "c_l"),
    (dict(c_q=float("nan")), "c_q"), (dict(eps=0.0), "eps"),
    (dict(tensile_instability="magic"), "tensile_instability"),
    (dict(artificial_stress_n=0.5), "artificial_stress_n"), (dict(skin_factor=0.0), "skin_factor"),
    (dict(viscosity_switch="magic"), "viscosity_switch"), (dict(alpha_min=1.5), "alpha_min"),
    (dict(alpha_decay=0.0), "alpha_decay"), (dict(alpha_kappa=-1.0), "alpha_kappa"),
    (dict(alpha_floor="magic"), "alpha_floor"),
])
def test_numerics_validation(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        SPHNumerics(**kwargs).validate()


def test_boundary_and_geometry_validation():
    mat = paper_elastic()
    parts = block(4e-3, 4e-3, 1e-3, mat)
    with pytest.raises(ParameterError, match="outer"):
        Target(parts, mat, boundary=Boundary(outer="sticky"))
    with pytest.raises(ParameterError, match="rear"):
        Target(parts, mat, boundary=Boundary(rear="glued"))
    with pytest.raises(ParameterError, match="axis"):
        Target(parts, mat, boundary=Boundary(axis="free"))
    with pytest.raises(ParameterError, match="geometry"):
        Target(parts, mat, geometry="spherical")
    with pytest.raises(ParameterError, match="dt"):
        Target(parts, mat).advance(-1.0)


def test_hjc_punch_on_a_graded_target_conserves_energy():
    """The paper's HJC concrete on a two-level graded lattice, confined, fixed rear: a core
    region (r < 4 mm, z < 3 mm) starts at 500 m/s into the target. After 20 us the material has
    crushed and damaged, everything is finite, and the total energy, kinetic energy at integer
    steps (1/2 m v^{n-1/2} . v^{n+1/2}) + internal energy, stays within 1 % of the initial
    kinetic energy (measured +0.12 %; the viscous heating is matched to the viscous work)."""
    from sph import Particles, lattice
    from sph.materials import song_cai_2003
    mat = song_cai_2003()
    lat = lattice.graded(0.03, 0.04, 1e-3, 0.01, 0.015, levels=2, band=4)
    parts = Particles.from_lattice(lat, mat, "axisymmetric")
    hit = (parts.x[:, 0] < 4e-3) & (parts.x[:, 1] < 3e-3)
    parts.v[hit, 1] = 500.0
    tgt = Target(parts, mat, boundary=Boundary(outer="confined", rear="fixed"))
    e0 = tgt.kinetic_energy()
    tgt.step()                          # the first half step starts from v^{-1/2} = v^0
    v_old = tgt.state.v.copy()
    ie_old = tgt.internal_energy()
    energies = []
    while tgt.t < 20e-6:
        tgt.step()
        ke = 0.5 * float(np.sum(tgt.state.m * np.einsum("ij,ij->i", v_old, tgt.state.v)))
        energies.append((ke + ie_old) / e0)
        v_old = tgt.state.v.copy()
        ie_old = tgt.internal_energy()
    assert tgt.check_finite() is None
    assert tgt.state.damage.max() > 0.5 and tgt.state.mu_max.max() > 0.01   # crushed, damaged
    assert tgt.plastic_work() > 0.0 and tgt.viscous_work() > 0.0
    assert abs(energies[-1] - 1.0) < 0.01, energies[-1]
    assert tgt.plastic_work() + tgt.viscous_work() < tgt.internal_energy() * 1.0001


def test_confined_wall_at_the_given_radius():
    """A confined wall sits at Boundary.radius when given (the scene's radius), not at the
    lattice's outer edge max(r + dx0/2), which is 0.16 mm off for a 3-level graded lattice of
    radius 0.1 m (edge cells not square); a radius inside the particles is refused."""
    from sph import lattice
    from sph.particles import Particles

    lat = lattice.graded(0.1, 0.2, 0.002, 0.02, 0.05, levels=3)
    parts = Particles.from_lattice(lat, paper_elastic(), "axisymmetric")
    default = Target(parts, paper_elastic(), boundary=Boundary(outer="confined"))
    assert default.r_wall == pytest.approx(0.1, abs=5e-4)
    assert default.r_wall != 0.1
    given = Target(Particles.from_lattice(lat, paper_elastic(), "axisymmetric"), paper_elastic(),
                   boundary=Boundary(outer="confined", radius=0.1))
    assert given.r_wall == 0.1
    for bad in (0.05, -1.0, float("nan")):
        with pytest.raises(ParameterError, match="boundary radius"):
            Target(Particles.from_lattice(lat, paper_elastic(), "axisymmetric"), paper_elastic(),
                   boundary=Boundary(outer="confined", radius=bad))


def test_negative_density_is_reported_unstable():
    """A state that stopped being physical (a negative density gives no smoothing length) stops
    the step with UnstableError naming the particle (the coupled loop reports it as the run's
    ``unstable`` status), not with a ValueError from deep inside the neighbour search."""
    from sph.errors import UnstableError

    mat = paper_elastic()
    parts = block(6e-3, 6e-3, 1e-3, mat, "planar")
    tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry="planar")
    tgt.step()
    tgt.state.rho[7] = -1.0
    with pytest.raises(UnstableError, match="particle 7 .* density -1"):
        tgt.step()
