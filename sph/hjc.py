"""Holmquist-Johnson-Cook (HJC 1993) strength and damage: point physics for one particle.

Normalised quantities: sigma* = sigma_eq / fc, p* = p / fc, T* = T / fc, rate* = rate / rate0.

Strength (Song & Cai 2003 eq. 16; HJC 1993), capped at Smax:

    p* >= 0:  sigma* = [A (1 - D) + B p*^N] R(rate*)
    p* <  0:  sigma* = A [(1 - D) + p*/T*] R(rate*),  and sigma* >= 0     (tension rule)
    sigma* <= Smax (the cap applies after the rate factor)

Tension rule (eq. 16 is undefined for p* < 0): the OpenRadioss law-126 type linear branch, written
so that it is continuous with eq. 16 at p* = 0 (value A (1 - D)) and vanishes exactly at the damaged
tension cutoff p* = -T* (1 - D) of :mod:`sph.eos`; at D = 1 it is zero for every p* <= 0.

Rate factor: R = 1 + C ln(rate*) for rate* > 1 and R = 1 otherwise (no strength loss below the
reference rate), with rate = the equivalent deviatoric strain rate sqrt(2/3 d':d') and rate0 = 1 s^-1.

Damage (HJC 1993; the paper's missing eqs. 17-18):

    D += (d_eps_p + d_mu_p) / eps_f,   eps_f = max(D1 (p* + T*)^D2, EFMIN),   D <= 1

d_eps_p: equivalent plastic strain increment of the radial return; d_mu_p: plastic volumetric
(crush) strain increment, the growth of the crush strain mu_c(mu_max) = mu_p(min(mu_max, mu_plock))
of :mod:`sph.eos`, i.e. the part of a region-II compression the unloading line does not recover
(zero in region I, in the fully dense region III and on unloading). p* + T* is clipped at 0
before the power; D uses the undamaged T*. The strength and the tension cutoff of a step use the
damage at its start. A fully damaged particle keeps its compressive pressure (the EOS), loses all tension (cutoff
-T (1 - D) = 0) and all deviatoric strength at p <= 0; in compression it keeps HJC's residual
frictional strength B p*^N when ``residual_strength`` is set (eq. 16 at D = 1, the default) and
otherwise loses its deviator entirely.
"""

import math

from numba import njit

from .eos import hjc_pressure
from .material_layout import (I_A, I_B, I_C, I_D1, I_D2, I_EFMIN, I_FC, I_G, I_INV_FC,
                              I_INV_RATE0, I_INV_RHO0, I_INV_T, I_N, I_PSTAR_CAP, I_RESIDUAL,
                              I_SMAX, I_TSTAR, bind_caches)
from .plasticity import (deviatoric_rate, equivalent_strain_rate, jaumann_rotate,
                         j2, radial_return)


@njit(cache=True, inline="always")
def hjc_rate_factor(rate_star, c):
    """Rate factor R = 1 + C ln(rate*) for rate* > 1, else 1 [-]."""
    if rate_star > 1.0:
        return 1.0 + c * math.log(rate_star)
    return 1.0


@njit(cache=True, inline="always")
def hjc_strength_star(p_star, damage, rate_star, a, b, n, c, smax, t_star, residual):
    """Normalised HJC strength sigma* (eq. 16 with the tension rule and the Smax cap) [-].

    p_star = p/fc, damage D in [0, 1], rate_star = rate/rate0, a, b, n, c, smax: HJC constants,
    t_star = T/fc, residual: keep B p*^N at D = 1 (see module docstring).
    """
    one_d = 1.0 - damage
    if p_star >= 0.0:
        if damage >= 1.0 and not residual:
            return 0.0
        base = a * one_d + b * p_star ** n
    else:
        base = a * (one_d + p_star / t_star)
        if base <= 0.0:
            return 0.0
    sig = base * hjc_rate_factor(rate_star, c)
    return sig if sig < smax else smax


@njit(cache=True, inline="always")
def hjc_strength(prm, p, damage, rate):
    """Dimensional HJC strength sigma_y = fc sigma*(p/fc, D, rate/rate0) [Pa]. prm: HJC layout.

    Shortcut (same value): for p* >= p*_cap = (Smax/B)^(1/N) the term B p*^N alone reaches the
    cap, so sigma* = Smax without evaluating the power and the logarithm (unless D = 1 without
    residual strength).
    """
    p_star = p * prm[I_INV_FC]
    residual = prm[I_RESIDUAL] > 0.5
    if p_star >= prm[I_PSTAR_CAP] and (residual or damage < 1.0):
        return prm[I_FC] * prm[I_SMAX]
    return prm[I_FC] * hjc_strength_star(p_star, damage, rate * prm[I_INV_RATE0], prm[I_A],
                                         prm[I_B], prm[I_N], prm[I_C], prm[I_SMAX],
                                         prm[I_TSTAR], residual)


