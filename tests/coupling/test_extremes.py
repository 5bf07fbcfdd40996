"""The coupled run at its extremes (GitHub issue 6, second half): very low and very high striking
velocity, fine spacing, the largest CFL, a target thinner than the depth.

Every case runs through ``examples/stability_map.py`` (``run_case``: the Simulation loop step by
step, recording the largest ``Simulation.last_contact.n_inside`` over all steps). The default
forms are coarse (dx 3-4 mm), short and on small targets; the full versions (the numbers in
docs/stability.md) are marked ``slow``. The references are Forrestal's model
(``coupling.reference.forrestal_depth`` and its small-velocity limit) and, for the residual
velocity, the same model's tunnel-phase velocity decay (``tunnel_velocity``), with S fc as
printed and fitted to this code's own semi-infinite depth.

A run that goes ``unstable`` fails every test here. Where no independent reference exists at
these spacings (the depth at 4 mm is 1.18x Forrestal's at 670 m/s, README "Accuracy and
cost"), a test is a *regression pin*: its name says so and its docstring gives the measured
value and the command that measured it; a change of the numerics that moves the value must
update the pin knowingly.
"""

from __future__ import annotations

import math

import pytest

from examples.stability_map import (ENERGY_LIMIT, HIGH_WINDOW, PERFORATION, SPACING_WINDOW,
                                    classify, fitted_strength_scale, main, run_case, scene_for,
                                    tunnel_velocity)

pytestmark = pytest.mark.filterwarnings("ignore")

#: a small uniform target for the fast forms [m]
SMALL = {"target.thickness": 0.1, "target.radius": 0.05, "target.grading": 1}


def _completed_cleanly(row):
    """A run completes with a physical status; ``unstable`` is a failure, with its reason."""
    assert row["status"] in ("stopped", "rebounded", "perforated", "end_time"), row["message"]
    assert math.isfinite(row["energy_error"])
    assert math.isfinite(row["depth_m"])


# --------------------------------------------------------------------------------------------
# the estimates the tests compare with (hand checks, no simulation)
# --------------------------------------------------------------------------------------------

def test_tunnel_velocity_is_forrestal_consistent():
    """V(z) from the tunnel decay is V1 at z = 2 d and 0 at Forrestal's depth P (to 1e-6 of
    the striking velocity); the fitted strength factor for P itself is 1."""
    from coupling.reference import forrestal_depth

    sc = scene_for({})
    p = sc.projectile
    rho, fc, _ = sc.target.density_and_strength()
    for v in (300.0, 670.0, 1126.0):
        depth = forrestal_depth(v, p.effective_mass(), p.diameter, p.crh, rho, fc)
        assert tunnel_velocity(sc, v, depth) == pytest.approx(0.0, abs=1e-3 * v)
        assert tunnel_velocity(sc, v, 0.999 * depth) > 0.0
        assert fitted_strength_scale(sc, v, depth) == pytest.approx(1.0, rel=1e-6)
        # a shallower own depth means a stronger (fitted) target and a slower exit
        k = fitted_strength_scale(sc, v, 0.8 * depth)
        assert k > 1.0
        z = 0.5 * depth
        assert tunnel_velocity(sc, v, z, k) < tunnel_velocity(sc, v, z) < v


def test_classify():
    """unstable > particle inside > energy error > stable."""
    ok = {"status": "end_time", "energy_error": 0.001, "max_inside_per_step": 0, "inside_at_end": 0}
    assert classify(ok) == "stable"
    assert classify({**ok, "energy_error": 2 * ENERGY_LIMIT}) == "energy"
    assert classify({**ok, "energy_error": math.nan}) == "energy"
    assert classify({**ok, "max_inside_per_step": 1}) == "inside"
    assert classify({**ok, "max_inside_per_step": 1, "energy_error": 1.0}) == "inside"
    assert classify({**ok, "status": "unstable"}) == "unstable"


