"""From :class:`~meshes.gmsh_mesh.MeshArrays` to scikit-fem and meshio, and mesh measures.

scikit-fem's own ``from_meshio`` matches tagged boundary lines against its facets using the
*input* vertex numbers, which scikit-fem renumbers for quadratic meshes; we therefore build the
skfem mesh directly and look the named segments up among ``mesh.facets`` (vertices are numbered
first in :class:`MeshArrays`, so skfem keeps their numbers). For writing files, scikit-fem's
``to_meshio`` gives the element block and we add one tagged line block per named boundary.
"""

from __future__ import annotations

import math

import numpy as np

from .gmsh_mesh import BODY_TAG, BOUNDARY_NAMES, MeshArrays


def _mesh_type(cell_type: str):
    import skfem

    return {"triangle": skfem.MeshTri1, "triangle6": skfem.MeshTri2,
            "quad": skfem.MeshQuad1, "quad9": skfem.MeshQuad2}[cell_type]


def to_skfem(a: MeshArrays):
    """scikit-fem mesh of ``a`` with ``mesh.boundaries`` = name -> sorted facet indices.

    Names present: ``axis, rear, shank, nose`` always, ``bore`` and ``meplat`` when the geometry
    has them. ``mesh.p[0] = r``, ``mesh.p[1] = z`` [m]. Elements are counter-clockwise in (r, z).
    """
    kind = _mesh_type(a.cell_type)
    # sort_t=False: skfem.MeshTri1 sorts each element's nodes by default, which would lose the
    # counter-clockwise orientation gmsh gives (and we enforce); Lagrange bases do not need it
    mesh = kind(np.ascontiguousarray(a.points.T), np.ascontiguousarray(a.elements.T), sort_t=False)
    f = np.sort(mesh.facets, axis=0).astype(np.int64)
    nv = int(mesh.facets.max()) + 1
    key = f[0] * nv + f[1]
    order = np.argsort(key)
    seg = np.sort(a.facets, axis=1)
    want = seg[:, 0] * nv + seg[:, 1]
    pos = np.searchsorted(key, want, sorter=order)
    pos = np.minimum(pos, len(key) - 1)
    found = order[pos]
    if not np.array_equal(key[found], want):
        raise RuntimeError("a gmsh boundary segment is not a facet of the scikit-fem mesh")
    boundaries = {}
    for tag, name in enumerate(BOUNDARY_NAMES):
        sel = found[a.facet_tags == tag]
        if len(sel):
            boundaries[name] = np.sort(sel).astype(np.int32)
    return mesh.with_boundaries(boundaries)


def unreferenced_nodes(mesh) -> np.ndarray:
    """Indices of nodes (columns of ``mesh.doflocs``) that no element references (want: empty)."""
    used = np.zeros(mesh.doflocs.shape[1], dtype=bool)
    used[mesh.dofs.element_dofs.ravel()] = True
    return np.flatnonzero(~used)


def mesh_volume(mesh) -> float:
    """Volume of the body of revolution [m^3]: ``2 pi int r dA`` over the half-section.

    Integrated with the mesh's own (isoparametric for quadratic meshes) mapping, quadrature
    order 4, so it is exact for the polygonal / quadratic-curved half-section.
    """
    from skfem import Basis, Functional

    @Functional
    def ring(w):
        return 2.0 * math.pi * w.x[0]

    return float(ring.assemble(Basis(mesh, mesh.elem(), intorder=4)))


def to_meshio(mesh):
    """meshio.Mesh of a projectile mesh: the element block (tag ``body`` = 100) then one line
    block per named boundary (tags 1..6 = position in BOUNDARY_NAMES, + 1), with
    ``gmsh:physical``/``gmsh:geometrical`` cell data and ``field_data`` names, so the ``.msh``
    written from it keeps the physical names. Points are padded to 3-D (z = 0).
    """
    import meshio
    from skfem.io.meshio import to_meshio as skfem_to_meshio

    body = skfem_to_meshio(mesh, encode_cell_data=False)
    points = np.column_stack([body.points, np.zeros(len(body.points))])
    cells = [(body.cells[0].type, body.cells[0].data)]
    phys = [np.full(len(body.cells[0].data), BODY_TAG)]
    field_data = {"body": np.array([BODY_TAG, 2])}
    quadratic = body.cells[0].type in ("triangle6", "quad9")
    for tag, name in enumerate(BOUNDARY_NAMES, start=1):
        if name not in mesh.boundaries:
            continue
        fac = np.asarray(mesh.boundaries[name])
        seg = mesh.facets[:, fac].T
        if quadratic:
            seg = np.column_stack([seg, mesh.dofs.facet_dofs[0, fac]])   # line3: ends, midside
        cells.append(("line3" if quadratic else "line", seg))
        phys.append(np.full(len(seg), tag))
        field_data[name] = np.array([tag, 1])
    return meshio.Mesh(points, cells,
                       cell_data={"gmsh:physical": phys, "gmsh:geometrical": [x.copy() for x in phys]},
                       field_data=field_data)
