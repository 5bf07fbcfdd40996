"""Initial particle lattices over the target's half-section.

Every lattice here is a *tiling* of the section ``0 <= r <= radius, 0 <= z <= thickness`` into
rectangular (normally square) cells with one particle at each cell centre, carrying the cell's
area. Hence the areas sum to ``radius * thickness`` exactly, and since the midpoint rule is exact
for the linear integrand r, the ring volumes ``2 pi r_i A_i`` sum to ``pi radius^2 thickness``
exactly (to rounding). Where two cell sizes meet, the boundary between them is a cell edge of
both, so the last fine and the first coarse row are (dx_fine + dx_coarse) / 2 apart: no overlap,
no hole.

If a body size is not a whole number of cells, the cells next to the outer edge (the whole
lattice, for ``uniform``) are stretched or squeezed to fit: the count is ``round(length / dx)``
and the cells equal ``length / count`` (a few per cent off square for typical sizes).

The functions return a ``Lattice(x, area, dx)``; ``sph.particles.Particles.from_lattice(lat,
rho0, geometry)`` turns it into particles (ring mass ``rho0 2 pi r A`` in axisymmetric geometry,
``rho0 A`` per unit thickness in planar geometry). Passing ``rho0`` (a density [kg/m^3] or a
material of sph.materials) does that here.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from sph.errors import ParameterError, check_range

GEOMETRIES = ("axisymmetric", "planar")


class Lattice(NamedTuple):
    """Particle centres and sizes of an initial lattice (N particles)."""

    x: np.ndarray     # (N, 2) cell centres (r, z) (planar: (x, z)) [m]
    area: np.ndarray  # (N,)   cell area in the r-z plane [m^2]
    dx: np.ndarray    # (N,)   lattice spacing sqrt(area) [m]


def _check_body(radius: float, thickness: float, dx: float, geometry: str,
                dx_name: str = "dx") -> tuple[float, float, float]:
    if geometry not in GEOMETRIES:
        raise ParameterError(f"geometry = {geometry!r} is not known: use one of {GEOMETRIES}")
    radius = check_range("radius", radius, 0.0)
    thickness = check_range("thickness", thickness, 0.0)
    dx = check_range(dx_name, dx, 0.0)
    limit = 0.5 * min(radius, thickness)
    if dx > limit:
        raise ParameterError(
            f"{dx_name} = {dx} is out of range: it must be <= min(radius, thickness) / 2 = {limit}")
    return radius, thickness, dx


def _split(a: float, b: float, s: float) -> np.ndarray:
    """Edges of round((b - a) / s) (at least 1) equal cells on [a, b]; exact ends."""
    n = max(1, int(round((b - a) / s)))
    e = a + (b - a) * np.arange(n + 1) / n
    e[-1] = b
    return e


def _level_edges(inner: float, outer: float, s: float) -> np.ndarray:
    """Cell edges of one level along one direction, on [0, outer].

    The level's inner box ends at ``inner`` (a multiple of s, or == outer when the level has no
    band in this direction); below it the edges are the multiples of s, beyond it the band
    [inner, outer] is split into near-s cells.
    """
    if inner <= 0.0 or inner >= outer:
        return _split(0.0, outer, s)
    n_in = int(round(inner / s))
    return np.concatenate([s * np.arange(n_in), _split(inner, outer, s)])


def _bounds(total: float, first: float, spacings: list[float], band: int) -> list[float]:
    """Outer bound of each level along one direction.

    Level 0 reaches ``first`` (rounded up to a multiple of the next spacing), level k >= 1 adds a
    band of ``band`` of its own cells (rounded likewise), the last level reaches ``total``; a
    level that would leave less than one coarser cell before ``total`` is extended to ``total``.
    """
    levels = len(spacings)
    out: list[float] = []
    prev = 0.0
    for k in range(levels):
        if prev >= total:
            out.append(total)
            continue
        if k == levels - 1:
            b = total
        else:
            want = first if k == 0 else prev + band * spacings[k]
            nxt = spacings[k + 1]
            b = math.ceil(want / nxt - 1e-9) * nxt
            if b > total - nxt * (1.0 - 1e-9):
                b = total
        out.append(b)
        prev = b
    return out


def graded_count(radius: float, thickness: float, dx_fine: float, core_radius: float,
                 core_depth: float, levels: int = 2, band: int = 8) -> float:
    """Number of particles of :func:`graded` with these arguments, estimated from its level
    bounds (each level's L-shaped area over its spacing squared) without building it; the
    arguments are those of :func:`graded` and are not validated. Exact where every bound is a
    whole number of cells; otherwise off by the partial cells at the edges (a few per cent)."""
    s = [dx_fine * 2.0 ** k for k in range(int(levels))]
    rb = _bounds(radius, min(core_radius, radius), s, int(band))
    zb = _bounds(thickness, min(core_depth, thickness), s, int(band))
    n, inner = 0.0, 0.0
    for k in range(int(levels)):
        box = rb[k] * zb[k]
        n += max(box - inner, 0.0) / s[k] ** 2
        inner = max(inner, box)
    return n


def _finish(x: np.ndarray, area: np.ndarray, rho0, geometry: str):
    order = np.lexsort((x[:, 0], x[:, 1]))  # rows of increasing z, r within a row
    x = np.ascontiguousarray(x[order])
    area = np.ascontiguousarray(area[order])
    lat = Lattice(x=x, area=area, dx=np.sqrt(area))
    if rho0 is None:
        return lat
    from sph.particles import Particles  # sph-core's module

    if not hasattr(rho0, "rho0"):  # a density, else a material (its rho0 and sound speed)
        rho0 = check_range("rho0", rho0, 0.0)
    return Particles.from_lattice(lat, rho0, geometry)


def _cells(re: np.ndarray, ze: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres (n, 2) and areas (n,) of the tensor-product cells with edges re, ze."""
    rc = 0.5 * (re[1:] + re[:-1])
    zc = 0.5 * (ze[1:] + ze[:-1])
    R, Z = np.meshgrid(rc, zc)
    A = np.outer(np.diff(ze), np.diff(re))
    return np.stack([R.ravel(), Z.ravel()], axis=1), A.ravel()


def uniform(radius: float, thickness: float, dx: float, rho0: float | None = None,
            geometry: str = "axisymmetric", origin: tuple[float, float] = (0.0, 0.0)):
    """Uniform square lattice over ``origin + [0, radius] x [0, thickness]``.

    radius, thickness: section size [m] (planar: width in x); dx: spacing [m], <= half of each.
    The first column is at r = origin_r + dx/2, the first row at z = origin_z + dx/2, areas dx^2
    (cells adjusted to fit if the sizes are not multiples of dx, see the module docstring).
    origin: (r0, z0) [m]; axisymmetric needs r0 >= 0 (r0 > 0 is an annulus).
    Returns a ``Lattice``, or ``Particles`` when rho0 [kg/m^3] (or a material) is given.
    """
    radius, thickness, dx = _check_body(radius, thickness, dx, geometry)
    r0, z0 = (float(origin[0]), float(origin[1]))
    if geometry == "axisymmetric" and not r0 >= 0.0:
        raise ParameterError(f"origin r = {r0} is out of range: axisymmetric lattices need r >= 0")
    x, area = _cells(r0 + _split(0.0, radius, dx), z0 + _split(0.0, thickness, dx))
    return _finish(x, area, rho0, geometry)


def graded(radius: float, thickness: float, dx_fine: float, core_radius: float, core_depth: float,
           levels: int = 2, rho0: float | None = None, geometry: str = "axisymmetric",
           band: int = 8):
    """Graded lattice: spacing dx_fine in the core, doubling per level outward and at depth.

    radius, thickness: section size [m]; dx_fine: the finest spacing [m], used in the core
    ``r <= core_radius, z <= core_depth`` [m] (around the axis, along the penetration path).
    Level k (k = 0 .. levels-1) has square cells of side dx_fine 2^k on an L-shaped shell around
    the levels inside it; each intermediate level is ``band`` of its own cells wide, the last level
    fills the body. Level bounds are rounded up to multiples of the next coarser spacing, so every
    transition is a cell edge of both sides (rows (dx_k + dx_{k+1}) / 2 apart).

    The core is clipped to the body: core_radius >= radius means fine all the way out in r,
    core_depth >= thickness fine through the whole thickness (then no coarsening at depth).
    A level that would leave less than one coarser cell to the edge extends to the edge.
    levels: 1 .. 4 (1 is a uniform lattice); the coarsest spacing dx_fine 2^(levels-1) must be
    <= min(radius, thickness) / 2. Returns a ``Lattice``, or ``Particles`` when rho0 is given.
    """
    radius, thickness, dx = _check_body(radius, thickness, dx_fine, geometry, "dx_fine")
    core_radius = check_range("core_radius", core_radius, 0.0)
    core_depth = check_range("core_depth", core_depth, 0.0)
    if isinstance(levels, bool) or int(levels) != levels or not 1 <= int(levels) <= 4:
        raise ParameterError(f"levels = {levels} is out of range: it must be an integer in 1..4")
    levels = int(levels)
    if isinstance(band, bool) or int(band) != band or int(band) < 1:
        raise ParameterError(f"band = {band} is out of range: it must be an integer >= 1")
    coarsest = dx * 2 ** (levels - 1)
    limit = 0.5 * min(radius, thickness)
    if coarsest > limit:
        raise ParameterError(
            f"levels = {levels} is out of range for dx_fine = {dx}: the coarsest spacing"
            f" dx_fine*2^(levels-1) = {coarsest} must be <= min(radius, thickness) / 2 = {limit}")
    s = [dx * 2.0 ** k for k in range(levels)]
    rb = _bounds(radius, min(core_radius, radius), s, int(band))
    zb = _bounds(thickness, min(core_depth, thickness), s, int(band))
    xs, areas = [], []
    p_r = p_z = 0.0
    for k in range(levels):
        if k > 0 and p_r >= rb[k] and p_z >= zb[k]:
            break  # the inner levels already cover the body
        x, a = _cells(_level_edges(p_r, rb[k], s[k]), _level_edges(p_z, zb[k], s[k]))
        if k > 0:
            keep = (x[:, 0] > p_r) | (x[:, 1] > p_z)
            x, a = x[keep], a[keep]
        xs.append(x)
        areas.append(a)
        p_r, p_z = rb[k], zb[k]
    return _finish(np.concatenate(xs), np.concatenate(areas), rho0, geometry)
