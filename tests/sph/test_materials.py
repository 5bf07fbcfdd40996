"""Material dataclasses, presets, the update_material kernel: elastic, von Mises, Jaumann, threads."""

import math

import numba
import numpy as np
import pytest

from sph import material_layout as lay
from sph import materials as m
from sph.errors import ParameterError
from sph.plasticity import j2, jaumann_rotate


# ------------------------------------------------------------------ dataclasses and presets
def test_song_cai_preset_constants_and_derived():
    mat = m.song_cai_2003()
    mat.validate()
    assert mat.code == m.HJC == 2 and mat.kind == "hjc"
    assert (mat.fc, mat.A, mat.B, mat.N, mat.C, mat.smax) == (14e6, 0.79, 1.60, 0.61, 0.007, 7.0)
    assert (mat.K1, mat.K2, mat.K3) == (17.4e9, 38.8e9, 29.8e9)
    assert mat.K_e == pytest.approx(16e9, rel=1e-12)
    # docs/physics.md section 3: region III reaches p_lock at mu = 0.146
    assert mat.mu_plock == pytest.approx(0.1461, abs=5e-4)
    mb = (mat.mu_plock - mat.mu_lock) / (1 + mat.mu_lock)
    assert mat.K1 * mb + mat.K2 * mb**2 + mat.K3 * mb**3 == pytest.approx(800e6, rel=1e-10)
    # c_L = sqrt((K_e + 4G/3)/rho0) = 3831 m/s
    assert mat.sound_speed == pytest.approx(3831.0, abs=1.0)
    assert mat.rho0 == 2440.0 and mat.shear_modulus == 14.86e9 and mat.bulk_modulus == mat.K_e


def test_hjc_1993_preset():
    mat = m.hjc_1993()
    mat.validate()
    assert (mat.fc, mat.K1, mat.K2, mat.K3) == (48e6, 85e9, -171e9, 208e9)
    mb = (mat.mu_plock - 0.1) / 1.1
    assert 85e9 * mb - 171e9 * mb**2 + 208e9 * mb**3 == pytest.approx(800e6, rel=1e-10)
    assert mat.K_d == 85e9        # region III tangent at mu_plock is softer than K1
    assert set(m.PRESETS) >= {"song_cai_2003", "hjc_1993", "steel_4340_elastic"}


def test_to_array_layout():
    mat = m.song_cai_2003()
    a = mat.to_array()
    assert a.dtype == np.float64 and a.shape == (lay.N_HJC,)
    assert a[lay.I_RHO0] == 2440.0 and a[lay.I_G] == 14.86e9 and a[lay.I_K] == pytest.approx(16e9)
    assert a[lay.I_FC] == 14e6 and a[lay.I_N] == 0.61 and a[lay.I_T] == 4e6
    assert a[lay.I_K3] == 29.8e9 and a[lay.I_MUPLOCK] == mat.mu_plock
    assert a[lay.I_TSTAR] == pytest.approx(4.0 / 14.0)
    assert a[lay.I_KD] == mat.K_d and a[lay.I_RESIDUAL] == 1.0
    assert a[lay.I_INV_T] * 4e6 == pytest.approx(1.0) and a[lay.I_INV_FC] * 14e6 == pytest.approx(1.0)
    assert a[lay.I_INV_RHO0] * 2440.0 == pytest.approx(1.0) and a[lay.I_INV_RATE0] == 1.0
    # B p*^N alone reaches Smax at p*_cap: 1.6 p^0.61 = 7
    assert 1.6 * a[lay.I_PSTAR_CAP] ** 0.61 == pytest.approx(7.0, rel=1e-12)
    el = m.ElasticParams(rho0=7850.0, E=200e9, nu=0.3)
    b = el.to_array()
    assert b.shape == (lay.N_ELASTIC,)
    assert b[lay.I_K] == pytest.approx(200e9 / (3 * 0.4)) and b[lay.I_G] == pytest.approx(200e9 / 2.6)
    vm = m.VonMisesParams(rho0=2700.0, E=70e9, nu=0.33, yield_stress=300e6)
    assert vm.to_array()[lay.I_YIELD] == 300e6 and vm.code == m.VON_MISES and vm.kind == "von_mises"
    assert vm.sound_speed == pytest.approx(math.sqrt((vm.bulk_modulus + 4 * vm.shear_modulus / 3)
                                                     / 2700.0))


