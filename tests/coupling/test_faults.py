"""Output safety and faults (GitHub issue 6): a run killed at a random moment resumes to the
same answer; disk full, an unusable output directory and broken checkpoints give a clear
one-line error before any computing starts; no traceback.

The kill test runs ``python -m coupling run`` twice in subprocesses (one uninterrupted, one
SIGKILLed a random time after its first checkpoint, then ``--resume``d), both with one numba
thread, on a 480-particle target (dx 5 mm, 40 x 300 mm, 1 ms, about 5800 steps, 2-4 s of
stepping): the resumed run must end with the same status, step count, penetration depth (to
1e-9 relative; in practice bit-identical) and the same history rows as the uninterrupted run.
The in-process tests replace the coupled run by a sentinel that fails if a Simulation is ever
built.

Runtime of the file: about 15-25 s (two concurrent ~4 s subprocess runs, one resume, the
in-process tests ~1-3 s).
"""

from __future__ import annotations

import collections
import csv
import errno
import io
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import coupling.output
import coupling.simulation
from coupling.cli import main

PREFIX = "penetrate: error: "

TINY = """\
name = "tiny"
[target]
dx = 0.005
thickness = 0.6
radius = 0.04
grading = 1
[numerics]
end_time = {end_time!r}
threads = 1
[output]
frames = 0
render = false
history_every = 10
checkpoint_every = {checkpoint_every!r}
"""


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip() and "WARNING" not in ln]
    assert len(lines) == 1, err
    assert lines[0].startswith(PREFIX) and "Traceback" not in err, err
    return lines[0][len(PREFIX):]


def env(tmp_path: Path) -> dict:
    e = {"PATH": "/usr/bin:/bin", "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
         "PENETRATE_CACHE": str(tmp_path / "mesh-cache")}
    for name in ("NUMBA_CACHE_DIR", "PYTHONPATH"):
        if name in os.environ:
            e[name] = os.environ[name]
    return e


def start(args, tmp_path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "coupling", "run", *args, "--no-progress"],
                            cwd=tmp_path, env=env(tmp_path), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def history_rows(path: Path) -> list[list[str]]:
    with open(path, newline="") as handle:
        return list(csv.reader(handle))


@pytest.fixture
def tiny_scene_file(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY.format(end_time=1e-3, checkpoint_every=0.1))
    return path


# ------------------------------------------------------------------------------------------
# SIGKILL at a random moment, then --resume
# ------------------------------------------------------------------------------------------

def test_sigkill_then_resume_gives_the_uninterrupted_answer(tiny_scene_file, tmp_path):
    seed = int(time.time() * 1000) % 100000
    rng = random.Random(seed)
    full_dir, cut_dir = tmp_path / "full", tmp_path / "cut"
    full = start([str(tiny_scene_file), "--out", str(full_dir)], tmp_path)
    cut = start([str(tiny_scene_file), "--out", str(cut_dir)], tmp_path)
    ckpt = cut_dir / "checkpoint.npz"
    t0 = time.monotonic()
    while not ckpt.exists():
        assert cut.poll() is None, f"the run ended before its first checkpoint: {cut.stderr.read()}"
        # a cold numba cache compiles every kernel in both subprocesses first (minutes on a
        # loaded 2-core machine)
        assert time.monotonic() - t0 < 900, "no checkpoint after 900 s"
        time.sleep(0.005)
    delay = rng.uniform(0.0, 1.0)
    time.sleep(delay)
    assert cut.poll() is None, f"(seed {seed}) the run finished within {delay:.2f} s: make it longer"
    cut.send_signal(signal.SIGKILL)
    cut.wait(timeout=60)
    assert cut.returncode == -signal.SIGKILL
    assert not (cut_dir / "summary.json").exists()
    # the last checkpoint is complete: it loads, with every part of the state
    with np.load(ckpt, allow_pickle=False) as data:
        names = set(data.files)
        t_ckpt = float(data["loop/t"])
        assert int(data["loop/n_steps"]) > 0
    assert {"loop/t", "loop/n_steps", "body/" + "x"} & names
    assert any(n.startswith("target/p_x") for n in names) and any(n.startswith("body/") for n in names)
    # resume it (the stored scene holds threads = 1; --threads may not be given with --resume)
    res = subprocess.run([sys.executable, "-m", "coupling", "run", "--resume", str(cut_dir),
                          "--no-progress"], cwd=tmp_path, env=env(tmp_path), capture_output=True,
                         text=True, timeout=900)
    assert res.returncode == 0, res.stderr
    out, err = full.communicate(timeout=900)
    assert full.returncode == 0, err
    a = json.loads((full_dir / "summary.json").read_text())
    b = json.loads((cut_dir / "summary.json").read_text())
    msg = f"seed {seed}, killed {delay:.3f} s after the first checkpoint, at t = {t_ckpt:.4g} s"
    assert b["status"] == a["status"] == "end_time", msg
    assert b["n_steps"] == a["n_steps"], msg
    assert b["penetration_depth_m"] == pytest.approx(a["penetration_depth_m"], rel=1e-9), msg
    assert b["final_velocity_m_s"] == pytest.approx(a["final_velocity_m_s"], rel=1e-9), msg
    assert b["threads"] == a["threads"] == 1
    # the history after the resume has no duplicated or missing rows, and equals the full one
    ha, hb = history_rows(full_dir / "history.csv"), history_rows(cut_dir / "history.csv")
    assert ha[0] == hb[0]
    i_t, i_d = ha[0].index("time_s"), ha[0].index("nose_depth_m")
    times = [float(r[i_t]) for r in hb[1:]]
    assert all(t1 > t0_ for t0_, t1 in zip(times, times[1:])), "history rows repeat after resume"
    assert [(r[i_t], r[i_d]) for r in hb[1:]] == [(r[i_t], r[i_d]) for r in ha[1:]], msg


