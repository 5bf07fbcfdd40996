"""The research scripts in examples/: their computing functions, and every script's --smoke mode.

Fast tier (default): the table arithmetic on hand-made run directories (depth error, change
against the finest run, Pareto front, elastic/rigid ratios), the moving average, the Forrestal
reference of the scene, the tracking runner against the plain loop, and the smoke modes of
``examples/rigid_vs_elastic.py`` (one Dask worker, two 4 mm / 50 us runs) and
``examples/taylor_4340.py`` (two Taylor shots at 1 mm, no Dask).
Slow tier (``-m slow``): the smoke modes of the other scripts (a Dask cluster start-up each,
~15-25 s on the loaded 2-core machine) and the rendering one (one tiny run and its pictures,
~10 s). Matplotlib runs with the Agg backend; the pictures are drawn by ``coupling.render``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from coupling.scene import load_scene  # noqa: E402
from examples import (common, convergence, knobs, nose_force, paper_sweep,  # noqa: E402
                      rigid_vs_elastic, target_size, taylor_4340)


def _fake_case(root: Path, name: str, scene, **summary) -> Path:
    """A finished case directory: the resolved scene and a summary.json with the given fields."""
    d = root / name
    d.mkdir(parents=True)
    (d / "scene.toml").write_text(scene.to_toml(), encoding="utf-8")
    base = {"status": "stopped", "n_particles": 100, "n_steps": 10, "wall_time_s": 1.0,
            "final_velocity_m_s": 0.0, "projectile_model": "rigid"}
    (d / "summary.json").write_text(json.dumps({**base, **summary}), encoding="utf-8")
    return d


@pytest.fixture(scope="module")
def scene670():
    return load_scene("forrestal").resolved()


def test_reference_depth_is_forrestals_670(scene670):
    # the built-in scene documents 0.346 m at 670 m/s (Forrestal's equation)
    assert common.reference_depth(scene670, 670.0) == pytest.approx(0.346, rel=2e-3)
    # and the depth grows with velocity
    d = np.asarray(common.reference_depth(scene670, np.array([371.0, 670.0, 1126.0])))
    assert np.all(np.diff(d) > 0)


def test_depth_table_error_and_order(tmp_path, scene670):
    ref = float(common.reference_depth(scene670, 670.0))
    s1126 = load_scene("forrestal").with_velocity(1126.0).resolved()
    ref2 = float(common.reference_depth(s1126, 1126.0))
    _fake_case(tmp_path, "b", s1126, impact_velocity_m_s=1126.0, penetration_depth_m=0.5,
               dx_m=0.002)
    _fake_case(tmp_path, "a", scene670, impact_velocity_m_s=670.0, penetration_depth_m=0.9 * ref,
               dx_m=0.002)
    _fake_case(tmp_path, "c", scene670, impact_velocity_m_s=670.0, penetration_depth_m=1.0,
               dx_m=0.002, status="interrupted")                     # not finished: left out
    rows = paper_sweep.depth_table(tmp_path)
    assert [r["velocity"] for r in rows] == [670.0, 1126.0]
    assert rows[0]["error"] == pytest.approx(-0.10, abs=1e-12)
    assert rows[1]["error"] == pytest.approx(0.5 / ref2 - 1.0, rel=1e-12)
    assert "-10.0 %" in paper_sweep.markdown(rows)


def test_convergence_change_against_finest(tmp_path, scene670):
    g = tmp_path / "g"
    u = tmp_path / "u"
    for dx, depth in ((0.004, 0.27), (0.002, 0.32), (0.0015, 0.33)):
        _fake_case(g, f"d{dx}", scene670.with_dx(dx), impact_velocity_m_s=670.0,
                   penetration_depth_m=depth, dx_m=dx)
    _fake_case(u, "u", scene670, impact_velocity_m_s=670.0, penetration_depth_m=0.30, dx_m=0.003)
    rows = convergence.table({"graded": [g], "uniform": [u]})
    assert [(r["lattice"], r["dx"]) for r in rows] == [("graded", 0.0015), ("graded", 0.002),
                                                       ("graded", 0.004), ("uniform", 0.003)]
    assert rows[0]["change"] == 0.0
    assert rows[1]["change"] == pytest.approx(0.32 / 0.33 - 1.0)
    assert rows[3]["change"] == pytest.approx(0.30 / 0.33 - 1.0)


def test_pareto_front_by_hand():
    rows = [{"wall": 10, "error": -0.3}, {"wall": 30, "error": -0.15}, {"wall": 20, "error": 0.4},
            {"wall": 100, "error": -0.07}, {"wall": 200, "error": -0.08}]
    front = convergence.pareto(rows)
    # 20 s / 40 % is beaten by 10 s / 30 %; 200 s / 8 % by 100 s / 7 %
    assert [(r["wall"], r["error"]) for r in front] == [(10, -0.3), (30, -0.15), (100, -0.07)]


def test_knobs_ratios(tmp_path, scene670):
    _fake_case(tmp_path / "base", "v", scene670, impact_velocity_m_s=670.0,
               penetration_depth_m=0.25, dx_m=0.004, wall_time_s=10.0)
    _fake_case(tmp_path / "knob_cfl0.5", "v", scene670, impact_velocity_m_s=670.0,
               penetration_depth_m=0.20, dx_m=0.004, wall_time_s=6.0)
    rows = knobs.table(tmp_path / "base", {"knob_cfl0.5": knobs.KNOBS["knob_cfl0.5"]},
                       root=tmp_path)
    assert [r["value"] for r in rows][1] == "0.5"
    assert rows[1]["depth_ratio"] == pytest.approx(0.8)
    assert rows[1]["wall_ratio"] == pytest.approx(0.6)


def test_rigid_elastic_table(tmp_path, scene670):
    _fake_case(tmp_path, "r", scene670, impact_velocity_m_s=670.0, penetration_depth_m=0.30,
               dx_m=0.003, wall_time_s=10.0, projectile_model="rigid", n_steps=100)
    _fake_case(tmp_path, "e", scene670, impact_velocity_m_s=670.0, penetration_depth_m=0.33,
               dx_m=0.003, wall_time_s=25.0, projectile_model="elastic", n_steps=180,
               peak_von_mises_pa=2.8e9, peak_p99_von_mises_pa=1e9, peak_shank_von_mises_pa=5e8,
               peak_time_s=1e-5, peak_z_from_tip_m=0.001)
    (row,) = rigid_vs_elastic.table(tmp_path)
    assert row["depth_ratio"] == pytest.approx(1.1)
    assert row["wall_ratio"] == pytest.approx(2.5)
    assert row["peak"] / rigid_vs_elastic.YIELD_4340 == pytest.approx(2.0)
    assert "| 2.0 |" in rigid_vs_elastic.markdown([row])


def test_smooth_box_average():
    t = np.arange(100) * 1e-6
    y = np.where(np.arange(100) < 50, 0.0, 1.0)
    out = rigid_vs_elastic.smooth(t, y, 5e-6)                 # 5-sample box
    assert np.allclose(out[10:45], 0.0) and np.allclose(out[55:95], 1.0)
    assert out[50] == pytest.approx(0.6)                      # samples 48..52: three ones of five


def test_tracked_runner_does_not_change_the_physics(tmp_path):
    """run_tracked steps the same loop as simulate(): same depth, same steps; the elastic
    body's peak von Mises stress is positive and at least the peak of the recorded rows."""
    from coupling.simulation import simulate

    scene = load_scene("forrestal").with_values({
        **common.SMOKE, "numerics.end_time": 2e-5, "projectile.model": "elastic",
        "projectile.mesh_size": 0.002})
    tracked = common.run_tracked(scene, str(tmp_path / "t"))
    plain = simulate(scene).summary
    assert tracked["n_steps"] == plain["n_steps"]
    assert tracked["penetration_depth_m"] == plain["penetration_depth_m"]
    h = common.history(tmp_path / "t")
    assert tracked["peak_von_mises_pa"] > 0.0
    assert tracked["peak_von_mises_pa"] >= h["von_mises_max_pa"].max()
    assert tracked["peak_von_mises_pa"] >= tracked["peak_p99_von_mises_pa"]


