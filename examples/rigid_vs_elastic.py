"""Rigid against elastic projectile: depth, deceleration, peak stress and cost.

Question
    Song & Cai (2003) treat the projectile as rigid. Does an elastic steel projectile
    (axisymmetric linear-elastic FE, E = 200 GPa, nu = 0.3, ``projectile.mesh_size = 2 mm`` so
    that the FE time step stays near the SPH one) change the depth or the deceleration history
    of the same shots, how large does its von Mises stress get against the ~1.4 GPa yield of
    4340 steel (i.e. is the linear-elastic model itself valid, and would the real projectile
    yield), and what does it cost? Both models use the same 2 mm projectile mesh (the rigid body
    only uses its surface), so the comparison isolates the body model.

    The peak stress is tracked at every step by :func:`examples.common.run_tracked` (the largest
    element von Mises stress of ``body.fields()["von_mises"]``; also its 99th percentile over the
    elements and the largest value behind the nose, which leave out the one or two elements at
    the contact point).

Command
    ``.venv/bin/python examples/rigid_vs_elastic.py [--dx 0.003] [--workers 2]``;
    ``... --dx 0.004 --damping 5e-8``: the elastic body with stiffness-proportional damping
    (``projectile.damping``) against the undamped one, 670 and 1126 m/s;
    (``--smoke``: 670 m/s at 4 mm, 50 us, both models, in a temporary directory).

    A ``coupling.sweep.sweep`` over 371, 670 and 1126 m/s x rigid, elastic into
    ``RUNS/rve_dx<mm>/`` with ``runner=run_tracked`` and one numba thread per case.
    Finished cases are skipped.

Cost measured: see docs/results.md.

Output files
    ``docs/figures/rigid_vs_elastic.png`` and the table (Markdown) on stdout.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (RUNS, SMOKE, case_summaries, history, machine_note, markdown_table,
                             reference_depth, save_figure, study_parser)

VELOCITIES = (371.0, 670.0, 1126.0)
#: Yield stress of the Forrestal projectiles' 4340 steel (Rc 45), about [Pa].
YIELD_4340 = 1.4e9
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "projectile.mesh_size": 0.002}
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def sweep_dir(dx: float, root: Path = RUNS) -> Path:
    return Path(root) / f"rve_dx{dx * 1e3:g}"


def run(dx: float = 0.003, velocities: Sequence[float] = VELOCITIES, out_dir: Path | None = None,
        workers: int = 2, overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Run (or pick up) every velocity x (rigid, elastic) at ``dx`` [m]; return the rows."""
    from coupling.sweep import sweep

    from examples.common import run_tracked

    out_dir = sweep_dir(dx) if out_dir is None else Path(out_dir)
    return sweep("forrestal", list(velocities), dxs=[dx], models=["rigid", "elastic"],
                 out_dir=out_dir, workers=workers, runner=run_tracked,
                 overrides={**OVERRIDES, **(overrides or {})})


def table(out_dir: Path) -> list[dict[str, Any]]:
    """One row per velocity that has both models finished: depths [m], error of each against
    Forrestal, elastic / rigid depth, peak stresses [Pa] and their ratio to
    :data:`YIELD_4340`, wall times [s] and their ratio, steps."""
    from coupling.scene import load_scene

    done = case_summaries(out_dir)
    by_v: dict[float, dict[str, Any]] = {}
    for name, s in done.items():
        by_v.setdefault(float(s["impact_velocity_m_s"]), {})[s["projectile_model"]] = (name, s)
    rows = []
    for v in sorted(by_v):
        pair = by_v[v]
        if "rigid" not in pair or "elastic" not in pair:
            continue
        (nr, r), (ne, e) = pair["rigid"], pair["elastic"]
        ref = float(reference_depth(load_scene(Path(out_dir) / nr / "scene.toml"), v))
        rows.append({
            "velocity": v, "dx": float(r["dx_m"]), "reference": ref,
            "rigid_case": nr, "elastic_case": ne,
            "rigid_depth": float(r["penetration_depth_m"]), "elastic_depth": float(e["penetration_depth_m"]),
            "rigid_error": float(r["penetration_depth_m"]) / ref - 1.0,
            "elastic_error": float(e["penetration_depth_m"]) / ref - 1.0,
            "depth_ratio": float(e["penetration_depth_m"]) / float(r["penetration_depth_m"]),
            "peak": float(e["peak_von_mises_pa"]), "peak_p99": float(e["peak_p99_von_mises_pa"]),
            "peak_shank": float(e["peak_shank_von_mises_pa"]),
            "peak_time": float(e["peak_time_s"]), "peak_z_from_tip": float(e["peak_z_from_tip_m"]),
            "rigid_wall": float(r["wall_time_s"]), "elastic_wall": float(e["wall_time_s"]),
            "wall_ratio": float(e["wall_time_s"]) / float(r["wall_time_s"]),
            "rigid_steps": int(r["n_steps"]), "elastic_steps": int(e["n_steps"]),
            "track_overhead": float(e.get("track_overhead_s", 0.0)),
            "rigid_status": r["status"], "elastic_status": e["status"],
        })
    return rows


