"""Lattices: exact areas and ring volumes, spacing, containment, counts, transitions, validation."""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph import lattice
from sph.errors import ParameterError
from sph.kernel import half_h
from sph.neighbours import NeighbourList

from sph.kernel import kernel_moments


def check_tiling(lat, radius, thickness, r0=0.0, z0=0.0, min_spacing=None):
    x, area = lat.x, lat.area
    assert x.shape == (len(area), 2) and lat.dx.shape == area.shape
    # the areas tile the section: total exact to rounding
    assert area.sum() == pytest.approx(radius * thickness, rel=1e-13)
    # ring volumes: the midpoint rule is exact for r, so sum 2 pi r A = pi ((r0+R)^2 - r0^2) T
    ring = (2 * math.pi * x[:, 0] * area).sum()
    assert ring == pytest.approx(math.pi * ((r0 + radius) ** 2 - r0**2) * thickness, rel=1e-13)
    # every centre strictly inside, at least half a cell from the faces
    half = 0.5 * np.sqrt(area) * (1 - 1e-9) * 0.66  # cells may be up to 1.5:1 at the outer edge
    assert np.all(x[:, 0] - r0 >= half) and np.all(r0 + radius - x[:, 0] >= half)
    assert np.all(x[:, 1] - z0 >= half) and np.all(z0 + thickness - x[:, 1] >= half)
    # no two particles closer than 0.99 of the smallest spacing
    d, _ = cKDTree(x).query(x, k=2)
    spacing = lat.dx.min() if min_spacing is None else min_spacing
    assert d[:, 1].min() >= 0.99 * spacing
    return d[:, 1]


def test_uniform_axisymmetric():
    lat = lattice.uniform(0.03, 0.05, 1e-3)
    assert len(lat.x) == 30 * 50
    np.testing.assert_allclose(lat.area, 1e-6, rtol=1e-12)
    np.testing.assert_allclose(lat.dx, 1e-3, rtol=1e-12)
    assert lat.x[:, 0].min() == pytest.approx(0.5e-3) and lat.x[:, 1].min() == pytest.approx(0.5e-3)
    assert lat.x[:, 0].max() == pytest.approx(0.0295) and lat.x[:, 1].max() == pytest.approx(0.0495)
    d = check_tiling(lat, 0.03, 0.05)
    np.testing.assert_allclose(d, 1e-3, rtol=1e-9)  # nearest neighbour exactly dx
    # rows of increasing z, r increasing within a row
    assert np.all(np.diff(lat.x[:, 1]) >= 0)


def test_uniform_planar_with_origin_and_unfit_size():
    # 0.0105 / 1e-3 is not whole: 10 (or 11) cells stretched to fit, area still exact
    lat = lattice.uniform(0.0105, 0.02, 1e-3, geometry="planar", origin=(-0.005, 0.1))
    check_tiling(lat, 0.0105, 0.02, -0.005, 0.1, min_spacing=0.0105 / 11)
    assert lat.x[:, 1].min() == pytest.approx(0.1005)


def test_uniform_annulus_ring_volume():
    lat = lattice.uniform(0.02, 0.01, 1e-3, origin=(0.05, 0.0))
    check_tiling(lat, 0.02, 0.01, r0=0.05)


