"""Automatic sizing: the rules that fill in every ``"auto"`` of a scene (:func:`resolve`).

The rules (``P`` = Forrestal's depth at the striking velocity,
:func:`coupling.reference.forrestal_depth`; ``d`` the diameter; ``l_n`` the nose length):

- ``thickness = max(1.6 P + 2 l_n, 0.1 m)``: 60 % depth margin plus two nose lengths, so that the
  default run neither perforates nor feels the rear face through the spall/plug zone.
- ``radius = max(30 d, 2 P, core_radius + 8 dx_coarse)``: far enough that the free lateral
  face's echo does not set the depth (docs/results.md, "The target's far field" and "The
  default far field"). A free face at P sends the outgoing wave back as tension, which reaches
  the axis at 2 P / c_p and adds +1.4 / +1.3 / +0.7 / +0.6 % to the 670 m/s depth at 3 / 2 /
  1.5 / 1 mm against 2 P (4 P: as 2 P within 0.03 %); at 371 m/s and 2 mm 15 d adds +2.3 %
  against 30 d, and 60 d moves the depth by +0.8 % (with the 12 d core). Earlier (the
  earlier numerics) 8 d gave 0.180 m against 0.132 m at 15.5 d at 371 m/s. The last term
  keeps room for a band of 8 of the coarsest particles outside the core; the outer region is
  coarse (graded), so the wide target is cheap.
- ``core_radius = 12 d`` and ``core_depth = min(1.3 P + l_n, thickness)``: the finest particles
  cover the zone the paper's damage reaches around the tunnel (radius d/2) and the whole path
  with a 30 % margin. Measured at 2 mm in the wide target against a lattice fine to the
  radius (R = 30 d at 371 m/s, fine to 15 d; R = 0.7 m at 670 m/s, fine to P): a core of
  2 / 4 / 6 / 8 / 12 d gives -8.9 / -4.7 / -0.7 / -1.6 / -0.1 % at 371 m/s and 2 / 6 / 8 /
  12 d -1.3 / -1.6 / +0.13 / -0.10 % at 670 m/s: coarser particles in that zone damage less
  and hold the projectile back. With the radius above it costs 4.4x the particles of the
  target of 23 Dec 2026 at 670 m/s and 2 mm (24,792 against 5,668), 4.8x at 371 m/s.
- ``grading = 1 + clip(floor(log2(radius / core_radius)), 0, 3)`` levels (``sph.lattice.graded``:
  level k has spacing dx 2^k, 1 level = uniform): one doubling per factor 2 in radius outside the
  core, reduced until the coarsest spacing ``dx 2^(levels-1)`` is <= min(radius, thickness) / 2
  (sph's own limit).
- ``end_time = k s / v + 0.2 ms + standoff / v`` with the path ``s = max(P, l_n)`` and k = 5:
  the projectile decelerates to rest, so its mean velocity is about v/2 (time to stop about
  2 P / v); the factor 5 and 0.2 ms cover the slower final crawl, the rebound of the elastic
  projectile and the code's deeper shots below about 400 m/s (1.7 P at 100-200 m/s,
  docs/results.md). A slab, a target thinner than the semi-infinite rule above
  (``thickness < 1.6 P + 2 l_n``, so given explicitly), may be perforated: there the path is
  the exit path ``s = thickness + L + 2 d`` (L the projectile length), which takes the tail one
  diameter past the rear face and then one more diameter of free flight, the exit test of
  :meth:`coupling.simulation.Simulation.has_left` (``EXIT_MARGIN + EXIT_QUIET`` diameters),
  and k = 3 allows a mean velocity down to a third of the striking velocity. A shot that stops
  ends ``stopped`` earlier, whatever the end time.
- ``target.dx`` has no ``"auto"``, but a scene file that leaves it out gets the production
  spacing for its projectile, :func:`production_dx`: ``DEFAULT_DX d / DEFAULT_DX_DIAMETER``, the
  same particles per diameter as the grout scene's default spacing.
- ``numerics.friction_v_reg = max(1e-3 v, 1 mm/s)``: the friction is regularised below a
  thousandth of the striking velocity (full Coulomb friction at any slip that matters).
- ``numerics.wall = "particles"`` where ``dx <= projectile radius / WALL_MIN_PARTICLES`` and
  the projectile does not erode, ``"penalty"`` otherwise: measured (docs/results.md, "The
  numerics issue"), three layers of wall particles need about two spacings of projectile
  radius to be a wall; at 670 m/s the wall gives 0.323 / 0.326 m at 2 / 1 mm (3.2 / 6.5
  spacings per radius), but 0.535 m and no stop at 4 mm (1.6 spacings), where the penalty
  contact alone gives 0.433 m.
- ``target.material``: an HJC table with only fc and rho0 (and any overrides) gets every
  constant the rules of ``sph.concrete`` derive written out (:meth:`MaterialSpec.resolved`), so
  the resolved ``scene.toml`` repeats the run even if the rules change.

A rigid wall (``target.model = "rigid_wall"``, :func:`resolve_wall`) is the half-space z >= 0:
its radius, thickness and core are infinite (never written: a wall's target table is its model
alone), and ``end_time = 2 rho L v / A + 8 L / c0 + standoff / v``, ``L`` the projectile's length,
``A`` the Johnson-Cook yield stress of an elastoplastic body (the time for the yield stress on the
initial section to stop the rod, twice; other bodies: no term), ``c0 = sqrt(E / rho)`` (the rebound
and its averaging, coupling/rigid_wall.py, take 2 + 4 wave transits). Measured (208 m/s, L0
25.4 mm, 0.5 mm mesh): the rod leaves the wall at 29.9 us, the run ends at 47.8 us, the cap is
145 us.

Explicit values are kept (and validated, never clipped); the resolved scene is validated again,
so an explicit core larger than an auto target is still reported, and a target of more than
:data:`MAX_PARTICLES` is refused.
"""

