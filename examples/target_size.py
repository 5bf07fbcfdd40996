"""Does the auto-sized target bias the 371 m/s shot? The same shot in a bigger target.

Question
    At 2 mm the 371 m/s shot of ``examples/paper_sweep.py`` goes 40 % deeper than Forrestal's
    equation while the faster shots fall short, and its deceleration decays during the run
    instead of tending to the constant ``S fc A / m`` of the cavity-expansion model. The
    auto-sized target of that shot is small (``coupling.scene``: radius 8 d = 0.103 m, thickness
    1.6 P + 2 l_n = 0.248 m, fine core down to 1.3 P + l_n = 0.188 m, all from the *reference*
    depth P = 0.128 m), so a projectile that goes deeper than P runs out of fine core and comes
    close to the free rear face. This study runs the same shot in a target of radius 0.2 m,
    thickness 0.5 m and fine core 0.3 m deep (``target.radius``, ``target.thickness``,
    ``target.core_depth``), end time 2 ms, at 2 and 3 mm, and compares.

    ``--far-field``: what the far field does to the 670 m/s shot on the current numerics
    (:data:`FAR`): the automatic target of 23 Dec 2026 (radius P = 0.346 m, a fine core of
    2 d, graded in 4 levels; written out, :data:`OLD_AUTO`) against twice and four times the
    radius, a confined outer face, the uniform lattice, a uniform lattice to P inside a graded
    ring to 2 P, 2 or 3 lattice levels, levels 32 cells wide (``target.grading_band``), a fine
    core of 12 d, and the automatic target of 24 Dec 2026 that came out of it (radius 2 P,
    core 12 d: ``far_default``), at 2 mm (and some at 4 / 3 / 1.5 / 1 mm). It separates the
    free lateral face's reflected wave (the radius) from the grading's own error (the lattice
    inside a radius that no longer matters). The other studies of this script (``BIG``,
    ``WIDE``, ...) set only the sizes they name and take the rest from the current rules.

Command
    ``.venv/bin/python examples/target_size.py [--workers 2] [--wide2] [--wide15]``
    ``.venv/bin/python examples/target_size.py --far-field [--far-dx 0.002 0.003 ...]``
    (``--smoke``: 4 mm, 50 us, in a temporary directory).

Cost measured: see docs/results.md. ``--far-field``: 35 cases, 4.4 h of one core in all on
these machines (two to four runs side by side; the 1.5 mm uniform and fine-to-P cases 35 and
44 min, the 1.5 mm 12 d core 24 min), ``--far-dx 0.003 0.002`` 1.6 h.

Output files
    the table (Markdown) on stdout; with ``--far-field`` also ``docs/figures/far_field_670.png``
    (``--figures DIR``): the depth against the spacing per far-field variant, and the
    projectile's velocity in the radius-P targets minus that in the radius-2P ones against time
    at 2 mm, with the lateral echo's arrival time 2 P / c_p marked.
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

from coupling.scene import load_scene
from examples.common import (RUNS, SMOKE, history, machine_note, markdown_table, save_figure,
                             study_parser)
from examples.paper_sweep import depth_table

#: velocity [m/s] -> (the big target's overrides, its sweep directory name, spacings [m])
BIG = {
    371.0: ({"target.radius": 0.2, "target.thickness": 0.5, "target.core_depth": 0.3,
             "numerics.end_time": 2e-3}, "size_big", (0.002, 0.003)),
    670.0: ({"target.radius": 0.35, "target.thickness": 1.0, "target.core_depth": 0.55},
            "size_big670", (0.003, 0.002)),
    1126.0: ({"target.radius": 0.75, "target.thickness": 2.0, "target.core_depth": 1.0},
             "size_big1126", (0.003,)),
}
#: still bigger targets at 3 mm (is the big one big enough?): same layout as :data:`BIG`
HUGE = {
    371.0: ({"target.radius": 0.4, "target.thickness": 0.8, "target.core_depth": 0.3,
             "numerics.end_time": 2e-3}, "size_huge", (0.003,)),
    670.0: ({"target.radius": 0.7, "target.thickness": 1.5, "target.core_depth": 0.55},
            "size_huge670", (0.003,)),
}
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1}


#: 670 m/s at 3 mm with only the radius (WIDE) or only the thickness (THICK) of :data:`BIG`
WIDE = {670.0: ({"target.radius": 0.35}, "size_wide670", (0.003,))}
#: the five shots at 2 mm with twice the auto-sized radius (auto thickness and fine core):
#: ``examples/target_size.py --wide2`` (371 m/s: its big target of :data:`BIG`)
WIDE2 = {
    590.0: ({"target.radius": 0.28}, "size_wide2", (0.002,)),
    670.0: ({"target.radius": 0.35}, "size_wide2", (0.002,)),
    722.0: ({"target.radius": 0.39}, "size_wide2", (0.002,)),
    1126.0: ({"target.radius": 0.75}, "size_wide2", (0.002,)),
}
#: 670 and 722 m/s at 1.5 mm in the same wide targets (convergence in a converged-size target)
WIDE15 = {670.0: ({"target.radius": 0.35}, "size_wide15", (0.0015,)),
          722.0: ({"target.radius": 0.39}, "size_wide15", (0.0015,))}
THICK = {670.0: ({"target.thickness": 1.0}, "size_thick670", (0.003,))}

#: The automatic target of 23 Dec 2026 at 670 m/s, written out so that the far-field study keeps
#: its meaning under the current rules (``coupling.sizing``, since 24 Dec 2026: radius
#: max(30 d, 2 P), core 12 d): radius P (Forrestal's depth, 0.346 m), a fine core of radius
#: 2 d = 25.8 mm; with them the automatic levels are 4: the lattice of those runs to the bit.
_FORRESTAL = load_scene("forrestal")
P670 = _FORRESTAL.reference_depth(670.0)
OLD_CORE = 2.0 * _FORRESTAL.projectile.diameter
OLD_AUTO = {"target.radius": P670, "target.core_radius": OLD_CORE}

#: ``--far-field`` (670 m/s): variant -> (what it is, scene overrides, spacings [m]). "P"
#: below is the radius of the 23 Dec automatic target (Forrestal's depth, :data:`P670`);
#: every variant but ``far_default`` writes its lattice out (:data:`OLD_AUTO`), so it does not
#: move with the automatic rules.
FAR: dict[str, tuple[str, dict[str, Any], tuple[float, ...]]] = {
    "far_auto": ("auto of 23 Dec: radius P, 4 levels", OLD_AUTO,
                 (0.004, 0.003, 0.002, 0.0015, 0.001)),
    "far_r2": ("radius 2 P, 4 levels", {**OLD_AUTO, "target.radius": 0.7},
               (0.004, 0.003, 0.002, 0.0015, 0.001)),
    "far_r4": ("radius 4 P, 4 levels", {**OLD_AUTO, "target.radius": 1.4}, (0.002,)),
    "far_confined": ("radius P, confined outer face", {**OLD_AUTO, "target.outer": "confined"},
                     (0.002,)),
    "far_uniform": ("radius P, uniform", {**OLD_AUTO, "target.grading": 1},
                    (0.004, 0.003, 0.002, 0.0015)),
    "far_uniform_r2": ("uniform to P, 2 levels to 2 P",
                       {"target.radius": 0.7, "target.core_radius": 0.346},
                       (0.003, 0.002, 0.0015)),
    "far_g2": ("radius P, 2 levels", {**OLD_AUTO, "target.grading": 2}, (0.003, 0.002)),
    "far_g3": ("radius P, 3 levels", {**OLD_AUTO, "target.grading": 3}, (0.003, 0.002)),
    "far_r2_g2": ("radius 2 P, 2 levels",
                  {**OLD_AUTO, "target.radius": 0.7, "target.grading": 2}, (0.002,)),
    "far_r2_g3": ("radius 2 P, 3 levels",
                  {**OLD_AUTO, "target.radius": 0.7, "target.grading": 3}, (0.002,)),
    "far_r2_band32": ("radius 2 P, 4 levels of 32 cells",
                      {**OLD_AUTO, "target.radius": 0.7, "target.grading_band": 32},
                      (0.003, 0.002, 0.0015)),
    "far_r2_core12d": ("radius 2 P, core 12 d", {"target.radius": 0.7,
                                                 "target.core_radius": 0.155},
                       (0.003, 0.002, 0.0015)),
    "far_default": ("auto of 24 Dec: radius 2 P, core 12 d, 3 levels", {},
                    (0.004, 0.003, 0.002)),
}


def run_far(names: Sequence[str] = tuple(FAR), dxs: Sequence[float] | None = None,
            root: Path = RUNS, workers: int = 2, overrides: dict[str, Any] | None = None,
            dry: bool = False) -> dict[str, Path]:
    """The 670 m/s shot in each far-field variant of :data:`FAR` at its spacings (only those
    in ``dxs`` when given), one sweep directory ``root/<variant>`` each; returns them."""
    from coupling.sweep import sweep

    out = {}
    for name in names:
        _, extra, own = FAR[name]
        todo = [dx for dx in own if dxs is None or any(abs(dx - d) < 1e-12 for d in dxs)]
        out[name] = Path(root) / name
        if todo and not dry:
            sweep("forrestal", [670.0], dxs=todo, models=["rigid"], out_dir=out[name],
                  workers=workers, overrides={**OVERRIDES, **extra, **(overrides or {})})
    return out


def far_table(dirs: dict[str, Path]) -> list[dict[str, Any]]:
    """Rows (variant, what, dx, depth, change against the auto target at the same dx,
    particles, steps, wall) of the finished 670 m/s cases in ``dirs`` (:func:`run_far`)."""
    rows = []
    for name, d in dirs.items():
        if Path(d).is_dir():
            rows += [{**r, "variant": name, "what": FAR[name][0]} for r in depth_table(d)
                     if abs(r["velocity"] - 670.0) < 1e-6]
    auto = {round(r["dx"], 6): r["depth"] for r in rows if r["variant"] == "far_auto"}
    for r in rows:
        base = auto.get(round(r["dx"], 6))
        r["change"] = None if base is None else r["depth"] / base - 1.0
    return sorted(rows, key=lambda r: (-r["dx"], list(FAR).index(r["variant"])))


#: P-wave speed of Song & Cai's concrete at rest, sqrt((K + 4 G / 3) / rho0) [m/s]
#: (K = 16 GPa, G = 14.86 GPa, rho0 = 2440 kg/m^3: tests/sph/helpers.py)
C_P = 3831.0
#: the echo panel's pairs: (label, variant at radius P, variant at radius 2 P)
ECHO_PAIRS = (("graded, 4 levels", "far_auto", "far_r2"),
              ("uniform to P", "far_uniform", "far_uniform_r2"),
              ("graded, confined face at P", "far_confined", "far_r2"))
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"


def _dress(ax, xlabel: str, ylabel: str, title: str) -> None:
    """Axis labels, a small title, a light grid and a small legend on one panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def far_figure(rows, dirs: dict[str, Path], png: Path, echo_dx: float = 0.002,
               radius: float = P670, max_dx: float = 0.003) -> Path:
    """Two panels: the depth [mm] against dx [mm] <= ``max_dx`` [m] of every variant with two or
    more such spacings (targets wider than ``radius`` [m], by the runs' own radius, dashed;
    Forrestal's depth dotted), and v(radius P) - v(radius 2 P) [m/s] against time [us] for
    :data:`ECHO_PAIRS` at ``echo_dx`` [m], with 2 radius / :data:`C_P` marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    for name in FAR:                      # 4 mm (penalty contact, +30 %) would squash the rest
        sel = sorted((r for r in rows if r["variant"] == name and r["dx"] <= max_dx),
                     key=lambda r: r["dx"])
        if len(sel) >= 2:
            wide = sel[0]["radius"] > radius * (1.0 + 1e-9)
            ax.plot([r["dx"] * 1e3 for r in sel], [r["depth"] * 1e3 for r in sel],
                    "s--" if wide else "o-", label=FAR[name][0])
    if rows:
        ax.axhline(rows[0]["reference"] * 1e3, color="k", ls=":", lw=1, label="Forrestal")
    _dress(ax, "finest spacing dx [mm]", "final depth [mm]",
           f"670 m/s: depth against spacing (wall particles, dx <= {max_dx * 1e3:g} mm)")
    t = np.linspace(0.0, 8e-4, 401)
    for label, near, far in ECHO_PAIRS:
        case = f"v0670_dx{echo_dx:g}_rigid"
        a, b = Path(dirs.get(near, "")) / case, Path(dirs.get(far, "")) / case
        if (a / "history.csv").is_file() and (b / "history.csv").is_file():
            ha, hb = history(a), history(b)
            dv = (np.interp(t, ha["time_s"], ha["velocity_m_s"])
                  - np.interp(t, hb["time_s"], hb["velocity_m_s"]))
            bx.plot(t * 1e6, dv, label=label)
    bx.axvline(2.0 * radius / C_P * 1e6, color="k", ls="--", lw=1,
               label="2 P / c_p (the lateral echo back on the axis)")
    bx.axhline(0.0, color="k", lw=0.5)
    _dress(bx, "time [us]", "v(radius P) - v(radius 2 P) [m/s]",
           f"the projectile's velocity, radius P against 2 P, {echo_dx * 1e3:g} mm")
    fig.tight_layout()
    return save_figure(fig, png)


#: radial bins of :func:`damage_profile` [m] (the tunnel, 0-10 mm, to the free face)
DAMAGE_BINS = (0.0, 0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.18, 0.25, 0.35)


def damage_profile(case_dir: Path, z_range: tuple[float, float] = (0.08, 0.25),
                   bins: Sequence[float] = DAMAGE_BINS) -> np.ndarray:
    """Mass-weighted mean HJC damage D [-] of the target particles ``z_range`` [m] below the
    struck face, in each radial bin of ``bins`` [m], from the case's final ``checkpoint.npz``
    ((len(bins) - 1,); NaN for an empty bin)."""
    from coupling.output import read_checkpoint

    state, _ = read_checkpoint(Path(case_dir) / "checkpoint.npz")
    t = state["target"]
    r, z, m, dmg = t["p_x"][:, 0], t["p_x"][:, 1], t["p_m"], t["p_damage"]
    inside = (z >= z_range[0]) & (z < z_range[1])
    out = np.full(len(bins) - 1, np.nan)
    for k, (a, b) in enumerate(zip(bins[:-1], bins[1:])):
        sel = inside & (r >= a) & (r < b)
        if sel.any():
            out[k] = float(np.sum(m[sel] * dmg[sel]) / np.sum(m[sel]))
    return out


def damage_markdown(dirs: dict[str, Path], dxs: Sequence[float] = (0.003, 0.002)) -> str:
    """:func:`damage_profile` of every finished variant at ``dxs`` [m] as a Markdown table."""
    edges = [f"{1e3 * a:g}-{1e3 * b:g}" for a, b in zip(DAMAGE_BINS[:-1], DAMAGE_BINS[1:])]
    rows = []
    for dx in dxs:
        for name, d in dirs.items():
            case = Path(d) / f"v0670_dx{dx:g}_rigid"
            if (case / "checkpoint.npz").is_file() and (case / "summary.json").is_file():
                rows.append([f"{dx * 1e3:g}", FAR[name][0]]
                            + [f"{v:.2f}" for v in damage_profile(case)])
    columns = [("dx [mm]", "r"), ("target", "l")] + [(f"D, r {e} mm", "r") for e in edges]
    return markdown_table(columns, rows)


def far_markdown(rows) -> str:
    """The far-field table as Markdown (mm, %, s)."""
    columns = [("dx [mm]", "r"), ("target", "l"), ("particles", "r"), ("depth [mm]", "r"),
               ("against auto", "r"), ("error vs Forrestal", "r"), ("steps", "r"),
               ("wall [s]", "r")]
    return markdown_table(columns, ([f"{r['dx'] * 1e3:g}", r["what"], f"{r['particles']}",
                                     f"{r['depth'] * 1e3:.1f}",
                                     "" if r["change"] is None else f"{100 * r['change']:+.1f} %",
                                     f"{100 * r['error']:+.1f} %", f"{r['steps']}",
                                     f"{r['wall']:.0f}"] for r in rows))


def run(velocity: float = 371.0, dxs: Sequence[float] | None = None, root: Path = RUNS,
        workers: int = 2, overrides: dict[str, Any] | None = None, sizes: dict = BIG,
        dry: bool = False) -> Path:
    """The shot at ``velocity`` in its big target (``sizes``: :data:`BIG` or :data:`HUGE`) at
    each spacing (default: the ones listed there); returns the sweep directory."""
    from coupling.sweep import sweep

    big, name, default_dxs = sizes[float(velocity)]
    out = Path(root) / name
    if dry:                                   # --plot-only: the directory, nothing run
        return out
    sweep("forrestal", [velocity], dxs=list(dxs or default_dxs), models=["rigid"], out_dir=out,
          workers=workers, overrides={**OVERRIDES, **big, **(overrides or {})})
    return out


def table(auto_dirs: Sequence[Path], big_dir: Path, velocity: float = 371.0,
          huge_dir: Path | None = None) -> list[dict[str, Any]]:
    """Rows (target, dx, depth, error, status, particles, wall, radius, thickness) for the runs at
    ``velocity`` in the auto-sized sweep dirs, the big-target one and the huge one (if given)."""
    from coupling.scene import load_scene

    rows = []
    seen = set()
    groups = [("auto", auto_dirs), ("big", [big_dir])] + ([("huge", [huge_dir])] if huge_dir else [])
    for label, dirs in groups:
        for d in dirs:
            for r in depth_table(d):
                if abs(r["velocity"] - velocity) < 1e-6 and (label, r["dx"]) not in seen:
                    seen.add((label, r["dx"]))
                    t = load_scene(Path(d) / r["case"] / "scene.toml").target
                    rows.append({**r, "target": label, "radius": float(t.radius),
                                 "thickness": float(t.thickness), "core_depth": float(t.core_depth)})
    order = {"auto": 0, "big": 1, "huge": 2}
    return sorted(rows, key=lambda r: (order[r["target"]], -r["dx"]))


def markdown(rows) -> str:
    """The target-size table as Markdown (m, mm, %, s)."""
    columns = [("target", "l"), ("radius x thickness [m]", "l"), ("fine core depth [m]", "r"),
               ("dx [mm]", "r"), ("particles", "r"), ("depth [mm]", "r"),
               ("error vs Forrestal", "r"), ("status", "l"), ("wall [s]", "r")]
    return markdown_table(columns, ([f"{r['target']}", f"{r['radius']:.3f} x {r['thickness']:.3f}",
                                     f"{r['core_depth']:.3f}", f"{r['dx'] * 1e3:g}",
                                     f"{r['particles']}", f"{r['depth'] * 1e3:.1f}",
                                     f"{100 * r['error']:+.1f} %", f"{r['status']}",
                                     f"{r['wall']:.0f}"] for r in rows))


def main(argv: list[str] | None = None) -> int:
    from examples.paper_sweep import sweep_dir

    parser = study_parser(__doc__)
    parser.add_argument("--velocities", type=float, nargs="*", default=sorted(BIG))
    parser.add_argument("--wide2", action="store_true",
                        help="also the five shots at 2 mm with twice the auto radius (WIDE2)")
    parser.add_argument("--wide15", action="store_true",
                        help="also 670 and 722 m/s at 1.5 mm in those wide targets (WIDE15)")
    parser.add_argument("--far-field", action="store_true",
                        help="only the far-field study of the 670 m/s shot (FAR)")
    parser.add_argument("--far-dx", type=float, nargs="*", default=None,
                        help="the far-field study at these spacings only [m]")
    parser.add_argument("--figures", type=Path, default=FIGURES)
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.smoke:
        root = Path(tempfile.mkdtemp(prefix="size_smoke_"))
        big = run(371.0, (0.004,), root=root, workers=1, overrides=SMOKE)
        print(markdown(table([], big, 371.0)))
        far = run_far(("far_auto", "far_r2"), (0.004,), root=root, workers=1, overrides=SMOKE)
        rows = far_table(far)
        print(far_markdown(rows))
        print(damage_markdown(far, (0.004,)))
        print(far_figure(rows, far, root / "far_field_670.png", echo_dx=0.004, max_dx=0.004))
    elif args.far_field:
        far = run_far(dxs=args.far_dx, workers=args.workers, dry=args.plot_only)
        rows = far_table(far)
        print(far_markdown(rows))
        print("Mass-mean damage 80-250 mm below the struck face, by distance from the axis:")
        print(damage_markdown(far))
        print(far_figure(rows, far, args.figures / "far_field_670.png"))
    else:
        for v in args.velocities:
            big = run(v, workers=args.workers, dry=args.plot_only)
            huge = run(v, workers=args.workers, sizes=HUGE, dry=args.plot_only) if v in HUGE else None
            auto = [sweep_dir(0.002), sweep_dir(0.003), RUNS / "conv_graded"]
            print(f"{v:.0f} m/s:")
            print(markdown(table(auto, big, v, huge)))
            for label, sizes in (("wider only", WIDE), ("thicker only", THICK)):
                if v in sizes:
                    d = run(v, workers=args.workers, sizes=sizes, dry=args.plot_only)
                    print(f"{v:.0f} m/s, {label}:")
                    print(markdown([r for r in table([], d, v)]))
        for flag, sizes in ((args.wide2, WIDE2), (args.wide15, WIDE15)):
            if flag:
                rows = []
                for v in sorted(sizes):
                    d = run(v, workers=args.workers, sizes=sizes, dry=args.plot_only)
                    rows += table([], d, v)
                print(markdown(rows))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
