"""The smoothing kernel: the 2-D cubic spline of Song & Cai (2003), eq. (6).

    W(q) = sigma / h^2 (1 - 1.5 q^2 + 0.75 q^3)   0 <= q <= 1
         = sigma / h^2 0.25 (2 - q)^3             1 <  q <= 2
         = 0                                      q > 2,        q = r / h,  sigma = 10 / (7 pi)

The support radius is ``SUPPORT * h = 2 h``. ``dw_cubic`` is the radial derivative dW/dr, so that
``grad_i W_ij = dw_cubic(r_ij, h_ij) * (x_i - x_j) / r_ij``.

Smoothing length (pairwise, docs/physics.md section 2):

    h_ij = alpha (sqrt(V_i / r_i) + sqrt(V_j / r_j)),   alpha = sqrt(2) / (2 pi),   V_i = 2 pi r_i A_i

and since alpha sqrt(V_i / r_i) = sqrt(A_i / pi), with A_i the particle's area in the r-z plane,
``h_ij = half_h(A_i) + half_h(A_j)``. A square lattice of spacing dx gives h = 2 dx / sqrt(pi)
= 1.128 dx. Planar (plane-strain) geometry uses the same formula with the particle's area.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

SIGMA_2D = 10.0 / (7.0 * math.pi)
"""Normalisation of the 2-D cubic spline, W = SIGMA_2D / h^2 f(q) [-]."""

SUPPORT = 2.0
"""Support radius in units of h: W(r, h) = 0 for r >= SUPPORT * h [-]."""

ALPHA = math.sqrt(2.0) / (2.0 * math.pi)
"""The paper's smoothing-length factor alpha in h_ij = alpha (sqrt(V_i/r_i) + sqrt(V_j/r_j)) [-]."""


@njit(cache=True)
def w_cubic(r, h):
    """Cubic-spline kernel W(r, h) of eq. (6) [1/m^2].

    r: distance between the two particles [m] (>= 0); h: smoothing length [m] (> 0).
    """
    q = r / h
    sigma = SIGMA_2D / (h * h)
    if q <= 1.0:
        return sigma * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return sigma * 0.25 * t * t * t
    return 0.0


@njit(cache=True)
def dw_cubic(r, h):
    """Radial derivative dW/dr of the cubic spline of eq. (6) [1/m^3] (<= 0 on the support).

    r: distance [m] (>= 0); h: smoothing length [m] (> 0). grad_i W_ij = dw_cubic * x_ij / r_ij.
    """
    q = r / h
    sigma = SIGMA_2D / (h * h * h)
    if q <= 1.0:
        return sigma * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -sigma * 0.75 * t * t
    return 0.0


def half_h(area):
    """Per-particle half smoothing length sqrt(A / pi) [m], so that h_ij = half_h_i + half_h_j.

    area: particle area(s) in the r-z (or x-z) plane [m^2], scalar or array (N,).
    Equals alpha sqrt(V / r) with V = 2 pi r A the ring volume (docs/physics.md section 2).
    """
    return np.sqrt(np.asarray(area, dtype=np.float64) / math.pi)


@njit(cache=True, parallel=True)
def kernel_moments(x, area, hh, idx, cnt):
    """Lattice consistency sums of the kernel (a diagnostic; one loop, writes row i only).

    x (N, 2) [m], area (N,) [m^2], hh (N,) half smoothing lengths [m], idx/cnt a full neighbour
    list (``sph.neighbours``), i itself not listed. With h_ij = hh_i + hh_j and x_ij = x_i - x_j:

        s0_i   = A_i W(0, 2 hh_i) + sum_j A_j W_ij                  (-> 1, partition of unity)
        grad_i = sum_j A_j dW/dr_ij x_ij / r_ij                     (-> 0) [1/m]
        hoop_i = sum_j -dW/dr_ij A_j r_ij / 2                       (-> 1, the hoop-rate sum)

    Returns s0 (N,), grad (N, 2), hoop (N,).
    """
    n = x.shape[0]
    s0 = np.empty(n)
    grad = np.zeros((n, 2))
    hoop = np.zeros(n)
    for i in prange(n):
        s = area[i] * w_cubic(0.0, 2.0 * hh[i])
        gx = 0.0
        gz = 0.0
        hp = 0.0
        for k in range(cnt[i]):
            j = idx[i, k]
            dx = x[i, 0] - x[j, 0]
            dz = x[i, 1] - x[j, 1]
            r = math.sqrt(dx * dx + dz * dz)
            h = hh[i] + hh[j]
            s += area[j] * w_cubic(r, h)
            dw = dw_cubic(r, h)
            if r > 0.0:
                gx += area[j] * dw * dx / r
                gz += area[j] * dw * dz / r
            hp -= 0.5 * dw * area[j] * r
        s0[i] = s
        grad[i, 0] = gx
        grad[i, 1] = gz
        hoop[i] = hp
    return s0, grad, hoop


@njit(cache=True, inline="always")
def grad_pair(dxr, dz, h, scale):
    """``scale`` times the kernel gradient grad_i W_ij of eq. (6) for the pair separation
    x_i - x_j = (dxr, dz) [m], smoothing length h [m]: (inside, g_r, g_z) with g in
    [scale / m^3]; inside False (and g = 0) outside the support 2h and at zero distance."""
    d2 = dxr * dxr + dz * dz
    if d2 >= 4.0 * h * h or d2 <= 0.0:
        return False, 0.0, 0.0
    d = math.sqrt(d2)
    dwv = scale * dw_cubic(d, h) / d
    return True, dwv * dxr, dwv * dz
