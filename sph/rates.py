"""SPH particle loops (numba): per-particle preparation, velocity gradient, pair forces.

The pair loops run ``prange`` over particles i and write row i only; neighbour rows are sorted by
j (sph.neighbours), so the sums do not depend on the thread count. The per-particle loops are
parallel too (each writes its own row); the reductions (energies, momentum, the viscous work) are
serial numba loops in index order, never numpy's BLAS-backed dot (see :func:`weighted_sum`).

Discrete equations (Song & Cai 2003 eqs. 4-5 and 8-15, re-derived; docs/physics.md section 2)
------------------------------------------------------------------------------------------------
Particles are rings (axisymmetric) of mass m_i = rho_i V_i, ring volume V_i = w_i A_i with the
ring weight w_i = 2 pi r_i and A_i the area in the r-z plane (planar: w_i = 1, V_i = A_i);
eta_i = m_i / A_i = w_i rho_i is the ring density. Pair weight om_ij = (w_i + w_j) / 2.

Strain rate (eqs. 10-15 in difference form) with the kernel-gradient correction C_i, so that it
is exact for every linear velocity field (in the bulk, next to the axis and at the mirror wall):

    (grad v)_i = sum_j (A_j om_ij / w_i) (v_j - v_i) (x) C_i grad_i W_ij,
    M_i = sum_j (A_j om_ij / w_i) (x_j - x_i) (x) grad_i W_ij,   C_i = (1 - b_i) I + b_i M_i^-T,
    b_i = 1 for det M_i >= DET_HI, smoothly -> 0 at det M_i <= DET_LO (free corners; full
          correction there would stiffen a particle beyond the CFL limit),
    d_rr = du/dr, d_zz = dv/dz, d_rz = 1/2 (du/dz + dv/dr), w_rz = 1/2 (du/dz - dv/dr),
    d_tt = u_i / r_i  (the ring's own hoop rate; eq. 13 is a kernel-smoothed version of it).

Forces: the exact transpose (conjugate) of that operator, so that the forces do precisely the
work the stress does on the strain rate, sum_i m_i a_i . v_i = -sum_i V_i sigma_i : d_i (tested
to 1e-11). This is what keeps the scheme stable and energy-consistent: non-conjugate pairings
(e.g. the ring-density form of eqs. 4-5 with these strain rates, or a hoop force that is not the
transpose of d_tt) have a growing shear mode at the axis. With S_i = sigma_i C_i (in-plane 2x2):

    a_i = sum_j (A_j / eta_i) [om_ij (S_i + S_j) - Q_ij (w_i + w_j) I
                               + f_ij^n om_ij (R_i + R_j)] . grad_i W_ij
          - e_r 2 pi sigma_tt,i / eta_i                (the hoop ring force -2 pi A_i sigma_tt,i)

The bracket is symmetric in i, j and grad_i W_ij antisymmetric: m_i a_ij = -m_j a_ji, so
z-momentum (planar: both components) is conserved pair by pair to round-off. In the bulk
(uniform C) a uniform stress with sigma_rr = sigma_tt, sigma_rz = 0 gives exactly zero force,
and a linear stress field gives the exact divergence.

Artificial viscosity (eqs. 8-9, the quadratic term corrected to C_Q rho mu^2):
    mu_ij = h_ij (v_ij . x_ij) / (r_ij^2 + eps h_ij^2),
    Q_ij = C_L rho_ij c_ij |mu_ij| + C_Q rho_ij mu_ij^2  for v_ij . x_ij < 0 (else 0),
rho_ij, c_ij the pair means; Q is added to the normal in-plane stress of both particles (not
corrected), and heats the pair equally: de_i/dt += 1/2 sum_j (A_j / eta_i) Q_ij (w_i + w_j)
v_ij . grad_i W_ij (>= 0; the viscous forces remove exactly this kinetic energy).

Artificial stress (Gray, Monaghan & Swift 2001), optional: R_i = -eps_as (positive principal
parts of the in-plane stress sigma_i) rotated back; f_ij = W(r_ij, h_ij) / W(dp_ij, h_ij), dp_ij
the mean initial spacing, exponent n.

Mirror particles (docs/physics.md section 2, boundaries): the axis r = 0 (and, if confined,
the outer wall r = R) is a symmetry line. Every neighbour j (and i itself) has an image j' at r -> -r_j (or 2R - r_j)
with u -> -u and the in-plane tensors reflected (s_rz, S_rz, S_zr, R_rz -> minus), the same
mass, density and area, and the ring weight continued linearly through the mirror (w_j' = -w_j
at the axis, 4 pi R - w_j at the wall; planar: w_j). Images enter the rates of real particles
only and are never integrated; an image of j can be within reach of i only if j is, so the real
neighbour list suffices. In the force the image pair carries the transpose terms of both
stencils, (A_j / eta_i) [om(i, j') S_i + om(j, i') S_j'] . grad_i W(x_i - x_j'), so the (i, j')
and (j, i') z-forces cancel exactly (a frictionless mirror; radial momentum goes to the mirror).
With the linearly continued weights the corrected gradient stays exact next to the axis. The one
residual: the image pairs carry no force for an isotropic stress (om(i, j') = -om(j, i') at the
axis), which leaves 0.025 p / (rho dx) of radial force at r = dx/2 under a uniform pressure p
(static strain error ~0.025 p / (rho c^2)).
"""

import math

import numpy as np
from numba import njit, prange

from .kernel import dw_cubic, grad_pair, w_cubic
from .wall import pair_active, wall_grad_pair, wall_pair

TWO_PI = 2.0 * math.pi

# ----------------------------------------------------------------------------- the packed row
# Columns of the packed per-particle array pk (N, NPK) that :func:`prepare_loop` writes and the
# pair loops read (numba treats these module integers as compile-time constants). The gradient
# loop reads only PK_R .. PK_A, the first 7 (one 64-byte cache line; keep them first).
PK_R = 0          # r (planar: x) [m]
PK_Z = 1          # z (planar: y) [m]
PK_U = 2          # u = v_r [m/s]
PK_V = 3          # v = v_z [m/s]
PK_HH = 4         # hh = sqrt(A / pi), half the particle's share of h_ij [m]
PK_W = 5          # ring weight w = 2 pi reff (planar: 1) [m or -]
PK_A = 6          # A, area in the r-z plane [m^2]
PK_M = 7          # m, ring mass [kg]
PK_RHO = 8        # rho [kg/m^3]
PK_C = 9          # sound speed c [m/s]
PK_DX0 = 10       # initial spacing dx0 [m] (artificial stress: dp_ij)
PK_S_RR = 11      # S = sigma C, the corrected in-plane stress (rr, rz, zr, zz) [Pa]
PK_S_RZ = 12
PK_S_ZR = 13
PK_S_ZZ = 14
PK_AS_RR = 15     # artificial stress R (rr, zz, rz) [Pa] (0 without it)
PK_AS_ZZ = 16
PK_AS_RZ = 17
PK_ETA = 18       # ring density eta = w rho [kg/m^2 or kg/m^3]
PK_C_RR = 19      # the gradient correction C (rr, rz, zr, zz) [-]
PK_C_RZ = 20
PK_C_ZR = 21
PK_C_ZZ = 22
PK_FV = 23        # viscosity factor f_i: the pair viscosity is scaled by (f_i + f_j) / 2 [-]
NPK = 24
"""Columns of the packed per-particle array of :func:`prepare_loop` (the PK_* constants)."""
WALL_NR = PK_AS_RR   # a wall row (sph.wall) holds the wall's outward normal in the columns that
WALL_NZ = PK_AS_ZZ   # a real row gives the artificial stress (wall rows have none)
# numerics.wall_stress = "extrapolated" (sph.wall, "The extrapolated normal stress"), in columns
# a wall row does not use otherwise:
WALL_SNN = PK_S_RR   # n.S.n of the target stress extrapolated to it [Pa] (wall_stress_loop)
WALL_ISW = PK_AS_RZ  # 1 / sum_j W_wj, the normalisation of that average [m^2] (0: no neighbour)
WALL_X = PK_S_RZ     # X_w, the power sum of its direct pairs [m^3/s] (wall_stress_loop)


