"""The elastic body: stiffness, modes, patch tests, conservation, stepping, checkpoints."""

import numpy as np
import pytest
import scipy.linalg
from skfem import Basis, ElementVector

from fem import make_body
from fem.axisym import lame, stiffness_matrix

from .conftest import cylinder

E, NU, RHO = 200e9, 0.3, 7850.0
C_BAR = np.sqrt(E / RHO)  # 5047.5 m/s


def bar_frequency(R, L):
    """First free-free axial frequency [Hz] of a solid cylinder: c/(2L) with Love's
    lateral-inertia correction f = f0 (1 - (nu pi r_g / L)^2 / 2), r_g = R/sqrt(2)."""
    f0 = C_BAR / (2 * L)
    return f0, f0 * (1.0 - 0.5 * (NU * np.pi * (R / np.sqrt(2)) / L) ** 2)


# -- stiffness and modes -----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["tri", "quad", "tri2", "quad2"])
def test_raw_stiffness_is_symmetric(kind):
    mesh = cylinder(R=0.005, L=0.02, nr=3, nz=8, kind=kind)
    K = stiffness_matrix(Basis(mesh, ElementVector(mesh.elem())), E, NU)
    asym = abs(K - K.T).max()
    assert asym <= 1e-13 * abs(K).max()


@pytest.mark.parametrize("kind", ["tri", "quad", "tri2", "quad2"])
def test_exactly_one_zero_energy_mode(kind):
    """Generalised problem (K, M) on the free DOFs (axis u_r removed): one ~0 eigenvalue
    (axial translation, u_z = const), the next one clearly positive."""
    body = make_body("elastic", cylinder(R=0.005, L=0.02, nr=3, nz=8, kind=kind))
    free = body.free.ravel()
    K = body.K[free][:, free].toarray()
    M = np.repeat(body.node_mass, 2)[free]
    lam = scipy.linalg.eigh(K, np.diag(M), eigvals_only=True, subset_by_index=[0, 2])
    assert abs(lam[0]) < 1e-9 * lam[1]
    assert lam[1] > 0.5 * (2 * np.pi * bar_frequency(0.005, 0.02)[0]) ** 2  # ~ the first axial mode
    assert np.all(body.node_mass > 0)


def test_axial_frequency_converges_to_the_bar_value():
    """Slender cylinder L/D = 10: second-order convergence towards Love's estimate, finest
    mesh within 0.05 % of it and within 0.1 % of c/(2L)."""
    R, L = 0.005, 0.1
    f0, f_love = bar_frequency(R, L)
    f1 = [make_body("elastic", cylinder(R=R, L=L, nr=n, nz=10 * n)).eigenmodes(2)[0][1] for n in (1, 2, 4)]
    errors = np.abs(np.array(f1) - f_love)
    assert errors[1] < errors[0] / 3 and errors[2] < errors[1] / 3
    assert errors[2] < 5e-4 * f_love
    assert abs(f1[2] - f0) < 1e-3 * f0


def test_axial_mode_shape_is_the_bar_cosine():
    R, L = 0.005, 0.1
    body = make_body("elastic", cylinder(R=R, L=L, nr=2, nz=20))
    _, modes = body.eigenmodes(2)
    uz = modes[1, :, 1]
    expected = np.cos(np.pi * (body.X[:, 1] + L) / L)
    uz = uz * np.sign(uz @ expected) * np.abs(expected).max() / np.abs(uz).max()
    np.testing.assert_allclose(uz, expected, atol=0.02)


