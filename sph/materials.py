"""Target materials: named presets, the scene-dict reader and the per-step material kernel.

People build a frozen dataclass (:class:`HJCParams`, :class:`ElasticParams`,
:class:`VonMisesParams`, declared with their units and ranges in :mod:`sph.material_params`, one
registry :data:`MATERIALS` by kind), take a preset (:data:`PRESETS`), derive an HJC concrete from
fc and rho0 alone (:func:`hjc_from_fc`, :mod:`sph.concrete`) or read a scene's dict
(:func:`material_from_dict`). The stepper hands ``mat.code`` and ``mat.to_array()`` (layout:
:mod:`sph.material_layout`) to :func:`update_material` once per step, after the kinematics (strain
rate, spin and density of the step are known).

Conventions (docs/design.md): SI units; stress positive in tension, pressure positive in
compression; symmetric tensors as (rr, zz, tt, rz); d_rz is the tensor shear; the spin is
w = 0.5 (du/dz - dv/dr).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .concrete import INPUT_RANGES, derived_names, hjc_from_fc
from .errors import ParameterError
from .hjc import hjc_point
from .material_layout import ELASTIC, HJC, I_G, I_K, I_RHO0, I_YIELD, VON_MISES
from . import material_layout as _lay
from .material_params import MATERIALS, ElasticParams, HJCParams, VonMisesParams
from .plasticity import elastic_point, von_mises_point
from .rates import S_FLUSH, flush

__all__ = [
    "ELASTIC", "VON_MISES", "HJC", "ElasticParams", "VonMisesParams", "HJCParams",
    "MATERIALS", "song_cai_2003", "hjc_1993", "steel_4340_elastic", "PRESETS",
    "material_from_dict", "field_meta", "hjc_from_fc", "update_material", "run_point",
    "ParameterError",
]

# ----------------------------------------------------------------------------- presets
#: SI multiples for the presets (sph imports only numpy and numba, so not coupling.units)
MPa = 1e6
GPa = 1e9


def song_cai_2003() -> HJCParams:
    """HJC concrete as printed in Song & Cai (2003), section 4.

    Song Shun-cheng, Cai Hong-nian, "SPH algorithm for projectile penetrating into concrete",
    Explosion and Shock Waves 23(1):56-60, 2003: fc = 14 MPa, A = 0.79, B = 1.60, N = 0.61,
    C = 0.007, Smax = 7.0, G = 14.86 GPa, D1 = 0.04, D2 = 1.0, EFMIN = 0.01, T = 4 MPa,
    p_crush = 16 MPa, mu_crush = 0.001, p_lock = 800 MPa, mu_lock = 0.1, K1 = 17.4 GPa,
    K2 = 38.8 GPa, K3 = 29.8 GPa. These are the constants of Holmquist, Johnson & Cook (1993,
    14th Int. Symp. Ballistics) with fc set to the Forrestal (1996) grout. The paper gives no
    density: rho0 = 2440 kg/m^3 is HJC's (1993) concrete. Derived: K_e = 16 GPa,
    mu_plock = 0.1461, c_L = 3831 m/s.
    """
    return HJCParams(rho0=2440.0, fc=14 * MPa, A=0.79, B=1.60, N=0.61, C=0.007, smax=7.0,
                     G=14.86 * GPa, D1=0.04, D2=1.0, efmin=0.01, T=4 * MPa,
                     p_crush=16 * MPa, mu_crush=0.001, p_lock=800 * MPa, mu_lock=0.1,
                     K1=17.4 * GPa, K2=38.8 * GPa, K3=29.8 * GPa, rate0=1.0)


def hjc_1993() -> HJCParams:
    """The original 48 MPa HJC concrete (Holmquist, Johnson & Cook 1993, 14th Int. Symp. Ballistics).

    fc = 48 MPa, A = 0.79, B = 1.60, N = 0.61, C = 0.007, Smax = 7, G = 14.86 GPa, D1 = 0.04,
    D2 = 1.0, EFMIN = 0.01, T = 4 MPa, p_crush = 16 MPa, mu_crush = 0.001, p_lock = 800 MPa,
    mu_lock = 0.1, K1 = 85 GPa, K2 = -171 GPa, K3 = 208 GPa, rho0 = 2440 kg/m^3
    (derived mu_plock = 0.1106).
    """
    return HJCParams(rho0=2440.0, fc=48 * MPa, A=0.79, B=1.60, N=0.61, C=0.007, smax=7.0,
                     G=14.86 * GPa, D1=0.04, D2=1.0, efmin=0.01, T=4 * MPa,
                     p_crush=16 * MPa, mu_crush=0.001, p_lock=800 * MPa, mu_lock=0.1,
                     K1=85 * GPa, K2=-171 * GPa, K3=208 * GPa, rate0=1.0)


def steel_4340_elastic() -> ElasticParams:
    """Linear-elastic 4340 steel (Forrestal et al. 1996 projectile): rho0 = 7850, E = 200 GPa, nu = 0.3."""
    return ElasticParams(rho0=7850.0, E=200 * GPa, nu=0.3)


PRESETS = {
    "song_cai_2003": song_cai_2003,
    "hjc_1993": hjc_1993,
    "steel_4340_elastic": steel_4340_elastic,
}



def material_from_dict(d: dict):
    """Material from a scene dict (SI values), validated. Three forms:

    - ``{'preset': name, <overrides>}``: the named preset, any other keys override its fields;
    - ``{'kind': kind, <every field>}``: the class :data:`MATERIALS` registers under kind
      ('elastic', 'von_mises', 'hjc');
    - ``{'kind': 'hjc', 'fc': ..., 'rho0': ..., <any constants>}``: the constants left out are
      derived from fc and rho0 (:func:`sph.concrete.hjc_from_fc`, rules and sources there).
    """
    d = dict(d)
    if "preset" in d:
        name = d.pop("preset")
        if name not in PRESETS:
            raise ParameterError(f"preset = {name!r} is unknown: known are {', '.join(PRESETS)}")
        base = PRESETS[name]().to_dict()
        kind = d.pop("kind", base["kind"])
        if kind != base["kind"]:
            raise ParameterError(f"kind = {kind!r} does not match preset {name!r} "
                                 f"({base['kind']!r})")
        base.update(d)
        return MATERIALS[base["kind"]].from_dict(base)
    kind = d.get("kind")
    if kind not in MATERIALS:
        raise ParameterError(f"kind = {kind!r} is unknown: known are {', '.join(MATERIALS)} "
                             "(or give 'preset')")
    if kind == HJCParams.kind and derived_names(d):
        d.pop("kind")
        missing = [name for name in ("fc", "rho0") if name not in d]
        if missing:
            raise ParameterError(f"HJCParams is missing {', '.join(missing)}: give fc and rho0 "
                                 "(the other constants follow from them, sph.concrete) or every "
                                 f"constant ({', '.join(HJCParams.field_meta())})")
        return hjc_from_fc(d.pop("fc"), d.pop("rho0"), **d)
    return MATERIALS[kind].from_dict(d)


def field_meta(d: dict) -> dict[str, dict]:
    """``{name: metadata}`` (dim, range; :func:`sph.material_params.param`) of the fields of the
    material a scene dict describes (:func:`material_from_dict`'s forms), {} for an unknown kind
    or preset. For an HJC set derived from fc and rho0 those two carry the rules' input ranges
    (:data:`sph.concrete.INPUT_RANGES`)."""
    preset, kind = d.get("preset"), d.get("kind")
    if "preset" in d:
        cls = type(PRESETS[preset]()) if isinstance(preset, str) and preset in PRESETS else None
    else:
        cls = MATERIALS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        return {}
    meta = cls.field_meta()
    if "preset" not in d and cls is HJCParams and derived_names(d):
        meta.update(INPUT_RANGES)
    return meta


# ----------------------------------------------------------------------------- kernel
@njit(cache=True, inline="always")
def _store_stress(s, p, i, s0, s1, s2, s3, pi):
    """Row i of the deviator s (N, 4) and pressure p (N,) [Pa], values below S_FLUSH as 0."""
    s[i, 0] = flush(s0, S_FLUSH)
    s[i, 1] = flush(s1, S_FLUSH)
    s[i, 2] = flush(s2, S_FLUSH)
    s[i, 3] = flush(s3, S_FLUSH)
    p[i] = flush(pi, S_FLUSH)


@njit(parallel=True, cache=True)
def update_material(code, params, dt, rho, e, d, w, s, p, damage, eps_p, mu_max, c, dwp):
    """Constitutive update of all particles for one step (the stepper calls it after the kinematics).

    code: the material's kernel tag ``mat.code``, ELASTIC (0), VON_MISES (1) or HJC (2);
    params: ``mat.to_array()`` (float64, layout in
    sph.material_layout); dt [s]. Per particle i (writes row i only; thread-count independent):

    rho (N,) current density [kg/m^3] (in); e (N,) specific internal energy [J/kg] (in, unused by
    these energy-independent EOSs); d (N, 4) strain rate rr, zz, tt, rz [1/s] (tensor shear, in);
    w (N,) spin w_rz = 0.5 (du/dz - dv/dr) [1/s] (in); s (N, 4) deviator [Pa] (in/out);
    p (N,) pressure [Pa] (out); damage (N,) (in/out, HJC only); eps_p (N,) equivalent plastic
    strain (in/out); mu_max (N,) largest mu = rho/rho0 - 1 reached (in/out); c (N,) sound speed
    [m/s] (out); dwp (N,) plastic work increment per unit mass sigma_y d_eps_p / rho [J/kg] (out).

    Steps: Jaumann rotation of s (Cayley, J2-preserving), trial s += 2 G dt d', EOS (elastic and
    von Mises p = K mu; HJC three regions, unloading, tension cutoff), yield surface and radial
    return, HJC damage; c = sqrt((K_t + 4G/3)/rho) with K_t the tangent bulk modulus (sph.eos).
    """
    if code != ELASTIC and code != VON_MISES and code != HJC:
        raise ValueError("update_material: code must be 0 (elastic), 1 (von Mises) or 2 (HJC)")
    n = rho.shape[0]
    rho0 = params[I_RHO0]
    g = params[I_G]
    k = params[I_K]
    if code == HJC:
        for i in prange(n):
            (s0, s1, s2, s3, pi, di, epi, mmi, ci, wpi) = hjc_point(
                params, dt, rho[i], d[i, 0], d[i, 1], d[i, 2], d[i, 3], w[i],
                s[i, 0], s[i, 1], s[i, 2], s[i, 3], damage[i], eps_p[i], mu_max[i])
            _store_stress(s, p, i, s0, s1, s2, s3, pi)
            c[i] = ci
            damage[i] = di
            eps_p[i] = epi
            mu_max[i] = mmi
            dwp[i] = wpi
    elif code == VON_MISES:
        y = params[I_YIELD]
        for i in prange(n):
            (s0, s1, s2, s3, pi, ci, depi, wpi) = von_mises_point(
                g, k, rho0, y, dt, rho[i], d[i, 0], d[i, 1], d[i, 2], d[i, 3],
                w[i], s[i, 0], s[i, 1], s[i, 2], s[i, 3])
            _store_stress(s, p, i, s0, s1, s2, s3, pi)
            c[i] = ci
            eps_p[i] += depi
            dwp[i] = wpi
            mu = rho[i] / rho0 - 1.0
            if mu > mu_max[i]:
                mu_max[i] = mu
    else:
        for i in prange(n):
            (s0, s1, s2, s3, pi, ci) = elastic_point(
                g, k, rho0, dt, rho[i], d[i, 0], d[i, 1], d[i, 2], d[i, 3], w[i],
                s[i, 0], s[i, 1], s[i, 2], s[i, 3])
            _store_stress(s, p, i, s0, s1, s2, s3, pi)
            c[i] = ci
            dwp[i] = 0.0
            mu = rho[i] / rho0 - 1.0
            if mu > mu_max[i]:
                mu_max[i] = mu


# ----------------------------------------------------------------------------- point driver
def run_point(material, dt: float, d_history, w_history=None, n_particles: int = 1,
              state: dict | None = None) -> dict:
    """Drive particles through a prescribed strain-rate history with :func:`update_material`.

    material: a params dataclass; dt [s]; d_history (n_steps, 4) strain rate rr, zz, tt, rz [1/s]
    applied to every particle; w_history (n_steps,) spin [1/s] (default 0). The density follows
    the continuity equation exactly for a constant rate over the step,
    rho <- rho exp(-tr(d) dt), before each material update. state: optional initial
    {'rho', 's', 'damage', 'eps_p', 'mu_max'} (default: rho0, zero stress, undamaged).
    Returns the history of particle 0: dict of arrays 'rho', 'mu', 'p', 's' (n_steps, 4),
    'damage', 'eps_p', 'mu_max', 'c', 'dwp', 'sigma' (n_steps, 4) total stress s - p I
    (tt from s_tt - p, rz = s_rz) and the final 'state' of all particles.
    """
    d_history = np.ascontiguousarray(d_history, dtype=np.float64)
    n_steps = d_history.shape[0]
    w_history = (np.zeros(n_steps) if w_history is None
                 else np.ascontiguousarray(w_history, dtype=np.float64))
    n = n_particles
    st = {"rho": np.full(n, material.rho0), "s": np.zeros((n, 4)), "damage": np.zeros(n),
          "eps_p": np.zeros(n), "mu_max": np.zeros(n)}
    if state is not None:
        for key, val in state.items():
            st[key] = np.array(val, dtype=np.float64).copy()
    rho, s, damage, eps_p, mu_max = st["rho"], st["s"], st["damage"], st["eps_p"], st["mu_max"]
    e = np.zeros(n)
    p = np.zeros(n)
    c = np.zeros(n)
    dwp = np.zeros(n)
    d = np.zeros((n, 4))
    w = np.zeros(n)
    prm = material.to_array()
    hist = {key: np.zeros(n_steps) for key in
            ("rho", "mu", "p", "damage", "eps_p", "mu_max", "c", "dwp")}
    hist["s"] = np.zeros((n_steps, 4))
    for k in range(n_steps):
        d[:] = d_history[k]
        w[:] = w_history[k]
        rho *= math.exp(-(d_history[k, 0] + d_history[k, 1] + d_history[k, 2]) * dt)
        update_material(material.code, prm, dt, rho, e, d, w, s, p, damage, eps_p, mu_max,
                        c, dwp)
        hist["rho"][k] = rho[0]
        hist["mu"][k] = rho[0] / material.rho0 - 1.0
        hist["p"][k] = p[0]
        hist["s"][k] = s[0]
        hist["damage"][k] = damage[0]
        hist["eps_p"][k] = eps_p[0]
        hist["mu_max"][k] = mu_max[0]
        hist["c"][k] = c[0]
        hist["dwp"][k] = dwp[0]
    sig = hist["s"].copy()
    sig[:, :3] -= hist["p"][:, None]
    hist["sigma"] = sig
    hist["state"] = {"rho": rho, "s": s, "damage": damage, "eps_p": eps_p, "mu_max": mu_max,
                     "p": p, "c": c}
    return hist


_lay.bind_caches(globals())