@njit(cache=True, parallel=True)
def wall_stress_loop(pk, idx, cnt, n_real, flux):
    """The target's normal stress extrapolated to each wall row w (sph.wall, "The extrapolated
    normal stress"): the Shepard average S_w,nn = sum_j W_wj n.S_j.n / sum_j W_wj over its
    target neighbours j within 2 h_wj (direct pairs, no mirror images; W the cubic spline,
    S_j = sigma_j C_j as packed by :func:`prepare_loop`, n the wall's normal) into WALL_SNN
    [Pa], and 1 / sum_j W_wj into WALL_ISW [m^2] (both 0 without a neighbour).

    flux (the strain-rate pass): also the power sum X_w = sum_f A_f A_w om_fw g_n (v_f - V_w).n
    of w's active direct pairs (g = grad_f W(x_f - x_w), g_n = g.n, om_fw = (w_f + w_w) / 2)
    into WALL_X [m^3/s]: the power of the extrapolated halves of w's pairs is S_w,nn X_w, which
    the strain rates of the particles that make up S_w give back (:func:`_wall_gradient`).
    Call after the neighbour list and the target rows are current; each wall row is written by
    its own iteration."""
    n = pk.shape[0]
    for i in prange(n_real, n):
        nr = pk[i, WALL_NR]
        nz = pk[i, WALL_NZ]
        ri = pk[i, PK_R]
        zi = pk[i, PK_Z]
        hi = pk[i, PK_HH]
        sw = 0.0
        snn = 0.0
        for kk in range(cnt[i]):
            j = idx[i, kk]
            if j >= n_real:
                break                            # sorted rows: the wall neighbours come last
            h = hi + pk[j, PK_HH]
            dz = zi - pk[j, PK_Z]
            dxr = ri - pk[j, PK_R]
            d = math.sqrt(dxr * dxr + dz * dz)
            if d >= 2.0 * h:
                continue
            wk = w_cubic(d, h)
            snn += wk * (nr * (pk[j, PK_S_RR] * nr + pk[j, PK_S_RZ] * nz)
                         + nz * (pk[j, PK_S_ZR] * nr + pk[j, PK_S_ZZ] * nz))
            sw += wk
        if sw > 0.0:
            pk[i, WALL_SNN] = snn / sw
            pk[i, WALL_ISW] = 1.0 / sw
        else:
            pk[i, WALL_SNN] = 0.0
            pk[i, WALL_ISW] = 0.0
        if not flux:
            continue
        uw = pk[i, PK_U]
        vw = pk[i, PK_V]
        wi = pk[i, PK_W]
        ai = pk[i, PK_A]
        bnn = pk[i, WALL_SNN]
        xs = 0.0
        for kk in range(cnt[i]):
            j = idx[i, kk]
            if j >= n_real:
                break
            h = hi + pk[j, PK_HH]
            dz = pk[j, PK_Z] - zi                # x_f - x_w
            dxr = pk[j, PK_R] - ri
            if dz * dz + dxr * dxr >= 4.0 * h * h:
                continue
            uf = pk[j, PK_U]
            vf = pk[j, PK_V]
            if not pair_active(uf, vf, uw, vw, nr, nz, pk[j, PK_S_RR], pk[j, PK_S_RZ],
                               pk[j, PK_S_ZR], pk[j, PK_S_ZZ], True, bnn):
                continue
            inside, gr, gz = grad_pair(dxr, dz, h, pk[j, PK_A] * ai * 0.5 * (wi + pk[j, PK_W]))
            if not inside:
                continue
            xs += (gr * nr + gz * nz) * ((uf - uw) * nr + (vf - vw) * nz)
        pk[i, WALL_X] = xs

DET_LO = 0.3
DET_HI = 0.5
"""The kernel-gradient correction is blended in between det(M_i) = DET_LO (none: free corners
and faces, where a full correction would stiffen the particle beyond the CFL limit) and DET_HI
(full; the bulk has det M = 0.977, next to the axis with the mirror images 1.0-1.2) [-]."""


@njit(cache=True, parallel=True)
def prepare_loop(x, v, m, rho, c, p, s, dx0, cm, axisym, r_floor, use_as, as_eps,
                 area, hh, reff, pk, h_density, hh_coef):
    """Per-particle quantities at the current state (writes row i of every output).

    x (N, 2) [m], v (N, 2) [m/s], m (N,) [kg], rho (N,), c (N,) [m/s], p (N,) [Pa], s (N, 4) [Pa],
    dx0 (N,) [m], cm (N, 4) the gradient correction C_i (rr, rz, zr, zz) of the last
    :func:`gradient_loop`; axisym: bool; r_floor: the radius in the ring factors is
    max(r, r_floor dx0) [-]; use_as, as_eps: artificial stress switch and epsilon.
    Outputs: area (N,) A [m^2], hh (N,) sqrt(A/pi) [m], reff (N,) [m], and pk (N, NPK), packed
    per particle for the pair loops, columns PK_* (module constants; the gradient loop reads only
    the first 7, one cache line). PK_FV, the viscosity factor, is set to 1 here; a viscosity
    switch overwrites it before the force loop (:func:`viscosity_switch_loop`).
    """
    n = x.shape[0]
    for i in prange(n):
        if axisym:
            re = max(x[i, 0], r_floor * dx0[i])
            wgt = TWO_PI * re
        else:
            re = 1.0
            wgt = 1.0
        a = m[i] / (wgt * rho[i])
        area[i] = a
        if h_density:
            hh[i] = hh_coef[i] / math.sqrt(rho[i])     # follows the density, not the ring area
        else:
            hh[i] = math.sqrt(a / math.pi)
        reff[i] = re
        srr = s[i, 0] - p[i]
        szz = s[i, 1] - p[i]
        srz = s[i, 3]
        c00 = cm[i, 0]
        c01 = cm[i, 1]
        c10 = cm[i, 2]
        c11 = cm[i, 3]
        pk[i, PK_S_RR] = srr * c00 + srz * c10
        pk[i, PK_S_RZ] = srr * c01 + srz * c11
        pk[i, PK_S_ZR] = srz * c00 + szz * c10
        pk[i, PK_S_ZZ] = srz * c01 + szz * c11
        if use_as:
            # principal values of the in-plane stress [[srr, srz], [srz, szz]]
            mean = 0.5 * (srr + szz)
            half = 0.5 * (srr - szz)
            rad = math.sqrt(half * half + srz * srz)
            l1 = mean + rad
            l2 = mean - rad
            if rad > 0.0:
                th = 0.5 * math.atan2(srz, half)
                cs = math.cos(th)
                sn = math.sin(th)
            else:
                cs = 1.0
                sn = 0.0
            r1 = -as_eps * l1 if l1 > 0.0 else 0.0
            r2 = -as_eps * l2 if l2 > 0.0 else 0.0
            pk[i, PK_AS_RR] = r1 * cs * cs + r2 * sn * sn
            pk[i, PK_AS_ZZ] = r1 * sn * sn + r2 * cs * cs
            pk[i, PK_AS_RZ] = (r1 - r2) * cs * sn
        else:
            pk[i, PK_AS_RR] = 0.0
            pk[i, PK_AS_ZZ] = 0.0
            pk[i, PK_AS_RZ] = 0.0
        pk[i, PK_R] = x[i, 0]
        pk[i, PK_Z] = x[i, 1]
        pk[i, PK_U] = v[i, 0]
        pk[i, PK_V] = v[i, 1]
        pk[i, PK_M] = m[i]
        pk[i, PK_W] = wgt
        pk[i, PK_RHO] = rho[i]
        pk[i, PK_C] = c[i]
        pk[i, PK_DX0] = dx0[i]
        pk[i, PK_A] = a
        pk[i, PK_HH] = hh[i]
        pk[i, PK_ETA] = wgt * rho[i]
        pk[i, PK_C_RR] = c00
        pk[i, PK_C_RZ] = c01
        pk[i, PK_C_ZR] = c10
        pk[i, PK_C_ZZ] = c11
        pk[i, PK_FV] = 1.0               # no switch; viscosity_switch_loop overwrites it


