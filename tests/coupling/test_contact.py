"""Contact between a projectile surface and particles, without the SPH target.

Free particles (no pair forces) fly at the Forrestal projectile; only contact acts. These tests pin
what the contact itself must guarantee: equal and opposite forces, axial momentum of body plus
particles conserved to round-off, no particle centre ending inside the body even at 1126 m/s and
above, and the same code serving the rigid and the elastic body.
"""

import numpy as np
import pytest

from coupling.contact import (Contact, ContactParams, inside_body, patch_weights,
                              segment_neighbours)
from fem import make_body
from meshes import forrestal_1996, mesh_projectile


@pytest.fixture(scope="module")
def mesh():
    return mesh_projectile(forrestal_1996(), size=1.5e-3)


def _ring_mass(x, dx):
    """Ring masses [kg] (N,) of concrete (2440 kg/m^3) rings of square section dx [m] at the
    centres x (N, 2) [m]."""
    return 2440.0 * 2 * np.pi * x[:, 0] * dx * dx


def _cloud(dx, r_max, z0, z1):
    """Square lattice of particle centres (r, z) with ring masses of concrete (2440 kg/m^3):
    (x (N, 2) [m], m (N,) [kg], spacing (N,) [m])."""
    r = np.arange(dx / 2, r_max, dx)
    z = np.arange(z0 + dx / 2, z1, dx)
    rr, zz = np.meshgrid(r, z)
    x = np.column_stack([rr.ravel(), zz.ravel()])
    m = _ring_mass(x, dx)
    return x, m, np.full(len(x), dx)


def test_inside_body_matches_geometry(mesh):
    body = make_body("rigid", mesh, mass=0.064)
    body.place(z_tip=0.0, velocity=0.0)
    s = body.surface()
    pts = np.array([
        [0.001, -0.010],   # in the nose, near the axis
        [0.006, -0.050],   # in the shank wall
        [0.002, -0.080],   # in the bore (open at the rear): outside
        [0.007, -0.050],   # beyond the shank radius 6.45 mm
        [0.001, 0.0005],   # ahead of the tip
        [0.003, -0.0885],  # in the bore mouth
        [0.005, -0.0885],  # in the rear wall ring
    ])
    assert inside_body(pts, s).tolist() == [True, True, False, False, False, False, True]


def test_single_particle_force_is_normal_and_balanced(mesh):
    body = make_body("rigid", mesh, mass=0.064)
    body.place(z_tip=0.0, velocity=0.0)
    s = body.surface()
    dx = 1e-3
    # one particle just beside the shank, overlapping it by a quarter spacing
    x = np.array([[0.00645 + 0.25 * dx, -0.05]])
    m = _ring_mass(x, dx)
    spacing = np.array([dx])
    v = np.zeros_like(x)
    c = Contact(ContactParams(kappa=0.2, zeta=0.0, thickness=0.5))
    res = c.forces(x, v, m, spacing, s, dt=1e-7, rigid_mass=body.total_mass)
    rc = 0.5 * dx
    mu = m[0] * body.total_mass / (m[0] + body.total_mass)
    expected = 0.2 * mu / 1e-14 * (rc - 0.25 * dx)
    assert res.n_active == 1
    assert res.f_particles[0, 0] == pytest.approx(expected, rel=1e-9)   # pushed outward in r
    assert abs(res.f_particles[0, 1]) < 1e-9 * expected                # no axial part on the shank
    np.testing.assert_allclose(res.f_nodes.sum(axis=0), -res.f_particles.sum(axis=0), rtol=1e-14)
    # far away: nothing
    res = c.forces(x + [0.01, 0.0], v, m, spacing, s, dt=1e-7, rigid_mass=body.total_mass)
    assert res.n_active == 0 and not res.f_particles.any()


