"""Property-based tests of scene files (GitHub issue 6): random keys, types, ranges, missing
sections and unit typos.

Every generated TOML file must end in exactly one of two ways:

- a valid :class:`coupling.scene.Scene` whose values equal what the file said, converted to SI
  with a unit table kept here (independent of ``coupling.units``), every key the file left out
  at its code default, and the resolved scene keeping every explicit value; the resolved scene's
  TOML (what ``scene.toml`` of a run holds, and what ``--resume`` reads back) loads to an equal
  scene;
- a :class:`coupling.errors.SceneError` with a one-line message that names the key
  (``section.key``) and says what is allowed.

Never another exception, never a key accepted and ignored, never a unit misread. A small sample
of valid random scenes is also run (tiny target, 20 us of simulated time) to show that what
parses also runs. Runtime of the file: about 10-20 s (hypothesis max_examples 25-80,
deadline=None; the runs reuse numba's on-disk cache).
"""

from __future__ import annotations

import dataclasses
import json
import math
import string
import tomllib
from importlib import resources

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from coupling.errors import SceneError
from coupling.scene import (AUTO, ImpactSpec, NumericsSpec, OutputSpec, ProjectileSpec, Scene,
                            TargetSpec, load_scene, loads_scene)
from coupling.sizing import production_dx

SECTIONS = {"projectile": ProjectileSpec, "target": TargetSpec, "impact": ImpactSpec,
            "numerics": NumericsSpec, "output": OutputSpec}

#: Unit factors to SI, written out here on purpose (not imported from coupling.units).
UNITS = {
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "km": 1e3, "in": 0.0254},
    "mass": {"kg": 1.0, "g": 1e-3},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9},
    "velocity": {"m/s": 1.0, "km/s": 1e3, "ft/s": 0.3048, "mm/us": 1e3},
    "stress": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9},
    "density": {"kg/m^3": 1.0, "g/cm^3": 1e3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
}
#: words an error message uses to say what is allowed
ALLOWED = ("must", "choose", "use ", "expected", "takes one of", "known", "presets are", "neither",
           "give ")

SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def meta(section: str) -> dict[str, dict]:
    return {f.name: dict(f.metadata) for f in dataclasses.fields(SECTIONS[section])}


def defaults(section: str) -> dict:
    return {f.name: getattr(SECTIONS[section](), f.name)
            for f in dataclasses.fields(SECTIONS[section])}


# ------------------------------------------------------------------------------------------
# a TOML writer of our own (scalars and one level of tables)
# ------------------------------------------------------------------------------------------

def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)                      # a TOML basic string for these texts
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_text(doc: dict) -> str:
    lines = [f"{k} = {toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for section, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def load_text(text: str, tmp_path_factory) -> Scene:
    path = tmp_path_factory.mktemp("scene") / "fuzz.toml"
    path.write_text(text, encoding="utf-8")
    return load_scene(path)


def check_error(exc: SceneError, key: str | None = None) -> str:
    msg = str(exc)
    assert "\n" not in msg, msg
    assert any(w in msg for w in ALLOWED), f"the message does not say what is allowed: {msg}"
    if key is not None:
        assert key in msg, f"the message does not name {key}: {msg}"
    return msg


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-12, abs=0.0)
    return a == b


# ------------------------------------------------------------------------------------------
# strategies
# ------------------------------------------------------------------------------------------