@njit(cache=True, parallel=True)
def wall_rows_loop(pk, n_real, xw, vw, nw, aw, dxw, rho_ref, axisym, r_floor):
    """Write the wall rows n_real + k of the packed array pk (row layout of
    sph.rates.prepare_loop; the wall's velocity in columns 2-3, its normal in WALL_NR, WALL_NZ,
    C = I, no stress: a target-wall pair uses the target particle's stress and its free-slip
    reflection, sph.wall).

    xw (K, 2) positions [m]; vw (K, 2) the wall's velocity [m/s]; nw (K, 2) unit outward
    normal [-]; aw (K,) area in the r-z plane [m^2]; dxw (K,) spacing [m]; rho_ref a density
    [kg/m^3] that only scales eta (it cancels in the force); axisym; r_floor as in
    prepare_loop. Each row k is written by its own iteration.
    """
    for k in prange(xw.shape[0]):
        i = n_real + k
        ri = xw[k, 0]
        if axisym:
            wgt = TWO_PI * max(ri, r_floor * dxw[k])
        else:
            wgt = 1.0
        for col in range(pk.shape[1]):
            pk[i, col] = 0.0
        pk[i, PK_R] = ri
        pk[i, PK_Z] = xw[k, 1]
        pk[i, PK_U] = vw[k, 0]
        pk[i, PK_V] = vw[k, 1]
        pk[i, PK_HH] = math.sqrt(aw[k] / math.pi)
        pk[i, PK_W] = wgt
        pk[i, PK_A] = aw[k]
        pk[i, PK_M] = wgt * rho_ref * aw[k]
        pk[i, PK_RHO] = rho_ref
        pk[i, PK_DX0] = dxw[k]
        pk[i, WALL_NR] = nw[k, 0]
        pk[i, WALL_NZ] = nw[k, 1]
        pk[i, PK_ETA] = wgt * rho_ref
        pk[i, PK_C_RR] = 1.0
        pk[i, PK_C_ZZ] = 1.0


@njit(cache=True, inline="always")
def _mirror_image(side, ri, rj, wi, wj, h, axisym, r_wall, ww):
    """The image j' of particle j across the axis r = 0 (side 0) or the confined wall r = r_wall
    (side 1), as seen from i; shared by :func:`force_loop` and :func:`gradient_loop`.

    Returns (in_reach, dxr, wim, wjm): in_reach is False when the radial distance alone is
    >= 2 h (no kernel overlap); dxr = r_i - r_j' (axis r_j' = -r_j, wall r_j' = 2 r_wall - r_j)
    [m]; wim, wjm the ring weights of the images i', j', continued linearly through the mirror
    (axis -w, wall ww - w with ww = 4 pi r_wall; planar w) [m or -].
    """
    if side == 0:
        dxr = ri + rj
        in_reach = not dxr >= 2.0 * h
        wjm = -wj if axisym else wj
        wim = -wi if axisym else wi
    else:
        dxr = ri + rj - 2.0 * r_wall
        in_reach = not -dxr >= 2.0 * h
        wjm = ww - wj if axisym else wj
        wim = ww - wi if axisym else wi
    return in_reach, dxr, wim, wjm


@njit(cache=True)
def _pair(dxr, dz, h, uir, uiz, ujr, ujz, p0, p1, p2, p3, r0, r1, r2, wsum, aj_eta,
          rho_ij, c_ij, dp, c_l, c_q, eps, use_as, as_n):
    """One pair (i, j or an image of j): returns (a_r, a_z, de_visc, |mu|, av_r, av_z, de_as)
    for i.

    p0..p3: the stress bracket om_o S_i + om_x S_j (rr, rz, zr, zz) [Pa m]; r0..r2: the
    artificial-stress bracket (rr, zz, rz) [Pa m]; wsum = w_i + w_j [m] (viscosity);
    aj_eta = A_j / eta_i [m^3/kg]; c_l, c_q: the pair's coefficients (already scaled by the
    viscosity factor). Returns the acceleration of i from j [m/s^2], the viscous heating rate of
    i [W/kg], |mu_ij| [m/s] (0 when not approaching) and the viscous part of the acceleration
    (av_r, av_z) [m/s^2], and the heating rate of i by the artificial stress
    de_as = -1/2 a_as . (v_i - v_j) [W/kg] (the work the pair's artificial-stress force does on
    the relative motion, booked as internal energy the way the viscous heating is).
    """
    d2 = dxr * dxr + dz * dz
    if d2 >= 4.0 * h * h or d2 <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    dwv = aj_eta * dw_cubic(d, h) / d          # (A_j / eta_i) W'_ij / r_ij (eqs. 6-7)
    gr = dwv * dxr
    gz = dwv * dz
    vr = uir - ujr
    vz = uiz - ujz
    vx = vr * dxr + vz * dz
    de = 0.0
    amu = 0.0
    pq = 0.0
    if vx < 0.0:
        mu = h * vx / (d2 + eps * h * h)                        # eq. 9
        amu = -mu
        pq = rho_ij * (c_l * c_ij * amu + c_q * mu * mu) * wsum  # eq. 8 (C_Q rho mu^2) (w_i + w_j)
        p0 -= pq                                  # Q_ij on the normal stresses (eqs. 4-5)
        p3 -= pq
        de = 0.5 * pq * (vr * gr + vz * gz)       # its heating, half to each of i and j
    deas = 0.0
    if use_as:
        f = w_cubic(d, h) / w_cubic(dp, h)
        if as_n == 4.0:
            f2 = f * f
            fn = f2 * f2
        else:
            fn = f ** as_n
        t0 = fn * r0
        t1 = fn * r1
        t2 = fn * r2
        p0 += t0
        p3 += t1
        p1 += t2
        p2 += t2
        deas = -0.5 * ((t0 * gr + t2 * gz) * vr + (t2 * gr + t1 * gz) * vz)
    # eq. 4 (r) and eq. 5 (z): the bracket . grad_i W_ij
    return p0 * gr + p1 * gz, p2 * gr + p3 * gz, de, amu, -pq * gr, -pq * gz, deas


@njit(cache=True, inline="always")
def _wall_term(wall_i, dxr, dz, h, uir, uiz, ujr, ujz, nr, nz, t0, t1, t2, t3, ext, bnn, om2,
               wsum, aj_eta, rho_t, c_t, fv, c_l, c_q, eps):
    """The acceleration of i from a target-wall pair (i, j), either side (sph.wall).

    wall_i: i is the wall particle (else j is); dxr, dz = x_i - x_j [m]; (uir, uiz), (ujr, ujz)
    the velocities of i and j (of j's image if j is one) [m/s]; (nr, nz) the wall's outward
    normal; t0..t3 S = sigma C of the pair's target particle (rr, rz, zr, zz) [Pa]; om2 twice its
    stencil weight [m]; wsum = w_i + w_j [m]; aj_eta = A_j / eta_i; rho_t, c_t, fv the target
    particle's density, sound speed and viscosity factor (times wall_visc). Returns (a_r, a_z
    [m/s^2], the target particle's viscous heating [W/kg] and |mu| [m/s], 0 for a wall row);
    all 0 while the target particle neither presses on the wall nor approaches it. ext: the
    pair's normal stress is the mean of the target particle's and the wall's extrapolated
    bnn = n.S_w.n [Pa] (sph.wall.wall_pair).
    """
    if wall_i:
        if not pair_active(ujr, ujz, uir, uiz, nr, nz, t0, t1, t2, t3, ext, bnn):
            return 0.0, 0.0, 0.0, 0.0
        fr, fz, dd, am = wall_pair(-dxr, -dz, h, ujr, ujz, uir, uiz, nr, nz, om2 * t0,
                                   om2 * t1, om2 * t2, om2 * t3, ext, om2 * bnn, wsum, aj_eta,
                                   rho_t, c_t, fv * c_l, fv * c_q, eps)
        return -fr, -fz, 0.0, 0.0
    if not pair_active(uir, uiz, ujr, ujz, nr, nz, t0, t1, t2, t3, ext, bnn):
        return 0.0, 0.0, 0.0, 0.0
    return wall_pair(dxr, dz, h, uir, uiz, ujr, ujz, nr, nz, om2 * t0, om2 * t1, om2 * t2,
                     om2 * t3, ext, om2 * bnn, wsum, aj_eta, rho_t, c_t, fv * c_l, fv * c_q,
                     eps)


