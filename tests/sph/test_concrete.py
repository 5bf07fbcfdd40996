"""HJC constants from fc and rho0 (sph.concrete): the HJC 1993 anchor, the published rules, bad input.

References, independent of the code: the HJC 1993 set (Holmquist, Johnson & Cook 1993) as printed;
ACI 318-19 eq. 19.2.2.1.a, E_c = 0.043 w_c^1.5 sqrt(fc') [MPa]; fib Model Code 2010 eq. 5.1-3a,
f_ctm = 0.30 fc^(2/3) [MPa]; HJC 1993's p_crush = fc/3 and mu_lock = rho_grain/rho0 - 1.
"""

import dataclasses
import math

import pytest

from sph import materials as m
from sph.concrete import INPUT_RANGES, RULES, derived_names, hjc_from_fc, rule_table
from sph.eos import hjc_p_load
from sph.errors import ParameterError
from sph.material_params import DIMENSIONS, MATERIALS

MPa, GPa = 1e6, 1e9
SETS = [(14 * MPa, 2440.0), (48 * MPa, 2440.0), (51 * MPa, 2300.0), (100 * MPa, 1800.0),
        (5 * MPa, 2560.0), (150 * MPa, 1440.0)]


def aci_e(fc, rho0):
    """ACI 318-19 eq. 19.2.2.1.a: E_c = 0.043 w_c^1.5 sqrt(fc') MPa (fc' in MPa) -> [Pa]."""
    return 0.043 * rho0**1.5 * math.sqrt(fc / MPa) * MPa


def test_fc_48_rho_2440_is_the_hjc_1993_set():
    """The published HJC 1993 constants (Holmquist et al. 1993, their table), every one exact."""
    got = hjc_from_fc(48 * MPa, 2440.0)
    assert got == m.hjc_1993()
    printed = dict(rho0=2440.0, fc=48e6, A=0.79, B=1.60, N=0.61, C=0.007, smax=7.0, G=14.86e9,
                   D1=0.04, D2=1.0, efmin=0.01, T=4e6, p_crush=16e6, mu_crush=0.001,
                   p_lock=800e6, mu_lock=0.1, K1=85e9, K2=-171e9, K3=208e9, rate0=1.0)
    for name, value in printed.items():
        assert getattr(got, name) == value, name
    assert m.material_from_dict({"kind": "hjc", "fc": 48e6, "rho0": 2440.0}) == got


@pytest.mark.parametrize("fc, rho0", SETS)
def test_rules_follow_the_published_formulas(fc, rho0):
    mat = hjc_from_fc(fc, rho0)
    ref = m.hjc_1993()
    # normalised strength, damage and the fully dense EOS: HJC 1993's
    for name in ("A", "B", "N", "C", "smax", "D1", "D2", "efmin", "p_lock", "K1", "K2", "K3",
                 "rate0", "residual_strength"):
        assert getattr(mat, name) == getattr(ref, name), name
    # G: ACI 318's E_c (its rho0^1.5 fc^0.5) with nu = 0.2, coefficient on HJC's 14.86 GPa;
    # ACI's own coefficient is 0.7 % stiffer at the anchor, so G is within 1 % of ACI everywhere
    g_aci = aci_e(fc, rho0) / (2 * 1.2)
    assert mat.G / g_aci == pytest.approx(14.86e9 / (aci_e(48 * MPa, 2440.0) / 2.4), rel=1e-12)
    assert mat.G == pytest.approx(g_aci, rel=0.01)
    # K_e scales like G (HJC 1993's K_e / G = 16 / 14.86)
    assert mat.K_e / mat.G == pytest.approx(16.0 / 14.86, rel=1e-12)
    # T: the fib fc^(2/3) law, coefficient on HJC's 4 MPa (fib's 0.30 gives 1 % less)
    t_fib = 0.30 * (fc / MPa) ** (2 / 3) * MPa
    assert mat.T / t_fib == pytest.approx(4.0 / (0.30 * 48 ** (2 / 3)), rel=1e-12)
    assert mat.T == pytest.approx(t_fib, rel=0.02)
    # p_crush = fc / 3, mu_crush = p_crush / K_e, mu_lock = rho_grain / rho0 - 1
    assert mat.p_crush == pytest.approx(fc / 3, rel=1e-15)
    assert mat.mu_lock == pytest.approx(2684.0 / rho0 - 1.0, rel=1e-12)
    # the EOS is one curve: crush at (mu_crush, p_crush), lock where region III reaches p_lock
    prm = mat.to_array()
    assert hjc_p_load(prm, mat.mu_crush) == pytest.approx(mat.p_crush, rel=1e-12)
    assert hjc_p_load(prm, mat.mu_plock) == pytest.approx(mat.p_lock, rel=1e-9)
    assert mat.mu_crush < mat.mu_plock