@st.composite
def valid_value(draw, section: str, key: str):
    """(TOML value, expected SI value) inside the key's documented range."""
    m = meta(section)[key]
    kind = m["kind"]
    if kind == "material":
        name = draw(st.sampled_from(["song_cai_2003", "hjc_1993"]))
        return name, name
    if kind == "choice":
        choices = m["choices"]
        c = draw(st.sampled_from(list(choices)))
        return c, c
    if kind == "bool":
        b = draw(st.booleans())
        return b, b
    if kind == "grading":
        g = draw(st.sampled_from([1, 2, 3, 4, "auto", "none", 2.0]))
        return g, (1 if g == "none" else (AUTO if g == "auto" else int(g)))
    if kind == "int":
        n = draw(st.integers(int(m["lo"]), int(min(m["hi"], 10**6))))
        return n, n
    if m["auto"] and draw(st.integers(0, 4)) == 0:
        return draw(st.sampled_from(["auto", "AUTO", " auto "])), AUTO
    lo, hi = m["lo"], m["hi"]
    if lo > 0.0 and hi / lo > 100.0:
        x = math.exp(draw(st.floats(math.log(lo), math.log(hi))))
    else:
        x = draw(st.floats(lo, hi))
    x = min(max(x, lo), hi)
    if (m["lo_open"] and x == lo) or (m["hi_open"] and x == hi):
        x = 0.5 * (lo + hi)
    dim = m["dim"]
    form = draw(st.sampled_from(["number", "string", "string", "nospace", "bare"]))
    if dim == "dimensionless" or form == "number":
        return x, x
    if form == "bare":                              # a string without a unit is SI
        return repr(x), x
    unit = draw(st.sampled_from(sorted(UNITS[dim])))
    shown = x / UNITS[dim][unit]
    sep = "" if form == "nospace" else " "
    return f"{shown!r}{sep}{unit}", float(repr(shown)) * UNITS[dim][unit]


@st.composite
def valid_scene_doc(draw):
    """A TOML document: some sections (possibly none), some keys each, valid values."""
    doc, expected = {}, {}
    for section in SECTIONS:
        if not draw(st.booleans()):
            continue                                 # a missing section takes its defaults
        keys = draw(st.lists(st.sampled_from(sorted(meta(section))), unique=True, max_size=5))
        table = {}
        for key in keys:
            raw, value = draw(valid_value(section, key))
            table[key] = raw
            expected[(section, key)] = value
        doc[section] = table
    return doc, expected


def wrong_unit(dim: str):
    """Unit strings that are NOT a unit of ``dim``: case typos, other dimensions, garbage."""
    units = sorted(UNITS[dim])
    typo = st.sampled_from(units).flatmap(lambda u: st.sampled_from(
        [u.upper(), u.capitalize(), u + "s", u + u[-1], u.replace("/", "\\"), " " + u + "x"]))
    other = st.sampled_from(sorted({u for d, t in UNITS.items() if d != dim for u in t}))
    garbage = st.text(alphabet=string.ascii_letters + "%$#/", min_size=1, max_size=5)
    return st.one_of(typo, other, garbage).filter(lambda u: u.strip() not in UNITS[dim])


@st.composite
def invalid_value(draw, section: str, key: str):
    """A value the key must refuse."""
    m = meta(section)[key]
    kind = m["kind"]
    junk = st.sampled_from([[1, 2], {"a": 1}, [], "", "twelve"])
    if kind == "material":
        return draw(st.one_of(st.sampled_from(["concrete", "Song_Cai_2003", 3, True]), junk))
    if kind == "choice":
        choices = m["choices"]
        return draw(st.one_of(
            st.sampled_from([c.upper() for c in choices] + [c + " " for c in choices]),
            st.sampled_from([1, True, 0.5]), junk).filter(lambda v: v not in choices))
    if kind == "bool":
        return draw(st.sampled_from([0, 1, "true", "yes", 1.0, "", [True]]))
    if kind in ("int", "grading"):
        lo, hi = m["lo"], m["hi"]
        return draw(st.one_of(st.sampled_from([lo - 1, hi + 1, 2.5, "3", True, math.nan, math.inf,
                                               10**18]), junk))
    # float quantities
    lo, hi = m["lo"], m["hi"]
    choices = [math.nan, math.inf, -math.inf, True, hi * 1.5 + 1.0]
    choices.append(lo if m["lo_open"] else (lo - max(abs(lo), 1.0) * 0.5))
    if m["hi_open"]:
        choices.append(hi)
    if not m["auto"]:
        choices.append("auto")
    options = [st.sampled_from(choices), junk]
    if m["dim"] != "dimensionless":
        options.append(wrong_unit(m["dim"]).map(lambda u: f"{0.5 * (lo + hi)!r} {u}"))
        options.append(st.sampled_from(["1.2.3 mm", "1,5", "5e", "mm 5"]))
    else:
        options.append(st.sampled_from(["0.3 mm", "1 MPa", "x"]))
    return draw(st.one_of(*options))


