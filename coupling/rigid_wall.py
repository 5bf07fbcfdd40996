"""A rigid wall as the target (``target.model = "rigid_wall"``): the plane z = 0, no particles.

The Taylor anvil test (Taylor 1948; Johnson & Cook 1983) fires a flat-ended rod at a rigid,
massive anvil: the whole target is a plane the projectile's surface nodes cannot cross. Nothing of
the target is modelled but that plane ("model only what the scene requires"):

- :class:`RigidWall` takes the target's place in the coupled loop (:class:`coupling.simulation.
  Simulation`): no particles (its ``state`` is a :class:`sph.Particles` of length 0), nothing to
  integrate but the axial impulse it has taken, which is its momentum: the run's axial momentum,
  the rod's plus the wall's, is then conserved to round-off, and the change of the rod's momentum
  is the wall's impulse.
- :class:`WallContact` takes the contact's place: a node-to-plane kinematic constraint. Each step,
  every surface node ``a`` that would end beyond the wall gets the axial force that puts it
  exactly on it,

      f_z = m_a ((z_w - z_a) / dt - v_az) / dt - f_int,az   (only if f_z < 0: a wall only pushes),

  which is what a kinematic constraint is in the central-difference scheme (Belytschko, Liu & Moran
  2000, section 10.3); ``f_int`` is the internal force the body adds in the same step
  (``Body.surface_internal_force``). Radially the wall is frictionless, or with Coulomb friction
  ``mu`` (``numerics.friction``) the sticking force ``f_r = -m_a v_ar / dt - f_int,ar`` capped at
  ``mu |f_z|``. (A rigid projectile is refused: against a rigid wall nothing sets a time step.)
  The work ``dt f . (v_old + v_new) / 2`` of these forces, which
  the loop books as the contact's energy, is what the discrete impact takes out (a node arrested
  at speed v loses ``m v^2 / 2``; it shrinks with the mesh).

The stop (:meth:`RigidWall.check`): once the rod has left the wall (no node touching, the centre of
mass moving back) the final shape is averaged over two periods ``4 L / c0`` of its free axial
ringing (``c0 = sqrt(E / rho)``, L its current length; the ringing is +-0.2 % of the length at
208 m/s), then the run ends ``rebounded``. A body that comes to rest on the wall (kinetic energy
below 1e-9 of the initial) ends ``stopped``; else ``end_time``. The summary gains
``final_length_m`` (the axial extent of the nodes) and ``foot_diameter_m`` (twice the largest
radius of the nodes that were on the impact face: the foremost nodes at the start) and
``wall_impulse_n_s``; in the history, ``contact_particles`` counts the nodes on the wall.
"""

from __future__ import annotations

import math

import numpy as np

from sph.particles import Particles

from .contact import ContactResult

#: The run ``stopped`` when the body's kinetic energy falls below this fraction of the initial.
REST_FRACTION = 1e-9
#: The rebounded rod's shape is averaged over this many periods 2 L / c0 of its axial ringing.
RINGING_PERIODS = 2


def _no_particles() -> Particles:
    """A :class:`sph.Particles` of length 0 (every field with its trailing shape)."""
    e1, e2, e4 = np.zeros(0), np.zeros((0, 2)), np.zeros((0, 4))
    return Particles(x=e2, v=e2.copy(), a=e2.copy(), m=e1, rho=e1.copy(), e=e1.copy(),
                     p=e1.copy(), s=e4, damage=e1.copy(), eps_p=e1.copy(), mu_max=e1.copy(),
                     c=e1.copy(), dx0=e1.copy())


def body_profile(body, face: np.ndarray) -> tuple[float, float]:
    """``(length, foot diameter)`` [m] of a body: the axial extent of its nodes and twice the
    largest radius of the nodes ``face`` (mesh node indices, the impact face)."""
    x = body.fields()["x"]
    return float(x[:, 1].max() - x[:, 1].min()), 2.0 * float(x[face, 0].max())


