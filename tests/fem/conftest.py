"""Small (r, z) meshes of solid cylinders and frusta for the fem tests (no gmsh needed)."""

from __future__ import annotations

import numpy as np
import pytest
from skfem import MeshQuad, MeshTri

TOL = 1e-12


def cylinder(R=0.005, L=0.1, nr=4, nz=40, kind="tri", taper=0.0):
    """A solid cylinder of radius R [m] and length L [m] as an (r, z) half-section.

    Nose face at z = 0, body towards -z (the meshes/ convention). ``taper`` > 0 makes a frustum
    whose radius shrinks linearly from R at the rear (z = -L) to R (1 - taper) at z = 0.
    ``kind``: "tri" (P1), "tri2" (P2), "quad" (Q1), "quad2" (Q2). Boundaries: axis, rear, shank, nose.
    """
    base = MeshQuad if kind.startswith("quad") else MeshTri
    mesh = base.init_tensor(np.linspace(0.0, R, nr + 1), np.linspace(-L, 0.0, nz + 1))
    if taper:
        p = mesh.p.copy()
        p[0] *= 1.0 - taper * (p[1] + L) / L
        mesh = type(mesh)(p, mesh.t)
    if kind == "tri2":
        from skfem import MeshTri2

        mesh = MeshTri2.from_mesh(mesh)
    elif kind == "quad2":
        from skfem import MeshQuad2

        mesh = MeshQuad2.from_mesh(mesh)
    return mesh.with_boundaries(
        {
            "axis": lambda x: x[0] < TOL,
            "rear": lambda x: x[1] < -L + TOL,
            "nose": lambda x: x[1] > -TOL,
            "shank": lambda x: (x[0] > TOL) & (x[1] > -L + TOL) & (x[1] < -TOL),
        }
    )


@pytest.fixture
def small_cylinder():
    """A coarse cylinder (R = 5 mm, L = 20 mm, 3 x 8 cells): fast dense eigenproblems."""
    return cylinder(R=0.005, L=0.02, nr=3, nz=8)


def meshes_or_skip():
    """The ``meshes`` package's Forrestal 1 mm mesh, or skip when it is not usable (yet)."""
    meshes = pytest.importorskip("meshes")
    try:
        return meshes, meshes.mesh_projectile(meshes.forrestal_1996(), size=1e-3)
    except Exception as exc:  # noqa: BLE001 - another package's work in progress
        pytest.skip(f"meshes.mesh_projectile not usable: {exc}")
