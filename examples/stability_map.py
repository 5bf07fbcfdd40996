"""Where the coupled run stays stable: velocity x particle spacing x CFL, and the extreme cases.

Question
    For which striking velocities, finest particle spacings dx and CFL numbers does a coupled
    run (Forrestal's projectile into the paper's HJC concrete, the product's default numerics
    otherwise) complete without going ``unstable``, with no SPH particle inside the projectile
    and a bounded energy error? And what happens at the extremes: very low velocity (the
    projectile stops at a small depth), very high velocity (2000-3000 m/s, rigid and elastic),
    fine spacing (convergence of the early deceleration), the largest CFL, a target thinner
    than the depth (perforation and residual velocity)?

Command
    ``.venv/bin/python examples/stability_map.py [STUDY ...] [--smoke]``

    STUDY is any of ``map`` (the default), ``map_elastic``, ``whole``, ``cfl``, ``low``,
    ``high``, ``spacing``, ``perforation`` or ``all``. Each study prints a Markdown table and its
    wall time, and saves its rows as JSON in ``runs/extremes/<study>.json``; ``map`` also draws
    ``docs/figures/stability_map.png`` (``map_elastic``: ``stability_map_elastic.png``),
    ``whole`` runs whole shots (or 300 us windows at 2000-3000 m/s, :data:`WHOLE_DEEP`) at the
    map's corners, and ``perforation`` renders the exit crater to
    ``docs/figures/stability_perforation.png``. Runs are sequential, one numba thread, no
    frames (except ``perforation``). ``--smoke``: two 10 us cases at 4 mm, a few seconds, in a
    temporary directory (nothing under docs/ is touched).

Classification (:func:`classify`)
    ``unstable``: the run ended with status ``unstable`` (a non-finite value, a particle out of
    all bounds or a collapsed time step); ``inside``: a particle centre was inside the
    projectile at some step (``Simulation.last_contact.n_inside > 0``); ``energy``: it completed but ``summary["energy_error"]`` exceeds
    :data:`ENERGY_LIMIT`; ``stable`` otherwise.

Measured numbers, wall times and the conclusions: docs/stability.md. Units: SI throughout.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import markdown_table  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "runs" / "extremes"
FIGURES = ROOT / "docs" / "figures"

#: an energy error above this fraction of the initial kinetic energy counts as failed [-]
ENERGY_LIMIT = 0.03

#: every case: one thread, no frames, no checkpoints, no picture
BASE = {"numerics.threads": 1, "output.frames": 0, "output.render": False,
        "output.checkpoint_every": 0.0}

#: the map's fixed window and target: 60 us of early penetration into a 0.3 m x 0.08 m
#: uniform target (deep enough for 3000 m/s x 60 us = 0.18 m)
MAP_WINDOW = {"numerics.end_time": 6e-5, "target.thickness": 0.3, "target.radius": 0.08,
              "target.grading": 1}
MAP_VELOCITIES = (100.0, 670.0, 1126.0, 2000.0, 3000.0)
MAP_DX = (0.004, 0.003, 0.002)
MAP_CFL = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8)
#: the elastic map: the projectile's default 1 mm mesh (as the high-velocity tests use)
MAP_ELASTIC = {"projectile.model": "elastic", "projectile.mesh_size": 0.001}

#: whole shots at the map's corners: auto-sized target and auto end time up to 1126 m/s ...
#: (in the order they run: the fast ones, where the new wall and switch are most at risk, first)
WHOLE_VELOCITIES = (3000.0, 2000.0, 670.0, 100.0, 1126.0)
WHOLE_CFL = (0.3, 0.8)
#: ... and at 2000-3000 m/s (whole shots of 1.5-2 m do not fit the machine) a fixed uniform-core
#: target 1.2 m deep, 0.2 m in radius (15 d, the auto radius), graded outside the core, for the
#: first 300 us (3000 m/s x 300 us = 0.9 m)
WHOLE_DEEP = {"target.thickness": 1.2, "target.radius": 0.2, "target.core_depth": 1.2,
              "numerics.end_time": 3e-4}
#: the extra spacing: 3 mm at these velocities
WHOLE_3MM_VELOCITIES = (1126.0, 3000.0)

#: the largest ``numerics.cfl`` a scene accepts (coupling/sections.py) [-]
CFL_GUARD = 0.8

#: the CFL study: the full 670 m/s shot at 4 mm (auto-sized graded target, auto end time)
CFL_VALUES = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)

#: the spacing study: the first 40 us at 670 m/s in a small graded target
SPACING_DX = (0.004, 0.003, 0.002, 0.001, 0.0005)
SPACING_WINDOW = {"numerics.end_time": 4e-5, "target.thickness": 0.1, "target.radius": 0.05,
                  "target.grading": 2, "target.core_radius": 0.02, "target.core_depth": 0.05}

#: the high-velocity cases: 50 us, 4 mm, the map's target
HIGH_VELOCITIES = (2000.0, 3000.0)
HIGH_WINDOW = {"numerics.end_time": 5e-5, "target.thickness": 0.3, "target.radius": 0.08,
               "target.grading": 1, "target.dx": 0.004, "projectile.mesh_size": 0.002}

#: the perforation case: 670 m/s into a 0.1 m slab (about a third of the depth at 4 mm)
PERFORATION = {"impact.velocity": 670.0, "target.dx": 0.004, "target.thickness": 0.1,
               "target.radius": 0.1, "target.grading": 1, "numerics.end_time": 1e-3}


# --------------------------------------------------------------------------------------------
# one case
# --------------------------------------------------------------------------------------------

def scene_for(values: Mapping[str, Any], scene: str = "forrestal"):
    """The resolved scene ``scene`` with :data:`BASE` and ``values`` (``{"section.key": v}``).

    A ``numerics.cfl`` above the scene's guard :data:`CFL_GUARD` (0.8) is set on the resolved
    scene directly (``sph.target.SPHNumerics`` accepts up to 1): the CFL study probes past the
    guard to show where the run actually breaks. Nothing else bypasses the scene's checks.
    """
    from dataclasses import replace

    from coupling.scene import load_scene

    values = {**BASE, **dict(values)}
    cfl = values.get("numerics.cfl")
    beyond = cfl is not None and cfl > CFL_GUARD
    if beyond:        # past the scene's guard: set on the resolved scene (sph allows up to 1)
        values.pop("numerics.cfl")
    sc = load_scene(scene).with_values(values).resolved()
    if beyond:
        sc = replace(sc, numerics=replace(sc.numerics, cfl=float(cfl)))
    return sc


def run_case(values: Mapping[str, Any], scene: str = "forrestal", at_time: float | None = None,
             out_dir: Path | None = None) -> dict[str, Any]:
    """Run one case step by step and return its row (SI).

    values: scene overrides; at_time: also record the nose depth and velocity at the first
    step at or after this time [s] (``depth_at_m``, ``velocity_at_m_s``); out_dir: write a run
    directory with ``coupling.simulation.run_scene`` instead (frames as the scene says; the
    per-step inside count is then not tracked and ``max_inside_per_step`` is None).

    The row holds the scene's velocity, dx, CFL and model, the summary's status, message,
    depth, final velocity, energy and momentum errors, particles, steps, wall time, the largest
    ``Simulation.last_contact.n_inside`` over all steps, the end-of-run
    ``particles_inside_projectile``, the smallest and first time steps, and :func:`classify`.
    """
    from coupling.simulation import Simulation, run_scene

    sc = scene_for(values, scene)
    t0 = time.perf_counter()
    max_inside: int | None = 0
    depth_at = vel_at = None
    dt_min = math.inf
    if out_dir is not None:
        summary = run_scene(sc, out_dir, progress=False)
        max_inside = None
    else:
        sim = Simulation(sc)
        for _ in sim.frames(every=1):
            max_inside = max(max_inside, int(sim.last_contact.n_inside))
            dt_min = min(dt_min, sim.dt_last)
            if at_time is not None and depth_at is None and sim.t >= at_time:
                depth_at, vel_at = sim.nose()
        summary = sim.summary()
    wall = time.perf_counter() - t0
    row = {
        "velocity_m_s": float(sc.impact.velocity), "dx_m": float(sc.target.dx),
        "cfl": float(sc.numerics.cfl), "model": sc.projectile.model,
        "wall": sc.numerics.wall, "thickness_m": float(sc.target.thickness),
        "end_time_s": float(sc.numerics.end_time),
        "status": summary["status"], "message": summary["message"],
        "depth_m": summary["penetration_depth_m"], "reference_depth_m": summary["reference_depth_m"],
        "final_velocity_m_s": summary["final_velocity_m_s"],
        "residual_velocity_m_s": summary["residual_velocity_m_s"],
        "energy_error": summary["energy_error"], "momentum_error": summary["momentum_error"],
        "n_particles": summary["n_particles"], "n_steps": summary["n_steps"],
        "time_s": summary["time_s"], "wall_s": wall,
        "max_inside_per_step": max_inside,
        "inside_at_end": summary["particles_inside_projectile"],
        "dt_min_s": dt_min if math.isfinite(dt_min) else None,
        "depth_at_m": depth_at, "velocity_at_m_s": vel_at,
    }
    row["class"] = classify(row)
    return row


def classify(row: Mapping[str, Any], energy_limit: float = ENERGY_LIMIT) -> str:
    """``"unstable"``, ``"energy"`` or ``"stable"`` (see the module docstring)."""
    if row["status"] == "unstable":
        return "unstable"
    if (row.get("max_inside_per_step") or 0) > 0 or row.get("inside_at_end", 0) > 0:
        return "inside"
    err = row.get("energy_error")
    if err is None or not math.isfinite(err) or err > energy_limit:
        return "energy"
    return "stable"


# --------------------------------------------------------------------------------------------
# estimates
# --------------------------------------------------------------------------------------------

def _forrestal_terms(sc) -> tuple[float, float, float, float, float, float]:
    """(m, d, N*, S fc, rho, V1^2 factor) of Forrestal's model for a scene's projectile/target."""
    from coupling.reference import forrestal_nstar, forrestal_s

    rho, fc, _ = sc.target.density_and_strength()
    p = sc.projectile
    return (p.effective_mass(), p.diameter, forrestal_nstar(p.crh), forrestal_s(fc) * fc, rho,
            0.5 * math.pi * p.diameter ** 3)


def tunnel_velocity(sc, velocity: float, depth: float, strength_scale: float = 1.0) -> float:
    """Forrestal's projectile velocity [m/s] when the nose tip is at ``depth`` [m] (>= 2 d).

    The tunnel force ``F = (pi d^2/4)(S fc + N* rho V^2)`` gives
    ``d(V^2)/dz = -(pi d^2 / 2m)(S fc + N* rho V^2)``, so ``V^2 + A`` decays as
    ``exp(-B (z - 2d))`` with ``A = S fc / (N* rho)``, ``B = pi d^2 N* rho / (2 m)``, from
    ``V1^2`` at ``z = 2 d`` (coupling/reference.py). ``strength_scale`` multiplies ``S fc``
    (see :func:`fitted_strength_scale`). Returns 0 when the projectile stops before ``depth``.
    """
    m, d, nstar, sfc, rho, d3 = _forrestal_terms(sc)
    sfc *= strength_scale
    v1_sq = (m * velocity ** 2 - d3 * sfc) / (m + d3 * nstar * rho)
    if v1_sq <= 0.0 or depth < 2.0 * d:
        raise ValueError(f"depth = {depth:g} m must be >= 2 d and the velocity above the "
                         "nose-burial threshold")
    a = sfc / (nstar * rho)
    b = math.pi * d ** 2 * nstar * rho / (2.0 * m)
    v_sq = (v1_sq + a) * math.exp(-b * (depth - 2.0 * d)) - a
    return math.sqrt(max(v_sq, 0.0))


def fitted_strength_scale(sc, velocity: float, depth: float) -> float:
    """The factor on S fc for which Forrestal's depth at ``velocity`` equals ``depth`` [-]
    (a calibration of the analytic model to this code's own semi-infinite depth)."""
    from scipy.optimize import brentq

    from coupling.reference import forrestal_depth

    m, d = _forrestal_terms(sc)[:2]
    rho_, fc, _ = sc.target.density_and_strength()

    def gap(k: float) -> float:
        # forrestal_depth takes fc; S fc scales with fc^0.456, so scale fc by k^(1/0.456)
        return forrestal_depth(velocity, m, d, sc.projectile.crh, rho_, fc * k ** (1 / 0.456)) - depth

    return brentq(gap, 0.05, 20.0)


# --------------------------------------------------------------------------------------------
# studies
# --------------------------------------------------------------------------------------------

def _run_all(cases: Iterable[dict[str, Any]], label: str, **kw) -> list[dict[str, Any]]:
    """Run the cases one by one, printing a line per case and appending each row to
    ``runs/extremes/<label>.jsonl`` as it completes (a long study interrupted keeps its rows)."""
    rows = []
    log = RUNS / f"{label}.jsonl"
    for values in cases:
        row = run_case(values, **kw)
        rows.append(row)
        if log.parent.is_dir():
            with open(log, "a") as fh:
                fh.write(json.dumps(row) + "\n")
        print(f"  [{label}] v={row['velocity_m_s']:g} dx={row['dx_m'] * 1e3:g}mm "
              f"cfl={row['cfl']:g} {row['model']}: {row['status']} ({row['class']}) "
              f"depth={row['depth_m'] * 1e3:.1f}mm E_err={row['energy_error']:.3g} "
              f"{row['wall_s']:.1f}s", flush=True)
    return rows


def study_map(velocities=MAP_VELOCITIES, dxs=MAP_DX, cfls=MAP_CFL, window=MAP_WINDOW,
              label: str = "map"):
    """The stability map: every (velocity, dx, cfl) for the fixed window :data:`MAP_WINDOW`."""
    cases = [{**window, "impact.velocity": v, "target.dx": dx, "numerics.cfl": c}
             for v in velocities for dx in dxs for c in cfls]
    return _run_all(cases, label)


def study_map_elastic(velocities=MAP_VELOCITIES, dxs=MAP_DX, cfls=MAP_CFL, window=MAP_WINDOW):
    """The stability map with the elastic projectile (1 mm mesh, :data:`MAP_ELASTIC`)."""
    return study_map(velocities, dxs, cfls, {**window, **MAP_ELASTIC}, label="map_elastic")


def whole_cases(velocities=WHOLE_VELOCITIES, cfls=WHOLE_CFL, models=("rigid", "elastic"),
                dx3_velocities=WHOLE_3MM_VELOCITIES) -> list[dict[str, Any]]:
    """The whole-shot cases, most telling first (a study cut short keeps those): at 2 mm every
    velocity (in the order of ``velocities``), rigid at each CFL and elastic at the first, then
    3 mm at ``dx3_velocities`` the same way, then elastic at the other CFLs (an elastic
    projectile's step is its own FE limit, which the CFL does not set: the 60 us elastic map
    takes the same steps at every CFL). :data:`WHOLE_DEEP` from 2000 m/s up."""
    order = list(velocities)
    first, rest = [], []
    for dx, vs in ((0.002, order), (0.003, [v for v in order if v in dx3_velocities])):
        for v in vs:
            for model in models:
                for k, c in enumerate(cfls):
                    case = {"impact.velocity": v, "target.dx": dx, "numerics.cfl": c,
                            "projectile.model": model}
                    if v >= 2000.0:
                        case.update(WHOLE_DEEP)
                    (first if model == "rigid" or k == 0 else rest).append(case)
    return first + rest


def study_whole(cases: Sequence[Mapping[str, Any]] | None = None):
    """Whole shots (300 us at 2000-3000 m/s) at the map's corners (:func:`whole_cases`)."""
    return _run_all(whole_cases() if cases is None else cases, "whole")


def study_cfl(cfls=CFL_VALUES, extra: Mapping[str, Any] | None = None):
    """The full 670 m/s shot at 4 mm for each CFL."""
    base = {"impact.velocity": 670.0, "target.dx": 0.004, **(extra or {})}
    return _run_all([{**base, "numerics.cfl": c} for c in cfls], "cfl")


def study_low(velocities=(50.0, 100.0), extra: Mapping[str, Any] | None = None):
    """Full shots at 4 mm at very low velocity (auto-sized target, auto end time)."""
    return _run_all([{"impact.velocity": v, "target.dx": 0.004, **(extra or {})}
                     for v in velocities], "low")


def study_high(velocities=HIGH_VELOCITIES, models=("rigid", "elastic"),
               window=HIGH_WINDOW):
    """50 us at 4 mm at very high velocity, rigid and elastic (mesh 2 mm)."""
    return _run_all([{**window, "impact.velocity": v, "projectile.model": m}
                     for v in velocities for m in models], "high")


def study_spacing(dxs=SPACING_DX, window=SPACING_WINDOW, at_time: float = 3e-5):
    """The first 40 us at 670 m/s: nose depth and velocity at ``at_time`` for each dx."""
    return _run_all([{**window, "impact.velocity": 670.0, "target.dx": dx} for dx in dxs],
                    "spacing", at_time=at_time)


def study_perforation(values=PERFORATION, root: Path = RUNS, render: bool = True,
                      frames: int = 20) -> list[dict[str, Any]]:
    """The thin-slab shot with frames; the residual velocity against two estimates; the exit
    crater rendered to docs/figures/stability_perforation.png (when ``render``)."""
    from coupling.render import render_run

    out = Path(root) / "perforation"
    if out.exists():
        import shutil
        shutil.rmtree(out)
    vals = {**values, "output.frames": frames}
    row = run_case(vals, out_dir=out)
    sc = scene_for(vals)
    h = float(sc.target.thickness)
    v0 = float(sc.impact.velocity)
    row["estimate_forrestal_m_s"] = tunnel_velocity(sc, v0, h)
    # the same model with S fc fitted to this code's semi-infinite depth at the same dx
    semi = run_case({"impact.velocity": v0, "target.dx": values["target.dx"]})
    k = fitted_strength_scale(sc, v0, semi["depth_m"])
    row["semi_infinite_depth_m"] = semi["depth_m"]
    row["strength_scale"] = k
    row["estimate_fitted_m_s"] = tunnel_velocity(sc, v0, h, strength_scale=k)
    if render:
        png = render_run(out, field="damage", frame=-1,
                         out_png=FIGURES / "stability_perforation.png", crop=True)
        row["png"] = None if png is None else str(png)
    print(f"  [perforation] {row['status']}: residual {row['residual_velocity_m_s']} m/s, "
          f"estimates {row['estimate_forrestal_m_s']:.0f} (Forrestal) / "
          f"{row['estimate_fitted_m_s']:.0f} (fitted, k = {k:.3g}) m/s", flush=True)
    return [row]


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------

COLUMNS = (("velocity_m_s", "v [m/s]", "{:g}"), ("dx_m", "dx [mm]", "{:.3g}", 1e3),
           ("cfl", "CFL", "{:g}"), ("model", "model", "{}"), ("status", "status", "{}"),
           ("class", "class", "{}"), ("depth_m", "depth [mm]", "{:.1f}", 1e3),
           ("final_velocity_m_s", "v_end [m/s]", "{:.0f}"),
           ("energy_error", "energy err", "{:.2e}"), ("max_inside_per_step", "inside", "{}"),
           ("n_particles", "particles", "{}"), ("n_steps", "steps", "{}"),
           ("wall_s", "wall [s]", "{:.1f}"))


def markdown(rows: Sequence[Mapping[str, Any]], extra: Sequence[tuple] = ()) -> str:
    """The rows as a Markdown table (the :data:`COLUMNS` plus ``extra``)."""
    cols = list(COLUMNS) + list(extra)

    def cell(r: Mapping[str, Any], c: tuple) -> str:
        v = r.get(c[0])
        return "-" if v is None else c[2].format(v * c[3] if len(c) > 3 else v)

    return markdown_table([(c[1], "l") for c in cols], ([cell(r, c) for c in cols] for r in rows))


def map_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The map as a Markdown grid: a row per (velocity, dx), a column per CFL; each cell is the
    class, the energy error in % and, for ``inside``, the largest count per step."""
    cfls = sorted({r["cfl"] for r in rows})
    keys = sorted({(r["velocity_m_s"], r["dx_m"]) for r in rows}, key=lambda k: (k[0], -k[1]))
    cell = {(r["velocity_m_s"], r["dx_m"], r["cfl"]): r for r in rows}
    def text(r: Mapping[str, Any] | None) -> str:
        if r is None:
            return "-"
        if r["class"] == "inside":
            return f"**inside ({r['max_inside_per_step']})** {100 * r['energy_error']:.2f} %"
        return f"{r['class']} {100 * r['energy_error']:.2f} %"

    columns = [("v [m/s]", "l"), ("dx [mm]", "l")] + [(f"CFL {c:g}", "l") for c in cfls]
    return markdown_table(columns, ([f"{v:g}", f"{dx * 1e3:g}"]
                                    + [text(cell.get((v, dx, c))) for c in cfls]
                                    for v, dx in keys))


def plot_map(rows: Sequence[Mapping[str, Any]], png: Path, title: str = "rigid") -> Path:
    """One panel per velocity: CFL (x) against dx (y); the marker says the class, the number
    under it the energy error in %."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vels = sorted({r["velocity_m_s"] for r in rows})
    fig, axes = plt.subplots(1, len(vels), figsize=(3.2 * len(vels), 3.6), sharey=True,
                             squeeze=False, layout="constrained")
    style = {"stable": ("o", "tab:green"), "energy": ("s", "tab:orange"),
             "inside": ("D", "tab:purple"), "unstable": ("X", "tab:red")}
    for ax, v in zip(axes[0], vels):
        for r in (r for r in rows if r["velocity_m_s"] == v):
            mk, col = style[r["class"]]
            ax.scatter(r["cfl"], r["dx_m"] * 1e3, marker=mk, color=col, s=90)
            err = r["energy_error"]
            txt = "nan" if err is None or not math.isfinite(err) else f"{100 * err:.2f}"
            ax.annotate(txt, (r["cfl"], r["dx_m"] * 1e3), textcoords="offset points",
                        xytext=(0, -14), ha="center", fontsize=7)
        ax.set_title(f"{v:g} m/s")
        ax.set_xlabel("CFL")
        ax.set_xlim(0.0, 0.9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("dx [mm]")
    axes[0][0].set_ylim(min(r["dx_m"] for r in rows) * 1e3 - 0.7,
                        max(r["dx_m"] for r in rows) * 1e3 + 0.5)
    handles = [axes[0][0].scatter([], [], marker=mk, color=col, label=cls)
               for cls, (mk, col) in style.items()]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(style), fontsize=8,
               frameon=False)
    fig.suptitle(f"stability map, {title} projectile, 60 µs windows (number: energy error, %)",
                 fontsize=9)
    from examples.common import save_figure

    return save_figure(fig, png, dpi=110)


def _map_figure(name: str, rows: Sequence[Mapping[str, Any]]) -> Path:
    """docs/figures/stability_map.png (``map``) or stability_map_elastic.png (``map_elastic``)."""
    elastic = name == "map_elastic"
    png = FIGURES / ("stability_map_elastic.png" if elastic else "stability_map.png")
    return plot_map(rows, png, title="elastic" if elastic else "rigid")


STUDIES = ("map", "map_elastic", "whole", "cfl", "low", "high", "spacing", "perforation")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("studies", nargs="*", metavar="STUDY",
                    help=f"any of {', '.join(STUDIES)} or all (default: map)")
    ap.add_argument("--smoke", action="store_true", help="two 10 us cases, a few seconds")
    ap.add_argument("--replot", action="store_true",
                    help="redraw the map figures from runs/extremes/<study>.json, run nothing")
    args = ap.parse_args(argv)
    bad = [s for s in args.studies if s not in STUDIES + ("all",)]
    if bad:
        ap.error(f"unknown study {bad[0]!r}: choose from {', '.join(STUDIES)}, all")
    from examples.common import machine_note

    if args.smoke:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            window = {**MAP_WINDOW, "numerics.end_time": 1e-5, "target.thickness": 0.06,
                      "target.radius": 0.04}
            rows = study_map(velocities=(670.0,), dxs=(0.004,), cfls=(0.3, 0.8), window=window)
            plot_map(rows, Path(tmp) / "stability_map.png")
            print(markdown(rows))
            print(f"smoke: {time.perf_counter() - t0:.1f} s wall ({machine_note()})")
        return 0
    studies = args.studies or ["map"]
    studies = STUDIES if "all" in studies else studies
    if args.replot:
        for name in (s for s in studies if s in ("map", "map_elastic")):
            rows = json.loads((RUNS / f"{name}.json").read_text())
            print("figure:", _map_figure(name, rows))
        return 0
    RUNS.mkdir(parents=True, exist_ok=True)
    for name in studies:
        t0 = time.perf_counter()
        (RUNS / f"{name}.jsonl").unlink(missing_ok=True)
        rows = globals()[f"study_{name}"]()
        wall = time.perf_counter() - t0
        (RUNS / f"{name}.json").write_text(json.dumps(rows, indent=1))
        extra = ()
        if name == "spacing":
            extra = (("depth_at_m", "depth@30us [mm]", "{:.2f}", 1e3),
                     ("velocity_at_m_s", "v@30us [m/s]", "{:.1f}"))
        elif name == "perforation":
            extra = (("residual_velocity_m_s", "v_res [m/s]", "{:.0f}"),
                     ("estimate_forrestal_m_s", "Forrestal est.", "{:.0f}"),
                     ("estimate_fitted_m_s", "fitted est.", "{:.0f}"))
        elif name == "whole":
            extra = (("thickness_m", "target [m]", "{:.2f}"), ("wall", "wall", "{}"),
                     ("time_s", "t_end [ms]", "{:.3f}", 1e3),
                     ("dt_min_s", "dt_min [ns]", "{:.1f}", 1e9))
        elif name in ("low", "cfl"):
            extra = (("reference_depth_m", "Forrestal [mm]", "{:.1f}", 1e3),)
        print(f"\n### {name}\n\n{markdown(rows, extra)}\n\n"
              f"{name}: {wall:.0f} s wall ({machine_note()})\n", flush=True)
        if name in ("map", "map_elastic"):
            print(map_table(rows) + "\n")
            print("figure:", _map_figure(name, rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
