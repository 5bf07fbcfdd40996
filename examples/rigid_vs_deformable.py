"""Rigid against deformable projectile: when does the rigid assumption cost depth?

Question
    Song & Cai (2003) treat Forrestal's 4340 Rc 45 projectile as rigid, and the real rods came
    out of the grout undeformed up to 1126 m/s. Faster, a 4340 projectile blunts and erodes. Run
    the ``forrestal`` scene (grout, fc = 14 MPa) with the rigid, the linear-elastic and the
    elastoplastic body (Johnson-Cook, preset ``4340_rc45``, adiabatic heating, no erosion) at
    the paper's 371, 670 and 1126 m/s and at 1500, 2000 and 2500 m/s: how much does each body
    change the depth, how far does the nose blunt (nose-tip displacement relative to the centre
    of mass, ``projectile_blunting_m``), how large is the peak equivalent plastic strain
    (``projectile_max_plastic_strain``), is any mass eroded, and what does it cost? Above which
    striking velocity does the rigid assumption cost more than 5 % of depth (the elastoplastic
    depth against the rigid one, :func:`threshold`, computed from the runs)? The issue's check:
    at 1126 m/s the elastoplastic body must end ``stopped`` within 3 % of the rigid depth.

    Every case uses the same 3 mm projectile mesh (``projectile.mesh_size = 0.003``, the
    particle spacing; the rigid body uses only its surface), so the comparison isolates the
    body model; 3 mm particles (``target.dx``, wall particles in the projectile with the
    penalty backstop). Finer meshes do not survive the contact's loads at this spacing
    (measured at 670 m/s: a tip element of the 2 mm and of the 1 mm mesh inverts within
    120 us; docs/results.md).

Command
    ``.venv/bin/python examples/rigid_vs_deformable.py --workers 1 [--dx 0.003]
    [--velocities 371,670,1126,1500,2000,2500]``; ``--plot-only`` redraws the table and figures
    from the finished cases; ``--smoke``: 670 m/s at 4 mm, 50 us, the three models, in a
    temporary directory.

    One ``coupling.sweep.sweep`` per velocity, slowest first (so a stopped study has its cheap
    cases), over the three models into ``RUNS/rvd_dx<mm>/`` with the default runner (each case
    is ``penetrate run`` without frames: checkpoints, so an interrupted case resumes) and one
    numba thread per case; ``sweep.csv`` holds every case at the end. Finished cases are
    skipped. The deformed noses are read from each case's final ``checkpoint.npz`` (the body's
    nodes and plastic strain).

Cost measured: see docs/results.md ("Rigid against deformable").

Output files
    ``docs/figures/rigid_vs_deformable_depth.png`` (depth against velocity per model, and each
    deformable body's depth against the rigid one), ``rigid_vs_deformable_nose.png`` (blunting
    and peak plastic strain against velocity), ``rigid_vs_deformable_noses.png`` (the deformed
    elastoplastic noses of the fastest shots, coloured by plastic strain, on the undeformed
    outline); the table (Markdown) and the 5 % statement on stdout.

Units: SI inside (m, m/s, s, kg); the table prints mm, g and s.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (RUNS, SMOKE, case_summaries, machine_note, markdown_table,
                             reference_depth, save_figure, study_parser)

#: Striking velocities [m/s]: the paper's Forrestal shots and three faster ones.
VELOCITIES = (371.0, 670.0, 1126.0, 1500.0, 2000.0, 2500.0)
MODELS = ("rigid", "elastic", "elastoplastic")
DEFORMABLE = ("elastic", "elastoplastic")
#: The depth cost of the rigid assumption the study looks for [-].
LIMIT = 0.05
#: The issue's tolerance on the 1126 m/s elastoplastic depth against the rigid one [-].
CHECK_VELOCITY, CHECK_LIMIT = 1126.0, 0.03
#: Statuses whose depth is the end of the shot (end_time and unstable are not).
FINAL = ("stopped", "perforated", "rebounded")
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "projectile.mesh_size": 0.003, "projectile.steel": "4340_rc45"}
FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"
STYLE = {"rigid": ("k", "o", "-"), "elastic": ("C0", "s", "--"), "elastoplastic": ("C3", "^", "-")}


def sweep_dir(dx: float, root: Path = RUNS) -> Path:
    """``root/rvd_dx<mm>``: the sweep directory of spacing ``dx`` [m]."""
    return Path(root) / f"rvd_dx{dx * 1e3:g}"


def run(dx: float = 0.003, velocities: Sequence[float] = VELOCITIES, out_dir: Path | None = None,
        workers: int = 1, overrides: dict[str, Any] | None = None,
        models: Sequence[str] = MODELS) -> list[dict[str, Any]]:
    """Run (or pick up) every velocity [m/s] x model at ``dx`` [m], one sweep per velocity in
    increasing order; write the whole ``sweep.csv`` at the end and return its rows."""
    from coupling.sweep import CSV_NAME, sweep, write_csv

    out_dir = sweep_dir(dx) if out_dir is None else Path(out_dir)
    rows: list[dict[str, Any]] = []
    for v in sorted(velocities):
        rows += sweep("forrestal", [v], dxs=[dx], models=list(models), out_dir=out_dir,
                      workers=workers, overrides={**OVERRIDES, **(overrides or {})})
    write_csv(out_dir / CSV_NAME, rows)
    return rows


def _number(value: Any) -> float:
    """A summary field as a float (nan for None or a missing field)."""
    return float("nan") if value is None else float(value)


def table(out_dir: Path) -> list[dict[str, Any]]:
    """One row per finished case, ordered by velocity and model: depth [m], Forrestal's depth
    [m], depth against the rigid case of the same velocity (``vs_rigid``, nan without one or
    when either did not end in :data:`FINAL`), residual velocity [m/s] (perforated only), peak
    plastic strain [-], blunting [m], eroded mass [kg] (nan for bodies that have none), steps,
    wall time [s], status and the case name."""
    done = case_summaries(out_dir)
    rows = []
    for name, s in done.items():
        rows.append({
            "case": name, "velocity": float(s["impact_velocity_m_s"]), "dx": float(s["dx_m"]),
            "model": s["projectile_model"], "status": s["status"],
            "depth": float(s["penetration_depth_m"]), "reference": _number(s.get("reference_depth_m")),
            "residual": _number(s.get("residual_velocity_m_s")),
            "plastic_strain": _number(s.get("projectile_max_plastic_strain")),
            "blunting": _number(s.get("projectile_blunting_m")),
            "eroded_mass": _number(s.get("projectile_eroded_mass_kg")),
            "steps": int(s["n_steps"]), "wall": float(s["wall_time_s"]),
            "message": s.get("message", ""),
        })
    rigid = {r["velocity"]: r for r in rows if r["model"] == "rigid"}
    for r in rows:
        base = rigid.get(r["velocity"])
        ok = base is not None and base["status"] in FINAL and r["status"] in FINAL
        r["vs_rigid"] = r["depth"] / base["depth"] - 1.0 if ok else float("nan")
    order = {m: k for k, m in enumerate(MODELS)}
    return sorted(rows, key=lambda r: (r["velocity"], order.get(r["model"], 99)))


def threshold(rows: Sequence[dict[str, Any]], model: str = "elastoplastic",
              limit: float = LIMIT) -> dict[str, Any]:
    """Above which striking velocity does ``model`` change the depth by more than ``limit``
    against the rigid body?

    Uses the velocities where both cases ended in :data:`FINAL`, in increasing order. Returns
    ``{"velocity": v}`` the slowest velocity from which every faster one is beyond the limit
    (None when the fastest is within it), ``"crossing"``: where ``|vs_rigid|`` reaches the limit
    by linear interpolation between v and the velocity before it (None when v is the slowest or
    there is no v), ``"within"``: the velocities within the limit, ``"beyond"``: those beyond,
    and ``"used"``: ``[(velocity, vs_rigid)]`` [m/s, -]."""
    used = sorted((r["velocity"], r["vs_rigid"]) for r in rows
                  if r["model"] == model and math.isfinite(r["vs_rigid"]))
    out: dict[str, Any] = {"model": model, "limit": limit, "used": used, "velocity": None,
                           "crossing": None,
                           "within": [v for v, e in used if abs(e) <= limit],
                           "beyond": [v for v, e in used if abs(e) > limit]}
    k = len(used)
    while k > 0 and abs(used[k - 1][1]) > limit:
        k -= 1
    if k == len(used):
        return out
    out["velocity"] = used[k][0]
    if k > 0:
        (v0, e0), (v1, e1) = used[k - 1], used[k]
        a0, a1 = abs(e0), abs(e1)
        out["crossing"] = v0 + (limit - a0) / (a1 - a0) * (v1 - v0)
    return out


def threshold_sentence(th: dict[str, Any]) -> str:
    """:func:`threshold`'s answer in one sentence (velocities in m/s, changes in %)."""
    pct = 100 * th["limit"]
    used = ", ".join(f"{v:.0f}: {100 * e:+.1f} %" for v, e in th["used"])
    if not th["used"]:
        return f"No velocity has a finished rigid and {th['model']} pair: no threshold yet."
    if th["velocity"] is None:
        return (f"The {th['model']} depth stays within {pct:g} % of the rigid one at every "
                f"velocity run ({used}): the rigid assumption does not cost {pct:g} % of depth "
                f"up to {th['used'][-1][0]:.0f} m/s.")
    where = (f"between {max(th['within']):.0f} and {th['velocity']:.0f} m/s (linear "
             f"interpolation: {th['crossing']:.0f} m/s)" if th["crossing"] is not None
             else f"already at the slowest velocity run, {th['velocity']:.0f} m/s")
    return (f"The rigid assumption costs more than {pct:g} % of depth (the {th['model']} body "
            f"against the rigid one) from {th['velocity']:.0f} m/s on: the change crosses "
            f"{pct:g} % {where} ({used}).")


