"""Wall particles: a moving solid surface that the SPH equations see.

A body in contact with the target (the projectile) is represented by a few layers of *wall
particles* inside its surface (dummy or boundary particles, Adami, Hu & Adams 2012, J. Comput.
Phys. 231:7057), at depths (k + 1/2) dx (k = 0, 1, 2) below the surface, spaced dx along it
(coupling.wall places them). They are rows of the packed per-particle array of sph.rates after
the N real particles, so a target particle next to the wall has its full kernel support, and
the no-penetration condition is imposed at the wall, not at a particle centre held a contact
radius off the surface.

Each target-wall pair is the target particle f and *its own free-slip mirror image in the
wall*, seen in the wall's frame (outward normal n, the normal of the surface at the wall
particle's attachment point, and tangent t in the r-z plane), as in the mirror (ghost)
boundaries of Libersky et al. 1993 and Adami et al.'s mirrored velocity, but taken per pair so
that the pair stays exactly conservative. Reflecting across the wall keeps the normal-normal and
tangential-tangential parts of a tensor and reverses its shear part, so the image of S_f is
S_f' = R S_f R (R = I - 2 n n) and the pair sees

- force (eqs. 4-5): the pair term with the particle's and its image's stress,
  ``om (S_f + S_f') grad W = 2 om (S_nn g_n n + S_tt g_t t)`` (S_nn = n . S_f . n,
  S_tt = t . S_f . t, g_n, g_t the components of grad_f W),
  ``m_f a_f = A_f A_w 2 om (S_nn g_n n + S_tt g_t t)``, and minus the same on the wall particle,
  so momentum is conserved pair by pair; no shear stress is passed (frictionless);
- strain rate (eqs. 10-15): the exact transpose of that force, so the work the pair does is
  exactly the target's strain-energy change (no energy is booked at the wall): the image's
  normal velocity jump ``2 [n . (V_w - v_f)]`` on the normal derivative, ``n (x) n g_n``, and the
  tangential jump ``2 [t . (V_w - v_f)]`` on the tangential derivative, ``t (x) t g_t``
  (V_w the wall's velocity); the shear rate d v_n / d t and d v_t / d n get nothing from the wall;
- viscosity (eqs. 8-9): from the image's normal velocity, along n; its whole dissipation heats
  the target particle.

Why the tangential term: in axisymmetry a uniform stress with sigma_rr = sigma_tt is in
equilibrium only if the pair sums over the *whole* kernel support balance the hoop force (sph.rates
module docstring); the wall particles stand in for the part of the support inside the body, and
the radial part of that balance is the S_tt g_t term, summed against ring weights that grow with r.
The normal-only pair (n . S_f grad W) n of earlier versions left a radial force of order
p / (rho r) on the particles next to a wall with a radial tangent: in a confined HJC column struck
onto the wall at 670 m/s (tests/sph/test_wall.py) it drove particles sideways at 300-700 m/s
near the axis and through the wall (the lowest centre 5.5 dx inside it; a planar column, where
the sums cancel by symmetry, was held at 0.4 dx); with both terms the axisymmetric column is
held as the planar one, and at 670 m/s and 2 mm the wall particles carry 83 % of the
projectile's axial impulse instead of 20 % (examples/contact_split.py, docs/results.md).

A pair takes part only while f presses on the wall (n . S_f . n < 0) or approaches it (no
adhesion: a gap may open). The rows hold the wall's velocity and normal (sph.rates.wall_rows_loop,
columns WALL_NR, WALL_NZ of sph.rates, the artificial-stress columns, unused
by wall rows); wall-wall pairs are skipped.

The extrapolated normal stress (``SPHNumerics.wall_stress = "extrapolated"``; the default is
the image above). The image pair pushes f with f's own normal stress, so a particle whose own
stress is tensile or nil is not pushed by the wall, whatever presses on it from behind. The
tunnel's lining is made of such particles: a ring that started next to the axis, at r0 = dx/2,
is stretched 2 R / dx times round the hoop when the nose pushes it out to the projectile's
radius R, and its density falls to 0.066 / 0.035 / 0.016 rho0 at 2 / 1.5 / 1 mm
(examples/backstop_lining.py); the material behind it then loads the penalty backstop instead
of the wall (docs/results.md, "Who loads the backstop"). With this option the pair's normal
stress is the mean of f's and the target's normal stress extrapolated to the wall particle w,
the Shepard average ``S_w,nn = sum_j W_wj n.S_j.n / sum_j W_wj`` over w's target neighbours
(Adami, Hu & Adams 2012 extrapolate the pressure so): the normal part of the force on f is
``A_f A_w om (S_f,nn + S_w,nn) g_n n``. To keep the pairs conjugate, f's normal velocity jump
counts half, and the other half of the power, ``S_w,nn X_w`` with
``X_w = sum_f A_f A_w om g_n (v_f - V_w).n``, goes back to the particles j that make up S_w as
the strain rate ``-(W_wj / sum_k W_wk) X_w n n / (A_j w_j)``; the work of the pair forces is
then exactly the stress power of the strain rates they induce (tests/sph/test_rates.py). The
tangential (hoop-balance) term keeps f's own S_tt: with it averaged too, the near-wall rows of
the elastic column of tests/sph/test_wall.py rang at 20 m/s and the wall force was 6 % high.
Mirror-image pairs (near the axis) keep the image. The extrapolated values live in columns a
wall row does not use otherwise (sph.rates.WALL_SNN, WALL_ISW, WALL_X).
"""

