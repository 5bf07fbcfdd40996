"""The SPH target stepper: neighbours, rates, external forces, leapfrog, material update.

One step, as the coupled loop calls it (docs/design.md)::

    dt = target.stable_dt()        # CFL and viscous limits
    target.compute_rates()         # neighbour list, pair forces at (x^n, sigma^n, v^{n-1/2})
    target.add_forces(f)           # external ring-total forces [N]: a += f / m
    target.advance(dt)             # kick, drift, strain rates, continuity, energy, material

Time integration: explicit central difference (leapfrog), the velocities half a step behind the
positions, the same scheme as the FE bodies:

    v^{n+1/2} = v^{n-1/2} + dt a^n,    x^{n+1} = x^n + dt v^{n+1/2},
    d^{n+1/2} = sym grad v^{n+1/2} (at x^{n+1}),   w^{n+1/2} likewise,
    rho^{n+1} = rho^n (1 - dt tr d / 2) / (1 + dt tr d / 2),
    sigma^{n+1} = material update (Jaumann rotation, trial deviator, EOS, yield, damage),
    e^{n+1} = e^n + dt (sigma^n + sigma^{n+1}) : d / (2 rho^{n+1/2}) + dt (de/dt)_visc.

The viscous heating rates come from the force loop at v^{n-1/2}; they are scaled (one factor
for all particles, clipped to [0, 2]) so that the step's heating equals the viscous work at
v^n = v^{n-1/2} + dt a^n / 2, which keeps the total energy to ~0.1 % in violent impacts (without
it, grid-scale oscillations overstate the heating by several per cent).

The first step starts from v^{-1/2} = v^0. Kinetic energy and momentum are reported at the
velocities held (v^{n+1/2} after ``advance``); an integer-step kinetic energy is
1/2 sum m v^{n-1/2} . v^{n+1/2}.

Strain rates are evaluated at x^{n+1} (not x^{n+1/2}), the positions the next force loop uses, so
the kernel-gradient correction of the gradient and of the forces is the same.

Energy bookkeeping: ``e`` is the whole specific internal energy (elastic + plastic work +
viscous heating), so ``kinetic_energy() + internal_energy()`` is the conserved total (apart from
external work); ``plastic_work()`` and ``viscous_work()`` are tallies of parts of it and must not be
added again.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from . import rates
from .boundaries import Boundary, outer_radius, rear_mask
from .errors import ParameterError, UnstableError, check_range
from .materials import update_material
from .neighbours import NeighbourList
from .particles import GEOMETRIES, Particles

TENSILE = ("none", "artificial_stress")
VISCOSITY_SWITCHES = ("none", "balsara", "cullen_dehnen", "morris_monaghan")
ALPHA_FLOORS = ("constant", "balsara")
_ALPHA_MODES = {"cullen_dehnen": rates.SWITCH_CULLEN_DEHNEN,
                "morris_monaghan": rates.SWITCH_MORRIS_MONAGHAN}
SMOOTHINGS = ("area", "density")
WALL_STRESSES = ("image", "extrapolated")

SERIAL_BELOW = 2000
"""Targets with fewer particles run their loops on one thread (a parallel region costs more than
the work there); the results are identical either way. Measured (benchmarks/sph_step.py --sweep,
free cores): 2 threads give 1.7x at 5k and 20k particles, so only tiny targets stay serial."""


def _aligned_zeros(shape: tuple[int, int], align: int = 64) -> np.ndarray:
    """C-contiguous float64 zeros whose data start on an `align`-byte boundary."""
    n = shape[0] * shape[1]
    buf = np.zeros(n + align // 8)
    off = (-buf.ctypes.data % align) // 8
    return buf[off:off + n].reshape(shape)


@dataclass(frozen=True)
class SPHNumerics:
    """Numerical parameters of the SPH target.

    cfl: Courant number C in dt = C min_i h_i / (c_i + |v_i|) [-], (0, 1].
    c_l, c_q: linear and quadratic artificial-viscosity coefficients (eq. 8) [-], >= 0.
    eps: eps in mu_ij = h v.x / (r^2 + eps h^2) (eq. 9) [-], > 0.
    tensile_instability: "none" or "artificial_stress" (Gray, Monaghan & Swift 2001).
    artificial_stress_eps, artificial_stress_n: its epsilon [-] (>= 0) and exponent n [-] (>= 1).
    skin_factor: neighbour-list skin as a fraction of the smallest pair h [-], > 0.
    r_floor: the ring radius in the geometric factors is max(r, r_floor dx0) [-], in [0, 0.5]
        (protects a particle that comes very close to the axis; the lattice starts at dx0 / 2).
    viscosity_switch: "none" (eqs. 8-9 as printed) or "balsara": the pair viscosity times
        (f_i + f_j)/2, f = |div v| / (|div v| + |curl v| + 1e-4 c/h) (Balsara 1995), which keeps
        it in compression and removes it in shear flow; "cullen_dehnen" (Cullen & Dehnen 2010) or
        "morris_monaghan" (Morris & Monaghan 1997): a time-dependent coefficient alpha_i per
        particle in [alpha_min, 1] in place of f (sph.rates.alpha_loop): it rises in a shock and
        decays over tau = h / (2 alpha_decay v_sig) elsewhere. alpha = 1 is eqs. 8-9 as printed.
    alpha_min: the floor of alpha_i [-], in [0, 1]; alpha_decay: the decay constant l [-], > 0.
    alpha_floor: "constant" (alpha_i >= alpha_min everywhere) or "balsara" (alpha_i >= alpha_min
        f_i with Balsara's ratio f_i above: the floor sleeps in shear flow, such as the lining
        sliding along the projectile, and stays in compression).
    smoothing: how a particle's half smoothing length hh = h_i / 2 follows it: "area" (the
        paper: sqrt(A_i / pi) of its current r-z area A_i = m_i / (2 pi r_i rho_i), which a ring
        pushed outward loses although it keeps its extent along z) or "density"
        (dx0_i sqrt(rho_i^0 / (pi rho_i)): its initial spacing scaled by the compression only).
    wall_viscosity: factor on the artificial viscosity between target and wall particles
        (sph.wall) [-], in [0, 1].
    wall_stress: the normal stress of a target-wall pair (sph.wall): "image" (the target
        particle's own, of its free-slip image) or "extrapolated" (the mean of the particle's
        and the Shepard average of the target's normal stress around the wall particle, as in
        Adami, Hu & Adams 2012; energy-conjugate: sph.wall, "The extrapolated normal stress").
    gradient_correction: apply the kernel-gradient correction C_i = M_i^-T to the velocity
        gradient and, conjugately, to the stress forces (sph.rates); False gives plain SPH.
    """

    cfl: float = 0.3
    c_l: float = 0.5
    c_q: float = 4.0
    eps: float = 0.01
    tensile_instability: str = "none"
    artificial_stress_eps: float = 0.3
    artificial_stress_n: float = 4.0
    skin_factor: float = 0.25
    r_floor: float = 0.25
    gradient_correction: bool = True
    viscosity_switch: str = "none"
    alpha_min: float = 0.02
    alpha_decay: float = 0.05
    alpha_kappa: float = 1.0
    alpha_floor: str = "constant"
    wall_viscosity: float = 1.0
    smoothing: str = "area"
    wall_stress: str = "image"

    def validate(self) -> None:
        """Raise ParameterError naming the first parameter out of range."""
        check_range("cfl", self.cfl, 0.0, 1.0)
        check_range("c_l", self.c_l, 0.0, lo_open=False)
        check_range("c_q", self.c_q, 0.0, lo_open=False)
        check_range("eps", self.eps, 0.0)
        if self.tensile_instability not in TENSILE:
            raise ParameterError(f"tensile_instability = {self.tensile_instability!r} is not known: "
                                 f"use one of {TENSILE}")
        check_range("artificial_stress_eps", self.artificial_stress_eps, 0.0, lo_open=False)
        check_range("artificial_stress_n", self.artificial_stress_n, 1.0, lo_open=False)
        check_range("skin_factor", self.skin_factor, 0.0)
        check_range("r_floor", self.r_floor, 0.0, 0.5, lo_open=False)
        check_range("wall_viscosity", self.wall_viscosity, 0.0, 1.0, lo_open=False)
        if self.wall_stress not in WALL_STRESSES:
            raise ParameterError(f"wall_stress = {self.wall_stress!r} is not known: use one of "
                                 f"{WALL_STRESSES}")
        if self.smoothing not in SMOOTHINGS:
            raise ParameterError(f"smoothing = {self.smoothing!r} is not known: use one of "
                                 f"{SMOOTHINGS}")
        if self.viscosity_switch not in VISCOSITY_SWITCHES:
            raise ParameterError(f"viscosity_switch = {self.viscosity_switch!r} is not known: "
                                 f"use one of {VISCOSITY_SWITCHES}")
        check_range("alpha_min", self.alpha_min, 0.0, 1.0, lo_open=False)
        check_range("alpha_decay", self.alpha_decay, 0.0, 1.0)
        check_range("alpha_kappa", self.alpha_kappa, 0.0, 10.0)
        if self.alpha_floor not in ALPHA_FLOORS:
            raise ParameterError(f"alpha_floor = {self.alpha_floor!r} is not known: use one of "
                                 f"{ALPHA_FLOORS}")
        if not isinstance(self.gradient_correction, bool):
            raise ParameterError(f"gradient_correction = {self.gradient_correction!r} is out of "
                                 "range: it must be True or False")


class Target:
    """SPH target: particles of one material with numerics and boundaries (docs/design.md).

    parts: Particles (mutated in place, available as ``target.state``); material: a material
    dataclass of sph.materials (``.code``, ``.to_array()``); numerics: SPHNumerics; boundary:
    Boundary; geometry: "axisymmetric" or "planar"; fixed: optional (N,) bool, particles held at
    rest (in addition to the rear row of ``rear="fixed"``); wall: optional wall particles
    (sph.wall) of a body in contact, ``(x (K, 2) [m], v (K, 2) [m/s], normal (K, 2), area (K,)
    [m^2], dx (K,) [m])``: their positions, velocities and normals follow :meth:`set_wall`
    before every :meth:`compute_rates` and :meth:`advance`; their forces are
    :meth:`wall_forces`.
    """

    def __init__(self, parts: Particles, material, numerics: SPHNumerics | None = None,
                 boundary: Boundary | None = None, geometry: str = "axisymmetric",
                 fixed: np.ndarray | None = None, wall: tuple | None = None) -> None:
        if geometry not in GEOMETRIES:
            raise ParameterError(f"geometry = {geometry!r} is not known: use one of {GEOMETRIES}")
        self.numerics = numerics if numerics is not None else SPHNumerics()
        self.numerics.validate()
        self.boundary = boundary if boundary is not None else Boundary()
        self.boundary.validate(geometry)
        if hasattr(material, "validate"):
            material.validate()
        self.material = material
        self.geometry = geometry
        self.state = parts
        n = parts.x.shape[0]
        if n == 0:
            raise ParameterError("particles: N = 0 is out of range: a target needs >= 1 particle")
        self._axisym = geometry == "axisymmetric"
        self._mirror = self.boundary.axis == "mirror"
        if self._mirror and np.any(parts.x[:, 0] < 0.0):
            raise ParameterError(f"particle r = {float(parts.x[:, 0].min())} is out of range: "
                                 "with the axis mirror every particle needs r >= 0")
        self._wall = self.boundary.outer == "confined"
        self.r_wall = math.inf
        if self._wall:
            edge = outer_radius(parts.x, parts.dx0)
            self.r_wall = edge if self.boundary.radius is None else float(self.boundary.radius)
            if float(parts.x[:, 0].max()) >= self.r_wall:
                raise ParameterError(f"boundary radius = {self.r_wall:g} is out of range: the "
                                     f"confined wall must lie outside every particle (max r = "
                                     f"{float(parts.x[:, 0].max()):g} m; lattice edge {edge:g} m)")
        mask = np.zeros(n, bool)
        if self.boundary.rear == "fixed":
            mask |= rear_mask(parts.x, parts.dx0)
        if fixed is not None:
            fixed = np.asarray(fixed, bool)
            if fixed.shape != (n,):
                raise ParameterError(f"fixed shape = {fixed.shape} is out of range: it must be ({n},)")
            mask |= fixed
        self.fixed = mask
        self._code = int(material.code)
        self._params = np.ascontiguousarray(material.to_array(), dtype=np.float64)
        self.nlist = NeighbourList(skin_factor=self.numerics.skin_factor)
        if wall is not None:
            wall = [np.asarray(a, dtype=np.float64) for a in wall]
            if len(wall) != 5 or any(len(a) != len(wall[0]) for a in wall):
                raise ParameterError("wall: it must be (x, v, normal, area, dx) of K particles")
            if not np.all(wall[3] > 0.0) or not np.all(wall[4] > 0.0):
                raise ParameterError("wall area and dx are out of range: they must be > 0")
        self.n_wall = k = 0 if wall is None else len(wall[0])
        nt = n + k                       # rows of the pair loops: real particles, then walls
        # work arrays (allocated once)
        self._area = np.empty(n)
        self._hh = np.empty(nt)
        self._reff = np.empty(n)
        self._pk = _aligned_zeros((nt, rates.NPK))    # rows start on 64-byte cache lines
        self._avis = np.zeros((nt, 2))
        self._cm = np.zeros((nt, 5))
        self._cm[:, 0] = 1.0
        self._cm[:, 3] = 1.0
        self._sig_tt = np.empty(n)
        self._d = np.zeros((nt, 4))
        self._w = np.zeros(nt)
        self._rho_mid = np.empty(n)
        self._dwp = np.zeros(n)
        # wall particles (sph.wall): positions, the wall's velocity and normal, area, spacing
        self._x_all = np.zeros((nt, 2))
        self._a_all = np.zeros((nt, 2)) if k else None
        self.awall = np.zeros((nt, 2))  # part of a due to wall particles (real rows) [m/s^2]
        self.dewall = np.zeros(nt)      # viscous heating rate by wall pairs [W/kg] (checkpointed)
        self._deh = np.zeros(nt)        # deas + dewall: the unscaled heating rates [W/kg]
        self.wall_x = self._x_all[n:]
        self.wall_v = np.zeros((k, 2))
        self.wall_n = np.zeros((k, 2))
        self.wall_area = np.ones(k)
        self.wall_dx = np.ones(k)
        self._rho_ref = float(np.mean(parts.rho))
        self._wall_ext = k > 0 and self.numerics.wall_stress == "extrapolated"
        # smoothing = "density": hh_i = dx0_i sqrt(rho_i^0 / (pi rho_i)) (SPHNumerics)
        self._hh_coef = parts.dx0 * np.sqrt(parts.rho / math.pi)
        if k:
            self.set_wall(*wall)
        # state beyond Particles (checkpointed)
        self.devis = np.zeros(nt)       # viscous heating rate of the last compute_rates [W/kg]
        self.deas = np.zeros(nt)        # artificial-stress heating rate of the same [W/kg]
        self.mumax = np.zeros(nt)       # largest |mu_ij| of the last compute_rates [m/s]
        self.wp = np.zeros(n)           # cumulative plastic work per unit mass [J/kg]
        self._viscous_work = 0.0        # cumulative viscous heating [J]
        self._alpha_mode = _ALPHA_MODES.get(self.numerics.viscosity_switch, 0)
        # time-dependent viscosity coefficient and the div v it was last updated with
        self.alpha = np.full(n, self.numerics.alpha_min if self._alpha_mode else 1.0)
        self._divprev = np.zeros(n)
        self._aloc = np.zeros(n)        # diagnostic: the switch's local target (alpha_loop)
        self.wall_heat = 0.0            # the part of it by target-wall pairs [J]
        self.t = 0.0
        self.n_steps = 0
        self.timings = {"neighbours": 0.0, "rates": 0.0, "material": 0.0, "integrate": 0.0}
        self.serial_below = SERIAL_BELOW   # one numba thread below this many particles
        self._prepare()
        self._kinematics()      # the gradient correction C_i of the initial positions
        self._d[...] = 0.0
        self._w[...] = 0.0

    # ------------------------------------------------------------------ internals
    def _prepare(self) -> None:
        st, nm = self.state, self.numerics
        rates.prepare_loop(st.x, st.v, st.m, st.rho, st.c, st.p, st.s, st.dx0, self._cm,
                           self._axisym, nm.r_floor, nm.tensile_instability == "artificial_stress",
                           nm.artificial_stress_eps, self._area, self._hh, self._reff, self._pk,
                           nm.smoothing == "density", self._hh_coef)

    def _reach(self) -> float:
        """Distance from a mirror beyond which no image is within 2 h_ij [m] (4 max hh)."""
        return 4.0 * float(self._hh.max())

    def _update_neighbours(self) -> None:
        t0 = time.perf_counter()
        if not rates.all_positive(self._hh):
            i = int(np.flatnonzero(~(self._hh > 0.0))[0])
            st = self.state
            if i < st.x.shape[0]:
                what = (f"target: particle {i} at (r, z) = ({st.x[i, 0]:.6g}, "
                        f"{st.x[i, 1]:.6g}) m, density {st.rho[i]:.6g} kg/m^3")
            else:
                what = f"target: wall particle {i}"
            raise UnstableError(f"{what} has smoothing length {float(2.0 * self._hh[i])!r} m at "
                                f"t = {self.t:.6g} s")
        if self.n_wall:
            self._x_all[:self.state.x.shape[0]] = self.state.x
            self.nlist.update(self._x_all, self._hh)
        else:
            self.nlist.update(self.state.x, self._hh)
        self.timings["neighbours"] += time.perf_counter() - t0

    def _kinematics(self) -> None:
        self._update_neighbours()
        t0 = time.perf_counter()
        n = self.state.x.shape[0]
        ext = self._wall_ext
        if ext:
            rates.wall_stress_loop(self._pk, self.nlist.idx, self.nlist.cnt, n, True)
        rates.gradient_loop(self._pk, self._reff, self.nlist.idx, self.nlist.cnt, self._axisym,
                            self._mirror, self._wall, self.r_wall, self._reach(),
                            self.numerics.gradient_correction, self._d, self._w, self._cm,
                            n, ext)
        self.timings["rates"] += time.perf_counter() - t0

    # ------------------------------------------------------------------ wall particles
    def set_wall(self, x: np.ndarray, v: np.ndarray, normal: np.ndarray,
                 area: np.ndarray | None = None, dx: np.ndarray | None = None) -> None:
        """Set the wall particles' positions x (K, 2) [m], the wall's velocity v (K, 2) [m/s] and
        outward unit normal (K, 2) at each; area (K,) [m^2] and spacing dx (K,) [m] once (they
        stay). Call before every compute_rates and advance (the body moves in between)."""
        self.wall_x[...] = x
        self.wall_v[...] = v
        self.wall_n[...] = normal
        if area is not None:
            self.wall_area[...] = area
            self._hh[self.state.x.shape[0]:] = np.sqrt(self.wall_area / math.pi)
        if dx is not None:
            self.wall_dx[...] = dx
        rates.wall_rows_loop(self._pk, self.state.x.shape[0], self.wall_x, self.wall_v, self.wall_n,
                       self.wall_area, self.wall_dx, self._rho_ref, self._axisym,
                       self.numerics.r_floor)

    def wall_forces(self) -> np.ndarray:
        """(K, 2) force of the target on each wall particle from the last compute_rates [N]
        (ring totals): eta_i A_i a_i of the wall rows; minus the force the walls exert on the
        target."""
        n = self.state.x.shape[0]
        pk = self._pk
        return (pk[n:, rates.PK_ETA] * pk[n:, rates.PK_A])[:, None] * self._a_all[n:]

    def wall_power(self) -> float:
        """Rate of work of the wall particles' forces on the target at the held velocities,
        sum_i m_i awall_i . v_i [W] (call after compute_rates, before advance)."""
        st = self.state
        n = st.x.shape[0]
        return float(np.sum(st.m[:, None] * self.awall[:n] * st.v))

    def strain_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Strain rate d (N, 4) rr, zz, tt, rz [1/s] and spin w (N,) [1/s] of the current x and v.

        (``advance`` evaluates them after the drift, at v^{n+1/2}.) Returns copies.
        """
        with self._serial_if_small():
            self._prepare()
            self._kinematics()
        n = self.state.x.shape[0]
        return self._d[:n].copy(), self._w[:n].copy()

    # ------------------------------------------------------------------ the step
    def stable_dt(self) -> float:
        """CFL step [s]: cfl min_i h_i / (c_i + |v_i|), and the viscous limit (rates.dt_loop)."""
        st, nm = self.state, self.numerics
        return float(rates.dt_loop(st.x, st.m, st.rho, st.dx0, st.c, st.v, self.mumax,
                                   self._axisym, nm.r_floor, nm.cfl, nm.c_l, nm.c_q,
                                   nm.smoothing == "density", self._hh_coef))

    @contextlib.contextmanager
    def _serial_if_small(self):
        """numba on one thread inside the block for a target below ``serial_below`` particles;
        the thread count is restored after it."""
        nt = numba.get_num_threads()
        serial = nt > 1 and self.state.x.shape[0] < self.serial_below
        if serial:
            numba.set_num_threads(1)
        try:
            yield
        finally:
            if serial:
                numba.set_num_threads(nt)

    def compute_rates(self) -> None:
        """Neighbour list and pair forces at the current state; sets state.a (N, 2) [m/s^2]."""
        with self._serial_if_small():
            self._compute_rates()

    def _compute_rates(self) -> None:
        st, nm = self.state, self.numerics
        t0 = time.perf_counter()
        self._prepare()
        np.subtract(st.s[:, 2], st.p, out=self._sig_tt)
        self.timings["rates"] += time.perf_counter() - t0
        self._update_neighbours()
        t0 = time.perf_counter()
        if self._wall_ext:
            rates.wall_stress_loop(self._pk, self.nlist.idx, self.nlist.cnt, st.x.shape[0],
                                   False)
        if nm.viscosity_switch == "balsara":
            rates.viscosity_switch_loop(self._d, self._w, st.c, self._hh, self._pk)
        elif self._alpha_mode:
            rates.set_viscosity_factor(self.alpha, self._pk)
        n = st.x.shape[0]
        rates.force_loop(self._pk, self._sig_tt, self.nlist.idx, self.nlist.cnt, self._axisym,
                         self._mirror, self._wall, self.r_wall, self._reach(), nm.c_l, nm.c_q,
                         nm.eps, nm.tensile_instability == "artificial_stress",
                         float(nm.artificial_stress_n),
                         self._a_all if self.n_wall else st.a, self.devis, self.mumax,
                         self._avis, self.deas, n, self.awall, nm.wall_viscosity,
                         self.dewall, self._wall_ext)
        if self.n_wall:
            st.a[...] = self._a_all[:n]
        self.timings["rates"] += time.perf_counter() - t0

    def add_forces(self, f: np.ndarray) -> None:
        """Add external ring-total forces f (N, 2) [N] (planar: per unit thickness): a += f / m."""
        f = np.asarray(f, dtype=np.float64)
        if f.shape != self.state.a.shape:
            raise ValueError(f"add_forces: f must have shape {self.state.a.shape}, got {f.shape}")
        self.state.a[...] += f / self.state.m[:, None]

    def advance(self, dt: float) -> None:
        """Integrate one step of dt [s] with the current state.a (module docstring), then the material."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ParameterError(f"dt = {dt!r} is out of range: it must be a finite number > 0")
        with self._serial_if_small():
            self._advance(dt)

    def _advance(self, dt: float) -> None:
        st = self.state
        t0 = time.perf_counter()
        vscale, vwork, vheat = rates.viscous_heating_scale(st.m, st.v, st.a, self._avis,
                                                           self.devis, dt)
        rates.kick_drift_loop(st.x, st.v, st.a, dt, self.fixed, self._mirror, self._wall,
                              self.r_wall, st.s)
        self._prepare()
        self.timings["integrate"] += time.perf_counter() - t0
        self._kinematics()
        t0 = time.perf_counter()
        if self._alpha_mode:
            nm = self.numerics
            rates.alpha_loop(self._pk, self.nlist.idx, self.nlist.cnt, self._d, dt,
                             self._alpha_mode, nm.alpha_min, 1.0, nm.alpha_decay,
                             nm.alpha_kappa, self.alpha,
                             self._divprev, self._aloc, self._w, nm.alpha_floor == "balsara")
        if self.n_wall:
            np.add(self.deas, self.dewall, out=self._deh)
            deh = self._deh
            wheat = float(rates.weighted_sum(st.m, self.dewall))
        else:
            deh = self.deas
            wheat = 0.0
        rates.continuity_energy_pre(st.rho, st.e, st.s, st.p, self._d, self.devis, deh, dt,
                                    self._rho_mid, vscale)
        self._viscous_work += dt * vscale * vheat
        if self.n_wall:
            self._viscous_work += dt * wheat
            self.wall_heat += dt * wheat
        self.timings["integrate"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        update_material(self._code, self._params, dt, st.rho, st.e, self._d, self._w, st.s,
                        st.p, st.damage, st.eps_p, st.mu_max, st.c, self._dwp)
        self.timings["material"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        rates.energy_post(st.e, st.s, st.p, self._d, dt, self._rho_mid, self.wp, self._dwp)
        self.timings["integrate"] += time.perf_counter() - t0
        self.t += dt
        self.n_steps += 1

    def step(self, dt: float | None = None) -> float:
        """One uncoupled step (compute_rates + advance) with dt or stable_dt(); returns dt [s]."""
        if dt is None:
            dt = self.stable_dt()
        self.compute_rates()
        self.advance(dt)
        return dt

    # ------------------------------------------------------------------ diagnostics
    @property
    def strain_rate(self) -> np.ndarray:
        """(N, 4) strain rate rr, zz, tt, rz of the last advance [1/s] (a view)."""
        return self._d[:self.state.x.shape[0]]

    @property
    def spin(self) -> np.ndarray:
        """(N,) spin w_rz of the last advance [1/s] (a view)."""
        return self._w[:self.state.x.shape[0]]

    @property
    def smoothing_length(self) -> np.ndarray:
        """(N,) h_i = 2 hh_i of the current state [m] (a copy)."""
        return 2.0 * self._hh[:self.state.x.shape[0]]

    def kinetic_energy(self) -> float:
        """1/2 sum m |v|^2 [J] (ring totals; planar per unit thickness)."""
        st = self.state
        return float(rates.kinetic_and_momentum(st.m, st.v)[0])

    def internal_energy(self) -> float:
        """sum m e [J] (includes plastic work and viscous heating)."""
        return float(rates.weighted_sum(self.state.m, self.state.e))

    def plastic_work(self) -> float:
        """sum m * cumulative plastic work per unit mass [J] (part of internal_energy)."""
        return float(rates.weighted_sum(self.state.m, self.wp))

    def viscous_work(self) -> float:
        """Cumulative artificial-viscosity heating [J] (part of internal_energy)."""
        return self._viscous_work

    def momentum(self) -> np.ndarray:
        """(2,) total momentum sum m v [kg m/s] (the r component is not conserved by the axis)."""
        st = self.state
        _, pr, pz = rates.kinetic_and_momentum(st.m, st.v)
        return np.array([pr, pz])

    def check_finite(self) -> str | None:
        """None if every field is finite, else a message naming the first bad particle and field."""
        st = self.state
        if rates.all_finite(st.x, st.v, st.a, st.rho, st.e, st.p, st.s, st.c, st.damage):
            return None
        bad_i = None
        bad = []
        for name in ("x", "v", "a", "rho", "e", "p", "s", "c", "damage"):
            arr = getattr(st, name)
            ok = np.isfinite(arr)
            if ok.ndim > 1:
                ok = ok.all(axis=1)
            if not ok.all():
                i = int(np.argmin(ok))
                if bad_i is None or i < bad_i:
                    bad_i = i
                    bad = [name]
                elif i == bad_i:
                    bad.append(name)
        if bad_i is None:
            return None
        vals = {name: getattr(st, name)[bad_i] for name in bad}
        kinds = ", ".join(f"{n}={np.array2string(np.asarray(v))}" for n, v in vals.items())
        return (f"particle {bad_i} at (r, z) = ({st.x[bad_i, 0]:.6g}, {st.x[bad_i, 1]:.6g}) m "
                f"has non-finite {', '.join(bad)} ({kinds}) at t = {self.t:.6g} s")

    # ------------------------------------------------------------------ checkpoints
    def get_state(self) -> dict:
        """Everything the next step reads, as copies (exact, bit-identical continuation)."""
        d = {f"p_{k}": np.array(v, copy=True) for k, v in self.state._asdict().items()}
        d.update(devis=self.devis.copy(), deas=self.deas.copy(), mumax=self.mumax.copy(),
                 wp=self.wp.copy(), avis=self._avis.copy(), alpha=self.alpha.copy(),
                 divprev=self._divprev.copy(),
                 dewall=self.dewall.copy(),
                 cm=self._cm.copy(), d=self._d.copy(), w=self._w.copy(),
                 viscous_work=np.array(self._viscous_work), wall_heat=np.array(self.wall_heat),
                 t=np.array(self.t),
                 n_steps=np.array(self.n_steps), fixed=self.fixed.copy())
        d.update({f"nl_{k}": v for k, v in self.nlist.get_state().items()})
        return d

    def set_state(self, d: dict) -> None:
        """Restore a get_state() dict (arrays copied into the live state)."""
        for k in self.state._fields:
            src = np.asarray(d[f"p_{k}"])
            dst = getattr(self.state, k)
            if src.shape != dst.shape:
                raise ValueError(f"set_state: {k} has shape {src.shape}, the target {dst.shape}")
            dst[...] = src
        self.devis[...] = d["devis"]
        self.deas[...] = d.get("deas", 0.0)     # checkpoints before the artificial-stress heating
        self.dewall[...] = d.get("dewall", 0.0)
        self._avis[...] = d["avis"]
        self.mumax[...] = d["mumax"]
        self.wp[...] = d["wp"]
        self._cm[...] = d["cm"]
        if "alpha" in d:                         # checkpoints before the time-dependent alpha
            self.alpha[...] = d["alpha"]
            self._divprev[...] = d["divprev"]
        if "d" in d:
            self._d[...] = d["d"]
            self._w[...] = d["w"]
        self._viscous_work = float(d["viscous_work"])
        self.wall_heat = float(d.get("wall_heat", 0.0))
        self.t = float(d["t"])
        self.n_steps = int(d["n_steps"])
        self.fixed[...] = d["fixed"]
        self.nlist.set_state({k[3:]: v for k, v in d.items() if k.startswith("nl_")})
        self._prepare()