# --------------------------------------------------------------------------------------------
# very low velocity
# --------------------------------------------------------------------------------------------

def _check_low(row, lo, hi):
    """Stops (or rebounds) near the surface; depth within [lo, hi] x Forrestal's small-velocity
    limit ``P = Vs sqrt(8 m / (pi d S fc))``; nothing inside at any step; energy bounded."""
    assert row["status"] in ("stopped", "rebounded"), row["message"]
    assert row["max_inside_per_step"] == 0
    ratio = row["depth_m"] / row["reference_depth_m"]
    assert lo <= ratio <= hi, ratio
    assert row["energy_error"] < ENERGY_LIMIT
    assert abs(row["final_velocity_m_s"]) < 0.05 * row["velocity_m_s"]


#: regression pin: depth / Forrestal's small-velocity limit at 100 m/s, 4 mm, measured
#: 2.3147 (24 Dec 2026, the automatic target of radius 30 d with a fine core of 12 d;
#: ``run_case({"impact.velocity": 100.0, "target.dx": 0.004})``; 2.7852 with radius 15 d and
#: the 2 d core (17 Dec 2026, the numerics defaults of the numerics issue: Cullen & Dehnen, h
#: from the density, penalty contact at 4 mm with the contact radius fixed by the initial
#: spacing), 2.6666 with the radius that followed the current spacing, 2.0096 with the earlier
#: defaults)
LOW_100_RATIO_PIN = 2.3147


def test_low_velocity_100_regression_pin_fast():
    """100 m/s, 4 mm, auto-sized target, full shot. Forrestal's small-velocity limit is an
    extension of his law, not data, and the code goes 2.3x deeper at 4 mm (1.5x at 2 mm with
    the wall particles; docs/results.md): this pins today's ratio to 2 %, besides the physical
    checks (stops, nothing inside, energy)."""
    row = run_case({"impact.velocity": 100.0, "target.dx": 0.004})
    _check_low(row, 0.98 * LOW_100_RATIO_PIN, 1.02 * LOW_100_RATIO_PIN)


#: regression pins: depth / Forrestal's small-velocity limit at 50 and 100 m/s, 4 and 2 mm,
#: end time 3 ms, measured 3.1605 / 1.9465 (50 m/s) and 2.3147 / 1.5362 (100 m/s) (24 Dec
#: 2026, the automatic target of radius 30 d with a fine core of 12 d: penalty contact alone
#: at 4 mm, wall particles with the free-slip image at 2 mm; ``run_case({"impact.velocity": v,
#: "target.dx": dx, "numerics.end_time": 3e-3})``); 3.2748 / 2.0188 and 2.7852 / 1.5741 with
#: radius 15 d and the 2 d core (17 Dec 2026, the numerics defaults, the contact radius fixed
#: by the initial spacing); 3.1605 / 1.9860 and 2.6666 / 1.6184 with the radius that followed
#: the current spacing; 2.1140 and 1.7165 at 2 mm with the normal-only wall pair. The earlier
#: band [1, 3] was sized to the gap, not to a reference (the numerics issue, item 7).
LOW_FULL_RATIO_PINS = {(50.0, 0.004): 3.1605, (50.0, 0.002): 1.9465,
                       (100.0, 0.004): 2.3147, (100.0, 0.002): 1.5362}


@pytest.mark.slow
def test_low_velocity_full_regression_pin():
    """50 and 100 m/s at 4 mm and 2 mm (docs/stability.md): each stops with nothing inside and
    its energy bounded (the physical checks), its depth ratio pinned to 2 % (today's values,
    not an accuracy claim: the small-velocity limit is an extension of Forrestal's law, not
    data), and the depth falls towards the limit as dx shrinks. 50 m/s needs end_time 3 ms: the
    auto end time ends it just before it stops."""
    rows = {}
    for v in (50.0, 100.0):
        for dx in (0.004, 0.002):
            rows[v, dx] = run_case({"impact.velocity": v, "target.dx": dx,
                                    "numerics.end_time": 3e-3})
            pin = LOW_FULL_RATIO_PINS[v, dx]
            _check_low(rows[v, dx], 0.98 * pin, 1.02 * pin)
        assert rows[v, 0.002]["depth_m"] < rows[v, 0.004]["depth_m"]


