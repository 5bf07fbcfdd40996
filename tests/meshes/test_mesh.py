"""The gmsh mesh as scikit-fem sees it: volume, node use, boundaries, element types, threads."""

import dataclasses
import math
import threading

import numpy as np
import pytest
import skfem

from meshes import (GeometryError, analytic_volume, arc_centre, forrestal_1996, mesh_projectile,
                    mesh_volume, nose_length, unreferenced_nodes)

F = forrestal_1996()
SIZE = 1e-3
CASES = {
    "forrestal": F,
    "no_bore": dataclasses.replace(F, bore_diameter=0.0, bore_depth=0.0),
    "meplat": dataclasses.replace(F, meplat_radius=0.0015),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    p = CASES[request.param]
    return p, mesh_projectile(p, size=SIZE, cache=False)


def ring_volume_p1(mesh):
    """2 pi sum(area * r_centroid): exact for the polygonal half-section (Pappus per triangle)."""
    x = mesh.p[:, mesh.t]                      # (2, 3, n_elements)
    area = 0.5 * ((x[0, 1] - x[0, 0]) * (x[1, 2] - x[1, 0]) - (x[0, 2] - x[0, 0]) * (x[1, 1] - x[1, 0]))
    return 2.0 * math.pi * float(np.sum(area * x[0].mean(axis=0))), area


def test_volume_against_analytic(case):
    p, mesh = case
    v, area = ring_volume_p1(mesh)
    assert isinstance(mesh, skfem.MeshTri1)
    assert (area > 0).all(), "elements must be counter-clockwise in (r, z)"
    exact = analytic_volume(p)
    assert abs(v - exact) / exact < 5e-3
    assert abs(v - exact) / exact < 1e-3          # measured -1.5e-4 at 1 mm
    assert mesh_volume(mesh) == pytest.approx(v, rel=1e-12)   # skfem Functional agrees


def test_forrestal_mass_from_mesh():
    mesh = mesh_projectile(F, size=SIZE, cache=False)
    assert 7850.0 * mesh_volume(mesh) == pytest.approx(0.0686, rel=0.01)
    assert 7850.0 * mesh_volume(mesh) == pytest.approx(7850.0 * analytic_volume(F), rel=5e-3)


def test_every_node_used_and_r_nonnegative(case):
    _, mesh = case
    assert unreferenced_nodes(mesh).size == 0
    used = np.zeros(mesh.p.shape[1], bool)
    used[mesh.t.ravel()] = True
    assert used.all()
    assert mesh.p[0].min() >= -1e-12


def test_element_size(case):
    _, mesh = case
    e = mesh.facets
    length = np.linalg.norm(mesh.p[:, e[1]] - mesh.p[:, e[0]], axis=0)
    assert 0.6 * SIZE < length.mean() < 1.2 * SIZE
    assert length.max() < 1.6 * SIZE


def test_boundaries_named_cover_and_disjoint(case):
    p, mesh = case
    want = {"axis", "rear", "shank", "nose"} | ({"bore"} if p.has_bore else set()) \
        | ({"meplat"} if p.meplat_radius > 0 else set())
    assert set(mesh.boundaries) == want
    assert all(len(v) > 0 for v in mesh.boundaries.values())
    allf = np.concatenate([np.asarray(v) for v in mesh.boundaries.values()])
    assert len(allf) == len(np.unique(allf)), "a facet is in two boundaries"
    np.testing.assert_array_equal(np.sort(allf), np.sort(mesh.boundary_facets()))


def _facet_points(mesh, name):
    f = mesh.facets[:, mesh.boundaries[name]]
    return mesh.p[:, f]                       # (2, 2, n)


def test_boundaries_lie_where_named(case):
    p, mesh = case
    tol = 1e-12
    x = _facet_points(mesh, "axis")
    assert np.abs(x[0]).max() == 0.0
    x = _facet_points(mesh, "rear")
    assert np.abs(x[1] + p.length).max() < tol
    x = _facet_points(mesh, "shank")
    assert np.abs(x[0] - p.radius).max() < tol
    assert x[1].min() >= -p.length - tol and x[1].max() <= -nose_length(p) + tol
    rc, zc = arc_centre(p)
    x = _facet_points(mesh, "nose")
    dist = np.hypot(x[0] - rc, x[1] - zc)
    assert np.abs(dist - p.ogive_radius).max() < 1e-9 * p.ogive_radius
    assert x[1].min() >= -nose_length(p) - tol and x[1].max() <= tol
    # the tip is a node at z = 0
    assert mesh.p[1].max() == pytest.approx(0.0, abs=tol)
    if p.has_bore:
        x = _facet_points(mesh, "bore")
        wall = np.abs(x[0] - 0.5 * p.bore_diameter) < tol
        top = np.abs(x[1] - (-p.length + p.bore_depth)) < tol
        assert (wall | top).all()
        assert wall.any() and top.any()
    if p.meplat_radius > 0:
        x = _facet_points(mesh, "meplat")
        assert np.abs(x[1]).max() < tol
        assert x[0].max() == pytest.approx(p.meplat_radius, rel=1e-12)


@pytest.mark.parametrize("order, quads, kind", [
    (2, False, skfem.MeshTri2), (1, True, skfem.MeshQuad1), (2, True, skfem.MeshQuad2)])
def test_order_and_quads(order, quads, kind):
    mesh = mesh_projectile(F, size=SIZE, order=order, quads=quads, cache=False)
    assert type(mesh) is kind
    x = mesh.p[:, mesh.t]                     # vertex polygon of each element, shoelace area > 0
    signed = sum(x[0, k] * x[1, (k + 1) % len(x[0])] - x[0, (k + 1) % len(x[0])] * x[1, k]
                 for k in range(len(x[0])))
    assert (signed > 0).all()
    assert unreferenced_nodes(mesh).size == 0
    assert mesh.doflocs[0].min() >= -1e-12
    exact = analytic_volume(F)
    assert abs(mesh_volume(mesh) - exact) / exact < 5e-3
    if order == 2:     # curved (isoparametric) nose: far better than the straight chords
        assert abs(mesh_volume(mesh) - exact) / exact < 1e-6
        # every quadratic node of a nose facet is on the arc
        rc, zc = arc_centre(F)
        dofs = mesh.dofs.facet_dofs[:, mesh.boundaries["nose"]].ravel()
        x = mesh.doflocs[:, np.concatenate([dofs, mesh.facets[:, mesh.boundaries["nose"]].ravel()])]
        assert np.abs(np.hypot(x[0] - rc, x[1] - zc) - F.ogive_radius).max() < 1e-9 * F.ogive_radius
    allf = np.concatenate([np.asarray(v) for v in mesh.boundaries.values()])
    np.testing.assert_array_equal(np.sort(allf), np.sort(mesh.boundary_facets()))


@pytest.mark.parametrize("p", [
    dataclasses.replace(F, crh=0.5, bore_diameter=0.0, bore_depth=0.0),          # centre on the axis
    dataclasses.replace(F, bore_depth=F.length - nose_length(F)),                 # bore up to the nose
    dataclasses.replace(F, crh=0.5, bore_depth=F.length - 0.5 * F.diameter),      # both at once
])
def test_edge_geometries_mesh(p):
    mesh = mesh_projectile(p, size=2e-3, cache=False)
    assert unreferenced_nodes(mesh).size == 0
    assert abs(mesh_volume(mesh) - analytic_volume(p)) / analytic_volume(p) < 5e-3


def test_bad_input_raises_before_gmsh():
    with pytest.raises(GeometryError, match="crh"):
        mesh_projectile(dataclasses.replace(F, crh=0.4), size=SIZE, cache=False)
    with pytest.raises(GeometryError, match="size"):
        mesh_projectile(F, size=0.01, cache=False)
    with pytest.raises(GeometryError, match="order"):
        mesh_projectile(F, size=SIZE, order=3, cache=False)


def test_gmsh_is_silent(capfd):
    mesh_projectile(F, size=2e-3, cache=False)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_works_outside_the_main_thread():
    result = {}

    def work():
        try:
            result["mesh"] = mesh_projectile(F, size=2e-3, cache=False)
        except BaseException as exc:      # reported below
            result["error"] = exc

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert "error" not in result, repr(result.get("error"))
    assert abs(mesh_volume(result["mesh"]) - analytic_volume(F)) / analytic_volume(F) < 5e-3


def test_gmsh_finalised_after_call():
    import gmsh

    mesh_projectile(F, size=3e-3, cache=False)
    assert not gmsh.isInitialized()


def test_callers_gmsh_session_left_alone():
    """Inside a caller's session: their model stays current, and quads do not leak."""
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("callers_model")
        assert type(mesh_projectile(F, size=3e-3, quads=True, cache=False)) is skfem.MeshQuad1
        assert type(mesh_projectile(F, size=3e-3, cache=False)) is skfem.MeshTri1
        assert gmsh.isInitialized()
        assert gmsh.model.getCurrent() == "callers_model"
    finally:
        gmsh.finalize()


def test_p1_volume_error_is_second_order():
    """Straight chords on the ogive: the volume defect scales as h^2 (ratio 4 per halving)."""
    exact = analytic_volume(F)
    err = [exact - mesh_volume(mesh_projectile(F, size=h, cache=False)) for h in (2e-3, 1e-3, 0.5e-3)]
    assert all(e > 0 for e in err), err          # chords cut inside the convex arc
    for coarse, fine in zip(err, err[1:]):
        assert 2.5 < coarse / fine < 6.0, err


def _angles_deg(mesh):
    """(n_vertices_per_element, n_elements) interior angles of each element [deg]."""
    x = mesh.p[:, mesh.t]
    n = x.shape[1]
    out = []
    for k in range(n):
        a, b = x[:, (k + 1) % n] - x[:, k], x[:, (k - 1) % n] - x[:, k]
        c = (a * b).sum(0) / np.linalg.norm(a, axis=0) / np.linalg.norm(b, axis=0)
        out.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
    return np.array(out)


def test_triangle_quality(case):
    """No needles: the sharp tip's own half-angle (33.6 deg at CRH 3) bounds the minimum."""
    _, mesh = case
    assert _angles_deg(mesh).min() > 25.0          # measured 32.8 deg (Forrestal, 1 mm)


@pytest.mark.parametrize("a", [1e-4, 3e-4])
def test_narrow_meplat_is_graded_not_needled(a):
    p = dataclasses.replace(F, meplat_radius=a)
    for quads in (False, True):
        ang = _angles_deg(mesh_projectile(p, size=2e-3, quads=quads, cache=False))
        assert ang.min() > 20.0 and ang.max() < 160.0


def test_quad_quality():
    ang = _angles_deg(mesh_projectile(F, size=SIZE, quads=True, cache=False))
    assert ang.min() > 25.0 and ang.max() < 155.0   # measured 32.9 / 143 deg
    np.testing.assert_allclose(ang.sum(axis=0), 360.0, atol=1e-6)   # convex, planar quads
