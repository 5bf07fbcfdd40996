"""Pictures of a run's frames (matplotlib, off-screen), like the paper's Fig. 7.

The half-section (r, z) is mirrored about the axis (particles at r and -r, the projectile mesh
too), z (depth) increases downward, lengths are in mm, and one particle field is colour-mapped
with a colour bar: damage (default), pressure, speed, equivalent (von Mises) stress, density,
plastic strain, or any particle array of the frame. The particles are squares of their lattice
spacing; the projectile is white with a black outline (its mesh's boundary edges,
the axis left out). The title gives the striking velocity and the time; ``crop`` zooms on the
damaged region (:func:`damage_box`). Each field has a colour map of its kind (:data:`FIELDS`):
perceptually uniform sequential maps for damage, speed and the other magnitudes, Moreland's
diverging map centred at zero for the pressure; no rainbow. The format follows the file name: ``.png`` (200 dpi), ``.pdf``
or ``.svg`` (vector axes and text, the particles rasterised).

The public entry :func:`render_run` renders in a subprocess (``python -m coupling.render ...``)
and returns None with a logged warning when that fails, so a broken plotting installation never
crashes the caller (a run, a sweep). :func:`render_frame` is the in-process worker:
:func:`read_frame` reads a frame, :func:`draw_section` draws it onto any matplotlib axes,
:func:`draw_frame` makes the figure (section, colour bar, title), :func:`save_figure` writes it
and returns the saved region, which :func:`pixel_xy` uses to find a plot point in the picture.

    penetrate render runs/forrestal_670ms_... --field pressure --crop
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any, Mapping, NamedTuple

import numpy as np

from .errors import OutputError
from .units import MPa, mm, ms

log = logging.getLogger(__name__)


class FieldStyle(NamedTuple):
    """How one particle field is shown."""

    names: tuple[str, ...]   # array names tried in the frame
    label: str               # colour-bar label
    scale: float             # divisor to display units
    cmap: str                # matplotlib colour map
    kind: str                # "unit" (0..1), "sequential" (from 0), "range" (min..max),
                             # "diverging" (symmetric about 0)


#: field name -> its style. Colour maps: cividis (damage; perceptually uniform, readable with a
#: colour-vision deficiency and in grey), coolwarm (Moreland's diverging map: blue tension,
#: red compression, light grey at zero), viridis (speed and the other magnitudes).
FIELDS: dict[str, FieldStyle] = {
    "damage": FieldStyle(("damage",), "damage $D$ [-]", 1.0, "cividis", "unit"),
    "pressure": FieldStyle(("pressure", "p"), "pressure $p$ [MPa] (compression > 0)", MPa,
                           "coolwarm", "diverging"),
    "velocity": FieldStyle(("velocity", "v"), "speed $|v|$ [m/s]", 1.0, "viridis",
                           "sequential"),
    "equivalent_stress": FieldStyle(("equivalent_stress", "von_mises", "seq"),
                                    "equivalent stress [MPa]", MPa, "viridis", "sequential"),
    "density": FieldStyle(("density", "rho"), r"density [kg/m$^3$]", 1.0, "viridis", "range"),
    "plastic_strain": FieldStyle(("plastic_strain", "eps_p"), "plastic strain [-]", 1.0,
                                 "viridis", "sequential"),
}
_ALIASES = {"von_mises": "equivalent_stress", "stress": "equivalent_stress", "p": "pressure",
            "rho": "density", "eps_p": "plastic_strain", "speed": "velocity", "v": "velocity"}
#: style of any other particle array
_OTHER = FieldStyle((), "", 1.0, "viridis", "range")

#: projectile fill and outline colours
BODY_FILL = "white"
BODY_EDGE = "black"
#: damage above which a particle counts as damaged for ``crop``
CROP_DAMAGE = 0.3
#: PNG resolution [dots per inch]
DPI = 200

#: a view (r_max, z_min, z_max) [m]: r in [-r_max, r_max] (mirrored), z in [z_min, z_max]
Box = tuple[float, float, float]


def field_style(field: str) -> FieldStyle:
    """The :class:`FieldStyle` of ``field`` (aliases resolved; any other array: viridis)."""
    return FIELDS.get(_ALIASES.get(field, field), _OTHER)


def field_values(point_data: Mapping[str, Any], field: str) -> tuple[np.ndarray, str]:
    """The (N,) values to colour by and the colour-bar title, in display units.

    Known fields (:data:`FIELDS`, aliases von_mises, stress, p, rho, eps_p, speed, v) are looked
    up under their frame names; ``equivalent_stress`` is computed from a deviator ``s`` (N, 4)
    if the frame has no such array; any other name must be a particle array (vectors shown as
    magnitudes). Raises :class:`OutputError` naming the available fields.
    """
    key = _ALIASES.get(field, field)
    if key in FIELDS:
        names, title, scale = FIELDS[key][:3]
        for name in names:
            if name in point_data:
                return _scalar(point_data[name]) / scale, title
        if key == "equivalent_stress" and "s" in point_data:
            s = np.asarray(point_data["s"], dtype=float)
            j2 = 0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2 + s[:, 2] ** 2) + s[:, 3] ** 2
            return np.sqrt(3.0 * j2) / scale, title
    if field in point_data:
        return _scalar(point_data[field]), field
    available = sorted(point_data)
    raise OutputError(f"field = {field!r} is not in the frame: available fields are "
                      f"{', '.join(available) or '(none)'}")


def _scalar(values: Any) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a if a.ndim == 1 else np.linalg.norm(a.reshape(len(a), -1), axis=1)


#: Squares are drawn this much larger than the particle spacing (see draw_frame).
GLYPH_OVERLAP = 1.2


def _spacing(xy: np.ndarray) -> np.ndarray:
    """Per-particle square size [m]: the distance to the third-nearest neighbour.

    On a square lattice that is the spacing dx, also for a particle on a level transition of a
    graded lattice (a coarse particle there has two closer fine neighbours, at 0.79 dx); capped
    at 1.3 x the nearest distance (a corner particle's third neighbour is the diagonal).
    """
    if len(xy) < 4:
        return np.full(len(xy), 1e-3)
    from scipy.spatial import cKDTree
    dist, _ = cKDTree(xy).query(xy, k=4)
    d = np.minimum(dist[:, 3], 1.3 * dist[:, 1])      # corners: the diagonal is the 3rd
    return np.where(d > 0, d, np.median(d[d > 0]) if np.any(d > 0) else 1e-3)


class Body(NamedTuple):
    """The projectile mesh as drawn: corner nodes of each cell and the outline."""

    points: np.ndarray     # (n, 2) node positions (r, z) [m]
    cells: np.ndarray      # (ne, k) corner node indices, k = 3 (triangles) or 4 (quads)
    outline: list[np.ndarray]   # polylines of node indices: the boundary off the axis


def read_body(vtu: str | Path) -> Body:
    """The projectile of a frame (frames/projectile_*.vtu): its cells and outline.

    Quadratic cells are drawn by their corners; eroded elements (cell array ``eroded``
    > 0) are left out. The outline is every edge of exactly one cell, without the edges on the
    axis (r = 0), so that the mirrored halves show as one section, chained into polylines
    (drawn as one line each, without beads at the joints).
    """
    import meshio

    mesh = meshio.read(vtu)
    points = np.asarray(mesh.points[:, :2], dtype=float)
    corners = {"triangle": 3, "triangle6": 3, "quad": 4, "quad8": 4, "quad9": 4}
    cells = np.zeros((0, 3), np.int64)
    for k, block in enumerate(mesh.cells):               # one block: the body's element type
        if block.type in corners:
            cells = np.asarray(block.data[:, :corners[block.type]], dtype=np.int64)
            eroded = mesh.cell_data.get("eroded")
            if eroded is not None:
                cells = cells[np.asarray(eroded[k]).ravel() <= 0]
            break
    edges = np.sort(np.stack([cells, np.roll(cells, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = unique[counts == 1]
    size = float(np.ptp(points, axis=0).max()) if len(points) else 1.0
    on_axis = np.all(np.abs(points[boundary, 0]) < 1e-6 * size, axis=1)
    return Body(points, cells, _chains(boundary[~on_axis]))


def _chains(edges: np.ndarray) -> list[np.ndarray]:
    """The edges (m, 2) joined into polylines of node indices: each from an end (a node of one
    edge) or, for a closed loop, from any node, as far as the edges go."""
    neighbours: dict[int, list[tuple[int, int]]] = {}
    for k, (a, b) in enumerate(edges.tolist()):
        neighbours.setdefault(a, []).append((b, k))
        neighbours.setdefault(b, []).append((a, k))
    used = np.zeros(len(edges), dtype=bool)

    def step(node):
        return next(((b, k) for b, k in neighbours[node] if not used[k]), None)

    chains = []
    ends = [n for n, nb in neighbours.items() if len(nb) == 1]
    for start in ends + list(neighbours):
        while (nxt := step(start)) is not None:
            chain = [start]
            while nxt is not None:
                node, k = nxt
                used[k] = True
                chain.append(node)
                nxt = step(node)
            chains.append(np.array(chain, dtype=np.int64))
    return chains


def damage_box(rz: np.ndarray, damage: np.ndarray | None, body: Body | None,
               threshold: float = CROP_DAMAGE) -> tuple[float, float, float]:
    """The damaged region to crop to: (r_max, z_min, z_max) [m].

    The box holds the particles with ``damage >= threshold`` that are still below the struck
    face (z >= 0; the ejecta above it show in the margin), the struck face itself and the whole
    projectile, widened by a margin of 10 % of its larger side, at least the projectile's
    radius. Without a damage array or damaged particles it is the projectile's box with the
    margin. (The picture then clips it to what there is to show.)
    """
    r_max, z_min, z_max = 0.0, 0.0, 0.0
    if damage is not None:
        hit = (damage >= threshold) & (rz[:, 1] >= 0.0)
        if np.any(hit):
            r_max = float(np.abs(rz[hit, 0]).max())
            z_max = float(rz[hit, 1].max())
    margin = 0.1 * max(2.0 * r_max, z_max - z_min)
    if body is not None and len(body.points):
        radius = float(np.abs(body.points[:, 0]).max())
        r_max = max(r_max, radius)
        z_min = min(z_min, float(body.points[:, 1].min()))
        z_max = max(z_max, float(body.points[:, 1].max()))
        margin = max(0.1 * max(2.0 * r_max, z_max - z_min), radius)
    return r_max + margin, z_min - margin, z_max + margin


def _limits(values: np.ndarray, kind: str) -> tuple[float, float, str]:
    """Colour limits and the colour bar's ``extend`` for the values shown.

    unit: 0..1; sequential: 0 .. the 99.5th percentile; diverging: -q .. q, q the 99.5th
    percentile of |value|; range: min..max. ``extend`` marks values beyond the limits.
    """
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return 0.0, 1.0, "neither"
    if kind == "unit":
        lo, hi = 0.0, 1.0
    elif kind == "diverging":
        hi = float(np.percentile(np.abs(finite), 99.5)) or float(np.abs(finite).max()) or 1.0
        lo = -hi
    elif kind == "sequential":
        lo = min(0.0, float(finite.min()))
        hi = float(np.percentile(finite, 99.5)) or float(finite.max()) or 1.0
    else:
        lo, hi = float(finite.min()), float(finite.max())
        if lo == hi:
            lo, hi = lo - 0.5, hi + 0.5
    below, above = finite.min() < lo - 1e-12 * abs(lo), finite.max() > hi + 1e-12 * abs(hi)
    extend = {(False, False): "neither", (True, False): "min", (False, True): "max",
              (True, True): "both"}[(bool(below), bool(above))]
    return lo, hi, extend


def _half_sizes(rz: np.ndarray, point_data: Mapping[str, Any]) -> np.ndarray:
    """(N,) half side [m] of each particle's square: the particle spacing (``dx0``, else
    :func:`_spacing`) times :data:`GLYPH_OVERLAP` over 2. The stretched cells at lattice edges
    and level transitions would show white seams that look like cracks, so the squares overlap
    (a real opening between particles is larger)."""
    size = (np.asarray(point_data["dx0"], dtype=float) if "dx0" in point_data
            else _spacing(rz))
    return 0.5 * GLYPH_OVERLAP * size


def view_box(rz: np.ndarray, point_data: Mapping[str, Any], body: Body | None = None,
             crop: bool | Box = False) -> Box:
    """What a picture shows: everything (the squares and the projectile), or with ``crop``
    the damaged region (:func:`damage_box`), or the given box; never more than there is."""
    rz = np.asarray(rz, dtype=float)
    half = _half_sizes(rz, point_data)
    pad = float(half.max()) if len(half) else 0.0
    allp = np.vstack([rz] + ([body.points] if body is not None and len(body.points) else []))
    box = (float(np.abs(allp[:, 0]).max()) + pad, float(allp[:, 1].min()) - pad,
           float(allp[:, 1].max()) + pad)
    if crop is True:
        damage = point_data.get("damage")
        crop = damage_box(rz, None if damage is None else np.asarray(damage, dtype=float), body)
    if crop is False or crop is None:
        return box
    r_box, z_lo, z_hi = (float(c) for c in crop)
    return min(box[0], r_box), max(box[1], z_lo), min(box[2], z_hi)


def draw_section(ax, rz: np.ndarray, point_data: Mapping[str, Any], field: str,
                 body: Body | None = None, mirror: bool = True, crop: bool | Box = False,
                 clim: tuple[float, float] | None = None):
    """Draw one frame's section on the matplotlib axes ``ax``; returns the particles'
    collection (for a colour bar) and the colour bar's ``extend``.

    rz : (N, 2) particle positions (r, z) [m]; point_data : the frame's particle arrays (SI).
    field : see :func:`field_values`; body : the projectile (:func:`read_body`) or None.
    mirror : draw r and -r (the full section through the axis), as the paper's Fig. 7.
    crop : False (everything), True (the damaged region) or a :data:`Box` (:func:`view_box`).
    clim : colour limits in display units (default: from the field's kind, :func:`_limits`).
    Lengths on the axes are in mm, the depth z downward, the aspect ratio 1.
    """
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import Normalize

    values, _ = field_values(point_data, field)
    style = field_style(field)
    rz = np.asarray(rz, dtype=float)
    half = _half_sizes(rz, point_data)
    r_box, z_lo, z_hi = view_box(rz, point_data, body, crop)
    shown = ((np.abs(rz[:, 0]) - 2 * half <= r_box) & (rz[:, 1] + 2 * half >= z_lo)
             & (rz[:, 1] - 2 * half <= z_hi))
    lo, hi, extend = _limits(values[shown] if np.any(shown) else values, style.kind)
    if clim is not None:
        lo, hi = clim
        extend = "neither"
    sides = (1.0, -1.0) if mirror else (1.0,)
    x, z, h = rz[shown, 0] / mm, rz[shown, 1] / mm, half[shown] / mm
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    verts = np.concatenate([np.stack([sd * x, z], axis=-1)[:, None, :]
                            + square[None, :, :] * h[:, None, None] for sd in sides])
    squares = PolyCollection(verts, array=np.tile(values[shown], len(sides)), cmap=style.cmap,
                             norm=Normalize(lo, hi), edgecolors="none", antialiased=False,
                             rasterized=True)
    ax.add_collection(squares)
    if body is not None and len(body.cells):
        pts = body.points / mm
        for sd in sides:
            xy = pts * np.array([sd, 1.0])
            ax.add_collection(PolyCollection(xy[body.cells], facecolors=BODY_FILL,
                                             edgecolors=BODY_FILL, linewidths=0.5,
                                             antialiased=False, zorder=3))   # no seams
            ax.add_collection(LineCollection([xy[c] for c in body.outline], colors=BODY_EDGE,
                                             linewidths=1.2, capstyle="round",
                                             joinstyle="round", zorder=4))
    ax.set_xlim(-r_box / mm if mirror else 0.0, r_box / mm)
    ax.set_ylim(z_hi / mm, z_lo / mm)                    # depth downward
    ax.set_aspect("equal")
    ax.set_xlabel("r [mm]")
    ax.set_ylabel("depth z [mm]")
    ax.tick_params(direction="out")
    return squares, extend


def shot_title(velocity: float | None = None, time: float | None = None) -> str:
    """``"$v_0$ = 670 m/s, $t$ = 0.903 ms"`` (velocity [m/s], time [s]; either may be None)."""
    parts = []
    if velocity is not None:
        parts.append(f"$v_0$ = {velocity:.0f} m/s")
    if time is not None:
        parts.append(f"$t$ = {time / ms:.3f} ms")
    return ", ".join(parts)


def draw_frame(rz: np.ndarray, point_data: Mapping[str, Any], field: str,
               body: Body | None = None, mirror: bool = True, crop: bool | Box = False,
               time: float | None = None, velocity: float | None = None,
               height_in: float = 5.5):
    """The figure of one frame: ``(figure, axes)`` (a matplotlib Figure, no pyplot state):
    :func:`draw_section` with a colour bar and the title :func:`shot_title`.

    time, velocity : simulated time [s] and striking velocity [m/s] for the title.
    height_in : the plot's height [in] (the width follows from the shape shown).
    The other arguments as :func:`draw_section`'s.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    _, label = field_values(point_data, field)
    r_box, z_lo, z_hi = view_box(rz, point_data, body, crop)
    width, height = (2.0 if mirror else 1.0) * r_box, z_hi - z_lo
    plot_w = float(np.clip(height_in * width / height, 1.6, 1.6 * height_in))
    plot_h = min(height_in, plot_w * height / width)
    fig = Figure(figsize=(plot_w + 2.0, plot_h + 1.2), layout="constrained")
    FigureCanvasAgg(fig)                                  # off-screen, no pyplot
    ax = fig.add_subplot()
    squares, extend = draw_section(ax, rz, point_data, field, body=body, mirror=mirror,
                                   crop=(r_box, z_lo, z_hi))
    fig.colorbar(squares, ax=ax, label=label or field, extend=extend, shrink=0.9,
                 aspect=max(12.0, 25.0 * plot_h / 5.5))
    title = shot_title(velocity, time)
    if title:
        ax.set_title(title, fontsize="medium")
    return fig, ax


def save_figure(fig, out: str | Path, dpi: int = DPI, pad_in: float = 0.06):
    """Write ``fig`` to ``out`` (format from the suffix) cut to its drawn extent plus
    ``pad_in`` [in]; returns that region (a matplotlib Bbox in inches, see :func:`pixel_xy`)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(dpi)
    fig.canvas.draw()                                   # constrained layout is done at a draw
    bbox = fig.get_tightbbox(fig.canvas.get_renderer()).padded(pad_in)
    fig.savefig(out, dpi=dpi, bbox_inches=bbox, facecolor="white")
    return bbox


def pixel_xy(ax, bbox, xy_mm: np.ndarray, dpi: int = DPI) -> np.ndarray:
    """(column, row) pixel indices in the saved picture of plot points ``xy_mm`` (k, 2) [mm]
    (``bbox`` as :func:`save_figure` returned it, the same ``dpi``)."""
    disp = ax.transData.transform(np.asarray(xy_mm, dtype=float))     # pixels of the figure
    fig_dpi = ax.figure.dpi
    col = (disp[:, 0] / fig_dpi - bbox.x0) * dpi
    row = (bbox.y1 - disp[:, 1] / fig_dpi) * dpi
    return np.column_stack([col, row])


def read_frame(vtu_particles: str | Path, with_body: bool = True
               ) -> tuple[np.ndarray, dict[str, np.ndarray], Body | None]:
    """One frame's particles and projectile: ``(rz (N, 2) [m], particle arrays, Body or None)``.

    vtu_particles : frames/particles_*.vtu; the projectile is the frames/projectile_*.vtu of the
    same step beside it (None without one, or without ``with_body``).
    """
    import meshio

    vtu_particles = Path(vtu_particles)
    projectile = vtu_particles.with_name(vtu_particles.name.replace("particles_", "projectile_"))
    parts = meshio.read(vtu_particles)
    body = read_body(projectile) if with_body and projectile.is_file() else None
    return np.asarray(parts.points[:, :2], dtype=float), dict(parts.point_data), body


def render_frame(vtu_particles: str | Path, vtu_projectile: str | Path | None, field: str,
                 out_png: str | Path, mirror: bool = True, time: float | None = None,
                 velocity: float | None = None, crop: bool | Box = False) -> Path:
    """Render one frame to ``out_png`` (.png, .pdf or .svg) in this process.

    vtu_particles : frames/particles_*.vtu (points (r, z, 0) [m], particle arrays).
    vtu_projectile : frames/projectile_*.vtu or None (none drawn).
    The other arguments as :func:`draw_frame`'s.
    """
    rz, point_data, _ = read_frame(vtu_particles, with_body=False)
    body = None
    if vtu_projectile is not None and Path(vtu_projectile).is_file():
        body = read_body(vtu_projectile)
    fig, _ = draw_frame(rz, point_data, field, body=body, mirror=mirror, crop=crop, time=time,
                        velocity=velocity)
    save_figure(fig, out_png)
    return Path(out_png)


def _run_velocity(run_dir: Path) -> float | None:
    """The striking velocity [m/s] from the run's scene.toml, None if it cannot be read."""
    try:
        with open(run_dir / "scene.toml", "rb") as f:
            return float(tomllib.load(f)["impact"]["velocity"])
    except (OSError, KeyError, TypeError, ValueError, tomllib.TOMLDecodeError):
        return None


def _frames(run_dir: Path) -> list[tuple[float | None, Path]]:
    """(time, particles vtu) of a run, in time order (from the .pvd, else the file names)."""
    from .output import read_pvd

    frames_dir = run_dir / "frames"
    entries = read_pvd(frames_dir / "particles.pvd")
    if entries:
        return [(t, frames_dir / name) for t, name in entries if (frames_dir / name).is_file()]
    return [(None, p) for p in sorted(frames_dir.glob("particles_*.vtu"))]


def render_run(run_dir: str | Path, field: str = "damage", frame: int = -1,
               out_png: str | Path | None = None, crop: bool = False,
               timeout: float = 300.0) -> Path | None:
    """Render frame ``frame`` of ``run_dir`` to a picture in a subprocess; never crashes the
    caller.

    run_dir : a run directory (``frames/particles_*.vtu`` and ``frames/particles.pvd``; the
        striking velocity for the title from its ``scene.toml``).
    field : particle field (see :func:`field_values`); checked here, before the subprocess.
    frame : index into the frames in time order (negative from the end).
    out_png : the picture, .png, .pdf or .svg (default ``run_dir/<field>_<step>.png``).
    crop : zoom on the damaged region (:func:`damage_box`; final.png does).

    Returns the PNG path, or None (with a logged warning) when the rendering subprocess fails.
    Raises :class:`OutputError` for a missing run directory or frame or an unknown field.
    """
    import meshio

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise OutputError(f"run directory {str(run_dir)!r} does not exist")
    frames = _frames(run_dir)
    if not frames and (run_dir / "frames" / "projectile.pvd").is_file():
        raise OutputError(f"{str(run_dir)!r} holds no particle frames (its target has none, e.g. "
                          "a rigid wall): open frames/projectile.pvd in ParaView")
    if not frames:
        raise OutputError(f"{str(run_dir)!r} holds no frames (frames/particles_*.vtu): run with "
                          "output.frames > 0")
    if not -len(frames) <= frame < len(frames):
        raise OutputError(f"frame = {frame} is out of range: the run has {len(frames)} frames "
                          f"(use {-len(frames)} .. {len(frames) - 1})")
    time, particles = frames[frame]
    field_values(meshio.read(particles).point_data, field)      # unknown field: clear error here
    projectile = particles.with_name(particles.name.replace("particles_", "projectile_"))
    step = particles.stem.split("_")[-1]
    out_png = Path(out_png) if out_png is not None else run_dir / f"{field}_{step}.png"
    cmd = [sys.executable, "-m", "coupling.render", str(particles), "--field", field,
           "--out", str(out_png)]
    if projectile.is_file():
        cmd += ["--projectile", str(projectile)]
    if time is not None:
        cmd += ["--time", repr(time)]
    velocity = _run_velocity(run_dir)
    if velocity is not None:
        cmd += ["--velocity", repr(velocity)]
    if crop:
        cmd.append("--crop")
    env = dict(os.environ, MPLBACKEND="Agg")
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except (OSError, subprocess.TimeoutExpired) as exc:
        log.warning("rendering %s failed: %s", particles.name, exc)
        return None
    if done.returncode != 0 or not out_png.is_file():
        lines = [ln for ln in (done.stderr or "").splitlines() if ln.strip()]
        log.warning("rendering %s failed (exit code %s)%s", particles.name, done.returncode,
                    f": {lines[-1]}" if lines else "")
        return None
    return out_png


def main(argv: list[str] | None = None) -> int:
    """``python -m coupling.render PARTICLES.vtu [--projectile P.vtu] --field F --out PNG
    [--time S] [--velocity M_S] [--crop] [--no-mirror]``."""
    parser = argparse.ArgumentParser(prog="python -m coupling.render",
                                     description="Render one frame (worker of render_run).")
    parser.add_argument("particles", type=Path)
    parser.add_argument("--projectile", type=Path)
    parser.add_argument("--field", default="damage")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--time", type=float)
    parser.add_argument("--velocity", type=float)
    parser.add_argument("--crop", action="store_true")
    parser.add_argument("--no-mirror", action="store_true")
    args = parser.parse_args(argv)
    try:
        render_frame(args.particles, args.projectile, args.field, args.out,
                     mirror=not args.no_mirror, time=args.time, velocity=args.velocity,
                     crop=args.crop)
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
