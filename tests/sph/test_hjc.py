"""HJC strength and damage: hand values, single-point drivers, an independent Python reference."""

import dataclasses
import math

import numpy as np
import pytest

from sph import eos
from sph import materials as m
from sph.hjc import hjc_fracture_strain, hjc_rate_factor, hjc_strength, hjc_strength_star
from sph.plasticity import j2

SC = m.song_cai_2003()
PRM = SC.to_array()
A, B, N, C, SMAX, TS = 0.79, 1.60, 0.61, 0.007, 7.0, 4.0 / 14.0
FC = 14e6


def star(p_star, damage=0.0, rate_star=1.0, residual=True):
    return hjc_strength_star(p_star, damage, rate_star, A, B, N, C, SMAX, TS, residual)


# ------------------------------------------------------------------ point physics, hand values
def test_strength_surface_hand_values():
    assert star(0.0) == pytest.approx(0.79, rel=1e-12)
    assert star(1.0) == pytest.approx(0.79 + 1.60, rel=1e-12)
    assert star(3.0) == pytest.approx(0.79 + 1.60 * 3.0**0.61, rel=1e-12)      # 3.917
    assert star(3.0) == pytest.approx(3.917, abs=1e-3)
    assert star(5.0, damage=0.5) == pytest.approx(0.395 + 1.6 * 5.0**0.61, rel=1e-12)
    # Smax cap: A + B p*^N = 7 at p* = ((7 - 0.79)/1.6)^(1/0.61) = 9.25
    p_cap = ((7 - 0.79) / 1.6) ** (1 / 0.61)
    assert star(0.99 * p_cap) < 7.0 and star(1.01 * p_cap) == 7.0 and star(50.0) == 7.0
    assert hjc_strength(PRM, 14e6, 0.0, 0.5) == pytest.approx(14e6 * 2.39, rel=1e-12)


def test_rate_factor_only_above_reference_rate():
    assert hjc_rate_factor(0.01, C) == 1.0 and hjc_rate_factor(1.0, C) == 1.0
    assert hjc_rate_factor(100.0, C) == pytest.approx(1 + 0.007 * math.log(100.0), rel=1e-12)
    assert star(1.0, rate_star=1e4) == pytest.approx(2.39 * (1 + 0.007 * math.log(1e4)))
    assert star(50.0, rate_star=1e4) == 7.0          # cap after the rate factor
    # rate* = rate / rate0
    assert hjc_strength(PRM, 14e6, 0.0, 1e3) == pytest.approx(
        14e6 * 2.39 * (1 + 0.007 * math.log(1e3)), rel=1e-12)


def test_tension_rule():
    # sigma* = A [(1 - D) + p*/T*] for p* < 0: continuous at 0, zero at -T*(1 - D)
    for damage in (0.0, 0.3, 0.9):
        assert star(-1e-12, damage) == pytest.approx(A * (1 - damage), rel=1e-9)
        assert star(-0.5 * TS * (1 - damage), damage) == pytest.approx(0.5 * A * (1 - damage))
        assert star(-TS * (1 - damage), damage) == pytest.approx(0.0, abs=1e-12)
        assert star(-TS, damage) == 0.0
    assert star(-0.1, 0.0, rate_star=100.0) == pytest.approx(
        A * (1 - 0.1 / TS) * (1 + C * math.log(100.0)))
    assert star(-0.01, 1.0) == 0.0
    # fully damaged, compression: residual friction B p*^N (HJC) or nothing
    assert star(2.0, 1.0) == pytest.approx(1.6 * 2.0**0.61)
    assert star(2.0, 1.0, residual=False) == 0.0


def test_fracture_strain():
    assert hjc_fracture_strain(1.0, TS, 0.04, 1.0, 0.01) == pytest.approx(0.04 * (1 + TS))
    assert hjc_fracture_strain(-TS, TS, 0.04, 1.0, 0.01) == 0.01
    assert hjc_fracture_strain(-1.0, TS, 0.04, 1.0, 0.01) == 0.01
    assert hjc_fracture_strain(0.0, TS, 0.04, 2.0, 0.001) == pytest.approx(0.04 * TS**2)