@njit(cache=True, inline="always")
def _wall_sums(pk, idx, cnt, i, n_real, axisym, near_axis, near_wall, r_wall, ww, wall_visc,
               c_l, c_q, eps, wall_ext):
    """The target-wall pairs of row i (sph.wall), real and mirror images: for a target particle
    its wall neighbours (the last of its sorted row), for a wall particle its target neighbours.
    Returns (a_r, a_z [m/s^2], the viscous heating of a target particle [W/kg], its largest
    |mu| [m/s]). wall_ext: a direct pair's normal stress is the mean of its target
    particle's and the wall particle's extrapolated one (:func:`wall_stress_loop`); a mirror
    image pair keeps the target particle's free-slip image."""
    wall_i = i >= n_real
    nc = cnt[i]
    k0 = nc
    while k0 > 0 and idx[i, k0 - 1] >= n_real:
        k0 -= 1
    if wall_i:
        k0, k1 = 0, k0
    else:
        k1 = nc
    ri = pk[i, PK_R]
    zi = pk[i, PK_Z]
    uir = pk[i, PK_U]
    uiz = pk[i, PK_V]
    wi = pk[i, PK_W]
    hi = pk[i, PK_HH]
    etai = pk[i, PK_ETA]
    ar = 0.0
    az = 0.0
    de = 0.0
    mum = 0.0
    for kk in range(k0, k1):
        j = np.int64(idx[i, kk])
        t = j if wall_i else np.int64(i)     # the pair's target particle
        w = np.int64(i) if wall_i else j     # and its wall particle
        h = hi + pk[j, PK_HH]
        dz = zi - pk[j, PK_Z]
        if dz * dz >= 4.0 * h * h:
            continue
        rj = pk[j, PK_R]
        wj = pk[j, PK_W]
        wsum = wi + wj
        aj_eta = pk[j, PK_A] / etai
        s0 = pk[t, PK_S_RR]
        s1 = pk[t, PK_S_RZ]
        s2 = pk[t, PK_S_ZR]
        s3 = pk[t, PK_S_ZZ]
        fv = wall_visc * pk[t, PK_FV]
        # the pair itself (side -1) and its images across the axis (0) and the wall (1)
        for side in range(-1, 2):
            if side < 0:
                dxr = ri - rj
                if dz * dz + dxr * dxr >= 4.0 * h * h:
                    continue
                ujr = pk[j, PK_U]
                nr = pk[w, WALL_NR]
                t0, t1, t2, t3 = s0, s1, s2, s3
                om2 = wsum                       # 2 om: the pair's mean ring weight, twice
                ext = wall_ext
            else:
                ext = False
                if not (near_axis if side == 0 else near_wall):
                    continue
                in_reach, dxr, wim, wjm = _mirror_image(side, ri, rj, wi, wj, h, axisym,
                                                        r_wall, ww)
                if not in_reach:
                    continue
                ujr = -pk[j, PK_U]               # the image j' flips u, s_rz and, if it is
                nr = -pk[w, WALL_NR] if not wall_i else pk[w, WALL_NR]   # the wall, n_r
                if wall_i:                       # j' is the target particle's image
                    t0, t1, t2, t3 = s0, -s1, -s2, s3
                    om2 = wj + wim               # twice the weight of i' in j's stencil
                else:
                    t0, t1, t2, t3 = s0, s1, s2, s3
                    om2 = wi + wjm               # twice the weight of j' in i's stencil
            fr, fz, dd, am = _wall_term(wall_i, dxr, dz, h, uir, uiz, ujr, pk[j, PK_V], nr,
                                        pk[w, WALL_NZ], t0, t1, t2, t3, ext,
                                        pk[w, WALL_SNN], om2, wsum, aj_eta,
                                        pk[t, PK_RHO], pk[t, PK_C], fv, c_l, c_q, eps)
            ar += fr
            az += fz
            de += dd
            mum = max(mum, am)
    return ar, az, de, mum