from __future__ import annotations

import logging
import math
from dataclasses import fields, replace

from sph import lattice

from . import sections
from .errors import SceneError
from .scene_toml import validate_scene
from .sections import AUTO, TargetSpec, check_range

log = logging.getLogger(__name__)

#: The fewest target spacings across the projectile's radius for which ``numerics.wall = "auto"``
#: places wall particles (module docstring) [-].
WALL_MIN_PARTICLES = 2.0

#: The automatic radius is ``max(RADIUS_DIAMETERS d, RADIUS_DEPTHS P, ...)`` (module docstring)
#: [-]: far enough that the free lateral face's echo does not reach the depth.
RADIUS_DIAMETERS = 30.0
RADIUS_DEPTHS = 2.0

#: The automatic fine core's radius in projectile diameters (module docstring) [-]: the zone
#: the paper's damage reaches, which the depth needs at the finest spacing.
CORE_DIAMETERS = 12.0

#: The most SPH particles a scene may ask for (about 400 bytes each with the neighbour list).
MAX_PARTICLES = 2e7

#: The projectile diameter :data:`coupling.sections.DEFAULT_DX` is the production spacing of:
#: the grout scene's (``forrestal``, Forrestal et al. 1996: 12.9 mm) [m].
DEFAULT_DX_DIAMETER = 0.0129


def semi_infinite_thickness(depth: float, nose_length: float) -> float:
    """The thickness [m] below which a target is a slab: ``1.6 P + 2 l_n`` (module docstring)
    for Forrestal's depth P [m] and the nose length l_n [m]."""
    return 1.6 * depth + 2.0 * nose_length


