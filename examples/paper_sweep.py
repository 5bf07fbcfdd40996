"""Song & Cai (2003) Figs. 5 and 6: the five Forrestal shots, against Forrestal's equation.

Question
    At one particle spacing and one parameter set (the product's defaults, no per-shot tuning),
    how close do the five striking velocities of Forrestal et al. (1996) (371, 590, 670, 722 and
    1126 m/s; 0.064 kg, 12.9 mm, CRH 3 ogive into fc = 14 MPa concrete) come to Forrestal's depth
    equation (``coupling.reference.forrestal_depth`` with the scene's own mass, diameter, CRH,
    density and strength)? Fig. 5: projectile velocity against nose depth; Fig. 6: final depth
    against striking velocity with the reference curve; a table of the relative error per shot.

Command
    ``.venv/bin/python examples/paper_sweep.py [--dx 0.002] [--workers 2]``
    (``--smoke``: dx 4 mm, 50 us, two velocities, a few seconds; writes to a temporary directory).

    The runs are a ``coupling.sweep.sweep`` of the built-in ``forrestal`` scene (rigid
    projectile, graded lattice, the default numerics: Cullen & Dehnen viscosity, h from the
    density, wall particles with the penalty backstop at contact thickness 0.25) with
    ``numerics.threads = 1`` per case and 40 VTK frames per run (for Fig. 7, see
    ``examples/render_targets.py``). Finished cases in ``RUNS/paper_dx<mm>/`` are skipped,
    so re-running only re-plots.

Cost measured (2-core machine, shared): see docs/results.md (the sum of the cases' wall times and
    the load average while they ran).

Output files
    ``docs/figures/fig5_velocity_depth.png``, ``docs/figures/fig6_depth_velocity.png``, and the
    table (Markdown) printed on stdout.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):                       # ``python examples/paper_sweep.py``
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (RUNS, SMOKE, case_summaries, history, machine_note, markdown_table,
                             reference_depth, save_figure, study_parser)

#: The striking velocities of Song & Cai (2003) / Forrestal et al. (1996) [m/s].
VELOCITIES = (371.0, 590.0, 670.0, 722.0, 1126.0)
#: The spacing the documents recommend for production runs [m] (see examples/convergence.py).
PRODUCTION_DX = 0.002
#: The sweep's per-case overrides: one numba thread (two cases run side by side on two cores),
#: 40 frames for the pictures, no in-run rendering.
OVERRIDES = {"output.frames": 40, "output.render": False, "numerics.threads": 1}

FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def sweep_dir(dx: float, root: Path = RUNS) -> Path:
    """``RUNS/paper_dx2`` for dx = 2 mm (``paper_dx1.5`` for 1.5 mm)."""
    return Path(root) / f"paper_dx{dx * 1e3:g}"


def run(dx: float = PRODUCTION_DX, velocities: Sequence[float] = VELOCITIES,
        out_dir: Path | None = None, workers: int = 2,
        overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Run (or pick up) the five shots at spacing ``dx`` [m]; return the sweep's rows.

    out_dir: the sweep directory (default :func:`sweep_dir`); workers: Dask worker processes;
    overrides: extra scene overrides on top of :data:`OVERRIDES`.
    """
    from coupling.sweep import sweep

    out_dir = sweep_dir(dx) if out_dir is None else Path(out_dir)
    return sweep("forrestal", list(velocities), dxs=[dx], models=["rigid"], out_dir=out_dir,
                 workers=workers, overrides={**OVERRIDES, **(overrides or {})})


