"""Wall particles of the projectile (coupling.wall, sph.wall; ``numerics.wall = "particles"``).

What the wall must guarantee, whatever its accuracy: the particles sit inside the body at the
layer depths with the areas of their layers; their forces reach the body's nodes with the sums
unchanged; the coupled run conserves axial momentum per step to round-off and keeps particle
centres out of the body; and the default (penalty) path is untouched by the wall's code.
"""

import math

import numpy as np
import pytest

from coupling import load_scene
from coupling.contact import inside_body
from coupling.simulation import Simulation
from coupling.wall import LAYERS, BodyWall
from fem import make_body
from meshes import forrestal_1996, mesh_projectile


@pytest.fixture(scope="module")
def surface():
    body = make_body("rigid", mesh_projectile(forrestal_1996(), size=1e-3), mass=0.064)
    body.place(z_tip=0.0, velocity=670.0)
    return body.surface()


def test_wall_particles_lie_inside_at_their_depths(surface):
    dx = 2e-3
    w = BodyWall(surface, dx)
    x, v, n = w.kinematics(surface)
    assert len(w) > 50
    assert np.all(inside_body(x, surface))
    assert np.all(x[:, 0] > 0.0)
    assert set(np.round(w.depth / dx, 6)) <= set(LAYERS)
    # every particle at (about) its depth below the surface: the closest surface point is
    # the attachment point, within the polyline's kinks (1 mm mesh)
    segs = surface.segments
    xa, xb = surface.x[segs[:, 0]], surface.x[segs[:, 1]]
    from coupling.wall import _distance_to_surface

    d = _distance_to_surface(x, xa, xb)
    own = ~w.flip        # the mirror images of points across the axis (pointed tip) excepted
    assert 0 < np.count_nonzero(w.flip) < 10
    assert np.all(d[own] >= 0.7 * w.depth[own] - 1e-12)
    assert np.all(d[own] <= w.depth[own] * (1 + 1e-9))
    assert np.all(x[w.flip, 1] > -0.04)          # only near the nose tip
    np.testing.assert_allclose(np.hypot(n[:, 0], n[:, 1]), 1.0, rtol=1e-12)
    np.testing.assert_allclose(v, np.tile([0.0, 670.0], (len(w), 1)), rtol=1e-12)


