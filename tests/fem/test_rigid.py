"""The rigid body: ring mass and centroid from the mesh, a = F/m, exact checkpoints."""

import numpy as np
import pytest

from fem import Surface, make_body

from .conftest import cylinder


def frustum_mass_and_centroid(R1, R2, h, rho):
    """Mass and centroid height (above the R1 base) of a solid frustum (hand formulas)."""
    volume = np.pi * h / 3.0 * (R1**2 + R1 * R2 + R2**2)
    z_c = h * (R1**2 + 2 * R1 * R2 + 3 * R2**2) / (4.0 * (R1**2 + R1 * R2 + R2**2))
    return rho * volume, z_c


@pytest.mark.parametrize("kind", ["tri", "quad", "tri2", "quad2"])
@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_ring_mass_and_centroid_of_a_frustum(model, kind):
    """Straight-sided frustum: the r-weighted integrals are exact up to rounding (Pappus)."""
    R, L, taper, rho = 0.006, 0.05, 0.5, 7850.0
    body = make_body(model, cylinder(R=R, L=L, nr=3, nz=6, kind=kind, taper=taper), density=rho)
    m, z_c = frustum_mass_and_centroid(R, R * (1 - taper), L, rho)
    assert body.total_mass == pytest.approx(m, rel=1e-12)
    assert body.effective_density == rho
    x, v = body.centre_of_mass()
    assert x[0] == 0.0 and np.all(v == 0.0)
    assert x[1] == pytest.approx(-L + z_c, rel=1e-12)
    # the surface masses are the lumped nodal masses: positive, and less than the whole
    s = body.surface()
    assert np.all(s.mass > 0) and s.mass.sum() < body.total_mass


@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_imposed_mass_sets_effective_density(model):
    R, L = 0.005, 0.1
    body = make_body(model, cylinder(R=R, L=L, nr=2, nz=10), density=1.0, mass=0.05)
    assert body.total_mass == pytest.approx(0.05, rel=1e-13)
    assert body.effective_density == pytest.approx(0.05 / (np.pi * R**2 * L), rel=1e-12)
    assert body.volume == pytest.approx(np.pi * R**2 * L, rel=1e-12)


def test_place_puts_the_nose_tip_and_velocity():
    body = make_body("rigid", cylinder())
    body.place(z_tip=-0.002, velocity=670.0)
    x, v = body.nose_tip()
    np.testing.assert_array_equal(x, [0.0, -0.002])
    np.testing.assert_array_equal(v, [0.0, 670.0])
    s = body.surface()
    assert isinstance(s, Surface)
    assert s.x[:, 1].max() == pytest.approx(-0.002, abs=1e-15)
    assert np.all(s.v[:, 0] == 0.0) and np.all(s.v[:, 1] == 670.0)
    assert body.stable_dt() == np.inf
    assert body.kinetic_energy() == pytest.approx(0.5 * body.total_mass * 670.0**2, rel=1e-14)
    assert body.internal_energy() == 0.0


def test_uniform_force_gives_a_equals_F_over_m():
    body = make_body("rigid", cylinder(), mass=0.064)
    body.place(z_tip=0.0, velocity=600.0)
    n = body.surface().x.shape[0]
    F, dt = -3.2e5, 1e-7  # total axial force [N]
    f = np.zeros((n, 2))
    f[:, 1] = F / n
    f[:, 0] = np.linspace(-1e6, 1e6, n)  # radial forces are ignored
    z0, p0 = body.centre_of_mass()[0][1], body.axial_momentum()
    for _ in range(10):
        body.advance(f, dt)
    v = body.centre_of_mass()[1][1]
    a = (v - 600.0) / (10 * dt)
    assert a == pytest.approx(F / 0.064, rel=1e-9)
    assert body.axial_momentum() - p0 == pytest.approx(10 * dt * F, rel=1e-9)
    # leapfrog positions: z_10 = z_0 + dt sum_k v_k, v_k = 600 + k dt a
    expected = z0 + dt * sum(600.0 + k * dt * F / 0.064 for k in range(1, 11))
    assert body.centre_of_mass()[0][1] == pytest.approx(expected, rel=1e-12)
    s = body.surface()
    assert np.all(s.v[:, 1] == v) and np.all(s.v[:, 0] == 0.0)


def test_checkpoint_round_trip_is_bit_identical():
    body = make_body("rigid", cylinder())
    body.place(z_tip=-0.001, velocity=700.0)
    rng = np.random.default_rng(1)
    forces = [rng.normal(size=(body.surface().x.shape[0], 2)) * 1e4 for _ in range(20)]
    for f in forces[:10]:
        body.advance(f, 1e-7)
    state = body.get_state()
    for f in forces[10:]:
        body.advance(f, 1e-7)
    end = body.get_state()
    other = make_body("rigid", cylinder())
    other.set_state(state)
    for f in forces[10:]:
        other.advance(f, 1e-7)
    for key in end:
        np.testing.assert_array_equal(other.get_state()[key], end[key])
    np.testing.assert_array_equal(other.surface().x, body.surface().x)


def test_fields_of_rigid_body():
    mesh = cylinder(nr=2, nz=4)
    body = make_body("rigid", mesh)
    body.place(z_tip=0.0, velocity=10.0)
    body.advance(np.zeros((body.surface().x.shape[0], 2)), 1e-3)
    f = body.fields()
    assert f["x"].shape == (mesh.p.shape[1], 2)
    np.testing.assert_allclose(f["displacement"][:, 1], 1e-2, rtol=1e-12)
    np.testing.assert_allclose(f["x"] - f["displacement"], mesh.p.T, atol=1e-15)


def test_energy_changes_by_the_work_with_the_mean_velocity():
    body = make_body("rigid", cylinder(), mass=0.064)
    body.place(z_tip=0.0, velocity=400.0)
    rng = np.random.default_rng(8)
    n = body.surface().x.shape[0]
    for _ in range(50):
        f = rng.normal(size=(n, 2)) * 1e4
        e0, v0 = body.kinetic_energy(), body.surface().v.copy()
        body.advance(f, 1e-7)
        work = 1e-7 * np.sum(f * 0.5 * (v0 + body.surface().v))
        assert body.kinetic_energy() - e0 == pytest.approx(work, rel=1e-9)
