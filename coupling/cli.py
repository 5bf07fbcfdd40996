"""The ``penetrate`` command (also ``python -m coupling``).

Subcommands::

    penetrate run [SCENE] [--velocity M_S] [--dx M] [--projectile rigid|elastic]
                  [--set section.key=value ...] [--out DIR] [--frames N] [--no-render]
                  [--end-time S] [--threads N] [--resume DIR]
    penetrate render DIR [--field damage|pressure|velocity|equivalent_stress|density|...]
                  [--frame K] [--out PNG|PDF|SVG] [--crop]
    penetrate mesh ...          (coupling.mesh_cli: mesh a projectile)
    penetrate sweep [SCENE] --velocities M_S[,M_S...] --out DIR [--dx M[,M...]]
                  [--projectile MODEL[,MODEL...]] [--set ...] [--frames N] [--no-render]
                  [--end-time S] [--scheduler ADDRESS | --workers N]   (coupling.sweep)

``run`` and ``sweep`` share the scene options (:func:`_add_scene_options`) and read them the same
way (:func:`run_overrides`).

Every error a user can cause (``coupling.errors.USER_ERRORS``: a bad scene, a missing scene
file, a bad ``--set``, bad geometry, an unusable output directory) ends with exit code 2 and one
line ``penetrate: error: ...`` on stderr, without a traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from fem import MODELS

from . import mesh_cli
from .errors import USER_ERRORS, SceneError
from .units import mm, ms

PROG = "penetrate"

_UNITS_EPILOG = """\
Units: SI everywhere (m, kg, s, Pa, m/s). Quantities may also be written with a unit, quoted:
"12.9 mm", "670 m/s", "1.1 km/s", "14 MPa", "2440 kg/m^3", "1.5 ms", "64 g".
"""

_SET_EPILOG = _UNITS_EPILOG + """
--set takes any scene key, section.key=value, the value read as a TOML value (else as a
string), e.g. --set target.dx="1 mm" --set numerics.cfl=0.25 --set target.outer=confined
--set target.material.fc="20 MPa". Sections: projectile, target, impact, numerics, output.
"""

_RUN_EPILOG = _SET_EPILOG + """
Examples:
  penetrate run                                # built-in forrestal scene, 670 m/s
  penetrate run forrestal --velocity 1126 --dx "1 mm" --out runs/v1126
  penetrate run my_shot.toml --set target.grading=none --no-render
  penetrate run --resume runs/v1126            # continue from its checkpoint
"""


def parse_set(text: str) -> tuple[str, Any]:
    """``section.key=value`` -> (key, value): the value as TOML, else as a plain string.

    Raises :class:`SceneError` when there is no ``=`` or no key.
    """
    import tomllib

    if "=" not in text:
        raise SceneError(f"--set {text!r} is not of the form section.key=value")
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key:
        raise SceneError(f"--set {text!r} has no key: use section.key=value")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value



class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit 2), like every other
    user error; the subcommand parsers inherit it (add_subparsers uses the parent's class)."""

    def error(self, message: str):
        self.exit(2, f"{PROG}: error: {message} (see '{self.prog} --help')\n")


_SWEEP_EPILOG = _SET_EPILOG + """
Each case writes DIR/<case>/ as `penetrate run` does (case names like v0670_dx0.002_rigid) and
DIR/sweep.csv gets one row per case (status, error, the summary's fields) as cases finish.
Running the same command again skips the finished cases (summary.json with status stopped,
rebounded, perforated, end_time or unstable), resumes interrupted ones from their checkpoint
and runs the failed ones again.
Exit code 0 when every case finished, 1 when some failed or their worker died, 2 for bad input.

Examples:
  penetrate sweep forrestal --velocities 371,590,670,722,1126 --out runs/sweep
  penetrate sweep --velocities 670,1126 --dx 0.002,0.0015 --projectile rigid,elastic \\
      --set output.frames=0 --no-render --out runs/conv
  penetrate sweep --velocities 670 --scheduler tcp://10.0.0.5:8786 --out runs/remote
"""


