"""examples/rigid_vs_deformable.py: its table and 5 % threshold on hand-made cases, the
Forrestal-load forces against Forrestal's tunnel force, and its --smoke mode (one Dask worker,
three 4 mm / 50 us runs at 670 m/s and their Forrestal-load twins, the three figures; ~15 s).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from coupling.scene import load_scene  # noqa: E402
from examples import rigid_vs_deformable as rvd  # noqa: E402
from tests.examples.test_examples import _fake_case  # noqa: E402


def _rows(changes):
    """Rows as :func:`rvd.table` makes them: ``{velocity: elastoplastic depth / rigid - 1}``."""
    return [{"velocity": v, "model": "elastoplastic", "vs_rigid": e} for v, e in changes.items()]


def test_threshold_interpolates_the_crossing():
    # beyond 5 % from 1500 m/s on; |change| 4 % -> 8 % between 1126 and 1500: a quarter of the way
    th = rvd.threshold(_rows({371.0: 0.01, 670.0: -0.02, 1126.0: -0.04, 1500.0: -0.08,
                              2000.0: -0.20}))
    assert th["velocity"] == 1500.0
    assert th["crossing"] == pytest.approx(1126.0 + 0.25 * 374.0, rel=1e-12)
    assert th["within"] == [371.0, 670.0, 1126.0] and th["beyond"] == [1500.0, 2000.0]
    assert "from 1500 m/s on" in rvd.threshold_sentence(th)


def test_threshold_is_where_every_faster_shot_is_beyond():
    # a slow shot beyond the limit does not set the threshold when a faster one is within it
    th = rvd.threshold(_rows({670.0: 0.06, 1126.0: 0.01, 1500.0: 0.07}))
    assert th["velocity"] == 1500.0 and th["crossing"] == pytest.approx(1126.0 + 374.0 * 4 / 6)
    none = rvd.threshold(_rows({670.0: 0.01, 1126.0: -0.049}))
    assert none["velocity"] is None and "does not cost 5 %" in rvd.threshold_sentence(none)
    first = rvd.threshold(_rows({670.0: 0.2, 1126.0: 0.3}))
    assert first["velocity"] == 670.0 and first["crossing"] is None


def test_table_compares_with_the_rigid_case_of_the_same_velocity(tmp_path):
    scene = load_scene("forrestal").with_velocity(1126.0).resolved()
    common = {"impact_velocity_m_s": 1126.0, "dx_m": 0.003, "reference_depth_m": 0.75}
    _fake_case(tmp_path, "r", scene, projectile_model="rigid", penetration_depth_m=0.70, **common)
    _fake_case(tmp_path, "e", scene, projectile_model="elastoplastic", penetration_depth_m=0.63,
               projectile_max_plastic_strain=0.4, projectile_blunting_m=0.002,
               projectile_eroded_mass_kg=0.0, **common)
    _fake_case(tmp_path, "u", scene, projectile_model="elastic", penetration_depth_m=0.5,
               status="unstable", **common)                  # not a finished shot: no ratio
    rows = rvd.table(tmp_path)
    assert [r["model"] for r in rows] == ["rigid", "elastic", "elastoplastic"]
    assert rows[2]["vs_rigid"] == pytest.approx(-0.1, rel=1e-12)
    assert rows[1]["vs_rigid"] != rows[1]["vs_rigid"]        # nan
    text = rvd.markdown(rows)
    row = ("| 1126 | elastoplastic | stopped | 630.0 | -10.0 % | -16.0 % | - | 0.40 | 2.00 | - "
           "| 0.00 |")
    assert row in text
    assert "NOT met" in rvd.check_sentence(rows) and "-10.00 %" in rvd.check_sentence(rows)


def test_smoke_rigid_vs_deformable(capsys):
    assert rvd.main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| 670 | rigid |" in out and "| 670 | elastoplastic |" in out
    pngs = [Path(line) for line in out.splitlines() if line.endswith(".png")]
    assert len(pngs) == 3
    for png in pngs:
        assert png.is_file() and png.stat().st_size > 10_000


def test_forrestal_load_is_forrestals_tunnel_force():
    """With the nose buried, the stress of forrestal_load_forces integrates over the rigid CRH 3
    ogive to Forrestal's tunnel force (pi d^2 / 4)(S fc + N* rho V^2) (coupling/reference.py's
    S and N*), within the 3 mm mesh's chord error of the nose (a few per cent; measured
    0.1 %); the shank carries nothing, and a body outside the target nothing at all."""
    import numpy as np

    from coupling.reference import forrestal_nstar, forrestal_s
    from coupling.simulation import Simulation

    scene = load_scene("forrestal").with_values(rvd.OVERRIDES).resolved()
    body = Simulation._build_body(scene)
    body.place(z_tip=0.05, velocity=670.0)                       # the nose 50 mm deep
    d, fc, rho = scene.projectile.diameter, 14e6, 2440.0
    f = rvd.forrestal_load_forces(body.surface(), forrestal_s(fc) * fc, rho)
    tunnel = np.pi * d**2 / 4 * (forrestal_s(fc) * fc + forrestal_nstar(3.0) * rho * 670.0**2)
    assert -f[:, 1].sum() == pytest.approx(tunnel, rel=0.03)
    shank = body.surface().x[:, 1] < 0.05 - scene.projectile.nose_length() - 1e-6
    assert np.all(f[shank, 1] == 0.0)
    body.place(z_tip=-0.001, velocity=670.0)                      # not in the target yet
    assert not rvd.forrestal_load_forces(body.surface(), 1e8, rho).any()


def test_nose_factor_of_the_undeformed_ogive_is_forrestals():
    """N* of the 3 mm mesh's undeformed CRH 3 nose against (8 psi - 1) / (24 psi^2) = 0.1065,
    within the polyline's chord error; a flat face of the shank's diameter gives 1."""
    from coupling.reference import forrestal_nstar
    from coupling.simulation import Simulation

    scene = load_scene("forrestal").with_values(rvd.OVERRIDES).resolved()
    body = Simulation._build_body(scene)
    d = scene.projectile.diameter
    assert rvd.nose_factor(body.surface(), d) == pytest.approx(forrestal_nstar(3.0), rel=0.03)
    flat = Simulation._build_body(scene.with_values({"projectile.nose": "flat"}))
    assert rvd.nose_factor(flat.surface(), d) == pytest.approx(1.0, rel=1e-9)
