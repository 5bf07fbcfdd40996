"""The elastoplastic projectile: axisymmetric J2 plasticity with Johnson-Cook hardening, explicit,
updated Lagrangian, optional element erosion.

Space: the mesh's own Lagrange element (P1, P2, Q1) and the quadrature of the scikit-fem
``Basis(mesh, mesh.elem())`` (3 points on a P1 triangle; ``quadrature="centroid"``: one), lumped
ring masses of :func:`fem.axisym.lumped_mass` (fixed: the mass is Lagrangian). The reference
element, its quadrature and the connectivity are gathered from scikit-fem once; each step maps
them to the current nodes in numba (:mod:`fem.ul_kernels`). Measured at the 1 mm Forrestal mesh
(569 nodes, 947 triangles, one thread, CPU time): rebuilding a skfem ``CellBasis`` on the moved
mesh and taking its gradients alone costs 0.84 ms per step; the whole numba step (kick-drift,
stress update, geometry, forces, surface, stable step) 0.29 ms with 3 points, 0.16 ms with one.

Kinematics and stress (updated Lagrangian): the nodes ``x`` are the current configuration;
internal forces are ``f_a = -int sigma : grad N_a dV`` on it with the Cauchy stress
``sigma = s + sigma_m I``. The deviator ``s`` is hypoelastic with the Jaumann rate and J2
plasticity with Johnson-Cook hardening, strain-rate and (optional, adiabatic) thermal terms,
radial return at the quadrature points (:mod:`fem.plasticity`); the rate of deformation and
the spin come from the half-step velocities on the mid-step configuration, with the hoop rate
``v_r / r``. The mean stress is hyperelastic, ``sigma_m = K (J - 1)``, J per quadrature point or
averaged over nodes (``volumetric = "nodal"``, Bonet & Burton 1998; the default for P1
triangles, which otherwise lock under isochoric plastic flow; see :mod:`fem.ul_kernels`).
P1 triangles with full quadrature need no hourglass control.

Time: central difference, velocities half a step behind positions (docs/design.md),

    v_{n+1/2} = v_{n-1/2} + dt (f_int(x_n, sigma_n) + f_contact) / m,   x_{n+1} = x_n + dt v_{n+1/2},
    sigma_{n+1} = update(sigma_n, d(v_{n+1/2}, x_{n+1/2}), dt),          f_int(x_{n+1}, sigma_{n+1}).

Energies: ``kinetic_energy`` at the half step; ``internal_energy`` is the work done against the
internal forces, accumulated as ``-dt f_int . (v_{n-1/2} + v_{n+1/2}) / 2`` per step, so that
``kinetic_energy() + internal_energy()`` changes per step by exactly the work of the applied
forces (the contract of :class:`fem.body.Body`). Physically it is the elastic strain energy plus
the plastic work: :meth:`strain_energy` (``s:s/(4G) dV`` + ``K/2 (J-1)^2 dV_0``) and
:meth:`plastic_work` (``sum sigma_y d eps_p dV``) are computed from the state, and the difference
``internal_energy - strain_energy - plastic_work - eroded_strain_energy`` measures the
discretisation error of the hypoelastic update (tested within 1 %).

Stable step: ``SAFETY * factor * min_e h_e / c_e`` on the current configuration, with
``factor`` the ratio of the exact central-difference limit ``2/omega_max`` of the linear-elastic
body to the same element estimate on the reference mesh (computed once; 1.04 at the Forrestal
mesh). Plastic flow only lowers the tangent stiffness.

Erosion (``erosion_strain > 0``): an element whose mean plastic strain reaches it, or which
inverts, stops contributing force; its share of its nodes' volumes is frozen at its value then
(so the nodal pressures do not jump), its deviatoric elastic energy is booked as
``eroded_strain_energy`` (its plastic work stays in :meth:`plastic_work`) and its mass in
``eroded_mass``. A node left without any active element is frozen: its kinetic energy and
momentum are booked (``eroded_kinetic_energy``, ``eroded_momentum``) and still counted by
:meth:`kinetic_energy` and :meth:`axial_momentum`, so nothing is lost silently. The contact
surface becomes the free facets of the remaining elements (off the axis); its node set can change,
so callers take ``surface()`` anew each step (as they do). Without erosion an element that
inverts (det F <= 0) ends the run: :meth:`stable_dt` becomes 0 and a warning names it.
"""