@njit(cache=True, parallel=True)
def force_loop(pk, sig_tt, idx, cnt, axisym, mirror_axis, wall, r_wall, reach, c_l, c_q, eps,
               use_as, as_n, a, devis, mumax, avis, deas, n_real, awall, wall_visc, dewall,
               wall_ext):
    """Pair forces (eqs. 4-5), viscosity (eqs. 8-9), artificial stress and the hoop term
    (module docstring).

    pk (N, NPK) from :func:`prepare_loop`; sig_tt (N,) total hoop stress s_tt - p [Pa];
    idx (N, cap) int32 / cnt (N,) the neighbour list; mirror_axis: images across r = 0; wall:
    images across r = r_wall [m]; reach: a particle farther than this from a mirror has no image
    in reach (2 (hh_i + max hh) bounds it) [m]. Writes a (N, 2) [m/s^2], devis (N,) viscous
    heating rate [W/kg], mumax (N,) largest |mu_ij| [m/s] (for the viscous time-step limit) and
    avis (N, 2) the viscous part of a [m/s^2] and deas (N,) the artificial-stress heating rate
    [W/kg] (0 without it). The pair viscosity is scaled by (f_i + f_j) / 2, f = pk[:, PK_FV].

    Wall particles (sph.wall): rows ``i >= n_real`` of pk are wall particles of a body in
    contact. A target-wall pair is the target particle and its free-slip mirror image in the
    wall (sph.wall.wall_pair); wall-wall pairs and the wall rows' hoop term are
    skipped, so ``eta_i A_i a_i`` of a wall row is the target's force on that wall particle and,
    pair by pair, minus its force on the target. awall (N, 2) receives the part of a_i due to
    wall particles (real rows) [m/s^2] and dewall (N,) the viscous heating by wall pairs [W/kg]
    (the pair's whole dissipation; not in devis); wall_visc scales the viscosity of target-wall
    pairs [-]; wall_ext: the extrapolated normal stress (sph.wall; :func:`wall_stress_loop`
    must have run at this state). With n_real = N there are no wall rows and the loop is the
    plain SPH force.
    The neighbour rows are sorted, so the wall rows come last in each: the plain loops run over
    the real neighbours only, and :func:`_wall_sums` adds the target-wall pairs.
    """
    n = pk.shape[0]
    ww = 2.0 * TWO_PI * r_wall if axisym else 0.0     # w(2R - r) = ww - w(r) (axisymmetric)
    for i in prange(n):
        ri = pk[i, PK_R]
        zi = pk[i, PK_Z]
        uir = pk[i, PK_U]
        uiz = pk[i, PK_V]
        wi = pk[i, PK_W]
        rhoi = pk[i, PK_RHO]
        ci = pk[i, PK_C]
        dxi = pk[i, PK_DX0]
        hi = pk[i, PK_HH]
        si0 = pk[i, PK_S_RR]
        si1 = pk[i, PK_S_RZ]
        si2 = pk[i, PK_S_ZR]
        si3 = pk[i, PK_S_ZZ]
        ti0 = pk[i, PK_AS_RR]
        ti1 = pk[i, PK_AS_ZZ]
        ti2 = pk[i, PK_AS_RZ]
        etai = pk[i, PK_ETA]
        fvi = pk[i, PK_FV]               # viscosity factor f_i (1 without a switch)
        ar = 0.0
        az = 0.0
        de = 0.0
        mum = 0.0
        avr = 0.0
        avz = 0.0
        dea = 0.0
        nc = cnt[i]
        while nc > 0 and idx[i, nc - 1] >= n_real:
            nc -= 1                          # the wall neighbours (sph.wall) come last
        if i >= n_real:
            nc = -1                          # a wall row: only its target-wall pairs
        # real neighbours, ascending j
        for kk in range(nc):
            j = idx[i, kk]
            h = hi + pk[j, PK_HH]                # h_ij (below eq. 7)
            dz = zi - pk[j, PK_Z]
            dxr = ri - pk[j, PK_R]
            if dz * dz + dxr * dxr >= 4.0 * h * h:
                continue
            wj = pk[j, PK_W]
            wsum = wi + wj
            om = 0.5 * wsum                  # the pair's mean ring weight (w_i + w_j) / 2
            fv = 0.5 * (fvi + pk[j, PK_FV])
            fr, fz, dd, am, vr_, vz_, dq = _pair(
                dxr, dz, h, uir, uiz, pk[j, PK_U], pk[j, PK_V],
                om * (si0 + pk[j, PK_S_RR]), om * (si1 + pk[j, PK_S_RZ]),     # eqs. 4-5
                om * (si2 + pk[j, PK_S_ZR]), om * (si3 + pk[j, PK_S_ZZ]),
                om * (ti0 + pk[j, PK_AS_RR]), om * (ti1 + pk[j, PK_AS_ZZ]),
                om * (ti2 + pk[j, PK_AS_RZ]), wsum, pk[j, PK_A] / etai,
                0.5 * (rhoi + pk[j, PK_RHO]), 0.5 * (ci + pk[j, PK_C]),       # eq. 8 pair means
                0.5 * (dxi + pk[j, PK_DX0]), c_l * fv, c_q * fv, eps, use_as, as_n)
            ar += fr
            az += fz
            de += dd
            mum = max(mum, am)
            avr += vr_
            avz += vz_
            dea += dq
        # mirror images of i itself (kk = -1) and of its neighbours, only near a mirror
        near_axis = mirror_axis and ri < reach
        near_wall = wall and r_wall - ri < reach
        if (near_axis or near_wall) and nc >= 0:
            for kk in range(-1, nc):
                if kk < 0:
                    j = np.int64(i)
                else:
                    j = np.int64(idx[i, kk])
                rj = pk[j, PK_R]
                h = hi + pk[j, PK_HH]
                dz = zi - pk[j, PK_Z]
                if dz * dz >= 4.0 * h * h:
                    continue
                ujr = pk[j, PK_U]
                ujz = pk[j, PK_V]
                wj = pk[j, PK_W]
                wsum = wi + wj
                rho_ij = 0.5 * (rhoi + pk[j, PK_RHO])
                c_ij = 0.5 * (ci + pk[j, PK_C])
                dp = 0.5 * (dxi + pk[j, PK_DX0])
                aj_eta = pk[j, PK_A] / etai
                fv = 0.5 * (fvi + pk[j, PK_FV])
                sj0 = pk[j, PK_S_RR]
                sj1 = pk[j, PK_S_RZ]
                sj2 = pk[j, PK_S_ZR]
                sj3 = pk[j, PK_S_ZZ]
                om = 0.5 * wsum
                r0 = om * (ti0 + pk[j, PK_AS_RR])    # artificial stress: om (R_i + R_j'), copied
                r1 = om * (ti1 + pk[j, PK_AS_ZZ])
                r2 = om * (ti2 - pk[j, PK_AS_RZ])
                for side in range(2):
                    if not (near_axis if side == 0 else near_wall):
                        continue
                    in_reach, dxr, wim, wjm = _mirror_image(side, ri, rj, wi, wj, h, axisym,
                                                            r_wall, ww)
                    if not in_reach:
                        continue
                    om_o = 0.5 * (wi + wjm)          # weight of j' in the stencil of i
                    om_x = 0.5 * (wj + wim)          # weight of i' in the stencil of j
                    fr, fz, dd, am, vr_, vz_, dq = _pair(
                        dxr, dz, h, uir, uiz, -ujr, ujz,
                        om_o * si0 + om_x * sj0, om_o * si1 - om_x * sj1,      # eqs. 4-5
                        om_o * si2 - om_x * sj2, om_o * si3 + om_x * sj3,
                        r0, r1, r2, wsum, aj_eta,
                        rho_ij, c_ij, dp, c_l * fv, c_q * fv, eps, use_as, as_n)
                    ar += fr
                    az += fz
                    de += dd
                    mum = max(mum, am)
                    avr += vr_
                    avz += vz_
                    dea += dq
        if axisym and nc >= 0:
            # eq. 4's hoop term: the ring force -2 pi A_i sigma_tt,i per unit ring mass
            # (conjugate to d_tt = u / r)
            ar -= sig_tt[i] * TWO_PI / etai
        a[i, 0] = ar
        a[i, 1] = az
        devis[i] = de
        mumax[i] = mum
        avis[i, 0] = avr
        avis[i, 1] = avz
        deas[i] = dea
        awr = 0.0
        awz = 0.0
        dew = 0.0
        if n_real < n:
            awr, awz, dew, amw = _wall_sums(pk, idx, cnt, i, n_real, axisym, near_axis, near_wall,
                                            r_wall, ww, wall_visc, c_l, c_q, eps, wall_ext)
            a[i, 0] = ar + awr
            a[i, 1] = az + awz
            mumax[i] = max(mum, amw)
        awall[i, 0] = awr
        awall[i, 1] = awz
        dewall[i] = dew


@njit(cache=True)
def _grad(dxr, dz, h, du, dv, aj):
    """One pair's contribution to the raw gradient sums (images included; eqs. 11, 12, 14, 15).

    Returns (du/dr, du/dz, dv/dr, dv/dz, M_rr, M_rz, M_zr, M_zz) with
    M_ab = A_j (x_j - x_i)_a (grad_i W)_b (x_j - x_i = -(dxr, dz)).
    """
    inside, gr, gz = grad_pair(dxr, dz, h, aj)
    if not inside:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return (du * gr, du * gz, dv * gr, dv * gz,
            -dxr * gr, -dxr * gz, -dz * gr, -dz * gz)


