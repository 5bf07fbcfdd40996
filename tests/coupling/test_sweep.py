"""penetrate sweep: case names and validation, the worker/thread plan, and sweeps on a real
two-worker Dask LocalCluster with fake runners (one raises, one kills its worker, one waits to
see sweep.csv rewritten while it runs), skip-on-rerun, and the CLI's exit codes.

The fake runners are module-level functions: the worker processes import this module to run
them. One cluster serves the module (start-up takes a few seconds).
"""

import json
import logging
import os
import time
from pathlib import Path

import pytest

from coupling import sweep as sw
from coupling.cli import main
from coupling.errors import OutputError, SceneError
from coupling.scene import load_scene

TINY = {"numerics.end_time": 2e-5, "output.frames": 0, "output.render": False}


# --------------------------------------------------------------------------------------------
# fake runners (run in the worker processes)
# --------------------------------------------------------------------------------------------

def _fake_depth(v):
    """The fake physics: depth = v * 1e-4 s [m]."""
    return v * 1e-4


def _write_run(scene, out_dir, summary):
    """What run_scene leaves behind: scene.toml and summary.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scene.toml").write_text(scene.to_toml())
    (out / "summary.json").write_text(json.dumps(summary))
    return summary


def flaky_runner(scene, out_dir):
    """300, 600 m/s: stop at the fake depth; 400: raise; 500: kill the worker process."""
    v = scene.impact.velocity
    if v == 400.0:
        raise ValueError(f"boom at {v:g} m/s")
    if v == 500.0:
        os._exit(1)
    return _write_run(scene, out_dir, {
        "status": "stopped", "impact_velocity_m_s": v, "dx_m": scene.target.dx,
        "projectile_model": scene.projectile.model, "penetration_depth_m": _fake_depth(v),
        "runner": "flaky", "threads": scene.numerics.threads,
        "numba_env": os.environ.get("NUMBA_NUM_THREADS", "")})


def good_runner(scene, out_dir):
    v = scene.impact.velocity
    return _write_run(scene, out_dir, {
        "status": "stopped", "impact_velocity_m_s": v, "penetration_depth_m": _fake_depth(v),
        "runner": "good"})


def watching_runner(scene, out_dir):
    """700 m/s returns at once; 800 m/s waits (<= 20 s) until sweep.csv, rewritten by the
    sweep, shows 700 finished, and reports whether it saw that."""
    v = scene.impact.velocity
    saw = False
    if v == 800.0:
        csv_path = Path(out_dir).parent / sw.CSV_NAME
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and not saw:
            with_700 = [r for r in sw.read_csv(csv_path) if r["case"].startswith("v0700")] \
                if csv_path.is_file() else []
            saw = bool(with_700) and with_700[0]["status"] == "stopped"
            time.sleep(0.05)
    return {"status": "stopped", "penetration_depth_m": _fake_depth(v), "saw_other": saw}


def no_summary_runner(scene, out_dir):
    return None


# --------------------------------------------------------------------------------------------
# fixtures
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def client():
    from distributed import Client

    cluster = sw.start_local_cluster(workers=2, threads=1, silence_logs=logging.CRITICAL)
    with cluster, Client(cluster) as c:
        yield c


@pytest.fixture
def ready(client):
    """The module's client with both workers up (a killed worker is restarted by its nanny)."""
    client.wait_for_workers(2, timeout=30)
    return client


def rows_by_case(rows):
    return {r["case"]: r for r in rows}


# --------------------------------------------------------------------------------------------
# cases, names, validation (no cluster)
# --------------------------------------------------------------------------------------------

def test_case_names_are_deterministic_and_sort_by_velocity():
    assert sw.case_name(670, 0.002, "rigid") == "v0670_dx0.002_rigid"
    assert sw.case_name(1126.0, 0.0015, "elastic") == "v1126_dx0.0015_elastic"
    assert sw.case_name(670.25, 0.002, "rigid") == "v0670.25_dx0.002_rigid"
    names = [sw.case_name(v, 0.002, "rigid") for v in (1126, 371, 90, 670, 5000)]
    assert sorted(names) == [sw.case_name(v, 0.002, "rigid") for v in (90, 371, 670, 1126, 5000)]


