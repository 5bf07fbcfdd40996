"""Node-to-particle penalty contact between the projectile surface and the SPH particles.

The projectile's contact surface is a polyline of segments in the (r, z) half-plane (``fem.Surface``);
each SPH particle is a disc of contact radius ``rc_i = thickness dx0_i`` (``thickness`` = 0.25
by default, :class:`ContactParams`; dx0_i the particle's initial lattice spacing). The radius
is fixed, so the spring is conservative: a radius that followed the particle's current spacing
sqrt(m / (rho 2 pi r)) grew and shrank while the spring was loaded (the ring's section shrinks
as it moves out in r, and swells as it unloads), and that pumped energy in that no force had
done work for (measured at 670 m/s: 1.9 % of the projectile's kinetic energy at 3 mm, more than
the damping took; docs/results.md, "The backstop's own energy"). A particle whose
disc overlaps the surface, or whose centre has crossed it, is pushed out along the line joining it to
the closest point ``c`` of the surface:

    g_i   = rc_i - d_i            (centre outside, d_i = |x_i - c|),   g_i = rc_i + d_i  (centre inside)
    k_i   = kappa * mu_i / dt^2   (mass-scaled penalty, mu_i the reduced mass of particle and surface)
    F_n   = max(0, k_i g_i - 2 zeta sqrt(k_i mu_i) v_n)          v_n: normal relative velocity
    F_t   = -min(friction F_n, ...) along the tangential slip (regularised Coulomb)

Because the stiffness scales with ``1/dt^2`` the contact never sets a smaller time step than the SPH
or FE side: the contact oscillator has ``omega dt = sqrt(kappa) < 2`` for every ``kappa < 4``
(LS-DYNA's "soft constraint" idea; docs/physics.md section 5: a stiffness scaled by the target
and contact damping). The force on a particle is applied with the opposite sign to the two
end nodes of its segment, split by the linear shape functions ``(1 - t, t)`` of the closest point, so
the forces balance exactly and the axial momentum of projectile plus target is conserved to round-off.

A deformable body (``spread=True``) takes the force over the *patch* of surface the particle
touches instead, the arc one spacing dx0_i long centred on the closest point (shifted to stay
inside the surface's chain), with the consistent ring-load weights
``P_a = int N_a r ds / int r ds`` (:func:`patch_weights`, the same as the wall particles',
coupling.wall); the surface's velocity there is ``sum_a P_a v_a`` and its mass in the reduced
mass mu_i is the patch's generalised mass ``1 / sum_a P_a^2 / m_a`` (the mass that a force
spread with P accelerates at the rate sum_a P_a a_a). With the closest point's weights the
surface mass at the nose tip was mostly the axis node's, whose ring mass vanishes with r, so the
penalty there was soft: at 3000 m/s, 4 mm and a 2 mm elastic mesh an axis particle got into the
tip for a step (tests/coupling/test_extremes.py). A rigid body keeps the closest point's weights
(only the resultant moves it).

All forces are ring totals [N] (docs/design.md): particle masses are ring masses, and the FE nodal
forces are ring totals too.

Inside/outside: the half-section is closed by the axis, so a ray from a particle towards +r crosses
the (non-axis) surface an odd number of times exactly when the particle is inside the body; the rear
bore (open at the rear) is correctly outside.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit


class ContactResult(NamedTuple):
    """What one contact evaluation produced.

    f_particles: (N, 2) ring-total forces on the particles [N]
    f_nodes:     (n, 2) ring-total forces on the surface nodes [N] (sum equals -sum of f_particles)
    power:       rate of work of the contact forces on the relative motion [W] (<= 0 dissipates/stores)
    n_active:    number of particles in contact
    n_inside:    number of particle centres inside the body
    max_gap:     largest overlap g over the active particles [m]
    """

    f_particles: np.ndarray
    f_nodes: np.ndarray
    power: float
    n_active: int
    n_inside: int
    max_gap: float


@njit(cache=True)
def _closest_on_segment(px, pz, ar, az, br, bz):
    """Closest point of segment a-b to point p. Returns (t in [0, 1], cr, cz, distance)."""
    er = br - ar
    ez = bz - az
    ll = er * er + ez * ez
    t = 0.0
    if ll > 0.0:
        t = ((px - ar) * er + (pz - az) * ez) / ll
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    cr = ar + t * er
    cz = az + t * ez
    dr = px - cr
    dz = pz - cz
    return t, cr, cz, np.sqrt(dr * dr + dz * dz)


@njit(cache=True)
def _seg_length(sx, seg, j):
    """Length of segment j [m]."""
    return np.hypot(sx[seg[j, 1], 0] - sx[seg[j, 0], 0], sx[seg[j, 1], 1] - sx[seg[j, 0], 1])


@njit(cache=True)
def _piece(sx, seg, j, u0, u1, pn, pw, npatch):
    """Add int_{u0}^{u1} N_a r ds and int N_b r ds over the arc [u0, u1] [m] of segment j
    (measured from its node a; two-point Gauss, exact for the linear N r) to the patch's node
    list pn (node indices) and weights pw [m^2]; returns the new list length."""
    if u1 <= u0:
        return npatch
    a = seg[j, 0]
    b = seg[j, 1]
    el = _seg_length(sx, seg, j)
    if el <= 0.0:
        return npatch
    half = 0.5 * (u1 - u0)
    wa = 0.0
    wb = 0.0
    for q in range(2):
        g = 0.5 - 0.5 / np.sqrt(3.0) if q == 0 else 0.5 + 0.5 / np.sqrt(3.0)
        nb = (u0 + g * (u1 - u0)) / el
        r = sx[a, 0] * (1.0 - nb) + sx[b, 0] * nb
        wa += half * (1.0 - nb) * r
        wb += half * nb * r
    for node, w in ((a, wa), (b, wb)):
        found = False
        for q in range(npatch):
            if pn[q] == node:
                pw[q] += w
                found = True
                break
        if not found and npatch < pn.shape[0]:
            pn[npatch] = node
            pw[npatch] = w
            npatch += 1
    return npatch


@njit(cache=True)
def _reach(sx, seg, links, j, need):
    """Arc length available along the segments j, links[j], ... up to ``need`` [m]."""
    got = 0.0
    steps = 0
    while j >= 0 and got < need and steps < seg.shape[0]:
        got += _seg_length(sx, seg, j)
        j = links[j]
        steps += 1
    return min(got, need)


@njit(cache=True)
def patch_weights(sx, seg, nxt, prv, k, t, width, pn, pw):
    """The patch weights of a ring load at the point t of segment k (module docstring): node
    indices pn[:n] and weights pw[:n] = int N_a r ds / int r ds over the arc of length
    ``width`` [m] centred on the point, shifted to stay inside the surface's chain (the whole
    chain if it is shorter). nxt, prv (M,) the next and the previous segment of each (-1 at a
    chain's end, :func:`segment_neighbours`); sx (n, 2) node positions [m]; pn, pw work arrays
    (their length caps the patch's nodes). Returns n (0 if the arc has no ring weight)."""
    el = _seg_length(sx, seg, k)
    sc = t * el
    half = 0.5 * width
    back = min(sc, half) + _reach(sx, seg, prv, prv[k], max(half - sc, 0.0))
    fwd = min(el - sc, half) + _reach(sx, seg, nxt, nxt[k], max(half - (el - sc), 0.0))
    need_back, need_fwd = half, half
    if back < half:
        need_fwd = width - back
    if fwd < half:
        need_back = width - fwd
    n = _piece(sx, seg, k, max(sc - need_back, 0.0), min(sc + need_fwd, el), pn, pw, 0)
    rem = need_back - sc                    # still to cover behind node a
    j = prv[k]
    while rem > 0.0 and j >= 0 and n < pn.shape[0]:
        lj = _seg_length(sx, seg, j)
        n = _piece(sx, seg, j, max(lj - rem, 0.0), lj, pn, pw, n)
        rem -= lj
        j = prv[j]
    rem = need_fwd - (el - sc)              # still to cover beyond node b
    j = nxt[k]
    while rem > 0.0 and j >= 0 and n < pn.shape[0]:
        lj = _seg_length(sx, seg, j)
        n = _piece(sx, seg, j, 0.0, min(rem, lj), pn, pw, n)
        rem -= lj
        j = nxt[j]
    tot = 0.0
    for q in range(n):
        tot += pw[q]
    if not tot > 0.0:
        return 0
    for q in range(n):
        pw[q] /= tot
    return n


@njit(cache=True)
def contact_loop(px, pv, pm, prc, cand, sx, sv, seg, nrm, smass, rigid_mass,
                 kappa, zeta, friction, v_reg, dt, fp, fs, spread, pwidth, nxt, prv):
    """Penalty contact forces for the candidate particles (serial: it scatters onto the nodes).

    px, pv (N, 2) particle positions [m] and velocities [m/s]; pm (N,) ring masses [kg];
    prc (N,) contact radii [m]; cand (K,) candidate particle indices;
    sx, sv (n, 2) surface nodes and velocities; seg (M, 2) node indices; nrm (M, 2) outward normals;
    smass (n,) lumped ring mass of each surface node [kg]; rigid_mass > 0 for a rigid body (its total
    mass, used as the surface mass), <= 0 for a deformable one; kappa penalty factor [-]; zeta damping
    ratio [-]; friction Coulomb coefficient [-]; v_reg slip-velocity regularisation [m/s]; dt [s].
    fp (N, 2) and fs (n, 2) are zeroed by the caller and accumulated here [N].
    spread: a deformable body's patch weights (module docstring), else the closest point's;
    pwidth (N,) the patch width of each particle [m] (its initial spacing); nxt, prv (M,) the
    segments' neighbours (:func:`segment_neighbours`; read only with ``spread``).

    Returns (power [W], n_active, n_inside, max_gap [m]).
    """
    power = 0.0
    n_active = 0
    n_inside = 0
    max_gap = 0.0
    nseg = seg.shape[0]
    inv_dt2 = 1.0 / (dt * dt)
    pn = np.empty(64, np.int64)         # a patch's nodes and weights (deformable body)
    pw = np.empty(64)
    for q in range(cand.shape[0]):
        i = cand[q]
        x0 = px[i, 0]
        x1 = px[i, 1]
        best = 1e300
        kbest = -1
        tbest = 0.0
        cr_b = 0.0
        cz_b = 0.0
        crossings = 0
        for k in range(nseg):
            a = seg[k, 0]
            b = seg[k, 1]
            ar = sx[a, 0]
            az = sx[a, 1]
            br = sx[b, 0]
            bz = sx[b, 1]
            # ray from the particle towards +r
            if (az > x1) != (bz > x1):
                rcross = ar + (x1 - az) * (br - ar) / (bz - az)
                if rcross > x0:
                    crossings += 1
            t, cr, cz, d = _closest_on_segment(x0, x1, ar, az, br, bz)
            if d < best:
                best = d
                kbest = k
                tbest = t
                cr_b = cr
                cz_b = cz
        if kbest < 0:
            continue
        inside = (crossings % 2) == 1
        rc = prc[i]
        if inside:
            gap = rc + best
        else:
            gap = rc - best
        if gap <= 0.0:
            continue
        # direction pushing the particle out of the body
        if best > 1e-12 * rc:
            if inside:
                nr = (cr_b - x0) / best
                nz = (cz_b - x1) / best
            else:
                nr = (x0 - cr_b) / best
                nz = (x1 - cz_b) / best
        else:
            nr = nrm[kbest, 0]
            nz = nrm[kbest, 1]
        a = seg[kbest, 0]
        b = seg[kbest, 1]
        t = tbest
        npatch = 0
        if spread:
            npatch = patch_weights(sx, seg, nxt, prv, kbest, t, pwidth[i], pn, pw)
        if npatch > 0:          # a deformable body: the patch's velocity and generalised mass
            vsr = 0.0
            vsz = 0.0
            inv_ms = 0.0
            for q in range(npatch):
                vsr += pw[q] * sv[pn[q], 0]
                vsz += pw[q] * sv[pn[q], 1]
                inv_ms += pw[q] * pw[q] / smass[pn[q]]
            ms = 1.0 / inv_ms
        else:
            vsr = (1.0 - t) * sv[a, 0] + t * sv[b, 0]
            vsz = (1.0 - t) * sv[a, 1] + t * sv[b, 1]
            if rigid_mass > 0.0:
                ms = rigid_mass
            else:
                ms = (1.0 - t) * smass[a] + t * smass[b]
        vrr = pv[i, 0] - vsr
        vrz = pv[i, 1] - vsz
        vn = vrr * nr + vrz * nz
        mi = pm[i]
        mu = mi * ms / (mi + ms)
        k_pen = kappa * mu * inv_dt2
        fn = k_pen * gap - 2.0 * zeta * np.sqrt(k_pen * mu) * vn
        if fn <= 0.0:
            continue
        fr = fn * nr
        fz = fn * nz
        if friction > 0.0:
            vtr = vrr - vn * nr
            vtz = vrz - vn * nz
            vt = np.sqrt(vtr * vtr + vtz * vtz)
            if vt > 0.0:
                scale = friction * fn / np.sqrt(vt * vt + v_reg * v_reg)
                fr -= scale * vtr
                fz -= scale * vtz
        fp[i, 0] += fr
        fp[i, 1] += fz
        if npatch > 0:
            for q in range(npatch):
                fs[pn[q], 0] -= pw[q] * fr
                fs[pn[q], 1] -= pw[q] * fz
        else:
            fs[a, 0] -= (1.0 - t) * fr
            fs[a, 1] -= (1.0 - t) * fz
            fs[b, 0] -= t * fr
            fs[b, 1] -= t * fz
        power += fr * vrr + fz * vrz
        n_active += 1
        if inside:
            n_inside += 1
        if gap > max_gap:
            max_gap = gap
    return power, n_active, n_inside, max_gap


@dataclass(frozen=True)
class ContactParams:
    """Contact settings.

    kappa: penalty factor [-], the contact oscillator's (omega dt)^2; 0 < kappa < 1 keeps it well
        inside the explicit stability limit (omega dt < 2).
    zeta: fraction of critical damping of the contact oscillator [-].
    friction: Coulomb coefficient [-] (0: frictionless).
    v_reg: slip velocity below which friction is regularised [m/s].
    thickness: contact radius of a particle as a fraction of its initial spacing dx0 [-]; 0.5
        makes the particle's square of material touch the surface; smaller values make the
        effective projectile less fat at coarse spacings (see docs/results.md).
    travel: the projectile may cross at most this fraction of the finest spacing per step [-]
        (:meth:`Contact.stable_dt`).
    """

    kappa: float = 0.2
    zeta: float = 0.5
    friction: float = 0.0
    v_reg: float = 0.1
    thickness: float = 0.25
    travel: float = 0.125


class Contact:
    """Penalty contact between one body surface and the SPH particles (see module docstring).

    ``forces(x, v, m, spacing, surface, dt, rigid_mass)`` returns a :class:`ContactResult`; the
    caller applies ``f_particles`` to the target and ``f_nodes`` to the body before both advance
    by the same ``dt``. The particle masses are ring masses in axisymmetric geometry (per unit
    length in planar); the law itself does not depend on the geometry.
    """

    def __init__(self, params: ContactParams = ContactParams()):
        self.params = params

    def stable_dt(self, surface, dx_min: float) -> float:
        """The contact's step limit [s]: the projectile may cross at most ``travel`` (0.125, half
        the default contact radius) of the finest spacing per step, dt <= travel dx_min / |v_body|,
        v_body the mass-weighted mean surface velocity.

        Its stiffness sets no limit (it scales with 1/dt^2); this travel limit matters only
        where the projectile outruns the SPH step, which is computed from the particles (those
        ahead of the nose are at rest): measured, without it particle centres end a step inside
        the nose at 2000-3000 m/s and CFL >= 0.6, at 3000 m/s and 2 mm from CFL 0.4, and at
        1126 m/s, 2 mm and CFL 0.8 (docs/stability.md). At CFL 0.3 it is inactive
        below about 1000 m/s. surface: ``fem.Surface``; dx_min: the finest spacing [m].
        """
        # the body's mean (mass-weighted) surface velocity: an elastic body's nodes ring, and
        # their peak speed (up to 83 km/s at 3000 m/s) would make the step jitter and the run
        # gain energy (measured: energy error 0.35 against 7e-4)
        m = surface.mass
        if not len(m):
            return np.inf
        v = np.sum(m[:, None] * surface.v, axis=0) / np.sum(m)
        speed = float(np.hypot(v[0], v[1]))
        if speed <= 0.0:
            return np.inf
        return self.params.travel * dx_min / speed

    def candidates(self, x: np.ndarray, rc: np.ndarray, surface, dt: float) -> np.ndarray:
        """Indices of particles whose disc may touch the surface: inside its bounding box grown by
        the largest contact radius plus the distance either side can travel in one step."""
        sx = surface.x
        vmax = float(np.max(np.abs(surface.v))) if len(surface.v) else 0.0
        grow = 2.0 * float(rc.max(initial=0.0)) + 2.0 * vmax * dt
        lo = sx.min(axis=0) - grow
        hi = sx.max(axis=0) + grow
        mask = (x[:, 0] >= lo[0]) & (x[:, 0] <= hi[0]) & (x[:, 1] >= lo[1]) & (x[:, 1] <= hi[1])
        return np.flatnonzero(mask).astype(np.int64)

    def forces(self, x: np.ndarray, v: np.ndarray, m: np.ndarray, spacing: np.ndarray, surface,
               dt: float, rigid_mass: float = 0.0, spread: bool = False) -> ContactResult:
        """Contact forces for one step.

        x, v (N, 2) particle positions [m] and velocities [m/s]; m (N,) ring masses [kg];
        spacing (N,) the particles' initial lattice spacings dx0 [m] (the contact radius is
        ``thickness * spacing``); surface: ``fem.Surface``; dt: the step [s];
        rigid_mass: total body mass for a rigid body [kg], 0 for a deformable one;
        spread: a deformable body's patch weights (module docstring) instead of the closest
        point's.
        """
        p = self.params
        spacing = np.asarray(spacing, dtype=np.float64)
        rc = p.thickness * spacing
        cand = self.candidates(x, rc, surface, dt)
        fp = np.zeros_like(x)
        fs = np.zeros_like(surface.x)
        if cand.size == 0:
            return ContactResult(fp, fs, 0.0, 0, 0, 0.0)
        seg = surface.segments
        spread = bool(spread and rigid_mass <= 0.0)
        if spread:
            nxt, prv = segment_neighbours(seg, len(surface.x))
        else:
            nxt = prv = np.empty(0, dtype=np.int64)
        power, n_active, n_inside, max_gap = contact_loop(
            x, v, m, rc, cand, surface.x, surface.v, seg, surface.normals,
            surface.mass, float(rigid_mass), p.kappa, p.zeta, p.friction, p.v_reg, dt, fp, fs,
            spread, spacing, nxt, prv)
        return ContactResult(fp, fs, power, n_active, n_inside, max_gap)

    def count_inside(self, x: np.ndarray, surface) -> int:
        """Number of particle centres inside the body (for tests and diagnostics)."""
        return int(np.count_nonzero(inside_body(x, surface)))


def segment_neighbours(segments: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """(M,) index of the segment that follows each segment (its b node is the other's a node)
    and of the one before it, -1 at the end of a chain."""
    segments = np.asarray(segments, dtype=np.int64)
    ids = np.arange(len(segments), dtype=np.int64)
    starts = np.full(n_nodes, -1, dtype=np.int64)
    ends = np.full(n_nodes, -1, dtype=np.int64)
    starts[segments[:, 0]] = ids
    ends[segments[:, 1]] = ids
    return starts[segments[:, 1]], ends[segments[:, 0]]


def inside_body(x: np.ndarray, surface) -> np.ndarray:
    """Boolean (N,): is each point (r, z) inside the body's half-section? Vectorised ray casting."""
    sx = surface.x
    a = sx[surface.segments[:, 0]]
    b = sx[surface.segments[:, 1]]
    out = np.zeros(len(x), dtype=bool)
    for k in range(len(a)):
        az, bz = a[k, 1], b[k, 1]
        if az == bz:
            continue
        straddle = (az > x[:, 1]) != (bz > x[:, 1])
        rcross = a[k, 0] + (x[:, 1] - az) * (b[k, 0] - a[k, 0]) / (bz - az)
        out ^= straddle & (rcross > x[:, 0])
    return out
