"""The research scripts in examples/: their computing functions, and every script's --smoke mode.

Fast tier (default): the table arithmetic on hand-made run directories (depth error, change
against the finest run, Pareto front, elastic/rigid ratios), the moving average, the Forrestal
reference of the scene, the tracking runner against the plain loop, and the smoke modes of
``examples/rigid_vs_elastic.py`` (one Dask worker, two 4 mm / 50 us runs) and
``examples/taylor_4340.py`` (two Taylor shots at 1 mm, no Dask); the validation report's
Recht-Ipson fit against hand-made points, its tables on hand-made case directories and its
smoke mode (seven coarse runs on one worker, ~40 s).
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
from examples import (backstop_lining, backstop_offset, common, contact_split,  # noqa: E402
                      convergence, knobs, nose_force, paper_sweep, rigid_vs_elastic,
                      slow_shot, target_size, taylor_4340, validation, viscous_map)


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


def test_target_size_far_field_change_against_auto(tmp_path, scene670):
    """far_table: each variant against the auto target at the same spacing; no auto run at a
    spacing: no change; a missing variant directory is left out; coarse to fine."""
    for name, dx, depth in (("far_auto", 0.002, 0.31), ("far_auto", 0.003, 0.29),
                            ("far_r2", 0.002, 0.3069), ("far_uniform", 0.0015, 0.32)):
        _fake_case(tmp_path / name, f"d{dx}", scene670.with_dx(dx), impact_velocity_m_s=670.0,
                   penetration_depth_m=depth, dx_m=dx)
    dirs = {n: tmp_path / n for n in ("far_auto", "far_r2", "far_uniform", "far_g2")}
    rows = target_size.far_table(dirs)
    assert [(r["variant"], r["dx"]) for r in rows] == [
        ("far_auto", 0.003), ("far_auto", 0.002), ("far_r2", 0.002), ("far_uniform", 0.0015)]
    assert rows[2]["change"] == pytest.approx(0.3069 / 0.31 - 1.0, rel=1e-12)
    assert rows[1]["change"] == 0.0 and rows[3]["change"] is None
    md = target_size.far_markdown(rows)
    assert "| 2 | radius 2 P, 4 levels |" in md and "-1.0 %" in md


def test_target_size_damage_profile_is_mass_weighted_by_bin(tmp_path):
    """damage_profile: the mass-weighted mean D of the particles in the depth window, per
    radial bin; particles outside the window do not count; an empty bin is NaN."""
    x = np.array([[0.005, 0.1], [0.006, 0.2], [0.04, 0.1], [0.04, 0.01], [0.005, 0.3]])
    m = np.array([1.0, 3.0, 2.0, 5.0, 7.0])
    d = np.array([1.0, 0.2, 0.5, 0.0, 0.0])
    np.savez(tmp_path / "checkpoint.npz", **{"target/p_x": x, "target/p_m": m,
                                            "target/p_damage": d, "__checkpoint_time__": 1e-3})
    prof = target_size.damage_profile(tmp_path, (0.08, 0.25), (0.0, 0.01, 0.03, 0.05))
    assert prof[0] == pytest.approx((1.0 * 1.0 + 3.0 * 0.2) / 4.0, rel=1e-12)
    assert np.isnan(prof[1])
    assert prof[2] == pytest.approx(0.5, rel=1e-12)     # the particle at z = 10 mm is left out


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
@pytest.mark.parametrize("module", [paper_sweep, convergence, knobs, target_size,
                                    backstop_offset])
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
    with pytest.raises(ValueError, match="not monotonic"):
        convergence.richardson(h, [0.3, 0.32, 0.31])
    # monotonic, but the fine increment is the larger one (the 670 m/s runs at 1, 1.5, 2 mm)
    with pytest.raises(ValueError, match="do not shrink"):
        convergence.richardson([0.001, 0.0015, 0.002], [0.3165, 0.3127, 0.3116])


# --------------------------------------------------------------------------------------------
# examples/validation.py
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("a, p, v_bl", [(0.9, 2.0, 330.0), (0.8, 3.2, 250.0)])
def test_recht_ipson_fit_recovers_its_constants(a, p, v_bl):
    """Points of a known Recht-Ipson curve (and one stopped shot below its limit) give back
    a, p and v_bl; two perforations alone fit p = 2."""
    vs = np.array([200.0, 360.0, 450.0, 600.0, 750.0, 1050.0])
    vr = validation.recht_ipson(vs, a, p, v_bl)
    assert vr[0] == 0.0 and vr[1] > 0.0
    fit = validation.recht_ipson_fit(vs, vr)
    assert (fit["a"], fit["p"], fit["v_bl"]) == pytest.approx((a, p, v_bl), rel=1e-4)
    assert fit["n"] == 5 and fit["rms"] < 1e-3
    two = validation.recht_ipson_fit([300.0, 600.0, 900.0], [0.0, 0.9 * (600**2 - 330**2) ** 0.5,
                                                             0.9 * (900**2 - 330**2) ** 0.5])
    assert (two["p"], two["a"], two["v_bl"]) == pytest.approx((2.0, 0.9, 330.0), rel=1e-5)
    assert validation.recht_ipson_fit([300.0, 600.0], [0.0, 400.0]) is None


def test_recht_ipson_fit_keeps_the_limit_between_stopped_and_perforated():
    """The limit is bounded by the fastest stopped shot and the slowest perforation."""
    vs = [301.0, 360.0, 381.0, 434.0, 606.0]
    vr = [0.0, 67.0, 136.0, 214.0, 449.0]               # Hanchak's measured points
    fit = validation.recht_ipson_fit(vs, vr)
    assert 301.0 <= fit["v_bl"] < 360.0


def test_read_shots_gives_both_series():
    h = validation.read_shots(validation.SERIES["hanchak1992"].data)
    f = validation.read_shots(validation.SERIES["forrestal1996_concrete"].data)
    assert len(h) == 8 and len(f) == 10
    assert (h[0]["shot"], h[0]["striking_velocity_m_s"], h[0]["residual_velocity_m_s"]) == \
        ("1-0068", 301.0, 0.0)
    assert (f[3]["shot"], f[3]["striking_velocity_m_s"], f[3]["depth_m"]) == ("LROD-4", 651.0, 0.78)


def test_validation_tables_on_hand_made_cases(tmp_path):
    """The tables match a finished case to its shot by velocity and spacing: the error, the
    energy the slab took, a stopped shot's residual 0, and the goals on those rows."""
    slab = load_scene("hanchak1992").resolved()
    dx = slab.target.dx
    d = tmp_path / "hanchak1992"
    _fake_case(d, "a", slab.with_velocity(749.0), impact_velocity_m_s=749.0, dx_m=dx,
               status="perforated", residual_velocity_m_s=600.0)
    _fake_case(d, "b", slab.with_velocity(301.0), impact_velocity_m_s=301.0, dx_m=dx,
               status="stopped", residual_velocity_m_s=None)
    _fake_case(d, "c", slab.with_velocity(606.0), impact_velocity_m_s=606.0, dx_m=2 * dx,
               status="perforated", residual_velocity_m_s=500.0)          # another spacing
    shots = validation.read_shots(validation.SERIES["hanchak1992"].data)
    rows = {r["shot"]: r for r in validation.hanchak_table(d, shots, dx)}
    assert rows["1-0054"]["error"] == pytest.approx(600.0 / 615.0 - 1.0)
    assert rows["1-0054"]["energy_computed"] == pytest.approx(0.25 * (749.0**2 - 600.0**2))
    assert rows["1-0068"]["computed"] == 0.0 and rows["1-0068"]["error"] is None
    assert rows["1-0068"]["difference"] == 0.0
    assert rows["1-0064"]["status"] == "not run" and rows["1-0064"]["computed"] is None
    rod = load_scene("forrestal1996_concrete").resolved()
    f_dir = tmp_path / "forrestal1996_concrete"
    _fake_case(f_dir, "x", rod.with_velocity(651.0), impact_velocity_m_s=651.0,
               dx_m=rod.target.dx, penetration_depth_m=0.702)
    f_shots = validation.read_shots(validation.SERIES["forrestal1996_concrete"].data)
    f_rows = validation.forrestal_table(f_dir, f_shots, rod.target.dx)
    assert f_rows[3]["error"] == pytest.approx(0.702 / 0.78 - 1.0)          # -10 %: outside
    g = validation.goals(list(rows.values()), f_rows)
    assert (g["depth_n"], g["depth_within"], g["depth_met"]) == (1, 0, False)
    # 749 m/s is within 5 % (-2.4 %), but three of the four shots above 600 m/s are not run
    assert (g["residual_n"], g["residual_within"], g["residual_total"]) == (1, 1, 4)
    assert not g["residual_met"]
    assert g["fit"] is None                                                 # one perforation


