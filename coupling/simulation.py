"""The coupled penetration run: SPH target + FE projectile + contact, one time step for both.

One step (docs/design.md):

    dt = min(target.stable_dt(), body.stable_dt(), contact.stable_dt(surface, dx_min))
    target.compute_rates()                        # neighbours, strain rates, stress divergence
    contact forces from the current positions     # equal and opposite
    target.add_forces(f_particles); body.advance(f_nodes, dt); target.advance(dt)

Both sides integrate explicitly with velocities half a step behind positions, with the same dt,
so the contact impulses cancel exactly and the axial momentum of projectile plus target is
conserved to round-off (a fixed rear face is the only external support).

:class:`Simulation` is the time loop as a generator of :class:`Frame` (``frames(every=N)``) that
output, progress bars and rendering consume; :func:`run_scene` is ``penetrate run``: it writes the
run directory (scene.toml, history.csv, summary.json, frames/, checkpoints, final.png);
:func:`simulate` is the Python API for research scripts.
"""

from __future__ import annotations

import logging
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from sph.errors import UnstableError

from .contact import Contact, ContactParams, inside_body
from .output import read_history  # noqa: F401  (part of this module's API: simulate's history)
from .sizing import semi_infinite_thickness
from .units import mm, ms

log = logging.getLogger(__name__)

#: statuses a run can end with
STATUSES = ("stopped", "rebounded", "perforated", "end_time", "unstable", "interrupted")

#: a time step below this fraction of the first step is a collapse (status ``unstable``)
DT_COLLAPSE = 1e-3

#: the projectile is at rest (status ``stopped``) once its velocity is below this fraction of
#: the striking velocity: a projectile at rest in the target can creep on at a few tenths of a
#: percent of v0 (measured: 0.1-0.2 m/s over 3 ms of simulated time at 60 m/s, 3 mm, with the
#: wall particles), and the depth it would still gain from 0.5 % of v0 is of order 2.5e-5 of
#: the whole path (v^2 / 2a against v0^2 / 2a). The velocity is taken relative to the
#: target's centre of mass: a small unsupported target recoils (60 m/s into the 4 kg target of
#: tests/coupling/test_simulation.py leaves both moving at about 0.6-0.9 m/s, the projectile
#: coasting in its crater with no contact force) [-]
REST_FRACTION = 0.005

#: with a deformable body the step may grow by at most this factor from one step to the next.
#: The body's central-difference update (fem.kernels.leapfrog_step: v += dt a, u += dt v) is
#: symplectic only at a constant step; where the SPH limit dips below the FE limit from step to
#: step (particles at 2000-3000 m/s beside the nose), the jittering step pumped the light
#: nose-tip nodes (5e-7 kg on the axis) to 10^5-10^6 m/s within 8 us and the run went unstable or
#: let particles in (docs/stability.md, the elastic map). Falls stay immediate; a rigid body has
#: no such mode and is not limited.
DT_GROWTH = 1.02

#: the projectile has left the slab (status ``perforated``) once its tail is this many projectile
#: diameters past the rear face ``z = thickness`` ...
EXIT_MARGIN = 1.0
#: ... and no particle has touched it (zero contact and wall force on every surface node) for the
#: time it takes to fly this many diameters at its current velocity
EXIT_QUIET = 1.0


@dataclass
class Frame:
    """What the loop hands to its consumers after a step.

    step: steps done; time: simulated time [s]; status: None while running, else one of
    :data:`STATUSES`; message: why it stopped; sim: the :class:`Simulation` (read-only use: its
    arrays are live). ``record`` is the history row (dict, SI), computed on first use.
    """

    step: int
    time: float
    status: str | None
    message: str
    sim: "Simulation"
    _record: dict[str, float] | None = field(default=None, repr=False)

    @property
    def record(self) -> dict[str, float]:
        if self._record is None:
            self._record = self.sim.record()
        return self._record