def test_a_leftover_temporary_file_does_not_stop_a_resume(tmp_path):
    """A crash inside atomic_write_bytes leaves '.checkpoint.npz.*.tmp'; the previous checkpoint
    is intact and the directory still resumes (checked through RunWriter, no computing)."""
    w = coupling.output.RunWriter(tmp_path / "run")
    w.append_history({k: 0.0 for k in coupling.output.HISTORY_COLUMNS})
    w.save_checkpoint({"loop": {"t": 1.0, "n_steps": 3}, "x": np.arange(4.0)}, time=0.0)
    w.close()
    (tmp_path / "run" / ".checkpoint.npz.abc123.tmp").write_bytes(b"PK\x03\x04 half a zip")
    state = coupling.output.RunWriter(tmp_path / "run", resume=True).load_checkpoint()
    assert state["loop"]["n_steps"] == 3 and np.array_equal(state["x"], np.arange(4.0))


# ------------------------------------------------------------------------------------------
# resuming a finished run
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A tiny finished run directory (0.1 ms), made once for the module, in-process."""
    from coupling.scene import loads_scene
    from coupling.simulation import run_scene

    base = tmp_path_factory.mktemp("finished")
    scene = loads_scene(TINY.format(end_time=1e-4, checkpoint_every=0.0), name="tiny")
    scene = scene.with_values({"numerics.threads": 0})
    summary = run_scene(scene, base / "run", progress=False, render=False)
    return base / "run", summary


def test_resuming_a_finished_run_changes_nothing(finished_run, monkeypatch, capsys, tmp_path):
    import shutil

    run_dir = tmp_path / "copy"
    shutil.copytree(finished_run[0], run_dir)
    before = json.loads((run_dir / "summary.json").read_text())
    code = main(["run", "--resume", str(run_dir), "--no-progress"])
    err = capsys.readouterr().err
    after = json.loads((run_dir / "summary.json").read_text())
    if code == 2:                                   # refused with a clear message: fine
        one_line(err)
        assert after == before
        return
    assert code == 0
    assert after["n_steps"] == before["n_steps"]
    assert after["penetration_depth_m"] == before["penetration_depth_m"]


# ------------------------------------------------------------------------------------------
# disk full, unwritable and unusable output directories: before any computing
# ------------------------------------------------------------------------------------------

@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a Simulation is built (the check must come before computing)."""
    built = []

    class Sentinel:
        def __init__(self, scene):
            built.append(scene)
            raise AssertionError("a Simulation was built before the output directory was checked")

    monkeypatch.setattr(coupling.simulation, "Simulation", Sentinel)
    return built


TINY_ARGV = ["run", "--dx", "5 mm", "--end-time", "20 us", "--frames", "0", "--no-render",
             "--set", "target.thickness=0.1", "--set", "target.radius=0.04",
             "--set", "target.grading=1", "--no-progress"]


def test_disk_full_is_refused_before_computing(no_simulation, monkeypatch, capsys, tmp_path):
    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr("shutil.disk_usage", lambda path: usage(10 * 2**30, 10 * 2**30 - 2**20,
                                                                2**20))
    t0 = time.perf_counter()
    code = main([*TINY_ARGV, "--out", str(tmp_path / "out")])
    elapsed = time.perf_counter() - t0
    assert code == 2
    msg = one_line(capsys.readouterr().err)
    assert "MiB free" in msg and "need at least" in msg and str(tmp_path / "out") in msg
    assert no_simulation == []
    assert elapsed < 2.0, f"{elapsed:.2f} s before the error"
    assert not any((tmp_path / "out").glob("*")), "files were written to a full disk"


