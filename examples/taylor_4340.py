"""Taylor anvil tests of 4340 Rc 30 steel: the built-in scene ``taylor_4340`` against the
measurement, at three mesh sizes.

Question
    Does the elastoplastic body (Johnson-Cook, updated Lagrangian, fem/elastoplastic.py) with the
    Johnson & Cook (1983) constants of 4340 Rc 30 reproduce their two Taylor anvil shots
    (``../shared/validation/taylor_4340.csv``: 208 m/s with a 25.4 mm rod, 282 m/s with a 12.7 mm
    rod, both 7.62 mm in diameter) against the frictionless rigid wall of the scene
    (coupling/rigid_wall.py)? The goal (issue 12): final length within 2 % and foot (impact
    face) diameter within 8 % of the measurement; how do both change with the mesh?

Command
    ``.venv/bin/python examples/taylor_4340.py [--sizes 1,0.5,0.25] [--out FIGURE]``
    (``--smoke``: both shots at 1 mm, no figure). Each case is
    ``penetrate run taylor_4340 --velocity V --set projectile.length=L
    --set projectile.mesh_size=H`` run in process (``coupling.simulation.Simulation``), one
    numba thread.

Cost measured: 18 s for the six cases on the loaded 2 cores (the 0.25 mm, 208 m/s case 9 s);
the table in docs/results.md.

Output files
    ``docs/figures/taylor_4340_profile.png`` (the computed half-profiles, mirrored, against the
    undeformed rods and the measured length and foot) and the table (Markdown) on stdout.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path
from typing import Any, Sequence

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import machine_note, markdown_table

#: The measurements, ``../shared/validation/taylor_4340.csv`` (one row per shot).
MEASURED = (Path(__file__).resolve().parent.parent.parent / "shared" / "validation"
            / "taylor_4340.csv")
#: The same two rows written out, for a checkout without ../shared (SI: m/s, m).
SHOTS = ({"velocity": 208.0, "length": 0.0254, "diameter": 0.00762, "final_length": 0.02248,
          "foot": 0.0111},
         {"velocity": 282.0, "length": 0.0127, "diameter": 0.00762, "final_length": 0.01071,
          "foot": 0.0104})
SIZES = (0.001, 0.0005, 0.00025)   # projectile.mesh_size [m]; the scene's is 0.5 mm
FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "taylor_4340_profile.png"


def measured_shots(path: Path = MEASURED) -> list[dict[str, float]]:
    """The shots of the validation table (SI), or :data:`SHOTS` when the file is absent."""
    if not path.is_file():
        return [dict(s) for s in SHOTS]
    with path.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return [{"velocity": float(r["striking_velocity_m_s"]), "length": float(r["initial_length_m"]),
             "diameter": float(r["initial_diameter_m"]), "final_length": float(r["final_length_m"]),
             "foot": float(r["foot_diameter_m"])} for r in rows]


def shot_scene(shot: dict[str, float], size: float):
    """The ``taylor_4340`` scene of one shot at mesh size ``size`` [m] (no frames, one thread)."""
    from coupling.scene import load_scene

    return load_scene("taylor_4340").with_values({
        "impact.velocity": shot["velocity"], "projectile.length": shot["length"],
        "projectile.diameter": shot["diameter"], "projectile.mesh_size": size,
        "output.frames": 0, "numerics.threads": 1})


def run_shot(shot: dict[str, float], size: float) -> dict[str, Any]:
    """Run one case; returns the row (SI) with the errors against the measurement and the
    final surface (``x`` (n, 2) [m], ``segments`` (m, 2)) for the figure."""
    from coupling.simulation import Simulation

    sim = Simulation(shot_scene(shot, size))
    t0 = time.perf_counter()
    for _ in sim.frames(every=10**9):
        pass
    s = sim.summary()
    surface = sim.body.surface()
    return {"velocity": shot["velocity"], "length": shot["length"], "size": size,
            "status": s["status"], "final_length": s["final_length_m"],
            "foot": s["foot_diameter_m"],
            "length_error": s["final_length_m"] / shot["final_length"] - 1.0,
            "foot_error": s["foot_diameter_m"] / shot["foot"] - 1.0,
            "max_plastic_strain": s["projectile_max_plastic_strain"],
            "energy_error": s["energy_error"], "momentum_error": s["momentum_error"],
            "n_nodes": int(sim.body.n_nodes), "n_steps": s["n_steps"],
            "wall_time": time.perf_counter() - t0,
            "x": surface.x.copy(), "segments": surface.segments.copy()}


def table(rows: Sequence[dict[str, Any]]) -> str:
    """The Markdown convergence table."""
    return markdown_table(
        [("shot", "l"), ("mesh [mm]", "r"), ("nodes", "r"), ("L_f [mm]", "r"),
         ("L_f error", "r"), ("foot [mm]", "r"), ("foot error", "r"), ("max eps_p", "r"),
         ("steps", "r"), ("wall [s]", "r")],
        [[f"{r['velocity']:g} m/s, L0 {r['length'] * 1e3:g} mm", f"{r['size'] * 1e3:g}",
          str(r["n_nodes"]), f"{r['final_length'] * 1e3:.3f}",
          f"{100 * r['length_error']:+.2f} %", f"{r['foot'] * 1e3:.3f}",
          f"{100 * r['foot_error']:+.2f} %", f"{r['max_plastic_strain']:.2f}",
          str(r["n_steps"]), f"{r['wall_time']:.1f}"] for r in rows])


def profile_figure(rows: Sequence[dict[str, Any]], shots: Sequence[dict[str, float]],
                   out: Path) -> Path:
    """The computed profiles (each shot's finest mesh), mirrored about the axis, with the impact
    face put back on the wall (the rod has rebounded off it), against the undeformed rod and the
    measured final length and foot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(shots), figsize=(4.2 * len(shots), 5.2), squeeze=False)
    for ax, shot in zip(axes[0], shots):
        mine = [r for r in rows if r["velocity"] == shot["velocity"]]
        r = min(mine, key=lambda row: row["size"])
        R0, L0 = 0.5 * shot["diameter"] / 1e-3, shot["length"] / 1e-3
        ax.plot([-R0, -R0, R0, R0, -R0], [0, L0, L0, 0, 0], color="0.6", ls="--", lw=1,
                label="undeformed")
        height = (r["x"][:, 1].max() - r["x"][:, 1]) / 1e-3
        for k, (a, b) in enumerate(r["segments"]):
            for sign in (1.0, -1.0):
                ax.plot(sign * r["x"][[a, b], 0] / 1e-3, height[[a, b]], color="C0",
                        lw=1.2, label=f"computed ({r['size'] * 1e3:g} mm mesh)"
                        if k == 0 and sign > 0 else None)
        lf, foot = shot["final_length"] / 1e-3, 0.5 * shot["foot"] / 1e-3
        ax.axhline(lf, color="C3", lw=0.8, ls=":", label="measured length")
        ax.plot([-foot, foot], [0, 0], "v", color="C3", ms=7, label="measured foot")
        ax.axhline(0.0, color="k", lw=2)
        ax.set_title(f"{shot['velocity']:g} m/s, L0 {L0:g} mm: L_f "
                     f"{100 * r['length_error']:+.1f} %, foot {100 * r['foot_error']:+.1f} %",
                     fontsize=9)
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("height above the wall [mm]")
        ax.set_aspect("equal")
        ax.set_ylim(-1.0, L0 + 1.5)
        ax.legend(fontsize=7, loc="center")
    fig.suptitle("Taylor anvil, 4340 Rc 30 (Johnson & Cook 1983), frictionless rigid wall",
                 fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default=",".join(f"{s * 1e3:g}" for s in SIZES),
                        help="projectile mesh sizes [mm], comma-separated (default 1,0.5,0.25)")
    parser.add_argument("--out", type=Path, default=FIGURE, help="the figure")
    parser.add_argument("--smoke", action="store_true", help="both shots at 1 mm, no figure")
    args = parser.parse_args(argv)
    sizes = [0.001] if args.smoke else [float(s) * 1e-3 for s in args.sizes.split(",")]
    shots = measured_shots()
    rows = [run_shot(shot, size) for shot in shots for size in sizes]
    print(table(rows))
    print(f"\n{machine_note()}")
    if not args.smoke:
        print(f"figure: {profile_figure(rows, shots, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