def test_smoke_rigid_vs_elastic(capsys):
    assert rigid_vs_elastic.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| 670 | 4 |" in out
    png = Path(out.strip().splitlines()[-2])
    assert png.is_file() and png.stat().st_size > 10_000


def test_taylor_4340_table_and_figure(tmp_path, capsys):
    """The Taylor study's smoke mode (both shots at 1 mm, about 2 s) and its figure."""
    assert taylor_4340.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| 208 m/s, L0 25.4 mm | 1 |" in out and "| 282 m/s, L0 12.7 mm | 1 |" in out
    shots = taylor_4340.measured_shots()
    assert shots == list(taylor_4340.SHOTS)          # the validation file, as written out
    rows = [taylor_4340.run_shot(shot, 0.001) for shot in shots]
    png = taylor_4340.profile_figure(rows, shots, tmp_path / "profile.png")
    assert png.is_file() and png.stat().st_size > 10_000


def test_nose_force_is_forrestals_model(scene670):
    """Forrestal's force by hand (coupling/reference.py's S and N*): the tunnel force at the given
    velocity beyond 2 d, linear in depth before it and continuous at 2 d with his model's V1."""
    from coupling.reference import forrestal_nstar, forrestal_s

    d, m, v0 = 0.0129, scene670.projectile.effective_mass(), 670.0
    area, s, n = np.pi * d * d / 4.0, forrestal_s(14e6), forrestal_nstar(3.0)
    v1sq = (m * v0**2 - np.pi / 2 * d**3 * s * 14e6) / (m + np.pi / 2 * d**3 * n * 2440.0)
    z = np.array([0.5 * d, 2.0 * d, 0.2])
    v = np.array([660.0, np.sqrt(v1sq), 300.0])
    f = nose_force.forrestal_force(scene670, z, v)
    tunnel = area * (s * 14e6 + n * 2440.0 * v**2)
    assert f[1:] == pytest.approx(tunnel[1:], rel=1e-12)
    assert f[0] == pytest.approx(0.25 * tunnel[1], rel=1e-12)