# ------------------------------------------------------------------ single-point drivers
def test_uniaxial_strain_compression_through_crush_and_lock():
    rate, dt, n = 1.0e3, 1e-7, 2200             # mu up to exp(0.22) - 1 = 0.246 (region III)
    h = m.run_point(SC, dt, np.tile([0.0, -rate, 0.0, 0.0], (n, 1)))
    mu, p = h["mu"], h["p"]
    assert mu[-1] > SC.mu_plock + 0.05 and mu[0] < SC.mu_crush
    p_expected = np.array([eos.hjc_p_load(PRM, x) for x in mu])
    assert np.allclose(p, p_expected, rtol=1e-12, atol=1e-6)     # always loading
    dp = np.abs(np.diff(p))
    assert np.all(dp <= 1.01 * np.diff(mu) * max(SC.K_e, eos.hjc_unload_modulus(PRM, mu[-1])))
    # deviator capped by the strength surface at every step (rate* = 2/3 rate = 667)
    sig_eq = np.sqrt(3 * np.array([j2(*row) for row in h["s"]]))
    d_prev = np.concatenate([[0.0], h["damage"][:-1]])           # strength uses the old D
    sig_y = np.array([hjc_strength(PRM, pi, di, 2 * rate / 3) for pi, di in zip(p, d_prev)])
    assert np.all(sig_eq <= sig_y * (1 + 1e-12))
    yielded = h["eps_p"] > 0
    assert yielded.sum() > 0.9 * n
    assert np.allclose(sig_eq[yielded], sig_y[yielded], rtol=1e-10)
    assert sig_eq[-1] == pytest.approx(7.0 * FC, rel=1e-12)            # capped by Smax at the end
    # compression: the deviator is axial, s_zz < 0, s_rr = s_tt
    assert h["s"][-1, 1] < 0 and h["s"][-1, 0] == pytest.approx(h["s"][-1, 2])
    # damage grew from plastic strain and crush, bounded by 1; sound speed from the tangent
    assert 0 < h["damage"][-1] < 1
    k_t = eos.hjc_unload_modulus(PRM, mu[-1])
    assert h["c"][-1] == pytest.approx(math.sqrt((k_t + 4 * SC.G / 3) / h["rho"][-1]))
    assert h["c"][0] == pytest.approx(math.sqrt((SC.K_e + 4 * SC.G / 3) / h["rho"][0]))
    # dwp is the plastic work sigma_y d_eps_p / rho
    d_eps = np.diff(np.concatenate([[0.0], h["eps_p"]]))
    assert np.allclose(h["dwp"], sig_y * d_eps / h["rho"], rtol=1e-10, atol=1e-20)