def _add_scene_options(parser: argparse.ArgumentParser, each: str = "") -> None:
    """The options ``run`` and ``sweep`` share: SCENE, ``--set``, ``--frames``, ``--no-render``,
    ``--end-time`` (read by :func:`run_overrides`); ``each`` ends the help texts (" of every
    case")."""
    parser.add_argument("scene", nargs="?", default=None, metavar="SCENE",
                        help="built-in scene name or path to a .toml file (default: forrestal)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help=f"override any scene key{each}, section.key=value (repeatable; "
                             "see below)")
    parser.add_argument("--frames", type=int, metavar="N",
                        help=f"number of VTK frames{each}, 0 = none (scene default 50)")
    parser.add_argument("--no-render", action="store_true",
                        help=f"do not render final.png{each} at the end")
    parser.add_argument("--end-time", metavar="S",
                        help=f'simulated end time [s]{each} (e.g. 0.0015 or "1.5 ms") or "auto" '
                             "(5 x max(Forrestal depth, nose length) / velocity + 0.2 ms; for "
                             "a slab thinner than that sizing, 3 x (thickness + length + 2 "
                             "diameters) / velocity + 0.2 ms; coupling.sizing)")


def _subcommand(sub, name: str, help: str, description: str,
                epilog: str) -> argparse.ArgumentParser:
    """Add the subcommand ``name`` (its help line, description and epilog as written)."""
    return sub.add_parser(name, help=help, description=description, epilog=epilog,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``penetrate`` and its subcommands."""
    parser = _Parser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Projectiles penetrating concrete: axisymmetric SPH target (HJC concrete)\n"
                    "coupled to a finite-element projectile (Song & Cai 2003).",
        epilog=_UNITS_EPILOG)
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more log output (-vv for debug)")
    sub = parser.add_subparsers(dest="command", metavar="{run,render,mesh,sweep}", required=True)

    run = _subcommand(
        sub, "run", "run a scene (a built-in name or a TOML file)",
        "Load a scene, apply the overrides, size the target from Forrestal's\n"
        "depth (every 'auto'), run the coupled simulation and write the run\n"
        "directory (scene.toml, history.csv, frames/, summary.json, final.png).",
        _RUN_EPILOG)
    _add_scene_options(run)
    run.add_argument("--velocity", metavar="M_S",
                     help='striking velocity [m/s] (e.g. 670 or "1.1 km/s"), > 0 and <= 5000')
    run.add_argument("--dx", metavar="M",
                     help='finest particle spacing of the target [m] (e.g. 0.002 or "2 mm"), '
                          "<= the projectile radius (diameter / 2); default the scene's "
                          "(a scene file without target.dx: the grout scene's particles per "
                          "diameter, coupling.sizing.production_dx)")
    run.add_argument("--projectile", choices=MODELS,
                     help="projectile model (fem.MODELS): rigid body, elastic or "
                          "elastoplastic (Johnson-Cook) finite elements")
    run.add_argument("--out", metavar="DIR", type=Path,
                     help="run directory (default runs/<scene>_<velocity>ms_<timestamp>)")
    run.add_argument("--threads", type=int, metavar="N",
                     help="numba threads, 0 = all cores (scene default 0)")
    run.add_argument("--resume", metavar="DIR", type=Path,
                     help="continue the run in DIR from its checkpoint (its scene.toml is used; "
                          "no other scene options allowed)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")

    render = _subcommand(
        sub, "render", "render a frame of a run directory to PNG, PDF or SVG",
        "Picture of one frame: the half-section mirrored about the axis, z (depth)\n"
        "downward, lengths in mm, the projectile outlined, a colour map of one particle\n"
        "field, the striking velocity and the time in the title.",
        "Fields (colour map): damage [-] (cividis), pressure [MPa] (coolwarm, centred at 0), "
        "velocity (speed) [m/s], equivalent_stress (von_mises) [MPa], density [kg/m^3], "
        "plastic_strain (viridis), or any other particle array stored in the frames.")
    render.add_argument("run_dir", metavar="DIR", type=Path, help="a run directory")
    render.add_argument("--field", default="damage",
                        help="particle field to colour by (default damage)")
    render.add_argument("--frame", type=int, default=-1, metavar="K",
                        help="frame index, negative from the end (default -1, the last)")
    render.add_argument("--out", type=Path, metavar="PNG",
                        help="picture file, .png, .pdf or .svg (default DIR/<field>_<step>.png)")
    render.add_argument("--crop", action="store_true",
                        help="zoom on the damaged region and the projectile (as final.png) "
                             "instead of the whole target")

    mesh = _subcommand(sub, "mesh", "mesh a projectile (gmsh) and write .msh/.vtu",
                       "Mesh a projectile (tangent or secant ogive, conical, hemispherical or "
                       "flat nose); lengths in m, the cone's half-angle in rad or with a unit, "
                       "density in kg/m^3.",
                       _UNITS_EPILOG)
    mesh_cli.add_arguments(mesh)

    sweep = _subcommand(
        sub, "sweep", "run a velocity sweep on Dask (coupling.sweep)",
        "Run every combination of striking velocity, particle spacing and\n"
        "projectile model of a scene as a task on Dask (a local cluster, or\n"
        "an existing one with --scheduler).",
        _SWEEP_EPILOG)
    _add_scene_options(sweep, each=" of every case")
    sweep.add_argument("--velocities", required=True, metavar="M_S[,M_S...]",
                       help="striking velocities [m/s], comma-separated, each > 0 and <= 5000")
    sweep.add_argument("--dx", metavar="M[,M...]",
                       help="finest particle spacings [m], comma-separated, within the scene's "
                            "limits of target.dx (default: the scene's)")
    sweep.add_argument("--projectile", metavar="MODEL[,MODEL...]",
                       help="projectile models, comma-separated: rigid, elastic "
                            "(default: the scene's)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running dask scheduler, e.g. tcp://host:8786 "
                            "(default: start a local cluster)")
    sweep.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes, >= 1 and <= the cores (default: "
                            "min(cases, cores // numerics.threads)); numba threads per worker "
                            "= cores // workers unless numerics.threads is set")
    sweep.add_argument("--out", required=True, type=Path, metavar="DIR",
                       help="the sweep directory (case directories and sweep.csv)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _default_out_dir(scene) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{scene.name}_{scene.impact.velocity:g}ms_{stamp}"


def _scene_for_run(args: argparse.Namespace):
    """Load the scene and apply the command-line overrides in order."""
    from .scene import load_scene

    scene = load_scene(args.scene or "forrestal")
    values: dict[str, Any] = {}
    if args.velocity is not None:
        values["impact.velocity"] = args.velocity
    if args.dx is not None:
        values["target.dx"] = args.dx
    if args.projectile is not None:
        values["projectile.model"] = args.projectile
    values.update(run_overrides(args))
    if args.threads is not None:
        values["numerics.threads"] = args.threads
    return scene.with_values(values) if values else scene


def run_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The overrides `penetrate run` and `penetrate sweep` share: every ``--set``, then
    ``--frames``, ``--end-time`` and ``--no-render`` (which win over a ``--set`` of the same key)."""
    values: dict[str, Any] = {}
    for text in args.sets:
        key, value = parse_set(text)
        values[key] = value
    if args.frames is not None:
        values["output.frames"] = args.frames
    if args.end_time is not None:
        values["numerics.end_time"] = args.end_time
    if args.no_render:
        values["output.render"] = False
    return values


def _cmd_run(args: argparse.Namespace) -> int:
    if args.resume is not None:
        given = [flag for flag, value in (("SCENE", args.scene), ("--velocity", args.velocity),
                                          ("--dx", args.dx), ("--projectile", args.projectile),
                                          ("--set", args.sets or None), ("--out", args.out),
                                          ("--frames", args.frames),
                                          ("--end-time", args.end_time),
                                          ("--threads", args.threads)) if value is not None]
        if given:
            raise SceneError(f"--resume continues the stored scene of {str(args.resume)!r}: "
                             f"{', '.join(given)} cannot be given with it")
        from .output import RunWriter
        out_dir = args.resume
        scene = RunWriter(out_dir, resume=True).read_scene()    # checks before computing
    else:
        scene = _scene_for_run(args).resolved()
        out_dir = args.out or _default_out_dir(scene)
    from .simulation import run_scene

    target = ("rigid wall" if scene.target.model == "rigid_wall" else
              f"dx {scene.target.dx / mm:g} mm, target {scene.target.radius / mm:.0f} x "
              f"{scene.target.thickness / mm:.0f} mm")
    print(f"{PROG}: {scene.name} at {scene.impact.velocity:g} m/s, {target}, "
          f"end time {scene.numerics.end_time / ms:.3g} ms -> {out_dir}", flush=True)
    summary = run_scene(scene, out_dir=out_dir, resume=args.resume is not None,
                        progress=not args.no_progress,
                        render=False if args.no_render else None)
    _print_summary(summary, out_dir)
    return 0


def _print_summary(summary: dict, out_dir: Path) -> None:
    depth = summary.get("penetration_depth_m")
    ref = summary.get("reference_depth_m")
    status = summary.get("status")
    parts = []
    if status:
        parts.append(f"status {status}")
    residual = summary.get("residual_velocity_m_s")
    if status == "perforated" and isinstance(residual, (int, float)):
        # the depth is the slab's exit, Forrestal's semi-infinite depth no yardstick
        parts.append(f"residual velocity {residual:.1f} m/s (striking "
                     f"{summary.get('impact_velocity_m_s', float('nan')):g} m/s)")
    elif isinstance(depth, (int, float)):
        parts.append(f"depth {depth / mm:.1f} mm")
    if status != "perforated" and isinstance(ref, (int, float)):
        parts.append(f"Forrestal {ref / mm:.1f} mm")
        if isinstance(depth, (int, float)) and ref > 0:
            parts.append(f"ratio {depth / ref:.3f}")
    for key, label in (("final_length_m", "final length"), ("foot_diameter_m", "foot diameter")):
        if isinstance(summary.get(key), (int, float)):
            parts.append(f"{label} {summary[key] / mm:.3f} mm")
    wall = summary.get("wall_time_s")
    if isinstance(wall, (int, float)):
        parts.append(f"wall {wall:.1f} s")
    print(f"{PROG}: " + ", ".join(parts) + f"; results in {out_dir}")


def _cmd_sweep(args: argparse.Namespace) -> int:
    """``penetrate sweep``: run the sweep, print one line per case; 0 if every case finished,
    1 otherwise. Bad input raises :class:`SceneError` (exit 2)."""
    from .sweep import CSV_NAME, TERMINAL_STATUSES, sweep

    rows = sweep(args.scene or "forrestal", args.velocities, args.dx, args.projectile,
                 out_dir=args.out, scheduler=args.scheduler, workers=args.workers,
                 overrides=run_overrides(args), progress=not args.no_progress)
    for row in rows:
        depth = row.get("penetration_depth_m")
        wall = row.get("wall_time_s")
        parts = [f"{row['case']:<24s} {row['status']:<12s}"]
        if isinstance(depth, (int, float)):
            parts.append(f"depth {depth / mm:7.1f} mm")
        residual = row.get("residual_velocity_m_s")
        if row["status"] == "perforated" and isinstance(residual, (int, float)):
            parts.append(f"residual {residual:7.1f} m/s")
        if isinstance(wall, (int, float)):
            parts.append(f"wall {wall:7.1f} s")
        if row.get("error"):
            parts.append(str(row["error"])[:200])
        print("  ".join(parts))
    print(f"{PROG}: sweep of {len(rows)} cases -> {args.out / CSV_NAME}")
    return 0 if all(r["status"] in TERMINAL_STATUSES for r in rows) else 1


def _cmd_render(args: argparse.Namespace) -> int:
    from .render import render_run

    png = render_run(args.run_dir, field=args.field, frame=args.frame, out_png=args.out,
                     crop=args.crop)
    if png is None:
        print(f"{PROG}: rendering failed (is matplotlib installed?); the frames in "
              f"{args.run_dir / 'frames'} open in ParaView", file=sys.stderr)
        return 1
    print(png)
    return 0


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``penetrate``; returns the exit code (0 ok, 1 failed, 2 user error)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except SystemExit as exc:                  # argparse: --help (0) or a usage error (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except USER_ERRORS as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format=f"{PROG}: %(levelname)s: %(message)s")
    try:
        if args.command == "run":
            return _cmd_run(args)
        if args.command == "render":
            return _cmd_render(args)
        if args.command == "mesh":
            return int(mesh_cli.run(args))
        if args.command == "sweep":
            return _cmd_sweep(args)
        parser.error(f"unknown command {args.command!r}")
    except USER_ERRORS as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
