"""Every HJC constant of a concrete from its compressive strength fc and density rho0 alone.

A user knows fc and rho0 of their concrete, not fifteen HJC constants. :func:`hjc_from_fc` derives
the others by the rules below, anchored on the HJC 1993 set (:func:`sph.materials.hjc_1993`, fitted
to the 48 MPa, 2440 kg/m^3 concrete of Hanchak et al. 1992): every rule is a published scaling with
its coefficient set so that fc = 48 MPa, rho0 = 2440 kg/m^3 give that set exactly. With
``fc0 = 48 MPa``, ``rho00 = 2440 kg/m^3`` and the Young's-modulus ratio

    e = (rho0 / rho00)^1.5 (fc / fc0)^0.5

(the dependence of ACI 318-19 eq. 19.2.2.1.a, E_c = 0.043 w_c^1.5 sqrt(fc') [MPa, w_c in
kg/m^3]):

=========================  =============================================  =======================
constant                   rule                                           source
=========================  =============================================  =======================
A, B, N, C, smax           0.79, 1.60, 0.61, 0.007, 7.0 (normalised by    HJC 1993
                           fc, so the strength surface scales with fc)
D1, D2, efmin              0.04, 1.0, 0.01                                HJC 1993
rate0, residual_strength   1 /s, true                                     HJC 1993
G                          E_c / (2 (1 + 0.2)) = 14.86 GPa x e            ACI 318-19 19.2.2.1.a
                           (E_c = 35.66 GPa x e, Poisson ratio 0.2; ACI's with nu = 0.2, as
                           own coefficient gives 35.9 GPa at the anchor,  HJC 1993 (their
                           0.7 % above HJC's)                             E = 35.7 GPa)
T                          4 MPa x (fc / fc0)^(2/3)                       fib Model Code 2010
                           (0.30 fc^(2/3) [MPa] gives 3.96 MPa at the     eq. 5.1-3a, f_ctm
                           anchor, 1 % below HJC's 4 MPa)                 = 0.30 f_ck^(2/3)
p_crush                    fc / 3 (the pressure at the uniaxial           HJC 1993
                           compressive strength)
mu_crush                   p_crush / K_e, K_e = 16 GPa x e (HJC 1993's    HJC 1993
                           K_e = p_crush / mu_crush, scaled with E_c at   (mu_crush = p_crush/K)
                           their elastic Poisson ratio 0.145)
p_lock, K1, K2, K3         800 MPa, 85, -171, 208 GPa (the fully dense    HJC 1993
                           material, mb = rho / rho_grain - 1: no pores,
                           no fc)
mu_lock                    rho_grain / rho0 - 1, rho_grain = 1.1 rho00    HJC 1993 (mu_lock =
                           = 2684 kg/m^3 (0.10 at the anchor)             rho_grain / rho0 - 1)
=========================  =============================================  =======================

The rules hold for :data:`INPUT_RANGES`: 5 MPa <= fc <= 150 MPa (grouts to high-strength
concrete; ACI 318 and the fib code are written for 12-120 MPa, the rest is extrapolation) and
1440 <= rho0 <= 2560 kg/m^3 (the density range of the ACI 318 formula, below rho_grain so that
mu_lock > 0). Any constant given explicitly overrides its rule, and the later rules use it
(a given p_crush sets mu_crush = p_crush / K_e). A set that breaks the EOS is a ParameterError
naming the check and each derived constant in it with its rule and value.

Sources: T. J. Holmquist, G. R. Johnson, W. H. Cook, "A computational constitutive model for
concrete subjected to large strains, high strain rates, and high pressures", 14th Int. Symp.
Ballistics, Quebec, 1993, 591-600 (HJC 1993). ACI 318-19, Building Code Requirements for
Structural Concrete, eq. 19.2.2.1.a. fib Model Code for Concrete Structures 2010, eq. 5.1-3a.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from .errors import ParameterError, check_range
from .material_params import HJCParams

__all__ = ["INPUT_RANGES", "RULES", "derived_names", "hjc_from_fc", "rule_table"]

MPa = 1e6
FC0 = 48.0 * MPa      #: the anchor's fc [Pa] (HJC 1993)
RHO00 = 2440.0        #: the anchor's rho0 [kg/m^3] (HJC 1993)

#: Ranges of the two inputs (metadata as in :func:`sph.material_params.param`, SI, and ``why``).
_WHY = "the range of the fc-only HJC rules, sph.concrete"
INPUT_RANGES = {
    "fc": dict(kind="float", dim="stress", lo=5e6, hi=150e6, lo_open=False, hi_open=False,
               why=_WHY),
    "rho0": dict(kind="float", dim="density", lo=1440.0, hi=2560.0, lo_open=False,
                 hi_open=False, why=_WHY),
}


def _ref() -> HJCParams:
    from .materials import hjc_1993        # materials imports this module (material_from_dict)
    return hjc_1993()


def _e_ratio(v: dict) -> float:
    """e = (rho0 / rho00)^1.5 (fc / fc0)^0.5: E_c over the anchor's (ACI 318-19 19.2.2.1.a)."""
    return (v["rho0"] / RHO00) ** 1.5 * (v["fc"] / FC0) ** 0.5