def test_hydrostatic_load_unload_through_the_kernel():
    """Equal normal rates: no deviator, p on the EOS path, damage from the crush strain only."""
    dt, n = 1e-6, 300
    r = math.log(1.12) / (n * dt) / 3              # to mu = 0.12 (region II), then back 0.06
    hist = np.concatenate([np.tile([-r, -r, -r, 0.0], (n, 1)), np.tile([r, r, r, 0.0], (n // 2, 1))])
    h = m.run_point(SC, dt, hist)
    assert np.all(h["s"] == 0.0) and np.all(h["eps_p"] == 0.0)
    mu, p = h["mu"], h["p"]
    k_max = int(np.argmax(mu))
    assert mu[k_max] == pytest.approx(0.12, rel=1e-9) and h["mu_max"][-1] == mu[k_max]
    k_u = eos.hjc_unload_modulus(PRM, mu[k_max])
    assert np.allclose(p[k_max:], np.maximum(p[k_max] - k_u * (mu[k_max] - mu[k_max:]), -4e6 * (
        1 - h["damage"][-1])), rtol=1e-9)
    # D = sum d_mu_p / max(D1 (p* + T*), EFMIN) along the loading, by hand
    mu_c = np.array([eos.hjc_plastic_mu(PRM, x) for x in mu[: k_max + 1]])
    d_mu_p = np.diff(np.concatenate([[0.0], mu_c]))
    eps_f = np.maximum(0.04 * (p[: k_max + 1] / FC + TS), 0.01)
    assert h["damage"][k_max] == pytest.approx(np.sum(d_mu_p / eps_f), rel=1e-9)
    assert h["damage"][-1] == h["damage"][k_max] > 0.05     # no damage on unloading
    assert h["c"][-1] == pytest.approx(math.sqrt((k_u + 4 * SC.G / 3) / h["rho"][-1]))


def test_no_crush_damage_in_the_fully_dense_region():
    dt, n = 1e-6, 300
    r = math.log(1.25) / (n * dt) / 3                  # hydrostatic to mu = 0.25 (region III)
    h = m.run_point(SC, dt, np.tile([-r, -r, -r, 0.0], (n, 1)))
    dense = h["mu"] > SC.mu_plock
    k = int(np.argmax(dense))
    assert dense[-1] and k > 0 and np.all(h["eps_p"] == 0.0)
    assert np.all(h["damage"][k:] == h["damage"][k])    # crush ended at mu_plock
    mu_c = eos.hjc_crush_strain(PRM, SC.mu_plock)
    assert 0.0 < h["damage"][k] < mu_c / 0.01


def _triaxial(mat, mu_target, shear_rate, n_comp=200, n_shear=600, dt=1e-5):
    """Hydrostatic compression to mu_target, then isochoric shear d = g (1, -1, 0, 0)."""
    vol_rate = math.log(1 + mu_target) / (n_comp * dt)
    hist = [np.tile([-vol_rate / 3] * 3 + [0.0], (n_comp, 1)),
            np.tile([shear_rate, -shear_rate, 0.0, 0.0], (n_shear, 1))]
    return m.run_point(mat, dt, np.concatenate(hist))


@pytest.mark.parametrize("mu_target", [0.0003, 0.0009, 0.02, 0.08, 0.2])
def test_triaxial_paths_reproduce_strength_surface(mu_target):
    nodmg = dataclasses.replace(SC, D1=1e9, efmin=1e9)       # undamaged
    h = _triaxial(nodmg, mu_target, shear_rate=0.5)           # rate* = 2/sqrt(3) 0.5 < 1
    p = h["p"][-1]
    assert p == pytest.approx(eos.hjc_p_load(PRM, mu_target), rel=1e-9)   # fixed p*
    assert np.ptp(h["p"][200:]) < 1e-6 * p
    p_star = p / FC
    sig_eq = math.sqrt(3 * j2(*h["s"][-1]))
    expected = min(A + B * p_star**N, SMAX) * FC
    assert sig_eq == pytest.approx(expected, rel=1e-10)
    assert h["damage"][-1] < 1e-6
    if p_star > 9.3:
        assert sig_eq == pytest.approx(7 * FC)


def test_triaxial_with_rate_and_with_damage():
    nodmg = dataclasses.replace(SC, D1=1e9, efmin=1e9)
    g = 200.0                                    # rate* = 2 g / sqrt(3) = 230.9
    h = _triaxial(nodmg, 0.0009, shear_rate=g, dt=1e-8)
    p_star = h["p"][-1] / FC
    sig_eq = math.sqrt(3 * j2(*h["s"][-1]))
    rate_star = 2 * g / math.sqrt(3)
    assert sig_eq == pytest.approx((A + B * p_star**N) * (1 + C * math.log(rate_star)) * FC,
                                   rel=1e-9)
    # with damage: D grows by d_eps_p / (D1 (p* + T*)) (no crush in region I), strength follows
    h = _triaxial(SC, 0.0009, shear_rate=0.5, n_shear=3000)
    p_star = h["p"][-1] / FC
    eps_f = 0.04 * (p_star + TS)
    assert h["damage"][-1] == pytest.approx(min(h["eps_p"][-1] / eps_f, 1.0), rel=1e-9)
    d_old = h["damage"][-2]
    sig_eq = math.sqrt(3 * j2(*h["s"][-1]))
    assert sig_eq == pytest.approx((A * (1 - d_old) + B * p_star**N) * FC, rel=1e-9)


@pytest.mark.parametrize("residual", [True, False])
def test_damage_reaches_one_in_tension(residual):
    mat = dataclasses.replace(SC, residual_strength=residual)
    rate, dt, n = 10.0, 1e-5, 400                 # uniaxial strain tension to eps_zz = 0.04
    h = m.run_point(mat, dt, np.tile([0.0, rate, 0.0, 0.0], (n, 1)))
    assert np.all(h["p"] >= -4e6 * (1 - np.concatenate([[0.0], h["damage"][:-1]])) - 1e-6)
    # the deviator yields (and damages) on the way, so the floor -T (1 - D) is reached at D > 0
    assert -4e6 <= h["p"].min() < -3.5e6
    k1 = int(np.argmax(h["damage"] >= 1.0))
    assert h["damage"][k1] == 1.0 and k1 > 0
    # in tension eps_f = max(D1 T* D, EFMIN) in [0.01, 0.0114]: failure at that plastic strain
    assert 0.0099 < h["eps_p"][k1] < 0.0116
    after = slice(k1 + 1, None)
    assert np.all(h["s"][after] == 0.0)                          # no deviator
    assert np.all(h["p"][after] == 0.0)                          # no tension
    assert np.all(h["dwp"][after] == 0.0)
    # recompressed, the failed particle carries pressure again (HJC: and friction if residual)
    back = m.run_point(mat, dt, np.tile([0.0, -rate, 0.0, 0.0], (480, 1)), state=h["state"])
    assert back["p"][-1] > 2 * 16e6                              # crushing (region II)
    sig_eq = math.sqrt(3 * j2(*back["s"][-1]))
    rf = 1 + C * math.log(2 * rate / 3)
    if residual:
        assert sig_eq == pytest.approx(B * (back["p"][-1] / FC) ** N * rf * FC, rel=1e-9)
    else:
        assert sig_eq == 0.0


def test_pure_rotation_keeps_j2_and_pressure():
    nodmg = dataclasses.replace(SC, D1=1e9, efmin=1e9)
    h = _triaxial(nodmg, 0.0009, shear_rate=0.5, n_shear=100)     # inside the surface
    st = h["state"]
    j0, p0 = j2(*st["s"][0]), h["p"][-1]
    sig_eq0 = math.sqrt(3 * j0)
    assert 0 < sig_eq0 < 0.9 * hjc_strength(PRM, p0, 0.0, 0.0)
    r = m.run_point(nodmg, 1e-6, np.zeros((400, 4)), w_history=np.full(400, 5e3), state=st)
    js = np.array([j2(*row) for row in r["s"]])
    assert np.max(np.abs(js / j0 - 1)) < 1e-12        # round-off over 400 steps
    assert np.allclose(r["p"], p0, rtol=1e-14) and np.all(r["eps_p"] == st["eps_p"][0])
    assert np.ptp(r["s"][:, 3]) > 0.5 * sig_eq0 / math.sqrt(3)    # it rotated
    z = m.run_point(SC, 1e-6, np.zeros((50, 4)), w_history=np.full(50, 5e3))
    assert np.all(z["s"] == 0.0) and np.all(z["p"] == 0.0)


# ------------------------------------------------------------------ independent reference
def _reference_hjc(mat, dt, rho, d, w, s, damage, mu_max):
    """Pure-Python HJC update written from the docstrings (no sph.eos / sph.hjc code)."""
    G, fc, TS_ = mat.G, mat.fc, mat.T / mat.fc
    a = 0.5 * w * dt
    cs, sn = (1 - a * a) / (1 + a * a), 2 * a / (1 + a * a)
    S = np.array([[s[0], s[3]], [s[3], s[1]]])
    R = np.array([[cs, sn], [-sn, cs]])
    S = R @ S @ R.T
    tr = d[0] + d[1] + d[2]
    dd = np.array([d[0] - tr / 3, d[1] - tr / 3, d[2] - tr / 3, d[3]])
    sv = np.array([S[0, 0], S[1, 1], s[2], S[0, 1]]) + 2 * G * dt * dd
    mu = rho / mat.rho0 - 1
    mpl, kd = mat.mu_plock, mat.K_d

    def load(x):
        if x <= mat.mu_crush:
            return mat.K_e * x
        if x <= mpl:
            return mat.p_crush + (mat.p_lock - mat.p_crush) * (x - mat.mu_crush) / (mpl - mat.mu_crush)
        mb = (x - mat.mu_lock) / (1 + mat.mu_lock)
        return mat.K1 * mb + mat.K2 * mb**2 + mat.K3 * mb**3

    def ku(x):
        if x <= mat.mu_crush:
            return mat.K_e
        if x < mpl:
            return mat.K_e + (x - mat.mu_crush) / (mpl - mat.mu_crush) * (kd - mat.K_e)
        mb = (x - mat.mu_lock) / (1 + mat.mu_lock)
        return max(kd, (mat.K1 + 2 * mat.K2 * mb + 3 * mat.K3 * mb**2) / (1 + mat.mu_lock))

    def mup(x):
        return 0.0 if x <= mat.mu_crush else x - load(x) / ku(x)

    mmax = max(mu, mu_max)
    p = load(mu) if mu >= mu_max else load(mu_max) - ku(mu_max) * (mu_max - mu)
    p = max(p, -mat.T * (1 - damage))
    dmup = max(mup(min(mmax, mpl)) - mup(min(mu_max, mpl)), 0.0)     # crush ends at mu_plock
    ps = p / fc
    rate = math.sqrt(2 / 3 * (dd[0]**2 + dd[1]**2 + dd[2]**2 + 2 * dd[3]**2))
    rf = 1 + mat.C * math.log(rate / mat.rate0) if rate > mat.rate0 else 1.0
    if ps >= 0:
        base = mat.A * (1 - damage) + mat.B * ps**mat.N
    else:
        base = max(mat.A * ((1 - damage) + ps / TS_), 0.0)
    sy = fc * min(base * rf, mat.smax)
    seq = math.sqrt(1.5 * (sv[0]**2 + sv[1]**2 + sv[2]**2 + 2 * sv[3]**2))
    deps = 0.0
    if seq > sy:
        deps = (seq - sy) / (3 * G)
        sv = sv * sy / seq
    ef = max(mat.D1 * max(ps + TS_, 0.0) ** mat.D2, mat.efmin)
    dmg = min(damage + (deps + dmup) / ef, 1.0) if deps + dmup > 0 else damage
    c = math.sqrt((ku(mmax) + 4 * G / 3) / (rho if mu > 0 else mat.rho0))   # rho floored at rho0
    return sv, p, dmg, deps, mmax, c, (sy * deps / rho if deps > 0 else 0.0)


def test_kernel_matches_independent_reference_on_random_states():
    rng = np.random.default_rng(7)
    n = 3000
    mat = SC
    rho = mat.rho0 * (1 + rng.choice([-0.002, 0.0005, 0.02, 0.1, 0.2], n) * rng.uniform(0, 1.2, n))
    d = rng.normal(0, 1, (n, 4)) * rng.choice([1e-1, 1e2, 1e4], (n, 1))
    w = rng.normal(0, 1e4, n)
    s = rng.normal(0, 1, (n, 4)) * rng.choice([1e5, 1e7, 1e8], (n, 1))
    s[:, 2] = -s[:, 0] - s[:, 1]
    damage = np.where(rng.uniform(size=n) < 0.1, 1.0, rng.uniform(0, 0.99, n))
    # mu_max above mu (unloading), equal, or below it (loading through a region boundary)
    mu_max = np.maximum(rho / mat.rho0 - 1 + rng.choice([0.0, 0.03, -0.002, -0.05], n), 0.0)
    out_s, p, dmg, eps_p, mm, c, dwp = (s.copy(), np.zeros(n), damage.copy(), np.zeros(n),
                                        mu_max.copy(), np.zeros(n), np.zeros(n))
    dt = 1e-7
    m.update_material(mat.code, mat.to_array(), dt, rho, np.zeros(n), d, w, out_s, p, dmg,
                      eps_p, mm, c, dwp)
    n_plastic = 0
    for i in range(n):
        sv, pr, dr, er, mr, cr, wr = _reference_hjc(mat, dt, rho[i], d[i], w[i], s[i],
                                                    damage[i], mu_max[i])
        scale = max(np.abs(s[i]).max(), 1e5)
        assert np.allclose(out_s[i], sv, rtol=1e-9, atol=1e-9 * scale), i
        assert p[i] == pytest.approx(pr, rel=1e-10, abs=1e-3), i
        assert dmg[i] == pytest.approx(dr, rel=1e-9, abs=1e-14), i
        assert eps_p[i] == pytest.approx(er, rel=1e-9, abs=1e-18), i
        assert mm[i] == mr and c[i] == pytest.approx(cr, rel=1e-12), i
        assert dwp[i] == pytest.approx(wr, rel=1e-9, abs=1e-12), i
        n_plastic += er > 0
    assert 0.2 * n < n_plastic < 0.95 * n        # both the elastic fast path and returns exercised
