"""Neighbour list against brute force; overflow; skin logic; thread-count independence."""

import numba
import numpy as np
import pytest

from sph import lattice
from sph.errors import ParameterError
from sph.kernel import half_h
from sph.neighbours import NeighbourList


def brute_pairs(x, hh, skin):
    """All ordered pairs i != j with |x_i - x_j| < 2 (hh_i + hh_j) + skin, sorted, O(N^2)."""
    d = x[:, None, :] - x[None, :, :]
    d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    rr = 2.0 * (hh[:, None] + hh[None, :]) + skin
    m = d2 < rr * rr
    np.fill_diagonal(m, False)
    return np.argwhere(m)


def random_cloud(n=2000, seed=0):
    """Random points in a 1 x 0.5 box, hh varying by factors of 2 (three classes)."""
    rng = np.random.default_rng(seed)
    x = rng.random((n, 2)) * [1.0, 0.5]
    hh = 0.006 * 2.0 ** rng.integers(0, 3, n)
    return x, hh


def check_rows(nl):
    """Rows sorted strictly ascending, self excluded, within capacity, unused slots -1."""
    assert nl.cnt.max() <= nl.capacity
    for i in range(nl.cnt.size):
        row = nl.idx[i, : nl.cnt[i]]
        assert np.all(np.diff(row) > 0) and np.all(row >= 0)
        assert i not in row
        assert np.all(nl.idx[i, nl.cnt[i]:] == -1)


def test_random_cloud_matches_brute_force():
    x, hh = random_cloud()
    nl = NeighbourList()
    assert nl.update(x, hh)
    ref = brute_pairs(x, hh, nl.skin)
    assert len(ref) > 20 * len(x)  # a non-trivial test
    np.testing.assert_array_equal(nl.pairs(), ref)
    check_rows(nl)
    # full lists: symmetric
    p = set(map(tuple, nl.pairs()))
    assert p == {(j, i) for i, j in p}


def test_graded_lattice_matches_brute_force():
    lat = lattice.graded(0.04, 0.05, 0.25e-3, 0.005, 0.01, levels=4, band=3)  # 1472 points
    hh = half_h(lat.area)
    assert len(np.unique(np.round(hh / hh.min(), 6))) >= 4  # four particle sizes (and stretched)
    nl = NeighbourList()
    nl.update(lat.x, hh)
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(lat.x, hh, nl.skin))
    check_rows(nl)


def test_overflow_grows_capacity_and_stays_exact():
    x, hh = random_cloud(seed=3)
    nl = NeighbourList(capacity=4)
    nl.update(x, hh)
    assert nl.n_regrows >= 1
    assert nl.capacity >= nl.max_count > 4
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(x, hh, nl.skin))
    check_rows(nl)


def test_skin_small_moves_keep_list_large_moves_rebuild():
    x, hh = random_cloud(n=1500, seed=5)
    nl = NeighbourList(skin_factor=0.25)
    nl.update(x, hh)
    rng = np.random.default_rng(7)
    y = x.copy()
    # random walk, each step well below the skin: the list must stay a superset of the true
    # pairs until the update rebuilds it, and rebuild once the drift reaches skin / 2
    at_build = np.zeros((len(x), len(x)), bool)
    at_build[tuple(brute_pairs(x, hh, 0.0).T)] = True
    entered = 0  # true pairs that were outside the support at the build: the skin was needed
    rebuilt_after = None
    for step in range(1, 200):
        y += rng.normal(size=y.shape) * 0.03 * nl.skin
        listed = np.zeros((len(y), len(y)), bool)
        listed[tuple(nl.pairs().T)] = True
        true = brute_pairs(y, hh, 0.0)
        assert listed[tuple(true.T)].all()
        entered = max(entered, int((~at_build[tuple(true.T)]).sum()))
        drift = np.sqrt(((y - nl._x_ref) ** 2).sum(axis=1)).max()
        skin = nl.skin
        rebuilt = nl.update(y, hh)
        assert rebuilt == (drift >= 0.5 * skin)
        if rebuilt:
            rebuilt_after = step
            break
    assert rebuilt_after is not None and rebuilt_after > 1
    assert entered > 0
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(y, hh, nl.skin))
    assert nl.n_builds == 2


def test_growing_hh_triggers_rebuild():
    x, hh = random_cloud(n=500, seed=2)
    nl = NeighbourList()
    nl.update(x, hh)
    assert not nl.update(x, hh * (1.0 + 0.2 * nl.skin / (2 * hh.max())))   # 2 dhh < skin/2
    hh2 = hh + 0.26 * nl.skin
    assert nl.update(x, hh2)                                                # 2 dhh > skin/2
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(x, hh2, nl.skin))