def test_make_cases_combinations_order_and_resolution():
    cases = sw.make_cases("forrestal", "371,590,670 m/s", ["2 mm", 0.0025], "rigid,elastic",
                          overrides={"numerics.cfl": 0.25})
    assert len(cases) == 3 * 2 * 2
    assert [c.name for c in cases[:4]] == ["v0371_dx0.002_rigid", "v0371_dx0.002_elastic",
                                           "v0371_dx0.0025_rigid", "v0371_dx0.0025_elastic"]
    c = cases[-1]
    assert (c.velocity, c.dx, c.model) == (670.0, 0.0025, "elastic")
    s = c.scene
    assert s.is_resolved() and s.numerics.cfl == 0.25 and s.impact.velocity == 670.0
    # each case is resolved at its own velocity: end_time = 5 P(v) / v + 0.2 ms
    assert s.numerics.end_time == pytest.approx(5 * s.reference_depth() / 670.0 + 2e-4, rel=1e-12)
    # defaults: the scene's dx and model; a repeated velocity is run once
    default = sw.make_cases(load_scene("forrestal"), [670, "670 m/s"])
    assert [c.name for c in default] == ["v0670_dx0.002_rigid"]


@pytest.mark.parametrize("kwargs, words", [
    (dict(velocities=[]), ["--velocities", "> 0 and <= 5000 m/s"]),
    (dict(velocities=""), ["--velocities", "> 0 and <= 5000 m/s"]),
    (dict(velocities="670,,720"), ["--velocities", "empty entry"]),
    (dict(velocities="670,fast"), ["--velocities", "'fast'", "m/s"]),
    (dict(velocities=[670, -5]), ["--velocities", "-5", "> 0 and <= 5000 m/s"]),
    (dict(velocities=[6000]), ["--velocities", "6000", "<= 5000"]),
    (dict(velocities=[670], models="rigid,steel"), ["--projectile", "'steel'", "rigid", "elastic"]),
    (dict(velocities=[670], dxs=[0.01]), ["--dx: target.dx = 0.01 is out of range", "<="]),
    (dict(velocities=[670], dxs=[-1e-3]), ["--dx", ">= 1e-05"]),
    (dict(velocities=[670], overrides={"numerics.cfl": 2}), ["--set", "numerics.cfl", "0.8"]),
    (dict(velocities=[670, 670.0000001]), ["same case name"]),
])
def test_bad_cases_raise_one_line_scene_errors(kwargs, words):
    with pytest.raises(SceneError) as info:
        sw.make_cases("forrestal", **kwargs)
    msg = str(info.value)
    assert "\n" not in msg
    for word in words:
        assert word in msg, (word, msg)


@pytest.mark.parametrize("n_cases, workers, threads, cores, expected", [
    (5, None, 0, 2, (2, 1)),      # more cases than cores: one worker per core, 1 thread each
    (1, None, 0, 2, (1, 2)),      # one case: one worker with both cores
    (5, 1, 0, 2, (1, 2)),
    (5, None, 2, 2, (1, 2)),      # numerics.threads = 2 leaves room for one worker
    (8, None, 2, 8, (4, 2)),
    (3, 2, 3, 8, (2, 3)),
    (8, 3, 0, 8, (3, 2)),         # cores // workers, rounded down: 3 x 2 <= 8
])
def test_plan_workers_never_exceeds_the_cores(n_cases, workers, threads, cores, expected):
    got = sw.plan_workers(n_cases, workers, threads, cores=cores)
    assert got == expected
    assert got[0] * got[1] <= cores


@pytest.mark.parametrize("workers, threads, words", [
    (0, 0, ["--workers = 0", ">= 1", "<= 2"]),
    (3, 0, ["--workers = 3", "<= 2"]),
    (2, 2, ["numerics.threads = 2", "workers x threads must be <= 2"]),
    (None, 3, ["numerics.threads = 3", "<= 2"]),
])
def test_plan_workers_rejects_oversubscription(workers, threads, words):
    with pytest.raises(SceneError) as info:
        sw.plan_workers(4, workers, threads, cores=2)
    for word in words:
        assert word in str(info.value), (word, str(info.value))