KEYS = [(s, k) for s in SECTIONS for k in sorted(meta(s))]


# ------------------------------------------------------------------------------------------
# tests
# ------------------------------------------------------------------------------------------

def test_the_fuzzed_sections_are_the_scene_sections():
    assert set(SECTIONS) == {f.name for f in dataclasses.fields(Scene)} - {"name", "description"}


@settings(max_examples=80, **SETTINGS)
@given(case=valid_scene_doc())
def test_valid_values_are_read_exactly(case, tmp_path_factory):
    """Random valid keys (numbers in SI, strings with units, no-space units, bare strings,
    'auto'), random missing sections: the scene holds exactly the converted values and the
    defaults elsewhere; resolving keeps them; the resolved TOML loads back equal."""
    doc, expected = case
    try:
        scene = load_text(toml_text(doc), tmp_path_factory)
    except SceneError as exc:
        event("refused by a cross-key rule")
        check_error(exc)                        # a cross-key rule (e.g. dx vs the diameter)
        return
    event("valid scene")
    for section in SECTIONS:
        spec = getattr(scene, section)
        for key, default in defaults(section).items():
            got = getattr(spec, key)
            want = expected.get((section, key), default)
            if (section, key) == ("target", "dx") and (section, key) not in expected:
                want = production_dx(scene.projectile.diameter)   # the file left dx out
            if key == "material" and isinstance(got, str):
                assert got == want
                continue
            assert same(got, want), f"{section}.{key}: file {doc.get(section, {}).get(key)!r}" \
                                    f" -> {got!r}, expected {want!r}"
    assert loads_scene(scene.to_toml(), name=scene.name) == scene
    try:
        run = scene.resolved()
    except SceneError as exc:
        check_error(exc)
        return
    assert run.is_resolved()
    if run.target.model == "rigid_wall":   # its infinite sizes are not written: resolved again
        assert loads_scene(run.to_toml(), name=run.name).resolved() == run
        return
    for (section, key), want in expected.items():
        if want == AUTO:
            continue
        if (section, key) in (("target", "core_depth"), ("target", "core_radius")) \
                and ("target", "thickness" if key == "core_depth" else "radius") not in expected:
            continue    # clipped silently to an auto size: test_explicit_core_is_never_clipped
        assert same(getattr(getattr(run, section), key), want), (section, key)
    if not auto_sizes_in_range(run):
        event("auto size out of its key's range (known bug)")
        return          # (see test_auto_sizes_stay_in_the_key_ranges): the TOML cannot load
    assert loads_scene(run.to_toml(), name=run.name) == run


def auto_sizes_in_range(run: Scene) -> bool:
    t, m = run.target, meta("target")
    ok = all(0.0 < getattr(t, k) <= m[k]["hi"] for k in ("radius", "thickness", "core_radius",
                                                        "core_depth"))
    return ok and 0.0 < run.numerics.end_time <= meta("numerics")["end_time"]["hi"]


@settings(max_examples=80, **SETTINGS)
@given(case=st.sampled_from(KEYS).flatmap(
    lambda sk: st.tuples(st.just(sk), invalid_value(*sk))))
def test_invalid_values_name_the_key(case, tmp_path_factory):
    """Out of range, non-finite, wrong type, wrong or misspelt unit, 'auto' where not allowed:
    a SceneError naming section.key, one line, saying what is allowed."""
    (section, key), value = case
    doc = {section: {key: value}}
    with pytest.raises(SceneError) as info:
        load_text(toml_text(doc), tmp_path_factory)
    check_error(info.value, f"{section}.{key}")


@settings(max_examples=60, **SETTINGS)
@given(case=st.sampled_from([(s, k) for s, k in KEYS if meta(s)[k]["dim"] != "dimensionless"])
       .flatmap(lambda sk: st.tuples(st.just(sk), wrong_unit(meta(sk[0])[sk[1]]["dim"]))))
