"""The built-in ``hanchak1992`` scene and the perforation status.

Hanchak et al. (1992): a 0.50 kg, 25.4 mm, CRH 3 projectile through 178 mm slabs of 48 MPa
concrete (../shared/validation/hanchak1992.csv). Here: the scene as the paper gives it, its
production spacing, the slab's end time, and the exit test of ``Simulation.check`` (a reduced
coupled run that perforates, one that stops, and the test itself on a hand-placed projectile).
The full shots are a study (docs/results.md), not a test.
"""

import math

import pytest

from coupling import sections
from coupling.reference import forrestal_nstar, forrestal_s
from coupling.scene import DEFAULT_DX, load_scene
from coupling.simulation import EXIT_MARGIN, EXIT_QUIET, Simulation, simulate
from coupling.sizing import DEFAULT_DX_DIAMETER, production_dx
from sph import materials

from .projectiles import assert_solid_crh3_rod

pytestmark = pytest.mark.filterwarnings("ignore:target.dx")

#: the slab and the projectile of Hanchak et al. (1992), Table 2 and its text [m, kg]
THICKNESS, SIDE, DIAMETER, MASS, SHANK, NOSE = 0.178, 0.610, 0.0254, 0.50, 0.1016, 0.0421

#: the measured shots the scene is for (striking, residual) [m/s] (validation/hanchak1992.csv)
SHOTS = ((606.0, 449.0), (749.0, 615.0))

#: what the tests change: no output, one thread, a uniform lattice
QUIET = {"output.frames": 0, "output.render": False, "numerics.threads": 1}


def test_scene_is_the_paper_shot():
    sc = load_scene("hanchak1992")
    p, t = sc.projectile, sc.target
    assert_solid_crh3_rod(p, DIAMETER, MASS, NOSE, SHANK, tol=5e-5)   # as printed
    assert t.material_params() == materials.hjc_1993()
    assert t.material_params().fc == 48e6
    assert (t.thickness, t.rear, t.outer) == (THICKNESS, "free", "free")
    # the radius is the equal-area one of the 610 mm square, to the 1 mm it is written to
    assert t.radius == pytest.approx(SIDE / math.sqrt(math.pi), abs=1e-3)
    assert sc.impact.velocity == 749.0
    run = sc.resolved()
    assert (run.target.thickness, run.target.radius) == (t.thickness, t.radius)   # not sized


def test_production_spacing_is_the_grout_scenes_per_diameter():
    """Both built-in scenes leave target.dx out and get the same particles per diameter."""
    grout, slab = load_scene("forrestal"), load_scene("hanchak1992")
    assert grout.projectile.diameter == DEFAULT_DX_DIAMETER
    assert grout.target.dx == DEFAULT_DX                                     # exactly
    assert slab.target.dx == production_dx(DIAMETER)
    assert DIAMETER / slab.target.dx == pytest.approx(DEFAULT_DX_DIAMETER / DEFAULT_DX, rel=1e-12)
    # an explicit spacing is kept, and so is the spacing of a changed scene
    assert slab.with_dx(0.005).target.dx == 0.005
    assert slab.with_velocity(606.0).target.dx == slab.target.dx


def test_production_spacing_follows_default_dx(monkeypatch):
    """A new recommended grout spacing moves the slab's with it (one constant, not two)."""
    monkeypatch.setattr(sections, "DEFAULT_DX", 0.0015)
    assert load_scene("hanchak1992").target.dx == pytest.approx(0.0015 * DIAMETER / 0.0129,
                                                                rel=1e-12)


def test_production_spacing_out_of_range_names_the_key():
    from coupling.scene import SceneError, loads_scene

    with pytest.raises(SceneError, match=r"target\.dx = .* production spacing"):
        loads_scene("[projectile]\ndiameter = 1e-6\nlength = 1e-4\nbore_diameter = 0.0\n"
                    "bore_depth = 0.0\nmesh_size = 1e-6\n")


@pytest.mark.parametrize("striking, residual", SHOTS)
def test_slab_end_time_covers_the_exit(striking, residual):
    """The auto end time lets the measured shot leave the slab (tail one diameter past the
    rear face, then one diameter of free flight) even at its measured residual velocity all
    the way, and ends within ten times the flight at the striking velocity."""
    run = load_scene("hanchak1992").with_velocity(striking).resolved()
    path = THICKNESS + run.projectile.length + (EXIT_MARGIN + EXIT_QUIET) * DIAMETER
    assert path / residual < run.numerics.end_time < 10.0 * path / striking