def test_sweep_input_errors_before_any_cluster(tmp_path):
    with pytest.raises(SceneError, match=r"--workers = 0 is out of range: must be an integer >= 1"):
        sw.sweep("forrestal", [670], out_dir=tmp_path, workers=0)
    with pytest.raises(SceneError, match="--workers .* cannot be given with --scheduler"):
        sw.sweep("forrestal", [670], out_dir=tmp_path, workers=1, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(SceneError, match="--velocities"):
        sw.sweep("forrestal", [], out_dir=tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is an existing file"):
        sw.sweep("forrestal", [670], out_dir=tmp_path / "file")
    assert not (tmp_path / sw.CSV_NAME).exists()


def test_unreachable_scheduler_is_a_scene_error(tmp_path):
    t0 = time.monotonic()
    with pytest.raises(SceneError) as info:
        sw.sweep("forrestal", [670], out_dir=tmp_path, scheduler="tcp://127.0.0.1:1",
                 connect_timeout=1.0, runner=good_runner)
    msg = str(info.value)
    assert msg.startswith("--scheduler = 'tcp://127.0.0.1:1' cannot be reached") and "\n" not in msg
    assert "tcp://host:8786" in msg
    assert time.monotonic() - t0 < 15.0
    assert not tmp_path.joinpath(sw.CSV_NAME).exists()          # nothing written before
    with pytest.raises(SceneError, match="is not an address"):
        sw.sweep("forrestal", [670], out_dir=tmp_path, scheduler="nowhere")


def test_finished_cases_are_skipped_without_a_cluster(tmp_path):
    """All cases finished: rows come from their summaries; no scheduler is contacted (the
    address would not answer)."""
    for case in sw.make_cases("forrestal", [300, 600]):
        _write_run(case.scene, tmp_path / case.name,
                   {"status": "perforated", "penetration_depth_m": 0.5, "message": "a, b"})
    rows = sw.sweep("forrestal", [300, 600], out_dir=tmp_path, scheduler="tcp://127.0.0.1:1",
                    connect_timeout=0.5)
    assert [r["status"] for r in rows] == ["perforated", "perforated"]
    csv_rows = sw.read_csv(tmp_path / sw.CSV_NAME)
    assert [r["case"] for r in csv_rows] == ["v0300_dx0.002_rigid", "v0600_dx0.002_rigid"]
    assert csv_rows[0]["message"] == "a, b" and float(csv_rows[1]["penetration_depth_m"]) == 0.5
    assert float(csv_rows[1]["impact_velocity_m_s"]) == 600.0


def test_finished_case_of_another_scene_is_refused(tmp_path):
    (case,) = sw.make_cases("forrestal", [670])
    other = case.scene.with_values({"numerics.cfl": 0.2})
    _write_run(other, tmp_path / case.name, {"status": "stopped"})
    with pytest.raises(OutputError) as info:
        sw.sweep("forrestal", [670], out_dir=tmp_path, scheduler="tcp://127.0.0.1:1")
    assert "numerics.cfl = 0.2 there, 0.3 now" in str(info.value)
    # output options and threads do not change the physics: not a different scene
    _write_run(case.scene.with_values({"output.frames": 0, "numerics.threads": 2}),
               tmp_path / case.name, {"status": "stopped"})
    assert sw.sweep("forrestal", [670], out_dir=tmp_path)[0]["status"] == "stopped"


def test_only_interrupted_runs_of_the_same_scene_are_resumable(tmp_path):
    (case,) = sw.make_cases("forrestal", [670])
    d = tmp_path / case.name
    d.mkdir()
    (d / "scene.toml").write_text(case.scene.to_toml())
    assert not sw.resumable(d, case.scene)                          # no checkpoint
    (d / "checkpoint.npz").write_bytes(b"")
    assert sw.resumable(d, case.scene)
    assert not sw.resumable(d, case.scene.with_values({"numerics.c_q": 2.0}))
    (d / "summary.json").write_text(json.dumps({"status": "interrupted"}))
    assert sw.resumable(d, case.scene)                              # interrupted: go on
    (d / sw.ERROR_NAME).write_text("failed: ...")
    assert not sw.resumable(d, case.scene)                          # failed: start again
    (d / sw.ERROR_NAME).unlink()
    (d / "summary.json").write_text(json.dumps({"status": "stopped"}))
    assert not sw.resumable(d, case.scene)                          # finished: nothing to do


def test_write_csv_is_atomic_and_exact(tmp_path):
    (case,) = sw.make_cases("forrestal", [670])
    rows = [sw._row(case, "stopped", "", {"penetration_depth_m": 1 / 3, "extra": [1, 2]}),
            sw._row(case, "failed", "ValueError: x, y")]
    sw.write_csv(tmp_path / "s.csv", rows)
    got = sw.read_csv(tmp_path / "s.csv")
    assert list(got[0])[:6] == list(sw.LEAD_COLUMNS)
    assert float(got[0]["penetration_depth_m"]) == 1 / 3            # repr: exact round trip
    assert got[1]["error"] == "ValueError: x, y" and got[1]["penetration_depth_m"] == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]  # no temporary left


# --------------------------------------------------------------------------------------------
# on the cluster
# --------------------------------------------------------------------------------------------

class _RecordingBar:
    """Stands in for the tqdm bar: records total, initial and the updates."""

    made: list = []

    def __init__(self, total, initial, enabled):
        self.total, self.n, self.enabled = total, initial, enabled
        self.initial = initial
        _RecordingBar.made.append(self)

    def set_postfix_str(self, *args, **kwargs):
        pass

    def update(self, n):
        self.n += n

    def close(self):
        pass


def test_failures_and_a_dead_worker_are_reported_and_the_rest_kept(ready, tmp_path,
                                                                    monkeypatch):
    v = [300, 400, 500, 600]
    rows = rows_by_case(sw.sweep("forrestal", v, out_dir=tmp_path, scheduler=ready,
                                 runner=flaky_runner))
    ok, boom, dead, ok2 = (rows[sw.case_name(x, 0.002, "rigid")] for x in v)
    assert ok["status"] == ok2["status"] == "stopped"
    assert ok["penetration_depth_m"] == _fake_depth(300.0)
    assert ok2["penetration_depth_m"] == _fake_depth(600.0)
    assert boom["status"] == "failed" and boom["error"] == "ValueError: boom at 400 m/s"
    assert dead["status"] == "worker_died" and "KilledWorker" in dead["error"]
    # sweep.csv holds the same rows; the finished cases have their run directories
    csv_rows = {r["case"]: r for r in sw.read_csv(tmp_path / sw.CSV_NAME)}
    assert csv_rows[boom["case"]]["status"] == "failed"
    assert csv_rows[dead["case"]]["status"] == "worker_died"
    assert float(csv_rows[ok2["case"]]["penetration_depth_m"]) == _fake_depth(600.0)
    assert (tmp_path / ok["case"] / "summary.json").is_file()
    # the failed case's directory holds error.txt with the worker's traceback
    error_txt = (tmp_path / boom["case"] / sw.ERROR_NAME).read_text()
    assert error_txt.startswith("failed: ValueError: boom at 400 m/s")
    assert "flaky_runner" in error_txt
    assert (tmp_path / dead["case"] / sw.ERROR_NAME).read_text().startswith("worker_died: ")
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]

    # re-run: the finished cases are skipped (their rows still say runner "flaky"), the failed
    # and the dead one run again, now with a runner that works
    ready.wait_for_workers(2, timeout=30)
    monkeypatch.setattr(sw, "_progress_bar", _RecordingBar)
    again = rows_by_case(sw.sweep("forrestal", v, out_dir=tmp_path, scheduler=ready,
                                  runner=good_runner, progress=True))
    (bar,) = _RecordingBar.made                   # the bar counts cases: 2 done before, 2 now
    assert (bar.total, bar.initial, bar.n, bar.enabled) == (4, 2, 4, True)
    assert {again[ok["case"]]["runner"], again[ok2["case"]]["runner"]} == {"flaky"}
    assert again[boom["case"]]["runner"] == again[dead["case"]]["runner"] == "good"
    assert all(r["status"] == "stopped" and r["error"] == "" for r in again.values())
    assert again[dead["case"]]["penetration_depth_m"] == _fake_depth(500.0)
    assert not (tmp_path / boom["case"] / sw.ERROR_NAME).exists()     # the stale attempt went