def run_damped(dx: float = 0.004, damping: float = 5e-8, velocities: Sequence[float] = (670.0, 1126.0),
               root: Path = RUNS, workers: int = 2) -> Path:
    """The elastic projectile with stiffness-proportional damping ``damping`` [s]
    (``projectile.damping``, ``f = -K (u + beta v)``) at ``dx``, and the undamped rigid/elastic
    pairs at the same velocities; returns the damped sweep directory
    ``root/rve_dx<mm>_damp<beta>``."""
    from coupling.sweep import sweep

    from examples.common import run_tracked

    run(dx, velocities, out_dir=sweep_dir(dx, root), workers=workers)
    out = Path(root) / f"rve_dx{dx * 1e3:g}_damp{damping:g}"
    sweep("forrestal", list(velocities), dxs=[dx], models=["elastic"], out_dir=out,
          workers=workers, runner=run_tracked,
          overrides={**OVERRIDES, "projectile.damping": damping})
    return out


def damping_table(undamped_dir: Path, damped_dir: Path) -> list[dict[str, Any]]:
    """Elastic cases with and without damping, by velocity: depth [m], peak, 99th percentile and
    behind-nose von Mises [Pa], steps, wall [s]."""
    rows = []
    for label, d in (("0", undamped_dir), ("damped", damped_dir)):
        for name, s in case_summaries(d).items():
            if s["projectile_model"] != "elastic":
                continue
            damping = "0"
            if label == "damped":
                from coupling.scene import load_scene
                damping = f"{load_scene(Path(d) / name / 'scene.toml').projectile.damping:g}"
            rows.append({"velocity": float(s["impact_velocity_m_s"]), "damping": damping,
                         "depth": float(s["penetration_depth_m"]), "peak": float(s["peak_von_mises_pa"]),
                         "peak_p99": float(s["peak_p99_von_mises_pa"]),
                         "peak_shank": float(s["peak_shank_von_mises_pa"]),
                         "steps": int(s["n_steps"]), "wall": float(s["wall_time_s"])})
    return sorted(rows, key=lambda r: (r["velocity"], r["damping"] != "0"))


def damping_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The damped/undamped table as Markdown (mm, GPa, s)."""
    columns = [(title, "r") for title in ("v0 [m/s]", "damping beta [s]", "depth [mm]",
                                          "peak von Mises [GPa]", "99th pct [GPa]",
                                          "behind nose [GPa]", "steps", "wall [s]")]
    return markdown_table(columns, ([f"{r['velocity']:.0f}", f"{r['damping']}",
                                     f"{r['depth'] * 1e3:.1f}", f"{r['peak'] / 1e9:.2f}",
                                     f"{r['peak_p99'] / 1e9:.2f}", f"{r['peak_shank'] / 1e9:.2f}",
                                     f"{r['steps']}", f"{r['wall']:.0f}"] for r in rows))


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The rigid/elastic table as Markdown (mm, %, GPa, us, s)."""
    columns = [(title, "r") for title in (
        "v0 [m/s]", "dx [mm]", "rigid depth [mm] (err)", "elastic depth [mm] (err)",
        "elastic / rigid", "peak von Mises [GPa] (at, behind tip)", "99th pct [GPa]",
        "behind nose [GPa]", "peak / 1.4 GPa", "steps r / e", "wall r / e [s]", "wall ratio")]
    return markdown_table(columns, ([
        f"{r['velocity']:.0f}", f"{r['dx'] * 1e3:g}",
        f"{r['rigid_depth'] * 1e3:.1f} ({100 * r['rigid_error']:+.1f} %)",
        f"{r['elastic_depth'] * 1e3:.1f} ({100 * r['elastic_error']:+.1f} %)",
        f"{r['depth_ratio']:.3f}",
        f"{r['peak'] / 1e9:.2f} ({r['peak_time'] * 1e6:.0f} us, "
        f"{r['peak_z_from_tip'] * 1e3:.1f} mm)",
        f"{r['peak_p99'] / 1e9:.2f}", f"{r['peak_shank'] / 1e9:.2f}",
        f"{r['peak'] / YIELD_4340:.1f}", f"{r['rigid_steps']} / {r['elastic_steps']}",
        f"{r['rigid_wall']:.0f} / {r['elastic_wall']:.0f}", f"{r['wall_ratio']:.2f}"]
        for r in rows))