def _resistance_bound(sc, velocity: float) -> float:
    """An upper bound on the work [J] the slab can take from the projectile: Forrestal's tunnel
    force at the striking velocity, ``F = (pi d^2/4)(S fc + N* rho V^2)`` (coupling/reference.py),
    is the work per unit length of opening the tunnel through a semi-infinite target; a slab
    with a free rear face resists less, the force falls as the projectile slows, and the nose
    opens each layer of the slab once: ``W <= F thickness``, which vanishes with the thickness."""
    p = sc.projectile
    rho, fc, _ = sc.target.density_and_strength()
    force = 0.25 * math.pi * p.diameter**2 * (forrestal_s(fc) * fc
                                                + forrestal_nstar(p.crh) * rho * velocity**2)
    return force * sc.target.thickness


@pytest.mark.parametrize("dx, thickness, radius", [(0.00635, 0.04, 0.1),
                                                   (0.003175, 0.0127, 0.06)])
def test_reduced_slab_is_perforated(dx, thickness, radius):
    """749 m/s through a thin slab at a coarse spacing (a second or two each): ``perforated``,
    the residual velocity below the striking one and above the energy bound (738 m/s for the
    half-diameter slab, 714 m/s for 40 mm), the slab's momentum the projectile's loss."""
    sc = load_scene("hanchak1992").with_values(
        {**QUIET, "target.dx": dx, "target.thickness": thickness, "target.radius": radius,
         "target.grading": 1}).resolved()
    sim = Simulation(sc)
    for _ in sim.frames(every=10**6):
        pass
    s = sim.summary()
    assert s["status"] == "perforated", s["message"]
    v0, vr = 749.0, s["residual_velocity_m_s"]
    assert vr == s["final_velocity_m_s"]
    lower = math.sqrt(v0**2 - 2.0 * _resistance_bound(sc, v0) / MASS)
    assert lower < vr < v0
    # the projectile has left: past the rear face by the margin, untouched since
    assert s["penetration_depth_m"] - sc.projectile.length > thickness + EXIT_MARGIN * DIAMETER
    assert sim.t - sim.t_touched >= EXIT_QUIET * DIAMETER / vr
    assert s["momentum_error"] < 1e-6
    assert sim.target.momentum()[1] == pytest.approx(MASS * (v0 - vr), abs=1e-6 * MASS * v0)


def test_slow_shot_stops_in_the_slab():
    """150 m/s at the production spacing (about 9 s): ``stopped``, no residual velocity, the
    nose short of the rear face (the measured shot at 301 m/s stopped in the slab)."""
    s = simulate(load_scene("hanchak1992").with_values({**QUIET, "impact.velocity": 150.0})).summary
    assert s["status"] == "stopped", s["message"]
    assert s["residual_velocity_m_s"] is None
    assert 0.0 < s["penetration_depth_m"] < THICKNESS


def test_exit_waits_for_the_margin_and_for_contact_to_end():
    """``Simulation.check`` on a hand-placed projectile: the tail inside the margin, or a
    particle still touching it, is not a perforation; clear of both, it is, at its velocity."""
    sc = load_scene("hanchak1992").with_values(
        {**QUIET, "target.dx": 0.00635, "target.radius": 0.1, "target.grading": 1}).resolved()
    sim = Simulation(sc)
    length, v = sc.projectile.length, 600.0
    quiet = EXIT_QUIET * DIAMETER / v
    sim.body.place(z_tip=THICKNESS + length + 0.9 * EXIT_MARGIN * DIAMETER, velocity=v)
    sim.t, sim.t_touched = 1e-3, 0.0
    assert sim.check() == (None, "")                       # tail inside the margin
    sim.body.place(z_tip=THICKNESS + length + 1.1 * EXIT_MARGIN * DIAMETER, velocity=v)
    sim.t_touched = sim.t - 0.9 * quiet
    assert sim.check() == (None, "")                       # touched too recently
    sim.t_touched = sim.t - 1.1 * quiet
    status, message = sim.check()
    assert status == "perforated" and "600.0 m/s" in message
    # the end time reached with the tail out but a fragment still touching: not a perforation
    sim.t_touched = sim.t = sc.numerics.end_time
    status, message = sim.check()
    assert status == "end_time" and "tail past the rear face" in message


def test_cli_runs_a_measured_shot(tmp_path, capsys):
    """``penetrate run hanchak1992 --velocity V`` (reduced: coarse, a 40 mm slab) prints the
    residual velocity and writes it to summary.json."""
    import json

    from coupling.cli import main

    code = main(["run", "hanchak1992", "--velocity", "749", "--dx", "6.35 mm",
                 "--set", "target.thickness=0.04", "--set", "target.radius=0.1",
                 "--set", "target.grading=1", "--threads", "1", "--frames", "0", "--no-render",
                 "--no-progress", "--out", str(tmp_path / "run")])
    assert code == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "perforated"
    assert f"residual velocity {summary['residual_velocity_m_s']:.1f} m/s (striking 749 m/s)" in out