def test_dict_round_trip_and_overrides():
    for mat in (m.song_cai_2003(), m.steel_4340_elastic(),
                m.VonMisesParams(rho0=2700.0, E=70e9, nu=0.33, yield_stress=3e8)):
        d = mat.to_dict()
        assert type(mat).from_dict(d) == mat
        assert m.material_from_dict(d) == mat
    got = m.material_from_dict({"preset": "song_cai_2003", "fc": 20e6})
    assert got.fc == 20e6 and got.K1 == 17.4e9
    with pytest.raises(ParameterError, match="'fcc' is not a parameter"):
        m.material_from_dict({"preset": "song_cai_2003", "fcc": 20e6})
    with pytest.raises(ParameterError, match="preset = 'nope'"):
        m.material_from_dict({"preset": "nope"})
    with pytest.raises(ParameterError, match="kind = 'foo'"):
        m.material_from_dict({"kind": "foo"})
    with pytest.raises(ParameterError, match="ElasticParams is missing nu"):
        m.material_from_dict({"kind": "elastic", "rho0": 7850.0, "E": 2e11})
    with pytest.raises(ParameterError, match="E = 'stiff' is out of range"):
        m.material_from_dict({"kind": "elastic", "rho0": 7850.0, "E": "stiff", "nu": 0.3})
    with pytest.raises(ParameterError, match="residual_strength = 'no'"):
        m.material_from_dict({"preset": "song_cai_2003", "residual_strength": "no"})
    off = m.material_from_dict({"preset": "song_cai_2003", "residual_strength": False})
    assert off.residual_strength is False and off.to_array()[lay.I_RESIDUAL] == 0.0


@pytest.mark.parametrize("field, value, fragment", [
    ("fc", -1.0, "fc = -1.0 is out of range"),
    ("N", 1.5, "N = 1.5 is out of range"),
    ("efmin", 0.0, "efmin = 0.0 is out of range"),
    ("mu_crush", 0.0, "mu_crush = 0.0"),
    ("p_lock", 10e6, "p_lock = 10000000.0 is out of range: p_lock must be > p_crush"),
    ("K1", 0.0, "K1 = 0.0"),
])
def test_hjc_validate_names_parameter(field, value, fragment):
    d = m.song_cai_2003().to_dict()
    d[field] = value
    with pytest.raises(ParameterError, match=fragment.replace("(", r"\(")) as err:
        m.material_from_dict(d)
    assert "\n" not in str(err.value)


def test_elastic_validate_names_parameter():
    with pytest.raises(ParameterError, match="nu = 0.5 is out of range"):
        m.ElasticParams(rho0=1.0, E=1.0, nu=0.5).validate()
    with pytest.raises(ParameterError, match="yield_stress = 0.0"):
        m.VonMisesParams(rho0=1.0, E=1.0, nu=0.2, yield_stress=0.0).validate()


# ------------------------------------------------------------------ kernel: elastic
def test_elastic_uniaxial_strain():
    mat = m.ElasticParams(rho0=7850.0, E=200e9, nu=0.3)
    K, G = mat.bulk_modulus, mat.shear_modulus
    rate, dt, n = -1e3, 1e-8, 20                 # total eps_zz = -2e-4
    h = m.run_point(mat, dt, np.tile([0.0, rate, 0.0, 0.0], (n, 1)))
    eps = rate * dt * n
    sig = h["sigma"][-1]
    # sigma_zz = (K + 4G/3) eps, sigma_rr = sigma_tt = (K - 2G/3) eps; the EOS uses
    # mu = rho/rho0 - 1 = exp(-eps) - 1 = -eps (1 + O(eps)), hence rel 3e-4
    assert sig[1] == pytest.approx((K + 4 * G / 3) * eps, rel=3e-4)
    assert sig[0] == pytest.approx((K - 2 * G / 3) * eps, rel=3e-4)
    assert sig[2] == pytest.approx(sig[0], rel=1e-12) and sig[3] == 0.0
    assert h["c"][-1] == pytest.approx(math.sqrt((K + 4 * G / 3) / h["rho"][-1]), rel=1e-12)
    assert np.all(h["dwp"] == 0.0)