def _set_threads(threads: int) -> int:
    """Set numba's thread count (0 = all cores); returns the count in use."""
    import numba

    n = numba.config.NUMBA_NUM_THREADS if threads in (0, None) else int(threads)
    n = max(1, min(n, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(n)
    return n


class Simulation:
    """A coupled run built from a resolved scene (``coupling.scene.Scene``).

    Attributes: scene (resolved), body (``fem.Body``), target (``sph.Target``, or a
    ``coupling.rigid_wall.RigidWall``), contact (:class:`Contact`, or the wall's), t [s],
    n_steps, status, message, and the run's energy and momentum references.
    """

    def __init__(self, scene) -> None:
        if not scene.is_resolved():
            scene = scene.resolved()
        self.scene = scene
        self.threads = _set_threads(scene.numerics.threads)
        self.body = self._build_body(scene)
        self.wall = None
        if scene.numerics.wall == "particles" and scene.projectile.erosion_strain > 0.0:
            from .errors import SceneError

            raise SceneError("numerics.wall = 'particles' with projectile.erosion_strain = "
                             f"{scene.projectile.erosion_strain:g} is not supported: the wall "
                             "particles follow a fixed surface (use wall = 'penalty' with "
                             "erosion, or erosion_strain = 0)")
        if scene.numerics.wall == "particles":
            from .wall import BodyWall

            self.wall = BodyWall(self.body.surface(), dx=float(scene.target.dx),
                                 spread=not self.body.rigid,
                                 density=scene.numerics.wall_density)
        wall = None
        if self.wall is not None:
            wall = (*self.wall.kinematics(self.body.surface()), self.wall.area, self.wall.dx)
        self.target = self._build_target(scene, wall=wall)
        n = scene.numerics
        self.contact = Contact(ContactParams(kappa=n.contact_stiffness, zeta=n.contact_damping,
                                             friction=n.friction,
                                             thickness=n.contact_thickness,
                                             v_reg=n.friction_v_reg))
        if scene.target.model == "rigid_wall":      # the wall is its own contact
            self.contact = self.target.attach(self.body, friction=n.friction)
        self.v0 = float(scene.impact.velocity)
        self.dx_min = float(np.min(self.target.state.dx0, initial=np.inf))  # finest spacing [m]
        self.target_mass = float(np.sum(self.target.state.m))   # ring total [kg] (0: a wall)
        self.t = 0.0
        self.n_steps = 0
        self.status: str | None = None
        self.message = ""
        self.dt_first: float | None = None
        self.dt_last = 0.0
        self.max_depth = -math.inf
        self.last_contact = None
        self.f_contact_z = 0.0
        self.t_touched = 0.0     # the last time a contact or wall force acted on the body [s]
        self.contact_work = 0.0  # work of the contact forces on both sides [J]
        self.wall_work = 0.0     # work of the wall particles' forces on both sides [J]
        # axial impulse on the body against its motion (-sum dt f_z, z into the target) [N s]:
        # of the contact (the penalty backstop, or a rigid wall) and of the wall particles
        self.contact_impulse = 0.0
        self.wall_particle_impulse = 0.0
        self.e0 = self.total_energy()
        self.p0 = self.momentum_z()
        self.max_step_momentum_error = 0.0
        self.max_particles_inside = 0  # most particle centres inside the body at any step
        self.wall_time = 0.0

    # -- construction ---------------------------------------------------------------------------
    @staticmethod
    def _build_body(scene):
        from fem import make_body
        from meshes import mesh_projectile

        p = scene.projectile
        mesh = mesh_projectile(p.ogive_params(), size=p.mesh_size, order=p.mesh_order)
        body = make_body(p.model, mesh, density=p.density, mass=p.mass, E=p.E, nu=p.nu,
                         damping=p.damping, material=p.steel, thermal=p.thermal,
                         erosion_strain=p.erosion_strain)
        body.place(z_tip=-scene.impact.standoff, velocity=float(scene.impact.velocity))
        return body

    def _place_wall(self, surface) -> None:
        """Move the wall particles with the body's current surface (coupling.wall)."""
        self.target.set_wall(*self.wall.kinematics(surface))

    @staticmethod
    def _build_target(scene, wall=None):
        from sph import lattice
        from sph.particles import Particles
        from sph.target import Boundary, SPHNumerics, Target

        t = scene.target
        if t.model == "rigid_wall":
            from .rigid_wall import RigidWall

            return RigidWall(z_wall=0.0)
        material = t.material_params()
        if int(t.grading) <= 1:
            lat = lattice.uniform(t.radius, t.thickness, t.dx)
        else:
            lat = lattice.graded(t.radius, t.thickness, t.dx, t.core_radius, t.core_depth,
                                 levels=int(t.grading), band=int(t.grading_band))
        parts = Particles.from_lattice(lat, material, "axisymmetric")
        n = scene.numerics
        numerics = SPHNumerics(cfl=n.cfl, c_l=n.c_l, c_q=n.c_q, eps=n.eps,
                               tensile_instability=n.tensile_instability,
                               viscosity_switch=n.viscosity_switch, alpha_min=n.alpha_min,
                               alpha_decay=n.alpha_decay, alpha_kappa=n.alpha_kappa,
                               alpha_floor=n.alpha_floor,
                               wall_viscosity=n.wall_viscosity, smoothing=n.smoothing,
                               wall_stress=n.wall_stress)
        return Target(parts, material, numerics=numerics,
                      boundary=Boundary(outer=t.outer, rear=t.rear, radius=float(t.radius)),
                      geometry="axisymmetric", wall=wall)

    # -- diagnostics ----------------------------------------------------------------------------
    def momentum_z(self) -> float:
        """Axial momentum of projectile plus target [kg m/s] (ring totals)."""
        return float(self.body.axial_momentum() + self.target.momentum()[1])

    def total_energy(self) -> float:
        """Kinetic + internal energy of both sides plus the energy taken by the contact [J].

        The target's internal energy sum(m e) includes the plastic and viscous heating; the
        contact's share is minus the work its forces did on the relative motion (stored in the
        penalty springs or dissipated by their damping).
        """
        return float(self.body.kinetic_energy() + self.body.internal_energy()
                     + self.target.kinetic_energy() + self.target.internal_energy()
                     - self.contact_work)

    def nose(self) -> tuple[float, float]:
        """Nose-tip depth below the struck face [m] and the projectile's axial velocity [m/s]
        (centre-of-mass velocity, which is the rigid body's velocity)."""
        x, _ = self.body.nose_tip()
        _, v = self.body.centre_of_mass()
        return float(x[1]), float(v[1])

    def record(self) -> dict[str, float]:
        """The history row at the current step (SI). ``contact_impulse_n_s`` and
        ``wall_particle_impulse_n_s`` are the axial impulses on the body against its motion
        since the start [N s], of the contact (the penalty backstop, or a rigid wall) and of
        the wall particles (0 without them); their sum is the body's loss of momentum."""
        depth, vel = self.nose()
        m = self.body.total_mass
        ke_b, ie_b = self.body.kinetic_energy(), self.body.internal_energy()
        ke_t, ie_t = self.target.kinetic_energy(), self.target.internal_energy()
        e = ke_b + ie_b + ke_t + ie_t - self.contact_work
        c = self.last_contact
        return {
            "time_s": self.t,
            "step": self.n_steps,
            "dt_s": self.dt_last,
            "nose_depth_m": depth,
            "velocity_m_s": vel,
            "deceleration_m_s2": -self.f_contact_z / m,
            "contact_force_n": -self.f_contact_z,
            "kinetic_energy_j": ke_b + ke_t,
            "internal_energy_j": ie_b + ie_t,
            "projectile_kinetic_energy_j": ke_b,
            "projectile_strain_energy_j": ie_b,
            "target_kinetic_energy_j": ke_t,
            "target_internal_energy_j": ie_t,
            "plastic_work_j": self.target.plastic_work(),
            "viscous_work_j": self.target.viscous_work(),
            "contact_energy_j": -self.contact_work,
            "wall_work_j": self.wall_work,
            "contact_impulse_n_s": self.contact_impulse,
            "wall_particle_impulse_n_s": self.wall_particle_impulse,
            "energy_error": abs(e - self.e0) / self.e0,
            "momentum_error": abs(self.momentum_z() - self.p0) / abs(self.p0),
            "contact_particles": 0 if c is None else c.n_active,
            "particles_inside": 0 if c is None else c.n_inside,
        }

    # -- the step -------------------------------------------------------------------------------
    def stable_dt(self) -> float:
        """The step both sides take: the smallest of the SPH, FE and contact limits [s], and,
        with a deformable body, at most :data:`DT_GROWTH` times the last step."""
        dt = min(self.target.stable_dt(), self.body.stable_dt(),
                 self.contact.stable_dt(self.body.surface(), self.dx_min))
        if not self.body.rigid and self.dt_last > 0.0:
            dt = min(dt, DT_GROWTH * self.dt_last)
        return float(dt)

    def step(self) -> None:
        """One coupled step (order: neighbours and SPH rates, contact, both sides advance)."""
        dt = self.stable_dt()
        if not (dt > 0.0 and math.isfinite(dt)):
            why = ("an element of the projectile inverted (erosion is off)"
                   if getattr(self.body, "inverted", False) else "no stable step")
            raise UnstableError(f"the time step collapsed to {dt!r} s: {why}")
        if self.dt_first is None:
            self.dt_first = dt
        p_before = self.momentum_z()
        surface = self.body.surface()
        if self.wall is not None:
            self._place_wall(surface)
        self.target.compute_rates()
        s = self.target.state
        rigid_mass = self.body.total_mass if self.body.rigid else 0.0
        c = self.contact.forces(s.x, s.v, s.m, s.dx0, surface, dt, rigid_mass,
                                spread=not self.body.rigid)
        # the work of the contact forces over the step uses each side's mean velocity
        # (v_old + v_new) / 2, the increment of the leapfrog's kinetic energy
        act = np.flatnonzero(np.any(c.f_particles != 0.0, axis=1))
        vp_old = s.v[act].copy()
        vs_old = surface.v.copy()
        f_nodes = c.f_nodes
        if self.wall is not None:
            f_wall = self.wall.nodal_forces(self.target.wall_forces(), len(surface.x))
            f_nodes = f_nodes + f_wall
            p_wall_old = self.target.wall_power()
        self.target.add_forces(c.f_particles)
        self.body.advance(f_nodes, dt)
        if self.wall is not None:
            self._place_wall(self.body.surface())
        self.target.advance(dt)
        vs_new = self.body.surface().v
        if vs_new.shape == vs_old.shape:
            body_work = 0.5 * dt * float(np.sum(c.f_nodes * (vs_old + vs_new)))
        else:   # an eroding body changed its surface in the step: it books the work itself
            body_work = float(self.body.last_force_work)
        self.contact_work += (0.5 * dt * float(np.sum(c.f_particles[act] * (vp_old + s.v[act])))
                              + body_work)
        if self.wall is not None:
            self.wall_work += 0.5 * dt * (p_wall_old + self.target.wall_power()
                                          + float(np.sum(f_wall * (vs_old + vs_new))))
        self.contact_impulse -= dt * float(c.f_nodes[:, 1].sum())
        if self.wall is not None:
            self.wall_particle_impulse -= dt * float(f_wall[:, 1].sum())
        self.last_contact = c
        self.max_particles_inside = max(self.max_particles_inside, c.n_inside)
        self.f_contact_z = float(f_nodes[:, 1].sum())
        self.t += dt
        if np.any(f_nodes != 0.0):
            self.t_touched = self.t
        self.dt_last = dt
        self.n_steps += 1
        if self.scene.target.rear == "free":
            err = abs(self.momentum_z() - p_before) / abs(self.p0)
            self.max_step_momentum_error = max(self.max_step_momentum_error, err)

    def check(self) -> tuple[str | None, str]:
        """Stop criteria after a step: (status or None, message)."""
        msg = self.target.check_finite()
        if msg:
            return "unstable", f"target: {msg}"
        for name, arr in (("position", self.body.surface().x), ("velocity", self.body.surface().v)):
            bad = ~np.isfinite(arr).all(axis=1)
            if bad.any():
                a = int(np.flatnonzero(bad)[0])
                return "unstable", f"projectile: surface node {a} has a non-finite {name}"
        t = self.scene.target
        x = self.target.state.x
        span = 4.0 * max(t.radius, t.thickness)
        out = (x[:, 0] > t.radius + span) | (x[:, 1] < -span) | (x[:, 1] > t.thickness + span)
        if out.any():
            i = int(np.flatnonzero(out)[0])
            return "unstable", (f"particle {i} left all bounds at (r, z) = ({x[i, 0]:.4g}, "
                                f"{x[i, 1]:.4g}) m with velocity ({self.target.state.v[i, 0]:.4g}, "
                                f"{self.target.state.v[i, 1]:.4g}) m/s")
        if self.dt_first and self.dt_last < DT_COLLAPSE * self.dt_first:
            return "unstable", (f"time step collapsed to {self.dt_last:.3g} s "
                                f"(< {DT_COLLAPSE:g} x the first step {self.dt_first:.3g} s)")
        if self.scene.target.model == "rigid_wall":    # its own stop (coupling/rigid_wall.py)
            return self.target.check(self.body, self.t, self.scene.numerics.end_time)
        depth, vel = self.nose()
        self.max_depth = max(self.max_depth, depth)
        if vel > 0.0 and self.has_left():
            tail = depth - self.scene.projectile.length
            return "perforated", (f"the projectile left the slab at {vel:.1f} m/s (tail "
                                  f"{(tail - t.thickness) / mm:.1f} mm past the rear face, "
                                  f"untouched for {(self.t - self.t_touched) * 1e6:.0f} us)")
        vel -= float(self.target.momentum()[1]) / self.target_mass     # relative to the target
        if vel <= REST_FRACTION * self.v0:
            if vel < -0.05 * self.v0 or depth < 0.0:
                return "rebounded", f"the projectile rebounded at {vel:.1f} m/s"
            return "stopped", f"the projectile came to rest at a depth of {self.max_depth / mm:.1f} mm"
        if self.t >= self.scene.numerics.end_time:
            behind = ""
            if depth - self.scene.projectile.length > t.thickness:
                behind = (f" with the tail past the rear face, last touched "
                          f"{(self.t - self.t_touched) * 1e6:.0f} us before")
            return "end_time", (f"end time {self.scene.numerics.end_time / ms:.3g} ms reached at "
                                f"{vel:.1f} m/s{behind}")
        return None, ""

    def has_left(self) -> bool:
        """True once the projectile has left the target: its tail (nose tip minus the length)
        is more than :data:`EXIT_MARGIN` diameters past the rear face ``z = thickness`` and no
        contact or wall force has acted on it for the time it takes to fly :data:`EXIT_QUIET`
        diameters at its current axial velocity (which must be > 0). Fragments that fly with
        the projectile keep touching it now and then: while they do, it has not left, and its
        velocity is still being changed by them."""
        depth, vel = self.nose()
        d = self.scene.projectile.diameter
        tail = depth - self.scene.projectile.length
        if vel <= 0.0 or tail <= self.scene.target.thickness + EXIT_MARGIN * d:
            return False
        return self.t - self.t_touched >= EXIT_QUIET * d / vel

    def frames(self, every: int = 1) -> Iterator[Frame]:
        """Run to a stop criterion, yielding a :class:`Frame` every ``every`` steps and at the end."""
        every = max(1, int(every))
        while self.status is None:
            t0 = _time.perf_counter()
            try:
                self.step()
            except UnstableError as exc:
                self.wall_time += _time.perf_counter() - t0
                self.status, self.message = "unstable", str(exc)
                yield Frame(self.n_steps, self.t, self.status, self.message, self)
                return
            status, message = self.check()
            self.wall_time += _time.perf_counter() - t0
            if status is not None:
                self.status, self.message = status, message
            if status is not None or self.n_steps % every == 0:
                yield Frame(self.n_steps, self.t, self.status, self.message, self)

    # -- results --------------------------------------------------------------------------------
    def fine_depth(self) -> float | None:
        """Depth [m] to which the target has its finest particles: ``core_depth`` of a graded
        target, its thickness if uniform; None for a rigid-wall target."""
        t = self.scene.target
        if t.model == "rigid_wall":
            return None
        return float(t.core_depth) if int(t.grading) > 1 else float(t.thickness)

    def past_fine_core(self) -> str:
        """A warning [text] when the nose went deeper than the finest particles of a target
        that it did not perforate ('' otherwise): the depth was then made in coarser particles
        and near the rear face, sized from Forrestal's depth P (coupling/sizing.py), so it is
        not this target's answer. A slab (thinner than the semi-infinite rule 1.6 P + 2 l_n) with
        fine particles through its thickness gets none: a nose past its rear face is a result."""
        fine = self.fine_depth()
        depth = max(self.max_depth, self.nose()[0])
        if fine is None or self.status == "perforated" or depth <= fine:
            return ""
        t = self.scene.target
        slab = t.thickness < semi_infinite_thickness(self.scene.reference_depth(),
                                                      self.scene.projectile.nose_length())
        if slab and fine >= t.thickness:     # a slab fine through: past its rear face is a result
            return ""
        return (f"the nose reached {depth / mm:.0f} mm, past the fine core ({fine / mm:.0f} mm; "
                f"the target is {t.thickness / mm:.0f} mm thick, sized from Forrestal's "
                f"{self.scene.reference_depth() / mm:.0f} mm): this depth is not the target's "
                "answer; give target.thickness and target.core_depth larger")

    def summary(self) -> dict[str, Any]:
        """The run's summary (the fields of summary.json)."""
        depth, vel = self.nose()
        rec = self.record()
        s = self.scene
        fine = self.fine_depth()
        return {
            "status": self.status,
            "message": self.message,
            "fine_core_fraction": (max(self.max_depth, depth) / fine if fine else None),
            "warning": self.past_fine_core() or None,
            "impact_velocity_m_s": self.v0,
            "penetration_depth_m": max(self.max_depth, depth),
            "final_velocity_m_s": vel,
            "residual_velocity_m_s": vel if self.status == "perforated" else None,
            "reference_depth_m": float(s.reference_depth()),
            "projectile_model": self.body.model,
            "projectile_mass_kg": float(self.body.total_mass),
            "projectile_effective_density_kg_m3": float(self.body.effective_density),
            "dx_m": float(s.target.dx),
            "grading_levels": int(s.target.grading),
            "target_radius_m": float(s.target.radius),
            "target_thickness_m": float(s.target.thickness),
            "n_particles": int(len(self.target.state.m)),
            "n_steps": int(self.n_steps),
            "time_s": float(self.t),
            "wall_time_s": float(self.wall_time),
            "threads": int(self.threads),
            "particle_steps_per_s": (len(self.target.state.m) * self.n_steps / self.wall_time
                                     if self.wall_time > 0 else None),
            "energy_error": rec["energy_error"],
            "momentum_error": rec["momentum_error"],
            "max_step_momentum_error": self.max_step_momentum_error,
            "particles_inside_projectile": int(np.count_nonzero(
                inside_body(self.target.state.x, self.body.surface()))),
            "max_particles_inside_per_step": int(self.max_particles_inside),
            **self._body_diagnostics(),
            **(self.target.summary(self.body) if self.scene.target.model == "rigid_wall" else {}),
        }

    def _body_diagnostics(self) -> dict[str, float]:
        """What a deformable (elastoplastic) projectile adds to the summary: peak equivalent
        plastic strain [-], plastic work [J], blunting (nose-tip displacement relative to the
        centre of mass) [m], eroded mass [kg]; empty for the other bodies."""
        diag = getattr(self.body, "diagnostics", None)
        if diag is None:
            return {}
        d = diag()
        return {"projectile_max_plastic_strain": float(d["max_plastic_strain"]),
                "projectile_plastic_work_j": float(d["plastic_work_j"]),
                "projectile_blunting_m": float(d["blunting_m"]),
                "projectile_eroded_mass_kg": float(d["eroded_mass_kg"])}

    # -- checkpoints ----------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything the next step reads (exact checkpoint)."""
        return {
            "target": self.target.get_state(),
            "body": self.body.get_state(),
            "loop": {
                "t": np.float64(self.t), "n_steps": np.int64(self.n_steps),
                "dt_first": np.float64(self.dt_first if self.dt_first is not None else np.nan),
                "dt_last": np.float64(self.dt_last), "max_depth": np.float64(self.max_depth),
                "contact_work": np.float64(self.contact_work),
                "wall_work": np.float64(self.wall_work),
                "contact_impulse": np.float64(self.contact_impulse),
                "wall_particle_impulse": np.float64(self.wall_particle_impulse),
                "f_contact_z": np.float64(self.f_contact_z),
                "t_touched": np.float64(self.t_touched),
                "e0": np.float64(self.e0), "p0": np.float64(self.p0),
                "max_step_momentum_error": np.float64(self.max_step_momentum_error),
                "max_particles_inside": np.int64(self.max_particles_inside),
                "wall_time": np.float64(self.wall_time),
            },
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_state`."""
        self.target.set_state(state["target"])
        self.body.set_state(state["body"])
        loop = state["loop"]
        self.t = float(loop["t"])
        self.n_steps = int(loop["n_steps"])
        dt_first = float(loop["dt_first"])
        self.dt_first = None if math.isnan(dt_first) else dt_first
        self.dt_last = float(loop["dt_last"])
        self.max_depth = float(loop["max_depth"])
        self.contact_work = float(loop["contact_work"])
        self.wall_work = float(loop.get("wall_work", 0.0))
        self.contact_impulse = float(loop.get("contact_impulse", 0.0))
        self.wall_particle_impulse = float(loop.get("wall_particle_impulse", 0.0))
        self.f_contact_z = float(loop["f_contact_z"])
        self.t_touched = float(loop.get("t_touched", self.t))
        self.e0 = float(loop["e0"])
        self.p0 = float(loop["p0"])
        self.max_step_momentum_error = float(loop["max_step_momentum_error"])
        self.max_particles_inside = int(loop.get("max_particles_inside", 0))
        self.wall_time = float(loop["wall_time"])
        self.status, self.message = None, ""

    # -- output fields --------------------------------------------------------------------------
    def particle_fields(self) -> dict[str, np.ndarray]:
        """Per-particle output fields (SI): damage, pressure, equivalent stress, density, ..."""
        s = self.target.state
        dev = s.s
        j2 = 0.5 * (dev[:, 0] ** 2 + dev[:, 1] ** 2 + dev[:, 2] ** 2) + dev[:, 3] ** 2
        return {
            "damage": s.damage, "pressure": s.p, "equivalent_stress": np.sqrt(3.0 * j2),
            "density": s.rho, "velocity": s.v, "plastic_strain": s.eps_p,
            "internal_energy": s.e, "dx0": s.dx0,
        }


@dataclass
class Result:
    """What :func:`simulate` returns: the summary dict and the history as arrays (SI)."""

    summary: dict[str, Any]
    history: dict[str, np.ndarray]
    out_dir: Path | None = None


def _frame_steps(sim: Simulation, frames: int) -> int:
    """Steps between VTK frames so that about ``frames`` frames span the expected run."""
    if frames <= 0:
        return 0
    dt = sim.stable_dt()
    expected = max(1, int(sim.scene.numerics.end_time / dt))
    return max(1, expected // frames)


def _write_frame(writer, sim: Simulation) -> None:
    f = sim.body.fields()
    mesh_t = sim.body.mesh.t.T if hasattr(sim.body, "mesh") else np.zeros((0, 3), dtype=int)
    # element fields (stress, von_mises, and a deformable body's plastic_strain, temperature,
    # eroded) are cell data; per-node fields point data
    cells = {"stress", "von_mises", "plastic_strain", "temperature", "eroded"}
    point_data = {k: v for k, v in f.items() if k != "x" and k not in cells
                  and np.ndim(v) >= 1 and len(v) == len(f["x"])}
    cell_data = {k: v for k, v in f.items() if k in cells and np.ndim(v) >= 1
                 and len(v) == len(mesh_t)}
    writer.write_frame(sim.n_steps, sim.t, sim.target.state.x, sim.particle_fields(),
                       f["x"], mesh_t, point_data, cell_data)


def run_scene(scene, out_dir: str | Path, resume: bool = False, progress: bool = True,
              render: bool | None = None) -> dict[str, Any]:
    """Run a scene and write its run directory (``penetrate run``). Returns the summary.

    out_dir: the run directory; resume: continue the run in ``out_dir`` from its checkpoint
    (the scene then comes from ``out_dir/scene.toml``); progress: show a progress bar;
    render: write final.png (default: the scene's ``output.render``).
    A run that goes unstable stops, says why in the summary, and keeps what it wrote.
    Ctrl-C writes a checkpoint and a summary with status ``interrupted``.
    """
    from .errors import OutputError
    from .output import RunWriter

    writer = RunWriter(out_dir, resume=resume)
    if resume:
        scene = writer.read_scene()
    if not scene.is_resolved():
        scene = scene.resolved()
    if resume:
        state = writer.load_checkpoint()         # an unreadable checkpoint fails before building
    sim = Simulation(scene)
    if resume:
        try:
            sim.set_state(state)
        except (KeyError, ValueError, IndexError) as exc:
            raise OutputError(f"checkpoint {str(writer.checkpoint_path)!r} does not belong to "
                              f"the scene in {str(writer.scene_path)!r}: {exc}") from exc
        # a run that already meets a stop criterion of its (stored) scene stays as it is: no
        # extra step; a scene.toml with a later end_time continues it
        status, message = sim.check()
        if status is not None:
            sim.status, sim.message = status, message
        log.info("resumed %s at t = %.4g s, step %d", out_dir, sim.t, sim.n_steps)
    else:
        writer.write_scene(scene)
    out = scene.output
    every_frame = _frame_steps(sim, out.frames)
    hist_every = out.history_every
    if not resume:
        writer.append_history(sim.record())
        if every_frame:
            _write_frame(writer, sim)
    bar = None
    if progress:
        try:
            from .progress import RunProgress
            bar = RunProgress(scene.numerics.end_time, initial_time=sim.t)
        except Exception:  # noqa: BLE001 - a progress bar must never stop a run
            bar = None
    last_ckpt = _time.monotonic()
    interrupted = False
    try:
        for frame in sim.frames(every=1):
            done = frame.status is not None
            if done or frame.step % hist_every == 0:
                writer.append_history(frame.record)
            if every_frame and (done or frame.step % every_frame == 0):
                _write_frame(writer, sim)
            if bar is not None and (done or frame.step % 20 == 0):
                bar.update(frame.time, frame.record["nose_depth_m"], frame.record["velocity_m_s"],
                           frame.step)
            if out.checkpoint_every > 0 and _time.monotonic() - last_ckpt > out.checkpoint_every \
                    and not done:
                writer.save_checkpoint(sim.get_state(), time=sim.t)
                last_ckpt = _time.monotonic()
    except KeyboardInterrupt:
        interrupted = True
        sim.status, sim.message = "interrupted", "interrupted by the user (Ctrl-C)"
        writer.save_checkpoint(sim.get_state(), time=sim.t)
    finally:
        if bar is not None:
            bar.close()
    summary = sim.summary()
    writer.write_summary(summary)
    if summary["warning"]:
        log.warning("%s", summary["warning"])
    if not interrupted and sim.status != "unstable":
        writer.save_checkpoint(sim.get_state(), time=sim.t)
    do_render = out.render if render is None else render
    if do_render and every_frame and not len(sim.target.state.m):
        log.warning("final.png is not rendered: the target has no particles (the projectile's "
                    "frames are in frames/projectile.pvd)")
    elif do_render and every_frame:
        from .render import render_run

        png = render_run(writer.out_dir, field="damage", frame=-1,
                         out_png=Path(writer.out_dir) / "final.png", crop=True)
        if png is None:
            log.warning("final.png was not rendered (the rendering subprocess failed)")
    return summary


def simulate(scene, out_dir: str | Path | None = None, progress: bool = False) -> Result:
    """Run a scene from Python and return its :class:`Result` (summary and history arrays).

    Without ``out_dir`` nothing is written: the history is kept in memory, one row every
    ``scene.output.history_every`` steps.
    """
    if out_dir is not None:
        summary = run_scene(scene, out_dir, progress=progress)
        return Result(summary, read_history(Path(out_dir) / "history.csv"), Path(out_dir))
    sim = Simulation(scene)
    rows = [sim.record()]
    every = sim.scene.output.history_every
    for frame in sim.frames(every=every):
        rows.append(frame.record)
    history = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    summary = sim.summary()
    if summary["warning"]:
        log.warning("%s", summary["warning"])
    return Result(summary, history, None)