def test_far_particles_and_new_box():
    x, hh = random_cloud(n=800, seed=4)
    x[0] = [50.0, -30.0]  # far outside: the grid follows the bounding box, cells get enlarged
    x[1] = [50.01, -30.0]
    nl = NeighbourList()
    nl.update(x, hh)
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(x, hh, nl.skin))
    assert 1 in nl.idx[0, : nl.cnt[0]]
    nl.update(x + [3.0, 4.0], hh)  # a rigid translation by 5 m rebuilds on a shifted box
    assert nl.n_builds == 2
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(x, hh, nl.skin))
    check_rows(nl)
    # spread the points apart: fewer neighbours, the freed slots are reset to -1
    assert nl.update(2.0 * x, hh)
    np.testing.assert_array_equal(nl.pairs(), brute_pairs(2.0 * x, hh, nl.skin))
    check_rows(nl)


def test_identical_with_one_and_two_threads():
    x, hh = random_cloud(n=3000, seed=9)
    before = numba.get_num_threads()
    try:
        out = []
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(t)
            nl = NeighbourList()
            nl.update(x, hh)
            out.append((nl.idx.copy(), nl.cnt.copy()))
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(out[0][1], out[1][1])
    np.testing.assert_array_equal(out[0][0], out[1][0])  # the whole array, unused slots too


def test_uniform_lattice_counts():
    """On a square lattice (h = 1.128 dx, support + skin = 2.54 dx) an interior particle has the
    20 lattice points within 2.54 dx: the rings at 1, sqrt2, 2, sqrt5 (4 + 4 + 4 + 8)."""
    lat = lattice.uniform(0.02, 0.02, 1e-3, geometry="planar")
    nl = NeighbourList()
    nl.update(lat.x, half_h(lat.area))
    interior = np.all((lat.x > 0.004) & (lat.x < 0.016), axis=1)
    assert np.all(nl.cnt[interior] == 20)


def test_bad_parameters():
    with pytest.raises(ParameterError, match="skin_factor"):
        NeighbourList(skin_factor=0.0)
    with pytest.raises(ParameterError, match="capacity"):
        NeighbourList(capacity=0)
    with pytest.raises(FloatingPointError):
        NeighbourList().update(np.array([[0.0, np.nan], [1.0, 1.0]]), np.ones(2))


def test_empty_and_single():
    nl = NeighbourList()
    nl.update(np.zeros((1, 2)), np.ones(1))
    assert nl.cnt.tolist() == [0]
    nl.update(np.zeros((0, 2)), np.zeros(0))
    assert nl.idx.shape[0] == 0


def test_list_valid_inside_a_running_target():
    """The benchmark's impact case (benchmarks/sph_step.py, 2000 particles): after each step of
    a running Target the list (with its skin) still holds every true pair of the current state,
    and the list is rebuilt as the struck particles move; the script's figures are produced."""
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "sph_step.py"
    spec = importlib.util.spec_from_file_location("sph_step", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    target, _ = bench.build_target(2000)
    for _ in range(8):
        target.step()
        nl = target.nlist
        x = target.state.x
        hh = 0.5 * target.smoothing_length  # h_i = 2 hh_i, as the list last saw them
        n = len(x)
        listed = np.zeros((n, n), bool)
        listed[tuple(nl.pairs().T)] = True
        assert listed[tuple(brute_pairs(x, hh, 0.0).T)].all()
    assert target.nlist.n_builds >= 2
    r = bench.run(2000, 1, steps=3, warmup=1, calibration=False)
    assert r["particles"] > 1500 and r["steps"] == 3 and r["particle_steps_per_s"] > 0
    json.dumps(r)


def test_checkpoint_resumes_identically():
    """get_state / set_state: a restored list rebuilds exactly when the original does."""
    x, hh = random_cloud(n=600, seed=11)
    a = NeighbourList()
    a.update(x, hh)
    snap = a.get_state()
    b = NeighbourList()
    b.set_state(snap)
    rng = np.random.default_rng(1)
    y = x.copy()
    for _ in range(30):
        y += rng.normal(size=y.shape) * 0.05 * a.skin
        assert a.update(y, hh) == b.update(y, hh)
        np.testing.assert_array_equal(a.idx, b.idx)
        np.testing.assert_array_equal(a.cnt, b.cnt)
    assert a.n_builds == b.n_builds > 1
    fresh = NeighbourList()
    fresh.set_state({})
    assert fresh.get_state() == {} and fresh.update(y, hh)