@pytest.mark.parametrize("layout", ["parent_is_file", "out_is_file", "holds_a_run"])
def test_unusable_output_directory_is_refused_before_computing(layout, no_simulation, capsys,
                                                               tmp_path):
    """Works as root (chmod would not stop root): a path under a regular file, a path that is
    a file, and a directory that already holds a run."""
    blocker = tmp_path / "blocker"
    blocker.write_text("a regular file")
    out = {"parent_is_file": blocker / "run", "out_is_file": blocker,
           "holds_a_run": tmp_path / "old"}[layout]
    if layout == "holds_a_run":
        out.mkdir()
        (out / "history.csv").write_text("time_s\n0.0\n")
    t0 = time.perf_counter()
    code = main([*TINY_ARGV, "--out", str(out)])
    elapsed = time.perf_counter() - t0
    assert code == 2
    msg = one_line(capsys.readouterr().err)
    assert str(out) in msg
    assert no_simulation == [] and elapsed < 2.0
    assert blocker.read_text() == "a regular file"


def test_unwritable_directory_subprocess(tmp_path):
    """The same in a real process: one stderr line, exit 2, within a couple of seconds of
    start-up (a Simulation build plus numba loading takes longer)."""
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "coupling", *TINY_ARGV, "--out",
                           str(blocker / "run")], cwd=tmp_path, env=env(tmp_path),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "cannot create the output directory" in one_line(proc.stderr)
    assert time.monotonic() - t0 < 30


class _FullFile(io.StringIO):
    def write(self, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_disk_full_during_the_run_is_one_line(monkeypatch, capsys, tmp_path):
    real_open = open
    opened = []

    def fake_open(path, mode="r", *args, **kwargs):
        if str(path).endswith("history.csv") and "a" in mode:
            opened.append(path)
            return _FullFile()
        return real_open(path, mode, *args, **kwargs)

    monkeypatch.setattr(coupling.output, "open", fake_open, raising=False)
    try:
        code = main([*TINY_ARGV, "--out", str(tmp_path / "out")])
    except OSError as exc:                    # what a user would see as a traceback
        pytest.fail(f"OSError escaped the CLI: {exc}")
    assert opened, "the fault was not injected"
    assert code == 2
    assert "history.csv" in one_line(capsys.readouterr().err)


# ------------------------------------------------------------------------------------------
# broken checkpoints
# ------------------------------------------------------------------------------------------

def _resume(run_dir, capsys):
    try:
        code = main(["run", "--resume", str(run_dir), "--no-progress"])
    except Exception as exc:  # noqa: BLE001 - the point: nothing but a user error may escape
        pytest.fail(f"{type(exc).__name__} escaped the CLI: {exc}")
    return code, capsys.readouterr().err


def test_garbage_checkpoint_is_one_line(finished_run, capsys, tmp_path):
    import shutil

    run_dir = tmp_path / "garbage"
    shutil.copytree(finished_run[0], run_dir)
    (run_dir / "summary.json").unlink()
    (run_dir / "checkpoint.npz").write_bytes(os.urandom(256))
    code, err = _resume(run_dir, capsys)
    assert code == 2
    assert "checkpoint" in one_line(err)


def test_truncated_checkpoint_is_one_line(finished_run, capsys, tmp_path):
    import shutil

    run_dir = tmp_path / "truncated"
    shutil.copytree(finished_run[0], run_dir)
    (run_dir / "summary.json").unlink()
    data = (run_dir / "checkpoint.npz").read_bytes()
    (run_dir / "checkpoint.npz").write_bytes(data[: len(data) // 2])
    code, err = _resume(run_dir, capsys)
    assert code == 2
    assert "checkpoint" in one_line(err)


def test_checkpoint_of_another_scene_is_one_line(finished_run, capsys, tmp_path):
    import shutil

    from coupling.scene import load_scene

    run_dir = tmp_path / "mismatch"
    shutil.copytree(finished_run[0], run_dir)
    (run_dir / "summary.json").unlink()
    other = load_scene(run_dir / "scene.toml").with_values({"target.dx": 0.004})
    (run_dir / "scene.toml").write_text(other.to_toml())
    code, err = _resume(run_dir, capsys)
    assert code == 2
    assert "checkpoint" in one_line(err)


@pytest.mark.parametrize("tail", ["1.2e-", "0.0000", "0.00005,0.01"])
def test_a_torn_history_row_is_dropped_on_resume(tail, finished_run, capsys, tmp_path):
    import shutil

    from coupling.simulation import read_history

    run_dir = tmp_path / "torn"
    shutil.copytree(finished_run[0], run_dir)
    (run_dir / "summary.json").unlink()                   # as after a SIGKILL
    with open(run_dir / "history.csv", "a") as handle:
        handle.write(tail)                                # no newline: a torn row
    code, err = _resume(run_dir, capsys)
    assert code == 0, err
    rows = history_rows(run_dir / "history.csv")
    assert {len(r) for r in rows} == {len(rows[0])}, "a torn row survived the resume"
    times = read_history(run_dir / "history.csv")["time_s"]
    assert np.all(np.diff(times) > 0.0)
