"""The particle loops of sph.rates against exact identities: linear-field exactness of the corrected
gradient, pairwise momentum conservation, energy conjugacy of forces and strain rates, viscous
dissipation."""

import numpy as np
import pytest

from sph import Boundary, SPHNumerics, Target, rates

from .helpers import block, flat_wall, paper_elastic

DX = 1e-3


def _disordered(geometry, seed=0, nr=10, nz=12, jitter=0.15):
    """A small lattice with positions jittered by +-jitter dx (not a perfect lattice)."""
    mat = paper_elastic()
    parts = block(nr * DX, nz * DX, DX, mat, geometry)
    rng = np.random.default_rng(seed)
    parts.x[:] += jitter * DX * rng.uniform(-1, 1, parts.x.shape)
    parts.x[:, 0] = np.abs(parts.x[:, 0])
    if geometry == "axisymmetric":
        # keep the ring masses consistent with rho0 at the new radii
        parts.m[:] = mat.rho0 * 2 * np.pi * parts.x[:, 0] * DX * DX
    return mat, parts


def _random_state(parts, seed=1):
    rng = np.random.default_rng(seed)
    parts.v[:] = rng.normal(0.0, 3.0, parts.v.shape)
    parts.s[:] = rng.normal(0.0, 2e7, parts.s.shape)
    parts.s[:, 2] = -parts.s[:, 0] - parts.s[:, 1]         # traceless deviator
    parts.p[:] = rng.normal(0.0, 5e7, parts.p.shape)


@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_corrected_gradient_is_exact_for_linear_fields(geometry):
    """v = v0 + G x: the corrected strain rate and spin equal the exact ones wherever the
    correction is fully applied (the bulk and next to the axis), on a disordered lattice."""
    mat, parts = _disordered(geometry)
    gmat = np.array([[30.0, -12.0], [7.0, -25.0]])      # [[du/dr, du/dz], [dv/dr, dv/dz]] [1/s]
    if geometry == "axisymmetric":
        gmat[0, 1] = 0.0                                  # u must vanish on the axis: u = a r
        gmat[1, 0] = 0.0                                  # v even in r
        v0 = np.array([0.0, 2.0])
    else:
        v0 = np.array([1.0, 2.0])
    parts.v[:] = v0 + parts.x @ gmat.T
    bnd = Boundary() if geometry == "axisymmetric" else Boundary(axis="free")
    tgt = Target(parts, mat, boundary=bnd, geometry=geometry)
    d, w = tgt.strain_rates()
    full = tgt._cm[:, 4] == 1.0
    assert full.sum() > 0.4 * len(full)
    np.testing.assert_allclose(d[full, 0], gmat[0, 0], atol=1e-9)
    np.testing.assert_allclose(d[full, 1], gmat[1, 1], atol=1e-9)
    np.testing.assert_allclose(d[full, 3], 0.5 * (gmat[0, 1] + gmat[1, 0]), atol=1e-9)
    np.testing.assert_allclose(w[full], 0.5 * (gmat[0, 1] - gmat[1, 0]), atol=1e-9)
    if geometry == "axisymmetric":
        np.testing.assert_allclose(d[:, 2], gmat[0, 0], rtol=1e-12)   # u / r for u = a r


@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_forces_conserve_momentum_pair_by_pair(geometry):
    """Random stresses and velocities on a disordered lattice: sum_i m_i a_i = 0 in z (and in r
    for planar without mirrors) to round-off, viscosity and artificial stress included."""
    mat, parts = _disordered(geometry, seed=3)
    _random_state(parts, seed=4)
    bnd = Boundary() if geometry == "axisymmetric" else Boundary(axis="free")
    tgt = Target(parts, mat, numerics=SPHNumerics(tensile_instability="artificial_stress"),
                 boundary=bnd, geometry=geometry)
    tgt.compute_rates()
    f = parts.m[:, None] * tgt.state.a
    scale = np.abs(f).sum(axis=0)
    assert abs(f[:, 1].sum()) < 1e-13 * scale[1]
    if geometry == "planar":
        assert abs(f[:, 0].sum()) < 1e-13 * scale[0]