class RigidWall:
    """The rigid half-space z >= ``z_wall`` [m] in the target's role (module docstring).

    Attributes: state (empty :class:`sph.Particles`), impulse (axial momentum received [kg m/s],
    ring total), contact (its :class:`WallContact` once :meth:`attach` has been called).
    """

    def __init__(self, z_wall: float = 0.0) -> None:
        self.z_wall = float(z_wall)
        self.state = _no_particles()
        self.impulse = 0.0
        self.force = 0.0          # axial force of the rod on the wall in the current step [N]
        self.contact: WallContact | None = None
        self._face = np.zeros(0, dtype=np.int64)
        self._c0 = math.inf
        self._ke0 = 0.0
        self._touched = False      # the rod has touched the wall
        self._t_left = math.nan    # when it left [s] (nan: not yet)
        self._window = 0.0         # averaging window after it left [s]
        self._sums = np.zeros(3)   # sum of lengths [m], of foot diameters [m], samples

    def attach(self, body, friction: float = 0.0, wave_speed: float | None = None) -> "WallContact":
        """The wall's contact with ``body`` (a placed ``fem.Body``); records the impact face (the
        nodes within 1e-9 of the body's size of its foremost z) and the bar wave speed
        ``wave_speed`` [m/s] (default ``sqrt(E / rho)`` of the deformable body)."""
        x = body.fields()["x"]
        size = float(np.ptp(x[:, 1]) + np.ptp(x[:, 0]))
        self._face = np.flatnonzero(x[:, 1] >= x[:, 1].max() - 1e-9 * size)
        if wave_speed is None:
            E = body.E
            wave_speed = math.sqrt(E / body.effective_density)
        self._c0 = float(wave_speed)
        self._ke0 = float(body.kinetic_energy())
        self.contact = WallContact(self, body, friction)
        return self.contact

    # -- the target's role in the loop (coupling.simulation.Simulation.step) -------------------
    def stable_dt(self) -> float:
        return math.inf

    def compute_rates(self) -> None:
        """Nothing to compute: the wall has no particles."""

    def add_forces(self, f: np.ndarray) -> None:
        """Forces on particles, (0, 2): the wall has none (its reaction comes from its contact)."""

    def advance(self, dt: float) -> None:
        """Book the step's reaction: ``impulse += dt * force``."""
        self.impulse += dt * self.force

    def kinetic_energy(self) -> float:
        return 0.0

    def internal_energy(self) -> float:
        return 0.0

    def plastic_work(self) -> float:
        return 0.0

    def viscous_work(self) -> float:
        return 0.0

    def momentum(self) -> np.ndarray:
        """(2,) ring momentum [kg m/s]: the axial impulse the wall has taken (radial: 0)."""
        return np.array([0.0, self.impulse])

    def check_finite(self) -> str:
        return "" if math.isfinite(self.impulse) else f"the wall's impulse is {self.impulse!r}"

    # -- the stop and the result ---------------------------------------------------------------
    def check(self, body, t: float, end_time: float) -> tuple[str | None, str]:
        """Stop criteria after a step (module docstring): (status or None, message)."""
        _, v = body.centre_of_mass()
        on_wall = self.contact is not None and self.contact.n_active > 0
        self._touched |= on_wall
        if body.kinetic_energy() <= REST_FRACTION * self._ke0:
            return "stopped", "the projectile came to rest on the wall"
        if math.isnan(self._t_left) and self._touched and not on_wall and v[1] < 0.0:
            length, _ = body_profile(body, self._face)
            self._t_left = t
            self._window = RINGING_PERIODS * 2.0 * length / self._c0
        if not math.isnan(self._t_left):
            self._sums += (*body_profile(body, self._face), 1.0)
            if t - self._t_left >= self._window:
                return "rebounded", (f"the projectile left the wall at {v[1]:.1f} m/s (its shape "
                                     f"averaged over {self._window * 1e6:.3g} us of free flight)")
        if t >= end_time:
            return "end_time", f"end time {end_time * 1e6:.4g} us reached at {v[1]:.1f} m/s"
        return None, ""

    def profile(self, body) -> tuple[float, float]:
        """``(final length, foot diameter)`` [m]: averaged over the free flight after the rebound
        when the run got there, else the current ones."""
        if self._sums[2] > 0:
            return float(self._sums[0] / self._sums[2]), float(self._sums[1] / self._sums[2])
        return body_profile(body, self._face)

    def summary(self, body) -> dict:
        """What the wall adds to the run's summary (SI); the sizes of a particle target are None."""
        length, foot = self.profile(body)
        return {"target_model": "rigid_wall", "penetration_depth_m": None,
                "reference_depth_m": None, "dx_m": None,
                "grading_levels": None, "target_radius_m": None, "target_thickness_m": None,
                "final_length_m": length, "foot_diameter_m": foot,
                "wall_impulse_n_s": self.impulse}

    def get_state(self) -> dict[str, np.ndarray]:
        return {"scalars": np.array([self.impulse, self.force, float(self._touched), self._t_left,
                                     self._window]),
                "sums": self._sums.copy()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        impulse, force, touched, t_left, window = (float(v) for v in state["scalars"])
        self.impulse, self.force, self._touched = impulse, force, bool(touched)
        self._t_left, self._window = t_left, window
        self._sums[:] = state["sums"]


class WallContact:
    """The node-to-plane kinematic constraint of a body on a :class:`RigidWall` (module
    docstring), in the contact's role in the loop; build it with :meth:`RigidWall.attach`."""

    def __init__(self, wall: RigidWall, body, friction: float = 0.0) -> None:
        self.wall, self.body, self.friction = wall, body, float(friction)
        self.n_active = 0

    def stable_dt(self, surface, dx_min: float) -> float:
        """No limit of its own [s]: the constraint is exact at any step."""
        return math.inf

    def forces(self, x, v, m, spacing, surface, dt: float,
               rigid_mass: float = 0.0, spread: bool = False) -> ContactResult:
        """The wall's forces (n_surface, 2) [N] on the surface nodes for a step of ``dt`` [s]
        (the particle arrays ``x, v, m, spacing`` are the wall's empty ones; ``rigid_mass`` and
        ``spread`` are unused: a rigid projectile is refused by the scene, and the wall acts on
        each node of the face by itself). The reaction, minus the sum of the
        axial forces, is booked in the wall for its :meth:`RigidWall.advance`."""
        zw, ms = self.wall.z_wall, surface.mass
        f = np.zeros_like(surface.x)
        fi = self.body.surface_internal_force()
        v_pred = surface.v[:, 1] + dt * fi[:, 1] / ms
        z_pred = surface.x[:, 1] + dt * v_pred
        hit = z_pred > zw
        fz = ms * ((zw - surface.x[:, 1]) / dt - surface.v[:, 1]) / dt - fi[:, 1]
        f[hit, 1] = np.minimum(fz[hit], 0.0)
        if self.friction > 0.0:
            on = f[:, 1] < 0.0
            cap = self.friction * -f[on, 1]
            f[on, 0] = np.clip(-ms[on] * surface.v[on, 0] / dt - fi[on, 0], -cap, cap)
        self.n_active = int(np.count_nonzero(f[:, 1]))
        self.wall.force = -float(f[:, 1].sum())
        return ContactResult(f_particles=np.zeros((0, 2)), f_nodes=f,
                             power=float(np.sum(f * surface.v)), n_active=self.n_active,
                             n_inside=0, max_gap=float(np.max(z_pred - zw, initial=0.0)))