def smooth(t: np.ndarray, y: np.ndarray, window: float) -> np.ndarray:
    """Moving average of ``y`` over ``window`` [s] of ``t`` (box, same length)."""
    if len(t) < 3:
        return y
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(window / dt)))
    kernel = np.ones(n) / n
    return np.convolve(y, kernel, mode="same")


def plot(out_dir: Path, rows: Sequence[dict[str, Any]], png: Path, window: float = 2e-5) -> Path:
    """Three panels: velocity against depth, deceleration against time (``window`` box
    average) and the largest element von Mises stress against time (elastic), rigid solid and
    elastic dashed, one colour per velocity."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), layout="constrained")
    for k, r in enumerate(rows):
        colour = f"C{k}"
        for model, style in (("rigid", "-"), ("elastic", "--")):
            h = history(Path(out_dir) / r[f"{model}_case"])
            label = f"{r['velocity']:.0f} m/s {model}"
            axes[0].plot(h["nose_depth_m"] * 1e3, h["velocity_m_s"], style, color=colour, label=label)
            axes[1].plot(h["time_s"] * 1e3, smooth(h["time_s"], h["deceleration_m_s2"], window) / 1e3,
                         style, color=colour, label=label)
            if model == "elastic":
                axes[2].plot(h["time_s"] * 1e3, h["von_mises_max_pa"] / 1e9, style, color=colour,
                             lw=0.8, label=f"{r['velocity']:.0f} m/s")
    axes[2].axhline(YIELD_4340 / 1e9, color="k", ls=":", label="4340 yield ~1.4 GPa")
    axes[0].set(xlabel="nose depth [mm]", ylabel="velocity [m/s]", title="velocity against depth")
    axes[1].set(xlabel="time [ms]", ylabel="deceleration [km/s$^2$]",
                title=f"contact force / mass ({window * 1e6:.0f} µs average)")
    axes[2].set(xlabel="time [ms]", ylabel="max element von Mises [GPa]",
                title="elastic projectile: peak stress")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    dx = rows[0]["dx"] * 1e3 if rows else float("nan")
    fig.suptitle(f"Rigid (solid) against elastic (dashed) projectile, dx = {dx:g} mm, mesh 2 mm")
    return save_figure(fig, png, dpi=110)


def main(argv: list[str] | None = None) -> int:
    parser = study_parser(__doc__)
    parser.add_argument("--dx", type=float, default=0.003)
    parser.add_argument("--figures", type=Path, default=FIGURES)
    parser.add_argument("--damping", type=float, default=None,
                        help="also run the elastic body with this stiffness damping [s] "
                             "(at --dx, 670 and 1126 m/s) and print the comparison")
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.damping is not None and not args.smoke:
        damped = (sweep_dir(args.dx).parent / f"rve_dx{args.dx * 1e3:g}_damp{args.damping:g}"
                  if args.plot_only else run_damped(args.dx, args.damping, workers=args.workers))
        print(damping_markdown(damping_table(sweep_dir(args.dx), damped)))
        print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
        return 0
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="rve_smoke_"))
        out_dir, figures = tmp / "runs", tmp / "figures"
        run(0.004, (670.0,), out_dir=out_dir, workers=1, overrides=SMOKE)
    else:
        out_dir, figures = sweep_dir(args.dx), args.figures
        if not args.plot_only:
            run(args.dx, out_dir=out_dir, workers=args.workers)
    rows = table(out_dir)
    print(markdown(rows))
    name = "rigid_vs_elastic.png" if abs(args.dx - 0.003) < 1e-9 or args.smoke else \
        f"rigid_vs_elastic_dx{args.dx * 1e3:g}.png"
    print(plot(out_dir, rows, figures / name))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
