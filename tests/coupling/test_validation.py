"""Full coupled shots against the Forrestal reference (docs/physics.md section 4).

The default suite runs the 670 m/s shot at the production spacing (2 mm, about 4 min) against
the acceptance band, and coarse shots (dx = 3 mm, the coarsest spacing with wall particles: 4 mm
falls back to the penalty contact and is for smoke tests only) for the trend; the slow tests run
the other shots at 2 mm. The checks: the rigid 670 m/s shot at 2 mm within 15 % of 0.346 m,
coarse depths increasing with velocity and within a factor 2 of Forrestal's curve, an elastic
projectile at 371 m/s within 5 % of the rigid one (at 2 mm).
"""

import json

import pytest

from coupling.cli import main
from coupling.scene import load_scene
from coupling.simulation import simulate

COARSE = 0.003  # the coarsest spacing with the wall particles (module docstring)

#: The trend and the rigid-against-elastic checks compare shots with each other, not with
#: Forrestal: they run on the fine core of 23 Dec 2026 (2 d = 25.8 mm, a fifth to a third of
#: the particles of the automatic 12 d core), which costs a depth error of a few per cent
#: (-8.9 % at 371 m/s, -1.3 % at 670 m/s at 2 mm, docs/results.md, "The default far field")
#: that the comparisons do not need.
CHEAP_CORE = {"target.core_radius": 2.0 * 0.0129}


def _shot(velocity, dx=COARSE, model="rigid", **values):
    sc = load_scene("forrestal").with_velocity(velocity).with_dx(dx).with_projectile_model(model)
    sc = sc.with_values({"output.frames": 0, "output.render": False,
                         "projectile.mesh_size": 0.002, **values})
    return simulate(sc.resolved()).summary


@pytest.fixture(scope="module")
def coarse_670():
    return _shot(670.0, **CHEAP_CORE)


@pytest.fixture(scope="module")
def coarse_371():
    return _shot(371.0, **CHEAP_CORE)


def test_production_rigid_670_within_15_percent():
    """dx = 2 mm, the production spacing, against Forrestal's 0.346 m. The band is the
    product's acceptance (README): the scatter of nominally equal shots about his fit (about
    10 %, docs/physics.md section 9) and the model's own offset from it, which the
    extrapolated depth of the 3 / 2 / 1.5 mm runs puts at -8.4 % (docs/results.md, "The
    default far field"). 2 mm is 1.3 % below that limit; 3 mm, 2.15 spacings across the
    projectile radius, is 5 % shallower than 2 mm and is not an accuracy check."""
    s = _shot(670.0, dx=0.002)
    assert s["status"] == "stopped"
    assert s["reference_depth_m"] == pytest.approx(0.346, rel=0.005)
    assert s["penetration_depth_m"] == pytest.approx(0.346, rel=0.15)
    assert s["particles_inside_projectile"] == 0
    assert s["momentum_error"] < 1e-3
    assert s["energy_error"] < 0.02


def test_depth_increases_with_velocity(coarse_670, coarse_371):
    d371 = coarse_371["penetration_depth_m"]
    d1126 = _shot(1126.0, **CHEAP_CORE)["penetration_depth_m"]
    assert d371 < coarse_670["penetration_depth_m"] < d1126
    # and each stays within a factor 2 of Forrestal's curve at this coarse spacing
    assert 0.128 / 2 < d371 < 0.128 * 2
    assert 0.755 / 2 < d1126 < 0.755 * 2


def test_elastic_projectile_at_371_matches_rigid():
    """At 2 mm (the production spacing): a 4340 projectile at 371 m/s barely deforms, so the
    elastic body must give the rigid depth within 5 % (measured +0.04 %). At 3 mm, 2.2
    spacings across the radius, the wall particles on the elastic surface give +5.4 %
    (docs/results.md): the check is made where the wall is resolved."""
    rigid = _shot(371.0, dx=0.002, **CHEAP_CORE)
    elastic = _shot(371.0, dx=0.002, model="elastic", **CHEAP_CORE)
    assert rigid["status"] == "stopped"
    assert elastic["status"] in ("stopped", "rebounded")
    assert elastic["penetration_depth_m"] == pytest.approx(rigid["penetration_depth_m"], rel=0.05)


def test_no_argument_run_smoke(tmp_path, capsys):
    """`penetrate run` with the defaults (reduced end time): files, summary and picture."""
    out = tmp_path / "run"
    code = main(["run", "--end-time", "2e-5", "--out", str(out), "--no-progress"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "end_time"
    assert summary["dx_m"] == pytest.approx(0.002)
    assert summary["impact_velocity_m_s"] == 670.0
    assert summary["projectile_mass_kg"] == pytest.approx(0.064)
    assert (out / "history.csv").is_file() and (out / "frames" / "particles.pvd").is_file()
    assert (out / "final.png").stat().st_size > 10_000        # matplotlib, in a subprocess


@pytest.mark.slow
@pytest.mark.parametrize("velocity,reference", [(371.0, 0.128), (670.0, 0.346), (1126.0, 0.755)])
def test_default_spacing_within_20_percent(velocity, reference):
    s = _shot(velocity, dx=0.002)
    assert s["penetration_depth_m"] == pytest.approx(reference, rel=0.20)