# --------------------------------------------------------------------------------------------
# very high velocity
# --------------------------------------------------------------------------------------------

def _check_high(row):
    _completed_cleanly(row)
    assert row["max_inside_per_step"] == 0          # no particle centre inside at any step
    assert row["inside_at_end"] == 0
    assert row["status"] == "end_time", row["message"]   # 3000 m/s does not stop in 50 us
    assert row["energy_error"] < ENERGY_LIMIT
    # the nose travels between half and all of v0 t (it decelerates; it cannot outrun v0)
    assert 0.5 * row["velocity_m_s"] * row["time_s"] < row["depth_m"] \
        < row["velocity_m_s"] * row["time_s"] + 1e-3


FAST_HIGH = {**HIGH_WINDOW, "numerics.end_time": 1.5e-5, "target.thickness": 0.1,
             "target.radius": 0.04, "impact.velocity": 3000.0}


@pytest.mark.parametrize("model, mesh_size", [("rigid", 0.002), ("elastic", 0.001)])
def test_high_velocity_3000_fast(model, mesh_size):
    """3000 m/s, 4 mm, 15 us: rigid (2 mm mesh) and elastic (1 mm mesh)."""
    row = run_case({**FAST_HIGH, "projectile.model": model, "projectile.mesh_size": mesh_size})
    _check_high(row)


@pytest.mark.parametrize("model, extra", [("elastic", {}),
                                          ("elastoplastic", {"projectile.erosion_strain": 1.0})])
def test_high_velocity_3000_deformable_coarse_mesh_fast(model, extra):
    """3000 m/s, 4 mm (the penalty contact alone), a 2 mm projectile mesh, 15 us: no particle
    centre inside at any step. A strict xfail for the elastic body until the penalty took a
    deformable body's load over a patch of its surface (coupling.contact.patch_weights): with
    the closest point's weights the contact's mass was the nose-tip segment's, mostly the axis
    node's vanishing ring mass, its stiffness too small, and one axis particle got into the tip
    for a step (measured: 1 inside, energy error 4.9e-4; with the patch 0 inside, 7.1e-5). The
    elastoplastic body needs erosion here (without it an element of the tip inverts at 7 us and
    the run stops ``unstable``, with either weights)."""
    row = run_case({**FAST_HIGH, "projectile.model": model, "projectile.mesh_size": 0.002,
                    **extra})
    _check_high(row)


def test_high_velocity_cfl_04_no_particle_inside_fast():
    """3000 m/s, dx 3 mm, CFL 0.4, 15 us: clean (the largest CFL that is at 3-4 mm)."""
    row = run_case({**FAST_HIGH, "target.dx": 0.003, "numerics.cfl": 0.4})
    _check_high(row)


def test_high_velocity_cfl_08_no_particle_inside_fast():
    """3000 m/s, dx 3 mm, CFL 0.8 (the guarded maximum), 15 us: 0 inside. Before the contact
    travel limit (commit e2f6535) this case had 3 particle centres inside at one step."""
    row = run_case({**FAST_HIGH, "target.dx": 0.003, "numerics.cfl": 0.8})
    _check_high(row)


def test_high_velocity_3000_elastic_energy_fast():
    """3000 m/s, elastic, 1 mm mesh, 40 us: energy error < 3 % (measured 0.1 % with the
    contact travel limit on the body's mean speed; 10-14 % from 37 us when it used the ringing
    nodes' peak speed)."""
    row = run_case({**HIGH_WINDOW, "numerics.end_time": 4e-5, "impact.velocity": 3000.0,
                    "projectile.model": "elastic", "projectile.mesh_size": 0.001})
    _check_high(row)


