"""Speed against accuracy: the 670 m/s shot at several particle spacings.

Question
    How does the final depth of the paper's 670 m/s shot (rigid projectile, the product's default
    numerics) change with the finest particle spacing dx, on the graded lattice (the default,
    ``target.grading = "auto"``) and on the uniform one (``target.grading = 1``: the whole
    section at dx, 0.692 m x 0.596 m since the automatic target of 24 Dec 2026, 0.346 m x
    0.596 m before), and what does each spacing cost? Per run: particles, steps,
    wall time, depth, the change against the finest run and the error against Forrestal's depth;
    the Richardson limit of the three finest graded runs when their increments shrink, and the
    time to answer (the cheapest run within 5 % of the converged depth: that limit, or the
    finest run when there is none). The figure is |error| against wall time, against
    Forrestal and against the converged depth (each with the Pareto front of the runs).

Command
    ``.venv/bin/python examples/convergence.py [--workers 2]``
    (``--smoke``: 4 and 5 mm, 50 us, a few seconds, in a temporary directory;
    ``--plot-only``: the table and figure from the finished cases, a lattice or sweep
    directory that does not exist left out).

    The 2 and 1.5 mm graded runs are the 670 m/s cases of ``examples/paper_sweep.py``
    (``RUNS/paper_dx2/``, ``paper_dx1.5/``, which also write frames; frame output is a
    small part of their wall time); the other spacings are sweeps into
    ``RUNS/conv_graded/`` and ``RUNS/conv_uniform/`` (``RUNS``: ``examples.common.RUNS``), one
    numba thread per case. Finished cases are skipped.

Cost measured: see docs/results.md.

Output files
    ``docs/figures/pareto_670.png`` and the table (Markdown) on stdout.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (RUNS, SMOKE, machine_note, markdown_table, save_figure,
                             study_parser)
from examples.paper_sweep import depth_table

#: Graded spacings of the study [m] (2 and 1.5 mm come from the paper sweeps).
GRADED_DX = (0.004, 0.003, 0.001)
#: Uniform spacings [m] (finer ones cost too much on two cores: 2 mm is ~26k particles).
UNIFORM_DX = (0.004, 0.003)
#: Below this fitted order the three-point Richardson limit is not quoted (it extrapolates far
#: beyond the data when the increments barely shrink).
MIN_ORDER = 0.5
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1}
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def run(graded: Sequence[float] = GRADED_DX, uniform: Sequence[float] = UNIFORM_DX,
        root: Path = RUNS, workers: int = 2, overrides: dict[str, Any] | None = None) -> None:
    """Run (or pick up) the 670 m/s cases: graded into ``root/conv_graded``, uniform into
    ``root/conv_uniform``."""
    from coupling.sweep import sweep

    extra = {**OVERRIDES, **(overrides or {})}
    if graded:
        sweep("forrestal", [670.0], dxs=list(graded), models=["rigid"],
              out_dir=Path(root) / "conv_graded", workers=workers, overrides=extra)
    if uniform:
        sweep("forrestal", [670.0], dxs=list(uniform), models=["rigid"],
              out_dir=Path(root) / "conv_uniform", workers=workers,
              overrides={**extra, "target.grading": 1})


def table(dirs: dict[str, Sequence[Path]], velocity: float = 670.0) -> list[dict[str, Any]]:
    """Rows for the runs at ``velocity`` in ``{lattice label: [sweep dirs]}``, finest graded
    first; each row of :func:`examples.paper_sweep.depth_table` plus ``lattice`` and ``change``
    (depth / depth of the finest graded run - 1)."""
    rows = []
    for lattice, paths in dirs.items():
        for d in paths:
            for r in depth_table(d):
                if abs(r["velocity"] - velocity) < 1e-6:
                    rows.append({**r, "lattice": lattice})
    order = {name: k for k, name in enumerate(dirs)}
    rows.sort(key=lambda r: (order[r["lattice"]], r["dx"]))
    graded = [r for r in rows if r["lattice"] == "graded"]
    finest = graded[0]["depth"] if graded else float("nan")
    for r in rows:
        r["change"] = r["depth"] / finest - 1.0
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The convergence table as Markdown (mm, %, s)."""
    columns = [("lattice", "l"), ("dx [mm]", "r"), ("particles", "r"), ("steps", "r"),
               ("wall [s]", "r"), ("depth [mm]", "r"), ("change vs finest", "r"),
               ("error vs Forrestal", "r")]
    return markdown_table(columns, ([r["lattice"], f"{r['dx'] * 1e3:g}", f"{r['particles']}",
                                     f"{r['steps']}", f"{r['wall']:.0f}",
                                     f"{r['depth'] * 1e3:.1f}", f"{100 * r['change']:+.1f} %",
                                     f"{100 * r['error']:+.1f} %"] for r in rows))


