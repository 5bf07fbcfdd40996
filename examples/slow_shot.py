"""What stops a slow projectile in the model: the viscosity's floor or the concrete?

Question
    Without the Cullen & Dehnen switch's floor ``numerics.alpha_min`` (or with the floor asleep in
    shear, ``numerics.alpha_floor = "balsara"``) a slow shot such as Hanchak's slab at 150 m/s
    no longer stops by its end time (docs/results.md, "The viscosity's floor"). Is the floor
    damping a ringing of the target, or is it a resistance that the crushed concrete lacks?
    Each variant runs the same scene to its end time; the history gives the velocity and the
    contact force against depth, and a snapshot at ``--snapshot`` seconds gives the material
    ahead of and beside the nose: the mean pressure, damage and von Mises stress of the
    particles within d/2 of the axis and one diameter d ahead of the tip ("ahead"), and within
    1 d of the axis and 2 d behind the tip ("beside"), and the target's kinetic energy within
    3 d of the projectile (the ringing, if any).

Variants (scene keys on top of ``--set``)
    default; the Balsara floor; no floor (``numerics.alpha_min = 0``); and each of the last and
    the first with HJC's damage off in effect (``target.material.D1 = 10``, ``efmin = 10``:
    the strain to fracture 10 or more, so D grows by a tenth of the plastic strain; at 150 m/s
    the material beside the nose reaches D = 0.04-0.06 instead of 1).

Command
    ``.venv/bin/python examples/slow_shot.py [--scene hanchak1992] [--velocity 150]
    [--end-time 0.005] [--snapshot 4.6e-4] [--variants default,no_floor,...] [--set key=value
    ...] [--plot docs/figures/slow_shot_150.png]`` (the variants run one after the other in
    this process; ``--smoke``: 6.35 mm, 40 us). The figure: velocity against time and contact
    force against depth of every variant, and the damage in the r-z plane at the end of up to
    three of them.

Output
    A Markdown table on stdout.

Units: SI (depth in m, force in N, pressure in Pa; the table in mm, kN, MPa).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import machine_note, markdown_table, save_figure  # noqa: E402

DAMAGE_OFF = {"target.material.D1": 10.0, "target.material.efmin": 10.0}
#: the variants: scene values on top of the command's --set
VARIANTS = {
    "default": {},
    "balsara_floor": {"numerics.alpha_floor": "balsara"},
    "no_floor": {"numerics.alpha_min": 0.0},
    "no_floor_damage_off": {"numerics.alpha_min": 0.0, **DAMAGE_OFF},
    "default_damage_off": dict(DAMAGE_OFF),
}
#: the common window of the table's mean contact force [s]
WINDOW = 5e-4
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "output.checkpoint_every": 0.0}


def zones(x: np.ndarray, p: np.ndarray, damage: np.ndarray, seq: np.ndarray, z_tip: float,
          d: float) -> dict[str, tuple[int, float, float, float]]:
    """Mean (count, pressure [Pa], damage [-], von Mises stress [Pa]) of the particles "ahead"
    (r < d/2, tip < z < tip + d) and "beside" (r < d, max(0, tip - 2 d) < z < tip) of the nose;
    x (N, 2) [m], p, damage, seq (N,), the nose tip z_tip [m], the diameter d [m]. A zone with
    no particle gives (0, nan, nan, nan)."""
    r, z = x[:, 0], x[:, 1]
    masks = {"ahead": (r < 0.5 * d) & (z > z_tip) & (z < z_tip + d),
             "beside": (r < d) & (z < z_tip) & (z > max(0.0, z_tip - 2.0 * d))}
    out = {}
    for key, m in masks.items():
        n = int(m.sum())
        out[key] = ((n, float(p[m].mean()), float(damage[m].mean()), float(seq[m].mean()))
                    if n else (0, np.nan, np.nan, np.nan))
    return out


def run(scene, snapshot: float) -> dict[str, Any]:
    """Run ``scene`` to a stop; returns the history arrays ``t`` [s], ``depth`` [m], ``v`` [m/s],
    ``force`` (contact force on the projectile, axial) [N] per step, ``snap`` (x (N, 2) [m],
    p (N,) [Pa], damage (N,), the tip [m], the time [s], the zones of :func:`zones`, the target's
    kinetic energy within 3 d of the projectile [J]) at the first step past ``snapshot`` [s]
    (None if the run stopped before), ``final`` (x (N, 2) [m], damage (N,), the tip [m], the
    time [s]) at the end, the summary, the status and the wall time [s]."""
    from coupling.simulation import Simulation

    sim = Simulation(scene)
    tgt = sim.target
    d = float(scene.projectile.diameter)
    length = float(scene.projectile.length)
    rows: list[tuple[float, float, float, float]] = []
    snap = None
    t0 = time.perf_counter()
    for frame in sim.frames(every=1):
        # the nose and the contact force only (the full history row, Frame.record, sums every
        # particle's energies)
        z_tip, vel = sim.nose()
        rows.append((frame.time, z_tip, vel, -sim.f_contact_z))
        if snap is None and frame.time >= snapshot:
            st = tgt.state
            near = (st.x[:, 0] < 3 * d) & (st.x[:, 1] < z_tip + 3 * d) \
                & (st.x[:, 1] > z_tip - length - 3 * d)
            ke = 0.5 * float(np.sum(st.m[near] * np.sum(st.v[near] ** 2, axis=1)))
            f = sim.particle_fields()
            snap = (st.x.copy(), f["pressure"].copy(), f["damage"].copy(), z_tip, frame.time,
                    zones(st.x, f["pressure"], f["damage"], f["equivalent_stress"], z_tip, d), ke)
        if frame.status == "unstable":
            break
    t, depth, v, force = (np.array(c) for c in zip(*rows))
    st = tgt.state
    return {"t": t, "depth": depth, "v": v, "force": force, "snap": snap,
            "final": (st.x.copy(), st.damage.copy(), float(depth[-1]), float(t[-1])),
            "summary": sim.summary(), "status": sim.status, "wall_s": time.perf_counter() - t0}


def markdown(results: dict[str, dict[str, Any]], window: float = WINDOW) -> str:
    """One row per variant: status, depth, time and velocity at the end, the mean contact force
    and the nose depth over the common window t <= ``window`` [s] (a run's mean over all its
    steps would only be m (v0 - v_end) / t_end), and the snapshot's zones."""
    rows = []
    for name, res in results.items():
        s = res["summary"]
        snap = res["snap"]
        early = res["t"] <= window
        if snap is not None:
            zn = snap[5]
            cells = [f"{snap[4] * 1e3:.2f} ms, {snap[3] * 1e3:.1f} mm",
                     f"{zn['ahead'][1] / 1e6:.1f} / {zn['beside'][1] / 1e6:.1f}",
                     f"{zn['ahead'][2]:.2f} / {zn['beside'][2]:.2f}",
                     f"{zn['ahead'][3] / 1e6:.1f} / {zn['beside'][3] / 1e6:.1f}",
                     f"{snap[6]:.1f}"]
        else:
            cells = ["-"] * 5
        rows.append([name, res["status"], f"{s['penetration_depth_m'] * 1e3:.1f}",
                     f"{res['t'][-1] * 1e3:.2f}", f"{res['v'][-1]:.1f}",
                     f"{np.mean(res['force'][early]) / 1e3:.1f}",
                     f"{res['depth'][early][-1] * 1e3:.1f}", *cells, f"{res['wall_s']:.0f}"])
    return markdown_table(
        [("variant", "l"), ("status", "l"), ("depth [mm]", "r"), ("end [ms]", "r"),
         ("v at the end [m/s]", "r"), (f"mean contact force to {window * 1e3:g} ms [kN]", "r"),
         (f"depth at {window * 1e3:g} ms [mm]", "r"), ("snapshot", "l"),
         ("p ahead / beside [MPa]", "r"), ("damage ahead / beside", "r"),
         ("von Mises ahead / beside [MPa]", "r"), ("target KE near [J]", "r"),
         ("wall [s]", "r")], rows)