def test_a_deformable_surface_takes_the_load_over_its_patch(mesh):
    """spread=True (a deformable body): a particle's force goes to the nodes of the arc of
    surface one spacing long around its closest point with the ring-load weights
    int N_a r ds / int r ds (the wall's, coupling.wall), the surface moves there with the same
    mean of its nodal velocities and the penalty uses the patch's generalised mass
    1 / sum_a P_a^2 / m_a. A particle in front of the nose tip then loads the tip nodes that
    lie within a spacing of it, and the axis node little, whose ring mass vanishes (the
    closest point's weights put a fifth of the force or more on that node)."""
    body = make_body("elastic", mesh, mass=0.064)
    body.place(z_tip=0.0, velocity=0.0)
    rng = np.random.default_rng(3)
    s = body.surface()
    s = s._replace(v=rng.normal(size=s.v.shape))
    dx = 3e-3
    x = np.array([[0.25 * dx, 0.05 * dx]])          # just ahead of the tip, off the axis
    m = _ring_mass(x, dx)
    v = np.array([[3.0, -2.0]])
    c = Contact(ContactParams(kappa=0.2, zeta=0.5, thickness=0.25))
    dt = 1e-7
    res = c.forces(x, v, m, np.array([dx]), s, dt, 0.0, spread=True)
    point = c.forces(x, v, m, np.array([dx]), s, dt, 0.0)
    assert res.n_active == 1 and point.n_active == 1
    np.testing.assert_allclose(res.f_nodes.sum(axis=0), -res.f_particles[0], rtol=1e-12)
    # the power identity: the work of both sides is the work on the relative motion
    work = float(np.sum(res.f_particles * v) + np.sum(res.f_nodes * s.v))
    assert work == pytest.approx(res.power, rel=1e-12)
    # the weights: the closest point, its patch and the generalised mass, recomputed here
    nxt, prv = segment_neighbours(s.segments, len(s.x))
    pn, pw = np.empty(64, np.int64), np.empty(64)
    d = [np.hypot(*(x[0] - ((1 - t) * s.x[a] + t * s.x[b])))
         for a, b in s.segments for t in np.linspace(0, 1, 2001)]
    k, t = divmod(int(np.argmin(d)), 2001)
    npatch = patch_weights(s.x, s.segments, nxt, prv, k, t / 2000, dx, pn, pw)
    assert npatch >= 3
    share = dict(zip(pn[:npatch].tolist(), pw[:npatch].tolist()))
    tip = int(np.argmax(s.x[:, 1]))
    assert s.x[tip, 0] == 0.0
    f = res.f_particles[0]
    for node, wgt in share.items():
        np.testing.assert_allclose(res.f_nodes[node], -wgt * f, rtol=1e-3, atol=1e-9 * np.abs(f).max())
    # the axis node's share: about 1/12 for a patch of two 1.5 mm elements shifted to start at
    # the tip (int_0^L (1 - s/L) s ds / int_0^2L s ds, r growing linearly along the nose)
    assert abs(res.f_nodes[tip, 1]) < 0.1 * abs(f[1])
    assert abs(point.f_nodes[tip, 1]) > 0.2 * abs(point.f_particles[0, 1])
    loaded = np.flatnonzero(np.hypot(*res.f_nodes.T) > 0)
    arc = np.hypot(*(s.x[loaded] - s.x[tip]).T)
    assert arc.max() > 0.8 * dx                    # the patch reaches along the nose
    m_gen = 1.0 / sum(wgt * wgt / s.mass[node] for node, wgt in share.items())
    m_point = (1 - t / 2000) * s.mass[s.segments[k, 0]] + t / 2000 * s.mass[s.segments[k, 1]]
    assert m_gen > 3.0 * m_point                   # the point's mass is mostly the axis node's