def richardson(h: Sequence[float], d: Sequence[float]) -> tuple[float, float]:
    """Order ``p`` and limit ``D0`` of ``D(h) = D0 - C h^p`` through three (spacing, depth) points
    (any order; h [m], d [m]): p solves ``(D_m - D_c)/(D_f - D_m) = (h_c^p - h_m^p)/(h_m^p - h_f^p)``
    by bisection on [0.1, 6]; returns ``(p, D0)``. Raises ValueError when the three depths are
    not monotonic in h (no such p)."""
    (hf, df), (hm, dm), (hc, dc) = sorted(zip(h, d))
    ratio = (dm - dc) / (df - dm) if df != dm else float("inf")

    def g(p: float) -> float:
        return (hc**p - hm**p) / (hm**p - hf**p) - ratio

    lo, hi = 0.1, 6.0
    if not ratio > 0:
        raise ValueError(f"depths {d} are not monotonic in the spacing: no convergence order")
    if not g(lo) * g(hi) < 0:
        raise ValueError(f"depths {d}: the increments do not shrink towards the fine end "
                         f"(ratio {ratio:.2f} of the coarse to the fine increment): no order "
                         f"in [{lo:g}, {hi:g}]")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    return p, df + (df - dm) * hf**p / (hm**p - hf**p)


def pareto(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The runs no other run beats in both wall time and |error| (sorted by wall time)."""
    front = [r for r in rows if not any(o["wall"] <= r["wall"] and abs(o["error"]) < abs(r["error"])
                                        or o["wall"] < r["wall"] and abs(o["error"]) <= abs(r["error"])
                                        for o in rows)]
    return sorted(front, key=lambda r: r["wall"])


def plot(rows: Sequence[dict[str, Any]], png: Path, reference: float,
         reference_label: str) -> Path:
    """Two panels against wall time [s] (log), labelled by dx, each with its Pareto front:
    |error against Forrestal| [%] and |depth / ``reference`` - 1| [%], ``reference`` [m] the
    converged depth (the Richardson limit, or the finest run when there is none, named by
    ``reference_label``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), layout="constrained")
    lattices = list(dict.fromkeys(r["lattice"] for r in rows))
    walls = [r["wall"] for r in rows]
    panels = (("error", "|depth error against Forrestal| [%]"),
              ("converged", f"|depth against {reference_label} - 1| [%]"))
    for ax, (key, ylabel) in zip(axes, panels):
        err = [{**r, "error": r["error"] if key == "error" else r["depth"] / reference - 1.0}
               for r in rows]
        for lattice, marker in zip(lattices, "osD^"):
            sel = [r for r in err if r["lattice"] == lattice]
            ax.plot([r["wall"] for r in sel], [100 * abs(r["error"]) for r in sel], marker,
                    ms=8, label=lattice if "lattice" in lattice or "target" in lattice
                    else f"{lattice} lattice")
            for r in sel:                                 # labels right, left at the far end
                right = r["wall"] >= max(walls) / 1.5
                ax.annotate(f"{r['dx'] * 1e3:g} mm", (r["wall"], 100 * abs(r["error"])),
                            textcoords="offset points", xytext=(-6 if right else 6, 4),
                            ha="right" if right else "left")
        front = pareto(err)
        ax.plot([r["wall"] for r in front], [100 * abs(r["error"]) for r in front], "k--",
                lw=1, label="Pareto front")
        if key == "error":
            ax.axhline(15.0, color="r", lw=0.8, ls=":", label="15 % acceptance")
            ax.axhline(10.0, color="g", lw=0.8, ls=":", label="10 % goal")
        else:
            ax.axhline(5.0, color="g", lw=0.8, ls=":", label="5 % (time to answer)")
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(FixedLocator([1, 3, 10, 30, 100, 300, 1000, 3000]))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("wall time, one thread [s]")
        ax.set_ylabel(ylabel)
        top = max(100 * abs(r["error"]) for r in err) if err else 1.0
        ax.set_ylim(0.0, 1.15 * top)                      # room for the dx labels
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    fig.suptitle("Accuracy against cost: 670 m/s, rigid projectile, auto target "
                 f"(coupling.sizing: radius 2 P, core 12 d); converged depth "
                 f"{reference * 1e3:.1f} mm ({reference_label})", fontsize=10)
    return save_figure(fig, png, dpi=120)


