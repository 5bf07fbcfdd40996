"""Long free flight of the projectile (GitHub issue 6): with zero contact force an elastic body
conserves its energy and a rigid body keeps its velocity exactly.

Mesh: the Forrestal et al. (1996) projectile meshed by ``meshes.mesh_projectile`` at 2 mm (a
private mesh cache in tmp). Elastic: 4340 steel (E = 200 GPa, nu = 0.3, 7850 kg/m^3, undamped),
placed at 670 m/s, given an initial vibration (a velocity field of the three lowest elastic modes
plus a seeded random field, both respecting u_r = 0 on the axis, and an initial deformation of the
lowest elastic mode), then 20,000 leapfrog steps at its stable dt with zero surface forces.
Asserted:

- ``kinetic_energy() + internal_energy()`` (the half-step "shadow" energy the leapfrog conserves)
  constant to 1e-6 relative over all 20,000 steps (measured: ~2e-15, round-off);
- axial momentum constant to 1e-12 relative, and the centre of mass moving at that velocity
  (position to 1e-9 m after 20,000 steps);
- the vibration is really there: the strain energy oscillates (its range is > 10 % of its mean).

Rigid: the same mesh at 670 m/s, 20,000 steps of 1e-7 s with zero force: the velocity is
bit-identical (== 670.0), the position is exactly the recurrence ``z += dt v``.

Runtime: about 2-4 s (20,000 elastic steps of ~40 us plus the energies every 100 steps).
"""

from __future__ import annotations

import numpy as np
import pytest

from fem import make_body

STEPS = 20_000
V0 = 670.0


@pytest.fixture(scope="module")
def mesh(tmp_path_factory):
    import os

    meshes = pytest.importorskip("meshes")
    old = os.environ.get("PENETRATE_CACHE")
    os.environ["PENETRATE_CACHE"] = str(tmp_path_factory.mktemp("mesh-cache"))
    try:
        return meshes.mesh_projectile(meshes.forrestal_1996(), size=2e-3)
    finally:
        if old is None:
            os.environ.pop("PENETRATE_CACHE", None)
        else:
            os.environ["PENETRATE_CACHE"] = old


def test_elastic_free_flight_conserves_energy(mesh):
    body = make_body("elastic", mesh, density=7850.0, E=200e9, nu=0.3)
    body.place(z_tip=0.0, velocity=V0)
    freq, modes = body.eigenmodes(k=5)
    elastic = [k for k in range(len(freq)) if freq[k] > 1.0][:3]
    assert len(elastic) == 3 and freq[elastic[0]] > 1e3          # kHz modes, not rigid ones
    state = body.get_state()
    rng = np.random.default_rng(6)
    noise = rng.normal(0.0, 0.5, state["v"].shape)
    noise[~body.free] = 0.0                                      # u_r = 0 on the axis
    vib = sum(modes[k] / np.abs(modes[k]).max() * amp for k, amp in zip(elastic, (5.0, 3.0, 2.0)))
    state["v"] = state["v"] + vib + noise
    state["u"] = state["u"] + 1e-6 * modes[elastic[0]] / np.abs(modes[elastic[0]]).max()
    body.set_state(state)
    dt = body.stable_dt()
    n_surface = body.surface().x.shape[0]
    zero = np.zeros((n_surface, 2))
    # the shadow energy needs u_{n-1}: before the first step internal_energy() is 0.5 u.K u
    # (documented), which differs from the conserved 0.5 u_n.K u_{n+1} by O(omega dt) of the
    # strain energy (2.4e-8 of the total here); so the reference is taken after one step
    body.advance(zero, dt)
    e0 = body.kinetic_energy() + body.internal_energy()
    p0 = body.axial_momentum()
    z0 = body.centre_of_mass()[0][1]
    worst, strain = 0.0, []
    for k in range(STEPS - 1):
        body.advance(zero, dt)
        if k % 100 == 99 or k == STEPS - 2:
            e = body.kinetic_energy() + body.internal_energy()
            worst = max(worst, abs(e - e0) / e0)
            strain.append(body.strain_energy())
    assert worst < 1e-6, f"energy drift {worst:.3g}"
    p = body.axial_momentum()
    assert p == pytest.approx(p0, rel=1e-12)
    vz = p0 / body.total_mass
    z = body.centre_of_mass()[0][1]
    assert z == pytest.approx(z0 + (STEPS - 1) * dt * vz, abs=1e-9)
    strain = np.array(strain)
    assert strain.min() >= 0.0
    assert strain.max() - strain.min() > 0.1 * strain.mean(), "no vibration to speak of"
    assert np.isfinite(body.surface().x).all()


def test_rigid_free_flight_keeps_its_velocity_exactly(mesh):
    body = make_body("rigid", mesh, density=7850.0)
    body.place(z_tip=-1e-3, velocity=V0)
    n_surface = body.surface().x.shape[0]
    zero = np.zeros((n_surface, 2))
    dt = 1e-7
    tip0 = body.nose_tip()[0][1]
    z = tip0
    for _ in range(STEPS):
        body.advance(zero, dt)
        z += dt * V0
    x, v = body.nose_tip()
    assert v[1] == V0 and v[0] == 0.0                      # bit-identical
    assert body.centre_of_mass()[1][1] == V0
    assert np.all(body.surface().v[:, 1] == V0)
    assert body.axial_momentum() == body.total_mass * V0
    assert body.kinetic_energy() == 0.5 * body.total_mass * V0**2
    assert x[1] == pytest.approx(z, rel=0.0, abs=1e-12)
    assert x[1] == pytest.approx(tip0 + STEPS * dt * V0, rel=1e-12)
