"""The cubic-spline kernel of eq. (6): normalisation, derivative, support, lattice sums."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from sph import lattice
from sph.kernel import ALPHA, SUPPORT, dw_cubic, half_h, kernel_moments, w_cubic
from sph.neighbours import NeighbourList


@pytest.mark.parametrize("h", [1e-3, 0.37, 2.0])
def test_normalisation(h):
    """2 pi int_0^2h W(r) r dr = 1 (the integral of W over the plane)."""
    total = 2 * math.pi * sum(quad(lambda r: w_cubic(r, h) * r, a * h, b * h, epsabs=0, epsrel=1e-12)[0]
                              for a, b in ((0, 1), (1, 2)))
    assert total == pytest.approx(1.0, abs=1e-6)


def test_hand_values():
    h = 0.5
    sigma = 10 / (7 * math.pi * h * h)
    assert w_cubic(0.0, h) == pytest.approx(sigma)
    assert w_cubic(h, h) == pytest.approx(0.25 * sigma)            # both branches give 1/4 at q = 1
    assert w_cubic(1.5 * h, h) == pytest.approx(sigma * 0.25 * 0.125)
    assert dw_cubic(h, h) == pytest.approx(-0.75 * sigma / h)
    assert dw_cubic(0.0, h) == 0.0


def test_derivative_against_finite_difference():
    h = 0.8
    for r in np.linspace(0.01, 1.99, 57) * h:
        eps = 1e-6 * h
        fd = (w_cubic(r + eps, h) - w_cubic(r - eps, h)) / (2 * eps)
        assert dw_cubic(r, h) == pytest.approx(fd, rel=1e-6, abs=1e-9 / h**3)


def test_compact_support_and_continuity():
    h = 1.3
    for r in (2.0 * h, 2.0 * h * (1 + 1e-12), 3 * h, 100 * h):
        assert w_cubic(r, h) == 0.0 and dw_cubic(r, h) == 0.0
    assert SUPPORT == 2.0
    for q in (1.0, 2.0):  # W and dW/dr continuous at the branch points
        lo, hi = q * h * (1 - 1e-9), q * h * (1 + 1e-9)
        assert w_cubic(lo, h) == pytest.approx(w_cubic(hi, h), abs=1e-7)
        assert dw_cubic(lo, h) == pytest.approx(dw_cubic(hi, h), abs=1e-7)
    assert all(w_cubic(r, h) >= 0 and dw_cubic(r, h) <= 0 for r in np.linspace(0, 2.5 * h, 101))


def test_half_h_is_the_papers_smoothing_length():
    """alpha sqrt(V / r) with V = 2 pi r A equals sqrt(A / pi); a square lattice gives 1.128 dx."""
    area, r = 2.5e-6, 0.037
    assert half_h(area) == pytest.approx(ALPHA * math.sqrt(2 * math.pi * r * area / r), rel=1e-14)
    assert 2 * half_h(1.0) == pytest.approx(1.1284, abs=1e-4)
    np.testing.assert_allclose(half_h(np.array([1.0, 4.0])), [1 / math.sqrt(math.pi), 2 / math.sqrt(math.pi)])


def interior_moments(dx=1e-3):
    lat = lattice.uniform(20 * dx, 20 * dx, dx, geometry="planar")
    hh = half_h(lat.area)
    nl = NeighbourList()
    nl.update(lat.x, hh)
    s0, grad, hoop = kernel_moments(lat.x, lat.area, hh, nl.idx, nl.cnt)
    inner = np.all((lat.x > 5 * dx) & (lat.x < 15 * dx), axis=1)
    assert inner.sum() == 100
    return s0[inner], grad[inner], hoop[inner]


def test_square_lattice_sums():
    """Interior of a square lattice, h = 1.128 dx: sum_j A_j W_ij = 1 within 1 % (measured
    1.00137), sum_j A_j grad W_ij = 0 (by symmetry, to rounding; scale 1/dx), and the hoop sum
    sum_j -W'_ij A_j r_ij / 2 = 1 in the continuum, measured 0.98858 for h/dx = 1.128."""
    dx = 1e-3
    s0, grad, hoop = interior_moments(dx)
    assert np.all(np.abs(s0 - 1.0) < 0.01)
    np.testing.assert_allclose(s0, 1.0013697, atol=1e-6)
    assert np.abs(grad).max() * dx < 1e-10
    np.testing.assert_allclose(hoop, 0.9885790, atol=1e-6)
    assert np.all(np.abs(hoop - 1.0) < 0.02)


def test_lattice_sums_scale_free():
    """The same sums at another spacing (they depend on h/dx only)."""
    s0, _, hoop = interior_moments(dx=1e-3)
    s0b, _, hoopb = interior_moments(dx=0.37)
    np.testing.assert_allclose(s0b.mean(), s0.mean(), rtol=1e-12)
    np.testing.assert_allclose(hoopb.mean(), hoop.mean(), rtol=1e-12)