def depth_table(out_dir: Path) -> list[dict[str, Any]]:
    """One row per finished case of ``out_dir``, by velocity: velocity [m/s], depth [m],
    reference [m], relative error (depth / reference - 1), status, particles, steps, wall [s],
    the target's radius [m] (its resolved scene)."""
    from coupling.scene import load_scene

    rows = []
    for name, s in case_summaries(out_dir).items():
        scene = load_scene(Path(out_dir) / name / "scene.toml")
        v = float(s["impact_velocity_m_s"])
        ref = float(reference_depth(scene, v))
        rows.append({"case": name, "velocity": v, "depth": float(s["penetration_depth_m"]),
                     "reference": ref, "error": float(s["penetration_depth_m"]) / ref - 1.0,
                     "status": s["status"], "particles": int(s["n_particles"]),
                     "steps": int(s["n_steps"]), "wall": float(s["wall_time_s"]),
                     "dx": float(s["dx_m"]), "end_velocity": float(s["final_velocity_m_s"]),
                     "radius": float(scene.target.radius)})
    return sorted(rows, key=lambda r: r["velocity"])


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The depth table as Markdown (mm, %, s)."""
    columns = [("v0 [m/s]", "r"), ("depth [mm]", "r"), ("Forrestal [mm]", "r"), ("error", "r"),
               ("status", "l"), ("particles", "r"), ("steps", "r"), ("wall [s]", "r")]
    return markdown_table(columns, ([f"{r['velocity']:.0f}", f"{r['depth'] * 1e3:.1f}",
                                     f"{r['reference'] * 1e3:.1f}", f"{100 * r['error']:+.1f} %",
                                     f"{r['status']}", f"{r['particles']}", f"{r['steps']}",
                                     f"{r['wall']:.0f}"] for r in rows))


def _fig5_panel(ax, cases: Sequence[Path], title: str) -> None:
    from coupling.scene import load_scene

    for d in cases:
        s = json.loads((d / "summary.json").read_text(encoding="utf-8"))
        v = float(s["impact_velocity_m_s"])
        ref = float(reference_depth(load_scene(d / "scene.toml"), v))
        h = history(d)
        line, = ax.plot(h["nose_depth_m"] * 1e3, h["velocity_m_s"], label=f"{v:.0f} m/s")
        ax.plot(ref * 1e3, 0.0, "v", color=line.get_color(), ms=8, clip_on=False)
    ax.set_xlabel("nose depth [mm]")
    ax.set_ylabel("projectile velocity [m/s]")
    ax.set_ylim(bottom=0.0)
    ax.set_xlim(left=0.0)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)


def plot_fig5(out_dir: Path, png: Path, others: Sequence[Path] = ()) -> Path:
    """Fig. 5: projectile velocity [m/s] against nose depth [mm], one curve per shot, with
    Forrestal's depth marked on the axis (triangles); one panel for ``out_dir`` and one for
    each sweep directory of ``others`` (other spacings) that holds finished cases."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dirs = [Path(out_dir)] + [Path(o) for o in others if depth_table(o)]
    fig, axes = plt.subplots(1, len(dirs), figsize=(7 * len(dirs), 4.5), squeeze=False,
                             layout="constrained")
    for ax, d in zip(axes[0], dirs):
        rows = depth_table(d)
        dx = rows[0]["dx"] * 1e3 if rows else float("nan")
        _fig5_panel(ax, [d / r["case"] for r in rows], f"dx = {dx:g} mm, rigid, auto-sized targets")
    fig.suptitle("Velocity against depth, rigid projectile (triangles: Forrestal's depth)")
    return save_figure(fig, png, dpi=110)


def plot_fig6(series: dict[str, list[dict[str, Any]]], png: Path) -> Path:
    """Fig. 6: final depth [mm] against striking velocity [m/s]: Forrestal's curve and one marker
    series per ``{label: rows of depth_table}``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from coupling.scene import load_scene

    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    scene = load_scene("forrestal").resolved()
    v = np.linspace(300.0, 1200.0, 200)
    ax.plot(v, np.asarray(reference_depth(scene, v)) * 1e3, "k-", label="Forrestal et al. (1996), eq.")
    ax.fill_between(v, 0.85 * np.asarray(reference_depth(scene, v)) * 1e3,
                    1.15 * np.asarray(reference_depth(scene, v)) * 1e3, color="0.85",
                    label="±15 %")
    for (label, rows), marker in zip(series.items(), "osD^v<>P"):
        open_marker = "bigger" in label                # a bigger target: open markers
        ax.plot([r["velocity"] for r in rows], [r["depth"] * 1e3 for r in rows], marker,
                label=label, ms=9 if open_marker else 7, mfc="none" if open_marker else None,
                mew=1.5)
    ax.set_xlabel("striking velocity [m/s]")
    ax.set_ylabel("final depth [mm]")
    ax.set_title("Depth against striking velocity (rigid projectile)")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    return save_figure(fig, png, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = study_parser(__doc__)
    parser.add_argument("--dx", type=float, default=PRODUCTION_DX, help="finest spacing [m]")
    parser.add_argument("--figures", type=Path, default=FIGURES)
    parser.add_argument("--also", type=float, nargs="*", default=[0.002, 0.003],
                        help="other spacings [m] whose finished cases "
                             "($PENETRATE_STUDY_RUNS/paper_dx<mm>/) Fig. 6 also shows; not run here (run them with --dx)")
    args = parser.parse_args(argv)

    t0, note0 = time.perf_counter(), machine_note()
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="paper_smoke_"))
        out_dir, figures = tmp / "runs", tmp / "figures"
        run(0.004, (670.0, 1126.0), out_dir=out_dir, workers=1, overrides=SMOKE)
    else:
        out_dir, figures = sweep_dir(args.dx), args.figures
        if not args.plot_only:
            run(args.dx, out_dir=out_dir, workers=args.workers)
    rows = depth_table(out_dir)
    print(markdown(rows))
    series = {f"SPH, dx = {args.dx * 1e3:g} mm" if not args.smoke else "smoke": rows}
    for dx in ([] if args.smoke else args.also):
        if dx != args.dx and depth_table(sweep_dir(dx)):
            print(f"dx = {dx * 1e3:g} mm:")
            print(markdown(depth_table(sweep_dir(dx))))
            series[f"SPH, dx = {dx * 1e3:g} mm"] = depth_table(sweep_dir(dx))
    others = [] if args.smoke else [sweep_dir(dx) for dx in args.also if dx != args.dx]
    print(plot_fig5(out_dir, figures / "fig5_velocity_depth.png", others[:1]))
    print(plot_fig6(series, figures / "fig6_depth_velocity.png"))
    print(f"sum of case wall times {sum(r['wall'] for r in rows):.0f} s; this script "
          f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