@pytest.mark.parametrize("geometry, boundary", [
    ("axisymmetric", Boundary()), ("axisymmetric", Boundary(outer="confined")),
    ("planar", Boundary(axis="free")), ("planar", Boundary(outer="confined")),
])
def test_forces_are_conjugate_to_strain_rates(geometry, boundary):
    """Without viscosity the stress forces do exactly the work the stress does on the strain
    rate: sum_i m_i a_i . v_i = -sum_i V_i sigma_i : d_i (V = m / rho), for random fields,
    mirror images and the hoop term included. This is what makes the scheme energy-consistent
    and stable."""
    mat, parts = _disordered(geometry, seed=5)
    _random_state(parts, seed=6)
    tgt = Target(parts, mat, numerics=SPHNumerics(c_l=0.0, c_q=0.0), boundary=boundary,
                 geometry=geometry)
    d, _ = tgt.strain_rates()          # also the gradient correction at these positions
    tgt.compute_rates()
    st = tgt.state
    power = float(np.sum(st.m * np.einsum("ij,ij->i", st.a, st.v)))
    sig = st.s.copy()
    sig[:, :3] -= st.p[:, None]
    work = float(np.sum(st.m / st.rho * (sig[:, 0] * d[:, 0] + sig[:, 1] * d[:, 1]
                                         + sig[:, 2] * d[:, 2] + 2 * sig[:, 3] * d[:, 3])))
    scale = float(np.sum(st.m * np.abs(np.einsum("ij,ij->i", st.a, st.v))))
    assert abs(power + work) < 1e-11 * scale


def test_viscosity_dissipates():
    """Approaching particles: viscous heating >= 0 per particle, and the viscous forces remove
    exactly the kinetic-energy rate that heats the particles."""
    mat, parts = _disordered("planar", seed=7)
    rng = np.random.default_rng(8)
    parts.v[:] = rng.normal(0.0, 20.0, parts.v.shape)
    tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry="planar")
    tgt.compute_rates()
    a_all = tgt.state.a.copy()
    heat = tgt.devis.copy()
    assert np.all(heat >= 0.0) and heat.max() > 0.0
    # the same without viscosity: the difference is the viscous force
    tgt2 = Target(parts.copy(), mat, numerics=SPHNumerics(c_l=0.0, c_q=0.0),
                  boundary=Boundary(axis="free"), geometry="planar")
    tgt2.compute_rates()
    a_visc = a_all - tgt2.state.a
    power = float(np.sum(parts.m * np.einsum("ij,ij->i", a_visc, parts.v)))
    assert power < 0.0
    assert power == pytest.approx(-float(np.sum(parts.m * heat)), rel=1e-10)


def test_reductions_match_numpy_and_are_serial():
    """weighted_sum and kinetic_and_momentum (the step's energy and momentum sums, kept out of
    numpy's BLAS-threaded dot) equal numpy's values to round-off and are repeatable bit for bit."""
    from sph import rates

    rng = np.random.default_rng(3)
    m = rng.uniform(1e-4, 1e-2, 50_001)
    e = rng.normal(0.0, 1e3, m.size)
    v = rng.normal(0.0, 300.0, (m.size, 2))
    assert rates.weighted_sum(m, e) == pytest.approx(float(np.dot(m, e)), rel=1e-12)
    ke, pr, pz = rates.kinetic_and_momentum(m, v)
    assert ke == pytest.approx(0.5 * float(np.dot(m, (v * v).sum(axis=1))), rel=1e-12)
    assert (pr, pz) == pytest.approx(tuple(m @ v), rel=1e-11)
    assert rates.kinetic_and_momentum(m, v) == (ke, pr, pz)


