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

    The same three bodies are also pushed into Forrestal's cavity-expansion stress alone
    (:func:`forrestal_load_run`: no particles, the smooth load whose integral is Forrestal's
    tunnel force), which separates what the body does under a smooth nose load from what the
    discrete particle contact does to it; the 5 % threshold is computed for both.

    Every case uses the same 3 mm projectile mesh (``projectile.mesh_size = 0.003``, the
    particle spacing; the rigid body uses only its surface), so the comparison isolates the
    body model; 3 mm particles (``target.dx``, wall particles in the projectile with the
    penalty backstop). Finer meshes did not survive the contact's loads at this spacing with
    the normal-only wall pair (measured at 670 m/s: a tip element of the 2 mm mesh inverted at
    a depth of 83 mm, one of the 1 mm mesh after 120 us; docs/results.md); not re-measured
    with the free-slip wall.

Command
    ``.venv/bin/python examples/rigid_vs_deformable.py --workers 1 [--dx 0.003]
    [--velocities 371,670,1126,1500,2000,2500]``; ``--plot-only`` redraws the table and figures
    from the finished cases; ``--smoke``: 670 m/s at 3 mm, 50 us, the three models, in a
    temporary directory. ``... --erosion 1.5 [--erosion-velocities 1500]``: the rigid and the
    eroding elastoplastic body (:func:`run_erosion`, the penalty contact alone) into
    ``RUNS/rvd_dx<mm>_erosion<strain>/``, its table only.

    One ``coupling.sweep.sweep`` per velocity, slowest first (so a stopped study has its cheap
    cases), over the three models into ``RUNS/rvd_dx<mm>/`` with the default runner (each case
    is ``penetrate run`` without frames: checkpoints, so an interrupted case resumes) and one
    numba thread per case; ``sweep.csv`` holds every case at the end. Finished cases are
    skipped. The deformed noses are read from each case's final ``checkpoint.npz`` (the body's
    nodes and plastic strain). Then the Forrestal-load runs, in this process (FE only, seconds
    each), into ``RUNS/rvd_dx<mm>/forrestal_load.json``.

Cost measured: see docs/results.md ("Rigid against deformable").

Output files
    ``docs/figures/rigid_vs_deformable_depth.png`` (depth against velocity per model, and each
    deformable body's depth against the rigid one), ``rigid_vs_deformable_nose.png`` (blunting
    and peak plastic strain against velocity), ``rigid_vs_deformable_noses.png`` (the deformed
    elastoplastic noses of the fastest shots, coloured by plastic strain, on the undeformed
    outline); the tables (Markdown: the SPH runs, the Forrestal-load runs), the 5 % statements
    and the 1126 m/s check on stdout.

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


def erosion_dir(dx: float, strain: float, root: Path = RUNS) -> Path:
    """``root/rvd_dx<mm>_erosion<strain>``: the sweep of :func:`run_erosion`."""
    return Path(root) / f"rvd_dx{dx * 1e3:g}_erosion{strain:g}"


def run_erosion(dx: float, strain: float, velocities: Sequence[float], workers: int = 1,
                out_dir: Path | None = None) -> list[dict[str, Any]]:
    """The elastoplastic body with element erosion at the equivalent plastic strain ``strain``
    [-] and the rigid body, both on the penalty contact alone (``numerics.wall = "penalty"``:
    the wall particles follow a fixed surface and do not support erosion), at ``velocities``
    [m/s] and ``dx`` [m]; same layout as :func:`run`. Returns the sweep rows."""
    out_dir = erosion_dir(dx, strain) if out_dir is None else Path(out_dir)
    return run(dx, velocities, out_dir=out_dir, workers=workers,
               models=("rigid", "elastoplastic"),
               overrides={"projectile.erosion_strain": strain, "numerics.wall": "penalty"})


def _number(value: Any) -> float:
    """A summary field as a float (nan for None or a missing field)."""
    return float("nan") if value is None else float(value)