def test_threads_per_host_counts_every_worker_on_a_machine():
    workers = {"tcp://10.0.0.1:1": {"host": "10.0.0.1", "nthreads": 1},
               "tcp://10.0.0.1:2": {"host": "10.0.0.1", "nthreads": 1},
               "tcp://10.0.0.2:1": {"host": "10.0.0.2", "nthreads": 4}}
    assert sw.threads_per_host(workers) == {"10.0.0.1": 2, "10.0.0.2": 4}
    assert sw.threads_per_host({}) == {}


def test_external_cluster_shares_the_cores_among_the_workers_on_a_host(ready, tmp_path):
    """Two one-thread workers on this machine: a case with numerics.threads = 0 gets
    cores // 2 numba threads, not cores // 1 (which ran 4 threads on 2 cores)."""
    info = ready.scheduler_info()["workers"]
    assert list(sw.threads_per_host(info).values()) == [2]
    rows = sw.sweep("forrestal", [300, 600], out_dir=tmp_path, scheduler=ready,
                    runner=flaky_runner)
    assert [r["threads"] for r in rows] == [max(1, sw.available_cores() // 2)] * 2


def test_sweep_csv_is_rewritten_as_cases_finish(ready, tmp_path):
    rows = rows_by_case(sw.sweep("forrestal", [700, 800], out_dir=tmp_path, scheduler=ready,
                                 runner=watching_runner))
    assert rows["v0800_dx0.002_rigid"]["saw_other"] is True
    assert rows["v0700_dx0.002_rigid"]["saw_other"] is False
    # a runner that writes no summary.json: the sweep writes the returned one (re-runs skip it)
    summary = json.loads((tmp_path / "v0700_dx0.002_rigid" / "summary.json").read_text())
    assert summary["penetration_depth_m"] == _fake_depth(700.0)


def test_a_runner_returning_no_summary_fails_that_case(ready, tmp_path):
    (row,) = sw.sweep("forrestal", [650], out_dir=tmp_path, scheduler=ready.scheduler.address,
                      runner=no_summary_runner)
    assert row["status"] == "failed" and "not a summary dict" in row["error"]


def test_default_local_cluster_gives_each_worker_its_threads(tmp_path):
    """No scheduler: the sweep starts (and closes) its own cluster; 1 worker on the cores gets
    cores // 1 numba threads, in the scene and in NUMBA_NUM_THREADS."""
    cores = sw.available_cores()
    rows = sw.sweep("forrestal", [300], out_dir=tmp_path, workers=1, runner=flaky_runner,
                    overrides=TINY)
    assert rows[0]["status"] == "stopped"
    assert rows[0]["threads"] == cores and rows[0]["numba_env"] == str(cores)


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------

def test_cli_help_and_user_errors_exit_2(capsys, tmp_path):
    assert main(["sweep", "--help"]) == 0
    out = capsys.readouterr().out
    for text in ("--velocities", "[m/s]", "--scheduler", "--workers", "sweep.csv"):
        assert text in out, text
    for argv, word in (
        (["--velocities", "670,-5"], "--velocities"),
        (["--velocities", "670", "--projectile", "steel"], "--projectile"),
        (["--velocities", "670", "--workers", "0"], "--workers"),
        (["--velocities", "670", "--set", "numerics.nope=1"], "numerics.nope"),
    ):
        assert main(["sweep", *argv, "--out", str(tmp_path / "o")]) == 2
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(err) == 1 and err[0].startswith("penetrate: error: ") and word in err[0], err


def test_cli_sweep_on_the_cluster_prints_cases_and_exits_1_on_a_failure(ready, tmp_path,
                                                                       monkeypatch, capsys):
    monkeypatch.setattr(sw, "run_case", flaky_runner)      # the default runner, looked up late
    argv = ["sweep", "forrestal", "--velocities", "300,400", "--set", "numerics.cfl=0.25",
            "--frames", "0", "--no-render", "--scheduler", ready.scheduler.address,
            "--out", str(tmp_path), "--no-progress"]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "v0300_dx0.002_rigid" in out and "depth    30.0 mm" in out
    assert "failed" in out and "ValueError: boom at 400 m/s" in out
    stored = load_scene(tmp_path / "v0300_dx0.002_rigid" / "scene.toml")
    assert stored.numerics.cfl == 0.25 and stored.output.frames == 0 and not stored.output.render
    monkeypatch.setattr(sw, "run_case", good_runner)
    assert main(argv) == 0                                 # the failed case ran again


class _InterruptingBar:
    """A progress bar whose first update is a Ctrl-C."""

    def set_postfix_str(self, *args, **kwargs):
        pass

    def update(self, n):
        raise KeyboardInterrupt

    def close(self):
        pass


def test_ctrl_c_records_interrupted_and_pending_cases(ready, tmp_path, monkeypatch):
    monkeypatch.setattr(sw, "_progress_bar", lambda *args: _InterruptingBar())
    with pytest.raises(KeyboardInterrupt):
        sw.sweep("forrestal", [300, 600, 700], out_dir=tmp_path, scheduler=ready,
                 runner=good_runner)
    statuses = sorted(r["status"] for r in sw.read_csv(tmp_path / sw.CSV_NAME))
    assert statuses == ["interrupted", "pending", "stopped"]


# --------------------------------------------------------------------------------------------
# the real coupled run, one tiny case
# --------------------------------------------------------------------------------------------

def test_real_tiny_case_run_directory_skip_and_resume(ready, tmp_path):
    """The default runner (run_scene) on a worker: dx 4 mm, 20 us, no frames, 1 thread.

    In 20 us at 670 m/s the nose travels v t = 13.4 mm. The resisting force is of order
    Forrestal's pi a^2 (S fc + N rho v^2) ~ 30-70 kN (more in the impact transient), a
    deceleration ~ 0.5-1e6 m/s^2 on 0.064 kg: the velocity drops by tens of m/s, so the
    depth lies within [0.9, 1.0] v t and the final velocity within (600, 670) m/s.
    """
    t_end = 2e-5
    rows = sw.sweep("forrestal", [670], dxs=[0.004], out_dir=tmp_path, scheduler=ready,
                    overrides={**TINY, "numerics.end_time": t_end, "numerics.threads": 1})
    (row,) = rows
    assert row["case"] == "v0670_dx0.004_rigid"
    assert row["status"] == "end_time", row["error"]
    case_dir = tmp_path / row["case"]
    assert {"scene.toml", "history.csv", "summary.json"} <= {p.name for p in case_dir.iterdir()}
    stored = load_scene(case_dir / "scene.toml")
    assert stored.impact.velocity == 670.0 and stored.target.dx == 0.004
    assert stored.numerics.end_time == t_end and stored.numerics.threads == 1
    assert row["time_s"] >= t_end and row["n_steps"] > 0 and row["n_particles"] > 100
    vt = 670.0 * row["time_s"]      # the run ends on the first step at or past t_end
    assert 0.9 * vt <= row["penetration_depth_m"] <= 1.0 * vt + 1e-9
    assert 600.0 < row["final_velocity_m_s"] < 670.0
    # sweep.csv carries the same numbers (repr floats: exact)
    (csv_row,) = sw.read_csv(tmp_path / sw.CSV_NAME)
    assert float(csv_row["penetration_depth_m"]) == row["penetration_depth_m"]
    # re-run: the finished case is skipped (its row comes from summary.json, nothing runs)
    t0 = time.monotonic()
    (again,) = sw.sweep("forrestal", [670], dxs=[0.004], out_dir=tmp_path, scheduler=ready,
                        overrides={**TINY, "numerics.end_time": t_end, "numerics.threads": 1})
    assert again["wall_time_s"] == row["wall_time_s"] and time.monotonic() - t0 < 2.0
    # an interrupted run (no summary, a checkpoint) is resumed, not restarted: the checkpoint
    # of the finished run is at step n, so the resumed run takes exactly one more step
    (case_dir / "summary.json").unlink()
    (resumed,) = sw.sweep("forrestal", [670], dxs=[0.004], out_dir=tmp_path, scheduler=ready,
                          overrides={**TINY, "numerics.end_time": t_end, "numerics.threads": 1})
    assert resumed["status"] == "end_time" and resumed["n_steps"] == row["n_steps"]
    steps = [int(float(r["step"])) for r in sw.read_csv(case_dir / "history.csv")]
    assert steps == sorted(set(steps)) and steps[-1] == row["n_steps"]