@pytest.mark.parametrize(
    "args, expected",
    [
        # core 10 x 20 cells of 1 mm + (40*60 - 10*20) mm^2 / 4 mm^2
        (dict(radius=0.04, thickness=0.06, core_radius=0.01, core_depth=0.02, levels=2), 200 + 550),
        # band 3: bounds r 10 -> 16 mm, z 20 -> 26 -> 28 mm (multiples of the next spacing)
        (dict(radius=0.04, thickness=0.06, core_radius=0.01, core_depth=0.02, levels=3, band=3),
         200 + (16 * 28 - 200) // 4 + (2400 - 16 * 28) // 16),
        # core radius clipped to the body: a fine column, coarse only at depth
        (dict(radius=0.04, thickness=0.06, core_radius=1.0, core_depth=0.02, levels=2), 800 + 400),
        # core covering the body: uniform
        (dict(radius=0.04, thickness=0.06, core_radius=1.0, core_depth=1.0, levels=3), 2400),
        (dict(radius=0.04, thickness=0.06, core_radius=0.01, core_depth=0.02, levels=1), 2400),
    ],
)
def test_graded_counts_and_tiling(args, expected):
    lat = lattice.graded(dx_fine=1e-3, **args)
    assert len(lat.x) == expected
    check_tiling(lat, args["radius"], args["thickness"])
    # the estimate from the level bounds is exact here (every bound a whole number of cells)
    assert lattice.graded_count(dx_fine=1e-3, **args) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("band", [1, 8, 32, 200])
def test_graded_count_follows_the_band_on_uneven_bounds(band):
    """Bounds that are not whole cells (37 x 53 mm, core 9.3 x 21.7 mm, 4 levels): the
    estimate is the lattice's count to within the partial edge cells (a few per cent)."""
    args = dict(radius=0.037, thickness=0.053, dx_fine=1e-3, core_radius=0.0093,
                core_depth=0.0217, levels=4, band=band)
    n = len(lattice.graded(**args).x)
    assert lattice.graded_count(**args) == pytest.approx(n, rel=0.05)


def test_graded_unfit_sizes_four_levels():
    """Sizes that are no multiple of the coarse spacing: still an exact tiling."""
    lat = lattice.graded(0.0977, 0.2133, 1e-3, 0.021, 0.05, levels=4)
    check_tiling(lat, 0.0977, 0.2133)
    assert set(np.round(lat.dx[lat.dx < 7e-3] * 1e3, 9)) == {1.0, 2.0, 4.0}


def test_graded_transition_gap():
    """Across a transition the rows are (dx_fine + dx_coarse) / 2 apart, aligned with the edge."""
    lat = lattice.graded(0.04, 0.06, 1e-3, 0.01, 0.02, levels=2)
    x, dx = lat.x, lat.dx
    fine_z = np.unique(np.round(x[dx < 1.5e-3, 1], 12))
    coarse_z = np.unique(np.round(x[dx > 1.5e-3, 1], 12))
    first_coarse_below_core = coarse_z[coarse_z > 0.02].min()
    assert first_coarse_below_core - fine_z.max() == pytest.approx(1.5e-3, rel=1e-9)
    fine_r = x[dx < 1.5e-3, 0].max()
    coarse_r = x[(dx > 1.5e-3) & (x[:, 1] < 0.02), 0].min()
    assert coarse_r - fine_r == pytest.approx(1.5e-3, rel=1e-9)


def test_kernel_sum_across_transition():
    """sum_j A_j W_ij (self included) near the fine/coarse boundaries, away from the free faces.

    The pairwise h_ij = hh_i + hh_j is not a partition of unity where sizes change: measured
    0.945 (first coarse row) .. 1.065 (last fine row) along a straight transition, up to 1.099
    at the re-entrant corner of the core (levels 2 and 3); 1.0014 in the uniform parts. The
    bounds below are the measured ones plus a small margin.
    """
    for levels in (2, 3):
        lat = lattice.graded(0.08, 0.12, 1e-3, 0.02, 0.03, levels, band=4)
        hh = half_h(lat.area)
        nl = NeighbourList()
        nl.update(lat.x, hh)
        s, _, _ = kernel_moments(lat.x, lat.area, hh, nl.idx, nl.cnt)
        reach = 4 * hh  # support radius of a pair of equal particles
        inner = ((lat.x[:, 0] > 2 * reach) & (lat.x[:, 1] > 2 * reach)
                 & (lat.x[:, 0] < 0.08 - 2 * reach) & (lat.x[:, 1] < 0.12 - 2 * reach))
        dev = s[inner] - 1.0
        assert dev.min() > -0.06 and dev.max() < 0.11
        assert dev.max() > 0.05  # the transition is really seen
        uniform_part = inner & (lat.x[:, 1] < 0.03 - 3e-3) & (lat.x[:, 0] < 0.02 - 3e-3)
        np.testing.assert_allclose(s[uniform_part], 1.00137, atol=1e-4)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: lattice.uniform(-0.1, 0.1, 1e-3), "radius"),
        (lambda: lattice.uniform(0.1, 0.0, 1e-3), "thickness"),
        (lambda: lattice.uniform(0.1, 0.1, 0.0), "dx"),
        (lambda: lattice.uniform(0.1, 0.1, 0.06), "dx"),
        (lambda: lattice.uniform(0.1, 0.01, 0.006), "dx"),
        (lambda: lattice.uniform(0.1, 0.1, 0.01, geometry="spherical"), "geometry"),
        (lambda: lattice.uniform(0.1, 0.1, 0.01, origin=(-0.1, 0.0)), "origin"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.0, 0.01), "core_radius"),
        (lambda: lattice.graded(0.1, 0.1, 0.08, 0.01, 0.01), "dx_fine"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.01, -1.0), "core_depth"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.01, 0.01, levels=0), "levels"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.01, 0.01, levels=5), "levels"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.01, 0.01, levels=2.5), "levels"),
        (lambda: lattice.graded(0.02, 0.1, 2e-3, 0.01, 0.01, levels=4), "levels"),
        (lambda: lattice.graded(0.1, 0.1, 1e-3, 0.01, 0.01, band=0), "band"),
        (lambda: lattice.uniform(float("nan"), 0.1, 1e-3), "radius"),
    ],
)
def test_validation(call, name):
    with pytest.raises(ParameterError, match=name) as err:
        call()
    assert "\n" not in str(err.value)