@njit(cache=True, parallel=True)
def gradient_loop(pk, reff, idx, cnt, axisym, mirror_axis, wall, r_wall, reach, correct, d, w,
                  cm, n_real, wall_ext):
    """Strain rate and spin (eqs. 10-15, difference form) and the gradient correction (module
    docstring; mirror images).

    pk (N, NPK) from :func:`prepare_loop` at the current x, v; reach as in :func:`force_loop`.
    Writes d (N, 4) rr, zz, tt, rz
    (tensor shear) [1/s], w (N,) spin w_rz = 1/2 (du/dz - dv/dr) [1/s] and cm (N, 5) the
    correction C_i (rr, rz, zr, zz) and its blend b_i (identity, b = 0, when ``correct`` is False
    or det M_i <= DET_LO). d_tt = u_i / reff_i (axisymmetric), 0 (planar). Pair weights
    A_j om_ij / w_i with om_ij = (w_i + w_j) / 2, images with the continued ring weight.
    Only the real rows i < n_real are computed; their wall neighbours (sph.wall, the last of
    each sorted row) contribute the velocity jump of i's free-slip image in the wall while i
    presses on it (:func:`_wall_gradient`, sph.wall.wall_grad_pair); the wall rows' d, w and
    cm are left as they are. wall_ext: the extrapolated normal stress (sph.wall;
    the flux pass of :func:`wall_stress_loop` must have run at this state).
    """
    ww = 2.0 * TWO_PI * r_wall if axisym else 0.0
    n = pk.shape[0]
    for i in prange(n_real):
        ri = pk[i, PK_R]
        zi = pk[i, PK_Z]
        ui = pk[i, PK_U]
        vi = pk[i, PK_V]
        hi = pk[i, PK_HH]
        wi = pk[i, PK_W]
        l00 = 0.0
        l01 = 0.0
        l10 = 0.0
        l11 = 0.0
        m00 = 0.0
        m01 = 0.0
        m10 = 0.0
        m11 = 0.0
        nall = cnt[i]
        nc = nall
        while nc > 0 and idx[i, nc - 1] >= n_real:
            nc -= 1                          # the wall neighbours come last
        for kk in range(nc):
            j = idx[i, kk]
            h = hi + pk[j, PK_HH]
            dz = zi - pk[j, PK_Z]
            dxr = ri - pk[j, PK_R]
            if dz * dz + dxr * dxr >= 4.0 * h * h:
                continue
            g = _grad(dxr, dz, h, pk[j, PK_U] - ui, pk[j, PK_V] - vi,
                      pk[j, PK_A] * 0.5 * (1.0 + pk[j, PK_W] / wi))
            l00 += g[0]
            l01 += g[1]
            l10 += g[2]
            l11 += g[3]
            m00 += g[4]
            m01 += g[5]
            m10 += g[6]
            m11 += g[7]
        near_axis = mirror_axis and ri < reach
        near_wall = wall and r_wall - ri < reach
        if near_axis or near_wall:
            for kk in range(-1, nc):
                if kk < 0:
                    j = np.int64(i)
                else:
                    j = np.int64(idx[i, kk])
                h = hi + pk[j, PK_HH]
                dz = zi - pk[j, PK_Z]
                if dz * dz >= 4.0 * h * h:
                    continue
                rj = pk[j, PK_R]
                aj = pk[j, PK_A] / wi
                wj = pk[j, PK_W]
                uj = pk[j, PK_U]
                dv = pk[j, PK_V] - vi
                for side in range(2):
                    if not (near_axis if side == 0 else near_wall):
                        continue
                    in_reach, dxr, _, wjm = _mirror_image(side, ri, rj, wi, wj, h, axisym,
                                                          r_wall, ww)
                    if not in_reach:
                        continue
                    g = _grad(dxr, dz, h, -uj - ui, dv, aj * 0.5 * (wi + wjm))
                    l00 += g[0]
                    l01 += g[1]
                    l10 += g[2]
                    l11 += g[3]
                    m00 += g[4]
                    m01 += g[5]
                    m10 += g[6]
                    m11 += g[7]
        if n_real < n:
            gw = _wall_gradient(pk, idx, i, nc, nall, axisym, near_axis, near_wall, r_wall, ww,
                                wall_ext)
            l00 += gw[0]
            l01 += gw[1]
            l10 += gw[2]
            l11 += gw[3]
            m00 += gw[4]
            m01 += gw[5]
            m10 += gw[6]
            m11 += gw[7]
        det = m00 * m11 - m01 * m10
        if correct and det > DET_LO:
            # C = (1 - b) I + b M^-T, b = 0 at det M <= DET_LO rising to 1 at det M >= DET_HI
            b = min((det - DET_LO) / (DET_HI - DET_LO), 1.0)
            b = b * b * (3.0 - 2.0 * b)
            inv = b / det
            c00 = (1.0 - b) + m11 * inv
            c01 = -m10 * inv
            c10 = -m01 * inv
            c11 = (1.0 - b) + m00 * inv
        else:
            b = 0.0
            c00 = 1.0
            c01 = 0.0
            c10 = 0.0
            c11 = 1.0
        cm[i, 0] = c00
        cm[i, 1] = c01
        cm[i, 2] = c10
        cm[i, 3] = c11
        cm[i, 4] = b
        # corrected gradient G = C grad W: L[a, b] = sum_c Lraw[a, c] C[b, c]
        dudr = l00 * c00 + l01 * c01
        dudz = l00 * c10 + l01 * c11
        dvdr = l10 * c00 + l11 * c01
        dvdz = l10 * c10 + l11 * c11
        d[i, 0] = dudr                                       # eq. 11
        d[i, 1] = dvdz                                       # eq. 12
        d[i, 2] = ui / reff[i] if axisym else 0.0            # eq. 13 (the ring's own u / r)
        d[i, 3] = 0.5 * (dudz + dvdr)                        # eq. 14 (tensor shear, gamma / 2)
        w[i] = 0.5 * (dudz - dvdr)                           # eq. 15 (spin)
        # (eq. 10, the volumetric rate, is d_rr + d_zz + d_tt)


V_FLUSH = 1e-30
"""Velocity components below this magnitude are set to 0 by :func:`kick_drift_loop` [m/s].

SPH spreads a disturbance ahead of a wave with an exponentially small tail; without a floor the
tail reaches subnormal numbers (< 2.2e-308), on which each arithmetic operation costs ~100 cycles:
measured at 100k particles, 13k subnormal entries in the packed array after 200 steps doubled the
force loop (51 -> 26 ms once flushed). 1e-30 m/s is 10^-16 of a 10^-14 m/s round-off floor."""
S_FLUSH = 1e-20
"""Stress (deviator components and pressure) below this magnitude is set to 0 by the material
update (sph.materials.update_material) [Pa]; the same reason as :data:`V_FLUSH`."""



@njit(cache=True, inline="always")
def _wall_gradient(pk, idx, i, k0, k1, axisym, near_axis, near_wall, r_wall, ww, wall_ext):
    """The raw gradient sums (as :func:`_grad`) of target particle i's wall neighbours
    idx[i, k0:k1] (sph.wall), real and mirror images, each active while i presses on it.

    wall_ext (the extrapolated normal stress, sph.wall): a direct pair gives half the image's
    normal jump (the half conjugate to S_i,nn in the force), and i takes its share of the power
    of the extrapolated halves of the pairs of every wall particle w whose average it is in,
    -(W_wi / sum_j W_wj) X_w n n / (A_i w_i) (WALL_ISW, WALL_X of :func:`wall_stress_loop`), so that the pair forces' work is exactly the stress power of the
    strain rates they induce."""
    ri = pk[i, PK_R]
    zi = pk[i, PK_Z]
    ui = pk[i, PK_U]
    vi = pk[i, PK_V]
    hi = pk[i, PK_HH]
    wi = pk[i, PK_W]
    s0 = pk[i, PK_S_RR]
    s1 = pk[i, PK_S_RZ]
    s2 = pk[i, PK_S_ZR]
    s3 = pk[i, PK_S_ZZ]
    acc = np.zeros(8)
    inv_aw = 1.0 / (pk[i, PK_A] * wi) if wall_ext else 0.0
    for kk in range(k0, k1):
        j = np.int64(idx[i, kk])
        h = hi + pk[j, PK_HH]
        dz = zi - pk[j, PK_Z]
        if dz * dz >= 4.0 * h * h:
            continue
        rj = pk[j, PK_R]
        wj = pk[j, PK_W]
        aj = pk[j, PK_A] / wi
        for side in range(-1, 2):
            hn = 1.0
            if side < 0:
                dxr = ri - rj
                uw = pk[j, PK_U]
                nr = pk[j, WALL_NR]
                wjm = wj
                if wall_ext:
                    hn = 0.5
                    d = math.sqrt(dxr * dxr + dz * dz)
                    if d < 2.0 * h and pk[j, WALL_ISW] > 0.0:
                        jn = -w_cubic(d, h) * pk[j, WALL_ISW] * inv_aw * pk[j, WALL_X]
                        nz0 = pk[j, WALL_NZ]
                        acc[0] += jn * nr * nr
                        acc[1] += jn * nr * nz0
                        acc[2] += jn * nr * nz0
                        acc[3] += jn * nz0 * nz0
            else:
                if not (near_axis if side == 0 else near_wall):
                    continue
                in_reach, dxr, _, wjm = _mirror_image(side, ri, rj, wi, wj, h, axisym, r_wall, ww)
                if not in_reach:
                    continue
                uw = -pk[j, PK_U]
                nr = -pk[j, WALL_NR]
            if not pair_active(ui, vi, uw, pk[j, PK_V], nr, pk[j, WALL_NZ], s0, s1, s2, s3,
                               wall_ext and side < 0, pk[j, WALL_SNN]):
                continue
            g = wall_grad_pair(dxr, dz, h, ui, vi, uw, pk[j, PK_V], nr, pk[j, WALL_NZ],
                               aj * 0.5 * (wi + wjm), hn)
            for q in range(8):
                acc[q] += g[q]
    return acc

@njit(cache=True, inline="always")
def flush(x, floor):
    """x, or 0.0 when |x| < floor (keeps subnormal numbers out of the pair loops)."""
    return 0.0 if abs(x) < floor else x


