"""A quiescent HJC target left alone stays at rest (GitHub issue 6): no self-excited motion at
the free faces, at the outer radius or at the axis, with and without the tensile-instability
correction (Gray, Monaghan & Swift 2001 artificial stress).

Target: Song & Cai (2003) HJC concrete (``materials.song_cai_2003``), 0.03 m x 0.03 m at
dx = 2 mm (225 particles, axisymmetric, axis mirror), stepped alone with ``Target.step()`` at
its own CFL step (about 1.8e-7 s). Two checks:

- exactly at rest: unstressed particles at rest stay *exactly* at rest (speed 0, positions,
  density, pressure and deviator bit-identical) - any spurious force at a free face or the axis
  (a kernel deficiency term, a hoop term that does not vanish for zero stress) shows here;
- seeded: a velocity noise of 1e-9 m/s (normal, per component; about 3e-9 m/s at most) must not
  grow: the largest particle speed stays below 1e-6 m/s and the kinetic energy never exceeds
  its initial value (no self-excitation feeding on the noise). Measured on this target: the
  largest speed decays to ~3e-12 m/s after 10,000 steps (uniform lattice) and ~2e-10 m/s (a
  2-level graded lattice, whose level change is a place where a scheme can self-excite).

The 1,000-step forms run by default (about 1 s each after numba's cache is warm); the 10,000-step
forms are marked ``slow`` (about 2 s each, 8 cases).
"""

from __future__ import annotations

import numpy as np
import pytest

from sph import Boundary, SPHNumerics, Target, lattice, materials
from sph.particles import Particles

MAT = materials.song_cai_2003()
SPEED_LIMIT = 1e-6          # [m/s], the bound
SEED_SPEED = 1e-9           # [m/s], standard deviation of the seeded noise per component


def make_target(kind: str, tensile: str, outer: str = "free", rear: str = "free") -> Target:
    if kind == "uniform":
        lat = lattice.uniform(0.03, 0.03, 0.002)
    else:
        lat = lattice.graded(0.04, 0.04, 0.002, 0.01, 0.02, levels=2)
    parts = Particles.from_lattice(lat, MAT, "axisymmetric")
    return Target(parts, MAT, numerics=SPHNumerics(tensile_instability=tensile),
                  boundary=Boundary(outer=outer, rear=rear))


def faces(x: np.ndarray, dx: float = 0.002) -> dict[str, np.ndarray]:
    """Masks of the particles next to the axis, the struck face z = 0, the outer radius and the
    rear face (within one spacing)."""
    return {"axis": x[:, 0] < dx, "front": x[:, 1] < dx,
            "outer": x[:, 0] > x[:, 0].max() - dx, "rear": x[:, 1] > x[:, 1].max() - dx}


TENSILE = ["none", "artificial_stress"]
BOUNDARIES = [("free", "free"), ("confined", "fixed")]


def run_exact(tensile, outer, rear, steps):
    t = make_target("uniform", tensile, outer, rear)
    st = t.state
    x0, rho0, p0, s0 = st.x.copy(), st.rho.copy(), st.p.copy(), st.s.copy()
    vmax = 0.0
    for _ in range(steps):
        t.step()
        vmax = max(vmax, float(np.abs(st.v).max()))
    assert t.n_steps == steps and t.t > 0.0
    assert vmax == 0.0, f"a particle at rest started moving: {vmax:.3g} m/s"
    assert np.array_equal(st.x, x0)
    assert np.array_equal(st.rho, rho0) and np.array_equal(st.p, p0) and np.array_equal(st.s, s0)
    assert float(np.abs(st.damage).max()) == 0.0


def run_seeded(kind, tensile, steps):
    t = make_target(kind, tensile)
    st = t.state
    rng = np.random.default_rng(20031)
    st.v[...] = rng.normal(0.0, SEED_SPEED, st.v.shape)
    ke0 = t.kinetic_energy()
    worst, ke_max = 0.0, 0.0
    for _ in range(steps):
        t.step()
        worst = max(worst, float(np.abs(st.v).max()))
        ke_max = max(ke_max, t.kinetic_energy())
    assert t.check_finite() is None
    assert worst < SPEED_LIMIT, f"largest speed {worst:.3g} m/s"
    assert ke_max <= ke0 * (1.0 + 1e-9), f"kinetic energy grew: {ke_max:.3g} J > {ke0:.3g} J"
    speed = np.hypot(st.v[:, 0], st.v[:, 1])
    for name, mask in faces(st.x).items():
        assert float(speed[mask].max()) < 10.0 * SEED_SPEED, (name, float(speed[mask].max()))
    return worst


@pytest.mark.parametrize("outer,rear", BOUNDARIES)
@pytest.mark.parametrize("tensile", TENSILE)
def test_at_rest_stays_exactly_at_rest_1000_steps(tensile, outer, rear):
    run_exact(tensile, outer, rear, 1000)


@pytest.mark.parametrize("kind", ["uniform", "graded"])
@pytest.mark.parametrize("tensile", TENSILE)
def test_seeded_noise_does_not_grow_1000_steps(kind, tensile):
    run_seeded(kind, tensile, 1000)


@pytest.mark.slow
@pytest.mark.parametrize("outer,rear", BOUNDARIES)
@pytest.mark.parametrize("tensile", TENSILE)
def test_at_rest_stays_exactly_at_rest_10000_steps(tensile, outer, rear):
    run_exact(tensile, outer, rear, 10000)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["uniform", "graded"])
@pytest.mark.parametrize("tensile", TENSILE)
def test_seeded_noise_does_not_grow_10000_steps(kind, tensile):
    run_seeded(kind, tensile, 10000)