def test_elastic_pure_shear_and_rotation_invariant():
    mat = m.ElasticParams(rho0=7850.0, E=200e9, nu=0.3)
    G = mat.shear_modulus
    dt, n, g = 1e-8, 10, 1e3
    h = m.run_point(mat, dt, np.tile([0.0, 0.0, 0.0, g], (n, 1)))
    assert h["s"][-1, 3] == pytest.approx(2 * G * g * dt * n, rel=1e-12)
    assert h["p"][-1] == 0.0
    # now spin it: J2 conserved to round-off, no stress from zero, tt untouched
    s0 = h["state"]["s"][0].copy()
    h2 = m.run_point(mat, 1e-6, np.zeros((500, 4)), w_history=np.full(500, 3e3),
                     state={"s": s0[None, :]})
    j_before = j2(*s0)
    j_after = np.array([j2(*row) for row in h2["s"]])
    assert np.max(np.abs(j_after / j_before - 1.0)) < 1e-13
    assert np.ptp(h2["s"][:, 3]) > 0.5 * abs(s0[3])          # it did rotate
    h3 = m.run_point(mat, 1e-6, np.zeros((50, 4)), w_history=np.full(50, 3e3))
    assert np.all(h3["s"] == 0.0)


def test_jaumann_matches_rate_to_first_order_and_is_a_rotation():
    srr, szz, stt, srz = 3e6, -1e6, -2e6, 1.5e6
    w, dt = 50.0, 1e-6
    nrr, nzz, ntt, nrz = jaumann_rotate(srr, szz, stt, srz, w, dt)
    # rate form: ds_rr = 2 w s_rz, ds_zz = -2 w s_rz, ds_rz = w (s_zz - s_rr)
    assert (nrr - srr) / dt == pytest.approx(2 * w * srz, rel=1e-4)
    assert (nzz - szz) / dt == pytest.approx(-2 * w * srz, rel=1e-4)
    assert (nrz - srz) / dt == pytest.approx(w * (szz - srr), rel=1e-4)
    assert ntt == stt
    # finite rotation by phi = 2 atan(w dt / 2): 90 degrees swaps rr and zz, flips rz
    phi_w = 2.0 * math.tan(math.pi / 4) / 1.0   # w dt giving phi = pi/2
    r = jaumann_rotate(srr, szz, stt, srz, phi_w, 1.0)
    assert r[0] == pytest.approx(szz, abs=1e-9 * 3e6) and r[1] == pytest.approx(srr, abs=1e-9 * 3e6)
    assert r[3] == pytest.approx(-srz, abs=1e-9 * 3e6)


# ------------------------------------------------------------------ kernel: von Mises
def test_von_mises_yield_perfect_plasticity_and_work():
    Y = 300e6
    mat = m.VonMisesParams(rho0=2700.0, E=70e9, nu=0.33, yield_stress=Y)
    G = mat.shear_modulus
    # pure shear d_rz = g: sigma_eq = sqrt(3) s_rz, elastic until s_rz = Y/sqrt(3)
    g, dt, n = 1e3, 1e-7, 400
    h = m.run_point(mat, dt, np.tile([0.0, 0.0, 0.0, g], (n, 1)))
    s_rz = h["s"][:, 3]
    t_y = Y / math.sqrt(3.0) / (2 * G * g)            # yield time
    k_y = int(t_y / dt)
    assert np.all(np.abs(s_rz[: k_y - 1] - 2 * G * g * dt * np.arange(1, k_y)) < 1e-6 * Y)
    assert np.allclose(math.sqrt(3.0) * s_rz[k_y + 1:], Y, rtol=1e-12)   # on the surface
    # plastic strain: total equivalent strain beyond yield, eps_eq = 2 g t / sqrt(3)
    t_end = n * dt
    eps_p_expected = 2 * g * (t_end - t_y) / math.sqrt(3.0)
    assert h["eps_p"][-1] == pytest.approx(eps_p_expected, rel=1e-6)
    # plastic work = total work - elastic energy stored (per unit mass)
    w_total = np.sum(2 * s_rz * g * dt) / mat.rho0      # s:d = 2 s_rz d_rz (end-of-step stress)
    w_elastic = s_rz[-1] ** 2 / (2 * G) / mat.rho0
    # the discrete power sum uses the end-of-step stress: the yield step is off by O(dt)
    assert np.sum(h["dwp"]) == pytest.approx(w_total - w_elastic, rel=2e-3)
    assert np.sum(h["dwp"]) == pytest.approx(Y * h["eps_p"][-1] / mat.rho0, rel=1e-12)


