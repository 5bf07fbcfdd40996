"""Where the artificial viscosity works in a shot, and how high the switch holds its alpha there.

Question
    Halving C_L and C_Q moves the 670 m/s depth by about 4 % on the default target (docs/results.md,
    "The default far field"), and probes point at the linear term, which the Cullen & Dehnen
    switch scales by alpha_i (sph.rates.alpha_loop). Where, around the projectile, is the viscous
    work done, and is it done where alpha is high because the switch reads a shock (its local
    target alpha_loc is high) or because alpha has not decayed yet?

    After every step each particle's viscous heating of that step, dt m_i de_i/dt (the rate of
    the step's pair loop, ``Target.devis``; the run's own total applies the leapfrog's factor,
    so the sum here is compared with ``viscous_work_j``), is added to a bin: the particle's
    present radius in projectile diameters d (0-1/2 d: the tunnel's footprint; then 1/2-1, 1-2,
    2-4, 4-8, 8-12, 12+ d) and whether it is ahead of the nose tip or beside the body. With it
    go the heating-weighted means of alpha_i (the coefficient of that step), of alpha_loc (the
    switch's local target) and of the damage, and the share made with alpha_i >= 0.1. A second
    table bins the same heating by the particle's damage.

Command
    ``.venv/bin/python examples/viscous_map.py [--velocity 670] [--dx 0.003] [--set key=value ...]
    [--plot docs/figures/viscous_map_670.png]`` (one run in this process, no files but the
    figure; ``--smoke``: 4 mm, 30 us). The figure: alpha_i and each particle's cumulative
    viscous heat per unit mass in the r-z plane when the nose is at ``--snapshot`` (default half
    of Forrestal's depth).

Output
    Two Markdown tables on stdout and the totals.

Units: SI (heat in J, lengths in m; the bins in d).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import machine_note, markdown_table, reference_depth  # noqa: E402

#: Radial bins [d] of the particle's present radius.
R_EDGES = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 12.0, np.inf)
#: Damage bins [-].
D_EDGES = (0.0, 0.1, 0.5, 0.9, 0.999, 1.0 + 1e-12)
#: alpha_i at or above which the heating counts as made "with the switch awake".
AWAKE = 0.1
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "output.checkpoint_every": 0.0}


def _labels(edges: Sequence[float], unit: str) -> list[str]:
    """'a-b unit' per bin, '>= a unit' for an open last bin."""
    return [f">= {a:g} {unit}" if not np.isfinite(b) else f"{a:g}-{b:g} {unit}"
            for a, b in zip(edges[:-1], edges[1:])]


def run(scene, snapshot: float | None = None) -> dict[str, Any]:
    """Run ``scene`` and bin the viscous heating (module docstring).

    Returns arrays over (radial bin, ahead/beside) ``heat`` [J], ``alpha``, ``aloc``, ``damage``
    (heating-weighted sums, divide by heat), ``awake`` [J]; over damage bins ``dheat`` [J] and
    ``dalpha``; ``snap`` (x (N, 2) [m], alpha (N,), cumulative heat per unit mass (N,) [J/kg],
    damage (N,), the nose tip [m]) when the nose first passes ``snapshot`` [m]; the summary,
    status, wall time [s]."""
    from coupling.simulation import Simulation

    sim = Simulation(scene)
    tgt = sim.target
    d = float(scene.projectile.diameter)
    nr = len(R_EDGES) - 1
    out = {k: np.zeros((nr, 2)) for k in ("heat", "alpha", "aloc", "damage", "awake",
                                          "balsara")}
    out["dheat"] = np.zeros(len(D_EDGES) - 1)
    out["dalpha"] = np.zeros(len(D_EDGES) - 1)
    n = tgt.state.x.shape[0]
    qcum = np.zeros(n)                       # cumulative viscous heat per unit mass [J/kg]
    redges = np.asarray(R_EDGES) * d
    snap = None
    t0 = time.perf_counter()
    for frame in sim.frames(every=1):
        if frame.status == "unstable":
            break
        st = tgt.state
        dt = sim.dt_last
        # the alpha of the step just taken is the one before this step's alpha_loop; the
        # heating-weighted mean uses the updated one (one step later: the same to within dt/tau)
        q = dt * tgt.devis[:n]                               # J/kg
        qcum += q
        heat = st.m * q                                      # J
        z_tip = sim.nose()[0]
        col = (st.x[:, 1] <= z_tip).astype(int)              # 0 ahead of the tip, 1 beside
        row = np.clip(np.searchsorted(redges, st.x[:, 0], side="right") - 1, 0, nr - 1)
        flat = row * 2 + col
        alpha = tgt.alpha[:n]
        aloc = tgt._aloc[:n] if tgt._alpha_mode else alpha
        dv, w = tgt._d[:n], tgt._w[:n]   # the step's d (n, 4) and spin w_rz (n,) [1/s]
        div = np.abs(dv[:, 0] + dv[:, 1] + dv[:, 2])
        # the plain ratio |div v| / (|div v| + |curl v|) (0 where both vanish), without the
        # 1e-4 c / h that sph.rates.balsara_ratio adds for the switch at rest
        balsara = div / (div + 2.0 * np.abs(w) + 1e-300)
        for key, wt in (("heat", heat), ("alpha", heat * alpha), ("aloc", heat * aloc),
                        ("damage", heat * st.damage), ("awake", heat * (alpha >= AWAKE)),
                        ("balsara", heat * balsara)):
            out[key] += np.bincount(flat, weights=wt, minlength=2 * nr).reshape(nr, 2)
        drow = np.clip(np.searchsorted(D_EDGES, st.damage, side="right") - 1, 0,
                       len(D_EDGES) - 2)
        out["dheat"] += np.bincount(drow, weights=heat, minlength=len(D_EDGES) - 1)
        out["dalpha"] += np.bincount(drow, weights=heat * alpha, minlength=len(D_EDGES) - 1)
        if snap is None and snapshot is not None and z_tip >= snapshot:
            snap = (st.x.copy(), alpha.copy(), qcum.copy(), st.damage.copy(), z_tip)
    return {**out, "snap": snap, "summary": sim.summary(), "status": sim.status,
            "wall_s": time.perf_counter() - t0,
            "viscous_work": tgt.viscous_work(), "ke0": 0.5 * sim.body.total_mass * sim.v0 ** 2}


def markdown(res: dict[str, Any]) -> str:
    """The two tables and the totals (module docstring)."""
    heat = res["heat"]
    total = float(heat.sum())
    s = res["summary"]
    vw = float(res["viscous_work"])
    rows = []
    rl = _labels(R_EDGES, "d")
    for i, name in enumerate(rl):
        for j, where in enumerate(("ahead", "beside")):
            h = heat[i, j]
            if h <= 0.0:
                continue
            rows.append([name, where, f"{100 * h / total:.1f}", f"{res['alpha'][i, j] / h:.3f}",
                         f"{res['aloc'][i, j] / h:.3f}", f"{100 * res['awake'][i, j] / h:.0f}",
                         f"{res['damage'][i, j] / h:.2f}", f"{res['balsara'][i, j] / h:.2f}"])
    parts = ["viscous heating by the particle's present radius and place (ahead of the nose "
             "tip or beside the body), with its heating-weighted alpha_i, alpha_loc, damage and "
             "Balsara's ratio |div v| / (|div v| + |curl v|) (1: compression, 0: shear)\n\n"
             + markdown_table([("r", "l"), ("where", "l"), ("heat %", "r"), ("alpha", "r"),
                               ("alpha_loc", "r"), (f"alpha >= {AWAKE:g} %", "r"),
                               ("damage", "r"), ("div / (div + curl)", "r")], rows)]
    dl = ["0-0.1", "0.1-0.5", "0.5-0.9", "0.9-0.999", "1"]
    drows = [[dl[k], f"{100 * res['dheat'][k] / total:.1f}",
              f"{res['dalpha'][k] / res['dheat'][k]:.3f}" if res["dheat"][k] > 0 else "-"]
             for k in range(len(dl))]
    parts.append("viscous heating by the particle's damage\n\n"
                 + markdown_table([("damage", "l"), ("heat %", "r"), ("alpha", "r")], drows))
    parts.append(f"total: binned heat {total:.1f} J, the run's viscous work {vw:.1f} J "
                 f"({100 * vw / res['ke0']:.2f} % of KE0) "
                 f"(ratio {total / vw if vw else float('nan'):.3f}); depth "
                 f"{s['penetration_depth_m']:.4f} m, status {res['status']}, {s['n_steps']} "
                 f"steps, {res['wall_s']:.0f} s")
    return "\n\n".join(parts)


def plot(res: dict[str, Any], png: Path, d: float) -> Path | None:
    """alpha_i and the cumulative viscous heat per unit mass in the r-z plane at the snapshot."""
    if res["snap"] is None:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    from examples.common import save_figure

    x, alpha, qcum, damage, z_tip = res["snap"]
    keep = (x[:, 0] < 6 * d) & (x[:, 1] < z_tip + 4 * d) & (x[:, 1] > -2 * d)
    x, alpha, qcum, damage = x[keep], alpha[keep], qcum[keep], damage[keep]
    fig, axes = plt.subplots(1, 3, figsize=(11, 7.5), sharey=True)
    for ax, val, title, kw in (
            (axes[0], np.maximum(alpha, 1e-3), "alpha_i (Cullen & Dehnen)",
             dict(norm=LogNorm(vmin=1e-3, vmax=1.0), cmap="viridis")),
            (axes[1], np.maximum(qcum, 1.0), "cumulative viscous heat [J/kg]",
             dict(norm=LogNorm(vmin=1e2, vmax=max(1e3, float(qcum.max()))), cmap="magma")),
            (axes[2], damage, "damage", dict(vmin=0, vmax=1, cmap="cividis"))):
        sc = ax.scatter(x[:, 0] / d, x[:, 1] / d, c=val, s=6, lw=0, **kw)
        ax.set_aspect("equal")
        fig.colorbar(sc, ax=ax, shrink=0.8)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("r / d")
        ax.axhline(z_tip / d, color="w", lw=0.6, ls=":")
    axes[0].set_ylabel("z / d (into the target)")
    axes[0].invert_yaxis()
    s = res["summary"]
    fig.suptitle(f"{s['impact_velocity_m_s']:.0f} m/s, {s['dx_m'] * 1e3:g} mm, nose at {z_tip * 1e3:.0f} mm: where the "
                 "viscosity works", fontsize=11)
    return save_figure(fig, png)


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    from coupling.cli import parse_set
    from coupling.scene import load_scene

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--velocity", type=float, default=670.0)
    p.add_argument("--dx", type=float, default=0.003)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--plot", type=Path, default=None, help="figure (PNG) of the snapshot")
    p.add_argument("--snapshot", type=float, default=None,
                   help="nose depth of the figure's snapshot [m] (default: half of Forrestal's)")
    p.add_argument("--smoke", action="store_true", help="4 mm, 30 us (seconds)")
    args = p.parse_args(argv)
    values = {**OVERRIDES, **dict(parse_set(s) for s in args.set)}
    scene = load_scene("forrestal").with_velocity(args.velocity).with_dx(
        0.004 if args.smoke else args.dx)
    if args.smoke:
        values["numerics.end_time"] = 3e-5
    scene = scene.with_values(values)
    snapshot = args.snapshot
    if snapshot is None:
        snapshot = 0.5 * float(reference_depth(scene, args.velocity))
        if args.smoke:
            snapshot = 0.005
    note = machine_note()
    res = run(scene, snapshot=snapshot)
    print(markdown(res))
    if args.plot is not None:
        png = plot(res, args.plot, float(scene.projectile.diameter))
        print(f"figure: {png}" if png else "no snapshot: the nose did not reach --snapshot")
    print(f"{note} at the start, {machine_note()} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
