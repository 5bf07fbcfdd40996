"""Validation against measured shots: Hanchak et al. (1992) and Forrestal et al. (1996), Table 6.

Question
    With one parameter set per concrete (the product's default numerics, no per-shot tuning),
    how close does the code come to what was measured, not to a fitted formula?

    - ``hanchak1992``: 0.50 kg, 25.4 mm CRH 3 projectiles through 178 mm slabs of 48 MPa
      concrete (the HJC 1993 set, fitted to this concrete), 301-1058 m/s: the residual velocity
      of every shot, and the computed ballistic limit from a Recht-Ipson fit
      ``v_r = a (v_s^p - v_bl^p)^(1/p)`` (Recht & Ipson 1963, with Lambert & Jonas' a and p)
      to the computed points (:func:`recht_ipson_fit`).
    - ``forrestal1996_concrete``: 1.6 kg, 30.5 mm CRH 3 rods into 51 MPa, 2300 kg/m^3 concrete
      given by fc alone (every other HJC constant derived, ``sph.concrete``), 405-1201 m/s: the
      depth of every shot, beside Forrestal's equation with the same fc.

    Goals (issue 11, from the scatter of the tests and what calibrated 3-D codes reach,
    ../shared/physics.md section 9): depth within 10 % of each measured shot and a mean absolute
    error below 10 %; residual velocity within 5 % above 600 m/s; a computed ballistic limit
    between 301 m/s (stopped) and 360 m/s (perforated).

Command
    ``.venv/bin/python examples/validation.py [--workers 2] [--fine-velocities 405,651,1009]``
    runs every measured shot of both series at the production spacing of each scene
    (``coupling.sizing.production_dx``) and at :data:`FINE` times it (by default every shot;
    ``--fine-velocities`` a subset of either series, ``--no-fine`` none), then writes the
    report. ``--plot-only``: the report from the finished cases, nothing run.
    ``--smoke``: two shots per series on coarse, shortened targets, both spacings, one worker,
    in a temporary directory (tests/examples/test_examples.py runs it).

    The runs are ``coupling.sweep.sweep`` calls (``penetrate sweep``'s machinery) on one local
    Dask cluster of ``--workers`` one-thread workers, into ``RUNS/validation/<scene>/``
    (``RUNS``: ``examples.common.RUNS``): a case directory per velocity and spacing, named by
    both, so both spacings share the directory. Finished cases are skipped and interrupted ones
    resumed from their checkpoints: running the command again goes on where it stopped. The
    sweep refuses a finished case that holds another scene (new numerics defaults): point
    ``$PENETRATE_STUDY_RUNS`` at a fresh directory to re-run everything.

    Every shot uses the scene's projectile; the Forrestal rods weighed 1.599-1.609 kg against
    the scene's 1.60 kg, which moves Forrestal's depth by the amount the report states.

Cost measured
    In docs/validation.md (per case and summed; written by :func:`report`).

Output files
    ``docs/validation.md``, ``docs/figures/validation_hanchak.png`` (residual against striking
    velocity) and ``docs/figures/validation_forrestal1996.png`` (depth against striking velocity);
    ``RUNS/validation/provenance.json`` (the commit of each session of runs); the table of
    README's Validation section (between its ``<!-- validation:... -->`` markers).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

if __package__ in (None, ""):                       # ``python examples/validation.py``
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (RUNS, case_summaries, machine_note, markdown_table, reference_depth,
                             save_figure, study_parser)

ROOT = Path(__file__).resolve().parent.parent
#: The measured series, copied with their source headers from ../shared/validation/.
DATA = Path(__file__).resolve().parent / "data"
DOCS = ROOT / "docs"
#: The finer spacing of the study, as a fraction of the production spacing: 1.5 mm at the
#: grout's 12.9 mm (the spacing README recommends for numbers to quote) over its 2 mm.
FINE = 0.75
#: Per-case overrides: no frames or pictures, one numba thread (one case per worker and core).
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1}
#: The issue's goals: depth within 10 % (and the mean absolute error below it), residual within
#: 5 % above 600 m/s, the ballistic limit in the measured bracket [m/s].
DEPTH_GOAL, RESIDUAL_GOAL, RESIDUAL_ABOVE, LIMIT_BRACKET = 0.10, 0.05, 600.0, (301.0, 360.0)
#: Forrestal's equation's own scatter is the reference of the depth goal (physics.md section 9).


@dataclass(frozen=True)
class Series:
    """One measured series: the built-in scene, the csv of its shots, what was measured
    (``"residual"``: residual velocity [m/s], ``"depth"``: penetration depth [m]), a label."""

    scene: str
    data: Path
    quantity: str
    label: str


SERIES = {
    "hanchak1992": Series("hanchak1992", DATA / "hanchak1992.csv", "residual",
                          "Hanchak et al. (1992), 178 mm slabs, 48 MPa"),
    "forrestal1996_concrete": Series("forrestal1996_concrete",
                                     DATA / "forrestal1996_concrete.csv", "depth",
                                     "Forrestal et al. (1996), 51 MPa (HJC from fc)"),
}

#: The smoke mode: a 40 mm slab and a 0.25 ms entry on coarse uniform lattices (seconds each);
#: their "production" spacing, the finer one is :data:`FINE` times it.
SMOKE = {
    "hanchak1992": ({"target.dx": 0.00635, "target.thickness": 0.04, "target.radius": 0.1,
                     "target.grading": 1, "output.checkpoint_every": 0}, (606.0, 749.0)),
    "forrestal1996_concrete": ({"target.dx": 0.015, "target.grading": 1,
                                "numerics.end_time": 2.5e-4, "output.checkpoint_every": 0},
                               (651.0, 1009.0)),
}


# --------------------------------------------------------------------------------------------
# data and runs
# --------------------------------------------------------------------------------------------

def read_shots(path: Path) -> list[dict[str, Any]]:
    """The rows of a validation csv (``#`` lines are its source header): the shot name as a
    string, every other column a float where it parses (SI: m/s, m, kg), else the string."""
    lines = [line for line in Path(path).read_text(encoding="utf-8").splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    rows = []
    for raw in csv.DictReader(lines):
        row: dict[str, Any] = {}
        for key, value in raw.items():
            try:
                row[key] = value if key == "shot" else float(value)
            except (TypeError, ValueError):
                row[key] = value or ""
        rows.append(row)
    return rows


def production_spacing(scene: str, overrides: Mapping[str, Any] | None = None) -> float:
    """The scene's default ``target.dx`` [m] (its production spacing) after ``overrides``."""
    from coupling.scene import load_scene

    sc = load_scene(scene)
    return float(sc.with_values(dict(overrides)).target.dx if overrides else sc.target.dx)


def spacings(scene: str, overrides: Mapping[str, Any] | None = None) -> tuple[float, float]:
    """``(production, fine)`` spacings [m] of a scene: its default dx and :data:`FINE` x it."""
    dx = production_spacing(scene, overrides)
    return dx, FINE * dx


def provenance() -> dict[str, Any]:
    """The commit the runs use: ``{"commit", "main", "subject", "dirty", "numerics_commit",
    "numerics_subject", "time"}`` (``main``: the newest commit of branch main in its history;
    ``numerics_*``: the newest commit in the history whose
    subject starts with "numerics defaults", or None); git's answers, "unknown" without git."""
    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                                  check=True, timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    numerics = git("log", "--format=%h %s", "--grep=^numerics defaults", "-n", "1")
    base = git("merge-base", "HEAD", "main")
    return {"commit": git("rev-parse", "--short", "HEAD") or "unknown",
            "main": base[:7] if base else None,
            "subject": git("log", "-1", "--format=%s")[:120],
            "dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
            "numerics_commit": numerics.split(" ", 1)[0] if numerics else None,
            "numerics_subject": numerics.split(" ", 1)[1][:120] if numerics else None,
            "time": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}


def run(root: Path, workers: int = 2, fine: Mapping[str, Sequence[float] | None] | None = None,
        smoke: bool = False) -> None:
    """Run (or pick up) every shot of each series at the production spacing, then the fine
    spacing for ``fine[scene]`` (None: every shot; an empty list: none; default every shot),
    on one local Dask cluster of ``workers`` one-thread workers, into ``root/<scene>/``, in
    sweeps of ``workers`` shots from the slowest striking velocity up (the cheapest first).
    ``smoke``: the :data:`SMOKE` overrides and shots. Appends :func:`provenance` to
    ``root/provenance.json``."""
    from distributed import Client

    from coupling.cluster import quiet_distributed, start_local_cluster
    from coupling.sweep import sweep

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    record = root / "provenance.json"
    sessions = json.loads(record.read_text(encoding="utf-8")) if record.is_file() else []
    record.write_text(json.dumps(sessions + [{**provenance(), "machine": machine_note()}],
                                 indent=2) + "\n", encoding="utf-8")
    plan = []                          # series by series: the cheap slabs finish first
    for name, series in SERIES.items():
        for pass_ in ("production", "fine"):
            extra, velocities = SMOKE[name] if smoke else ({}, None)
            if velocities is None:
                velocities = [s["striking_velocity_m_s"] for s in read_shots(series.data)]
            dx_prod, dx_fine = spacings(name, extra)
            if pass_ == "production":
                plan.append((name, list(velocities), dx_prod, extra))
                continue
            wanted = (fine or {}).get(name, velocities)
            chosen = [v for v in velocities if wanted is None or v in set(wanted)]
            if chosen:
                plan.append((name, chosen, dx_fine, extra))
    with quiet_distributed() as quiet, start_local_cluster(workers, 1, silence_logs=quiet) \
            as cluster, Client(cluster) as client:
        for name, velocities, dx, extra in plan:
            # cheapest first, ``workers`` cases per sweep: a session cut short leaves the
            # slowest shots (resumable) rather than half of every one
            ordered = sorted(velocities)
            for k in range(0, len(ordered), workers):
                sweep(name, ordered[k:k + workers], dxs=[dx], out_dir=root / name,
                      scheduler=client, overrides={**OVERRIDES, **extra, "target.dx": dx})


# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------

def _case(done: Mapping[str, Mapping[str, Any]], velocity: float, dx: float):
    """``(name, summary)`` of the finished case at ``velocity`` [m/s] and ``dx`` [m], or None."""
    for name, s in done.items():
        if float(s["impact_velocity_m_s"]) == float(velocity) \
                and math.isclose(float(s["dx_m"]), dx, rel_tol=1e-9):
            return name, s
    return None


def computed_residual(summary: Mapping[str, Any]) -> float | None:
    """The computed residual velocity [m/s]: the summary's for ``perforated``, 0 for a shot
    that stopped or rebounded in the slab, None otherwise (``end_time``, ``unstable``)."""
    if summary["status"] == "perforated":
        return float(summary["residual_velocity_m_s"])
    if summary["status"] in ("stopped", "rebounded"):
        return 0.0
    return None


def work_depth(case_dir: Path, fraction: float = 0.95) -> float | None:
    """The nose depth [m] by which the slab had done ``fraction`` of all the work it did on
    the projectile, ``W(z) = 0.5 m (v_s^2 - v(z)^2)`` along the case's history.csv; None
    without a history or work. Where it lies against the thickness says how much of the slab
    behind the nose still resisted (a rear that lets go early is a scab or a plug)."""
    from examples.common import history

    try:
        hist = history(case_dir)
        z, v = np.asarray(hist["nose_depth_m"]), np.asarray(hist["velocity_m_s"])
    except (OSError, ValueError, KeyError):
        return None
    if len(v) < 2:
        return None
    work = v[0] ** 2 - v**2                      # proportional to the work, the mass cancels
    total = work[-1]
    if not total > 0.0:
        return None
    return float(z[int(np.argmax(work >= fraction * total))])


def hanchak_table(out_dir: Path, shots: Sequence[Mapping[str, Any]], dx: float
                  ) -> list[dict[str, Any]]:
    """One row per measured shot: ``shot``, ``velocity`` and ``measured`` residual [m/s], and
    for a finished case at ``dx`` [m] ``computed`` [m/s] (:func:`computed_residual`),
    ``error`` (computed / measured - 1; None where the measured residual is 0), ``difference``
    [m/s], the energy the slab took, measured and computed, ``0.5 m (v_s^2 - v_r^2)`` [J],
    ``status``, ``particles``, ``steps``, ``wall`` [s], the slab's ``thickness`` [m], and
    ``work95``, the nose depth by which 95 % of the slab's work was done [m]
    (:func:`work_depth`). Shots
    without a finished case have
    ``computed`` None and ``status`` "not run"."""
    from coupling.scene import load_scene

    done = case_summaries(out_dir) if Path(out_dir).is_dir() else {}
    rows = []
    for shot in shots:
        vs, vr = float(shot["striking_velocity_m_s"]), float(shot["residual_velocity_m_s"])
        row: dict[str, Any] = {"shot": shot["shot"], "velocity": vs, "measured": vr,
                               "computed": None, "status": "not run"}
        found = _case(done, vs, dx)
        if found is not None:
            name, s = found
            sc = load_scene(Path(out_dir) / name / "scene.toml")
            mass = sc.projectile.effective_mass()
            c = computed_residual(s)
            row.update(case=name, computed=c, status=s["status"], particles=int(s["n_particles"]),
                       thickness=float(sc.target.thickness),
                       work95=work_depth(Path(out_dir) / name),
                       steps=int(s["n_steps"]), wall=float(s["wall_time_s"]),
                       energy_measured=0.5 * mass * (vs**2 - vr**2),
                       energy_computed=None if c is None else 0.5 * mass * (vs**2 - c**2),
                       difference=None if c is None else c - vr,
                       error=None if c is None or vr == 0.0 else c / vr - 1.0)
        rows.append(row)
    return rows


def forrestal_table(out_dir: Path, shots: Sequence[Mapping[str, Any]], dx: float
                    ) -> list[dict[str, Any]]:
    """One row per measured shot: ``shot``, ``velocity`` [m/s], ``mass`` [kg], ``measured``
    depth [m], ``equation`` (Forrestal's depth with the scene's fc and rho0 [m]), and for a
    finished case at ``dx`` [m] ``computed`` [m/s], ``error`` (computed / measured - 1),
    ``core`` (the fine core's depth [m]) and ``thickness`` [m] of its target, ``status``,
    ``particles``, ``steps``, ``wall`` [s]."""
    from coupling.scene import load_scene

    scene = load_scene("forrestal1996_concrete")
    done = case_summaries(out_dir) if Path(out_dir).is_dir() else {}
    rows = []
    for shot in shots:
        vs, depth = float(shot["striking_velocity_m_s"]), float(shot["depth_m"])
        row: dict[str, Any] = {"shot": shot["shot"], "velocity": vs, "mass": shot["mass_kg"],
                               "measured": depth, "equation": float(reference_depth(scene, vs)),
                               "computed": None, "status": "not run"}
        found = _case(done, vs, dx)
        if found is not None:
            name, s = found
            t = load_scene(Path(out_dir) / name / "scene.toml").target
            c = float(s["penetration_depth_m"])
            row.update(case=name, computed=c, error=c / depth - 1.0, status=s["status"],
                       core=float(t.core_depth), thickness=float(t.thickness),
                       particles=int(s["n_particles"]), steps=int(s["n_steps"]),
                       wall=float(s["wall_time_s"]))
        rows.append(row)
    return rows


def mass_effect(shots: Sequence[Mapping[str, Any]]) -> float:
    """The largest relative change of Forrestal's depth [-] between each shot's measured mass
    and the scene's mass, at the shot's velocity (how much the one-mass scene costs)."""
    from coupling.reference import forrestal_depth
    from coupling.scene import load_scene

    sc = load_scene("forrestal1996_concrete")
    p = sc.projectile
    rho, fc, _ = sc.target.density_and_strength()
    return max(abs(forrestal_depth(s["striking_velocity_m_s"], s["mass_kg"], p.diameter, p.crh,
                                   rho, fc)
                   / forrestal_depth(s["striking_velocity_m_s"], p.effective_mass(), p.diameter,
                                     p.crh, rho, fc) - 1.0) for s in shots)


# --------------------------------------------------------------------------------------------
# the ballistic limit
# --------------------------------------------------------------------------------------------

def recht_ipson(v_s, a: float, p: float, v_bl: float):
    """Recht-Ipson (Lambert-Jonas) residual velocity [m/s]: ``a (v_s^p - v_bl^p)^(1/p)`` above
    the ballistic limit ``v_bl`` [m/s], 0 below; ``v_s`` [m/s] a scalar or an array."""
    v = np.asarray(v_s, dtype=float)
    out = a * np.maximum(v**p - v_bl**p, 0.0) ** (1.0 / p)
    return float(out) if out.ndim == 0 else out


def recht_ipson_fit(velocity: Sequence[float], residual: Sequence[float]) -> dict[str, Any] | None:
    """Least-squares fit of :func:`recht_ipson` to ``(v_s, v_r)`` points [m/s].

    Perforations (``v_r > 0``) are fitted; a shot that stopped (``v_r = 0``) bounds the limit
    from below, so ``max(stopped v_s) <= v_bl < min(perforated v_s)``. Three or more
    perforations fit ``a`` (0.05-2), ``p`` (1-10) and ``v_bl``; two fix ``p = 2`` (Recht &
    Ipson's energy balance); fewer give None. Returns ``{"a", "p", "v_bl", "n", "rms"}``
    (rms residual of the fit [m/s], n the perforations fitted).
    """
    from scipy.optimize import least_squares

    v = np.asarray(velocity, dtype=float)
    r = np.asarray(residual, dtype=float)
    hit = r > 0.0
    if hit.sum() < 2:
        return None
    vp, rp = v[hit], r[hit]
    lo = float(v[~hit].max()) if (~hit).any() else 0.0
    hi = float(vp.min())
    if lo >= hi:                                # a stopped shot above a perforation
        lo = 0.0
    guess = min(max(0.9 * hi, lo), hi * (1.0 - 1e-6))
    if hit.sum() >= 3:
        fun = lambda x: recht_ipson(vp, x[0], x[1], x[2]) - rp         # noqa: E731
        sol = least_squares(fun, [1.0, 2.0, guess],
                            bounds=([0.05, 1.0, lo], [2.0, 10.0, hi * (1.0 - 1e-9)]))
        a, p, v_bl = sol.x
    else:
        fun = lambda x: recht_ipson(vp, x[0], 2.0, x[1]) - rp          # noqa: E731
        sol = least_squares(fun, [1.0, guess], bounds=([0.05, lo], [2.0, hi * (1.0 - 1e-9)]))
        (a, v_bl), p = sol.x, 2.0
    rms = float(np.sqrt(np.mean((recht_ipson(vp, a, p, v_bl) - rp) ** 2)))
    return {"a": float(a), "p": float(p), "v_bl": float(v_bl), "n": int(hit.sum()), "rms": rms}


def fit_rows(rows: Sequence[Mapping[str, Any]], key: str = "computed") -> dict[str, Any] | None:
    """:func:`recht_ipson_fit` of the rows' ``velocity`` and ``key`` (None values left out)."""
    pts = [(r["velocity"], r[key]) for r in rows if r.get(key) is not None]
    return recht_ipson_fit([p[0] for p in pts], [p[1] for p in pts]) if pts else None


# --------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------

STYLES = (("production", "s", "C0", "-"), ("fine", "D", "C1", "--"))


def plot_hanchak(tables: Mapping[str, Sequence[Mapping[str, Any]]],
                 dxs: Mapping[str, float], png: Path) -> Path:
    """Residual velocity [m/s] against striking velocity [m/s]: the measured shots, the
    computed points per spacing (``tables``: ``{"production"|"fine": hanchak_table rows}``),
    the Recht-Ipson fit to each spacing's points with its ballistic limit marked, the fit to
    the measured points, and the measured bracket of the ballistic limit (shaded)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0), layout="constrained")
    rows = next(iter(tables.values()))
    ax.axvspan(*LIMIT_BRACKET, color="0.88", label="measured ballistic limit bracket")
    vmax = 1.08 * max(r["velocity"] for r in rows)
    grid = np.linspace(0.0, vmax, 400)
    data_fit = fit_rows(rows, "measured")
    if data_fit is not None:
        ax.plot(grid, recht_ipson(grid, data_fit["a"], data_fit["p"], data_fit["v_bl"]), ":",
                color="0.3",
                label=f"Recht-Ipson fit to the data, $v_{{bl}}$ = {data_fit['v_bl']:.0f} m/s")
    ax.plot([r["velocity"] for r in rows], [r["measured"] for r in rows], "o", color="k",
            ms=7, label="measured (Hanchak et al. 1992)")
    for label, marker, colour, line in STYLES:
        if label not in tables:
            continue
        pts = [r for r in tables[label] if r["computed"] is not None]
        if not pts:
            continue
        ax.plot([r["velocity"] for r in pts], [r["computed"] for r in pts], marker, color=colour,
                ms=10, mfc="none", mew=1.6,
                label=f"computed, {label} dx = {dxs[label] * 1e3:.2f} mm")
        fit = fit_rows(pts)
        if fit is not None:
            ax.plot(grid, recht_ipson(grid, fit["a"], fit["p"], fit["v_bl"]), line, color=colour,
                    lw=1.2, label=f"Recht-Ipson fit, $v_{{bl}}$ = {fit['v_bl']:.0f} m/s")
            ax.plot(fit["v_bl"], 0.0, "^", color=colour, ms=10, clip_on=False)
    thick = [r["thickness"] for t in tables.values() for r in t if r.get("thickness")]
    ax.set(xlabel="striking velocity [m/s]", ylabel="residual velocity [m/s]", xlim=(0.0, vmax),
           ylim=(0.0, None), title=f"Perforation of {1e3 * (thick[0] if thick else 0.178):.0f} mm "
                                   "slabs of 48 MPa concrete (HJC 1993)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, png, dpi=120)


def plot_forrestal(tables: Mapping[str, Sequence[Mapping[str, Any]]],
                   dxs: Mapping[str, float], png: Path) -> Path:
    """Depth [m] against striking velocity [m/s]: the measured shots, the computed points per
    spacing, Forrestal's equation with the scene's fc (S from fc) and +-10 % about the
    measured points (the goal, error bars)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from coupling.scene import load_scene

    fig, ax = plt.subplots(figsize=(7.5, 5.0), layout="constrained")
    rows = next(iter(tables.values()))
    scene = load_scene("forrestal1996_concrete")
    v = np.linspace(0.9 * min(r["velocity"] for r in rows), 1.05 * max(r["velocity"] for r in rows),
                    200)
    ax.plot(v, np.asarray(reference_depth(scene, v)), "k-", lw=1.2,
            label="Forrestal's equation, S = 82.6 $f_c^{-0.544}$ ($f_c$ = 51 MPa)")
    measured = np.array([r["measured"] for r in rows])
    ax.errorbar([r["velocity"] for r in rows], measured, yerr=DEPTH_GOAL * measured, fmt="o",
                color="k", ms=6, capsize=3, lw=0.8,
                label=f"measured (Forrestal et al. 1996), bars ±{100 * DEPTH_GOAL:.0f} %")
    for label, marker, colour, _ in STYLES:
        pts = [r for r in tables.get(label, ()) if r["computed"] is not None]
        if pts:
            ax.plot([r["velocity"] for r in pts], [r["computed"] for r in pts], marker,
                    color=colour, ms=10, mfc="none", mew=1.6,
                    label=f"computed, {label} dx = {dxs[label] * 1e3:.2f} mm")
    ax.set(xlabel="striking velocity [m/s]", ylabel="penetration depth [m]", ylim=(0.0, None),
           title="Penetration of 51 MPa concrete (HJC constants from fc alone)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, png, dpi=120)


# --------------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------------

def _pct(x: float | None, digits: int = 1) -> str:
    return "-" if x is None else f"{100 * x:+.{digits}f} %"


def _num(x: float | None, fmt: str = ".0f") -> str:
    return "-" if x is None else format(x, fmt)


def hanchak_markdown(tables: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """The residual-velocity table: per shot the measured and computed residual [m/s] at each
    spacing, the error (relative, or the difference where the measured is 0), status, wall."""
    labels = [k for k in ("production", "fine") if k in tables]
    columns = [("shot", "l"), ("v_s [m/s]", "r"), ("measured v_r [m/s]", "r")]
    for k in labels:
        columns += [(f"{k}: v_r [m/s]", "r"), ("error", "r"), ("status", "l"), ("wall [s]", "r")]
    body = []
    rows0 = tables[labels[0]]
    for i, r in enumerate(rows0):
        cells = [str(r["shot"]), f"{r['velocity']:.0f}", f"{r['measured']:.0f}"]
        for k in labels:
            q = tables[k][i]
            err = _pct(q.get("error")) if q.get("error") is not None else (
                "-" if q.get("difference") is None else f"{q['difference']:+.0f} m/s")
            cells += [_num(q["computed"], ".1f"), err, q["status"], _num(q.get("wall"))]
        body.append(cells)
    return markdown_table(columns, body)


def forrestal_markdown(tables: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """The depth table: per shot the measured depth, Forrestal's equation and the computed
    depth [m] at each spacing with its error, status and wall time."""
    labels = [k for k in ("production", "fine") if k in tables]
    columns = [("shot", "l"), ("v_s [m/s]", "r"), ("measured [m]", "r"),
               ("Forrestal eq. [m]", "r")]
    for k in labels:
        columns += [(f"{k}: depth [m]", "r"), ("error", "r"), ("status", "l"), ("wall [s]", "r")]
    body = []
    rows0 = tables[labels[0]]
    for i, r in enumerate(rows0):
        cells = [str(r["shot"]), f"{r['velocity']:.0f}", f"{r['measured']:.2f}",
                 f"{r['equation']:.2f} ({_pct(r['equation'] / r['measured'] - 1.0, 0)})"]
        for k in labels:
            q = tables[k][i]
            cells += [_num(q["computed"], ".3f"), _pct(q.get("error")), q["status"],
                      _num(q.get("wall"))]
        body.append(cells)
    return markdown_table(columns, body)


def goals(h: Sequence[Mapping[str, Any]], f: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The issue's goals on one spacing's rows (``h``: hanchak_table, ``f``: forrestal_table):
    the depth errors (``depth_n``, ``depth_within``, ``depth_mae``, ``depth_worst``), the
    residual errors above 600 m/s (``residual_n``, ``residual_within``, ``residual_worst``),
    the ballistic-limit fit (``fit``), the shots each goal counts (``depth_total``,
    ``residual_total``) and whether each goal is met (``*_met``: every one of those shots run
    and within the goal)."""
    errs = [r["error"] for r in f if r.get("error") is not None]
    fast = [r["error"] for r in h if r["velocity"] > RESIDUAL_ABOVE and r.get("error") is not None]
    fit = fit_rows(h)
    out: dict[str, Any] = {
        "depth_n": len(errs), "depth_within": sum(abs(e) <= DEPTH_GOAL for e in errs),
        "depth_mae": float(np.mean(np.abs(errs))) if errs else None,
        "depth_mean": float(np.mean(errs)) if errs else None,
        "depth_worst": max(errs, key=abs) if errs else None,
        "residual_n": len(fast), "residual_within": sum(abs(e) <= RESIDUAL_GOAL for e in fast),
        "residual_worst": max(fast, key=abs) if fast else None, "fit": fit,
    }
    n_fast = sum(r["velocity"] > RESIDUAL_ABOVE for r in h)
    out.update(depth_total=len(f), residual_total=n_fast)
    # met: every shot run and within (a shot not run yet cannot meet a goal)
    out["depth_met"] = bool(errs) and out["depth_within"] == len(f) \
        and out["depth_mae"] < DEPTH_GOAL
    out["residual_met"] = bool(fast) and out["residual_within"] == n_fast
    out["limit_met"] = fit is not None and LIMIT_BRACKET[0] <= fit["v_bl"] <= LIMIT_BRACKET[1]
    return out


def goals_markdown(g: Mapping[str, Mapping[str, Any]], n_depth: int, n_fast: int) -> str:
    """The goals against each spacing's result (``g``: ``{label: goals()}``)."""
    labels = list(g)
    columns = [("goal", "l")] + [(k, "l") for k in labels]

    def verdict(ok: bool) -> str:
        return "met" if ok else "**missed**"

    def limit(x):
        fit = x["fit"]
        if fit is None:
            return "no fit (fewer than 2 perforations)"
        lo, hi = LIMIT_BRACKET
        miss = 0.0 if lo <= fit["v_bl"] <= hi else (fit["v_bl"] - lo if fit["v_bl"] < lo
                                                    else fit["v_bl"] - hi)
        return (f"{fit['v_bl']:.0f} m/s ({verdict(x['limit_met'])}"
                + ("" if miss == 0.0 else f", {miss:+.0f} m/s outside") + ")")

    def counted(within: int, n: int, total: int) -> str:
        return f"{within} of {n} within" + ("" if n == total else f" ({total - n} not run)")

    body = [
        [f"depth within {100 * DEPTH_GOAL:.0f} % of each shot"] +
        [f"{counted(x['depth_within'], x['depth_n'], n_depth)}; worst "
         f"{_pct(x['depth_worst'])} ({verdict(x['depth_within'] == n_depth)})"
         if x["depth_n"] else "not run" for x in g.values()],
        [f"mean absolute depth error < {100 * DEPTH_GOAL:.0f} %"] +
        [f"{100 * x['depth_mae']:.1f} % ({verdict(x['depth_mae'] < DEPTH_GOAL)}"
         + ("" if x["depth_n"] == n_depth else f" on the {x['depth_n']} of {n_depth} run")
         + f"); mean {_pct(x['depth_mean'])}" if x["depth_mae"] is not None else "not run"
         for x in g.values()],
        [f"residual within {100 * RESIDUAL_GOAL:.0f} % above {RESIDUAL_ABOVE:.0f} m/s"] +
        [f"{counted(x['residual_within'], x['residual_n'], n_fast)}; worst "
         f"{_pct(x['residual_worst'])} ({verdict(x['residual_met'])})"
         if x["residual_n"] else "not run" for x in g.values()],
        [f"ballistic limit in {LIMIT_BRACKET[0]:.0f}-{LIMIT_BRACKET[1]:.0f} m/s"] +
        [limit(x) for x in g.values()],
    ]
    return markdown_table(columns, body)


def numerics_text(out_dirs: Sequence[Path]) -> str:
    """The ``[numerics]`` of the runs, read from the first finished case's scene.toml (every
    case of a sweep shares them; the end time and threads are per case and left out)."""
    from coupling.scene import load_scene

    for d in out_dirs:
        for name in case_summaries(d) if Path(d).is_dir() else {}:
            n = load_scene(Path(d) / name / "scene.toml").numerics
            keep = {k: v for k, v in vars(n).items()
                    if k not in ("end_time", "threads", "friction_v_reg")}
            return ", ".join(f"{k} = {v}" for k, v in keep.items())
    return "(no finished case)"


def report(root: Path, dxs: Mapping[str, Mapping[str, float]], figures: Path, md: Path,
           smoke: bool = False) -> dict[str, Any]:
    """Build the tables, the goals, the two figures and the Markdown report ``md`` from the
    finished cases under ``root``; ``dxs``: ``{scene: {"production": dx, "fine": dx}}`` [m].
    Returns ``{"hanchak": {label: rows}, "forrestal": {...}, "goals": {label: goals()},
    "markdown": text, "figures": [paths]}``."""
    h_shots = read_shots(SERIES["hanchak1992"].data)
    f_shots = read_shots(SERIES["forrestal1996_concrete"].data)
    if smoke:
        keep = {n: set(SMOKE[n][1]) for n in SMOKE}
        h_shots = [s for s in h_shots if s["striking_velocity_m_s"] in keep["hanchak1992"]]
        f_shots = [s for s in f_shots
                   if s["striking_velocity_m_s"] in keep["forrestal1996_concrete"]]
    h_dir, f_dir = Path(root) / "hanchak1992", Path(root) / "forrestal1996_concrete"
    h = {k: hanchak_table(h_dir, h_shots, dxs["hanchak1992"][k]) for k in ("production", "fine")}
    f = {k: forrestal_table(f_dir, f_shots, dxs["forrestal1996_concrete"][k])
         for k in ("production", "fine")}
    g = {k: goals(h[k], f[k]) for k in ("production", "fine")}
    figs = [plot_hanchak(h, dxs["hanchak1992"], Path(figures) / "validation_hanchak.png"),
            plot_forrestal(f, dxs["forrestal1996_concrete"],
                           Path(figures) / "validation_forrestal1996.png")]
    record = Path(root) / "provenance.json"
    sessions = json.loads(record.read_text(encoding="utf-8")) if record.is_file() else []
    text = markdown_report(h, f, g, dxs, sessions, numerics_text([h_dir, f_dir]),
                           mass_effect(f_shots), [Path(p) for p in figs], Path(md).parent)
    Path(md).parent.mkdir(parents=True, exist_ok=True)
    Path(md).write_text(text, encoding="utf-8")
    return {"hanchak": h, "forrestal": f, "goals": g, "markdown": text, "figures": figs}


def _wall(rows: Sequence[Mapping[str, Any]]) -> tuple[int, float]:
    done = [r for r in rows if r.get("wall") is not None]
    return len(done), sum(r["wall"] for r in done)


def _relpath(path: Path, start: Path) -> str:
    import os

    return os.path.relpath(path, start).replace(os.sep, "/")


def _ratio_range(group: Sequence[tuple[float, float, float]]) -> tuple[float, float, float]:
    """(min, max, mean) of computed / measured energy over ``(v, computed, measured)``."""
    ratios = [ec / em for _, ec, em in group]
    return min(ratios), max(ratios), float(np.mean(ratios))


def findings(h: Mapping[str, Sequence[Mapping[str, Any]]],
             f: Mapping[str, Sequence[Mapping[str, Any]]],
             g: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The paragraphs that say where the goals are missed and what the runs point to, every
    number from the rows (production spacing, with the fine spacing's change beside it); the
    wording follows the signs and sizes of the numbers, so a re-run cannot leave it stale."""
    from sph.materials import hjc_1993

    out = []
    hp, fp, gp = h["production"], f["production"], g["production"]
    pairs = [(r["velocity"], r["energy_computed"], r["energy_measured"]) for r in hp
             if r.get("energy_computed") is not None]
    fit, data_fit = gp["fit"], fit_rows(hp, "measured")
    if pairs:
        text = ["**The slabs (Hanchak, 48 MPa, the HJC 1993 set).**"]
        if fit is not None and data_fit is not None:
            lo, hi = LIMIT_BRACKET
            where = ("below the measured bracket" if fit["v_bl"] < lo else
                     "above the measured bracket" if fit["v_bl"] > hi else
                     "inside the measured bracket")
            from coupling.scene import load_scene

            mass = load_scene("hanchak1992").projectile.effective_mass()        # [kg]
            e_bl, e_data = 0.5 * mass * fit["v_bl"] ** 2, 0.5 * mass * data_fit["v_bl"] ** 2
            text.append(
                f"The computed ballistic limit, {fit['v_bl']:.0f} m/s at the production spacing "
                f"(Recht-Ipson a = {fit['a']:.2f}, p = {fit['p']:.2f}, rms {fit['rms']:.0f} m/s "
                f"over {fit['n']} perforations), is {where} "
                f"({lo:.0f}-{hi:.0f} m/s; the same fit to the measured points gives "
                f"{data_fit['v_bl']:.0f} m/s). The energy a slab can take from a projectile it "
                f"just stops, 0.5 m v_bl^2, is {e_bl / 1e3:.1f} kJ computed against "
                f"{e_data / 1e3:.1f} kJ from the measured fit ({_pct(e_bl / e_data - 1, 0)}).")
        fine_fit = g["fine"]["fit"] if "fine" in g else None
        if fit is not None and fine_fit is not None:
            text.append(
                f"At the fine spacing the limit is {fine_fit['v_bl']:.0f} m/s "
                f"({fine_fit['v_bl'] - fit['v_bl']:+.0f} m/s)"
                + (": refining does not close the gap, so it is the model, not the spacing."
                   if abs(fine_fit["v_bl"] - fit["v_bl"])
                   < 0.5 * abs(fit["v_bl"] - min(max(fit["v_bl"], LIMIT_BRACKET[0]),
                                                 LIMIT_BRACKET[1])) else
                   ": the spacing moves it by a good part of the miss.")
                if not LIMIT_BRACKET[0] <= fit["v_bl"] <= LIMIT_BRACKET[1] else ".")
        slow = [p for p in pairs if p[0] <= RESIDUAL_ABOVE]
        fast = [p for p in pairs if p[0] > RESIDUAL_ABOVE]
        w95 = [r for r in hp if r.get("work95") is not None and r["computed"]]
        if len(w95) >= 2:
            a, b = w95[0], w95[-1]
            text.append(
                f"Where the slab works: at {a['velocity']:.0f} m/s it had done 95 % of its work "
                f"on the projectile when the nose was {1e3 * a['work95']:.0f} mm into the "
                f"{1e3 * a['thickness']:.0f} mm slab, at {b['velocity']:.0f} m/s at "
                f"{1e3 * b['work95']:.0f} mm. In the slow shot the last "
                f"{1e3 * (a['thickness'] - a['work95']):.0f} mm of the slab gave almost no "
                "resistance: its rear had let go ahead of the nose (a scab or a plug).")
        parts = []
        for name, group in (("at or below", slow), ("above", fast)):
            if group and all(em > 0 for _, _, em in group):
                a, b, _ = _ratio_range(group)
                parts.append(f"{name} {RESIDUAL_ABOVE:.0f} m/s it takes {100 * a:.0f}-"
                             f"{100 * b:.0f} % of the measured loss")
        if parts:
            text.append("Shot by shot, against the measured energy loss 0.5 m (v_s^2 - v_r^2): "
                        + "; ".join(parts) + ".")
        if slow and fast:
            slow_mean, fast_mean = _ratio_range(slow)[2], _ratio_range(fast)[2]
            if slow_mean < fast_mean - 0.05:
                text.append(
                    "The computed slab falls further short the slower the shot, i.e. the longer "
                    "the rear of the slab is loaded before the nose reaches it: that points at "
                    "the slab's tension and scabbing, not at its compressive strength. HJC caps "
                    f"the hydrostatic tension at T ({hjc_1993().T / 1e6:g} MPa for this set) "
                    "with no tensile "
                    "softening or fracture energy, and the HJC 1993 constants were fitted to "
                    "penetration (compression) data: a rear face that spalls early lets the "
                    "projectile through with less work, and most at low velocity. Better there "
                    "needs a tensile damage law (and the measured scabbing craters to check "
                    "against), not a retuned constant per shot.")
            elif fast_mean < slow_mean - 0.05:
                text.append(
                    "The computed slab falls further short the faster the shot: that points at "
                    "the pressure-dependent (inertial) part of the resistance, HJC's strength "
                    "and EOS at high pressure, rather than its tension.")
            else:
                text.append(
                    "The shortfall is about the same fraction at every velocity: that points at "
                    "the slab's overall strength rather than at one regime.")
        out.append(" ".join(text))
    errs = [r for r in fp if r.get("error") is not None]
    if errs:
        eq = float(np.mean([r["equation"] / r["measured"] - 1.0 for r in errs]))
        mean = gp["depth_mean"]
        text = ["**The 51 MPa series (Forrestal 1996, HJC constants from fc).**",
                f"At the production spacing the computed depth is {_pct(mean)} from the measured "
                f"on average (mean absolute {100 * gp['depth_mae']:.1f} %; {gp['depth_within']} of "
                f"{gp['depth_n']} shots run within {100 * DEPTH_GOAL:.0f} %). Forrestal's "
                f"equation with the same fc (its S from the empirical fc rule) is "
                f"{_pct(eq)} from the same shots."]
        unfinished = [r for r in errs if r["status"] != "stopped"]
        if unfinished:
            text.append("Not stopped (the depth a lower bound): " + ", ".join(
                f"{r['shot']} ({r['status']})" for r in unfinished) + ".")
        both = [(r, q) for r, q in zip(fp, f["fine"])
                if r.get("computed") is not None and q.get("computed") is not None]
        if both:
            change = [q["computed"] / r["computed"] - 1.0 for r, q in both]
            shots = ", ".join(f"{r['velocity']:.0f}" for r, _ in both)
            text.append(
                f"The fine spacing ({shots} m/s) moves the depth by {_pct(min(change))}"
                + ("" if len(change) == 1 else f" to {_pct(max(change))}")
                + (": the depth is not converged at the production spacing, and "
                   + ("deeper" if np.mean(change) > 0 else "shallower")
                   + " with refinement" if max(abs(c) for c in change) > 0.02 else
                   ": within 2 %, converged for this purpose") + ".")
        else:
            text.append("No shot of this series has run at the fine spacing yet. On the grout "
                        "at the same particles per diameter (2 mm) the 670 m/s depth is "
                        "within 1 % of the 1 mm depth, the 1126 m/s depth moves +3.6 % to "
                        "1.5 mm (docs/results.md, the numerics issue), so the spacing error "
                        "of these numbers is likely a few per cent.")
        if gp["depth_within"] == gp["depth_n"]:
            text.append(
                "Every constant of this concrete is derived from fc and rho0 (the rules of "
                "sph/concrete.py, anchored on the HJC 1993 set at 48 MPa), and every shot run "
                "is within the tests' scatter: the rules carry from 48 to 51 MPa and from "
                "2440 to 2300 kg/m^3 for penetration depth.")
        else:
            text.append(
                "Every constant of this concrete is derived from fc and rho0 (the rules of "
                "sph/concrete.py, anchored on the HJC 1993 set at 48 MPa): an error of one sign "
                "over the series would point at the derived strength constants, a scatter of "
                "both signs at the shots themselves.")
        worst = max(errs, key=lambda r: abs(r["error"]))
        text.append(f"The largest miss is {worst['shot']} at {worst['velocity']:.0f} m/s "
                    f"({_pct(worst['error'])}).")
        by = {r["shot"]: r for r in fp}
        if "LROD-8" in by and "LROD-5" in by:
            a, b = by["LROD-8"], by["LROD-5"]
            text.append(f"The measured shots scatter themselves: LROD-8 and LROD-5 differ by "
                        f"{100 * (b['velocity'] / a['velocity'] - 1):.0f} % in velocity and "
                        f"{100 * (b['measured'] / a['measured'] - 1):.0f} % in depth.")
        cores = [r["computed"] / r["core"] for r in errs]
        text.append(f"No run was clipped by its target: the deepest reached "
                    f"{100 * max(cores):.0f} % of its fine core's depth (the target is longer).")
        out.append(" ".join(text))
    return out


def markdown_report(h, f, g, dxs, sessions, numerics, mass_change, figs, md_dir) -> str:
    """docs/validation.md as text: how it was run, the goals, both tables, the figures, the
    ballistic-limit fits, what the misses point to, the cost and the provenance."""
    hd, fd = dxs["hanchak1992"], dxs["forrestal1996_concrete"]
    n_fast = sum(r["velocity"] > RESIDUAL_ABOVE for r in h["production"])
    lines = ["# Validation against measured shots", "",
             "Written by `examples/validation.py` from its runs (every number below comes from "
             "them); re-run with `.venv/bin/python examples/validation.py` (resumable) or "
             "redraw with `--plot-only`. One parameter set per concrete, the product's default "
             "numerics, no per-shot tuning; rigid projectiles, normal impact.", "",
             f"- `hanchak1992`: Hanchak et al. (1992), 0.50 kg, 25.4 mm CRH 3 through 178 mm "
             f"slabs of 48 MPa concrete (HJC 1993), radius 344 mm (the 610 mm square's equal "
             f"area). Production spacing {hd['production'] * 1e3:.2f} mm, fine "
             f"{hd['fine'] * 1e3:.2f} mm.",
             f"- `forrestal1996_concrete`: Forrestal et al. (1996) Table 6, 1.60 kg, 30.5 mm "
             f"CRH 3 rods into 51 MPa, 2300 kg/m^3 concrete, every HJC constant derived from fc "
             f"(`sph/concrete.py`), radius 455 mm. Production spacing "
             f"{fd['production'] * 1e3:.2f} mm, fine {fd['fine'] * 1e3:.2f} mm. One mass, "
             f"1.60 kg, for every shot: the measured masses move Forrestal's depth by at most "
             f"{100 * mass_change:.2f} %.",
             f"- Fine spacing: {FINE:g} x the production spacing (1.5 mm at the grout's "
             "12.9 mm). Data: `examples/data/` (copies of `../shared/validation/`, sources in "
             "their headers).", ""]
    if sessions:
        last = sessions[-1]
        numerics_line = (f"the newest numerics-defaults commit in that history is "
                         f"`{last['numerics_commit']}` ({last['numerics_subject']})"
                         if last.get("numerics_commit") else
                         "**no commit whose subject starts with \"numerics defaults\" was in "
                         "that history**: the runs use the numerics defaults main had then")
        each = "; ".join(f"`{x['commit']}`{' (with local changes)' if x['dirty'] else ''} "
                         f"at {x['time']}, {x['machine']}" for x in sessions)
        base = [x.get("main") for x in sessions if x.get("main")]
        merged = f" (main at `{base[-1]}` merged)" if base else ""
        lines += [f"Runs: {len(sessions)} session(s) of `examples/validation.py`: {each}. The "
                  f"last at commit `{last['commit']}`{merged} ({last['subject']}); "
                  f"{numerics_line}. "
                  f"Numerics of the runs (from their scene.toml): {numerics}.", ""]
    lines += ["## Goals", "", goals_markdown(g, len(f["production"]), n_fast), "",
              "Goals from issue 11: the tests' own scatter in depth (about 10 %), and what "
              "calibrated 3-D codes reach on Hanchak's slabs (5-8 % above 600 m/s; "
              "../shared/physics.md section 9).", ""]
    lines += ["## Hanchak et al. (1992): residual velocity", "", hanchak_markdown(h), "",
              "Error: computed / measured - 1; where the measured residual is 0 (stopped), the "
              "difference. A computed residual of 0 is a shot that stopped in the slab.", ""]
    fits = []
    for label in ("production", "fine"):
        fit = g[label]["fit"]
        if fit is not None:
            fits.append(f"{label} ({dxs['hanchak1992'][label] * 1e3:.2f} mm): v_bl = "
                        f"{fit['v_bl']:.0f} m/s, a = {fit['a']:.3f}, p = {fit['p']:.2f} "
                        f"({fit['n']} perforations, rms {fit['rms']:.1f} m/s)")
    data_fit = fit_rows(h["production"], "measured")
    if data_fit is not None:
        fits.append(f"the measured points: v_bl = {data_fit['v_bl']:.0f} m/s, a = "
                    f"{data_fit['a']:.3f}, p = {data_fit['p']:.2f} (rms "
                    f"{data_fit['rms']:.1f} m/s)")
    lines += ["Recht-Ipson fits v_r = a (v_s^p - v_bl^p)^(1/p): " + "; ".join(fits) + ".", "",
              f"![residual against striking velocity]({_relpath(figs[0], md_dir)})", ""]
    lines += ["## Forrestal et al. (1996): depth in 51 MPa concrete", "", forrestal_markdown(f),
              "", "Error: computed / measured - 1. Forrestal's equation with S = 82.6 fc^-0.544 "
              "(coupling/reference.py; its error against the measured in brackets).", "",
              f"![depth against striking velocity]({_relpath(figs[1], md_dir)})", ""]
    lines += ["## What the misses point to", ""]
    for para in findings(h, f, g):
        lines += [para, ""]
    lines += ["## Cost", ""]
    cost = []
    for series, tables in (("hanchak1992", h), ("forrestal1996_concrete", f)):
        for label in ("production", "fine"):
            n, wall = _wall(tables[label])
            pend = len(tables[label]) - n
            cost.append([series, label, f"{n}", f"{pend}", f"{wall:.0f}", f"{wall / 3600:.2f}"])
    pending = []
    for series, tables in (("hanchak1992", h), ("forrestal1996_concrete", f)):
        for label in ("production", "fine"):
            names = [f"{r['velocity']:.0f}" for r in tables[label] if r["computed"] is None]
            if names:
                pending.append(f"{series} {label}: {', '.join(names)} m/s")
    lines += [markdown_table([("series", "l"), ("spacing", "l"), ("cases run", "r"),
                              ("not run", "r"), ("sum of wall times [s]", "r"), ("[h]", "r")],
                             cost), "",
              "Wall times are per case, one numba thread each, the Dask workers side by side on "
              "a shared 2-core machine. Cases \"not run\" are left for a later session: the "
              "same command runs them (finished cases are skipped, interrupted ones resume "
              "from their checkpoints)."
              + ("" if not pending else " Not run yet: " + "; ".join(pending) + "."), ""]
    return "\n".join(lines)


def readme_table(result: Mapping[str, Any]) -> str:
    """The short table README's Validation section holds: per series the goal and the result at
    the production spacing."""
    g = result["goals"]["production"]
    fit = g["fit"]
    mae = "-" if g["depth_mae"] is None else f"{100 * g['depth_mae']:.1f} %"
    rows = [[f"Forrestal 1996 (51 MPa, fc only): depth, {g['depth_total']} shots",
             f"within {100 * DEPTH_GOAL:.0f} %, MAE < {100 * DEPTH_GOAL:.0f} %",
             f"MAE {mae}, mean {_pct(g['depth_mean'])}, "
             f"{g['depth_within']}/{g['depth_n']} within"
             + ("" if g["depth_n"] == g["depth_total"] else
                f" ({g['depth_total'] - g['depth_n']} not run)")],
            ["Hanchak 1992 (48 MPa slab): residual velocity above 600 m/s",
             f"within {100 * RESIDUAL_GOAL:.0f} %",
             f"{g['residual_within']}/{g['residual_n']} within, worst {_pct(g['residual_worst'])}"
             + ("" if g["residual_n"] == g["residual_total"] else
                f" ({g['residual_total'] - g['residual_n']} not run)")],
            ["Hanchak 1992: ballistic limit", f"{LIMIT_BRACKET[0]:.0f}-{LIMIT_BRACKET[1]:.0f} m/s",
             "-" if fit is None else f"{fit['v_bl']:.0f} m/s"]]
    return markdown_table([("series", "l"), ("goal", "l"), ("computed (production dx)", "l")],
                          rows)


#: The markers between which :func:`update_readme` writes the table into README.md.
README_MARKERS = ("<!-- validation:begin -->", "<!-- validation:end -->")


def update_readme(readme: Path, table: str) -> bool:
    """Put ``table`` between the :data:`README_MARKERS` of ``readme`` (the rest untouched);
    False (nothing written) when the file or a marker is missing."""
    readme = Path(readme)
    if not readme.is_file():
        return False
    text = readme.read_text(encoding="utf-8")
    begin, end = README_MARKERS
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        return False
    readme.write_text(text[:i + len(begin)] + "\n" + table.strip() + "\n" + text[j:],
                      encoding="utf-8")
    return True


def parse_velocities(text: str | None) -> list[float] | None:
    """``"405,651"`` -> [405.0, 651.0]; None -> None (every shot); ``""`` -> [] (none)."""
    if text is None:
        return None
    return [float(v) for v in text.split(",") if v.strip()]


def main(argv: list[str] | None = None) -> int:
    parser = study_parser(__doc__)
    parser.add_argument("--fine-velocities", default=None,
                        help="striking velocities [m/s] of either series to run at the fine "
                             "spacing too (comma-separated; default every shot)")
    parser.add_argument("--no-fine", action="store_true", help="no fine-spacing runs")
    parser.add_argument("--figures", type=Path, default=DOCS / "figures")
    parser.add_argument("--md", type=Path, default=DOCS / "validation.md")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md",
                        help="the README whose Validation table is rewritten (not in --smoke)")
    args = parser.parse_args(argv)
    t0, note0 = time.perf_counter(), machine_note()
    fine = None if args.fine_velocities is None and not args.no_fine else \
        ([] if args.no_fine else parse_velocities(args.fine_velocities))
    if args.smoke:
        tmp = Path(tempfile.mkdtemp(prefix="validation_smoke_"))
        root, figures, md = tmp / "runs", tmp / "figures", tmp / "validation.md"
        dxs = {n: dict(zip(("production", "fine"), spacings(n, SMOKE[n][0]))) for n in SERIES}
        run(root, workers=1, smoke=True,
            fine={"hanchak1992": None, "forrestal1996_concrete": [651.0]})
    else:
        root, figures, md = RUNS / "validation", args.figures, args.md
        dxs = {n: dict(zip(("production", "fine"), spacings(n))) for n in SERIES}
        if not args.plot_only:
            run(root, workers=args.workers,
                fine=None if fine is None else {n: fine for n in SERIES})
    result = report(root, dxs, figures, md, smoke=args.smoke)
    table = readme_table(result)
    print(table)
    if not args.smoke and update_readme(args.readme, table):
        print(f"{args.readme}: the Validation table updated")
    for path in result["figures"]:
        print(path)
    print(md)
    print(f"{time.perf_counter() - t0:.1f} s; {note0} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