#: the elastic map's first blow-up (docs/stability.md): 2000 m/s, 3 mm (wall particles), CFL 0.2,
#: elastic with the default 1 mm mesh, the map's target; before the step's growth limit
#: (coupling.simulation.DT_GROWTH) it went unstable at 8.7 us (energy error 11, the nose-tip node
#: at 10^5-10^6 m/s), with it: stable, energy error 3.6e-4 over 60 us
ELASTIC_JITTER = {"numerics.end_time": 1.5e-5, "target.thickness": 0.3, "target.radius": 0.08,
                  "target.grading": 1, "impact.velocity": 2000.0, "target.dx": 0.003,
                  "numerics.cfl": 0.2, "projectile.model": "elastic",
                  "projectile.mesh_size": 0.001}


def test_high_velocity_elastic_wall_small_cfl_fast():
    """2000 m/s, elastic, wall particles, CFL 0.2, 15 us: stable, 0 inside, energy < 1 %."""
    row = run_case(ELASTIC_JITTER)
    _check_high(row)
    assert row["energy_error"] < 0.01


def test_high_velocity_elastic_wall_small_cfl_without_growth_limit(monkeypatch):
    """The same case with the growth limit off. It went unstable at 8.7 us while the wall's
    mirror images (points across the axis near the tip) were bound to the tip segment, whose
    nodes the flank's forward push on them then pumped; bound to the surface beside them
    (coupling/wall.py) the case is stable without the limit too (measured: energy error 6.4e-5,
    0 inside; 8.9e-5 with the limit)."""
    from coupling import simulation

    monkeypatch.setattr(simulation, "DT_GROWTH", math.inf)
    row = run_case(ELASTIC_JITTER)
    _check_high(row)
    assert row["energy_error"] < 0.01


@pytest.mark.slow
def test_high_velocity_3000_elastic_wall_cfl_04_no_particle_inside():
    """3000 m/s, elastic, wall particles (2 mm), CFL 0.4, 60 us: no particle centre inside (a
    strict xfail while the wall's mirror images were bound to the tip segment: one inside for a
    step, energy 0.59 %; measured now 0 inside, energy error 1.4 %, docs/stability.md)."""
    row = run_case({**ELASTIC_JITTER, "numerics.end_time": 6e-5, "impact.velocity": 3000.0,
                    "target.dx": 0.002, "numerics.cfl": 0.4})
    _check_high(row)


def test_step_growth_limited_for_a_deformable_body_only():
    """``Simulation.stable_dt``: at most DT_GROWTH x the last step with an elastic body, no such
    cap with a rigid one."""
    from coupling.simulation import DT_GROWTH, Simulation

    for model in ("elastic", "rigid"):
        sim = Simulation(scene_for({**SMALL, "target.dx": 0.004, "projectile.model": model}))
        free = sim.stable_dt()
        sim.dt_last = 0.5 * free
        capped = sim.stable_dt()
        if model == "rigid":
            assert capped == free
        else:
            assert capped == pytest.approx(min(free, 0.5 * DT_GROWTH * free))


@pytest.mark.slow
@pytest.mark.parametrize("velocity, model, mesh_size", [
    (2000.0, "rigid", 0.002), (2000.0, "elastic", 0.001), (3000.0, "rigid", 0.002),
    (3000.0, "elastic", 0.001)])
def test_high_velocity_full(velocity, model, mesh_size):
    """2000 and 3000 m/s, 4 mm, 50 us, rigid and elastic (docs/stability.md)."""
    row = run_case({**HIGH_WINDOW, "impact.velocity": velocity, "projectile.model": model,
                    "projectile.mesh_size": mesh_size})
    _check_high(row)


@pytest.mark.slow
def test_high_velocity_2000_elastic_coarse_mesh():
    """2000 m/s, elastic, 2 mm mesh: no particle inside (the limit above starts above 2000)."""
    row = run_case({**HIGH_WINDOW, "impact.velocity": 2000.0, "projectile.model": "elastic"})
    _check_high(row)


