"""Wall particles of a body: where they sit in the projectile, how they move, where their forces go.

The SPH side (sph.wall) treats the wall particles as neighbours whose state is extrapolated
from the target. This module attaches them to the body: each wall particle i is bound to a
point ``c_i = (1 - t_i) x_a + t_i x_b`` of one surface segment (a, b) and sits at the depth
``delta_i`` below it along the segment's inward normal,

    x_i = c_i - delta_i n_(ab),     v_wall,i = (1 - t_i) v_a + t_i v_b,

with ``delta = (k + 1/2) dx`` for the layers k = 0, 1, 2 (three layers cover the kernel
support 2 h = 2.26 dx of a target particle at the wall) and a spacing dx along the surface.
A rigid body moves them rigidly; a deformable one carries them with its surface.

Their forces F_i (the target's force on wall particle i, sph.target.Target.wall_forces) go to
the segment's end nodes with the same weights, ``(1 - t_i) F_i`` to a and ``t_i F_i`` to b, so
the body receives exactly minus the force the wall exerts on the target (momentum exact per
step) and the work of the nodal forces is the work of the wall forces at the attachment points.

A deformable body (``spread=True``) takes each wall particle's force over the *patch* of
surface it stands for instead, the arc of length ds (its spacing along the surface, about dx)
centred on its attachment point: node a gets ``P_ia F_i`` with
``P_ia = int N_a r ds / int r ds`` over the patch (N_a the surface's linear shape functions, r
the radius, in the initial configuration: the consistent ring load of a uniform pressure on the
patch; the rows of P sum to 1), and the wall particle moves with the patch's mean velocity
``sum_a P_ia v_a`` (the same weights, so the work identity above still holds; its position
stays bound to its attachment point). With a mesh finer than the
particle spacing, point weights left the surface nodes between two attachment points without
load: the first millimetre of a 1 mm mesh's nose tip, between the axis and the first wall
particle 1.5 mm along a 3 mm lattice, carried nothing, and the elastoplastic tip was drawn
out into a needle 27 mm long at 1126 m/s (peak plastic strain 137) while the nose behind it
blunted. A rigid body keeps the point weights: only the resultant moves it, and its runs stay
the same to the bit. The penalty backstop (coupling.contact) spreads a deformable body's
forces with the same weights (coupling.contact.patch_weights), on the current surface.

``density = m`` (``numerics.wall_density``) spaces them dx / m along the surface instead, at the
same depths, each with 1/m of the area; a wall row's smoothing length follows its area
(sph.target.Target.set_wall, hh = sqrt(A / pi)), so it is 1/sqrt(m) of the default's and a
target-wall pair's (the mean of the two) shrinks, by a quarter at m = 4 next to a particle at
rest. The default m = 1 leaves a spurious axial force on the straight shank (9 / 3 / 2 % of the
projectile's momentum at 3 / 2 / 1.5 mm), which a denser wall halves or better, and holds the
depth about 4 % short of the dense wall's at every spacing (docs/results.md, "The wall's
layout").

Each particle's area in the r-z plane is dx times its spacing along its own layer (the offset
curves of a convex nose are shorter than the surface: the area shrinks with the layer's depth).
Particles outside the body or closer than 0.7 delta to another part of the surface (thin walls,
concave corners) are dropped; those that fall across the axis (near a pointed tip) are kept as
their mirror images (r -> -r, u -> -u, n_r -> -n_r), which the axis mirror of the pair loops
turns back into themselves.

A mirror image does not lie under the segment it was made from: it sits beside the nose flank,
a few millimetres behind the tip. It is bound to the surface point closest to where it sits,
in that segment's frame (``x_i = c_i + u_i tau - w_i n``, its normal fixed in the same frame),
so that its force goes to the nodes beside it. Bound to its own tip segment, the flank's push
on it (forward: the flank particles are behind it) went to the nose-tip nodes, whose ring mass
vanishes on the axis: a deformable body's tip was pulled forward into a spike (measured with
the elastoplastic body at 670 m/s, 3 mm: tip 4.8 mm ahead of its place relative to the centre
of mass after 60 us; 0.1 mm with this binding). A rigid body moves every particle as before
(the positions, normals and velocities agree to round-off; the force sums are unchanged).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from fem.geometry import segment_normals

from .contact import inside_body, patch_weights, segment_neighbours

#: depths of the wall layers below the surface, in spacings
LAYERS = (0.5, 1.5, 2.5)


def _chains(segments: np.ndarray) -> list[list[int]]:
    """Segment indices grouped into chains that follow each other (segment b-node = next a-node;
    the links of coupling.contact.segment_neighbours): open chains from their first segment,
    then any closed ones."""
    segments = np.asarray(segments, dtype=np.int64)
    nxt, prv = segment_neighbours(segments, int(segments.max()) + 1 if len(segments) else 0)
    used = np.zeros(len(segments), bool)
    chains = []
    for k0 in list(np.flatnonzero(prv < 0)) + list(range(len(segments))):
        if used[k0]:
            continue
        chain = []
        k = int(k0)
        while k >= 0 and not used[k]:
            used[k] = True
            chain.append(k)
            k = int(nxt[k])
        chains.append(chain)
    return chains


def _distance_to_surface(p: np.ndarray, xa: np.ndarray, xb: np.ndarray) -> np.ndarray:
    """(P,) shortest distance from points p (P, 2) to the segments xa-xb (M, 2) [m]."""
    e = xb - xa                                             # (M, 2)
    ll = np.maximum(np.einsum("ij,ij->i", e, e), 1e-300)
    rel = p[:, None, :] - xa[None, :, :]                    # (P, M, 2)
    t = np.clip(np.einsum("pmi,mi->pm", rel, e) / ll, 0.0, 1.0)
    d = rel - t[:, :, None] * e[None, :, :]
    return np.sqrt(np.min(np.einsum("pmi,pmi->pm", d, d), axis=1))


def _closest_points(p: np.ndarray, xa: np.ndarray, xb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment index (P,) and position on it t in [0, 1] (P,) of the point of the segments
    xa-xb (M, 2) closest to each point p (P, 2) [m]."""
    e = xb - xa
    ll = np.maximum(np.einsum("ij,ij->i", e, e), 1e-300)
    rel = p[:, None, :] - xa[None, :, :]
    t = np.clip(np.einsum("pmi,mi->pm", rel, e) / ll, 0.0, 1.0)
    d = rel - t[:, :, None] * e[None, :, :]
    k = np.argmin(np.einsum("pmi,pmi->pm", d, d), axis=1)
    return k, t[np.arange(len(p)), k]