def test_unit_typos_are_errors_not_misreads(case, tmp_path_factory):
    """'12 MM', '670 M/S', '14 mpa', a unit of another dimension: always an error naming the
    key and listing the accepted units, never a value read with some other factor."""
    (section, key), unit = case
    m = meta(section)[key]
    value = f"{0.5 * (m['lo'] + m['hi']) / 1000.0!r} {unit}"
    with pytest.raises(SceneError) as info:
        load_text(toml_text({section: {key: value}}), tmp_path_factory)
    msg = check_error(info.value, f"{section}.{key}")
    assert "takes one of" in msg or "not a quantity" in msg, msg


IDENT = st.text(alphabet=string.ascii_lowercase + "_", min_size=1, max_size=12)


def typos(word: str):
    """Single-character edits of ``word``: drop, double, swap, change case."""
    out = {word[:i] + word[i + 1:] for i in range(len(word))}
    out |= {word[:i] + word[i] + word[i:] for i in range(len(word))}
    out |= {word[:i] + word[i + 1] + word[i] + word[i + 2:] for i in range(len(word) - 1)}
    out |= {word.upper(), word.capitalize()}
    return sorted(w for w in out if w and w != word)


@settings(max_examples=60, **SETTINGS)
@given(case=st.sampled_from(sorted(SECTIONS)).flatmap(lambda s: st.tuples(
    st.just(s), st.one_of(IDENT, st.sampled_from(sorted(meta(s))).flatmap(
        lambda k: st.sampled_from(typos(k)))).filter(lambda k: k not in meta(s)))))
def test_unknown_and_misspelt_keys_are_errors(case, tmp_path_factory):
    """A key the section does not have (random, or one typo away from a real key) is refused,
    naming it and listing the known keys: never accepted and ignored."""
    section, key = case
    assume(key.isidentifier() or key.replace("_", "").isalnum())
    with pytest.raises(SceneError) as info:
        load_text(toml_text({section: {key: 1.0}}), tmp_path_factory)
    msg = check_error(info.value, f"{section}.{key}")
    assert all(k in msg for k in meta(section)), msg


@settings(max_examples=40, **SETTINGS)
@given(name=st.one_of(IDENT, st.sampled_from(sorted(SECTIONS)).flatmap(
    lambda s: st.sampled_from(typos(s)))).filter(lambda s: s not in SECTIONS
                                                 and s not in ("name", "description")),
       as_table=st.booleans())
def test_unknown_sections_and_top_level_keys_are_errors(name, as_table, tmp_path_factory):
    doc = {name: {"velocity": 670.0}} if as_table else {name: 1.0}
    with pytest.raises(SceneError) as info:
        load_text(toml_text(doc), tmp_path_factory)
    msg = check_error(info.value, name)
    assert all(s in msg for s in SECTIONS), msg


@settings(max_examples=40, **SETTINGS)
@given(dropped=st.lists(st.sampled_from(sorted(SECTIONS)), unique=True))
def test_missing_sections_take_their_defaults(dropped, tmp_path_factory):
    """The built-in forrestal.toml with random sections removed: the removed ones are exactly
    the code defaults, the kept ones exactly the file's values."""
    text = (resources.files("coupling") / "scenes" / "forrestal.toml").read_text("utf-8")
    full = tomllib.loads(text)
    doc = {k: v for k, v in full.items() if k not in dropped}
    scene = load_text(toml_text(doc), tmp_path_factory)
    reference = load_scene("forrestal")
    for section in SECTIONS:
        want = SECTIONS[section]() if section in dropped else getattr(reference, section)
        assert getattr(scene, section) == want, section


@settings(max_examples=25, **SETTINGS)
@given(name=st.sampled_from(["fc", "G", "T", "rho0", "p_crush", "K1", "A", "N", "smax", "D1"]),
       scale=st.floats(0.5, 2.0),
       unit=st.sampled_from(["", "Pa", "kPa", "MPa", "GPa"]))
