"""Graded lattice: a plane wave through a 2:1 level change, and the static residual there.

Set-up (both geometries): a laterally confined column (axis mirror at r = 0 and the confined
wall at r = W = 8 dx_f, so the motion is 1-D uniaxial strain), the paper's elastic constants
(K = 16 GPa, G = 14.86 GPa, rho0 = 2440 kg/m^3, c_L = 3831 m/s; tests/sph/helpers.py). The
graded column is ``lattice.graded(W, L, dx_f, core_radius=2 W, core_depth=n_f dx_f, levels=2)``:
spacing dx_f for z < z_t = n_f dx_f, 2 dx_f beyond (the only level change is normal to the wave;
the last fine and first coarse rows are 1.5 dx_f apart). The reference column is uniform at dx_f
over the same length. The first three fine rows are held (``fixed``), the rest moves at
-v0 = -10 m/s towards them: a compression step (sigma_zz = -rho c_L v0 behind it) runs in +z
from z = 3 dx_f, reaches the level change at t_i = (z_t - 3 dx_f) / c_L and passes into the
coarse part. Both columns are stepped with the same dt.

Measured (row means; S = rho c_L v0):

- reflection: (sigma_graded - sigma_uniform) / S over the fine rows, averaged over pairs of
  fine rows (one coarse spacing: the wavelengths both sides carry), in the window the reflected
  wave has reached, 10 dx_f to c_L (t - t_i) below z_t, sampled every 5 steps. The two fine
  parts are identical before anything comes back from z_t, so the difference is the reflected
  signal; the uniform run's own deviation from -S (Gibbs ringing of the step) is reported too.
  It depends on how sharp the front is when it reaches z_t: measured 1.80 / 1.72 % (planar /
  axisymmetric; z_t = 40 dx_f, the front rising 10-90 % over 11 dx_f there), 1.15 / 1.10 %
  (100 dx_f, 17 dx_f), 0.81 / 0.78 % (200 dx_f, 24 dx_f). The uniform run's own deviation from
  -S in the same windows: 0.15-0.30 %.
- near field: the un-averaged row difference within 10 dx_f of z_t is a checkerboard
  (alternating rows) of up to 9-12 % of S (measured 0.091-0.115) that stays there after the
  front has passed (the equilibrium response to the static residual below); beyond 10 dx_f its
  tail stays below 4.4 %.
- transmission: the front (row-mean v_z = -v0/2) in the coarse part travels at c_L - 0.24 to
  -0.29 % (the uniform run: -0.17 to -0.21 %) and stays within 0.30 mm (0.15 dx_c) of the
  uniform run's front; behind it (rows 10 dx_c past z_t to 20 dx_c behind the front) the mean
  sigma_zz = -S within 0.03 % and every row-mean |v_z| < 0.4 % of v0.
- static: under a uniform pressure p the level change leaves an acceleration of up to
  0.086 p / (rho dx_f) (planar) and 0.134 p / (rho dx_f) (axisymmetric, where the axis residual
  0.025 adds) on the rows within 4 dx_f of it (the kernel-gradient correction C_i changes there,
  and the conjugate force of a corrected gradient is not zero for a constant stress on an
  irregular lattice); it is below 2e-4 beyond 6 dx_f and round-off beyond 8 dx_f. On the
  uniform lattice: round-off (planar), 0.025 at r = dx/2 (axisymmetric, test_target.py).

Runtime: the default cases take ~5 s together on an idle machine (numba cache warm, one
thread; 23 s measured at a load average of 4.5 on the 2 cores); the z_t = 200 dx_f cases are
marked slow (4-7 s each idle).
"""

from __future__ import annotations

import functools

import numba
import numpy as np
import pytest

from sph import Boundary, Particles, Target, lattice

from .helpers import RHO_PAPER, paper_elastic

DX = 1e-3            # fine spacing dx_f [m]
WIDTH = 8 * DX       # column width / radius [m]
V0 = 10.0            # [m/s]
N_FIXED = 3          # held fine rows at z = 0
N_COARSE = 60        # coarse rows beyond the level change


def _column(kind: str, geometry: str, n_fine: int, n_coarse: int) -> Particles:
    mat = paper_elastic()
    length = (n_fine + 2 * n_coarse) * DX
    if kind == "graded":
        lat = lattice.graded(WIDTH, length, DX, 2 * WIDTH, n_fine * DX, levels=2,
                             geometry=geometry)
    else:
        lat = lattice.uniform(WIDTH, length, DX, geometry=geometry)
    return Particles.from_lattice(lat, mat, geometry)


def _target(kind: str, geometry: str, n_fine: int, n_coarse: int) -> Target:
    mat = paper_elastic()
    parts = _column(kind, geometry, n_fine, n_coarse)
    fixed = parts.x[:, 1] < N_FIXED * DX
    parts.v[~fixed, 1] = -V0
    return Target(parts, mat, boundary=Boundary(outer="confined"), geometry=geometry,
                  fixed=fixed)