def check_sentence(rows: Sequence[dict[str, Any]], velocity: float = CHECK_VELOCITY,
                   limit: float = CHECK_LIMIT) -> str:
    """The issue's check at ``velocity`` [m/s]: the elastoplastic case's status, peak plastic
    strain and depth against the rigid one (goal: ``stopped``, within ``limit``)."""
    by = {r["model"]: r for r in rows if r["velocity"] == velocity}
    if "elastoplastic" not in by or "rigid" not in by:
        return f"{velocity:.0f} m/s: the rigid and elastoplastic cases are not both finished."
    e, r = by["elastoplastic"], by["rigid"]
    diff = e["depth"] / r["depth"] - 1.0
    ok = e["status"] == "stopped" and abs(diff) <= limit
    return (f"{velocity:.0f} m/s: elastoplastic {e['status']}, depth {e['depth'] * 1e3:.1f} mm "
            f"against rigid {r['depth'] * 1e3:.1f} mm ({r['status']}): {100 * diff:+.2f} % "
            f"(goal: stopped, within {100 * limit:g} %: {'met' if ok else 'NOT met'}); peak "
            f"plastic strain {e['plastic_strain']:.2f}, blunting {e['blunting'] * 1e3:.2f} mm.")


def _cell(value: float, fmt: str, scale: float = 1.0) -> str:
    return format(value * scale, fmt) if math.isfinite(value) else "-"


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The per-case table as Markdown (mm, %, g, s)."""
    columns = [("v0 [m/s]", "r"), ("model", "l"), ("status", "l"), ("depth [mm]", "r"),
               ("vs rigid", "r"), ("vs Forrestal", "r"), ("residual [m/s]", "r"),
               ("peak eps_p", "r"), ("blunting [mm]", "r"), ("eroded [g]", "r"),
               ("steps", "r"), ("wall [s]", "r")]
    return markdown_table(columns, ([
        f"{r['velocity']:.0f}", r["model"], r["status"], f"{r['depth'] * 1e3:.1f}",
        "" if r["model"] == "rigid" else _cell(r["vs_rigid"], "+.1f", 100) + (
            " %" if math.isfinite(r["vs_rigid"]) else ""),
        _cell(r["depth"] / r["reference"] - 1.0, "+.1f", 100) + " %",
        _cell(r["residual"], ".0f"), _cell(r["plastic_strain"], ".2f"),
        _cell(r["blunting"], ".2f", 1e3), _cell(r["eroded_mass"], ".2f", 1e3),
        str(r["steps"]), f"{r['wall']:.0f}"] for r in rows))


# --------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_depth(out_dir: Path, rows: Sequence[dict[str, Any]], png: Path) -> Path:
    """Depth against striking velocity per model (open markers: the run did not end in
    :data:`FINAL`) with Forrestal's depth, and each deformable body's depth against the rigid
    one [%] with the +-5 % band."""
    from coupling.scene import load_scene

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    if rows:
        scene = load_scene(Path(out_dir) / rows[0]["case"] / "scene.toml")
        v = np.linspace(min(r["velocity"] for r in rows), max(r["velocity"] for r in rows), 100)
        axes[0].plot(v, np.asarray(reference_depth(scene, v)) * 1e3, color="0.6", lw=1,
                     label="Forrestal's equation (rigid)")
    for model in MODELS:
        colour, marker, ls = STYLE[model]
        mine = [r for r in rows if r["model"] == model]
        if not mine:
            continue
        vs = [r["velocity"] for r in mine]
        axes[0].plot(vs, [r["depth"] * 1e3 for r in mine], ls, color=colour, lw=1, label=model)
        for r in mine:
            axes[0].plot(r["velocity"], r["depth"] * 1e3, marker, color=colour,
                         mfc=colour if r["status"] in FINAL else "none")
        if model in DEFORMABLE:
            pairs = [(r["velocity"], 100 * r["vs_rigid"]) for r in mine
                     if math.isfinite(r["vs_rigid"])]
            if pairs:
                axes[1].plot(*zip(*pairs), ls, marker=marker, color=colour, label=model)
    axes[1].axhspan(-100 * LIMIT, 100 * LIMIT, color="0.9", label=f"+-{100 * LIMIT:g} %")
    axes[1].axhline(0.0, color="k", lw=0.8)
    axes[0].set(xlabel="striking velocity [m/s]", ylabel="depth [mm]",
                title="depth (open: did not stop)")
    axes[1].set(xlabel="striking velocity [m/s]", ylabel="depth against the rigid body [%]",
                title="the cost of the rigid assumption")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    dx = rows[0]["dx"] * 1e3 if rows else float("nan")
    fig.suptitle(f"Rigid against deformable projectile, grout (forrestal scene), dx = {dx:g} mm, "
                 "mesh 3 mm")
    return save_figure(fig, png, dpi=110)


def plot_nose(rows: Sequence[dict[str, Any]], png: Path) -> Path:
    """Blunting [mm] and peak equivalent plastic strain against velocity (elastoplastic)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    mine = [r for r in rows if r["model"] == "elastoplastic"]
    colour, marker, ls = STYLE["elastoplastic"]
    for ax, key, scale, label in ((axes[0], "blunting", 1e3, "blunting [mm]"),
                                  (axes[1], "plastic_strain", 1.0, "peak equivalent plastic strain")):
        if mine:
            ax.plot([r["velocity"] for r in mine], [r[key] * scale for r in mine], ls,
                    color=colour, lw=1)
            for r in mine:
                ax.plot(r["velocity"], r[key] * scale, marker, color=colour,
                        mfc=colour if r["status"] in FINAL else "none")
        ax.set(xlabel="striking velocity [m/s]", ylabel=label)
        ax.grid(alpha=0.3)
    axes[0].axhline(0.0, color="k", lw=0.8)
    axes[0].set_title("nose tip against the centre of mass (> 0: pushed back)", fontsize=9)
    axes[1].set_title("largest over the quadrature points, end of the run", fontsize=9)
    fig.suptitle("Elastoplastic 4340 Rc 45 projectile (open markers: the run did not stop)")
    return save_figure(fig, png, dpi=110)