def test_material_overrides_are_converted_or_refused(name, scale, unit, tmp_path_factory):
    """[target.material] preset + one override with or without a unit: the sph material holds
    the converted value, or a one-line SceneError names target.material.<name>."""
    from sph.materials import song_cai_2003

    base = getattr(song_cai_2003(), name)
    stress = name in ("fc", "G", "T", "p_crush", "K1")
    factor = {"": 1.0, "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9}[unit]
    raw = f"{base * scale / factor!r} {unit}".strip() if unit else base * scale
    doc = {"target": {"material": {"preset": "song_cai_2003", name: raw}}}
    try:
        scene = load_text(toml_text(doc), tmp_path_factory)
    except SceneError as exc:
        msg = check_error(exc)
        assert f"target.material.{name}" in msg or "target.material" in msg, msg
        if not stress and unit:
            return                     # a stress unit on a dimensionless parameter: refused
        assert "out of range" in msg, msg
        return
    assert stress or not unit, f"a unit was accepted on the dimensionless {name}"
    got = getattr(scene.target.material_params(), name)
    assert got == pytest.approx(base * scale, rel=1e-12)


def test_explicit_core_is_never_clipped():
    """An explicit core deeper than the auto target is refused (or honoured): never changed."""
    scene = load_scene("forrestal").with_values({"target.core_depth": 5.0})
    try:
        run = scene.resolved()
    except SceneError as exc:
        check_error(exc, "target.core_depth")
        return
    assert run.target.core_depth == 5.0


def test_auto_sizes_stay_in_the_key_ranges():
    scene = load_scene("forrestal").with_values({"projectile.mass": 5e4})
    try:
        run = scene.resolved()
    except SceneError as exc:
        check_error(exc)
        return
    assert auto_sizes_in_range(run), run.target
    assert loads_scene(run.to_toml(), name=run.name) == run


def test_a_scene_too_large_to_allocate_is_refused_before_computing():
    """radius 100 m x thickness 100 m at dx 10 um (10^14 particles): refused by resolved()."""
    scene = load_scene("forrestal").with_values(
        {"target.radius": 100.0, "target.thickness": 100.0, "target.dx": 1e-5,
         "target.grading": 1})
    with pytest.raises(SceneError) as info:
        scene.resolved()
    check_error(info.value, "target.dx")


# ------------------------------------------------------------------------------------------
# a small sample of valid random scenes actually runs
# ------------------------------------------------------------------------------------------

def tiny(values: dict) -> Scene:
    base = {"numerics.end_time": 2e-5, "output.frames": 0, "output.render": False,
            "target.thickness": 0.1, "target.radius": 0.05, "target.grading": 1,
            "numerics.threads": 1}
    return load_scene("forrestal").with_dx(0.004).with_values({**base, **values})


@settings(max_examples=6, **SETTINGS)
@given(velocity=st.floats(200.0, 1200.0), cfl=st.floats(0.1, 0.5),
       model=st.sampled_from(["rigid", "elastic"]), friction=st.floats(0.0, 0.3),
       outer=st.sampled_from(["free", "confined"]), rear=st.sampled_from(["free", "fixed"]),
       tensile=st.sampled_from(["none", "artificial_stress"]), standoff=st.floats(0.0, 2e-3))
def test_valid_random_scenes_run(velocity, cfl, model, friction, outer, rear, tensile, standoff):
    """A valid tiny scene with random numerics runs to a known status and its summary reports
    the scene's values (velocity, dx, model, target size)."""
    from coupling.simulation import STATUSES, simulate

    scene = tiny({"impact.velocity": f"{velocity / 1000.0!r} km/s", "numerics.cfl": cfl,
                  "projectile.model": model, "numerics.friction": friction,
                  "target.outer": outer, "target.rear": rear,
                  "numerics.tensile_instability": tensile, "impact.standoff": f"{standoff * 1e3!r} mm"})
    summary = simulate(scene).summary
    assert summary["status"] in STATUSES
    assert summary["status"] not in ("unstable", "interrupted"), summary["message"]
    assert summary["impact_velocity_m_s"] == pytest.approx(velocity, rel=1e-12)
    assert summary["projectile_model"] == model
    assert summary["dx_m"] == 0.004
    assert (summary["target_radius_m"], summary["target_thickness_m"]) == (0.05, 0.1)
    assert summary["projectile_mass_kg"] == pytest.approx(0.064, rel=1e-12)