def production_dx(diameter: float) -> float:
    """The production particle spacing [m] for a projectile of ``diameter`` [m]:
    ``DEFAULT_DX * (diameter / DEFAULT_DX_DIAMETER)``, the grout scene's particles per diameter
    (``DEFAULT_DX`` itself at 12.9 mm, exactly). Read at call time, so a new ``DEFAULT_DX``
    moves every scene that leaves ``target.dx`` out."""
    return sections.DEFAULT_DX * (diameter / DEFAULT_DX_DIAMETER)


def check_particle_count(t: TargetSpec) -> None:
    """Refuse a resolved target whose lattice would hold more than :data:`MAX_PARTICLES`
    (``sph.lattice.graded_count``: each level's area over its spacing squared)."""
    levels = int(t.grading)
    if levels <= 1:
        n = t.radius * t.thickness / t.dx**2
    else:
        n = lattice.graded_count(t.radius, t.thickness, t.dx, t.core_radius, t.core_depth,
                                 levels, int(t.grading_band))
    if n > MAX_PARTICLES:
        raise SceneError(f"target.dx = {t.dx:g} is out of range: it must give <= "
                         f"{MAX_PARTICLES:.0e} particles, here about {n:.2g} for a "
                         f"{t.radius:g} m x {t.thickness:g} m target (raise target.dx, use "
                         "target.grading or a smaller target)")


def resolve(scene):
    """A copy of ``scene`` (:class:`coupling.scene.Scene`) with every ``"auto"`` filled in by the
    rules of the module docstring; :class:`SceneError` if a sized value is out of its range."""
    if scene.target.model == "rigid_wall":
        return resolve_wall(scene)
    d = scene.projectile.diameter
    ln = scene.projectile.nose_length()
    depth = scene.reference_depth()
    t = scene.target
    semi = semi_infinite_thickness(depth, ln)
    thickness = t.thickness if t.thickness != AUTO else max(semi, 0.1)
    core_radius = t.core_radius if t.core_radius != AUTO else CORE_DIAMETERS * d
    core_depth = t.core_depth if t.core_depth != AUTO else min(1.3 * depth + ln, thickness)
    if t.radius != AUTO:
        radius = t.radius
    else:
        radius = max(RADIUS_DIAMETERS * d, RADIUS_DEPTHS * depth)
        levels = t.grading if t.grading != AUTO else \
            _auto_levels(radius, thickness, core_radius, t.dx)
        radius = max(radius, core_radius + 8.0 * t.dx * 2 ** (levels - 1))
    grading = t.grading if t.grading != AUTO else \
        _auto_levels(radius, thickness, core_radius, t.dx)
    if t.core_radius == AUTO:            # explicit values are validated, never clipped
        core_radius = min(core_radius, radius)
    if t.core_depth == AUTO:
        core_depth = min(core_depth, thickness)
    end_time = scene.numerics.end_time
    if end_time == AUTO:
        # max(depth, l_n): below Forrestal's threshold velocity his small-velocity depth
        # is shorter than the nose, and the code's depth there is about twice his
        path, k = max(depth, ln), 5.0
        if thickness < semi:                         # a slab: the exit path
            from .simulation import EXIT_MARGIN, EXIT_QUIET

            path = thickness + scene.projectile.length + (EXIT_MARGIN + EXIT_QUIET) * d
            k = 3.0
        end_time = k * path / scene.impact.velocity + 2e-4 \
            + scene.impact.standoff / scene.impact.velocity
    v_reg = scene.numerics.friction_v_reg
    if v_reg == AUTO:
        v_reg = max(1e-3 * scene.impact.velocity, 1e-3)
    wall = scene.numerics.wall
    if wall == AUTO:
        wall = ("particles" if t.dx <= scene.projectile.radius / WALL_MIN_PARTICLES
                and scene.projectile.erosion_strain == 0.0 else "penalty")
    if t.dx > scene.projectile.radius / WALL_MIN_PARTICLES and scene.numerics.wall == AUTO:
        log.warning("target.dx = %g m gives fewer than %g spacings across the projectile radius "
                    "%g m: no wall particles, the penalty contact alone (for smoke tests only: "
                    "measured +18 %% at 670 m/s and 2.4x at 371 m/s with 4 mm, "
                    "docs/results.md)", t.dx, WALL_MIN_PARTICLES, scene.projectile.radius)
    elif t.dx > scene.projectile.radius / 3.0:
        log.warning("target.dx = %g m gives fewer than 3 particles across the projectile "
                    "radius %g m: expect an unconverged depth", t.dx, scene.projectile.radius)
    if wall == "particles" and scene.projectile.mesh_size > t.dx * (1.0 + 1e-9):
        log.warning("projectile.mesh_size = %g m is coarser than target.dx = %g m: the wall "
                    "particles follow a surface coarser than the spacing (measured at 670 m/s: "
                    "+1.0 %% depth at 1 mm with a 1.5 mm mesh, +1.2 %% at 0.75 mm with the "
                    "1 mm mesh, docs/results.md); give projectile.mesh_size <= target.dx",
                    scene.projectile.mesh_size, t.dx)
    out = replace(scene,
                  target=replace(t, radius=float(radius), thickness=float(thickness),
                                 core_radius=float(core_radius), core_depth=float(core_depth),
                                 grading=int(grading), material=_resolved_material(t.material)),
                  numerics=replace(scene.numerics, end_time=float(end_time),
                                   friction_v_reg=float(v_reg), wall=wall))
    for section, key in (("target", "radius"), ("target", "thickness"),
                         ("target", "core_radius"), ("target", "core_depth"),
                         ("numerics", "end_time"), ("numerics", "friction_v_reg")):
        spec = getattr(out, section)
        meta = {f.name: f.metadata for f in fields(spec)}[key]
        try:
            check_range(f"{section}.{key}", getattr(spec, key), meta)
        except SceneError as exc:
            raise SceneError(f"{exc} (auto-sized from Forrestal's depth {depth:.3g} m: give "
                             f"{section}.{key} explicitly)") from None
    validate_scene(out)
    check_particle_count(out.target)
    return out