@njit(cache=True, parallel=True)
def kick_drift_loop(x, v, a, dt, fixed, mirror_axis, wall, r_wall, s):
    """Leapfrog: v += dt a (components below V_FLUSH set to 0); x += dt v; held particles
    (fixed) keep v = 0; reflect across mirrors.

    A particle that crosses r = 0 (or r = r_wall) is reflected: r -> -r (2 r_wall - r),
    u -> -u, s_rz -> -s_rz (it now stands for the mirror-image ring).
    """
    n = x.shape[0]
    for i in prange(n):
        if fixed[i]:
            v[i, 0] = 0.0
            v[i, 1] = 0.0
            continue
        v[i, 0] = flush(v[i, 0] + dt * a[i, 0], V_FLUSH)
        v[i, 1] = flush(v[i, 1] + dt * a[i, 1], V_FLUSH)
        x[i, 0] += dt * v[i, 0]
        x[i, 1] += dt * v[i, 1]
        if mirror_axis and x[i, 0] < 0.0:
            x[i, 0] = -x[i, 0]
            v[i, 0] = -v[i, 0]
            s[i, 3] = -s[i, 3]
        if wall and x[i, 0] > r_wall:
            x[i, 0] = 2.0 * r_wall - x[i, 0]
            v[i, 0] = -v[i, 0]
            s[i, 3] = -s[i, 3]


@njit(cache=True)
def viscous_heating_scale(m, v, a, avis, devis, dt):
    """Factor making the step's viscous heating equal the viscous work, -sum m a_vis . v^n with
    v^n = v^{n-1/2} + dt a / 2 (call before the kick). The heating rates of the force loop use
    v^{n-1/2}; for grid-scale oscillations that overstates the dissipation by a few per cent.
    Returns (factor in [0, 2], viscous work rate [W], heating rate sum m de_visc/dt [W]).
    Serial: the sums do not depend on the thread count."""
    work = 0.0
    heat = 0.0
    for i in range(m.shape[0]):
        work -= m[i] * (avis[i, 0] * (v[i, 0] + 0.5 * dt * a[i, 0])
                        + avis[i, 1] * (v[i, 1] + 0.5 * dt * a[i, 1]))
        heat += m[i] * devis[i]
    if heat > 0.0:
        return min(max(work / heat, 0.0), 2.0), work, heat
    return 1.0, work, heat


@njit(cache=True)
def weighted_sum(m, a):
    """sum_i m_i a_i of two (N,) arrays, serial in index order (deterministic, and no BLAS call:
    numpy's dot wakes OpenBLAS's threads, which then spin on the cores numba's threads need and
    had doubled the step time at 100k particles on two cores)."""
    acc = 0.0
    for i in range(m.shape[0]):
        acc += m[i] * a[i]
    return acc


