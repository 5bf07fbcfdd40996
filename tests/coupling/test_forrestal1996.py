"""The built-in ``forrestal1996_concrete`` scene: Forrestal et al. (1996), Table 6.

1.6 kg, 30.5 mm CRH 3 rods (shank 254.3 mm, nose 50.5 mm, solid) into 51 MPa, 2300 kg/m^3
concrete known by fc alone (../shared/validation/forrestal1996_concrete.csv). Here: the scene as
the paper gives it, the derived constants in the resolved scene, Forrestal's depth from the
scene's own fc, a target long enough for every measured shot, and a reduced coupled run. The
full shots are a study (examples/validation.py, docs/validation.md), not a test.
"""

import math

import pytest

from coupling.reference import forrestal_depth
from coupling.scene import FALLBACK_FC, load_scene, loads_scene
from coupling.simulation import run_scene
from coupling.sizing import production_dx
from sph.concrete import hjc_from_fc

from .projectiles import assert_solid_crh3_rod

pytestmark = pytest.mark.filterwarnings("ignore:target.dx")

#: the rods and targets of Forrestal et al. (1996), Table 6 and its text [m, kg, Pa, kg/m^3]
DIAMETER, SHANK, NOSE, MASS, FC, RHO, CYLINDER = 0.0305, 0.2543, 0.0505, 1.60, 51e6, 2300.0, 0.91

#: the measured shots (striking velocity [m/s], depth [m]) of the csv: LROD-2 ... LROD-12
SHOTS = ((405, 0.37), (446, 0.42), (545, 0.56), (651, 0.78), (804, 1.05), (821, 1.23),
         (900, 1.41), (1009, 1.75), (1069, 1.96), (1201, 2.03))

QUIET = {"output.frames": 0, "output.render": False, "numerics.threads": 1}


def test_scene_is_the_paper_shot():
    sc = load_scene("forrestal1996_concrete")
    p, t = sc.projectile, sc.target
    assert_solid_crh3_rod(p, DIAMETER, MASS, NOSE, SHANK, tol=1e-4)   # as printed
    assert t.material.kind == "hjc" and t.material.is_derived()             # from fc alone
    assert t.material_params() == hjc_from_fc(FC, RHO)
    assert t.radius == pytest.approx(CYLINDER / 2.0, abs=1e-3)
    assert (t.thickness, t.rear, t.outer) == ("auto", "free", "free")
    assert sc.target.dx == production_dx(DIAMETER)
    assert sc.impact.velocity == 651.0


def test_resolved_scene_lists_the_derived_constants():
    run = load_scene("forrestal1996_concrete").resolved()
    assert run.is_resolved() and not run.target.material.is_derived()
    params = dict(run.target.material.params)
    want = hjc_from_fc(FC, RHO)
    for name in ("G", "T", "p_crush", "mu_crush", "p_lock", "mu_lock", "K1", "A", "B", "N"):
        assert params[name] == getattr(want, name), name
    assert params["p_crush"] == pytest.approx(FC / 3.0, rel=1e-12)          # the rule, by hand
    again = loads_scene(run.to_toml(), name=run.name)
    assert again == run and again.target.material_params() == want


def test_reference_depth_takes_the_scenes_fc():
    """Forrestal's depth with S from the material's own fc and rho0 (not the 14 MPa fallback):
    S = 82.6 x 51^-0.544 = 9.73, and the equation lands within 15 % of the measured LROD-4 shot
    (0.78 m at 651 m/s; Forrestal et al. fitted S to this series, the rule gives 0.88 m)."""
    sc = load_scene("forrestal1996_concrete")
    assert sc.target.density_and_strength()[:2] == (RHO, FC)
    depth = sc.reference_depth()
    assert depth == forrestal_depth(651.0, MASS, DIAMETER, 3.0, RHO, FC)
    assert depth != forrestal_depth(651.0, MASS, DIAMETER, 3.0, RHO, FALLBACK_FC)
    assert depth == pytest.approx(0.78, rel=0.15)


@pytest.mark.parametrize("velocity, measured", SHOTS)
def test_auto_target_is_long_enough_for_every_shot(velocity, measured):
    """The thickness sized from Forrestal's depth holds each measured depth with room behind it
    (at least half the depth and a projectile length), and the fine core covers it with 20 %
    to spare: the auto sizing never clips a shot. At least as long as the shortest real
    cylinder (1.83 m) wherever the measured depth needs it."""
    run = load_scene("forrestal1996_concrete").with_velocity(velocity).resolved()
    t = run.target
    assert t.thickness >= max(1.5 * measured, measured + run.projectile.length)
    assert t.core_depth >= 1.2 * measured
    assert t.radius == pytest.approx(CYLINDER / 2.0, abs=1e-3)              # not sized
    if measured > 1.0:
        assert t.thickness > 1.83


def test_reduced_run_writes_the_derived_material(tmp_path):
    """651 m/s at 15 mm for 0.25 ms (a few seconds): the run directory's scene.toml repeats the
    derived material exactly, the projectile has entered and slowed, and the target carries
    the momentum the projectile lost."""
    sc = load_scene("forrestal1996_concrete").with_values(
        {**QUIET, "target.dx": 0.015, "target.grading": 1, "numerics.end_time": 2.5e-4})
    summary = run_scene(sc, tmp_path / "run", progress=False)
    assert summary["status"] == "end_time", summary["message"]
    stored = load_scene(tmp_path / "run" / "scene.toml")
    assert stored.target.material_params() == hjc_from_fc(FC, RHO)
    v, depth, t = summary["final_velocity_m_s"], summary["penetration_depth_m"], summary["time_s"]
    assert 0.0 < v < 651.0
    assert v * t < depth < 651.0 * t                     # slowing down all the way in
    assert summary["momentum_error"] < 1e-6
    assert math.isfinite(summary["energy_error"]) and abs(summary["energy_error"]) < 0.05