# ------------------------------------------------------------------ kernel: many particles, threads
def _random_inputs(n, seed=1):
    rng = np.random.default_rng(seed)
    mat = m.song_cai_2003()
    rho = mat.rho0 * (1.0 + rng.uniform(-0.002, 0.25, n))
    d = rng.normal(0.0, 2e3, (n, 4))
    w = rng.normal(0.0, 2e3, n)
    s = rng.normal(0.0, 3e7, (n, 4))
    s[:, 2] = -s[:, 0] - s[:, 1]
    damage = rng.uniform(0.0, 1.0, n)
    damage[: n // 10] = 1.0
    mu_max = np.maximum(rho / mat.rho0 - 1.0 + rng.uniform(-0.01, 0.05, n), 0.0)
    return mat, rho, d, w, s, damage, mu_max


def _call(code, prm, dt, rho, d, w, s, damage, mu_max):
    n = rho.shape[0]
    out = dict(s=s.copy(), p=np.zeros(n), damage=damage.copy(), eps_p=np.zeros(n),
               mu_max=mu_max.copy(), c=np.zeros(n), dwp=np.zeros(n))
    m.update_material(code, prm, dt, rho, np.zeros(n), d, w, out["s"], out["p"], out["damage"],
                      out["eps_p"], out["mu_max"], out["c"], out["dwp"])
    return out


def test_kernel_thread_count_independent_and_matches_single_particle():
    mat, rho, d, w, s, damage, mu_max = _random_inputs(4000)
    prm = mat.to_array()
    vm = m.VonMisesParams(rho0=2440.0, E=30e9, nu=0.2, yield_stress=5e7)
    n_threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = _call(mat.code, prm, 1e-7, rho, d, w, s, damage, mu_max)
        one_vm = _call(vm.code, vm.to_array(), 1e-7, rho, d, w, s, damage, mu_max)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = _call(mat.code, prm, 1e-7, rho, d, w, s, damage, mu_max)
        two_vm = _call(vm.code, vm.to_array(), 1e-7, rho, d, w, s, damage, mu_max)
    finally:
        numba.set_num_threads(n_threads)
    for key in one:
        assert np.array_equal(one[key], two[key]), key
        assert np.array_equal(one_vm[key], two_vm[key]), key
    assert np.any(one_vm["eps_p"] > 0) and np.all(one_vm["damage"] == damage)
    # row independence: particle 17 alone gives the same row
    i = 17
    alone = _call(mat.code, prm, 1e-7, rho[i:i + 1], d[i:i + 1], w[i:i + 1], s[i:i + 1],
                  damage[i:i + 1], mu_max[i:i + 1])
    for key in one:
        assert np.array_equal(one[key][i:i + 1], alone[key]), key
    assert np.all(np.isfinite(one["s"])) and np.all(one["c"] > 0)
    assert np.all((one["damage"] >= damage) & (one["damage"] <= 1.0))


def test_kernel_caches_keyed_on_all_material_sources():
    """numba keys a cache on its own file only; sph.material_layout re-keys ours (stale-cache guard)."""
    from sph import eos, hjc, plasticity
    for disp in (m.update_material, hjc.hjc_point, eos.hjc_pressure, plasticity.jaumann_rotate):
        assert lay.cache_bound(disp), disp


def test_kernel_rejects_unknown_kind():
    mat, rho, d, w, s, damage, mu_max = _random_inputs(4)
    with pytest.raises(ValueError):
        _call(7, mat.to_array(), 1e-7, rho, d, w, s, damage, mu_max)
