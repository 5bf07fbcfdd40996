"""Who stops the projectile: the axial impulse of the penalty backstop and of the wall particles.

Question
    With ``numerics.wall = "particles"`` two things push on the projectile: the wall particles
    the SPH equations see (sph/wall.py) and the penalty contact behind them (coupling/contact.py,
    the "backstop"). Which of them carries the load, where along the nose, and at which depth?
    The backstop's share is the part of the answer set by its two numbers,
    ``numerics.contact_thickness`` and ``numerics.contact_damping``.

    After every step the ring-total axial force on each surface node, from the penalty contact
    (``Simulation.last_contact.f_nodes``) and from the wall particles
    (``BodyWall.nodal_forces(Target.wall_forces())``), is multiplied by dt and summed into bins:
    the node's distance behind the nose tip in quarters of the nose length (``--nose-parts``
    equal lengths; then the shank and the rear face) times the nose depth in bins of ``--bin``
    (default 60 mm). A third table divides the sum of both by the time the nose spent in
    each depth bin: the mean axial force on each zone at that depth, comparable between
    spacings (docs/results.md, "The wall's layout").

Command
    ``.venv/bin/python examples/contact_split.py [--velocity 670] [--dx 0.003]
    [--nose-parts 4] [--set key=value ...]`` (one run in this process, no files; 42 s at 3 mm
    and 94 s at 2 mm on one core at load 2, 24 Dec 2026; ``--smoke``: 3 mm, 30 us).

Output
    Three Markdown tables on stdout (penalty, wall: impulse [N s] per zone and depth bin; both:
    mean force [kN]) and the totals with the penalty's share.

Units: SI (impulse in N s, depth in m).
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

ZONES = ("nose 0-1/4", "nose 1/4-1/2", "nose 1/2-3/4", "nose 3/4-1", "shank", "rear face")


def zone_names(nose_parts: int = 4) -> tuple[str, ...]:
    """The zones' names for the nose cut into ``nose_parts`` equal lengths (:data:`ZONES` for 4)."""
    if nose_parts == 4:
        return ZONES
    return tuple(f"nose {k}-{k + 1}/{nose_parts}" for k in range(nose_parts)) + ("shank",
                                                                                   "rear face")
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "output.checkpoint_every": 0.0}


def zones(x: np.ndarray, z_tip: float, l_nose: float, length: float,
          nose_parts: int = 4) -> np.ndarray:
    """Zone index (n,) of surface nodes x (n, 2) [m] (:func:`zone_names`): ``nose_parts``
    equal lengths of the nose behind the tip (quarters by default), the shank, the rear face
    (z grows into the target)."""
    back = z_tip - x[:, 1]
    out = np.full(len(x), nose_parts)
    nose = back < l_nose
    out[nose] = np.clip(np.floor(back[nose] * nose_parts / l_nose).astype(int), 0,
                        nose_parts - 1)
    out[back > length - 1e-6] = nose_parts + 1
    return out


def run(scene, depth_bin: float = 0.06, n_bins: int = 6, nose_parts: int = 4) -> dict[str, Any]:
    """Run ``scene`` (which must use wall particles) and bin the axial impulses (module
    docstring). Returns ``{"penalty": (Z, n_bins), "wall": (Z, n_bins)}`` arrays [N s] (the
    impulse on the projectile against its motion, positive; Z = nose_parts + 2 zones), the
    time the nose spent in each depth bin ``"time"`` (n_bins,) [s] (impulse / time is the mean
    force there), the summary, the final status, the wall time [s] and the projectile's axial
    momentum loss [N s] (the two impulses' sum)."""
    sim = wall_simulation(scene)
    l_nose = scene.projectile.nose_length()
    length = float(scene.projectile.length)
    n_z = nose_parts + 2
    out = {"penalty": np.zeros((n_z, n_bins)), "wall": np.zeros((n_z, n_bins)),
           "time": np.zeros(n_bins)}
    t0 = time.perf_counter()
    p0 = float(sim.body.axial_momentum())
    for frame in sim.frames(every=1):          # one frame per step taken
        if frame.status == "unstable":        # the step that raised did not finish
            break
        dt = sim.dt_last
        surface = sim.body.surface()
        z_tip = float(surface.x[:, 1].max())
        col = min(n_bins - 1, int(max(z_tip, 0.0) / depth_bin))
        zone = zones(surface.x, z_tip, l_nose, length, nose_parts)
        f_wall = sim.wall.nodal_forces(sim.target.wall_forces(), len(surface.x))
        for key, f in (("penalty", sim.last_contact.f_nodes), ("wall", f_wall)):
            out[key][:, col] -= dt * np.bincount(zone, weights=f[:, 1], minlength=n_z)
        out["time"][col] += dt
    return {**out, "summary": sim.summary(), "status": sim.status,
            "wall_s": time.perf_counter() - t0,
            "momentum_loss": p0 - float(sim.body.axial_momentum())}