# -- patch tests: linear fields, exact stresses, ring-total tractions --------------------------------
@pytest.mark.parametrize("kind", ["tri", "quad", "tri2", "quad2"])
def test_uniaxial_stress_patch(kind):
    """u_r = -nu s r / E, u_z = s z / E: stress (0, s, 0, 0) in every element; zero internal
    force inside and on the free shank; the nose face nodes carry the ring total s pi R^2."""
    R, L, s = 0.005, 0.02, 1e8
    body = make_body("elastic", cylinder(R=R, L=L, nr=3, nz=6, kind=kind))
    X = body.X
    body.u[:, 0] = -NU * s / E * X[:, 0]
    body.u[:, 1] = s / E * (X[:, 1] + 0.5 * L)
    stress = body.fields()["stress"]
    np.testing.assert_allclose(stress, np.tile([0, s, 0, 0], (stress.shape[0], 1)), atol=1e-6 * s)
    np.testing.assert_allclose(body.fields()["von_mises"], s, rtol=1e-9)
    f = -body.internal_force()  # external force needed for equilibrium, K u
    f[~body.free] = 0.0
    nose, rear = np.isclose(X[:, 1], 0.0), np.isclose(X[:, 1], -L)
    inner = ~nose & ~rear
    assert np.abs(f[inner]).max() < 1e-9 * s * np.pi * R**2
    assert f[nose, 1].sum() == pytest.approx(s * np.pi * R**2, rel=1e-12)
    assert f[rear, 1].sum() == pytest.approx(-s * np.pi * R**2, rel=1e-12)
    volume = np.pi * R**2 * L
    assert body.internal_energy() == pytest.approx(0.5 * s**2 / E * volume, rel=1e-12)


def test_uniform_radial_expansion_patch():
    """u_r = a r: e_rr = e_tt = a, s_rr = s_tt = 2 (lam + mu) a, s_zz = 2 lam a; hoop term
    balanced, so interior nodes get no force."""
    a, R, L = 1e-4, 0.005, 0.02
    body = make_body("elastic", cylinder(R=R, L=L, nr=3, nz=6))
    body.u[:, 0] = a * body.X[:, 0]
    lam, mu = lame(E, NU)
    stress = body.fields()["stress"]
    expected = [2 * (lam + mu) * a, 2 * lam * a, 2 * (lam + mu) * a, 0.0]
    np.testing.assert_allclose(stress, np.tile(expected, (stress.shape[0], 1)), atol=1e-9 * expected[0])
    f = -body.internal_force()
    X = body.X
    inside = (X[:, 0] > 1e-9) & (X[:, 0] < R - 1e-9) & (X[:, 1] > -L + 1e-9) & (X[:, 1] < -1e-9)
    assert np.abs(f[inside]).max() < 1e-9 * expected[0] * R * L
    # radial ring force on the shank = s_rr * 2 pi R L
    shank = np.isclose(X[:, 0], R)
    assert f[shank, 0].sum() == pytest.approx(expected[0] * 2 * np.pi * R * L, rel=1e-12)


# -- time stepping -----------------------------------------------------------------------------------
def energy_history(body, steps, dt):
    zero = np.zeros((body.surface().x.shape[0], 2))
    e = np.empty(steps + 1)
    e[0] = body.kinetic_energy() + body.internal_energy()
    for k in range(steps):
        body.advance(zero, dt)
        e[k + 1] = body.kinetic_energy() + body.internal_energy()
    return e


@pytest.mark.parametrize("start", ["displacement", "velocity", "random"])
@pytest.mark.parametrize("kind", ["tri", "tri2"])
def test_free_vibration_conserves_energy(start, kind):
    """1000 steps at stable_dt of a free cylinder: kinetic + (shadow) strain energy, both at the
    half step, is conserved to round-off (required 1e-9; measured ~1e-14). The instantaneous
    0.5 u.K u paired with half-step velocities would wander by several % (measured 6-40 %)."""
    R, L = 0.005, 0.05
    body = make_body("elastic", cylinder(R=R, L=L, nr=3, nz=24, kind=kind))
    z = body.X[:, 1]
    if start == "displacement":
        body.u[:, 1] = 1e-5 * np.cos(np.pi * (z + L) / L)  # ~ the first axial mode, 6e-4 peak strain
    elif start == "velocity":
        body.v[:, 1] = 1.0 * (z + 0.5 * L) / L  # symmetric stretching, many modes
    else:
        body.v[:] = np.random.default_rng(2).normal(size=body.v.shape) * body.free  # all modes
    p0 = body.axial_momentum()
    e = energy_history(body, 1000, body.stable_dt())
    drift = np.abs(e - e[0]).max() / e[0]
    assert drift < 1e-9, drift
    assert body.strain_energy() > 0.0
    assert abs(body.axial_momentum() - p0) < 1e-12 * body.total_mass


