"""The penetrate command: help with units, overrides reach run_scene, user errors exit 2."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import coupling.simulation
from coupling.cli import parse_set, main
from coupling.scene import DEFAULT_DX

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fake_run(monkeypatch):
    """Replace the coupled run by a recorder that returns a summary."""
    calls = []

    def run_scene(scene, out_dir, resume=False, progress=True, render=None):
        calls.append(dict(scene=scene, out_dir=Path(out_dir), resume=resume, render=render))
        return {"status": "stopped", "penetration_depth_m": 0.3, "reference_depth_m": 0.346,
                "wall_time_s": 1.0}

    monkeypatch.setattr(coupling.simulation, "run_scene", run_scene)
    return calls


def one_error_line(capsys):
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("penetrate: error: ") and "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("argv, units", [
    (["run", "--help"], ["[m/s]", "[m]", "[s]", '"12.9 mm"', "section.key=value"]),
    (["render", "--help"], ["[MPa]", "[kg/m^3]"]),
    (["mesh", "--help"], ["[m]", "[kg/m^3]"]),
    (["--help"], ["Units: SI"]),
])
def test_help_documents_units(argv, units, capsys):
    assert main(argv) == 0
    out = capsys.readouterr().out
    for text in units:
        assert text in out, text


def test_run_applies_overrides_in_order_and_resolves(fake_run, tmp_path, capsys):
    code = main(["run", "forrestal", "--velocity", "1126", "--dx", "1.5 mm", "--projectile",
                 "elastic", "--set", "numerics.cfl=0.25", "--set", 'target.outer="confined"',
                 "--set", "target.rear=fixed", "--frames", "3", "--end-time", "2 ms",
                 "--threads", "2", "--no-render", "--out", str(tmp_path / "r"), "--no-progress"])
    assert code == 0
    (call,) = fake_run
    scene = call["scene"]
    assert scene.impact.velocity == 1126.0 and scene.target.dx == pytest.approx(1.5e-3)
    assert scene.projectile.model == "elastic" and scene.numerics.cfl == 0.25
    assert (scene.target.outer, scene.target.rear) == ("confined", "fixed")
    assert scene.output.frames == 3 and scene.numerics.end_time == pytest.approx(2e-3)
    assert scene.numerics.threads == 2 and scene.output.render is False
    assert scene.is_resolved() and call["out_dir"] == tmp_path / "r" and not call["resume"]
    assert call["render"] is False
    out = capsys.readouterr().out
    assert "depth 300.0 mm, Forrestal 346.0 mm" in out


def test_default_scene_and_output_directory(fake_run, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--no-progress"]) == 0
    call = fake_run[0]
    assert call["scene"].name == "forrestal" and call["scene"].target.dx == DEFAULT_DX
    assert re.fullmatch(r"runs/forrestal_670ms_\d{8}-\d{6}", call["out_dir"].as_posix())


@pytest.mark.parametrize("argv, fragment", [
    (["run", "no_such_scene.toml"], "neither a scene file nor a built-in scene"),
    (["run", "--velocity", "-670"], "impact.velocity = '-670' is out of range"),
    (["run", "--dx", "0.01"], "target.dx = 0.01 is out of range"),
    (["run", "--set", "target.foo=1"], "unknown key target.foo: known keys of [target]"),
    (["run", "--set", "nonsense"], "--set 'nonsense' is not of the form section.key=value"),
    (["run", "--set", "target.material.fc=14 MPA"], "did you mean 'MPa'"),
    (["run", "--resume", "somewhere", "--velocity", "600"], "--velocity cannot be given"),
    (["render", "no_such_run_dir"], "does not exist"),
    (["mesh", "--crh", "0.3", "--out", "x.msh"], "crh = 0.3 is out of range"),
])
def test_user_errors_exit_2_with_one_line(fake_run, argv, fragment, capsys, tmp_path,
                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert fragment in one_error_line(capsys)
    assert not fake_run


def test_bad_scene_file_and_unwritable_output(fake_run, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[impact]\nvelocity = -1.0\n")
    assert main(["run", str(bad)]) == 2
    line = one_error_line(capsys)
    assert str(bad) in line and "impact.velocity" in line
    assert main(["run", "--resume", str(tmp_path)]) == 2          # nothing to resume there
    assert "holds no checkpoint" in one_error_line(capsys)


def test_argparse_errors_exit_2(capsys):
    assert main(["run", "--projectile", "plastic"]) == 2
    assert main(["bogus"]) == 2


def test_set_values_are_toml_else_strings():
    assert parse_set("numerics.cfl=0.25") == ("numerics.cfl", 0.25)
    assert parse_set("output.render=false") == ("output.render", False)
    assert parse_set("target.dx=2 mm") == ("target.dx", "2 mm")
    assert parse_set('target.outer = "free"') == ("target.outer", "free")


def test_python_m_coupling_in_a_subprocess(tmp_path):
    done = subprocess.run([sys.executable, "-m", "coupling", "run", str(tmp_path / "x.toml")],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "Traceback" not in done.stderr
    assert done.stderr.startswith("penetrate: error: scene ")


def test_render_command_unknown_field_is_a_user_error(tmp_path, capsys):
    import numpy as np

    from coupling.output import RunWriter
    w = RunWriter(tmp_path / "run")
    w.write_frame(0, 0.0, np.random.default_rng(0).random((10, 2)), {"damage": np.zeros(10)})
    assert main(["render", str(tmp_path / "run"), "--field", "temperature"]) == 2
    assert "field = 'temperature' is not in the frame" in one_error_line(capsys)


def test_render_command_crops_and_writes_the_named_file(tmp_path, capsys):
    import matplotlib.image as mpimg
    import numpy as np

    from coupling.output import RunWriter
    w = RunWriter(tmp_path / "run")
    r, z = np.meshgrid((np.arange(40) + 0.5) * 2e-3, (np.arange(40) + 0.5) * 2e-3)
    x = np.column_stack([r.ravel(), z.ravel()])
    w.write_frame(0, 0.0, x, {"damage": (np.hypot(*x.T) < 0.02).astype(float)})
    pngs = []
    for name, extra in (("full.png", []), ("crop.png", ["--crop"])):
        assert main(["render", str(tmp_path / "run"), "--out", str(tmp_path / name)] + extra) == 0
        assert capsys.readouterr().out.strip() == str(tmp_path / name)
        pngs.append(mpimg.imread(tmp_path / name))
    # damage 1 (light in cividis) within 20 mm of the corner: the crop shows more of it
    dark = [np.mean(p[..., :3].mean(axis=-1) < 0.5) for p in pngs]
    assert dark[1] < 0.7 * dark[0]


def test_user_errors_are_every_package_s_value_error():
    from fem import BodyError
    from meshes import GeometryError
    from sph import ParameterError

    from coupling.errors import USER_ERRORS, OutputError, SceneError
    assert set(USER_ERRORS) == {GeometryError, BodyError, ParameterError, SceneError, OutputError}
    assert all(issubclass(cls, ValueError) for cls in USER_ERRORS)


def test_progress_bar_postfix_and_tty_detection():
    import io

    from coupling.progress import RunProgress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    with RunProgress(end_time=2e-3, stream=stream) as bar:
        bar.update(1e-3, nose_depth=0.1234, velocity=512.4, step=100)
        bar.update(2e-3, nose_depth=0.2, velocity=300.0, step=300)
    text = stream.getvalue()
    assert "t 2000/2000 us" in text and "depth=200.0 mm" in text and "v=300 m/s" in text
    assert bar.steps_per_s > 0
    quiet = io.StringIO()                     # not a terminal: no bar at all
    bar = RunProgress(end_time=1e-3, stream=quiet)
    bar.update(5e-4, 0.01, 600.0, 10)
    bar.close()
    assert not bar.enabled and quiet.getvalue() == ""
    assert bar.postfix["depth"] == "10.0 mm"