# --------------------------------------------------------------------------------------------
# spacing: convergence of the early deceleration
# --------------------------------------------------------------------------------------------

def _spacing_rows(dxs, end_time, at_time):
    return [run_case({**SPACING_WINDOW, "numerics.end_time": end_time, "impact.velocity": 670.0,
                      "target.dx": dx}, at_time=at_time) for dx in dxs]


def _check_spacing(rows):
    """Every run clean; the velocity loss at ``at_time`` positive and, over the spacings with
    the wall particles (3 mm and finer; 4 mm is the penalty contact alone, another contact
    model), falling as dx shrinks. Returns the losses [m/s]."""
    for r in rows:
        assert r["status"] == "end_time", r["message"]
        assert r["max_inside_per_step"] == 0
        assert r["energy_error"] < ENERGY_LIMIT
    loss = [670.0 - r["velocity_at_m_s"] for r in rows]
    assert all(x > 0.0 for x in loss)
    wall = [x for x, r in zip(loss, rows) if r["wall"] == "particles"]
    assert len(wall) >= 2 and all(b < a for a, b in zip(wall, wall[1:])), loss
    return loss


#: regression pin: velocity loss [m/s] at 20 us of the 670 m/s shot at 4, 3, 2 mm, measured
#: 7.29, 7.56, 6.24 (17 Dec 2026, the free-slip wall image: penalty contact at 4 mm, wall
#: particles at 3 and 2 mm, the contact radius fixed by the initial spacing;
#: ``_spacing_rows((0.004, 0.003, 0.002), 2e-5, 2e-5)``; 6.90, 7.45, 6.18 with the radius that
#: followed the current spacing; 6.90, 5.90, 5.79 with the normal-only wall pair; 12.92, 11.42,
#: 8.67 with the earlier defaults)
SPACING_LOSS_PIN = (7.29, 7.56, 6.24)


def test_spacing_early_deceleration_regression_pin_fast():
    """4, 3, 2 mm, the first 20 us: this pins the measured losses to 3 % each (4 mm, the
    penalty contact alone, 7.29 m/s; the wall particles with the free-slip image since 17 Dec
    2026, 7.56 and 6.24 m/s at 3 and 2 mm; with the normal-only wall pair 5.90 and 5.79)."""
    rows = _spacing_rows((0.004, 0.003, 0.002), 2e-5, 2e-5)
    loss = _check_spacing(rows)
    for got, pin in zip(loss, SPACING_LOSS_PIN):
        assert got == pytest.approx(pin, rel=0.03), loss


@pytest.mark.slow
def test_spacing_early_deceleration_full():
    """4 mm to 0.5 mm, 40 us window, velocity at 30 us (docs/stability.md): monotone, and
    converging at the fine end: halving dx from 1 to 0.5 mm changes the loss less than from
    2 to 1 mm."""
    rows = _spacing_rows((0.004, 0.003, 0.002, 0.001, 0.0005), 4e-5, 3e-5)
    loss = _check_spacing(rows)
    assert abs(loss[4] - loss[3]) < abs(loss[3] - loss[2]), loss


# --------------------------------------------------------------------------------------------
# CFL
# --------------------------------------------------------------------------------------------

def _check_cfl(rows, tol_depth):
    ref = rows[0]
    for r in rows:
        _completed_cleanly(r)
        assert r["status"] != "unstable", r["message"]
        assert r["max_inside_per_step"] == 0
        assert r["energy_error"] < ENERGY_LIMIT
        assert r["depth_m"] == pytest.approx(ref["depth_m"], rel=tol_depth)


def test_cfl_range_fast():
    """CFL 0.1, 0.3 and the guarded maximum 0.8 over 100 us at 670 m/s, 4 mm, small target:
    clean, and the depths agree to 2 %."""
    rows = [run_case({**SMALL, "impact.velocity": 670.0, "target.dx": 0.004,
                      "numerics.end_time": 1e-4, "numerics.cfl": c}) for c in (0.1, 0.3, 0.8)]
    _check_cfl(rows, 0.02)