def _patch_weights(seg, t, ds, segs, x):
    """(K, n_nodes) sparse patch weights P (module docstring): row i holds
    int N_a r ds / int r ds over the arc of length ds[i] [m] centred on wall particle i's
    attachment point (segment seg[i] at t[i]), shifted to stay inside its chain
    (coupling.contact.patch_weights, which the penalty contact uses too); x (n_nodes, 2) the
    surface nodes [m]. Each row sums to 1."""
    nxt, prv = segment_neighbours(segs, len(x))
    pn = np.empty(256, np.int64)
    pw = np.empty(256)
    rows, cols, vals = [], [], []
    for i in range(len(seg)):
        n = patch_weights(x, segs, nxt, prv, int(seg[i]), float(t[i]), float(ds[i]), pn, pw)
        rows += [i] * n
        cols += pn[:n].tolist()
        vals += pw[:n].tolist()
    return sp.csr_matrix((vals, (rows, cols)), shape=(len(seg), len(x)))


class BodyWall:
    """The wall particles of one body (module docstring).

    surface: the body's ``fem.Surface`` where it is placed; dx: the spacing [m] (the target's
    finest); density: wall particles per spacing along the surface (1: spaced dx, as the
    target's lattice; m: spaced dx / m, each with 1/m of the area, at the layers' depths;
    ``numerics.wall_density``, module docstring). Attributes: ``seg`` (K,) segment index, ``t``
    (K,) position on it [-], ``depth`` (K,) [m], ``area`` (K,) [m^2], ``dx`` (K,) [m]; ``a``,
    ``b`` (K,) the segment's nodes. spread: the patch weights of a deformable body (module
    docstring) instead of the point weights of the attachment point.
    """

    def __init__(self, surface, dx: float, layers=LAYERS, spread: bool = False,
                 density: int = 1) -> None:
        dx = float(dx)
        density = int(density)
        if density < 1:
            raise ValueError(f"density = {density}: the wall particles per spacing must be >= 1")
        x = np.asarray(surface.x, dtype=np.float64)
        segs = np.asarray(surface.segments, dtype=np.int64)
        nrm = segment_normals(x, segs)
        seg_l, t_l, dep_l, area_l, ds_l = [], [], [], [], []
        for chain in _chains(segs):
            xa = x[segs[chain, 0]]
            xb = x[segs[chain, 1]]
            length = np.hypot(*(xb - xa).T)
            cum = np.concatenate([[0.0], np.cumsum(length)])
            total = cum[-1]
            n_s = max(1, int(round(total * density / dx)))
            ds = total / n_s
            s = (np.arange(n_s) + 0.5) * ds
            q = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(chain) - 1)
            t = np.clip((s - cum[q]) / np.maximum(length[q], 1e-300), 0.0, 1.0)
            kk = np.asarray(chain)[q]
            c = (1.0 - t)[:, None] * x[segs[kk, 0]] + t[:, None] * x[segs[kk, 1]]
            for frac in layers:
                delta = frac * dx
                p = c - delta * nrm[kk]
                if len(p) > 1:
                    gap = np.hypot(*np.diff(p, axis=0).T)
                    spacing = np.empty(len(p))
                    spacing[1:-1] = 0.5 * (gap[1:] + gap[:-1])
                    spacing[0] = gap[0]
                    spacing[-1] = gap[-1]
                else:
                    spacing = np.array([ds])
                seg_l.append(kk)
                t_l.append(t)
                dep_l.append(np.full(len(p), delta))
                area_l.append(dx * np.minimum(spacing, ds))
                ds_l.append(np.full(len(p), ds))
        seg = np.concatenate(seg_l)
        t = np.concatenate(t_l)
        depth = np.concatenate(dep_l)
        area = np.concatenate(area_l)
        patch = np.concatenate(ds_l)
        a, b = segs[seg, 0], segs[seg, 1]
        c = (1.0 - t)[:, None] * x[a] + t[:, None] * x[b]
        p = c - depth[:, None] * nrm[seg]
        # points that fall across the axis (near a pointed nose tip) are kept as their mirror
        # images: with the axis mirror of the pair loops they stand for themselves
        flip = p[:, 0] < 0.0
        p[flip, 0] *= -1.0
        keep = (p[:, 0] > 0.0) & (area > 1e-3 * dx * dx)   # (coincident points: no area)
        keep &= inside_body(p, surface)
        dist = _distance_to_surface(p[keep], x[segs[:, 0]], x[segs[:, 1]])
        keep[keep] &= flip[keep] | (dist >= 0.7 * depth[keep])
        self.flip = np.ascontiguousarray(flip[keep])
        self.seg = np.ascontiguousarray(seg[keep])
        self.t = np.ascontiguousarray(t[keep])
        self.depth = np.ascontiguousarray(depth[keep])
        self.area = np.ascontiguousarray(area[keep])
        self.dx = np.full(len(self.seg), dx)
        # the binding in the segment's frame: x = c + u tau - w n, normal = nt tau + nn n
        # (u = 0, w = depth, nt = 0, nn = 1 under the own segment)
        n_keep = len(self.seg)
        self.u, self.w = np.zeros(n_keep), self.depth.copy()
        self.nt, self.nn = np.zeros(n_keep), np.ones(n_keep)
        f = np.flatnonzero(self.flip)
        if f.size:                 # mirror images: bound to the surface point closest to them
            pf = p[keep][f]
            nf = nrm[self.seg[f]] * np.array([-1.0, 1.0])          # their (mirrored) normals
            k, tk = _closest_points(pf, x[segs[:, 0]], x[segs[:, 1]])
            xa, xb = x[segs[k, 0]], x[segs[k, 1]]
            tau = (xb - xa) / np.hypot(*(xb - xa).T)[:, None]
            n = nrm[k]
            rel = pf - ((1.0 - tk)[:, None] * xa + tk[:, None] * xb)
            self.seg[f], self.t[f] = k, tk
            self.u[f] = np.einsum("ij,ij->i", rel, tau)
            self.w[f] = -np.einsum("ij,ij->i", rel, n)
            self.nt[f] = np.einsum("ij,ij->i", nf, tau)
            self.nn[f] = np.einsum("ij,ij->i", nf, n)
        self.a = segs[self.seg, 0]
        self.b = segs[self.seg, 1]
        self._segments = segs
        self._patch = (_patch_weights(self.seg, self.t, patch[keep], segs, x)
                       if spread else None)

    @property
    def spread(self) -> bool:
        """Whether the forces and velocities use the patch weights (module docstring)."""
        return self._patch is not None

    def __len__(self) -> int:
        return len(self.seg)

    def kinematics(self, surface) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (K, 2) [m], the wall's velocity (K, 2) [m/s] and the outward normal (K, 2) of
        the wall particles on the body's current ``surface``."""
        x = surface.x
        v = surface.v
        n = segment_normals(x, self._segments)[self.seg]
        tau = np.column_stack((-n[:, 1], n[:, 0]))      # the segment's unit direction a -> b
        w0 = (1.0 - self.t)[:, None]
        w1 = self.t[:, None]
        c = w0 * x[self.a] + w1 * x[self.b]
        pos = c + self.u[:, None] * tau - self.w[:, None] * n
        nrm = self.nt[:, None] * tau + self.nn[:, None] * n
        if self._patch is not None:
            vel = self._patch @ v
        else:
            vel = w0 * v[self.a] + w1 * v[self.b]
        return pos, vel, nrm

    def nodal_forces(self, f: np.ndarray, n_nodes: int) -> np.ndarray:
        """(n_nodes, 2) ring-total forces on the surface nodes from the forces f (K, 2) [N] on
        the wall particles (linear shape functions of the attachment point, or with ``spread``
        the patch weights; sums equal)."""
        if self._patch is not None:
            if n_nodes != self._patch.shape[1]:
                raise ValueError(f"nodal_forces: the wall was built on {self._patch.shape[1]} "
                                 f"surface nodes, not {n_nodes}")
            return np.asarray(self._patch.T @ f)
        out = np.zeros((n_nodes, 2))
        np.add.at(out, self.a, (1.0 - self.t)[:, None] * f)
        np.add.at(out, self.b, self.t[:, None] * f)
        return out
