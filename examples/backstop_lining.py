"""Who loads the penalty backstop: the density and the hoop stretch of the particles it holds.

Question
    With ``numerics.wall = "particles"`` the penalty backstop (coupling/contact.py) carries a
    share of the projectile's axial impulse that grows as the spacing shrinks (the history's
    ``contact_impulse_n_s``; docs/results.md, "The backstop's contact radius and the
    projectile's mesh at the fine end"). Which particles does it hold? The wall particles'
    pair (sph/wall.py) pushes a target particle with that particle's own normal stress, so a
    particle whose own stress is tensile or nil is not pushed by the wall whatever presses on
    it from behind. The lining of the tunnel is made of the rings that started next to the
    axis: a ring from r0 = dx/2 pushed out to the projectile's radius R is stretched R / r0 =
    2 R / dx times round the hoop, so its density falls as the spacing shrinks.

    At a few times of the run, over a window of steps, the backstop's axial force on the
    projectile is split by the density rho / rho0 of the particle it acts on (the classes of
    :data:`DENSITY_BINS`), with the number of such contacts per step, the wall particles' axial
    force beside it, and the medians of rho / rho0 and of the hoop stretch r / r0 (r0 the
    particle's initial radius) over the contacts.

Command
    ``.venv/bin/python examples/backstop_lining.py [--velocity 670] [--dx 0.002]
    [--times 100,300,500] [--window 40] [--set key=value ...]`` (one run in this process up to
    the last time, no files; measured on one core at load 2-3: 24 s at 3 mm and 76 s at 2 mm
    to 500 us, 245 s at 1 mm to 300 us; ``--smoke``: 3 mm, one window at 20 us).

Output
    A Markdown table on stdout, one row per time, and the hoop stretch 2 R / dx of the ring
    that started at r0 = dx / 2.

Units: SI inside (forces in N, lengths in m); the table prints kN, mm and us.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import machine_note, markdown_table, wall_simulation  # noqa: E402

#: the classes of the contact particle's density rho / rho0 [-]: [0, 0.3), [0.3, 0.6), ...
DENSITY_BINS = (0.0, 0.3, 0.6, 0.9, 1.1, np.inf)
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "output.checkpoint_every": 0.0}


def density_class(rho_ratio: np.ndarray) -> np.ndarray:
    """Index (n,) into :data:`DENSITY_BINS` of each density ratio rho / rho0 (n,) [-]
    (left-closed classes; the last one is open)."""
    edges = np.asarray(DENSITY_BINS[1:-1])
    return np.searchsorted(edges, np.asarray(rho_ratio, dtype=float), side="right")


def run(scene, times: Sequence[float], window: int = 40) -> list[dict[str, Any]]:
    """Run ``scene`` (wall particles) up to the last of ``times`` [s]; after each time, over
    ``window`` steps, the window means of the backstop's axial force on the body by density
    class (``backstop_n`` (classes,) [N], against the motion positive) and of the number of
    contacts per class (``contacts``), the wall particles' axial force ``wall_n`` [N], and the
    medians of rho / rho0 and of r / r0 over the contacts of the window. One dict per time,
    with ``t_s``, ``depth_m`` and ``velocity_m_s`` at the window's end, and the window's
    impulses on the body [N s] (``backstop_impulse_n_s``, ``wall_impulse_n_s``; their sum is
    its ``momentum_loss_n_s``)."""
    sim = wall_simulation(scene)
    rho0 = float(sim.target.material.rho0)
    r0 = sim.target.state.x[:, 0].copy()
    n_cls = len(DENSITY_BINS) - 1
    rows = []
    for t_probe in sorted(times):
        while sim.t < t_probe and sim.status is None:
            sim.step()
        force = np.zeros(n_cls)
        count = np.zeros(n_cls)
        wall = 0.0
        imp = np.zeros(2)                     # the window's impulses: backstop, wall [N s]
        p_start = float(sim.body.axial_momentum())
        ratios, stretch = [], []
        for _ in range(window):
            sim.step()
            c = sim.last_contact
            s = sim.target.state
            act = np.flatnonzero(np.any(c.f_particles != 0.0, axis=1))
            q = s.rho[act] / rho0
            k = density_class(q)
            # the particle is pushed along +z (into the target) exactly as much as the body is
            # pushed back: its z force is the body's decelerating force
            f_cls = np.bincount(k, weights=c.f_particles[act, 1], minlength=n_cls)
            force += f_cls
            count += np.bincount(k, minlength=n_cls)
            f_wall = sim.wall.nodal_forces(sim.target.wall_forces(), len(sim.body.surface().x))
            f_wall_z = -float(f_wall[:, 1].sum())       # against the motion
            wall += f_wall_z
            imp += sim.dt_last * np.array([f_cls.sum(), f_wall_z])
            ratios.append(q)
            stretch.append(s.x[act, 0] / np.maximum(r0[act], 1e-12))
        q_all = np.concatenate(ratios)
        st_all = np.concatenate(stretch)
        depth, vel = sim.nose()
        rows.append({"t_s": sim.t, "depth_m": depth, "velocity_m_s": vel,
                     "backstop_n": force / window, "contacts": count / window,
                     "wall_n": wall / window, "backstop_impulse_n_s": float(imp[0]),
                     "wall_impulse_n_s": float(imp[1]),
                     "momentum_loss_n_s": p_start - float(sim.body.axial_momentum()),
                     "median_rho_ratio": float(np.median(q_all)) if q_all.size else np.nan,
                     "median_stretch": float(np.median(st_all)) if st_all.size else np.nan})
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a Markdown table (us, mm, kN, %)."""
    def cls(k):
        lo, hi = DENSITY_BINS[k], DENSITY_BINS[k + 1]
        return f"rho/rho0 {lo:g}-{hi:g}" if np.isfinite(hi) else f"rho/rho0 >= {lo:g}"

    n_cls = len(DENSITY_BINS) - 1
    cols = [("t [us]", "r"), ("depth [mm]", "r"), ("v [m/s]", "r"), ("wall [kN]", "r"),
            ("backstop [kN]", "r"), ("backstop share", "r")]
    cols += [(f"{cls(k)}: kN (contacts)", "r") for k in range(n_cls)]
    cols += [("median rho/rho0", "r"), ("median r/r0", "r")]
    out = []
    for r in rows:
        tot = float(np.sum(r["backstop_n"]))
        share = 100.0 * tot / (tot + r["wall_n"]) if tot + r["wall_n"] > 0.0 else np.nan
        out.append([f"{r['t_s'] * 1e6:.0f}", f"{r['depth_m'] * 1e3:.1f}",
                    f"{r['velocity_m_s']:.0f}", f"{r['wall_n'] / 1e3:.2f}", f"{tot / 1e3:.2f}",
                    f"{share:.1f} %"]
                   + [f"{f / 1e3:.2f} ({n:.1f})" for f, n in zip(r["backstop_n"], r["contacts"])]
                   + [f"{r['median_rho_ratio']:.3f}", f"{r['median_stretch']:.1f}"])
    return markdown_table(cols, out)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    from coupling.cli import parse_set
    from coupling.scene import load_scene

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--velocity", type=float, default=670.0)
    p.add_argument("--dx", type=float, default=0.002)
    p.add_argument("--times", default="100,300,500", help="probe times [us], comma-separated")
    p.add_argument("--window", type=int, default=40, help="steps averaged at each time")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--smoke", action="store_true", help="3 mm, one window at 20 us")
    args = p.parse_args(argv)
    values = {**OVERRIDES, **dict(parse_set(s) for s in args.set)}
    times = [float(t) * 1e-6 for t in args.times.split(",")]
    dx, window = args.dx, args.window
    if args.smoke:
        dx, times, window = 0.003, [2e-5], 5
    scene = load_scene("forrestal").with_velocity(args.velocity).with_dx(dx).with_values(values)
    note = machine_note()
    t0 = time.perf_counter()
    rows = run(scene, times, window)
    print(markdown(rows))
    radius = 0.5 * float(scene.resolved().projectile.diameter)
    print(f"\ndx {dx * 1e3:g} mm: the ring from r0 = dx/2 stretched to the projectile radius "
          f"{radius * 1e3:.2f} mm is 2 R / dx = {2.0 * radius / dx:.1f} times its first radius; "
          f"{time.perf_counter() - t0:.0f} s; {note} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
