"""The elastic projectile: axisymmetric small-strain linear elasticity, explicit in time.

Space: the mesh's own Lagrange element (P1, Q1 or P2) for each displacement component,
stiffness ``K`` from the r-weighted form of :mod:`fem.axisym` (ring total, N/m), lumped mass
``m_a`` (row sum for P1/Q1, HRZ otherwise; always > 0). Time: central difference,

    v_{n+1/2} = v_{n-1/2} + dt M^-1 (-K (u_n + beta v_{n-1/2}) + f_contact),   u_{n+1} = u_n + dt v_{n+1/2}

and ``beta`` the optional stiffness-proportional damping [s]. Small strain only: ``K`` is built
once on the reference mesh; rigid translation along z is exactly force-free (K annihilates it),
rotations are not (a normal-impact body does not rotate). Positions are kept as

    x = X + u + (0, shift)

with ``X`` the placed reference, ``u`` the deformation and ``shift`` [m] the rigid axial travel:
after each step the mass-weighted mean of ``u_z`` is moved into ``shift`` (no force changes),
so ``K u`` is evaluated on the deformation only, not on the 0.1-1 m the body travels.

Energies at the half step t_{n+1/2}: ``kinetic_energy = 0.5 v_{n+1/2}.M v_{n+1/2}`` and
``internal_energy = 0.5 u_n.K u_{n+1}`` (the leapfrog's conserved "shadow" strain energy):
their sum is conserved to round-off in free, undamped vibration, and changes per step by exactly
``f_n . (u_{n+1} - u_{n-1}) / 2 = dt f_n . (v_{n+1/2} + v_{n-1/2}) / 2`` under external forces
(the contact work with the mean velocity). The instantaneous ``0.5 u.K u`` is :meth:`strain_energy`.

Axis constraint: ``u_r = 0`` on every node at r = 0. It is imposed by giving those radial
DOFs zero inverse mass (their velocity and displacement stay exactly 0 whatever force they get)
and by removing them from the eigenproblems; without it the hoop energy
``int (u_r/r)^2 2 pi r dA`` would be unbounded at the axis.

Stable step: central difference is stable for ``dt <= 2/omega_max`` (undamped) with
``omega_max^2`` the largest eigenvalue of ``M^-1 K``, computed once (dense for small meshes,
Lanczos otherwise). With damping the limit is ``(2/omega_max)(sqrt(1 + xi^2) - xi)``,
``xi = beta omega_max / 2``. :meth:`ElasticBody.stable_dt` returns ``SAFETY`` times it: 0.9
leaves a 10 % margin for the eigensolver tolerance (1e-8 relative) and for the step-to-step
changes of dt in the coupled loop; it is exact, not an element-size estimate (that estimate,
``min h_e / c_d``, is kept as ``dt_element_estimate`` for comparison).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, ElementVector

from . import axisym
from .body import Body, Surface
from .errors import BodyError
from .geometry import check_mesh, mesh_geometry
from .kernels import bilinear_form, bsr_arrays, csr_arrays, leapfrog_step, surface_update

#: Fraction of the exact central-difference limit used by :meth:`ElasticBody.stable_dt`.
SAFETY = 0.9
#: Eigenproblems with at most this many free DOFs are solved densely (exact, robust).
DENSE_LIMIT = 500


class ElasticBody(Body):
    """An elastic axisymmetric body; build it with ``make_body("elastic", mesh, ...)``."""

    model = "elastic"

    def __init__(self, mesh, *, density=7850.0, mass=None, E=200e9, nu=0.3, damping=0.0):
        check_mesh(mesh)
        self.mesh = mesh
        self.E, self.nu, self.damping = float(E), float(nu), float(damping)
        self._sbasis = sbasis = Basis(mesh, mesh.elem())
        self._vbasis = vbasis = Basis(mesh, ElementVector(mesh.elem()))
        self.geometry = g = mesh_geometry(mesh, sbasis)
        n = self.n_nodes = g.X.shape[0]
        self.volume, self.effective_density, self.node_mass = axisym.body_masses(
            mesh, sbasis, density, mass)                     # node_mass (n,) [kg]
        self._zc0 = axisym.first_moment_z(mesh) / self.volume  # centroid z of the mesh [m]
        self.wave_speed = axisym.dilatational_wave_speed(self.E, self.nu, self.effective_density)

        # node a, component c  <->  vector-basis DOF  dof[a, c]
        dof = np.empty((n, 2), dtype=np.int64)
        for c in range(2):
            for attr in ("nodal_dofs", "facet_dofs", "interior_dofs"):
                sd, vd = getattr(sbasis, attr), getattr(vbasis, attr)
                if sd.size:
                    dof[sd.ravel(), c] = vd[c::2].ravel()
        self._dof = dof.ravel()  # flat node-major index -> vector-basis DOF
        K = axisym.stiffness_matrix(vbasis, self.E, self.nu)
        if not np.array_equal(self._dof, np.arange(2 * n)):
            K = K[self._dof][:, self._dof]
        self.K = (0.5 * (K + K.T)).tocsr()  # exactly symmetric
        self.K.sort_indices()
        self._csr = csr_arrays(self.K)  # for the energies
        self._bsr = bsr_arrays(self.K)  # for the step (2 x 2 node blocks: about 1.5 x faster)

        self.total_mass = float(self.node_mass.sum())
        self.free = np.ones((n, 2), dtype=bool)
        self.free[g.axis_nodes, 0] = False  # u_r = 0 on the axis
        self._inv_m = np.where(self.free, 1.0 / self.node_mass[:, None], 0.0).ravel()
        self._mdof = np.repeat(self.node_mass, 2)

        # state (u, v flat views are what the kernel works on)
        self.X = g.X.copy()  # placed reference configuration (n, 2) [m]
        self.u = np.zeros((n, 2))  # deformation [m]
        self.v = np.zeros((n, 2))  # velocity at the half step [m/s]
        self.shift = 0.0  # rigid axial travel since place() [m]
        self.dt_last = 0.0  # the last step [s] (u_n = u - dt_last v, for the shadow energy)
        self._uf, self._vf = self.u.reshape(-1), self.v.reshape(-1)  # flat views for the kernel
        self._acc = np.zeros(2 * n)
        self._xs = np.empty((g.surface_nodes.size, 2))
        self._vs = np.empty((g.surface_nodes.size, 2))
        self._normals = np.empty((g.segments.shape[0], 2))
        self._smass = self.node_mass[g.surface_nodes].copy()
        self._omega_max = None
        self._centroid_basis = None
        self.dt_element_estimate = _min_element_height(mesh) / self.wave_speed

    # -- set-up ------------------------------------------------------------------------------------
    def place(self, z_tip: float, velocity: float) -> None:
        """Translate the body along z (its deformation kept) so the nose tip is at ``z_tip`` [m];
        every node's velocity becomes (0, velocity) [m/s]. The translated configuration minus the
        deformation is the new reference ``X`` (``fields()['displacement']`` counts from it)."""
        a = self.geometry.nose_node
        self.X[:, 1] += float(z_tip) - (self.X[a, 1] + self.u[a, 1])
        self.shift = 0.0
        self.dt_last = 0.0
        self.v[:] = 0.0
        self.v[:, 1] = float(velocity)

    # -- stepping ----------------------------------------------------------------------------------
    def surface(self) -> Surface:
        g = self.geometry
        surface_update(self.X, self.u, self.shift, self.v, g.surface_nodes, g.segments,
                       self._xs, self._vs, self._normals)
        return Surface(self._xs, self._vs, g.segments, self._normals, self._smass)

    def advance(self, f: np.ndarray, dt: float) -> None:
        """Central-difference step of ``dt`` [s] with ring-total surface forces ``f`` (n_surface, 2) [N]."""
        f = np.asarray(f, dtype=np.float64)
        if f.shape != self._xs.shape:  # the kernel does not bounds-check
            raise ValueError(f"f has shape {f.shape}: the surface forces must be {self._xs.shape}")
        indptr, indices, blocks = self._bsr
        self.shift += leapfrog_step(
            indptr, indices, blocks, self._uf, self._vf, self.geometry.surface_nodes,
            f, self._inv_m, float(dt), self.damping, self._acc, self.node_mass,
        )
        self.dt_last = float(dt)

    def surface_internal_force(self) -> np.ndarray:
        """``-K (u + beta v)`` at the surface nodes (n_surface, 2) [N]: the force of the next step."""
        w = (self.u + self.damping * self.v).reshape(-1)
        return -(self.K @ w).reshape(-1, 2)[self.geometry.surface_nodes]

    def stable_dt(self) -> float:
        """``SAFETY * (2/omega_max) (sqrt(1 + xi^2) - xi)`` [s], omega_max exact (module docstring)."""
        w = self.omega_max()
        xi = 0.5 * self.damping * w
        return SAFETY * (2.0 / w) * (np.sqrt(1.0 + xi * xi) - xi)

    # -- modal analysis ----------------------------------------------------------------------------
    def _reduced_operator(self):
        """``A = M^-1/2 K M^-1/2`` on the free DOFs (sparse, symmetric) and the free-DOF mask."""
        free = self.free.ravel()
        s = 1.0 / np.sqrt(self._mdof[free])
        Kf = self.K[free][:, free]
        return (sp.diags(s) @ Kf @ sp.diags(s)).tocsr(), free

    def omega_max(self) -> float:
        """Largest angular eigenfrequency of the free body (axis-constrained) [rad/s], cached."""
        if self._omega_max is None:
            A, _ = self._reduced_operator()
            n = A.shape[0]
            if n <= DENSE_LIMIT:
                lam = scipy.linalg.eigvalsh(A.toarray(), subset_by_index=[n - 1, n - 1])[0]
            else:
                lam = spla.eigsh(A, k=1, which="LA", tol=1e-8, return_eigenvectors=False)[0]
            self._omega_max = float(np.sqrt(lam))
        return self._omega_max

    def eigenmodes(self, k: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` lowest modes of ``K phi = omega^2 M phi`` (lumped M, axis constrained).

        Returns ``(freq, modes)``: frequencies [Hz] (k,), ascending, the first being the rigid
        axial translation (~0); mode shapes (k, n_nodes, 2), M-orthonormal. Negative rounding-
        level eigenvalues are reported as 0 Hz.
        """
        A, free = self._reduced_operator()
        n = A.shape[0]
        if n <= DENSE_LIMIT:
            lam, y = scipy.linalg.eigh(A.toarray(), subset_by_index=[0, k - 1])
        else:
            sigma = -1e-6 * self.omega_max() ** 2
            lam, y = spla.eigsh(A, k=k, sigma=sigma, which="LM")
            order = np.argsort(lam)
            lam, y = lam[order], y[:, order]
        modes = np.zeros((k, 2 * self.n_nodes))
        modes[:, free] = (y / np.sqrt(self._mdof[free])[:, None]).T
        freq = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
        return freq, modes.reshape(k, self.n_nodes, 2)

    # -- diagnostics -------------------------------------------------------------------------------
    def kinetic_energy(self) -> float:
        return 0.5 * float(np.dot(self.node_mass, np.einsum("ij,ij->i", self.v, self.v)))

    def internal_energy(self) -> float:
        """Shadow strain energy ``0.5 u_n.K u_{n+1}`` [J] at t_{n+1/2} (module docstring); before
        the first step (or after ``place``) it is ``0.5 u.K u``."""
        indptr, indices, data = self._csr
        u_prev = self._uf - self.dt_last * self._vf
        return 0.5 * bilinear_form(indptr, indices, data, u_prev, self._uf)

    def strain_energy(self) -> float:
        """Instantaneous strain energy ``0.5 u.K u`` [J] of the current deformation (>= 0)."""
        indptr, indices, data = self._csr
        return 0.5 * bilinear_form(indptr, indices, data, self._uf, self._uf)

    def internal_force(self) -> np.ndarray:
        """``f_int = -K u`` (n_nodes, 2) [N], ring totals (without damping)."""
        return -(self.K @ self.u.reshape(-1)).reshape(-1, 2)

    def axial_momentum(self) -> float:
        return float(np.dot(self.node_mass, self.v[:, 1]))

    def nose_tip(self) -> tuple[np.ndarray, np.ndarray]:
        a = self.geometry.nose_node
        return self.X[a] + self.u[a] + np.array([0.0, self.shift]), self.v[a].copy()

    def centre_of_mass(self) -> tuple[np.ndarray, np.ndarray]:
        """The reference centroid is the exact ``int z 2 pi r dA / V`` of the mesh (lumped HRZ
        masses do not reproduce first moments); the displacement part is ``sum m u_z / M``."""
        m = self.node_mass
        placed = self.X[0, 1] - self.geometry.X[0, 1]  # translation applied by place()
        z = self._zc0 + placed + self.shift + float(np.dot(m, self.u[:, 1])) / self.total_mass
        vz = float(np.dot(m, self.v[:, 1])) / self.total_mass
        return np.array([0.0, z]), np.array([0.0, vz])

    def get_state(self) -> dict[str, np.ndarray]:
        return {
            "X": self.X.copy(), "u": self.u.copy(), "v": self.v.copy(),
            "shift": np.array([self.shift]), "dt_last": np.array([self.dt_last]),
        }

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        shapes = {"X": self.u.shape, "u": self.u.shape, "v": self.v.shape, "shift": (1,), "dt_last": (1,)}
        for key, shape in shapes.items():
            if key not in state or np.shape(state[key]) != shape:
                raise BodyError(
                    f"state[{key!r}] is missing or not shape {shape}: not a checkpoint of this elastic body"
                )
        self.X[:] = state["X"]
        self.u[:] = state["u"]
        self.v[:] = state["v"]
        self.shift = float(state["shift"][0])
        self.dt_last = float(state["dt_last"][0])

    def element_stress(self) -> np.ndarray:
        """Stress (n_elements, 4) rr, zz, tt, rz [Pa] at the element centroids."""
        if self._centroid_basis is None:
            self._centroid_basis = axisym.element_centroid_basis(self.mesh, ElementVector(self.mesh.elem()))
        cb = self._centroid_basis
        w = np.empty(2 * self.n_nodes)
        w[self._dof] = self.u.reshape(-1)
        field = cb.interpolate(w)
        r = np.asarray(cb.global_coordinates())[0]
        sig = axisym.stress_from_strain(axisym.strain(field, r), self.E, self.nu)
        return np.stack([s[:, 0] for s in sig], axis=1)

    def fields(self) -> dict[str, np.ndarray]:
        stress = self.element_stress()
        disp = self.u.copy()
        disp[:, 1] += self.shift
        return {
            "x": self.X + disp,
            "displacement": disp,
            "velocity": self.v.copy(),
            "stress": stress,
            "von_mises": axisym.von_mises(stress),
        }


def _min_element_height(mesh) -> float:
    """Smallest element height [m]: twice the area over the longest edge (triangles), or the
    shortest edge (quadrilaterals); for P2 meshes the vertex triangle is used."""
    p = mesh.p
    t = mesh.t
    nv = t.shape[0]
    xs = p[:, t]  # (2, nv, n_el)
    edges = xs[:, np.r_[1:nv, 0]] - xs
    lengths = np.sqrt((edges**2).sum(axis=0))  # (nv, n_el)
    if nv == 3:
        e1, e2 = edges[:, 0], -edges[:, 2]
        area = 0.5 * np.abs(e1[0] * e2[1] - e1[1] * e2[0])
        return float((2.0 * area / lengths.max(axis=0)).min())
    return float(lengths.min())