@pytest.mark.slow
def test_cfl_range_full():
    """Full 670 m/s shots at 3 mm (the coarsest spacing with wall particles), CFL 0.1 ... 0.8
    (docs/stability.md): depths within 5 % of CFL 0.1's (measured 0.3439 / 0.3463 / 0.3464 /
    0.3489 / 0.3545 m at 0.1 / 0.2 / 0.3 / 0.5 / 0.8). At 4 mm, the penalty contact alone (its
    stiffness follows dt^-2), the first shot checked after CFL 0.1's 0.420 m went to 0.442 m
    (+5.2 %): 4 mm is for smoke tests only."""
    rows = [run_case({"impact.velocity": 670.0, "target.dx": 0.003, "numerics.cfl": c})
            for c in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)]
    _check_cfl(rows, 0.05)


# --------------------------------------------------------------------------------------------
# perforation
# --------------------------------------------------------------------------------------------

def _check_perforation(row, sc, semi_depth):
    assert row["status"] == "perforated", row["message"]
    v0 = row["velocity_m_s"]
    vr = row["residual_velocity_m_s"]
    assert 0.0 < vr < v0
    h = sc.target.thickness
    est = tunnel_velocity(sc, v0, h, fitted_strength_scale(sc, v0, semi_depth))
    # the estimate keeps the semi-infinite resistance to the rear face (no rear cone):
    # a lower bound within 25 % of v0
    assert est - 0.05 * v0 <= vr <= min(v0, est + 0.25 * v0), (vr, est)


#: regression pin: this code's semi-infinite depth of the 670 m/s shot at 4 mm, CFL 0.3 [m],
#: measured 0.4103 (24 Dec 2026, the automatic target of radius 2 P with a fine core of 12 d;
#: ``penetrate run forrestal --dx 0.004``; test_perforation_full recomputes it); 0.4091 with
#: radius P and the 2 d core (17 Dec 2026, the numerics issue's defaults, penalty contact at
#: 4 mm with the contact radius fixed by the initial spacing), 0.4333 with the radius that
#: followed the current spacing, 0.2599 with the earlier defaults
SEMI_INFINITE_4MM_PIN = 0.4103


def test_perforation_thin_slab_regression_pin_fast():
    """670 m/s through a 40 mm slab at 4 mm: perforated, residual velocity against the
    tunnel-decay estimate fitted to the pinned semi-infinite depth."""
    values = {**PERFORATION, "target.thickness": 0.04, "target.radius": 0.05}
    row = run_case(values)
    _check_perforation(row, scene_for(values), SEMI_INFINITE_4MM_PIN)


@pytest.mark.slow
def test_perforation_full(tmp_path):
    """The 0.1 m slab with frames (docs/stability.md), its semi-infinite twin, the render."""
    from coupling.render import render_run

    row = run_case({**PERFORATION, "output.frames": 10}, out_dir=tmp_path / "run")
    semi = run_case({"impact.velocity": 670.0, "target.dx": 0.004})
    _check_perforation(row, scene_for(PERFORATION), semi["depth_m"])
    png = render_run(tmp_path / "run", field="damage", frame=-1, out_png=tmp_path / "exit.png")
    if png is not None:
        assert png.stat().st_size > 1000


# --------------------------------------------------------------------------------------------
# the stability-map script
# --------------------------------------------------------------------------------------------

def test_stability_map_smoke(capsys):
    """``examples/stability_map.py --smoke`` runs, prints its table and classifies both cases."""
    assert main(["--smoke"]) == 0
    out = capsys.readouterr().out
    assert "| 670 | 4 | 0.3 |" in out and "| 670 | 4 | 0.8 |" in out
    assert out.count("stable") >= 2