def test_subnormal_tails_are_flushed():
    """Velocities below V_FLUSH (kick-drift) and stresses below S_FLUSH (material update) are
    stored as exactly 0, so the subnormal tail ahead of a wave never reaches the pair loops;
    values above the floors are untouched."""
    from sph import rates
    from sph.materials import update_material

    n = 4
    x = np.column_stack([np.full(n, 0.01), np.zeros(n)])
    v = np.array([[1e-31, -1e-31], [1e-29, 5e-320], [2.0, -3.0], [0.0, 0.0]])
    a = np.zeros((n, 2))
    s = np.zeros((n, 4))
    rates.kick_drift_loop(x, v, a, 1e-9, np.zeros(n, bool), True, False, np.inf, s)
    assert v[0, 0] == 0.0 and v[0, 1] == 0.0 and v[1, 1] == 0.0
    assert v[1, 0] == 1e-29 and v[2, 0] == 2.0 and v[2, 1] == -3.0

    mat = paper_elastic()
    rho = np.full(n, mat.rho0)
    rho[3] = mat.rho0 * (1.0 + 1e-6)
    s = np.array([[1e-21, -1e-21, 0.0, 5e-22], [1e-19, 0.0, 0.0, 0.0], [0.0] * 4, [0.0] * 4])
    p = np.zeros(n)
    d = np.zeros((n, 4))
    update_material(mat.code, mat.to_array(), 1e-9, rho, np.zeros(n), d, np.zeros(n), s, p,
                    np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
    assert np.all(s[0] == 0.0) and s[1, 0] == pytest.approx(1e-19)
    assert p[3] == pytest.approx(mat.bulk_modulus * 1e-6, rel=1e-6)


def _with_wall(geometry, seed, wall_stress="image"):
    """The disordered block with a few layers of wall particles (sph.wall) below its bottom row,
    a wall moving at random velocities and tilted normals; all pairs active (every target
    particle presses on the wall: compressive random stress); wall_stress as SPHNumerics."""
    mat, parts = _disordered(geometry, seed=seed, nr=8, nz=8)
    _random_state(parts, seed=seed + 1)
    parts.p[:] = np.abs(parts.p) + 2e8              # compressive: n . S . n < 0 for every pair
    rng = np.random.default_rng(seed + 2)
    xw = flat_wall(8 * DX, DX)[0]
    k = len(xw)
    ang = rng.uniform(-0.3, 0.3, k)
    nw = np.column_stack([np.sin(ang), np.cos(ang)])  # outward normal, towards the target (+z)
    vw = rng.normal(0.0, 3.0, (k, 2))
    bnd = Boundary() if geometry == "axisymmetric" else Boundary(axis="free")
    tgt = Target(parts, mat, numerics=SPHNumerics(c_l=0.0, c_q=0.0, wall_stress=wall_stress),
                 boundary=bnd, geometry=geometry,
                 wall=(xw, vw, nw, np.full(k, DX * DX), np.full(k, DX)))
    return tgt, vw


@pytest.mark.parametrize("wall_stress", ["image", "extrapolated"])
@pytest.mark.parametrize("geometry", ["axisymmetric", "planar"])
def test_wall_pairs_conserve_momentum_and_are_conjugate(geometry, wall_stress):
    """Target-wall pairs (sph.wall): the wall particles' forces are minus the forces on the
    target (z exactly; r too in planar without mirrors), and the pair forces do exactly the
    work of the stress on the strain rate they induce: sum m a . v + sum F_w . V_w =
    -sum V sigma : d, mirror images included; with the extrapolated normal stress, the share
    of its power that goes to the particles around each wall particle included."""
    tgt, vw = _with_wall(geometry, seed=11, wall_stress=wall_stress)
    d, _ = tgt.strain_rates()
    tgt.compute_rates()
    st = tgt.state
    f_t = st.m[:, None] * st.a
    f_w = tgt.wall_forces()
    assert np.abs(f_w).sum() > 0.01 * np.abs(f_t).sum()      # the wall does act
    tot = f_t.sum(axis=0) + f_w.sum(axis=0)
    scale = np.abs(f_t).sum(axis=0) + np.abs(f_w).sum(axis=0)
    assert abs(tot[1]) < 1e-12 * scale[1]
    if geometry == "planar":
        assert abs(tot[0]) < 1e-12 * scale[0]
    power = float(np.sum(f_t * st.v)) + float(np.sum(f_w * vw))
    sig = st.s.copy()
    sig[:, :3] -= st.p[:, None]
    work = float(np.sum(st.m / st.rho * (sig[:, 0] * d[:, 0] + sig[:, 1] * d[:, 1]
                                         + sig[:, 2] * d[:, 2] + 2 * sig[:, 3] * d[:, 3])))
    scale = float(np.sum(np.abs(f_t * st.v))) + float(np.sum(np.abs(f_w * vw)))
    assert abs(power + work) < 1e-11 * scale


def test_extrapolated_wall_stress_is_the_image_under_a_uniform_stress():
    """numerics.wall_stress = "extrapolated" (sph.wall): under a uniform stress (no gradient
    correction, so S_j = sigma for every particle) the Shepard average around each wall
    particle is that stress, and the wall forces are the image's to round-off; with the random
    stress of the disordered block they differ."""
    forces = {}
    for mode in ("image", "extrapolated"):
        mat = paper_elastic()
        parts = block(8 * DX, 6 * DX, DX, mat, "planar")
        parts.p[:] = 3e8
        parts.s[:, 0], parts.s[:, 1], parts.s[:, 2], parts.s[:, 3] = 4e7, -1e7, -3e7, 2e7
        parts.v[:, 1] = -5.0
        tgt = Target(parts, mat, numerics=SPHNumerics(gradient_correction=False,
                                                      wall_stress=mode),
                     boundary=Boundary(axis="free"), geometry="planar",
                     wall=flat_wall(8 * DX, DX))
        tgt.compute_rates()
        forces[mode] = tgt.wall_forces().copy()
    scale = np.abs(forces["image"]).sum()
    assert scale > 0.0
    assert np.abs(forces["image"] - forces["extrapolated"]).sum() < 1e-12 * scale
    f_img = _with_wall("axisymmetric", seed=5)[0]
    f_ext = _with_wall("axisymmetric", seed=5, wall_stress="extrapolated")[0]
    f_img.compute_rates()
    f_ext.compute_rates()
    diff = np.abs(f_img.wall_forces() - f_ext.wall_forces()).sum()
    assert diff > 1e-3 * np.abs(f_img.wall_forces()).sum()


def test_wall_static_pressure_holds_a_particle_row():
    """A uniform pressure on a target resting on a static wall: the wall pairs cancel the
    bottom row's own pressure push, so the row next to the wall feels no more force than the
    row above it: |a| of the first row (away from the block's free sides) below 1e-4 of the push
    p / (rho dx) that the same row feels at a free surface (measured 1e-5 beside the free
    sides, 3e-9 between them)."""
    mat = paper_elastic()
    parts = block(8 * DX, 8 * DX, DX, mat, "planar")
    parts.p[:] = 1e8
    tgt = Target(parts, mat, boundary=Boundary(axis="free"), geometry="planar",
                 wall=flat_wall(8 * DX, DX))
    tgt.compute_rates()
    a = tgt.state.a
    bottom = parts.x[:, 1] < DX
    side = (parts.x[:, 0] < 2 * DX) | (parts.x[:, 0] > 6 * DX) | (parts.x[:, 1] > 5 * DX)
    free_push = 1e8 / (mat.rho0 * DX)
    assert np.abs(a[bottom & ~side, 1]).max() < 1e-4 * free_push
    free = Target(block(8 * DX, 8 * DX, DX, mat, "planar"), mat, boundary=Boundary(axis="free"),
                  geometry="planar")
    free.state.p[:] = 1e8
    free.compute_rates()
    assert np.abs(free.state.a[bottom & ~side, 1]).max() > 0.1 * free_push


@pytest.mark.parametrize("mode", [rates.SWITCH_CULLEN_DEHNEN, rates.SWITCH_MORRIS_MONAGHAN])
def test_alpha_floor_sleeps_in_shear_and_stays_in_compression(mode):
    """sph.rates.alpha_loop on isolated particles held at a steady expansion (div v > 0 and
    unchanging: both switches' sources are zero): from alpha = 1 the coefficient decays to its
    floor. With the constant floor that is alpha_min with and without spin; with the Balsara
    floor it is alpha_min f, f = |div v| / (|div v| + |curl v| + 1e-4 c / h): alpha_min without
    spin, 1 % of it where the curl is 99 times the divergence (the lining sliding along a
    projectile is such a shear flow)."""
    n, c, hh, amin = 2, 3000.0, 1e-3, 0.02
    pk = np.zeros((n, rates.NPK))
    pk[:, rates.PK_R] = [1e-2, 1.0]          # far apart: no neighbours
    pk[:, rates.PK_HH] = hh
    pk[:, rates.PK_C] = c
    pk[:, rates.PK_A] = np.pi * hh ** 2
    idx = np.zeros((n, 1), dtype=np.int64)
    cnt = np.zeros(n, dtype=np.int64)
    div = 1e5                                 # [1/s], 1e-4 c / h = 150 1/s beside it
    d = np.zeros((n, 4))
    d[:, 1] = div                             # d_zz: expansion along z
    w = np.array([0.0, 99.0 * abs(div) / 2.0])    # |curl v| = 2 |w_rz| = 99 |div v|
    tau = 2 * hh / (2 * 0.05 * c)    # alpha_loop's h / (2 l v_sig), h = 2 hh, v_sig = c
    for floor_shear, expect in ((False, [amin, amin]), (True, [amin, amin / 100.0])):
        alpha = np.ones(n)
        divprev = d[:, :3].sum(axis=1).copy()
        aloc = np.zeros(n)
        for _ in range(200):
            rates.alpha_loop(pk, idx, cnt, d, tau, mode, amin, 1.0, 0.05, 1.0, alpha, divprev,
                             aloc, w, floor_shear)
        f = abs(div) / (abs(div) + 2 * w + 1e-4 * c / (2 * hh))
        exact = amin * f if floor_shear else np.full(n, amin)
        np.testing.assert_allclose(alpha, exact, rtol=1e-9)
        np.testing.assert_allclose(alpha, expect, rtol=0.02)