def final_body(case_dir: Path):
    """The case's body at its final checkpoint (``checkpoint.npz``), or None without one: the
    :class:`fem.Body` of its ``scene.toml`` with the checkpoint's body state."""
    from coupling.output import _unflatten
    from coupling.scene import load_scene
    from coupling.simulation import Simulation

    case_dir = Path(case_dir)
    path = case_dir / "checkpoint.npz"
    if not path.is_file():
        return None
    with np.load(path, allow_pickle=False) as data:
        state = _unflatten({k: data[k] for k in data.files if k.startswith("body/")})
    body = Simulation._build_body(load_scene(case_dir / "scene.toml"))
    body.set_state(state["body"])
    return body


def plot_noses(out_dir: Path, rows: Sequence[dict[str, Any]], png: Path, n: int = 3,
               window: float = 0.04) -> Path | None:
    """The deformed elastoplastic noses of the ``n`` fastest cases with a final checkpoint: the
    mesh coloured by plastic strain (0..2), mirrored about the axis, shifted so that its centre
    of mass sits where the undeformed body's does (dashed), the front ``window`` [m]."""
    from fem import make_body

    cases = [r for r in rows if r["model"] == "elastoplastic"
             and (Path(out_dir) / r["case"] / "checkpoint.npz").is_file()][-n:]
    if not cases:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(cases), figsize=(max(5.0, 3.6 * len(cases)), 5.4), squeeze=False,
                             layout="constrained")
    image = None
    for ax, r in zip(axes[0], cases):
        body = final_body(Path(out_dir) / r["case"])
        ref = make_body("rigid", body.mesh, mass=body.total_mass)
        ref.place(z_tip=0.0, velocity=0.0)
        z0 = ref.centre_of_mass()[0][1]
        x = body.x.copy()
        x[:, 1] += z0 - body.centre_of_mass()[0][1]
        eps = body.fields()["plastic_strain"]
        live = body.active.astype(bool)
        tri = body.mesh.t[:3, live].T
        for sign in (1.0, -1.0):
            image = ax.tripcolor(sign * x[:, 0] * 1e3, x[:, 1] * 1e3, tri, facecolors=eps[live],
                                 cmap="viridis", vmin=0.0, vmax=2.0, edgecolors="face", lw=0.1)
            s = ref.surface()
            for a, b in s.segments:
                ax.plot(sign * s.x[[a, b], 0] * 1e3, s.x[[a, b], 1] * 1e3, color="w", lw=0.8,
                        ls="--")
        ax.set_aspect("equal")
        ax.set_ylim(-window * 1e3, 0.15 * window * 1e3 + max(0.0, x[:, 1].max() * 1e3))
        ax.set_facecolor("0.85")
        ax.set_title(f"{r['velocity']:.0f} m/s, {r['status']}\nblunting "
                     f"{r['blunting'] * 1e3:.2f} mm, peak eps_p {r['plastic_strain']:.2f}",
                     fontsize=9)
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("z [mm] (tip of the undeformed nose at 0)")
    fig.colorbar(image, ax=axes[0].tolist(), label="equivalent plastic strain (element mean)",
                 extend="max")
    fig.suptitle("Elastoplastic noses at the end (dashed: undeformed)", fontsize=10)
    return save_figure(fig, png, dpi=120)