def plot(results: dict[str, dict[str, Any]], png: Path, d: float, maps: Sequence[str]) -> Path:
    """Velocity against time, contact force against depth (a 21-step moving average), and the
    damage in the r-z plane at the end of up to three variants ``maps``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    maps = [m for m in maps if m in results][:3]
    fig, axes = plt.subplots(1, 2 + len(maps), figsize=(4.2 * (2 + len(maps)), 5.2))
    for name, res in results.items():
        axes[0].plot(res["t"] * 1e3, res["v"], lw=1.2, label=name)
        k = min(21, len(res["force"]))
        f = np.convolve(res["force"], np.ones(k) / k, mode="same")
        axes[1].plot(res["depth"] * 1e3, f / 1e3, lw=1.0, label=name)
    axes[0].set_xlabel("time [ms]")
    axes[0].set_ylabel("projectile velocity [m/s]")
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("nose depth [mm]")
    axes[1].set_ylabel("contact force [kN] (21-step mean)")
    # the same window for every map: from d before the face to 3 d past the deepest tip (the
    # ejecta flying off the face would squash it)
    zlo = -d
    zhi = max(results[m]["final"][2] for m in maps) + 3 * d if maps else 0.0
    for ax, name in zip(axes[2:], maps):
        x, damage, z_tip, t = results[name]["final"]
        keep = (x[:, 0] < 4 * d) & (x[:, 1] > zlo) & (x[:, 1] < zhi)
        sc = ax.scatter(x[keep, 0] / d, x[keep, 1] / d, c=damage[keep], s=6, lw=0,
                        cmap="cividis", vmin=0.0, vmax=1.0)
        ax.axhline(z_tip / d, color="r", lw=0.8, ls=":")
        ax.set_aspect("equal")
        ax.set_ylim(zhi / d, zlo / d)
        ax.set_xlabel("r / d")
        ax.set_ylabel("z / d (the nose tip dotted)")
        ax.set_title(f"{name}: damage at {t * 1e3:.2f} ms", fontsize=9)
        fig.colorbar(sc, ax=ax, shrink=0.8)
    s = next(iter(results.values()))["summary"]
    fig.suptitle(f"{s['impact_velocity_m_s']:.0f} m/s, {s['dx_m'] * 1e3:.3g} mm: what stops a "
                 "slow projectile", fontsize=11)
    return save_figure(fig, png)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    from coupling.cli import parse_set
    from coupling.scene import load_scene

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="hanchak1992")
    p.add_argument("--velocity", type=float, default=150.0)
    p.add_argument("--dx", type=float, default=None, help="target spacing [m] (the scene's)")
    p.add_argument("--end-time", type=float, default=0.005, help="[s]")
    p.add_argument("--snapshot", type=float, default=4.6e-4, help="[s]")
    p.add_argument("--window", type=float, default=WINDOW,
                   help="the table's mean contact force over t <= window [s]")
    p.add_argument("--variants", default=",".join(VARIANTS),
                   help=f"comma-separated, of {', '.join(VARIANTS)}")
    p.add_argument("--maps", default="default,no_floor,no_floor_damage_off",
                   help="the variants whose pressure the figure maps (up to three)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--plot", type=Path, default=None, help="figure (PNG)")
    p.add_argument("--smoke", action="store_true", help="6.35 mm, 40 us (seconds)")
    args = p.parse_args(argv)
    names = [v.strip() for v in args.variants.split(",") if v.strip()]
    bad = [v for v in names if v not in VARIANTS]
    if bad:
        p.error(f"--variants: {', '.join(bad)} not known: use of {', '.join(VARIANTS)}")
    values = {**OVERRIDES, **dict(parse_set(s) for s in args.set),
              "numerics.end_time": 4e-5 if args.smoke else args.end_time}
    scene = load_scene(args.scene).with_velocity(args.velocity)
    if args.smoke:
        scene = scene.with_dx(0.00635)
    elif args.dx is not None:
        scene = scene.with_dx(args.dx)
    snapshot = 2e-5 if args.smoke else args.snapshot
    note = machine_note()
    results = {}
    for name in names:
        results[name] = run(scene.with_values({**values, **VARIANTS[name]}), snapshot)
        print(f"{name}: {results[name]['status']}, {results[name]['wall_s']:.0f} s", flush=True)
    print(markdown(results, 2e-5 if args.smoke else args.window))
    if args.plot is not None:
        print(f"figure: {plot(results, args.plot, float(scene.projectile.diameter), args.maps.split(','))}")
    print(f"{note} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