def test_mirror_images_are_bound_to_the_surface_beside_them(surface):
    """A wall point that fell across the axis (kept as its mirror image) is bound to the surface
    point closest to where it sits, so its force goes to the nodes beside it, not to its own
    segment at the tip (which pulled a deformable nose tip forward); the binding moves
    it with the surface (a translation moves it and keeps its normal)."""
    from coupling.wall import _distance_to_surface

    dx = 3e-3                         # the third layer (7.5 mm) crosses the axis along the shank
    w = BodyWall(surface, dx)
    x, _, n = w.kinematics(surface)
    f = w.flip
    assert np.count_nonzero(f) > 0
    xa, xb = surface.x[w.a], surface.x[w.b]
    c = (1.0 - w.t)[:, None] * xa + w.t[:, None] * xb
    segs = surface.segments
    d_min = _distance_to_surface(x[f], surface.x[segs[:, 0]], surface.x[segs[:, 1]])
    np.testing.assert_allclose(np.hypot(*(x[f] - c[f]).T), d_min, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(np.hypot(n[:, 0], n[:, 1]), 1.0, rtol=1e-12)
    x2, _, n2 = w.kinematics(surface._replace(x=surface.x + np.array([0.0, 0.01])))
    np.testing.assert_allclose(x2 - x, np.tile([0.0, 0.01], (len(w), 1)), atol=1e-15)
    np.testing.assert_allclose(n2, n, atol=1e-15)


def test_first_layer_area_is_the_shank_strip(surface):
    """Along the straight shank the first layer's area per unit length is dx (a strip one
    spacing deep); the areas are dx times the spacing along the layer."""
    dx = 1.5e-3
    w = BodyWall(surface, dx)
    x, _, _ = w.kinematics(surface)
    r_shank = forrestal_1996().diameter / 2
    first = (w.depth == LAYERS[0] * dx) & (np.abs(x[:, 0] - (r_shank - 0.5 * dx)) < 1e-9)
    z = np.sort(x[first, 1])
    assert len(z) > 10
    assert w.area[first].sum() == pytest.approx(dx * (z[-1] - z[0] + np.median(np.diff(z))),
                                                rel=0.02)


@pytest.mark.parametrize("density", [2, 4])
def test_wall_density_divides_the_spacing_along_the_surface_not_the_area(surface, density):
    """``numerics.wall_density = m``: along the shank the first layer's particles are dx / m
    apart at the same depth and its area per unit length is still dx (the same strip); the
    first layer's and the whole wall's areas are the density-1 ones within 2 % (measured
    0.2-1.6 % on this 30.5 mm rod at 2 mm); density 1 is the default layout to the bit."""
    dx = 2e-3
    base = BodyWall(surface, dx)
    np.testing.assert_array_equal(BodyWall(surface, dx, density=1).area, base.area)
    w = BodyWall(surface, dx, density=density)
    x, _, _ = w.kinematics(surface)
    assert set(np.round(w.depth / dx, 6)) <= set(LAYERS)
    r_shank = forrestal_1996().diameter / 2
    first = (w.depth == LAYERS[0] * dx) & (np.abs(x[:, 0] - (r_shank - 0.5 * dx)) < 1e-9)
    z = np.sort(x[first, 1])
    assert np.median(np.diff(z)) == pytest.approx(dx / density, rel=0.02)
    assert w.area[first].sum() == pytest.approx(dx * (z[-1] - z[0] + np.median(np.diff(z))),
                                                rel=0.02)
    own_b = (base.depth == LAYERS[0] * dx) & ~base.flip
    own_w = (w.depth == LAYERS[0] * dx) & ~w.flip
    assert w.area[own_w].sum() == pytest.approx(base.area[own_b].sum(), rel=0.02)
    # the deeper layers end near the tip at other points (a sampling of the ends), the whole
    # wall's area stays
    assert w.area.sum() == pytest.approx(base.area.sum(), rel=0.02)
    with pytest.raises(ValueError, match="density"):
        BodyWall(surface, dx, density=0)


def test_nodal_forces_keep_the_sums(surface):
    w = BodyWall(surface, 2e-3)
    rng = np.random.default_rng(3)
    f = rng.normal(size=(len(w), 2))
    out = w.nodal_forces(f, len(surface.x))
    np.testing.assert_allclose(out.sum(axis=0), f.sum(axis=0), rtol=1e-12, atol=1e-12)


def test_patch_weights_are_the_consistent_ring_load(surface):
    """spread=True (a deformable body): each wall particle's force goes to the nodes of the
    patch of surface it stands for with the weights int N_a r ds / int r ds, and the particle
    moves with the same mean of the nodal velocities, so the sums are kept, the power of the
    nodal forces is the power of the wall forces, and the nose-tip nodes between the axis and
    the first attachment point (a 1 mm mesh under 3 mm particles) are loaded."""
    dx = 3e-3
    w = BodyWall(surface, dx, spread=True)
    point = BodyWall(surface, dx)
    n = len(surface.x)
    rng = np.random.default_rng(5)
    f = rng.normal(size=(len(w), 2))
    out = w.nodal_forces(f, n)
    np.testing.assert_allclose(out.sum(axis=0), f.sum(axis=0), rtol=1e-12, atol=1e-12)
    P = w._patch.toarray()
    np.testing.assert_allclose(P.sum(axis=1), 1.0, rtol=1e-12)
    assert np.all(P >= 0.0)
    v = rng.normal(size=(n, 2))
    _, v_wall, _ = w.kinematics(surface._replace(v=v))
    assert float(np.sum(out * v)) == pytest.approx(float(np.sum(f * v_wall)), rel=1e-12)
    # the positions stay those of the attachment points (only forces and velocities spread)
    x_pos, _, _ = w.kinematics(surface)
    np.testing.assert_allclose(x_pos, point.kinematics(surface)[0], rtol=0, atol=0)
    tip = int(np.argmax(surface.x[:, 1]))
    assert surface.x[tip, 0] == 0.0
    loaded_point = np.flatnonzero(np.abs(point.nodal_forces(np.ones((len(point), 2)), n)[:, 1]) > 0)
    loaded_patch = np.flatnonzero(np.abs(out[:, 1]) > 0)
    near_tip = np.flatnonzero(np.hypot(*(surface.x - surface.x[tip]).T) < 0.5 * 1.5e-3)
    assert not set(near_tip) & set(loaded_point)     # point weights leave the tip unloaded
    assert set(near_tip) <= set(loaded_patch)
    # the weights follow the radius: the axis node's share is small, as its ring mass is
    first = np.flatnonzero(P[:, tip] > 0)
    assert first.size > 0 and np.all(P[first, tip] < 0.2)


def test_a_translated_patch_wall_moves_with_the_surface(surface):
    w = BodyWall(surface, 3e-3, spread=True)
    v = np.tile([0.0, 670.0], (len(surface.x), 1))
    _, v_wall, _ = w.kinematics(surface._replace(v=v))
    np.testing.assert_allclose(v_wall, np.tile([0.0, 670.0], (len(w), 1)), rtol=1e-12)


DX = 0.004


def _short_scene(**values):
    s = load_scene("forrestal").with_dx(DX).with_end_time(4e-5)
    return s.with_values({"target.thickness": 0.1, "target.radius": 0.06,
                          "target.grading": 1, **values})


def test_wall_run_conserves_momentum_and_keeps_particles_out():
    """40 us at 670 m/s, 2 mm (the spacing at which ``wall = "auto"`` places wall particles)."""
    sim = Simulation(_short_scene(**{"numerics.wall": "particles", "target.dx": 0.002}).resolved())
    assert sim.wall is not None and len(sim.wall) > 0
    # the axial impulse [N s] each path gives the target: wall particles and penalty backstop
    impulse = {"wall": 0.0, "penalty": 0.0}
    step = sim.step

    def tracked_step():
        step()
        impulse["wall"] += sim.dt_last * float(sim.target.wall_forces()[:, 1].sum())
        impulse["penalty"] += sim.dt_last * float(sim.last_contact.f_particles[:, 1].sum())

    sim.step = tracked_step
    for frame in sim.frames(every=10_000):
        pass
    s = sim.summary()
    assert s["status"] == "end_time", s["message"]
    assert s["max_step_momentum_error"] < 1e-12
    assert s["particles_inside_projectile"] == 0
    assert s["max_particles_inside_per_step"] == 0
    # the projectile has been decelerated by both paths, and by nothing else: the wall pushes
    # the target along +z and the target the wall back (wall_forces are the target's forces
    # on the wall particles); over the whole 2 mm shot the wall particles take 74 % of the
    # impulse (README, Accuracy), the penalty backstop the rest
    assert s["final_velocity_m_s"] < 670.0 - 1.0
    assert -impulse["wall"] > 0.0 and impulse["penalty"] > 0.0, impulse
    loss = sim.body.total_mass * (670.0 - s["final_velocity_m_s"])
    assert impulse["penalty"] - impulse["wall"] == pytest.approx(loss, rel=1e-6), impulse
    # the mirror wall books no energy of its own: kinetic + internal energy of both sides is
    # conserved up to the penalty backstop's booked work and the leapfrog's O(dt^2) drift
    # (the penalty path drifts by 1e-3 over whole shots)
    assert s["energy_error"] < 5e-3
    rec = sim.record()
    assert math.isfinite(rec["wall_work_j"])
    # the history books the same two impulses, as the body receives them (against its motion)
    assert rec["contact_impulse_n_s"] == pytest.approx(impulse["penalty"], rel=1e-9)
    assert rec["wall_particle_impulse_n_s"] == pytest.approx(-impulse["wall"], rel=1e-9)
    assert (rec["contact_impulse_n_s"] + rec["wall_particle_impulse_n_s"]
            == pytest.approx(loss, rel=1e-6))


def test_penalty_path_has_no_wall_rows():
    sim = Simulation(_short_scene().resolved())
    assert sim.wall is None and sim.target.n_wall == 0


def test_a_collapsed_time_step_ends_the_run_unstable(monkeypatch):
    """A body whose stable step becomes 0 (an inverted elastoplastic element without erosion)
    ends the run ``unstable`` with the reason, before any force is computed with dt = 0."""
    sim = Simulation(_short_scene().resolved())
    monkeypatch.setattr(sim.body, "stable_dt", lambda: 0.0)
    frames = list(sim.frames(every=1000))
    assert frames[-1].status == "unstable"
    assert "time step collapsed" in frames[-1].message
    assert sim.n_steps == 0


def test_an_elastoplastic_nose_under_the_wall_is_not_drawn_into_a_needle():
    """1126 m/s at 3 mm with the scene's 1 mm mesh (finer than the particles), the first 86 us.
    With point weights the first millimetre of the nose carried no load (no attachment point
    lies between the axis and 1.5 mm along the surface) and was drawn forward while the nose
    behind it blunted: the tip 3.1 mm ahead of its place relative to the centre of mass at
    86 us, 27 mm at the end of the shot (peak plastic strain 137). A nose pushed into a target
    can blunt but not grow, so the tip must stay at or behind its undeformed place (blunting
    >= 0); the patch weights give +1.6 mm at 86 us (peak plastic strain 0.64)."""
    scene = load_scene("forrestal").with_values({
        "impact.velocity": 1126.0, "target.dx": 0.003, "projectile.model": "elastoplastic",
        "numerics.end_time": 8.6e-5, "output.frames": 0, "numerics.threads": 1})
    sim = Simulation(scene.resolved())
    assert sim.wall is not None and sim.wall.spread
    frames = list(sim.frames(every=10**9))
    s = sim.summary()
    assert frames[-1].status == "end_time", frames[-1].message
    assert s["projectile_blunting_m"] >= 0.0
    assert sim.max_particles_inside == 0