def resolve_wall(scene):
    """A copy of a rigid-wall ``scene`` with its ``"auto"`` values filled in (module docstring)."""
    p, v = scene.projectile, scene.impact.velocity
    end_time = scene.numerics.end_time
    if end_time == AUTO:
        rho = p.effective_mass() / p.volume()
        end_time = 8.0 * p.length / math.sqrt(p.E / rho) + scene.impact.standoff / v
        if p.model == "elastoplastic":
            from fem.johnson_cook import resolve_material

            end_time += 2.0 * rho * p.length * v / resolve_material(p.steel).A
    v_reg = scene.numerics.friction_v_reg
    if v_reg == AUTO:
        v_reg = max(1e-3 * v, 1e-3)
    wall = replace(scene.target, radius=math.inf, thickness=math.inf, core_radius=math.inf,
                   core_depth=math.inf, grading=1)
    numerics = replace(scene.numerics, wall="penalty", end_time=float(end_time),
                       friction_v_reg=float(v_reg))
    out = replace(scene, target=wall, numerics=numerics)
    validate_scene(out)
    return out


def _resolved_material(material):
    """A preset name as it is, an inline table with its derived constants written out."""
    return material if isinstance(material, str) else material.resolved()


def _auto_levels(radius: float, thickness: float, core_radius: float, dx: float) -> int:
    """Lattice levels: ``1 + clip(floor(log2(radius / core_radius)), 0, 3)``, reduced until the
    coarsest spacing ``dx 2^(levels-1) <= min(radius, thickness) / 2``."""
    if core_radius <= 0.0 or radius <= core_radius:
        levels = 1
    else:
        levels = 1 + int(min(3, max(0, math.floor(math.log2(radius / core_radius)))))
    while levels > 1 and dx * 2 ** (levels - 1) > 0.5 * min(radius, thickness):
        levels -= 1
    return levels