from __future__ import annotations

import logging

import numpy as np
from skfem import Basis

from . import axisym
from .body import Body, Surface
from .errors import BodyError
from .geometry import check_mesh, facet_segments, mesh_geometry
from .johnson_cook import JohnsonCook, resolve_material
from .kernels import surface_update
from .ul_kernels import geometry_pass, internal_force, kick_drift, qp_geometry, strain_energy, update_stress

log = logging.getLogger(__name__)

#: Fraction of the calibrated element estimate used by :meth:`ElastoplasticBody.stable_dt`.
SAFETY = 0.9
VOLUMETRIC = ("nodal", "point")
#: "full": the quadrature of skfem's ``Basis(mesh, mesh.elem())`` (3 points on P1); "centroid": one
#: point per element (the classical constant-strain axisymmetric triangle; hoop term at the centroid)
QUADRATURES = ("full", "centroid")


class ElastoplasticBody(Body):
    """An elastoplastic axisymmetric body; build it with ``make_body("elastoplastic", mesh, ...)``."""

    model = "elastoplastic"

    def __init__(self, mesh, *, density=7850.0, mass=None, E=200e9, nu=0.3,
                 material: str | JohnsonCook = "4340_rc45", thermal: bool = True,
                 erosion_strain: float = 0.0, volumetric: str | None = None, quadrature: str = "full"):
        check_mesh(mesh)
        self.mesh = mesh
        self.material = resolve_material(material)
        self.E, self.nu = float(E), float(nu)
        self.thermal = bool(thermal)
        self.erosion_strain = float(erosion_strain)
        if not (np.isfinite(self.erosion_strain) and self.erosion_strain >= 0.0):
            raise BodyError(f"erosion_strain = {erosion_strain!r} is out of range: must be >= 0 (0 = off)")
        if quadrature not in QUADRATURES:
            raise BodyError(f"quadrature = {quadrature!r} is unknown: must be one of {QUADRATURES}")
        if quadrature == "centroid":  # one point per element (the reference centroid, weight = area)
            ref = mesh.init_refdom()
            area = 0.5 if ref.t.shape[0] == 3 else 1.0
            rule = (ref.p.mean(axis=1)[:, None], np.array([area]))
            self._sbasis = sbasis = Basis(mesh, mesh.elem(), quadrature=rule)
        else:
            self._sbasis = sbasis = Basis(mesh, mesh.elem())
        self.quadrature = quadrature
        linear_tri = mesh.t.shape[0] == 3 and axisym._is_linear(sbasis)
        if volumetric is None:
            volumetric = "nodal" if linear_tri else "point"
        if volumetric not in VOLUMETRIC:
            raise BodyError(f"volumetric = {volumetric!r} is unknown: must be one of {VOLUMETRIC}")
        if volumetric == "nodal" and not linear_tri:
            raise BodyError(f"volumetric = 'nodal' is out of range for {type(sbasis.elem).__name__}: "
                            "it needs linear (P1) triangles; use 'point'")
        self.volumetric = volumetric
        self._nodal = volumetric == "nodal"
        lam, self.G = axisym.lame(self.E, self.nu)
        self.K = lam + 2.0 * self.G / 3.0
        self._par = self.material.to_array()

        self.geometry = g = mesh_geometry(mesh, sbasis)
        n = self.n_nodes = g.X.shape[0]
        self.volume, self.effective_density, self.node_mass = axisym.body_masses(
            mesh, sbasis, density, mass)                     # node_mass (n,) [kg]
        self.total_mass = float(self.node_mass.sum())
        # lumped HRZ masses do not reproduce first moments: keep the exact centroid's offset
        zc = axisym.first_moment_z(mesh) / self.volume
        self._zc_offset = zc - float(self.node_mass @ g.X[:, 1]) / self.total_mass

        # reference element and quadrature from scikit-fem, gathered once
        self.conn = np.ascontiguousarray(sbasis.element_dofs.T, dtype=np.int64)  # (n_el, nb)
        n_el, nb = self.conn.shape
        self.n_elements = n_el
        self._n_vertices = mesh.t.shape[0]
        Xq = np.asarray(sbasis.X, dtype=np.float64)
        self._wq = np.ascontiguousarray(sbasis.W, dtype=np.float64)
        nq = self._wq.size
        self._phi = np.empty((nq, nb))
        self._dphi = np.empty((nq, nb, 2))
        for b in range(nb):
            phi, dphi = sbasis.elem.lbasis(Xq, b)
            self._phi[:, b] = phi
            self._dphi[:, b, :] = np.asarray(dphi).T
        self._affine = bool(np.allclose(self._dphi, self._dphi[:1], rtol=0.0, atol=1e-14))  # P1
        self._detj0, self._r0, _ = self.point_geometry(g.X)
        if not np.all(np.abs(self._detj0) > 0.0):
            raise BodyError("mesh has degenerate elements (det J = 0 at a quadrature point)")
        dvol = 2.0 * np.pi * self._r0 * np.abs(self._detj0) * self._wq[None, :]
        self._vol0_el = dvol.sum(axis=1)  # (n_el,) reference ring volumes [m^3]

        # state
        self.X = g.X.copy()  # placed reference configuration (n, 2) [m]
        self.x = g.X.copy()  # current nodes (n, 2) [m]
        self.v = np.zeros((n, 2))  # half-step velocities [m/s]
        self.f_int = np.zeros((n, 2))  # internal forces at x [N]
        self.s = np.zeros((n_el, nq, 4))  # deviatoric stress rr, zz, tt, rz [Pa]
        self.eps_p = np.zeros((n_el, nq))  # equivalent plastic strain [-]
        self.T = np.full((n_el, nq), self.material.T_room)  # temperature [K]
        self.wp = np.zeros((n_el, nq))  # plastic work of each point [J] (ring total)
        self.active = np.ones(n_el, dtype=np.uint8)
        self.node_alive = np.ones(n, dtype=bool)
        self.w_int = 0.0  # work against the internal forces [J]
        self.eroded_mass = 0.0  # [kg]
        self.eroded_strain_energy = 0.0  # [J]
        self.eroded_kinetic_energy = 0.0  # [J]
        self.eroded_momentum = 0.0  # axial [kg m/s]
        #: work of the forces ``f`` of the last :meth:`advance`, ``dt f . (v_old + v_new) / 2`` [J]
        #: (use it rather than ``surface().v`` after the step: erosion may change the surface)
        self.last_force_work = 0.0
        #: an element inverted with erosion off: stable_dt() is then 0
        self.inverted = False

        self._free = np.ones((n, 2), dtype=bool)
        self._free[g.axis_nodes, 0] = False  # v_r = 0 on the axis
        self._acc = np.empty((n, 2))
        self._zero = np.zeros((n, 2))
        self._flagged = np.zeros(n_el, dtype=np.uint8)
        self._sigma_m = np.zeros((n_el, nq))
        self._vol_el = self._vol0_el.copy()
        self._det = np.empty((n_el, nq))
        self._radius = np.empty((n_el, nq))
        self._grad = np.empty((n_el, 1 if self._affine else nq, nb, 2))
        self._vol_node = np.zeros(n)
        share = np.repeat(self._vol0_el / nb, nb)
        self._vol0_node = np.bincount(self.conn.ravel(), weights=share, minlength=n)  # [m^3]
        self._vol_ghost = np.zeros(n)  # nodal-volume share frozen at erosion [m^3]
        self._j_node = np.ones(n)
        self._dt_factor = None
        self._dt_est = 0.0
        self._update_masks()
        self._refresh()
        self._dt_est_ref = self._dt_est  # the element estimate on the reference mesh [s]
        self._tip0 = self._tip_minus_cm()

    # -- set-up ------------------------------------------------------------------------------------
    def place(self, z_tip: float, velocity: float) -> None:
        """Translate along z so the nose tip is at ``z_tip`` [m]; every live node's velocity
        becomes (0, velocity) [m/s]. The translated nodes are the new reference ``X``."""
        dz = float(z_tip) - self.nose_tip()[0][1]
        self.x[:, 1] += dz
        self.X[:, 1] += dz
        self.X[:] = np.where(self.node_alive[:, None], self.x, self.X)
        self.v[:] = 0.0
        self.v[self.node_alive, 1] = float(velocity)

    def _update_masks(self) -> None:
        """Nodal reference volumes, live nodes, inverse masses and the surface after (de)activation."""
        act = self.active.astype(bool)
        alive = np.zeros(self.n_nodes, dtype=bool)
        alive[self.conn[act].ravel()] = True
        self.node_alive = alive
        self._inv_m = np.where(self._free & alive[:, None], 1.0 / self.node_mass[:, None], 0.0)
        self._build_surface()

    def _build_surface(self) -> None:
        mesh, act = self.mesh, self.active.astype(bool)
        if act.all():
            g = self.geometry
            self._surface_nodes, self._segments = g.surface_nodes, g.segments
        else:
            f2t = mesh.f2t
            a0 = act[f2t[0]]
            a1 = np.where(f2t[1] >= 0, act[np.maximum(f2t[1], 0)], False)
            free = np.flatnonzero(a0 ^ a1)
            free = np.setdiff1d(free, self.geometry.axis_facets)
            elem = np.where(a0[free], f2t[0, free], f2t[1, free])
            if free.size == 0:
                raise BodyError("every element is eroded: the body has no contact surface left")
            self._surface_nodes, self._segments = facet_segments(mesh, self._sbasis, free, elem, self.x)
        m = self._surface_nodes.size
        self._xs = np.empty((m, 2))
        self._vs = np.empty((m, 2))
        self._normals = np.empty((self._segments.shape[0], 2))
        self._smass = self.node_mass[self._surface_nodes].copy()

    @property
    def surface_nodes(self) -> np.ndarray:
        """Mesh node of each current surface node (n_surface,) (changes when elements erode)."""
        return self._surface_nodes

    def _refresh(self) -> float:
        """Geometry, nodal volumes, internal forces and the element time-step estimate at the
        current nodes; returns the smallest det F."""
        self._dt_est = geometry_pass(
            self.x, self.conn, self._phi, self._dphi, self._wq, self._affine, self._n_vertices, self.active,
            self._vol0_el, self._vol0_node, self._vol_ghost, self.effective_density, self.K, self.G,
            self._det, self._radius, self._grad, self._vol_el, self._vol_node, self._j_node,
        )
        self.min_jacobian = internal_force(
            self.conn, self._phi, self._wq, self._affine, self._det, self._radius, self._grad, self._detj0,
            self._r0, self.active, self.s, self.K, self._nodal, self._j_node, self.f_int, self._sigma_m,
        )
        return self.min_jacobian

    # -- stepping ----------------------------------------------------------------------------------
    def surface(self) -> Surface:
        surface_update(self.x, self._zero, 0.0, self.v, self._surface_nodes, self._segments,
                       self._xs, self._vs, self._normals)
        return Surface(self._xs, self._vs, self._segments, self._normals, self._smass)

    def advance(self, f: np.ndarray, dt: float) -> None:
        """One central-difference step of ``dt`` [s] under ring-total surface forces ``f``
        (n_surface, 2) [N]; then erosion, if on (module docstring)."""
        f = np.asarray(f, dtype=np.float64)
        if f.shape != self._xs.shape:  # the kernels do not bounds-check
            raise ValueError(f"f has shape {f.shape}: the surface forces must be {self._xs.shape}")
        dt = float(dt)
        w_int, self.last_force_work = kick_drift(self.x, self.v, self.f_int, self._surface_nodes, f,
                                                 self._inv_m, dt, self._acc)
        self.w_int += w_int
        n_flagged = update_stress(
            self.x, self.v, dt, self.conn, self._phi, self._dphi, self._wq, self._affine, self._detj0,
            self._r0, self.active, self.s, self.eps_p, self.T, self.wp, self.effective_density, self.G,
            self._par, self.thermal, self.erosion_strain, self._flagged,
        )
        worst = self._refresh()
        if self.erosion_strain > 0.0 and (n_flagged or worst <= 0.0):
            if worst <= 0.0:
                jq = self._point_jacobians()
                self._flagged[(jq.min(axis=1) <= 0.0) & self.active.astype(bool)] = 1
            self._erode()
        elif worst <= 0.0 and not self.inverted:
            # without erosion an inverted element ends the run: the step becomes 0 (a collapse the
            # time loop reports) rather than letting the element turn inside out
            self.inverted = True
            e = int(np.argmin(self._point_jacobians().min(axis=1)))
            log.warning("elastoplastic body: element %d inverted (det F = %.3g); the run cannot go on "
                        "(set erosion_strain > 0 to erode such elements)", e, worst)

    def point_geometry(self, x=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(det J, r, grad N)`` of every quadrature point at nodes x (default: the current ones):
        (n_el, nq) [m^2], (n_el, nq) [m], (n_el, nq, nb, 2) [1/m]. The ring volume of a point is
        ``2 pi r |det J| w_q``, scikit-fem's ``dx`` times ``2 pi r``."""
        x = self.x if x is None else np.ascontiguousarray(x, dtype=np.float64)
        n_el, nb = self.conn.shape
        nq = self._wq.size
        det, radius, grad = np.empty((n_el, nq)), np.empty((n_el, nq)), np.empty((n_el, nq, nb, 2))
        qp_geometry(x, self.conn, self._phi, self._dphi, self._wq, grad, det, radius)
        return det, radius, grad

    def _point_jacobians(self) -> np.ndarray:
        """det F at every quadrature point (n_el, nq) at the current nodes (after :meth:`_refresh`)."""
        return self._det * self._radius / (self._detj0 * self._r0)

    def _erode(self) -> None:
        """Deactivate the flagged elements and book what they and their orphaned nodes carried."""
        flagged = self._flagged.astype(bool)
        e_before = self.strain_energy()
        nb = self.conn.shape[1]
        share = np.repeat(self._vol_el[flagged] / nb, nb)
        self._vol_ghost += np.bincount(self.conn[flagged].ravel(), weights=share, minlength=self.n_nodes)
        self.active[flagged] = 0
        self._flagged[:] = 0
        self.eroded_mass += self.effective_density * float(self._vol0_el[flagged].sum())
        alive_before = self.node_alive.copy()
        self._update_masks()
        self._refresh()
        self.eroded_strain_energy += e_before - self.strain_energy()
        orphans = alive_before & ~self.node_alive
        m = self.node_mass[orphans]
        v = self.v[orphans]
        self.eroded_kinetic_energy += 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
        self.eroded_momentum += float(np.dot(m, v[:, 1]))
        self.v[orphans] = 0.0

    def surface_internal_force(self) -> np.ndarray:
        """``f_int`` at the current surface nodes (n_surface, 2) [N] (computed at the end of the
        last step, on the current nodes and stresses)."""
        return self.f_int[self._surface_nodes]

    def stable_dt(self) -> float:
        """``SAFETY * factor * min_e h_e / c_e`` [s] on the current nodes (module docstring)."""
        if self._dt_factor is None:
            from .elastic import ElasticBody

            ref = ElasticBody(self.mesh, density=self.effective_density, E=self.E, nu=self.nu)
            self._dt_factor = (2.0 / ref.omega_max()) / self._dt_est_ref
        if self.inverted:
            return 0.0
        return SAFETY * self._dt_factor * self._dt_est

    # -- diagnostics -------------------------------------------------------------------------------
    def kinetic_energy(self) -> float:
        """``0.5 sum m |v|^2`` [J] of the live nodes plus the booked kinetic energy of eroded ones."""
        return 0.5 * float(np.dot(self.node_mass, np.einsum("ij,ij->i", self.v, self.v))) \
            + self.eroded_kinetic_energy

    def internal_energy(self) -> float:
        """Work done against the internal forces [J] (module docstring): strain energy + plastic work."""
        return self.w_int

    def strain_energy(self) -> float:
        """Elastic strain energy [J] of the active elements at the current state (module docstring)."""
        return float(strain_energy(self._wq, self._det, self._radius, self._detj0, self._r0, self.active,
                                   self.s, self.G, self.K, self._nodal, self._j_node, self._vol0_node))

    def plastic_work(self) -> float:
        """``sum sigma_y d eps_p dV`` [J], every element (eroded ones included)."""
        return float(self.wp.sum())

    def max_plastic_strain(self) -> float:
        """Largest equivalent plastic strain of any quadrature point [-]."""
        return float(self.eps_p.max())

    def axial_momentum(self) -> float:
        """``sum m v_z`` [kg m/s] of the live nodes plus the booked momentum of eroded ones."""
        return float(np.dot(self.node_mass, self.v[:, 1])) + self.eroded_momentum

    def nose_tip(self) -> tuple[np.ndarray, np.ndarray]:
        """The live axis node with the largest z (the nose tip; another one once the tip erodes)."""
        axis = self.geometry.axis_nodes
        axis = axis[self.node_alive[axis]]
        if axis.size == 0:
            axis = np.flatnonzero(self.node_alive)
        a = axis[np.argmax(self.x[axis, 1])]
        return self.x[a].copy(), self.v[a].copy()

    def centre_of_mass(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass (on the axis) of the live nodes: ``sum m x / sum m`` (+ the exact
        centroid's offset from the lumped one), and their mean velocity."""
        m = self.node_mass * self.node_alive
        mass = float(m.sum())
        z = float(np.dot(m, self.x[:, 1])) / mass + self._zc_offset
        vz = float(np.dot(m, self.v[:, 1])) / mass
        return np.array([0.0, z]), np.array([0.0, vz])

    def _tip_minus_cm(self) -> float:
        return float(self.nose_tip()[0][1] - self.centre_of_mass()[0][1])

    def blunting(self) -> float:
        """Shortening of the nose relative to the centre of mass [m]: ``(z_tip - z_cm)`` at build
        minus now (> 0 when the nose is pushed back, by plastic flow or erosion)."""
        return self._tip0 - self._tip_minus_cm()

    def diagnostics(self) -> dict[str, float]:
        """What a deformable projectile adds to a run's summary and history (SI)."""
        return {
            "max_plastic_strain": self.max_plastic_strain(),
            "plastic_work_j": self.plastic_work(),
            "blunting_m": self.blunting(),
            "eroded_mass_kg": self.eroded_mass,
            "eroded_elements": int(self.n_elements - int(self.active.sum())),
            "min_jacobian": self.min_jacobian,  # smallest det F of an active point (<= 0: inverted)
        }

    _STATE = ("x", "X", "v", "f_int", "s", "eps_p", "T", "wp", "active", "_vol_ghost")
    _SCALARS = ("w_int", "eroded_mass", "eroded_strain_energy", "eroded_kinetic_energy", "eroded_momentum",
                "_tip0", "last_force_work", "inverted")

    def get_state(self) -> dict[str, np.ndarray]:
        state = {k: getattr(self, k).copy() for k in self._STATE}
        state["scalars"] = np.array([getattr(self, k) for k in self._SCALARS])
        return state

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        shapes = {k: getattr(self, k).shape for k in self._STATE}
        shapes["scalars"] = (len(self._SCALARS),)
        for key, shape in shapes.items():
            if key not in state or np.shape(state[key]) != shape:
                raise BodyError(f"state[{key!r}] is missing or not shape {shape}: "
                                "not a checkpoint of this elastoplastic body")
        for k in self._STATE:
            getattr(self, k)[:] = state[k]
        for k, value in zip(self._SCALARS, state["scalars"]):
            setattr(self, k, float(value))
        self.inverted = bool(self.inverted)
        self._update_masks()
        self._refresh()
        self.f_int[:] = state["f_int"]

    def element_stress(self) -> np.ndarray:
        """Cauchy stress (n_elements, 4) rr, zz, tt, rz [Pa], the mean of the quadrature points."""
        sig = self.s.copy()
        sig[:, :, :3] += self._sigma_m[:, :, None]
        return sig.mean(axis=1)

    def fields(self) -> dict[str, np.ndarray]:
        stress = self.element_stress()
        return {
            "x": self.x.copy(),
            "displacement": self.x - self.X,
            "velocity": self.v.copy(),
            "stress": stress,
            "von_mises": axisym.von_mises(stress),
            "plastic_strain": self.eps_p.mean(axis=1),
            "temperature": self.T.mean(axis=1),
            "eroded": 1.0 - self.active.astype(np.float64),
        }
