"""The contact surface: axis excluded, closed chain, unit outward normals, divergence identities."""

import numpy as np
import pytest

from fem import make_body

from .conftest import cylinder


def segment_lengths(s):
    t = s.x[s.segments[:, 1]] - s.x[s.segments[:, 0]]
    return np.hypot(t[:, 0], t[:, 1])


@pytest.mark.parametrize("kind", ["tri", "quad", "tri2", "quad2"])
@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_cylinder_surface(model, kind):
    R, L, nr, nz = 0.005, 0.02, 3, 8
    body = make_body(model, cylinder(R=R, L=L, nr=nr, nz=nz, kind=kind))
    s = body.surface()
    per = 2 if kind.endswith("2") else 1  # quadratic facets are split at their midside node
    assert s.segments.shape == (per * (2 * nr + nz), 2)
    assert s.x.shape == (s.segments.shape[0] + 1, 2)  # an open chain from axis to axis
    assert np.all(s.x[s.segments].mean(axis=1)[:, 0] > 0)  # no axis segment
    np.testing.assert_allclose(np.hypot(*s.normals.T), 1.0, rtol=1e-14)
    # outward: rear face (0, -1), shank (1, 0), nose face (0, 1)
    mid = s.x[s.segments].mean(axis=1)
    rear, nose = mid[:, 1] < -L + 1e-12, mid[:, 1] > -1e-12
    shank = ~rear & ~nose
    np.testing.assert_allclose(s.normals[rear], [[0, -1]] * rear.sum(), atol=1e-14)
    np.testing.assert_allclose(s.normals[nose], [[0, 1]] * nose.sum(), atol=1e-14)
    np.testing.assert_allclose(s.normals[shank], [[1, 0]] * shank.sum(), atol=1e-14)
    # counter-clockwise chain: each segment ends where the next one starts
    a, b = s.segments[:, 0], s.segments[:, 1]
    assert len(set(a)) == len(a) and len(set(b)) == len(b)
    assert len(set(a) - set(b)) == 1 and len(set(b) - set(a)) == 1


def test_divergence_identities_on_a_tapered_body():
    """Closed curve: sum n L = (axis length, 0); ring projected areas: sum n_z r L = 0."""
    L = 0.03
    body = make_body("elastic", cylinder(R=0.004, L=L, nr=3, nz=9, taper=0.7))
    s = body.surface()
    lengths = segment_lengths(s)
    r_mid = s.x[s.segments].mean(axis=1)[:, 0]
    np.testing.assert_allclose((s.normals * lengths[:, None]).sum(axis=0), [L, 0.0], atol=1e-15)
    assert abs((s.normals[:, 1] * r_mid * lengths).sum()) < 1e-17


def test_mesh_without_axis_boundary_uses_the_r_equals_0_facets():
    mesh = cylinder(nr=2, nz=4)
    mesh_plain = type(mesh)(mesh.p, mesh.t)
    assert not mesh_plain.boundaries
    s1, s2 = make_body("rigid", mesh).surface(), make_body("rigid", mesh_plain).surface()
    np.testing.assert_array_equal(s1.x, s2.x)
    np.testing.assert_array_equal(s1.segments, s2.segments)


def test_elastic_normals_follow_the_deformation():
    body = make_body("elastic", cylinder(R=0.005, L=0.02, nr=2, nz=4))
    s = body.surface()
    shank = np.flatnonzero(np.isclose(s.x[s.segments].mean(axis=1)[:, 0], 0.005))
    # shear the body: u_r = 0.1 z  -> shank tilts, normal (1, -0.1)/|.|
    body.u[:, 0] = 0.1 * body.X[:, 1]
    s = body.surface()
    expected = np.tile([1, -0.1], (len(shank), 1)) / np.hypot(1, 0.1)
    np.testing.assert_allclose(s.normals[shank], expected, rtol=1e-12)


@pytest.mark.parametrize("model, kwargs", [("rigid", {}), ("elastic", {"damping": 1e-8}),
                                           ("elastoplastic", {"material": "4340_rc30"})])
def test_surface_internal_force_is_what_the_next_step_adds(model, kwargs):
    """Cancelling ``surface_internal_force()`` with the applied forces leaves every surface
    node's velocity unchanged by the step (what the rigid wall's constraint relies on), on a
    body deformed by a few steps of a non-uniform impact."""
    body = make_body(model, cylinder(R=0.005, L=0.02, nr=3, nz=8), **kwargs)
    body.place(z_tip=0.0, velocity=200.0)
    n = len(body.surface().x)
    push = np.zeros((n, 2))
    push[body.surface().x[:, 1] > -1e-9, 1] = -2e5      # the nose face is pushed back [N]
    for _ in range(20):
        body.advance(push, 0.5 * min(body.stable_dt(), 1e-7))
    f_int = body.surface_internal_force()
    assert f_int.shape == (n, 2)
    assert (np.abs(f_int).max() > 1.0) == (model != "rigid")   # deformed: real internal forces
    v_before = body.surface().v.copy()
    body.advance(-f_int, 0.5 * min(body.stable_dt(), 1e-7))
    np.testing.assert_allclose(body.surface().v, v_before, rtol=0.0, atol=1e-9)