def main(argv: list[str] | None = None) -> int:
    from examples.paper_sweep import sweep_dir

    parser = study_parser(__doc__)
    parser.add_argument("--figures", type=Path, default=FIGURES)
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.smoke:
        root = Path(tempfile.mkdtemp(prefix="conv_smoke_"))
        run((0.004, 0.005), (0.005,), root=root, workers=1, overrides=SMOKE)
        dirs = {"graded": [root / "conv_graded"], "uniform": [root / "conv_uniform"]}
        figures = root / "figures"
    else:
        if not args.plot_only:
            run(workers=args.workers)
        dirs = {"graded": [RUNS / "conv_graded", sweep_dir(0.002), sweep_dir(0.0015)],
                "uniform": [RUNS / "conv_uniform"]}
        figures = args.figures
    dirs = {k: [d for d in v if Path(d).is_dir()] for k, v in dirs.items()}
    rows = table({k: v for k, v in dirs.items() if v})
    print(markdown(rows))
    graded = [r for r in rows if r["lattice"] == "graded"]
    if len(graded) >= 2:
        a, b = graded[0], graded[1]
        print(f"change between the two finest graded spacings ({b['dx'] * 1e3:g} -> "
              f"{a['dx'] * 1e3:g} mm): {100 * (a['depth'] / b['depth'] - 1):+.1f} %")
    reference = graded[0]["depth"]
    reference_label = f"the {graded[0]['dx'] * 1e3:g} mm run"
    if len(graded) >= 3:
        three = graded[:3]
        try:
            p, d0 = richardson([r["dx"] for r in three], [r["depth"] for r in three])
            spacings = ", ".join(f"{r['dx'] * 1e3:g}" for r in three)
            if p < MIN_ORDER:
                print(f"Richardson through {spacings} mm: order {p:.2f} < {MIN_ORDER}: the "
                      "increments do not shrink with dx (not in the asymptotic range), no limit "
                      "is quoted")
            else:
                print(f"Richardson through {spacings} mm: order {p:.2f}, limit {d0 * 1e3:.1f} mm "
                      f"({100 * (d0 / three[0]['reference'] - 1):+.1f} % against Forrestal)")
                reference, reference_label = d0, f"the Richardson limit (order {p:.2f})"
        except ValueError as exc:
            print(f"no Richardson estimate: {exc}")
    within = [r for r in rows if abs(r["depth"] / reference - 1.0) <= 0.05]
    if within:
        best = min(within, key=lambda r: r["wall"])
        print(f"time to answer (the cheapest run within 5 % of {reference_label}, "
              f"{reference * 1e3:.1f} mm): {best['lattice']} {best['dx'] * 1e3:g} mm, "
              f"{best['wall']:.0f} s ({100 * (best['depth'] / reference - 1):+.1f} %)")
    print(plot(rows, figures / "pareto_670.png", reference, reference_label))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