@njit(cache=True)
def kinetic_and_momentum(m, v):
    """(1/2 sum m |v|^2 [J], sum m v_r, sum m v_z [kg m/s]) of m (N,), v (N, 2); serial."""
    ke = 0.0
    pr = 0.0
    pz = 0.0
    for i in range(m.shape[0]):
        ke += m[i] * (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        pr += m[i] * v[i, 0]
        pz += m[i] * v[i, 1]
    return 0.5 * ke, pr, pz


@njit(cache=True)
def all_positive(x):
    """True when every entry of x (N,) is > 0 (NaN fails); one serial pass."""
    for i in range(x.shape[0]):
        if not x[i] > 0.0:
            return False
    return True


@njit(cache=True)
def all_finite(x, v, a, rho, e, p, s, c, damage):
    """True when every entry of the state arrays is finite (one serial pass, no temporaries:
    the coupled loop calls it every step). x, v, a (N, 2); rho, e, p, c, damage (N,); s (N, 4)."""
    acc = 0.0
    for i in range(x.shape[0]):
        # a sum of finite numbers this size stays finite; any inf or nan makes it non-finite
        acc += (x[i, 0] + x[i, 1] + v[i, 0] + v[i, 1] + a[i, 0] + a[i, 1] + rho[i] + e[i]
                + p[i] + s[i, 0] + s[i, 1] + s[i, 2] + s[i, 3] + c[i] + damage[i]) * 0.0
    return acc == 0.0


@njit(cache=True)
def _sigma_dot_d(s, p, d, i):
    """sigma : d for particle i [Pa/s] (sigma = s - p I; rz counted twice)."""
    return ((s[i, 0] - p[i]) * d[i, 0] + (s[i, 1] - p[i]) * d[i, 1]
            + (s[i, 2] - p[i]) * d[i, 2] + 2.0 * s[i, 3] * d[i, 3])


@njit(cache=True, parallel=True)
def continuity_energy_pre(rho, e, s, p, d, devis, deas, dt, rho_mid, vscale):
    """Continuity (time-centred) and the first half of the energy update.

    rho^{n+1} = rho^n (1 - dt tr d / 2) / (1 + dt tr d / 2); rho_mid = (rho^n + rho^{n+1}) / 2;
    e += dt/2 sigma^n : d / rho_mid + dt vscale de_visc/dt + dt de_as/dt (deas (N,) [W/kg]).
    """
    n = rho.shape[0]
    for i in prange(n):
        tr = d[i, 0] + d[i, 1] + d[i, 2]
        h = 0.5 * dt * tr
        r0 = rho[i]
        r1 = r0 * (1.0 - h) / (1.0 + h)
        rho[i] = r1
        rm = 0.5 * (r0 + r1)
        rho_mid[i] = rm
        e[i] += 0.5 * dt * _sigma_dot_d(s, p, d, i) / rm + dt * (vscale * devis[i] + deas[i])


@njit(cache=True, parallel=True)
def energy_post(e, s, p, d, dt, rho_mid, wp, dwp):
    """Second half of the energy update with the new stress: e += dt/2 sigma^{n+1} : d / rho_mid;
    the cumulative plastic work per unit mass wp += dwp [J/kg]."""
    n = e.shape[0]
    for i in prange(n):
        e[i] += 0.5 * dt * _sigma_dot_d(s, p, d, i) / rho_mid[i]
        wp[i] += dwp[i]


@njit(cache=True, parallel=True)
def dt_loop(x, m, rho, dx0, c, v, mumax, axisym, r_floor, cfl, c_l, c_q, h_density, hh_coef):
    """Stable step [s] at the current state: min_i cfl h_i / (c_i + |v_i|) and the viscous limit
    min_i cfl h_i / (0.6 (C_L c_i + C_Q max_j |mu_ij|)), h_i = 2 sqrt(A_i / pi) from the current
    area (as in :func:`prepare_loop`); mumax from the last force loop."""
    n = x.shape[0]
    best = math.inf
    for i in prange(n):
        if axisym:
            a = m[i] / (TWO_PI * max(x[i, 0], r_floor * dx0[i]) * rho[i])
        else:
            a = m[i] / rho[i]
        if h_density:
            h = 2.0 * hh_coef[i] / math.sqrt(rho[i])
        else:
            h = 2.0 * math.sqrt(a / math.pi)
        sp = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        dt1 = cfl * h / (c[i] + sp) if c[i] + sp > 0.0 else math.inf
        vis = 0.6 * (c_l * c[i] + c_q * mumax[i])
        dt2 = cfl * h / vis if vis > 0.0 else math.inf
        best = min(best, min(dt1, dt2))
    return best


@njit(cache=True)
def balsara_ratio(adiv, curl, c, h):
    """Balsara's (1995) ratio |div v| / (|div v| + |curl v| + 1e-4 c / h) [-] of one particle:
    adiv = |div v| [1/s], curl = |curl v| [1/s], c the sound speed [m/s], h its smoothing
    length [m]; 1 in compression without spin, towards 0 in shear flow."""
    return adiv / (adiv + curl + 1e-4 * c / h + 1e-300)


@njit(parallel=True, cache=True)
def viscosity_switch_loop(d, w, c, hh, pk):
    """Balsara (1995) switch: pk[:, PK_FV] = f_i = |div v| / (|div v| + |curl v| + 1e-4 c_i / h_i).

    d (N, 4) strain rate rr, zz, tt, rz [1/s] (div v = d_rr + d_zz + d_tt); w (N,) spin w_rz
    [1/s] (|curl v| = 2 |w_rz|); c (N,) sound speed [m/s]; hh (N,) half smoothing length [m]
    (h_i = 2 hh_i). The pair viscosity (eqs. 8-9) is multiplied by (f_i + f_j) / 2: close to 1 in
    compression, close to 0 in shear flow, where the Monaghan viscosity acts as a spurious shear
    viscosity (e.g. in the material sliding along a penetrator's nose).
    """
    n = d.shape[0]
    for i in prange(n):
        div = abs(d[i, 0] + d[i, 1] + d[i, 2])
        pk[i, PK_FV] = balsara_ratio(div, 2.0 * abs(w[i]), c[i], 2.0 * hh[i])


SWITCH_CULLEN_DEHNEN = 1
SWITCH_MORRIS_MONAGHAN = 2
"""Modes of :func:`alpha_loop` (the time-dependent viscosity coefficients)."""


@njit(cache=True, parallel=True)
def alpha_loop(pk, idx, cnt, d, dt, mode, alpha_min, alpha_max, ell, kappa, alpha, divprev,
               aloc, w, floor_shear):
    """Time-dependent viscosity coefficient alpha_i (the pair viscosity is scaled by
    (alpha_i + alpha_j) / 2, through pk[:, PK_FV]); call once per step after the strain rates.

    pk (N, NPK) at x^{n+1}, v^{n+1/2} (:func:`prepare_loop`); idx, cnt the neighbour list;
    d (N, 4) the strain rate d^{n+1/2} [1/s]; dt the step just taken [s]; mode
    SWITCH_CULLEN_DEHNEN or SWITCH_MORRIS_MONAGHAN; alpha_min, alpha_max [-]; ell the decay
    constant [-]; kappa the shock threshold of alpha_loc [-] (1: Cullen & Dehnen). Updates
    alpha (N,) [-] and divprev (N,) (div v of the last call [1/s]); writes aloc (N,), the
    local target alpha_loc of Cullen & Dehnen (diagnostic; MM97: the source
    max(-div v, 0) tau). w (N,) the spin w_rz [1/s]; floor_shear: if True the floor is
    alpha_min f_i with Balsara's ratio f_i = |div v| / (|div v| + |curl v| + 1e-4 c_i / h_i)
    (|curl v| = 2 |w_rz|), so it sleeps in shear flow (``SPHNumerics.alpha_floor = "balsara"``),
    else alpha_min. Row i only (thread-count independent).

    Per particle, with h_i = 2 hh_i and the signal speed
    v_sig,i = max(c_i, max_j [(c_i + c_j)/2 - min(0, v_ij . x_ij / r_ij)]) over r_ij < 2 h_ij:

    Cullen & Dehnen (2010, MNRAS 408, 669; the shock indicator with their shear limiter):
        A_i = xi_i max(-d(div v)_i/dt, 0),  d(div v)/dt = (div v^{n+1/2} - div v^{n-1/2}) / dt,
        xi_i = |2 (1 - R_i)^4 div v_i|^2 / (|2 (1 - R_i)^4 div v_i|^2 + S_i : S_i),
        R_i = sum_j sign(div v_j) A_j W_ij / sum_j A_j W_ij (j = i included; a kernel-weighted
        fraction, -1 where every neighbour is compressed), S_i the traceless strain rate,
        alpha_loc = max(alpha_max h_i^2 A_i / ((kappa v_sig)^2 + h_i^2 A_i), alpha_min)
        (kappa = 1 as published; alpha_loc = alpha_max / 2 where h^2 A = (kappa v_sig)^2);
        alpha_i = alpha_loc if alpha_i < alpha_loc (instant rise), else
        alpha_loc + (alpha_i - alpha_loc) exp(-dt / tau_i), tau_i = h_i / (2 ell v_sig,i).
    Morris & Monaghan (1997): d alpha / dt = -(alpha - alpha_min) / tau + max(-div v, 0)
        (alpha_max - alpha), same tau, integrated implicitly over dt (stays in
        [alpha_min, alpha_max]).
    """
    n = alpha.shape[0]                  # real particles only (wall rows follow in pk)
    for i in prange(n):
        div = d[i, 0] + d[i, 1] + d[i, 2]
        ri = pk[i, PK_R]
        zi = pk[i, PK_Z]
        ui = pk[i, PK_U]
        vi = pk[i, PK_V]
        hi = pk[i, PK_HH]
        ci = pk[i, PK_C]
        # R_i enters alpha_loc only through h^2 xi max(-d(div v)/dt, 0): its kernel sums are
        # skipped where that factor is zero (no compression building up, or div v = 0), which
        # changes no bit of alpha
        ddiv = (div - divprev[i]) / dt
        need_r = mode == SWITCH_CULLEN_DEHNEN and ddiv < 0.0 and div != 0.0
        vsig = ci
        num = 0.0
        den = 0.0
        if need_r:
            wself = pk[i, PK_A] * w_cubic(0.0, 2.0 * hi)
            num = wself * (1.0 if div > 0.0 else -1.0)
            den = wself
        nc = cnt[i]
        for kk in range(nc):
            j = idx[i, kk]
            if j >= n:
                continue                        # a wall particle (sph.wall): no div v of its own
            h = hi + pk[j, PK_HH]
            dxr = ri - pk[j, PK_R]
            dz = zi - pk[j, PK_Z]
            d2 = dxr * dxr + dz * dz
            if d2 >= 4.0 * h * h or d2 <= 0.0:
                continue
            # v_sig: only an approaching pair (v_ij . x_ij < 0) adds its closing speed
            vdot = (ui - pk[j, PK_U]) * dxr + (vi - pk[j, PK_V]) * dz
            cbar = 0.5 * (ci + pk[j, PK_C])
            if vdot < 0.0:
                vsig = max(vsig, cbar - vdot / math.sqrt(d2))
            else:
                vsig = max(vsig, cbar)
            if need_r:
                wa = pk[j, PK_A] * w_cubic(math.sqrt(d2), h)
                divj = d[j, 0] + d[j, 1] + d[j, 2]
                if divj > 0.0:
                    num += wa
                elif divj < 0.0:
                    num -= wa
                den += wa
        hown = 2.0 * hi
        tau = hown / (2.0 * ell * vsig) if vsig > 0.0 else math.inf
        floor = alpha_min
        if floor_shear:
            floor = alpha_min * balsara_ratio(abs(div), 2.0 * abs(w[i]), ci, hown)
        a = alpha[i]
        if mode == SWITCH_CULLEN_DEHNEN:
            big_r = num / den if den > 0.0 else 0.0
            tr = div / 3.0
            s2 = ((d[i, 0] - tr) ** 2 + (d[i, 1] - tr) ** 2 + (d[i, 2] - tr) ** 2
                  + 2.0 * d[i, 3] * d[i, 3])
            omr = 1.0 - big_r
            q = 2.0 * omr * omr * omr * omr * div
            q2 = q * q
            xi = q2 / (q2 + s2) if q2 + s2 > 0.0 else 0.0
            ha = hown * hown * xi * max(-ddiv, 0.0)
            vk = kappa * vsig
            loc = alpha_max * ha / (vk * vk + ha) if ha > 0.0 else 0.0
            loc = max(loc, floor)
            if a < loc:
                a = loc
            else:
                a = loc + (a - loc) * math.exp(-dt / tau)
            aloc[i] = loc
        else:
            src = max(-div, 0.0)
            a = (a + dt * (floor / tau + src * alpha_max)) / (1.0 + dt * (1.0 / tau + src))
            aloc[i] = src * tau
        alpha[i] = a
        divprev[i] = div


@njit(cache=True, parallel=True)
def set_viscosity_factor(alpha, pk):
    """pk[:, PK_FV] = alpha (row i only)."""
    for i in prange(alpha.shape[0]):
        pk[i, PK_FV] = alpha[i]