def _kept(name: str):
    return f"HJC 1993's {name}", lambda v, r: getattr(r, name)


#: (constant, rule as text, rule(values so far, HJC 1993 set) -> value), in the order applied.
RULES: tuple[tuple[str, str, Any], ...] = tuple(
    [(name, *_kept(name)) for name in ("A", "B", "N", "C", "smax", "D1", "D2", "efmin",
                                        "rate0", "residual_strength", "p_lock", "K1", "K2",
                                        "K3")]
    + [
        ("G", "G = 14.86 GPa (rho0/2440)^1.5 (fc/48 MPa)^0.5",
         lambda v, r: r.G * _e_ratio(v)),
        ("T", "T = 4 MPa (fc/48 MPa)^(2/3)",
         lambda v, r: r.T * (v["fc"] / FC0) ** (2.0 / 3.0)),
        ("p_crush", "p_crush = fc/3",
         lambda v, r: v["fc"] / 3.0),
        ("mu_crush", "mu_crush = p_crush / (16 GPa (rho0/2440)^1.5 (fc/48 MPa)^0.5)",
         lambda v, r: r.mu_crush * (v["p_crush"] / r.p_crush) / _e_ratio(v)),
        ("mu_lock", "mu_lock = 2684 kg/m^3 / rho0 - 1",
         lambda v, r: r.mu_lock + (1.0 + r.mu_lock) * (RHO00 / v["rho0"] - 1.0)),
    ])

_RULE_TEXT = {name: text for name, text, _ in RULES}


def derived_names(table: dict) -> list[str]:
    """The HJC constants the rules fill in for ``table`` (a scene's material dict; 'kind' and
    'preset' ignored): the constants it leaves out, or [] when it gives every constant that has
    no default (a complete set: ``rate0`` and ``residual_strength`` then take their defaults)."""
    required = [f.name for f in dataclasses.fields(HJCParams)
                if f.default is dataclasses.MISSING]
    if all(name in table for name in required):
        return []
    return [name for name, _, _ in RULES if name not in table]


def hjc_from_fc(fc: float, rho0: float, **given: Any) -> HJCParams:
    """The HJC constants of a concrete of compressive strength ``fc`` [Pa] and density ``rho0``
    [kg/m^3] by the rules of the module docstring; ``given`` (SI, any HJCParams field) overrides
    a rule. Validated.

    Raises ParameterError: fc or rho0 outside :data:`INPUT_RANGES` (one line naming it and the
    range); a given name that is not an HJC constant; a set that breaks the EOS or a range (the
    message of :meth:`HJCParams.validate`, followed by each derived constant it names, with its
    rule and value).
    """
    for name, value in (("fc", fc), ("rho0", rho0)):
        m = INPUT_RANGES[name]
        unit = "MPa" if name == "fc" else "kg/m^3"
        scale = MPa if name == "fc" else 1.0
        check_range(name, value, m["lo"], m["hi"], lo_open=False,
                    text=f"the fc-only HJC rules (sph.concrete) hold for {m['lo'] / scale:g} "
                         f"<= {name} <= {m['hi'] / scale:g} {unit}")
    known = set(_RULE_TEXT)
    for key in given:
        if key not in known:
            raise ParameterError(f"{key!r} is not a parameter of HJCParams: known are fc, rho0, "
                                 f"{', '.join(_RULE_TEXT)}")
    ref = _ref()
    v: dict[str, Any] = {"fc": float(fc), "rho0": float(rho0), **given}
    derived = []
    for name, _, rule in RULES:
        if name not in v:
            v[name] = rule(v, ref)
            derived.append(name)
    fields = HJCParams.field_meta()
    mat = HJCParams(**{name: v[name] for name in fields})
    try:
        mat.validate()
    except ParameterError as exc:
        msg = str(exc)
        named = [n for n in derived if re.search(rf"\b{n}\b", msg)]
        if named:
            how = "; ".join(f"{n} = {v[n]:g} from the rule {_RULE_TEXT[n]}" for n in named)
            msg = f"{msg} (derived from fc = {fc:g} Pa, rho0 = {rho0:g} kg/m^3: {how})"
        raise ParameterError(msg) from None
    return mat


def rule_table(fc: float, rho0: float) -> list[tuple[str, float, str]]:
    """``[(constant, value (SI), rule)]`` of :func:`hjc_from_fc` (fc, rho0) for every constant
    a rule fills in (for documentation and reports)."""
    mat = hjc_from_fc(fc, rho0)
    return [(name, getattr(mat, name), text) for name, text, _ in RULES]