class _Rows:
    """Row means by the particles' initial rows (spacing dx from z = 0 up to z_hi)."""

    def __init__(self, z0: np.ndarray, dx: float, z_lo: float, z_hi: float):
        self.sel = np.where((z0 > z_lo) & (z0 < z_hi))[0]
        k = np.round((z0[self.sel] - z_lo) / dx - 0.5).astype(int)
        self.k = k
        self.cnt = np.bincount(k)

    def mean(self, f: np.ndarray) -> np.ndarray:
        return np.bincount(self.k, f[self.sel]) / self.cnt


def _front(z: np.ndarray, vz: np.ndarray) -> float | None:
    """Position where the row-mean v_z rises through -v0/2 (the last such row from z = 0)."""
    ahead = np.where(vz < -0.5 * V0)[0]
    behind = np.where(vz > -0.5 * V0)[0]
    if behind.size == 0 or ahead.size == 0:
        return None
    k = int(behind.max())
    if k + 1 >= z.size:
        return None
    f = (vz[k] + 0.5 * V0) / (vz[k] - vz[k + 1])
    return float(z[k] + f * (z[k + 1] - z[k]))


@functools.lru_cache(maxsize=None)
def wave_through_level_change(geometry: str, n_fine: int, n_coarse: int = N_COARSE) -> dict:
    """Run the graded and the uniform column side by side (module docstring); returns the
    measurements as a dict (fractions of S = rho c_L v0, of v0 and of c_L)."""
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return _wave(geometry, n_fine, n_coarse)
    finally:
        numba.set_num_threads(old)


def _wave(geometry: str, n_fine: int, n_coarse: int) -> dict:
    mat = paper_elastic()
    c = mat.sound_speed
    s_ref = RHO_PAPER * c * V0
    z_t = n_fine * DX
    length = (n_fine + 2 * n_coarse) * DX
    tg = _target("graded", geometry, n_fine, n_coarse)
    tu = _target("uniform", geometry, n_fine, n_coarse)
    fine_g = _Rows(tg.state.x[:, 1], DX, 0.0, z_t)
    fine_u = _Rows(tu.state.x[:, 1], DX, 0.0, z_t)
    coarse_g = _Rows(tg.state.x[:, 1], 2 * DX, z_t, length)
    all_u = _Rows(tu.state.x[:, 1], DX, 0.0, length)
    assert fine_g.cnt.size == fine_u.cnt.size == n_fine
    t_i = (z_t - N_FIXED * DX) / c
    refl, near, tail, own = [], [], [], []
    times, fronts_g, fronts_u = [], [], []
    while True:
        dt = min(tg.stable_dt(), tu.stable_dt())
        tg.step(dt)
        tu.step(dt)
        if tg.n_steps % 5:
            continue
        back = c * (tg.t - t_i)           # distance the reflection can have travelled
        if 15 * DX < back < z_t - 15 * DX:
            sg = fine_g.mean(tg.state.s[:, 1] - tg.state.p)
            su = fine_u.mean(tu.state.s[:, 1] - tu.state.p)
            z = fine_u.mean(tu.state.x[:, 1])
            d = (sg - su) / s_ref
            pair = 0.5 * (d[1:] + d[:-1])
            zp = 0.5 * (z[1:] + z[:-1])
            win = (zp > z_t - back) & (zp < z_t - 10 * DX)
            refl.append(np.abs(pair[win]).max())
            own.append(np.abs(0.5 * (su[1:] + su[:-1])[win] / s_ref + 1.0).max())
            near.append(np.abs(d[z > z_t - 10 * DX]).max())
            tail.append(np.abs(d[(z > z_t - back) & (z < z_t - 10 * DX)]).max())
        zc = coarse_g.mean(tg.state.x[:, 1])
        vc = coarse_g.mean(tg.state.v[:, 1])
        fg = _front(zc, vc)
        if fg is not None and fg > z_t + 20 * DX:
            times.append(tg.t)
            fronts_g.append(fg)
            fronts_u.append(_front(all_u.mean(tu.state.x[:, 1]), all_u.mean(tu.state.v[:, 1])))
            if fg > length - 25 * DX:
                break
        assert tg.t < 2.0 * length / c, "the front never reached the coarse end"
    assert tg.check_finite() is None and tu.check_finite() is None
    times, fronts_g, fronts_u = map(np.array, (times, fronts_g, fronts_u))
    szc = coarse_g.mean(tg.state.s[:, 1] - tg.state.p)
    behind = (zc > z_t + 20 * DX) & (zc < fronts_g[-1] - 40 * DX)
    return dict(
        reflection=float(max(refl)), uniform_own=float(max(own)),
        near=float(max(near)), tail=float(max(tail)), n_samples=len(refl),
        speed_g=float(np.polyfit(times, fronts_g, 1)[0] / c),
        speed_u=float(np.polyfit(times, fronts_u, 1)[0] / c),
        lag=float(np.abs(fronts_g - fronts_u).max()),
        amplitude=float(-szc[behind].mean() / s_ref), n_behind=int(behind.sum()),
        v_behind=float(np.abs(vc[behind]).max() / V0),
    )