def table(out_dir: Path) -> list[dict[str, Any]]:
    """One row per finished case, ordered by velocity and model: depth [m], Forrestal's depth
    [m], depth against the rigid case of the same velocity (``vs_rigid``, nan without one or
    when either did not end in :data:`FINAL`), residual velocity [m/s] (perforated only), peak
    plastic strain [-], blunting [m], eroded mass [kg] (nan for bodies that have none), the
    nose factor N* of the final surface (:func:`nose_factor`, from the final checkpoint; nan
    without one), steps, wall time [s], status and the case name."""
    done = case_summaries(out_dir)
    rows = []
    for name, s in done.items():
        rows.append({
            "case": name, "velocity": float(s["impact_velocity_m_s"]), "dx": float(s["dx_m"]),
            "model": s["projectile_model"], "status": s["status"],
            "depth": float(s["penetration_depth_m"]),
            "reference": _number(s.get("reference_depth_m")),
            "residual": _number(s.get("residual_velocity_m_s")),
            "plastic_strain": _number(s.get("projectile_max_plastic_strain")),
            "blunting": _number(s.get("projectile_blunting_m")),
            "eroded_mass": _number(s.get("projectile_eroded_mass_kg")),
            "steps": int(s["n_steps"]), "wall": float(s["wall_time_s"]),
            "message": s.get("message", ""),
            "nose_factor": _final_nose_factor(Path(out_dir) / name),
        })
    return _against_rigid(rows)


def _final_nose_factor(case_dir: Path) -> float:
    """:func:`nose_factor` of the case's body at its final checkpoint (nan without one)."""
    from coupling.scene import load_scene

    body = final_body(case_dir)
    if body is None:
        return float("nan")
    return nose_factor(body.surface(), load_scene(case_dir / "scene.toml").projectile.diameter)