def test_energy_changes_by_the_work_of_the_forces():
    """Per step, E_{n+1/2} - E_{n-1/2} = dt f_n . (v_{n+1/2} + v_{n-1/2}) / 2 (module docstring)."""
    body = make_body("elastic", cylinder(R=0.005, L=0.05, nr=3, nz=24))
    body.place(z_tip=0.0, velocity=300.0)
    dt = body.stable_dt()
    rng = np.random.default_rng(7)
    n = body.surface().x.shape[0]
    e = body.kinetic_energy() + body.internal_energy()
    for _ in range(300):
        f = rng.normal(size=(n, 2)) * 1e4
        v_old = body.surface().v.copy()
        body.advance(f, dt)
        work = dt * np.sum(f * 0.5 * (v_old + body.surface().v))
        e_new = body.kinetic_energy() + body.internal_energy()
        assert e_new - e == pytest.approx(work, abs=1e-11 * e)
        e = e_new


def test_stable_dt_is_the_real_limit():
    """Random start: bounded at 0.98 x 2/omega_max, exponential growth at 1.02 x (max |u|)."""
    body = make_body("elastic", cylinder(R=0.005, L=0.02, nr=3, nz=8))
    dt_crit = 2.0 / body.omega_max()
    assert body.stable_dt() == pytest.approx(0.9 * dt_crit, rel=1e-14)
    rng = np.random.default_rng(3)
    u0 = rng.normal(size=body.u.shape) * 1e-7 * body.free
    zero = np.zeros((body.surface().x.shape[0], 2))
    growth = {}
    for factor in (0.98, 1.02):
        body.u[:] = u0
        body.v[:] = 0.0
        for _ in range(400):
            body.advance(zero, factor * dt_crit)
        growth[factor] = np.abs(body.u).max() / np.abs(u0).max()
    assert growth[0.98] < 20.0
    assert growth[1.02] > 1e6


def test_damping_removes_energy_and_shrinks_dt():
    body0 = make_body("elastic", cylinder(R=0.005, L=0.05, nr=3, nz=24))
    beta = 0.1 / body0.omega_max()
    body = make_body("elastic", cylinder(R=0.005, L=0.05, nr=3, nz=24), damping=beta)
    xi = 0.5 * beta * body.omega_max()
    assert body.stable_dt() == pytest.approx(body0.stable_dt() * (np.sqrt(1 + xi**2) - xi), rel=1e-12)
    rng = np.random.default_rng(4)
    body.v[:] = rng.normal(size=body.v.shape) * body.free
    e = energy_history(body, 500, body.stable_dt())
    assert e[-1] < 0.5 * e[0]
    assert np.all(np.diff(e[::20]) < 0)


def test_uniform_translation_is_force_free():
    body = make_body("elastic", cylinder(R=0.005, L=0.05, nr=3, nz=24), mass=0.03)
    body.place(z_tip=-1e-3, velocity=670.0)
    dt = body.stable_dt()
    p0, ke0 = body.axial_momentum(), body.kinetic_energy()
    zero = np.zeros((body.surface().x.shape[0], 2))
    for _ in range(1000):
        body.advance(zero, dt)
    np.testing.assert_allclose(body.v[:, 1], 670.0, rtol=1e-14)
    np.testing.assert_allclose(body.v[:, 0], 0.0, atol=1e-20)
    assert abs(body.internal_energy()) < 1e-20 * ke0
    np.testing.assert_allclose(body.fields()["displacement"][:, 1], 1000 * dt * 670.0, rtol=1e-12)
    assert body.axial_momentum() == pytest.approx(p0, rel=1e-13)
    x, v = body.nose_tip()
    assert x[1] == pytest.approx(-1e-3 + 1000 * dt * 670.0, rel=1e-12)
    assert body.centre_of_mass()[1][1] == pytest.approx(670.0, rel=1e-13)


def test_axial_momentum_changes_by_the_applied_impulse():
    body = make_body("elastic", cylinder(R=0.005, L=0.05, nr=3, nz=24))
    body.place(z_tip=0.0, velocity=500.0)
    dt = body.stable_dt()
    n = body.surface().x.shape[0]
    rng = np.random.default_rng(5)
    scale = 1e5  # [N]
    for _ in range(200):
        f = rng.normal(size=(n, 2)) * scale
        p0 = body.axial_momentum()
        body.advance(f, dt)
        dp = body.axial_momentum() - p0
        assert dp == pytest.approx(f[:, 1].sum() * dt, abs=1e-12 * body.total_mass * 500.0)
    assert body.internal_energy() > 0.0
    np.testing.assert_array_equal(body.v[body.geometry.axis_nodes, 0], 0.0)  # the axis constraint holds
    np.testing.assert_array_equal(body.u[body.geometry.axis_nodes, 0], 0.0)


