"""Off-screen pictures of a run's frames (PyVista), like the paper's Fig. 7.

The half-section (r, z) is mirrored about the axis (particles at r and -r, the projectile mesh
too), z (depth) increases downward, lengths are in mm, and one particle field is colour-mapped
with a colour bar: damage (default), pressure, equivalent (von Mises) stress, density, or any
particle array of the frame.

VTK can crash the whole process where no OpenGL backend works, so the public entry
:func:`render_run` renders in a subprocess (``python -m coupling.render ...``) and returns None
with a logged warning when that fails; it never crashes the caller. :func:`render_frame` is the
in-process worker (call it only where a crash is acceptable).

    penetrate render runs/forrestal_670ms_... --field pressure
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .errors import OutputError
from .units import MPa, mm, ms

log = logging.getLogger(__name__)


#: field name -> (names tried in the frame, colour-bar title, divisor for display)
FIELDS: dict[str, tuple[tuple[str, ...], str, float]] = {
    "damage": (("damage",), "damage D [-]", 1.0),
    "pressure": (("pressure", "p"), "pressure [MPa]", MPa),
    "equivalent_stress": (("equivalent_stress", "von_mises", "seq"),
                          "equivalent stress [MPa]", MPa),
    "density": (("density", "rho"), "density [kg/m^3]", 1.0),
    "plastic_strain": (("plastic_strain", "eps_p"), "plastic strain [-]", 1.0),
}
_ALIASES = {"von_mises": "equivalent_stress", "stress": "equivalent_stress", "p": "pressure",
            "rho": "density", "eps_p": "plastic_strain"}


def field_values(point_data: Mapping[str, Any], field: str) -> tuple[np.ndarray, str]:
    """The (N,) values to colour by and the colour-bar title, in display units.

    Known fields (:data:`FIELDS`, aliases von_mises, p, rho, eps_p) are looked up under their
    frame names; ``equivalent_stress`` is computed from a deviator ``s`` (N, 4) if the frame
    has no such array; any other name must be a particle array (vectors shown as magnitudes).
    Raises :class:`OutputError` naming the available fields.
    """
    key = _ALIASES.get(field, field)
    if key in FIELDS:
        names, title, scale = FIELDS[key]
        for name in names:
            if name in point_data:
                return _scalar(point_data[name]) / scale, title
        if key == "equivalent_stress" and "s" in point_data:
            s = np.asarray(point_data["s"], dtype=float)
            j2 = 0.5 * (s[:, 0] ** 2 + s[:, 1] ** 2 + s[:, 2] ** 2) + s[:, 3] ** 2
            return np.sqrt(3.0 * j2) / scale, title
    elif field in point_data:
        return _scalar(point_data[field]), field
    available = sorted(point_data)
    raise OutputError(f"field = {field!r} is not in the frame: available fields are "
                      f"{', '.join(available) or '(none)'}")


def _scalar(values: Any) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a if a.ndim == 1 else np.linalg.norm(a.reshape(len(a), -1), axis=1)


#: Squares are drawn this much larger than the particle spacing (see render_frame).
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


def render_frame(vtu_particles: str | Path, vtu_projectile: str | Path | None, field: str,
                 out_png: str | Path, mirror: bool = True, time: float | None = None,
                 window_size: tuple[int, int] = (900, 1200)) -> Path:
    """Render one frame to ``out_png`` in this process (PyVista, off-screen).

    vtu_particles : frames/particles_*.vtu (points (r, z, 0) [m], particle arrays).
    vtu_projectile : frames/projectile_*.vtu or None.
    field : see :func:`field_values`.
    mirror : draw r and -r (the full section through the axis), as the paper's Fig. 7.
    time : simulated time [s] for the title.
    """
    import meshio
    import pyvista as pv

    pv.OFF_SCREEN = True
    parts = meshio.read(vtu_particles)
    values, title = field_values(parts.point_data, field)
    rz = parts.points[:, :2] / mm                         # (N, 2) [mm]
    if "dx0" in parts.point_data:
        size = np.asarray(parts.point_data["dx0"], dtype=float) / mm
    else:
        size = _spacing(parts.points[:, :2]) / mm
    # sqrt(area) under-sizes the stretched cells at lattice edges and level transitions, which
    # showed as white lines that look like cracks; overlapping the squares by GLYPH_OVERLAP hides
    # those (a real opening between particles is larger)
    size = size * GLYPH_OVERLAP
    sides = (1.0, -1.0) if mirror else (1.0,)
    # plot coordinates: X = +-r [mm], Y = z [mm] (depth), viewed with Y pointing down
    pts = np.vstack([np.column_stack([s * rz[:, 0], rz[:, 1], np.zeros(len(rz))])
                     for s in sides])
    cloud = pv.PolyData(pts)
    cloud.point_data[title] = np.tile(values, len(sides))
    cloud.point_data["size"] = np.tile(size, len(sides))
    squares = cloud.glyph(geom=pv.Plane(i_size=1.0, j_size=1.0), scale="size", orient=False)

    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background("white")
    finite = values[np.isfinite(values)]
    clim = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if _ALIASES.get(field, field) == "damage":
        clim = (0.0, 1.0)                                   # the paper's damage scale
    elif clim[0] == clim[1]:
        clim = (clim[0] - 0.5, clim[1] + 0.5)
    plotter.add_mesh(squares, scalars=title, cmap="jet", clim=clim, lighting=False,
                     scalar_bar_args=dict(title=title, color="black", vertical=True,
                                          position_x=0.86, position_y=0.15, height=0.7,
                                          width=0.06, fmt="%.3g"))
    if vtu_projectile is not None and Path(vtu_projectile).is_file():
        body = pv.read(str(vtu_projectile))
        for s in sides:
            part = body.copy()
            part.points = np.column_stack([s * part.points[:, 0] / mm, part.points[:, 1] / mm,
                                           np.full(part.n_points, -0.01)])   # in front
            plotter.add_mesh(part, color="lightgrey", show_edges=True, edge_color="dimgrey",
                             line_width=0.5, lighting=False)
    label = field if time is None else f"{field}, t = {time / ms:.3f} ms"
    plotter.add_text(label, position="upper_left", font_size=12, color="black")
    plotter.show_bounds(xtitle="r [mm]", ytitle="depth z [mm]", ztitle="", color="black",
                        grid=False, location="outer", ticks="outside", font_size=10,
                        show_zaxis=False, show_zlabels=False)
    # z (depth) downward: look along +Z from below with -Y up.
    bounds = squares.bounds
    cx, cy = 0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3])
    plotter.camera.focal_point = (cx, cy, 0.0)
    plotter.camera.position = (cx, cy, -1000.0)
    plotter.camera.up = (0.0, -1.0, 0.0)
    plotter.camera.parallel_projection = True
    plotter.reset_camera()
    plotter.camera.zoom(0.9)
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(out_png))
    plotter.close()
    return out_png


def _frames(run_dir: Path) -> list[tuple[float | None, Path]]:
    """(time, particles vtu) of a run, in time order (from the .pvd, else the file names)."""
    from .output import read_pvd

    frames_dir = run_dir / "frames"
    entries = read_pvd(frames_dir / "particles.pvd")
    if entries:
        return [(t, frames_dir / name) for t, name in entries if (frames_dir / name).is_file()]
    return [(None, p) for p in sorted(frames_dir.glob("particles_*.vtu"))]


def render_run(run_dir: str | Path, field: str = "damage", frame: int = -1,
               out_png: str | Path | None = None, timeout: float = 300.0) -> Path | None:
    """Render frame ``frame`` of ``run_dir`` to a PNG in a subprocess; never crashes the caller.

    run_dir : a run directory (``frames/particles_*.vtu`` and ``frames/particles.pvd``).
    field : particle field (see :func:`field_values`); checked here, before the subprocess.
    frame : index into the frames in time order (negative from the end).
    out_png : the picture (default ``run_dir/<field>_<step>.png``).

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
    env = dict(os.environ, PYVISTA_OFF_SCREEN="true")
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
    """``python -m coupling.render PARTICLES.vtu [--projectile P.vtu] --field F --out PNG``."""
    parser = argparse.ArgumentParser(prog="python -m coupling.render",
                                     description="Render one frame (worker of render_run).")
    parser.add_argument("particles", type=Path)
    parser.add_argument("--projectile", type=Path)
    parser.add_argument("--field", default="damage")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--time", type=float)
    parser.add_argument("--no-mirror", action="store_true")
    args = parser.parse_args(argv)
    try:
        render_frame(args.particles, args.projectile, args.field, args.out,
                     mirror=not args.no_mirror, time=args.time)
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
