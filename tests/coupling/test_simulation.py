"""The coupled run: conservation, contact integrity, stop criteria, checkpoints and resume.

Runs are coarse (dx = 3 mm) and short so the default suite stays fast; the full-length shots
against the Forrestal reference are in test_validation.py (reduced forms there run by default).
"""

import json

import numpy as np
import pytest

from coupling.scene import load_scene
from coupling.simulation import Simulation, run_scene, simulate


def _scene(velocity=670.0, dx=0.003, end_time=4e-5, model="rigid", **values):
    sc = load_scene("forrestal").with_velocity(velocity).with_dx(dx)
    sc = sc.with_projectile_model(model).with_values(
        {"numerics.end_time": end_time, "output.frames": 0, "output.render": False,
         "target.thickness": 0.15, "target.radius": 0.06, "target.grading": 1,
         "target.core_radius": 0.03, "target.core_depth": 0.1, **values})
    return sc.resolved()


@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_momentum_and_contact_at_1126(model):
    """Axial momentum of projectile plus target per step and over the run; no particle inside."""
    sim = Simulation(_scene(1126.0, model=model, end_time=3e-5))
    worst = 0.0
    for frame in sim.frames(every=1):
        worst = max(worst, sim.max_step_momentum_error)
        assert sim.last_contact.n_inside == 0
    s = sim.summary()
    assert s["status"] == "end_time"
    assert s["penetration_depth_m"] > 0.02          # the nose is well inside the target
    assert worst < 1e-6
    assert s["momentum_error"] < 1e-3
    assert s["particles_inside_projectile"] == 0
    assert s["energy_error"] < 0.05
    assert s["warning"] is None and 0.0 < s["fine_core_fraction"] < 1.0


def test_same_contact_code_serves_both_bodies():
    """Early in the shot (nose entry) rigid and elastic bodies see nearly the same contact force."""
    out = {}
    for model in ("rigid", "elastic"):
        res = simulate(_scene(371.0, model=model, end_time=2e-5))
        out[model] = res
    d_r = out["rigid"].summary["penetration_depth_m"]
    d_e = out["elastic"].summary["penetration_depth_m"]
    assert d_e == pytest.approx(d_r, rel=0.05)
    assert out["elastic"].summary["projectile_model"] == "elastic"


def test_stop_criteria_perforation_and_rest():
    # a thin plate is perforated, with a residual velocity below the striking one
    sc = _scene(1126.0, end_time=2e-4, **{"target.thickness": 0.03, "target.core_depth": 0.03})
    s = simulate(sc).summary
    assert s["status"] == "perforated"
    assert 0.0 < s["residual_velocity_m_s"] < 1126.0
    assert s["warning"] is None                      # a slab is meant to be perforated
    # a slow shot comes to rest
    s = simulate(_scene(60.0, end_time=4e-3)).summary
    assert s["status"] in ("stopped", "rebounded")
    # Forrestal's small-velocity limit gives 12.8 mm; the nose alone is 21 mm long
    assert 0.0 < s["penetration_depth_m"] < 3.0 * s["reference_depth_m"]


def test_run_directory_and_resume(tmp_path):
    """A run writes its files; a run stopped half way and resumed gives the same depth."""
    sc = _scene(670.0, end_time=3e-5, **{"output.frames": 3})
    full = run_scene(sc, tmp_path / "full", progress=False, render=False)
    for name in ("scene.toml", "history.csv", "summary.json", "checkpoint.npz",
                 "frames/particles.pvd", "frames/projectile.pvd"):
        assert (tmp_path / "full" / name).is_file(), name
    saved = json.loads((tmp_path / "full" / "summary.json").read_text())
    for key in ("status", "impact_velocity_m_s", "penetration_depth_m", "final_velocity_m_s",
                "projectile_model", "dx_m", "n_particles", "n_steps", "wall_time_s",
                "energy_error", "momentum_error"):
        assert key in saved
    half = run_scene(sc.with_values({"numerics.end_time": 1.5e-5}), tmp_path / "part",
                     progress=False, render=False)
    assert half["status"] == "end_time"
    # continue the stopped run to the full end time
    from coupling.output import RunWriter

    w = RunWriter(tmp_path / "part", resume=True)
    w.write_scene(sc)
    resumed = run_scene(None, tmp_path / "part", resume=True, progress=False, render=False)
    assert resumed["n_steps"] == full["n_steps"]
    assert resumed["penetration_depth_m"] == pytest.approx(full["penetration_depth_m"], rel=1e-9)
    hist = np.genfromtxt(tmp_path / "part" / "history.csv", delimiter=",", names=True)
    assert np.all(np.diff(hist["time_s"]) > 0)      # no duplicated rows after the resume


def test_unstable_run_stops_says_where_and_keeps_its_files(tmp_path, monkeypatch):
    """A NaN appearing mid-run stops it as `unstable`, naming the particle; the files stay."""
    from sph.target import Target

    original = Target.advance
    calls = {"n": 0}

    def poisoned(self, dt):
        original(self, dt)
        calls["n"] += 1
        if calls["n"] == 25:
            self.state.v[7, 1] = np.nan

    monkeypatch.setattr(Target, "advance", poisoned)
    sc = _scene(670.0, end_time=3e-5, **{"output.frames": 3})
    s = run_scene(sc, tmp_path / "bad", progress=False, render=False)
    assert s["status"] == "unstable"
    assert s["n_steps"] == 25
    assert "particle 7" in s["message"]
    saved = json.loads((tmp_path / "bad" / "summary.json").read_text())
    assert saved["status"] == "unstable"
    hist = np.genfromtxt(tmp_path / "bad" / "history.csv", delimiter=",", names=True)
    assert hist["step"][-1] == 25
    assert (tmp_path / "bad" / "frames" / "particles.pvd").is_file()


def test_a_nose_past_the_fine_core_is_flagged(caplog):
    """A graded target whose fine core (10 mm) the nose passes: the summary says so (warning,
    fine_core_fraction > 1) and the run logs it; the depth there is not the target's answer."""
    sc = _scene(1126.0, end_time=3e-5, **{"target.grading": 2, "target.core_depth": 0.01})
    with caplog.at_level("WARNING", logger="coupling.simulation"):
        s = simulate(sc).summary
    assert s["penetration_depth_m"] > 0.02
    assert s["fine_core_fraction"] == pytest.approx(s["penetration_depth_m"] / 0.01)
    assert "past the fine core (10 mm" in s["warning"]
    assert "target.core_depth" in caplog.text
    # a slab fine through its thickness: a nose past its rear face is a result, not a warning
    slab = _scene(1126.0, end_time=4e-5, **{"target.thickness": 0.03, "target.core_depth": 0.03})
    s = simulate(slab).summary
    assert s["status"] == "end_time" and s["penetration_depth_m"] > 0.03
    assert s["warning"] is None and s["fine_core_fraction"] > 1.0
