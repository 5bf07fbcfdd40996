"""Property-based tests of ``penetrate run`` arguments (GitHub issue 6), in-process through
``coupling.cli.main(argv)`` with the coupled run replaced by a recorder, plus a handful of real
subprocesses to prove that no traceback reaches stderr.

For random flags (``--velocity``, ``--dx``, ``--projectile``, ``--frames``, ``--end-time``,
``--threads``, ``--no-render``, ``--set section.key=value`` with valid and invalid values) the
command must either

- exit 0 having handed ``run_scene`` exactly the scene the Python API builds from the same
  overrides (``load_scene(...).with_values(...).resolved()``, itself checked against the file's
  converted values in test_fuzz_scene.py) and the ``--out`` directory given, or
- exit 2 with one line ``penetrate: error: <the API's message>`` on stderr (which names the key),
  without calling ``run_scene``.

Runtime: about 10 s (in-process examples are milliseconds; 5 subprocesses ~1.5 s each).
"""

from __future__ import annotations

import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import coupling.simulation
from coupling.cli import main
from coupling.errors import SceneError
from coupling.scene import load_scene

SETTINGS = dict(deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
PREFIX = "penetrate: error: "


class Recorder:
    """Stands in for coupling.simulation.run_scene: records its calls, computes nothing."""

    def __init__(self):
        self.calls = []

    def __call__(self, scene, out_dir, resume=False, progress=True, render=None):
        self.calls.append(dict(scene=scene, out_dir=Path(out_dir), resume=resume, render=render))
        return {"status": "stopped", "penetration_depth_m": 0.3, "reference_depth_m": 0.346,
                "wall_time_s": 1.0}


def run_cli(argv, monkeypatch, capsys):
    rec = Recorder()
    monkeypatch.setattr(coupling.simulation, "run_scene", rec)
    capsys.readouterr()
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err, rec.calls


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(PREFIX) and "Traceback" not in err, err
    return lines[0][len(PREFIX):]


def toml_or_string(raw: str):
    """What --set documents: the value as TOML, else as a plain string."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


# ------------------------------------------------------------------------------------------
# strategies: flags and --set values, valid and not
# ------------------------------------------------------------------------------------------

QUANTITY = st.one_of(
    st.floats(-10.0, 6000.0, allow_nan=False).map(repr),
    st.sampled_from(["670", "1.1 km/s", "670 m/s", "670 M/S", "abc", "", "nan", "inf", "-5",
                     "0", "1e400", "12 mm", "2 mm", "0.002", "3 mm", ".3", "auto"]))
DX = st.sampled_from(["0.002", "2 mm", "3mm", "0.5 cm", "7 mm", "0", "-1", "2 MM", "2 s",
                      "1e-6", "x", "0.0021"])
END = st.sampled_from(["auto", "1.5 ms", "0.0015", "0", "-1 ms", "20 s", "1.5 mS", "2e-5",
                       "100 us"])
SETS = st.sampled_from([
    "numerics.cfl=0.25", "numerics.cfl=0.9", "numerics.cfl=abc", "numerics.cfl=.3",
    "target.outer=confined", "target.outer=CONFINED", "target.rear=fixed", "target.rear=1",
    "target.grading=none", "target.grading=2", "target.grading=7", "target.grading=auto",
    'target.material.fc="20 MPa"', "target.material.fc=20 MPa", "target.material.fc=-1",
    "target.material.zz=1", "target.material=hjc_1993", "target.material=granite",
    "projectile.crh=2.5", "projectile.crh=0.2", "projectile.mass=64 g", "projectile.mass=64 G",
    "projectile.nu=0.5", "projectile.model=elastic", "projectile.E=200 GPa",
    "impact.standoff=1 mm", "impact.standoff=2", "impact.velocty=600",
    "output.render=false", "output.render=True", "output.frames=1e2", "output.frames=010",
    "output.checkpoint_every=5", "output.history_every=0", "numerics.threads=-1",
    "name=shot_1", "name=bad name", "description=anything", "nosuch.key=1", "target=5",
    "a.b.c=1", "=5", "novalue", "target.material.fc.x=1", "numerics.end_time=2 ms",
])
SET_KEY_OF = {"--velocity": "impact.velocity", "--dx": "target.dx",
              "--projectile": "projectile.model", "--frames": "output.frames",
              "--end-time": "numerics.end_time", "--threads": "numerics.threads"}


@st.composite
def run_argv(draw):
    """A `penetrate run` command line, and the overrides it means, in the CLI's documented
    precedence (flags, then --set in order; --frames/--end-time/--threads/--no-render last)."""
    argv, values, early, late = ["run"], {}, {}, {}
    bad_set = None
    if draw(st.booleans()):
        v = draw(QUANTITY)
        argv += [f"--velocity={v}"]
        early["impact.velocity"] = v
    if draw(st.booleans()):
        v = draw(DX)
        argv += [f"--dx={v}"]
        early["target.dx"] = v
    if draw(st.booleans()):
        v = draw(st.sampled_from(["rigid", "elastic"]))
        argv += [f"--projectile={v}"]
        early["projectile.model"] = v
    sets = draw(st.lists(SETS, max_size=3, unique=True))
    for text in sets:
        argv += [f"--set={text}"]          # "=" form: values may start with "-"
    if draw(st.booleans()):
        n = draw(st.integers(-2, 200))
        argv += [f"--frames={n}"]
        late["output.frames"] = n
    if draw(st.booleans()):
        v = draw(END)
        argv += [f"--end-time={v}"]
        late["numerics.end_time"] = v
    if draw(st.booleans()):
        n = draw(st.integers(-1, 2000))
        argv += [f"--threads={n}"]
        late["numerics.threads"] = n
    if draw(st.booleans()):
        argv += ["--no-render"]
        late["output.render"] = False
    values.update(early)
    for text in sets:
        if "=" not in text or not text.split("=", 1)[0].strip():
            bad_set = text
            continue
        key, raw = (part.strip() for part in text.split("=", 1))
        values[key] = toml_or_string(raw)
    values.update(late)
    return argv, values, bad_set


def expected_scene(values):
    return load_scene("forrestal").with_values(values).resolved() if values else \
        load_scene("forrestal").resolved()


# ------------------------------------------------------------------------------------------
# tests
# ------------------------------------------------------------------------------------------

@settings(max_examples=100, **SETTINGS)
@given(case=run_argv())
def test_random_run_flags_run_the_api_scene_or_exit_2(case, monkeypatch, capsys, tmp_path_factory):
    argv, values, bad_set = case
    out = tmp_path_factory.mktemp("run") / "out"
    code, stdout, err, calls = run_cli(argv + ["--out", str(out)], monkeypatch, capsys)
    if bad_set is not None:
        assert code == 2 and calls == []
        assert "--set" in one_line(err)
        return
    try:
        want = expected_scene(values)
    except SceneError as exc:
        event("scene error: exit 2")
        assert code == 2, (argv, stdout)
        assert calls == [], "a run started although the scene is invalid"
        assert one_line(err) == " ".join(str(exc).split()), argv
        return
    event("valid: exit 0")
    assert code == 0, (argv, err)
    assert err == "" or all("WARNING" in ln for ln in err.splitlines()), err
    assert len(calls) == 1
    assert calls[0]["scene"] == want, argv
    assert calls[0]["out_dir"] == out and calls[0]["resume"] is False
    assert calls[0]["render"] is (False if "--no-render" in argv else None)


@settings(max_examples=60, **SETTINGS)
@given(junk=st.lists(st.sampled_from(
    ["--frames", "abc", "--threads", "1.5", "--bogus", "-x", "--projectile", "steel",
     "--velocity", "--set", "--out", "--resume", "extra1", "extra2", "--frames=3", "--dx"]),
    min_size=1, max_size=4))
def test_random_junk_arguments_never_traceback(junk, monkeypatch, capsys, tmp_path_factory):
    """Unknown options, missing option values, wrong types, extra positionals: exit 2 (0 only if
    the junk happens to form a valid command), the last stderr line an error line, no
    traceback, and no run unless the exit code is 0."""
    out = tmp_path_factory.mktemp("junk") / "out"
    code, _, err, calls = run_cli(["run", *junk, "--out", str(out)], monkeypatch, capsys)
    assert "Traceback" not in err
    if code == 0:
        assert len(calls) == 1
        return
    assert code == 2, err
    assert calls == []
    last = err.strip().splitlines()[-1]
    assert last.startswith(("penetrate run: error: ", PREFIX)), err


@pytest.mark.parametrize("argv", [["run", "--frames", "abc"], ["run", "--bogus"],
                                  ["run", "--projectile", "steel"], ["run", "a.toml", "b.toml"]])
def test_argparse_errors_are_one_line(argv, monkeypatch, capsys):
    code, _, err, calls = run_cli(argv, monkeypatch, capsys)
    assert code == 2 and calls == []
    one_line(err)


@pytest.mark.parametrize("text, fragment", [
    ("novalue", "section.key=value"), ("=5", "no key"), ("a.b.c=1", "section.key"),
    ("target.material.fc.x=1", "too deep"), ("nosuch.key=1", "known sections"),
    ("target=5", "section.key"), ("impact.velocty=600", "impact.velocty"),
])
def test_malformed_set_is_one_line(text, fragment, monkeypatch, capsys):
    code, _, err, calls = run_cli(["run", "--set", text], monkeypatch, capsys)
    assert code == 2 and calls == []
    assert fragment in one_line(err)


@pytest.mark.parametrize("flag", [["forrestal"], ["--velocity", "600"], ["--dx", "3 mm"],
                                  ["--set", "numerics.cfl=0.2"], ["--frames", "3"],
                                  ["--end-time", "1 ms"], ["--threads", "1"],
                                  ["--projectile", "elastic"]])
def test_resume_refuses_scene_options(flag, monkeypatch, capsys, tmp_path):
    """--resume continues the stored scene: any option that would change it is an error (a
    changed value silently ignored would be a different run than the user asked for)."""
    code, _, err, calls = run_cli(["run", "--resume", str(tmp_path), *flag], monkeypatch, capsys)
    assert code == 2 and calls == []
    assert "--resume" in one_line(err)


def test_scene_argument_edge_cases(monkeypatch, capsys, tmp_path):
    """A directory, a missing file, binary garbage, invalid TOML: exit 2 with one line naming
    the file; an empty file is a valid scene of code defaults."""
    binary = tmp_path / "garbage.toml"
    binary.write_bytes(b"\xff\xfe\x00\x81" * 10)
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[impact\nvelocity = 1\n")
    for scene_arg, fragment in ((str(tmp_path), "directory"), (str(tmp_path / "none.toml"),
                                                               "none.toml"),
                                (str(binary), "garbage.toml"), (str(bad_toml), "bad.toml")):
        code, _, err, calls = run_cli(["run", scene_arg, "--out", str(tmp_path / "o")],
                                      monkeypatch, capsys)
        assert code == 2 and calls == [], scene_arg
        assert fragment in one_line(err)
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    code, _, err, calls = run_cli(["run", str(empty), "--out", str(tmp_path / "e")],
                                  monkeypatch, capsys)
    assert code == 0, err
    assert calls[0]["scene"].impact.velocity == 670.0 and calls[0]["scene"].name == "empty"


def test_resume_of_a_missing_directory_creates_nothing(monkeypatch, capsys, tmp_path):
    target = tmp_path / "no_such_run"
    code, _, err, calls = run_cli(["run", "--resume", str(target)], monkeypatch, capsys)
    assert code == 2 and calls == []
    one_line(err)
    assert not target.exists(), "a failed --resume left a new empty directory behind"


# ------------------------------------------------------------------------------------------
# a handful in real subprocesses: nothing but one line on stderr, exit 2, nothing computed
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, fragment", [
    (["--velocity", "670 M/S"], "impact.velocity"),
    (["--set", "target.material.fc=-1"], "fc"),
    (["--set", "projectile.crh=0.2"], "crh"),
    (["--dx", "2 s"], "target.dx"),
    (["--set", "output.frames=010"], "output.frames"),
])
def test_subprocess_user_errors_have_no_traceback(argv, fragment, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "coupling", "run", *argv, "--out", str(out),
                           "--no-progress"], capture_output=True, text=True, timeout=180,
                          cwd=tmp_path, env={"PATH": "/usr/bin:/bin", "NUMBA_NUM_THREADS": "1",
                                             "PENETRATE_CACHE": str(tmp_path / "cache"),
                                             **_pythonpath()})
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    assert fragment in one_line(proc.stderr)
    assert not out.exists(), "the output directory was created although the scene is invalid"


def _pythonpath() -> dict:
    """PYTHONPATH passed on to subprocesses (to test a patched copy of the packages)."""
    import os

    return {"PYTHONPATH": os.environ["PYTHONPATH"]} if "PYTHONPATH" in os.environ else {}