def test_checkpoint_round_trip_is_bit_identical():
    mesh = cylinder(R=0.005, L=0.05, nr=3, nz=24)
    body = make_body("elastic", mesh, damping=1e-9)
    body.place(z_tip=-0.001, velocity=700.0)
    dt = body.stable_dt()
    rng = np.random.default_rng(6)
    forces = [rng.normal(size=(body.surface().x.shape[0], 2)) * 1e4 for _ in range(60)]
    for f in forces[:30]:
        body.advance(f, dt)
    state = body.get_state()
    for f in forces[30:]:
        body.advance(f, dt)
    other = make_body("elastic", mesh, damping=1e-9)
    other.set_state(state)
    for f in forces[30:]:
        other.advance(f, dt)
    for key, value in body.get_state().items():
        np.testing.assert_array_equal(other.get_state()[key], value)
    s1, s2 = body.surface(), other.surface()
    for a, b in zip(s1, s2):
        np.testing.assert_array_equal(a, b)
    assert other.kinetic_energy() == body.kinetic_energy()
    assert other.internal_energy() == body.internal_energy()


def test_fields_shapes():
    mesh = cylinder(R=0.005, L=0.02, nr=2, nz=4)
    body = make_body("elastic", mesh)
    body.place(z_tip=0.0, velocity=1.0)
    f = body.fields()
    n_nodes, n_el = mesh.p.shape[1], mesh.t.shape[1]
    assert f["x"].shape == f["displacement"].shape == (n_nodes, 2)
    assert f["stress"].shape == (n_el, 4) and f["von_mises"].shape == (n_el,)
    assert np.all(f["stress"] == 0.0)


def test_step_load_wave_reaches_the_rear_at_the_bar_speed():
    """A step force F on the nose face of a slender bar (R = 2 mm, L = 100 mm): the rear face stays
    at rest until t = L/c0 and then moves at twice the particle velocity of the incident wave,
    2 F/(rho A c0) (free-end doubling), up to the Pochhammer ringing (measured +-14 %)."""
    R, L = 0.002, 0.1
    body = make_body("elastic", cylinder(R=R, L=L, nr=2, nz=100))
    s = body.surface()
    area, force = np.pi * R**2, -1e3
    f = np.zeros_like(s.x)
    for a, b in s.segments[np.all(np.isclose(s.x[s.segments][:, :, 1], 0.0), axis=1)]:
        ra, rb = s.x[a, 0], s.x[b, 0]  # consistent ring load of a uniform traction on a segment
        f[a, 1] += force / area * 2 * np.pi * abs(rb - ra) * (2 * ra + rb) / 6
        f[b, 1] += force / area * 2 * np.pi * abs(rb - ra) * (ra + 2 * rb) / 6
    assert f[:, 1].sum() == pytest.approx(force, rel=1e-12)
    c0 = np.sqrt(E / RHO)
    v_rear = 2 * force / (RHO * area * c0)
    T, dt = L / c0, body.stable_dt()
    rear = np.isclose(body.X[:, 1], -L)
    t, history = 0.0, []
    while t < 1.5 * T:
        body.advance(f, dt)
        t += dt
        history.append((t / T, body.v[rear, 1].mean() / v_rear))
    history = np.array(history)
    before = history[history[:, 0] < 0.9, 1]
    after = history[(history[:, 0] > 1.1) & (history[:, 0] < 1.5), 1]
    assert np.abs(before).max() < 0.01
    assert after.mean() == pytest.approx(1.0, abs=0.05)
    assert np.abs(after - 1.0).max() < 0.25


def test_wrong_force_shape_is_refused():
    body = make_body("elastic", cylinder(nr=1, nz=2))
    n = body.surface().x.shape[0]
    with pytest.raises(ValueError, match="shape"):
        body.advance(np.zeros((n + 1, 2)), 1e-8)