# (geometry, z_t / dx_f, bound on the reflection): measured 1.80 / 1.15 % (planar), 1.72 / 1.10 %
# (axisymmetric); bounds a bit above
CASES = [("planar", 40, 0.025), ("planar", 100, 0.015),
         ("axisymmetric", 40, 0.025), ("axisymmetric", 100, 0.015)]


@pytest.mark.parametrize("geometry, n_fine, bound", CASES)
def test_plane_wave_reflection_at_level_change(geometry, n_fine, bound):
    """The reflected wave (one-coarse-spacing means, > 10 dx_f from the level change) stays
    below `bound` of rho c_L v0; the near-field checkerboard below 12 %, its tail below 5 %."""
    m = wave_through_level_change(geometry, n_fine)
    assert m["n_samples"] >= 5
    assert m["reflection"] < bound, m
    assert m["uniform_own"] < 0.005, m          # the scheme's own ringing is smaller still
    assert m["near"] < 0.12, m
    assert m["tail"] < 0.05, m


@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_plane_wave_transmission_through_level_change(geometry):
    """In the coarse part the front runs at c_L within 2 % and within 0.5 dx_c of the uniform
    column's front; behind it sigma_zz = -rho c_L v0 within 5 % and the column is at rest."""
    m = wave_through_level_change(geometry, 100)
    assert abs(m["speed_g"] - 1.0) < 0.02, m
    assert abs(m["speed_g"] - m["speed_u"]) < 0.005, m
    assert m["lag"] < 0.5 * 2 * DX, m
    assert m["n_behind"] >= 10, m
    assert abs(m["amplitude"] - 1.0) < 0.05, m
    assert m["v_behind"] < 0.05, m


@pytest.mark.slow
@pytest.mark.parametrize("geometry", ["planar", "axisymmetric"])
def test_plane_wave_through_level_change_far_from_the_drive(geometry):
    """Level change 200 dx_f from the drive (a smoother front, rising over 24 dx_f): reflection
    below 1.0 % (measured 0.81 % planar, 0.78 % axisymmetric), transmission as above."""
    m = wave_through_level_change(geometry, 200, 80)
    assert m["reflection"] < 0.010, m
    assert m["near"] < 0.13, m
    assert abs(m["speed_g"] - 1.0) < 0.02, m
    assert abs(m["amplitude"] - 1.0) < 0.05, m


@pytest.mark.parametrize("geometry, bound", [("planar", 0.10), ("axisymmetric", 0.15)])
def test_static_residual_at_level_change(geometry, bound):
    """Uniform pressure p on the confined graded column: the largest acceleration on the rows
    next to the level change is below `bound` p / (rho dx_f) (measured 0.086 planar, 0.134
    axisymmetric), below 1e-3 beyond 6 dx_f, round-off beyond 8 dx_f in z and, away from the
    level change, the same as on a uniform lattice (planar: round-off; axisymmetric: the axis
    residual, below 0.03)."""
    mat = paper_elastic()
    p0 = 1e8
    scale = p0 / (RHO_PAPER * DX)
    z_t = 30 * DX
    results = {}
    for kind in ("graded", "uniform"):
        if kind == "graded":
            lat = lattice.graded(WIDTH, 60 * DX, DX, 2 * WIDTH, z_t, levels=2, geometry=geometry)
        else:
            lat = lattice.uniform(WIDTH, 60 * DX, DX, geometry=geometry)
        parts = Particles.from_lattice(lat, mat, geometry)
        parts.p[:] = p0
        tgt = Target(parts, mat, boundary=Boundary(outer="confined"), geometry=geometry)
        tgt.compute_rates()
        z = parts.x[:, 1]
        inner = (z > 8 * DX) & (z < 52 * DX)          # clear of the free ends
        results[kind] = (np.abs(tgt.state.a) / scale, z, inner)
    a, z, inner = results["graded"]
    dist = np.abs(z - z_t)
    au, zu, inner_u = results["uniform"]
    uniform_resid = au[inner_u].max()
    if geometry == "planar":
        assert uniform_resid < 1e-12
    else:
        assert 0.02 < uniform_resid < 0.03          # a_r at r = dx/2 (test_target.py)
    assert au[inner_u, 1].max() < 1e-12
    assert a[inner].max() < bound
    assert a[inner & (dist > 6 * DX), 1].max() < 1e-3
    assert a[inner & (dist > 6 * DX), 0].max() < uniform_resid + 1e-3
    assert a[inner & (dist > 8 * DX), 1].max() < 1e-12
    np.testing.assert_allclose(a[inner & (dist > 8 * DX), 0].max(), uniform_resid, rtol=1e-6,
                               atol=1e-12)