def test_smoke_nose_force(capsys):
    """examples/nose_force.py --smoke: one 4 mm, 50 us run, its table and figure."""
    assert nose_force.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| 4 mm |" in out
    png = Path(out.strip().splitlines()[-1].split(" (")[0])
    assert png.is_file() and png.stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.parametrize("module", [paper_sweep, convergence, knobs, target_size])
def test_smoke_modes(module, capsys):
    assert module.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| ---" in out
    for line in out.splitlines():
        if line.endswith(".png"):
            assert Path(line).is_file()


@pytest.mark.slow
def test_smoke_render(capsys):
    from examples import render_targets

    code = render_targets.main(["--smoke"])
    out = capsys.readouterr().out
    assert code == 0
    lines = out.strip().splitlines()
    png, gif = Path(lines[0]), Path(lines[1])
    assert png.is_file() and gif.is_file()
    from PIL import Image
    assert Image.open(gif).n_frames >= 2


def test_richardson_recovers_order_and_limit():
    h = np.array([0.0015, 0.002, 0.003])
    p, d0 = convergence.richardson(h, 0.35 - 40.0 * h**1.7)
    assert p == pytest.approx(1.7, abs=1e-6)
    assert d0 == pytest.approx(0.35, abs=1e-9)
    with pytest.raises(ValueError):
        convergence.richardson(h, [0.3, 0.32, 0.31])          # not monotonic