import math

from numba import njit

from .kernel import grad_pair

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def pair_active(uf, vf, uw, vw, nr, nz, sf0, sf1, sf2, sf3, ext, bnn):
    """Is the target particle f pressing on (or approaching) the wall particle w? (module
    docstring). (uf, vf) and (uw, vw) velocities [m/s]; (nr, nz) the wall's outward normal;
    sf0..sf3 the target particle's S = sigma C (rr, rz, zr, zz) [Pa]; ext: the pair's normal
    stress is the mean of f's and the extrapolated wall stress bnn = n.S_w.n [Pa] (module
    docstring, "The extrapolated normal stress"), else f's own."""
    vn = (uf - uw) * nr + (vf - vw) * nz
    s_nn = nr * (sf0 * nr + sf1 * nz) + nz * (sf2 * nr + sf3 * nz)
    if ext:
        return vn < 0.0 or s_nn + bnn < 0.0
    return vn < 0.0 or s_nn < 0.0


@njit(cache=True)
def wall_pair(dxr, dz, h, uf, vf, uw, vw, nr, nz, p0, p1, p2, p3, ext, bnn, wsum, a_eta,
              rho_f, c_f, c_l, c_q, eps):
    """One target-wall pair (module docstring): acceleration of the target particle f and the
    pair's viscous dissipation per unit mass of f.

    dxr, dz: x_f - x_w [m]; h: pair smoothing length [m]; (uf, vf) target velocity, (uw, vw)
    the wall's velocity [m/s]; (nr, nz) the wall's unit outward normal; p0..p3 the stress
    bracket 2 om S_f (rr, rz, zr, zz) [Pa m] (the image's is its reflection, module docstring);
    ext: the normal part carries om (S_f,nn + S_w,nn) instead, bnn = 2 om S_w,nn [Pa m] the
    extrapolated wall stress (module docstring); wsum = w_f + w_w [m]; a_eta = A_w / eta_f
    [m^3/kg] (the wall's side passes A_f / eta_w and takes minus the acceleration); rho_f, c_f
    the target particle's density and sound speed; c_l, c_q, eps eqs. (8)-(9).
    Returns (a_r, a_z [m/s^2], de [W/kg], |mu| [m/s]).
    """
    inside, gr, gz = grad_pair(dxr, dz, h, a_eta)
    if not inside:
        return 0.0, 0.0, 0.0, 0.0
    d2 = dxr * dxr + dz * dz
    gn = gr * nr + gz * nz
    gt = -gr * nz + gz * nr
    s_nn = nr * (p0 * nr + p1 * nz) + nz * (p2 * nr + p3 * nz)
    s_tt = nz * (p0 * nz - p1 * nr) - nr * (p2 * nz - p3 * nr)
    if ext:
        s_nn = 0.5 * (s_nn + bnn)
    an = s_nn * gn
    at = s_tt * gt
    vn = (uf - uw) * nr + (vf - vw) * nz   # normal velocity relative to the wall
    vx = 2.0 * vn * (nr * dxr + nz * dz)               # towards the mirror image: 2 vn
    de = 0.0
    amu = 0.0
    if vx < 0.0:
        mu = h * vx / (d2 + eps * h * h)
        amu = -mu
        pq = rho_f * (c_l * c_f * amu + c_q * mu * mu) * wsum
        an -= pq * gn
        de = pq * gn * vn
    return an * nr - at * nz, an * nz + at * nr, de, amu


@njit(cache=True)
def wall_grad_pair(dxr, dz, h, uf, vf, uw, vw, nr, nz, aj, hn):
    """One target-wall pair's contribution to the raw gradient sums of the target particle f
    (as sph.rates._grad; the exact transpose of :func:`wall_pair`'s force, module docstring):
    the free-slip image's normal velocity jump on the normal derivative, its tangential jump
    on the tangential derivative.

    dxr, dz: x_f - x_w [m]; h: pair smoothing length [m]; (uf, vf) target velocity, (uw, vw)
    the wall's velocity [m/s]; (nr, nz) the wall's unit outward normal; aj the pair's weight
    A_w om / w_f [m^2]; hn the share of the normal jump (1; 1/2 with the extrapolated normal
    stress, whose other half goes to the particles around the wall particle). Returns (du/dr,
    du/dz, dv/dr, dv/dz [1/s], M_rr, M_rz, M_zr, M_zz [-]), M_ab = aj (x_w - x_f)_a
    (grad_f W)_b (the wall completes the support of the correction).
    """
    inside, gr, gz = grad_pair(dxr, dz, h, aj)
    if not inside:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    gn = gr * nr + gz * nz
    gt = -gr * nz + gz * nr
    jn = hn * 2.0 * ((uw - uf) * nr + (vw - vf) * nz) * gn
    jt = 2.0 * (-(uw - uf) * nz + (vw - vf) * nr) * gt
    return (jn * nr * nr + jt * nz * nz, (jn - jt) * nr * nz, (jn - jt) * nr * nz,
            jn * nz * nz + jt * nr * nr, -dxr * gr, -dxr * gz, -dz * gr, -dz * gz)