@njit(cache=True, inline="always")
def hjc_fracture_strain(p_star, t_star, d1, d2, efmin):
    """Strain to fracture eps_f = max(D1 (p* + T*)^D2, EFMIN) [-], with p* + T* clipped at 0."""
    x = p_star + t_star
    if x <= 0.0:
        return efmin
    ef = d1 * x if d2 == 1.0 else d1 * x ** d2
    return ef if ef > efmin else efmin


@njit(cache=True, inline="always")
def hjc_point(prm, dt, rho, drr, dzz, dtt, drz, w, srr, szz, stt, srz, damage, eps_p, mu_max):
    """One HJC material update of one particle.

    Order: Jaumann rotation of s with w, elastic trial s += 2 G dt d', EOS at mu = rho/rho0 - 1
    (with the old D in the tension cutoff), strength at (p, old D, rate), radial return, damage
    update. Inputs: prm HJC vector, dt [s], rho [kg/m^3], strain rate d (rr, zz, tt, rz) [1/s],
    spin w [1/s], deviator s [Pa], damage D, eps_p, mu_max. Returns
    (srr, szz, stt, srz, p, damage, eps_p, mu_max, c, dwp) with c = sqrt((K_t + 4G/3)/max(rho, rho0))
    [m/s]
    and dwp = sigma_y d_eps_p / rho [J/kg].
    """
    g = prm[I_G]
    srr, szz, stt, srz = jaumann_rotate(srr, szz, stt, srz, w, dt)
    ddrr, ddzz, ddtt, ddrz, _tr = deviatoric_rate(drr, dzz, dtt, drz)
    g2dt = 2.0 * g * dt
    srr += g2dt * ddrr
    szz += g2dt * ddzz
    stt += g2dt * ddtt
    srz += g2dt * ddrz

    mu = rho * prm[I_INV_RHO0] - 1.0
    p, mu_max, k_t, d_mu_p = hjc_pressure(prm, mu, mu_max, damage)

    fc = prm[I_FC]
    sig_eq2 = 3.0 * j2(srr, szz, stt, srz)
    # Fast path: the strength is never below the rate-free bound
    #   fc min(A [(1 - D) + min(p*, 0)/T*], Smax) (zero if that is negative),
    # so a trial deviator inside it is elastic: no strength evaluation, no sqrt, pow or log.
    p_neg = p if p < 0.0 else 0.0
    lower = prm[I_A] * ((1.0 - damage) + p_neg * prm[I_INV_T])
    if lower > prm[I_SMAX]:
        lower = prm[I_SMAX]
    if lower < 0.0:
        lower = 0.0
    lower *= fc
    d_eps_p = 0.0
    sig_y = 0.0
    if sig_eq2 > lower * lower:
        rate = equivalent_strain_rate(ddrr, ddzz, ddtt, ddrz)
        sig_y = hjc_strength(prm, p, damage, rate)
        srr, szz, stt, srz, d_eps_p = radial_return(srr, szz, stt, srz, math.sqrt(sig_eq2),
                                                    sig_y, g)

    inc = d_eps_p + d_mu_p
    if inc > 0.0:
        eps_f = hjc_fracture_strain(p * prm[I_INV_FC], prm[I_TSTAR], prm[I_D1], prm[I_D2],
                                    prm[I_EFMIN])
        damage += inc / eps_f
        if damage > 1.0:
            damage = 1.0
    eps_p += d_eps_p
    inv_rho = 1.0 / rho
    # Sound speed with rho floored at rho0: below rho0 the concrete is either near the tension
    # cutoff (mu > -T/K_e, rho ~ rho0) or fractured and opened up (no pressure, no deviator), which
    # regains its stiffness only once recompressed to rho0. sqrt(M / rho) of an opened-up ejecta
    # particle (rho ~ rho0 / 4) would double c and halve the time step for no stiffness at all.
    inv_rho_c = inv_rho if mu > 0.0 else prm[I_INV_RHO0]
    c = math.sqrt((k_t + (4.0 / 3.0) * g) * inv_rho_c)
    dwp = sig_y * d_eps_p * inv_rho
    return srr, szz, stt, srz, p, damage, eps_p, mu_max, c, dwp


bind_caches(globals())