def test_grout_values_by_hand():
    """fc = 14 MPa, rho0 = 2440 (the paper's grout) from the formulas written out."""
    mat = hjc_from_fc(14 * MPa, 2440.0)
    r = math.sqrt(14 / 48)
    assert mat.G == pytest.approx(14.86e9 * r, rel=1e-12)          # 8.03 GPa
    assert mat.T == pytest.approx(4e6 * (14 / 48) ** (2 / 3), rel=1e-12)   # 1.76 MPa
    assert mat.mu_crush == pytest.approx((14e6 / 3) / (16e9 * r), rel=1e-12)
    assert mat.sound_speed == pytest.approx(math.sqrt((16e9 + 4 * 14.86e9 / 3) / 2440) * r**0.5,
                                            rel=1e-12)


def test_overrides_replace_a_rule_and_feed_the_later_ones():
    mat = hjc_from_fc(14 * MPa, 2440.0, T=4e6, p_crush=16e6)
    assert mat.T == 4e6 and mat.p_crush == 16e6
    assert mat.K_e == pytest.approx(16e9 * math.sqrt(14 / 48), rel=1e-12)   # mu_crush followed
    d = {"kind": "hjc", "fc": 14e6, "rho0": 2440.0, "A": 0.9}
    assert derived_names(d) and "A" not in derived_names(d)
    assert m.material_from_dict(d) == hjc_from_fc(14e6, 2440.0, A=0.9)
    full = m.hjc_1993().to_dict()
    del full["rate0"], full["residual_strength"]
    assert derived_names(full) == []          # a complete set is never derived
    assert m.material_from_dict({**full, "fc": 200e6}).fc == 200e6


@pytest.mark.parametrize("key, value", [
    ("fc", -5e6), ("fc", 0.0), ("fc", 4.9e6), ("fc", 1e10), ("fc", math.nan), ("fc", "x"),
    ("rho0", 3000.0), ("rho0", 1000.0), ("rho0", -2440.0),
])
def test_bad_inputs_are_one_line_naming_the_key_and_the_range(key, value):
    args = {"fc": 48e6, "rho0": 2440.0, key: value}
    with pytest.raises(ParameterError) as err:
        m.material_from_dict({"kind": "hjc", **args})
    msg = str(err.value)
    assert msg.startswith(f"{key} = {value!r} is out of range") and "\n" not in msg, msg
    want = "5 <= fc <= 150 MPa" if key == "fc" else "1440 <= rho0 <= 2560 kg/m^3"
    assert want in msg, msg


def test_a_derived_set_that_breaks_the_eos_names_the_rule_and_value():
    with pytest.raises(ParameterError) as err:
        hjc_from_fc(48e6, 2440.0, p_lock=10e6)
    msg = str(err.value)
    assert msg.startswith("p_lock = 10000000.0 is out of range: p_lock must be > p_crush")
    assert "p_crush = 1.6e+07 from the rule p_crush = fc/3" in msg and "\n" not in msg
    with pytest.raises(ParameterError) as err:      # lock at mu = 2e-4, before the crush point
        hjc_from_fc(48e6, 2440.0, mu_lock=0.0, p_lock=17e6)
    msg = str(err.value)
    assert msg.startswith("mu_crush = 0.001 is out of range: mu_crush must be < mu_plock")
    assert "mu_crush = 0.001 from the rule mu_crush = p_crush /" in msg
    with pytest.raises(ParameterError, match="'fcc' is not a parameter of HJCParams"):
        hjc_from_fc(48e6, 2440.0, fcc=1.0)
    with pytest.raises(ParameterError, match="HJCParams is missing rho0: give fc and rho0"):
        m.material_from_dict({"kind": "hjc", "fc": 48e6})


def test_field_metadata_and_the_one_registry():
    assert set(MATERIALS) == {"elastic", "von_mises", "hjc"}
    for kind, cls in MATERIALS.items():
        assert cls.kind == kind
        for name, meta in cls.field_meta().items():
            assert meta["kind"] == "bool" or meta["dim"] in DIMENSIONS, (kind, name)
    hjc = m.HJCParams.field_meta()
    assert (hjc["fc"]["dim"], hjc["rho0"]["dim"], hjc["A"]["dim"]) == ("stress", "density",
                                                                        "dimensionless")
    assert m.field_meta({"kind": "hjc", "fc": 1, "rho0": 1})["fc"] == INPUT_RANGES["fc"]
    assert m.field_meta(m.hjc_1993().to_dict())["fc"]["hi"] == 1e9
    assert m.field_meta({"preset": "song_cai_2003"}) == hjc
    assert m.field_meta({"kind": "granite"}) == {}
    # every rule names an HJC field, each once, and fc, rho0 are the only inputs
    names = [name for name, _, _ in RULES]
    assert sorted(names + ["fc", "rho0"]) == sorted(f.name for f in dataclasses.fields(m.HJCParams))
    assert [row[0] for row in rule_table(14e6, 2440.0)] == names