def _against_rigid(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Set each row's ``vs_rigid`` (depth against the rigid row of the same velocity - 1, nan
    without one or when either did not end in :data:`FINAL`); rows sorted by velocity, model."""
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
               ("peak eps_p", "r"), ("blunting [mm]", "r"), ("nose N*", "r"),
               ("eroded [g]", "r"), ("steps", "r"), ("wall [s]", "r")]
    return markdown_table(columns, ([
        f"{r['velocity']:.0f}", r["model"], r["status"], f"{r['depth'] * 1e3:.1f}",
        "" if r["model"] == "rigid" else _cell(r["vs_rigid"], "+.1f", 100) + (
            " %" if math.isfinite(r["vs_rigid"]) else ""),
        _cell(r["depth"] / r["reference"] - 1.0, "+.1f", 100) + " %",
        _cell(r["residual"], ".0f"), _cell(r["plastic_strain"], ".2f"),
        _cell(r["blunting"], ".2f", 1e3), _cell(r.get("nose_factor", float("nan")), ".3f"),
        _cell(r["eroded_mass"], ".2f", 1e3), str(r["steps"]), f"{r['wall']:.0f}"]
        for r in rows))


# --------------------------------------------------------------------------------------------
# the same bodies under Forrestal's smooth nose load (no particles)
# --------------------------------------------------------------------------------------------

#: The step of the Forrestal-load runs [s] (the body's own stable step when smaller), the same
#: for every body model.
LOAD_DT = 1e-7
LOAD_FILE = "forrestal_load.json"


def forrestal_load_forces(surf, sfc: float, rho: float) -> np.ndarray:
    """Ring-total forces (n_surface, 2) [N] of Forrestal's normal stress
    ``sigma_n = sfc + rho v_n^2`` (``sfc = S fc`` [Pa], ``rho`` [kg/m^3]) on the segments of the
    body's surface ``surf`` (``fem.Surface``) that lie inside the target (midpoint ``z > 0``) and
    move into it (``v_n > 0`` [m/s], the mean velocity of the end nodes along the outward
    normal): ``sigma_n 2 pi r L`` along ``-n``, half to each end node."""
    a, b = surf.segments[:, 0], surf.segments[:, 1]
    n = surf.normals
    vn = np.einsum("ij,ij->i", 0.5 * (surf.v[a] + surf.v[b]), n)
    inside = surf.x[a, 1] + surf.x[b, 1] > 0.0
    ring = np.pi * (surf.x[a, 0] + surf.x[b, 0]) * np.hypot(*(surf.x[b] - surf.x[a]).T)
    sigma = np.where(inside & (vn > 0.0), sfc + rho * vn**2, 0.0)
    half = -0.5 * (sigma * ring)[:, None] * n
    f = np.zeros_like(surf.x)
    np.add.at(f, a, half)
    np.add.at(f, b, half)
    return f


def nose_factor(surf, diameter: float) -> float:
    """Forrestal's nose factor N* [-] of a body's current surface ``surf`` (``fem.Surface``):
    the axial force of the stress ``v_n^2`` on the whole surface moving at unit speed along +z,
    over ``pi d^2 / 4`` (``diameter`` d [m], the undeformed shank's). A sharp CRH 3 ogive gives
    ``(8 psi - 1) / (24 psi^2)`` = 0.106; a blunted nose more (a flat face 1), so it is the
    deformed nose's resistance the tunnel term of the depth feels."""
    moved = surf._replace(x=surf.x + np.array([0.0, 1e3]),
                          v=np.tile([0.0, 1.0], (len(surf.x), 1)))
    return float(-forrestal_load_forces(moved, 0.0, 1.0)[:, 1].sum() / (np.pi * diameter**2 / 4))


def forrestal_load_run(scene, model: str, t_end: float | None = None) -> dict[str, Any]:
    """The scene's projectile as body ``model`` pushed into a target that is Forrestal's
    cavity-expansion stress alone (no particles, no contact noise): on every surface segment
    inside the target (``z > 0``) that moves into it (``v_n = v . n > 0``) the normal stress

        sigma_n = S fc + rho v_n^2        (S = 82.6 fc_MPa^-0.544, coupling.reference)

    acts along ``-n`` (:func:`forrestal_load_forces`), the tunnel stress whose integral over a
    rigid ogive is Forrestal's ``(pi d^2 / 4)(S fc + N* rho V^2)``; nothing acts elsewhere (no
    friction, no adhesion). The body's own central-difference step,
    at most :data:`LOAD_DT`, until its centre of mass is below
    ``coupling.simulation.REST_FRACTION`` of the striking velocity (``stopped``), an element
    inverts (``unstable``) or ``t_end`` [s] (default the scene's end time; ``end_time``).

    Returns the row (SI): velocity, model, status, depth (the largest nose-tip z [m]), time [s],
    plastic_strain and blunting [m] (nan for bodies without), nose_factor (of the final
    surface, :func:`nose_factor`), steps, wall [s].
    """
    from coupling.reference import forrestal_s
    from coupling.simulation import REST_FRACTION, Simulation

    s = scene.with_projectile_model(model)
    s = s if s.is_resolved() else s.resolved()
    body = Simulation._build_body(s)
    rho, fc, _ = s.target.density_and_strength()
    sfc = forrestal_s(fc) * fc
    v0 = float(s.impact.velocity)
    t_end = float(s.numerics.end_time if t_end is None else t_end)
    t, depth, status, steps = 0.0, body.nose_tip()[0][1], "end_time", 0
    t0 = time.perf_counter()
    while t < t_end:
        f = forrestal_load_forces(body.surface(), sfc, rho)
        dt = min(body.stable_dt(), LOAD_DT)
        if not dt > 0.0:
            status = "unstable"
            break
        body.advance(f, dt)
        t += dt
        steps += 1
        depth = max(depth, float(body.nose_tip()[0][1]))
        if body.centre_of_mass()[1][1] <= REST_FRACTION * v0:
            status = "stopped"
            break
    diag = body.diagnostics() if hasattr(body, "diagnostics") else {}
    return {"velocity": v0, "model": model, "status": status, "depth": depth, "time": t,
            "plastic_strain": float(diag.get("max_plastic_strain", float("nan"))),
            "blunting": float(diag.get("blunting_m", float("nan"))),
            "nose_factor": nose_factor(body.surface(), s.projectile.diameter), "steps": steps,
            "wall": time.perf_counter() - t0}


def forrestal_load(out_dir: Path, dx: float, velocities: Sequence[float] = VELOCITIES,
                   models: Sequence[str] = MODELS, t_end: float | None = None,
                   overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """:func:`forrestal_load_run` of every velocity x model with the sweep's scene (the same
    mesh and material, target sized as the sweep's), in this process; writes the rows to
    ``out_dir/forrestal_load.json`` and returns them (with ``vs_rigid``)."""
    import json

    from coupling.scene import load_scene

    base = load_scene("forrestal").with_values({**OVERRIDES, **(overrides or {})}).with_dx(dx)
    rows = [forrestal_load_run(base.with_velocity(v), m, t_end) for v in sorted(velocities)
            for m in models]
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    (Path(out_dir) / LOAD_FILE).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return _against_rigid(rows)


def read_forrestal_load(out_dir: Path) -> list[dict[str, Any]]:
    """The rows :func:`forrestal_load` wrote in ``out_dir`` ([] when there are none)."""
    import json

    path = Path(out_dir) / LOAD_FILE
    if not path.is_file():
        return []
    return _against_rigid(json.loads(path.read_text(encoding="utf-8")))


def load_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The Forrestal-load table as Markdown (mm, %, us, s)."""
    columns = [("v0 [m/s]", "r"), ("model", "l"), ("status", "l"), ("depth [mm]", "r"),
               ("vs rigid", "r"), ("peak eps_p", "r"), ("blunting [mm]", "r"),
               ("nose N*", "r"), ("time [us]", "r"), ("steps", "r"), ("wall [s]", "r")]
    return markdown_table(columns, ([
        f"{r['velocity']:.0f}", r["model"], r["status"], f"{r['depth'] * 1e3:.1f}",
        "" if r["model"] == "rigid" else _cell(r["vs_rigid"], "+.1f", 100) + (
            " %" if math.isfinite(r["vs_rigid"]) else ""),
        _cell(r["plastic_strain"], ".3f"), _cell(r["blunting"], ".2f", 1e3),
        _cell(r.get("nose_factor", float("nan")), ".3f"), f"{r['time'] * 1e6:.0f}",
        str(r["steps"]), f"{r['wall']:.1f}"] for r in rows))


# --------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _finished(rows: Sequence[dict[str, Any]], key: str, scale: float = 1.0):
    """(velocities, values x scale) of the rows that ended in :data:`FINAL` (the lines of the
    figures; the other rows are drawn as open markers only)."""
    done = [r for r in rows if r["status"] in FINAL]
    return [r["velocity"] for r in done], [r[key] * scale for r in done]


def plot_depth(out_dir: Path, rows: Sequence[dict[str, Any]], png: Path,
               load_rows: Sequence[dict[str, Any]] = ()) -> Path:
    """Depth against striking velocity per model (open markers: the run did not end in
    :data:`FINAL`) with Forrestal's depth, and each deformable body's depth against the rigid
    one [%] with the +-5 % band; dotted: the same bodies under Forrestal's load
    (:func:`forrestal_load`, ``load_rows``)."""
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
        axes[0].plot(*_finished(mine, "depth", 1e3), ls, color=colour, lw=1, label=model)
        for r in mine:
            axes[0].plot(r["velocity"], r["depth"] * 1e3, marker, color=colour,
                         mfc=colour if r["status"] in FINAL else "none")
        if model in DEFORMABLE:
            pairs = [(r["velocity"], 100 * r["vs_rigid"]) for r in mine
                     if math.isfinite(r["vs_rigid"])]
            if pairs:
                axes[1].plot(*zip(*pairs), ls, marker=marker, color=colour, label=model)
        loaded = [r for r in load_rows if r["model"] == model]
        if loaded:
            axes[0].plot(*_finished(loaded, "depth", 1e3), ":", color=colour, lw=1.2,
                         label=f"{model}, Forrestal's load")
            pairs = [(r["velocity"], 100 * r["vs_rigid"]) for r in loaded
                     if model in DEFORMABLE and math.isfinite(r["vs_rigid"])]
            if pairs:
                axes[1].plot(*zip(*pairs), ":", marker=marker, mfc="none", color=colour,
                             label=f"{model}, Forrestal's load (no SPH)")
    axes[1].axhspan(-100 * LIMIT, 100 * LIMIT, color="0.9", label=f"+-{100 * LIMIT:g} %")
    axes[1].axhline(0.0, color="k", lw=0.8)
    titles = (("depth [mm]", "depth (open: did not stop)"),
              ("depth against the rigid body [%]", "the cost of the rigid assumption"))
    for ax, (ylabel, title) in zip(axes, titles):
        ax.set(xlabel="striking velocity [m/s]", ylabel=ylabel, title=title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    spacing = f"dx = {rows[0]['dx'] * 1e3:g} mm, " if rows else ""
    fig.suptitle(f"Rigid against deformable projectile, grout (forrestal scene), {spacing}"
                 "mesh 3 mm")
    return save_figure(fig, png, dpi=110)


def plot_nose(rows: Sequence[dict[str, Any]], png: Path,
              load_rows: Sequence[dict[str, Any]] = ()) -> Path:
    """Blunting [mm] and peak equivalent plastic strain against velocity (elastoplastic; dotted:
    under Forrestal's load, ``load_rows``)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    mine = [r for r in rows if r["model"] == "elastoplastic"]
    loaded = [r for r in load_rows if r["model"] == "elastoplastic"]
    colour, marker, ls = STYLE["elastoplastic"]
    panels = ((axes[0], "blunting", 1e3, "blunting [mm]"),
              (axes[1], "plastic_strain", 1.0, "peak equivalent plastic strain"),
              (axes[2], "nose_factor", 1.0, "nose factor N* of the final nose"))
    for ax, key, scale, label in panels:
        if mine:
            ax.plot(*_finished(mine, key, scale), ls, color=colour, lw=1)
            for r in mine:
                ax.plot(r["velocity"], r[key] * scale, marker, color=colour,
                        mfc=colour if r["status"] in FINAL else "none")
        if loaded and key in loaded[0]:
            ax.plot(*_finished(loaded, key, scale), ":",
                    marker=marker, mfc="none", color=colour, label="Forrestal's load (no SPH)")
            ax.plot([], [], ls, marker=marker, color=colour, label="SPH target")
            ax.legend(fontsize=8)
        ax.set(xlabel="striking velocity [m/s]", ylabel=label)
        ax.grid(alpha=0.3)
    axes[0].axhline(0.0, color="k", lw=0.8)
    axes[0].set_title("nose tip against the centre of mass (> 0: pushed back)", fontsize=9)
    axes[1].set_title("largest over the quadrature points, end of the run", fontsize=9)
    rigid = [r["nose_factor"] for r in rows if r["model"] == "rigid"
             and math.isfinite(r.get("nose_factor", float("nan")))]
    if rigid:
        axes[2].axhline(rigid[0], color="k", lw=0.8, ls="--", label="undeformed")
        axes[2].legend(fontsize=8)
    axes[1].set_yscale("symlog", linthresh=0.01)
    axes[2].set_yscale("log")
    axes[2].set_title("the nose's resistance (Forrestal's N*; flat face 1)", fontsize=9)
    fig.suptitle("Elastoplastic 4340 Rc 45 projectile (open markers: the run did not stop)")
    return save_figure(fig, png, dpi=110)


def final_body(case_dir: Path):
    """The case's body at its final checkpoint (``checkpoint.npz``), or None without one: the
    :class:`fem.Body` of its ``scene.toml`` with the checkpoint's body state."""
    from coupling.output import read_checkpoint
    from coupling.scene import load_scene
    from coupling.simulation import Simulation

    case_dir = Path(case_dir)
    path = case_dir / "checkpoint.npz"
    if not path.is_file():
        return None
    state, _ = read_checkpoint(path)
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
    fig, axes = plt.subplots(1, len(cases), figsize=(max(5.0, 3.6 * len(cases)), 5.4),
                             squeeze=False, layout="constrained")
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
    parser.add_argument("--erosion", type=float, default=None, metavar="STRAIN",
                        help="instead: the rigid and the eroding elastoplastic body (erosion at "
                             "this plastic strain) on the penalty contact, at "
                             "--erosion-velocities; prints their table")
    parser.add_argument("--erosion-velocities", default="1500",
                        help="striking velocities of --erosion [m/s], comma-separated")
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    if args.erosion is not None and not args.smoke:
        out_dir = erosion_dir(args.dx, args.erosion)
        if not args.plot_only:
            run_erosion(args.dx, args.erosion,
                        [float(v) for v in args.erosion_velocities.split(",")],
                        workers=args.workers, out_dir=out_dir)
        rows = table(out_dir)
        print(markdown(rows))
        print()
        print(threshold_sentence(threshold(rows)))
        print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at "
              "the end")
        return 0
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="rvd_smoke_"))
        out_dir, figures = tmp / "runs", tmp / "figures"
        # 3 mm, the coarsest spacing with wall particles: at 4 mm (the penalty contact alone)
        # the elastoplastic nose tip inverts within 50 us at 670 m/s (README, Known limits)
        run(0.003, (670.0,), out_dir=out_dir, workers=1, overrides=SMOKE)   # dx over SMOKE's
        load_rows = forrestal_load(out_dir, 0.004, (670.0,), t_end=5e-5, overrides=SMOKE)
    else:
        out_dir, figures = sweep_dir(args.dx), args.figures
        velocities = [float(v) for v in args.velocities.split(",")]
        if not args.plot_only:
            run(args.dx, velocities, out_dir=out_dir, workers=args.workers)
            load_rows = forrestal_load(out_dir, args.dx, velocities)
        else:
            load_rows = read_forrestal_load(out_dir)
    rows = table(out_dir)
    print(markdown(rows))
    print()
    print(threshold_sentence(threshold(rows)))
    print(threshold_sentence(threshold(rows, model="elastic")))
    print(check_sentence(rows))
    print()
    print("Under Forrestal's load (no particles):")
    print(load_markdown(load_rows))
    print()
    print(threshold_sentence(threshold(load_rows)))
    suffix = "" if abs(args.dx - 0.003) < 1e-9 or args.smoke else f"_dx{args.dx * 1e3:g}"
    print(plot_depth(out_dir, rows, figures / f"rigid_vs_deformable_depth{suffix}.png",
                     load_rows))
    print(plot_nose(rows, figures / f"rigid_vs_deformable_nose{suffix}.png", load_rows))
    print(plot_noses(out_dir, rows, figures / f"rigid_vs_deformable_noses{suffix}.png"))
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
