"""The resisting force against depth at low velocity: where the target is weak.

Question
    At about 300 m/s the code goes deeper than Forrestal's equation (docs/results.md, "The
    numerics issue"). Is the target weak everywhere, or only near the struck face? The axial
    force on the projectile (the contact's and the wall particles', ``contact_force_n`` of the
    history) against the nose depth, beside Forrestal's force model at the run's own velocity:
    ``F = (pi d^2 / 4)(S fc + N* rho V^2)`` in the tunnel (depth >= 2 d) and the linear
    ``F = c z`` of the nose phase before it, with ``c`` from his model's velocity at 2 d
    (coupling/reference.py). The ratio of the impulses over each phase says where the
    resistance is missing.

Command
    ``.venv/bin/python examples/nose_force.py [--velocity 300] [--dx 0.002 ...] [--smoke]``
    (the default: 300 m/s at 2 mm, about a minute on one core; ``--smoke``: 4 mm, 50 us, in a
    temporary directory).

Output
    ``docs/figures/nose_force_<v>.png`` and a Markdown table on stdout: per spacing the depth,
    Forrestal's depth, and the mean force over the nose phase and over the tunnel, each against
    Forrestal's.

Units: SI inside (the figure in mm and kN).
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path
from typing import Any, Sequence

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from examples.common import (machine_note, markdown_table, reference_depth,  # noqa: E402
                             save_figure, study_parser)

FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"
OVERRIDES = {"output.frames": 0, "output.render": False, "numerics.threads": 1,
             "output.checkpoint_every": 0.0}


def forrestal_force(scene, depth: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Forrestal's resisting force [N] at nose depths ``depth`` (n,) [m] and projectile velocities
    ``velocity`` (n,) [m/s] (module docstring): the tunnel force at the given velocity beyond
    2 d, the nose phase's linear force before it (``c`` from his model's V1 at 2 d)."""
    from coupling.reference import forrestal_nstar, forrestal_s

    p = scene.projectile
    rho, fc, _ = scene.target.density_and_strength()
    d, m = p.diameter, p.effective_mass()
    area = math.pi * d * d / 4.0
    s, n = forrestal_s(fc), forrestal_nstar(p.crh)
    v0 = scene.impact.velocity
    v1sq = max((m * v0 * v0 - 0.5 * math.pi * d**3 * s * fc)
               / (m + 0.5 * math.pi * d**3 * n * rho), 0.0)
    c = area * (s * fc + n * rho * v1sq) / (2.0 * d)
    tunnel = area * (s * fc + n * rho * velocity**2)
    return np.where(depth >= 2.0 * d, tunnel, c * np.clip(depth, 0.0, None))


def run(velocity: float, dxs: Sequence[float], extra: dict[str, Any] | None = None
        ) -> list[dict[str, Any]]:
    """One shot per spacing; the history arrays and the scene of each."""
    from coupling import load_scene, simulate

    out = []
    for dx in dxs:
        scene = load_scene("forrestal").with_velocity(velocity).with_dx(dx).with_values(
            {**OVERRIDES, **(extra or {})}).resolved()
        r = simulate(scene)
        out.append({"dx": dx, "scene": scene, "history": r.history, "summary": r.summary})
    return out


def phase_means(row: dict[str, Any]) -> dict[str, float]:
    """Mean computed and Forrestal force [N] over the nose phase (depth < 2 d) and the tunnel,
    weighted by depth increments (an impulse per unit depth: the work)."""
    h, scene = row["history"], row["scene"]
    z, f, v = h["nose_depth_m"], h["contact_force_n"], h["velocity_m_s"]
    ok = z > 0.0
    z, f, v = z[ok], f[ok], v[ok]
    ff = forrestal_force(scene, z, v)
    dz = np.gradient(z)
    d2 = 2.0 * scene.projectile.diameter
    out = {}
    for name, sel in (("nose", z < d2), ("tunnel", z >= d2)):
        w = dz[sel]
        if w.sum() > 0.0:
            out[name] = float(np.sum(f[sel] * w) / w.sum())
            out[name + "_forrestal"] = float(np.sum(ff[sel] * w) / w.sum())
    return out


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    def pct(a, b):
        return f"{100.0 * (a / b - 1.0):+.0f} %" if a is not None and b else "-"

    cells = []
    for r in rows:
        m = phase_means(r)
        ref = float(reference_depth(r["scene"], r["scene"].impact.velocity))
        cells.append((f"{1e3 * r['dx']:g} mm", f"{r['summary']['penetration_depth_m']:.4f}",
                      f"{ref:.4f}", pct(r["summary"]["penetration_depth_m"], ref),
                      f"{1e-3 * m.get('nose', math.nan):.1f}",
                      pct(m.get("nose"), m.get("nose_forrestal")),
                      f"{1e-3 * m.get('tunnel', math.nan):.1f}",
                      pct(m.get("tunnel"), m.get("tunnel_forrestal"))))
    return markdown_table((("dx", "l"), ("depth [m]", "r"), ("Forrestal [m]", "r"),
                           ("error", "r"), ("mean force, nose phase [kN]", "r"),
                           ("vs Forrestal", "r"), ("mean force, tunnel [kN]", "r"),
                           ("vs Forrestal", "r")), cells)


def plot(rows: Sequence[dict[str, Any]], png: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for r in rows:
        h = r["history"]
        ax.plot(1e3 * h["nose_depth_m"], 1e-3 * h["contact_force_n"], lw=1.0,
                label=f"computed, dx {1e3 * r['dx']:g} mm")
    r = rows[-1]
    h = r["history"]
    ff = forrestal_force(r["scene"], h["nose_depth_m"], h["velocity_m_s"])
    ax.plot(1e3 * h["nose_depth_m"], 1e-3 * ff, "k--", lw=1.5,
            label="Forrestal's force at the computed velocity")
    d2 = 2e3 * r["scene"].projectile.diameter
    ax.axvline(d2, color="0.6", lw=0.8)
    ax.text(d2, ax.get_ylim()[1] * 0.95, " 2 d: end of the nose phase", color="0.4",
            va="top", fontsize=8)
    ax.set_xlabel("nose depth [mm]")
    ax.set_ylabel("resisting force [kN]")
    ax.set_xlim(left=0.0)
    ax.set_title(f"v0 = {r['scene'].impact.velocity:.0f} m/s, rigid projectile into the "
                 "grout", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return save_figure(fig, png)


def main(argv: list[str] | None = None) -> int:
    parser = study_parser(__doc__)
    parser.add_argument("--velocity", type=float, default=300.0)
    parser.add_argument("--dx", type=float, nargs="+", default=[0.002])
    a = parser.parse_args(argv)
    if a.plot_only:
        parser.error("--plot-only: this study keeps no run directories (it is a minute long)")
    if a.smoke:
        rows = run(a.velocity, [0.004], {"numerics.end_time": 5e-5})
        png = plot(rows, Path(tempfile.mkdtemp()) / "nose_force.png")
    else:
        rows = run(a.velocity, a.dx)
        png = plot(rows, FIGURES / f"nose_force_{a.velocity:.0f}.png")
    print(markdown(rows))
    print(f"\n{png} ({machine_note()})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