def main(argv: list[str] | None = None) -> int:
    parser = study_parser(__doc__)
    parser.set_defaults(workers=1)
    parser.add_argument("--dx", type=float, default=0.003)
    parser.add_argument("--velocities", default=",".join(f"{v:g}" for v in VELOCITIES),
                        help="striking velocities [m/s], comma-separated")
    parser.add_argument("--figures", type=Path, default=FIGURES)
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="rvd_smoke_"))
        out_dir, figures = tmp / "runs", tmp / "figures"
        run(0.004, (670.0,), out_dir=out_dir, workers=1, overrides=SMOKE)
    else:
        out_dir, figures = sweep_dir(args.dx), args.figures
        if not args.plot_only:
            run(args.dx, [float(v) for v in args.velocities.split(",")], out_dir=out_dir,
                workers=args.workers)
    rows = table(out_dir)
    print(markdown(rows))
    print()
    print(threshold_sentence(threshold(rows)))
    print(threshold_sentence(threshold(rows, model="elastic")))
    print(check_sentence(rows))
    suffix = "" if abs(args.dx - 0.003) < 1e-9 or args.smoke else f"_dx{args.dx * 1e3:g}"
    print(plot_depth(out_dir, rows, figures / f"rigid_vs_deformable_depth{suffix}.png"))
    print(plot_nose(rows, figures / f"rigid_vs_deformable_nose{suffix}.png"))
    print(plot_noses(out_dir, rows, figures / f"rigid_vs_deformable_noses{suffix}.png"))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