def markdown(res: dict[str, Any], depth_bin: float) -> str:
    """The two tables and the totals (module docstring)."""
    n_bins = res["penalty"].shape[1]
    heads = [(f"{k * depth_bin * 1e3:.0f}-{(k + 1) * depth_bin * 1e3:.0f} mm", "r")
             for k in range(n_bins - 1)] + [(f">= {(n_bins - 1) * depth_bin * 1e3:.0f} mm", "r")]
    names = zone_names(res["penalty"].shape[0] - 2)
    parts = []
    for key in ("penalty", "wall"):
        rows = [[names[z]] + [f"{v:.3f}" for v in res[key][z]] for z in range(len(names))]
        parts.append(f"{key} [N s], by zone (rows) and nose depth (columns)\n\n"
                     + markdown_table([("zone", "l"), *heads], rows))
    t = res["time"]
    both = res["penalty"] + res["wall"]
    force = np.divide(both, t, out=np.full_like(both, np.nan), where=t > 0.0) / 1e3
    rows = [[names[z]] + [f"{v:.2f}" for v in force[z]] for z in range(len(names))]
    rows.append(["all"] + [f"{v:.2f}" for v in np.nansum(force, axis=0)])
    parts.append("mean axial force [kN] of both (impulse / time in the depth bin), by zone "
                 "and nose depth\n\n" + markdown_table([("zone", "l"), *heads], rows))
    pen, wall = float(res["penalty"].sum()), float(res["wall"].sum())
    s = res["summary"]
    parts.append(f"total: penalty {pen:.2f} N s, wall particles {wall:.2f} N s "
                 f"(penalty {100 * pen / (pen + wall):.0f} %); depth "
                 f"{s['penetration_depth_m']:.4f} m, status {res['status']}, {s['n_steps']} steps, "
                 f"{res['wall_s']:.0f} s")
    return "\n\n".join(parts)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    from coupling.cli import parse_set
    from coupling.scene import load_scene

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--velocity", type=float, default=670.0)
    p.add_argument("--dx", type=float, default=0.003)
    p.add_argument("--bin", type=float, default=0.06, help="depth bin [m]")
    p.add_argument("--nose-parts", type=int, default=4,
                   help="equal lengths the nose is cut into (default 4: quarters)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--smoke", action="store_true", help="3 mm, 30 us (seconds)")
    args = p.parse_args(argv)
    values = {**OVERRIDES, **dict(parse_set(s) for s in args.set)}
    if args.smoke:
        values["numerics.end_time"] = 3e-5
    scene = load_scene("forrestal").with_velocity(args.velocity).with_dx(args.dx)
    scene = scene.with_values(values)
    note = machine_note()
    if args.nose_parts < 1:
        raise SystemExit(f"--nose-parts = {args.nose_parts}: must be >= 1")
    res = run(scene, depth_bin=args.bin, nose_parts=args.nose_parts)
    print(markdown(res, args.bin))
    print(f"{note} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