def test_patch_weights_shift_inside_the_chain_and_sum_to_one(mesh):
    """patch_weights: each patch sums to 1 and has non-negative weights; at a chain's end (the
    nose tip on the axis) it is shifted inside, so it still spans ``width``; the weights of a
    patch on a cylinder (the shank, constant r) are the arc-length shares."""
    body = make_body("elastic", mesh, mass=0.064)
    body.place(z_tip=0.0, velocity=0.0)
    s = body.surface()
    nxt, prv = segment_neighbours(s.segments, len(s.x))
    assert np.count_nonzero(prv < 0) == np.count_nonzero(nxt < 0) >= 1
    pn, pw = np.empty(64, np.int64), np.empty(64)
    for k in range(len(s.segments)):
        for t in (0.0, 0.3, 1.0):
            n = patch_weights(s.x, s.segments, nxt, prv, k, t, 4e-3, pn, pw)
            if n:
                assert pw[:n].sum() == pytest.approx(1.0, rel=1e-12)
                assert np.all(pw[:n] >= 0.0)
    first = int(np.flatnonzero(prv < 0)[0])
    n = patch_weights(s.x, s.segments, nxt, prv, first, 0.0, 4e-3, pn, pw)
    span = 0.0
    j = first
    while span < 4e-3 - 1e-12:
        span += float(np.hypot(*(s.x[s.segments[j, 1]] - s.x[s.segments[j, 0]])))
        j = nxt[j]
    far = np.hypot(*(s.x[pn[:n]] - s.x[s.segments[first, 0]]).T).max()
    assert far > 3.5e-3
    shank = [k for k, (a, b) in enumerate(s.segments)
             if abs(s.x[a, 0] - 0.00645) < 1e-6 and abs(s.x[b, 0] - 0.00645) < 1e-6
             and s.x[a, 1] < -0.03]
    k = shank[len(shank) // 2]
    n = patch_weights(s.x, s.segments, nxt, prv, k, 0.5, 1e-3, pn, pw)
    el = float(np.hypot(*(s.x[s.segments[k, 1]] - s.x[s.segments[k, 0]])))
    lengths = {int(pn[q]): pw[q] for q in range(n)}
    assert sum(lengths.values()) == pytest.approx(1.0)
    if el >= 1e-3:       # the patch lies within the segment: half to each end node
        assert lengths[int(s.segments[k, 0])] == pytest.approx(0.5, rel=1e-9)


def _fly(body, x, m, spacing, v_rel, n_steps, dt, kappa=0.2):
    """Free particles at rest hit by the body moving at v_rel; leapfrog with contact only.

    Returns (largest per-step relative momentum change, particles inside at the end, max inside
    at any step)."""
    body.place(z_tip=x[:, 1].min() - 0.6e-3, velocity=v_rel)
    v = np.zeros_like(x)
    contact = Contact(ContactParams(kappa=kappa))
    p0 = body.axial_momentum() + (m * v[:, 1]).sum()
    worst = 0.0
    max_inside = 0
    rigid_mass = body.total_mass if body.rigid else 0.0
    for _ in range(n_steps):
        p_before = body.axial_momentum() + (m * v[:, 1]).sum()
        res = contact.forces(x, v, m, spacing, body.surface(), dt, rigid_mass,
                             spread=not body.rigid)
        body.advance(res.f_nodes, dt)
        v += dt * res.f_particles / m[:, None]
        x += dt * v
        x[:, 0] = np.abs(x[:, 0])
        p_after = body.axial_momentum() + (m * v[:, 1]).sum()
        worst = max(worst, abs(p_after - p_before) / abs(p0))
        max_inside = max(max_inside, int(inside_body(x, body.surface()).sum()))
    # the body must have pushed the particles: the contact is not vacuous
    assert np.count_nonzero(np.hypot(v[:, 0], v[:, 1]) > 0.2 * v_rel) >= 3
    return worst, int(inside_body(x, body.surface()).sum()), max_inside


@pytest.mark.parametrize("model", ["rigid", "elastic"])
@pytest.mark.parametrize("speed", [1126.0, 3000.0])
def test_high_speed_no_penetration_and_momentum(mesh, model, speed):
    body = make_body(model, mesh, mass=0.064)
    dx = 1e-3
    x, m, spacing = _cloud(dx, 0.012, 0.0, 0.01)
    # the time step the SPH target would take at this spacing (cfl 0.3, h = 1.128 dx)
    dt = 0.3 * 1.128 * dx / (3831.0 + speed)
    if model == "elastic":
        dt = min(dt, body.stable_dt())
    n_steps = int(0.006 / (speed * dt))  # 6 mm of travel into the cloud
    worst, inside_end, max_inside = _fly(body, x, m, spacing, speed, n_steps, dt)
    assert worst < 1e-12
    assert inside_end == 0
    assert max_inside == 0


def _restitution_schwager_poschel(zeta):
    """Coefficient of restitution of the linear spring-dashpot contact whose force may not pull
    (F = max(0, k g - c v)), Schwager & Poeschel (2007, Phys. Rev. E 75:051304), for
    zeta < 1/sqrt(2): e = exp(-(beta/omega) (pi - atan2(2 beta omega, omega^2 - beta^2))),
    beta = zeta omega_0, omega = sqrt(omega_0^2 - beta^2) (omega_0 drops out)."""
    b = zeta
    w = np.sqrt(1.0 - b * b)
    return float(np.exp(-(b / w) * (np.pi - np.arctan2(2.0 * b * w, w * w - b * b))))


@pytest.mark.parametrize("zeta", [0.0, 0.1, 0.5])
def test_contact_damping_sets_the_restitution_of_one_bounce(mesh, zeta):
    """``numerics.contact_damping`` is the contact oscillator's zeta: one particle bouncing off
    the shank of a resting rigid body leaves with the restitution of the linear spring-dashpot
    that cannot pull (elastic for zeta = 0, no energy booked). kappa = 0.0025 puts about 60
    steps in the contact: leapfrog's error is O((omega dt)^2) = 2.5e-3 without damping, and
    first order with it, since the dashpot acts on the velocity half a step old (the same
    one-dimensional map gives -1.2 % at zeta = 0.5 and omega dt = 0.05, -2.4 % at 0.1); the
    band is 2 %."""
    body = make_body("rigid", mesh, mass=1e6)       # a wall: the reduced mass is the particle's
    body.place(z_tip=0.0, velocity=0.0)
    s = body.surface()
    dx, dt, v_in = 1e-3, 1e-8, 5.0
    x = np.array([[0.00645 + 0.5 * dx + 0.5 * v_in * dt, -0.05]])
    m = _ring_mass(x, dx)
    spacing = np.array([dx])
    v = np.array([[-v_in, 0.0]])
    c = Contact(ContactParams(kappa=0.0025, zeta=zeta, thickness=0.5))
    work = 0.0
    for _ in range(400):
        res = c.forces(x, v, m, spacing, s, dt=dt, rigid_mass=body.total_mass)
        v_old = v.copy()
        v = v + dt * res.f_particles / m[:, None]
        work += 0.5 * dt * float(np.sum(res.f_particles * (v_old + v)))
        x = x + dt * v
    assert v[0, 0] > 0.0 and abs(v[0, 1]) < 1e-9 * v_in
    assert v[0, 0] / v_in == pytest.approx(_restitution_schwager_poschel(zeta), rel=0.02)
    # the energy the contact took is the kinetic energy the particle lost
    lost = 0.5 * m[0] * (v_in ** 2 - v[0, 0] ** 2)
    assert -work == pytest.approx(lost, rel=1e-6, abs=1e-9 * 0.5 * m[0] * v_in ** 2)


def test_a_loaded_spring_sliding_outwards_returns_its_energy(mesh):
    """The contact radius is fixed by the particle's initial spacing, so the penalty spring is
    conservative however the particle moves: one particle pressed onto the rear face of a
    resting rigid body by g0 = 0.1 mm, sliding outwards along it at 50 m/s with no damping,
    leaves with the normal kinetic energy 0.5 k g0^2 the spring held (leapfrog's error
    O((omega dt)^2) = 1e-2 with kappa = 0.01; band 2 %) and its slip speed untouched. A radius
    that followed the ring's current section sqrt(m / (rho 2 pi r)) shrank by 10 % over the
    0.8 mm the particle slides from r = 3.6 mm while loaded, and the spring let go early (the
    coupled 670 m/s shot: docs/results.md, "The backstop's own energy")."""
    body = make_body("rigid", mesh, mass=1e6)       # a wall: the reduced mass is the particle's
    body.place(z_tip=0.0, velocity=0.0)
    s = body.surface()
    z_rear = float(s.x[:, 1].min())
    dx, dt, kappa, g0, v_t = 1e-3, 1e-6, 0.01, 1e-4, 50.0
    x = np.array([[0.0036, z_rear - (0.5 * dx - g0)]])
    m = _ring_mass(x, dx)
    v = np.array([[v_t, 0.0]])
    c = Contact(ContactParams(kappa=kappa, zeta=0.0, thickness=0.5))
    mu = m[0] * body.total_mass / (m[0] + body.total_mass)
    stored = 0.5 * kappa * mu / dt**2 * g0**2
    touched, r_last = 0, 0.0
    for _ in range(40):
        res = c.forces(x, v, m, np.array([dx]), s, dt=dt, rigid_mass=body.total_mass)
        if res.n_active:
            touched, r_last = touched + 1, float(x[0, 0])
        v = v + dt * res.f_particles / m[:, None]
        x = x + dt * v
    assert 10 <= touched < 30                        # a quarter period (16 steps), then free
    assert 0.0043 < r_last < 0.0062                  # slid 0.8 mm, short of the face's rim
    assert v[0, 1] < 0.0 and abs(v[0, 0] - v_t) < 1e-9 * v_t
    assert 0.5 * m[0] * v[0, 1] ** 2 == pytest.approx(stored, rel=0.02)