def test_smoke_validation(capsys):
    assert validation.main(["--smoke"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    md = Path(out[-2])
    text = md.read_text()
    for shot in ("1-0064", "1-0054", "LROD-4", "LROD-10"):
        assert f"| {shot} |" in text
    assert "perforated" in text and "Recht-Ipson" in text
    for line in out:
        if line.endswith(".png"):
            from PIL import Image
            image = np.asarray(Image.open(line).convert("L"), dtype=float)
            assert image.std() > 10.0                                       # not blank


def test_update_readme_replaces_only_between_the_markers(tmp_path):
    begin, end = validation.README_MARKERS
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{begin}\nold\n{end}\n\nrest\n")
    assert validation.update_readme(readme, "| a |\n| --- |\n")
    assert validation.update_readme(readme, "| b |\n| --- |\n")            # again: replaced
    assert readme.read_text() == f"# x\n\n{begin}\n| b |\n| --- |\n{end}\n\nrest\n"
    readme.write_text("no markers\n")
    assert not validation.update_readme(readme, "| c |")
    assert readme.read_text() == "no markers\n"


def test_work_depth_from_a_hand_made_history(tmp_path):
    """The nose depth by which 95 % of v_s^2 - v^2 was lost: a projectile slowed uniformly
    in v^2 over 0-100 mm and then flying on loses 95 % at 95 mm; no history gives None."""
    d = tmp_path / "c"
    d.mkdir()
    z = np.linspace(0.0, 0.2, 201)
    v = np.sqrt(600.0**2 - (600.0**2 - 400.0**2) * np.minimum(z / 0.1, 1.0))
    rows = "\n".join(f"{k * 1e-6},{float(zk)!r},{float(vk)!r}"
                     for k, (zk, vk) in enumerate(zip(z, v)))
    (d / "history.csv").write_text("time_s,nose_depth_m,velocity_m_s\n" + rows + "\n")
    assert validation.work_depth(d) == pytest.approx(0.095, abs=1.5e-3)
    assert validation.work_depth(tmp_path / "missing") is None


def test_contact_split_impulses_add_up_to_the_momentum_loss():
    """examples/contact_split.py on a 3 mm, 30 us shot: the binned penalty and wall impulses
    together are the rigid projectile's axial momentum loss (to round-off of the sums), both
    act on the nose first, and the zones follow the nose geometry."""
    scene = (load_scene("forrestal").with_dx(0.003)
             .with_values({**contact_split.OVERRIDES, "numerics.end_time": 3e-5}))
    res = contact_split.run(scene)
    pen, wall = res["penalty"], res["wall"]
    assert res["status"] == "end_time"
    assert pen.sum() + wall.sum() == pytest.approx(res["momentum_loss"], rel=1e-9)
    assert pen[:4].sum() > 0.0 and wall[:4].sum() > 0.0
    l_n = scene.projectile.nose_length()
    assert l_n == pytest.approx(21.4e-3, rel=1e-2)   # CRH 3, d = 12.9 mm
    x = np.array([[0.0, 0.0], [0.005, -0.3 * l_n], [0.00645, -0.05], [0.004, -0.0889]])
    assert contact_split.zones(x, 0.0, l_n, 0.0889).tolist() == [0, 1, 4, 5]
    assert contact_split.zones(x, 0.0, l_n, 0.0889, nose_parts=8).tolist() == [0, 2, 8, 9]
    assert "penalty" in contact_split.markdown(res, 0.06)
    # the mean force of a bin is its impulse over the time the nose spent in it
    assert res["time"].sum() == pytest.approx(3e-5, rel=0.02)
    assert "mean axial force" in contact_split.markdown(res, 0.06)
    fine = contact_split.run(scene, nose_parts=8)
    assert fine["penalty"].shape[0] == 10
    np.testing.assert_allclose(fine["penalty"].sum(axis=0), pen.sum(axis=0), rtol=1e-12,
                               atol=1e-12)      # the same run, cut finer


def test_viscous_map_bins_add_up_and_weight_alpha():
    """examples/viscous_map.py on a 3 mm, 30 us shot: the bins hold all the viscous heating of
    the pair loops, which is the run's own viscous work to within the leapfrog's correction
    (a few per cent, sph.rates.viscous_heating_scale); the heating-weighted alpha_i lies in
    [alpha_min, 1] with the switch and is exactly 1 without it (eqs. 8-9 as printed)."""
    base = load_scene("forrestal").with_dx(0.003).with_values(
        {**viscous_map.OVERRIDES, "numerics.end_time": 3e-5})
    res = viscous_map.run(base, snapshot=0.005)
    heat = res["heat"]
    assert res["status"] == "end_time" and heat.sum() > 0.0
    assert heat.sum() == pytest.approx(res["viscous_work"], rel=0.05)
    assert heat.sum() == pytest.approx(res["dheat"].sum(), rel=1e-12)
    mean = res["alpha"][heat > 0] / heat[heat > 0]
    assert np.all(mean >= base.numerics.alpha_min * (1 - 1e-12)) and np.all(mean <= 1.0)
    assert res["snap"] is not None and res["snap"][4] >= 0.005
    assert "alpha_loc" in viscous_map.markdown(res)
    plain = viscous_map.run(base.with_values({"numerics.viscosity_switch": "none"}))
    h = plain["heat"]
    np.testing.assert_allclose(plain["alpha"][h > 0] / h[h > 0], 1.0, rtol=1e-12)
    assert plain["snap"] is None


def test_backstop_lining_splits_the_backstop_force_by_density():
    """examples/backstop_lining.py on a 3 mm shot, one window of 20 steps at 20 us: the
    window's backstop and wall impulses are the rigid projectile's momentum loss over it (to
    round-off), both push against the motion, the contacts' classes hold every contact, and
    the density classes are left-closed."""
    assert backstop_lining.density_class(np.array([0.0, 0.29, 0.3, 0.89, 0.9, 1.1, 5.0])
                                         ).tolist() == [0, 0, 1, 2, 3, 4, 4]
    scene = (load_scene("forrestal").with_dx(0.003)
             .with_values({**backstop_lining.OVERRIDES, "numerics.end_time": 1e-4}))
    (row,) = backstop_lining.run(scene, [2e-5], window=20)
    assert row["t_s"] > 2e-5 and row["wall_n"] > 0.0 and row["backstop_n"].sum() >= 0.0
    assert (row["backstop_impulse_n_s"] + row["wall_impulse_n_s"]
            == pytest.approx(row["momentum_loss_n_s"], rel=1e-9))
    assert row["momentum_loss_n_s"] > 0.0
    text = backstop_lining.markdown([row])
    assert text.count("\n") == 2 and text.splitlines()[0].count("|") == 14


def test_backstop_offset_rules_table_and_order(tmp_path, scene670):
    """examples/backstop_offset.py: the contact radius of each series, the backstop's share of
    the impulse from a hand-made history, and the order through depths D0 - C dx."""
    assert backstop_offset.thickness("t0.25", 0.002) == pytest.approx(0.25)
    assert backstop_offset.thickness("a0.5mm", 0.001) == pytest.approx(0.5)
    assert backstop_offset.thickness("a0.1875mm", 0.002) == pytest.approx(0.09375)
    assert backstop_offset.thickness("a0.5mm", 0.00075) is None       # 0.67 dx: out of range
    d = backstop_offset.series_dir("a0.5mm", damage=False, root=tmp_path)
    assert d.name == "backstop_a0.5mm"
    assert backstop_offset.series_dir("a0.5mm", True, tmp_path).name == "backstop_a0.5mm_damage"
    header = ("time_s,projectile_kinetic_energy_j,viscous_work_j,contact_energy_j,"
              "contact_impulse_n_s,wall_particle_impulse_n_s\n")
    for dx in (0.001, 0.0015, 0.002):
        case = _fake_case(d, f"v0670_dx{dx:g}_rigid", scene670.with_dx(dx),
                          impact_velocity_m_s=670.0, penetration_depth_m=0.31 - 5.0 * dx,
                          dx_m=dx)
        (case / "history.csv").write_text(header + "0,14000,0,0,0,0\n1e-3,0,700,70,10,30\n",
                                          encoding="utf-8")
    rows = backstop_offset.table(["a0.5mm", "t0.5"], damage=False, root=tmp_path)
    assert [r["dx"] for r in rows] == [0.001, 0.0015, 0.002]          # finest first
    assert rows[0]["share"] == pytest.approx(0.25)
    assert rows[0]["viscous"] == pytest.approx(0.05)
    assert rows[0]["contact"] == pytest.approx(0.005)
    assert rows[0]["radius"] == pytest.approx(0.0005)
    (line,) = backstop_offset.orders(rows)
    assert "order 1.00" in line and "limit 310.0 mm" in line
    assert "| 0.5 mm | 1 | 0.5 |" in backstop_offset.markdown(rows)


def test_slow_shot_zones():
    """examples/slow_shot.py's zone means on hand-placed particles."""
    d, tip = 0.02, 0.05
    x = np.array([[0.005, 0.06], [0.009, 0.065], [0.015, 0.06],     # ahead; beside r; too wide
                  [0.015, 0.03], [0.005, 0.005], [0.005, 0.08]])    # beside; beyond 2 d; beyond d
    p = np.array([1.0, 3.0, 5.0, 7.0, 9.0, 11.0])
    z = slow_shot.zones(x, p, p / 10, 2 * p, tip, d)
    assert z["ahead"] == (2, 2.0, 0.2, 4.0)
    assert z["beside"] == (1, 7.0, 0.7, 14.0)
    assert slow_shot.zones(x, p, p, p, 1.0, d)["ahead"][0] == 0


def test_slow_shot_run_records_history_and_snapshot():
    """examples/slow_shot.py's run on the coarse Hanchak slab for 40 us: one history row per
    step, time increasing, the snapshot at the first step past 20 us with the nose in the slab."""
    scene = load_scene("hanchak1992").with_velocity(150.0).with_dx(0.00635).with_values(
        {**slow_shot.OVERRIDES, "numerics.end_time": 4e-5})
    res = slow_shot.run(scene, 2e-5)
    assert res["status"] == "end_time"
    assert len(res["t"]) == res["summary"]["n_steps"] and np.all(np.diff(res["t"]) > 0)
    snap = res["snap"]
    assert snap is not None and snap[4] >= 2e-5 and 0.0 < snap[3] < 0.01
    assert snap[5]["ahead"][0] > 0 and np.isfinite(snap[5]["ahead"][1]) and snap[6] > 0.0
    assert "default" in slow_shot.markdown({"default": res})


def test_smoke_slow_shot(tmp_path, capsys):
    """examples/slow_shot.py --smoke: the five variants at 6.35 mm for 40 us, their table and
    the figure; an unknown variant is one argparse error naming the option."""
    png = tmp_path / "slow.png"
    assert slow_shot.main(["--smoke", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert out.count("| end_time |") == len(slow_shot.VARIANTS)
    assert png.is_file() and png.stat().st_size > 10_000
    with pytest.raises(SystemExit):
        slow_shot.main(["--smoke", "--variants", "default,magic"])
    assert "--variants: magic" in capsys.readouterr().err
