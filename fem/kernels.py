"""Numba loops of the elastic body: the explicit step (one block-sparse pass), surface gather, energies."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def leapfrog_step(indptr, indices, blocks, u, v, nodes, f, inv_m, dt, beta, acc, node_mass):
    """One central-difference step of ``M a = -K (u + beta v) + f_ext`` with lumped ``M``.

    ``u, v, inv_m, acc`` are flat over the DOFs (2 n_nodes,), DOF ``2a + c`` = node a,
    component c (c = 0: r, c = 1: z). ``indptr, indices, blocks``: the stiffness K [N/m] (ring
    total) in block-sparse rows of 2 x 2 node blocks (scipy BSR, ``blocks`` (n_blocks, 2, 2));
    ``inv_m`` [1/kg] is 0 on constrained DOFs (u_r on the axis), which therefore never move;
    ``acc`` is scratch. ``f`` (n_surface, 2) [N] are the external forces on the mesh nodes
    ``nodes`` (n_surface,). Updates in place: ``v += dt a``, then ``u += dt v``; the forces are
    all computed from the old (u, v) before any velocity changes.

    Then the mass-weighted mean axial displacement ``c = sum m_a u_az / M`` is removed from u_z
    and returned, for the caller to add to the body's rigid shift: K annihilates a uniform u_z
    exactly, so this changes no force, but it keeps u small (deformation only) and the
    round-off of ``K u`` at the level of the strain rather than of the travelled distance.
    """
    n_nodes = indptr.shape[0] - 1
    for i in range(2 * n_nodes):
        acc[i] = 0.0
    for k in range(nodes.shape[0]):
        acc[2 * nodes[k]] = f[k, 0]
        acc[2 * nodes[k] + 1] = f[k, 1]
    for a in range(n_nodes):
        s0 = 0.0
        s1 = 0.0
        for k in range(indptr[a], indptr[a + 1]):
            b = indices[k]
            w0 = u[2 * b] + beta * v[2 * b]
            w1 = u[2 * b + 1] + beta * v[2 * b + 1]
            s0 += blocks[k, 0, 0] * w0 + blocks[k, 0, 1] * w1
            s1 += blocks[k, 1, 0] * w0 + blocks[k, 1, 1] * w1
        acc[2 * a] = (acc[2 * a] - s0) * inv_m[2 * a]
        acc[2 * a + 1] = (acc[2 * a + 1] - s1) * inv_m[2 * a + 1]
    for i in range(2 * n_nodes):
        v[i] += dt * acc[i]
        u[i] += dt * v[i]
    mu = 0.0
    mass = 0.0
    for a in range(n_nodes):
        mu += node_mass[a] * u[2 * a + 1]
        mass += node_mass[a]
    c = mu / mass
    for a in range(n_nodes):
        u[2 * a + 1] -= c
    return c


@njit(cache=True)
def bilinear_form(indptr, indices, data, a, b):
    """``a . K b`` for a CSR matrix K and flat vectors a, b."""
    total = 0.0
    for i in range(a.shape[0]):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * b[indices[k]]
        total += a[i] * s
    return total


@njit(cache=True)
def surface_update(X, u, shift, v, nodes, segments, xs, vs, normals):
    """Gather the surface: ``xs = X[nodes] + u[nodes] + (0, shift)``, ``vs = v[nodes]`` (n_surface, 2),
    and the unit outward normals (m, 2) of the counter-clockwise segments: ``(t_z, -t_r)/|t|``."""
    for k in range(nodes.shape[0]):
        a = nodes[k]
        xs[k, 0] = X[a, 0] + u[a, 0]
        xs[k, 1] = X[a, 1] + (u[a, 1] + shift)
        vs[k, 0] = v[a, 0]
        vs[k, 1] = v[a, 1]
    for s in range(segments.shape[0]):
        tr = xs[segments[s, 1], 0] - xs[segments[s, 0], 0]
        tz = xs[segments[s, 1], 1] - xs[segments[s, 0], 1]
        length = np.sqrt(tr * tr + tz * tz)
        normals[s, 0] = tz / length
        normals[s, 1] = -tr / length


def bsr_arrays(K):
    """``(indptr, indices, blocks)`` of K in 2 x 2 node blocks (int32, int32, float64 (nb, 2, 2))."""
    B = K.tobsr(blocksize=(2, 2))
    B.sort_indices()
    return (
        np.ascontiguousarray(B.indptr, dtype=np.int32),
        np.ascontiguousarray(B.indices, dtype=np.int32),
        np.ascontiguousarray(B.data, dtype=np.float64),
    )


def csr_arrays(K):
    """``(indptr, indices, data)`` of a scipy sparse matrix as contiguous int64/float64 arrays."""
    K = K.tocsr()
    K.sort_indices()
    return (
        np.ascontiguousarray(K.indptr, dtype=np.int32),
        np.ascontiguousarray(K.indices, dtype=np.int32),
        np.ascontiguousarray(K.data, dtype=np.float64),
    )
