"""Helpers shared by the research scripts in ``examples/`` (not a study of its own).

- :func:`run_tracked`: a sweep runner (``coupling.sweep.sweep(..., runner=run_tracked)``) that runs
  a case like ``penetrate run`` without frames and also tracks, at every step, the largest von
  Mises stress in the projectile (elastic bodies; ``body.fields()["von_mises"]``, one value per
  element [Pa]). It writes ``scene.toml``, ``history.csv`` (with an extra ``von_mises_max_pa``
  column) and ``summary.json`` (with ``peak_von_mises_pa``, ``peak_time_s``, ``peak_depth_m``,
  ``peak_z_from_tip_m``) in the case directory, so the sweep sees a normal finished case.
- :func:`case_summaries`: the ``summary.json`` of every case directory of a sweep directory.
- :func:`history`: a case's ``history.csv`` as arrays.
- :func:`machine_note`: cores and load average, for the wall times the documents quote.
- :func:`reference_depth`: Forrestal's depth with a scene's own projectile and target.
- :func:`markdown_table`: the Markdown tables the studies print for docs/results.md.

Units: SI throughout (m, s, m/s, Pa).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

#: Finished statuses (as ``coupling.sweep.TERMINAL_STATUSES``).
DONE = ("stopped", "rebounded", "perforated", "end_time", "unstable")

#: Where the studies keep their run directories (``RUNS/<study>/`` in the scripts' docstrings):
#: ``$PENETRATE_STUDY_RUNS``, else ``runs/studies`` in the repository. A sweep refuses a finished
#: case directory that holds another scene, so after a change of the scene's auto-sizing point
#: the variable at a fresh directory to re-run (docs/results.md).
RUNS = Path(os.environ.get("PENETRATE_STUDY_RUNS")
            or Path(__file__).resolve().parent.parent / "runs" / "studies")

#: The smoke-mode overrides: 4 mm, 50 us, no frames, one thread.
SMOKE = {"target.dx": 0.004, "numerics.end_time": 5e-5, "output.frames": 0,
         "output.render": False, "numerics.threads": 1, "output.checkpoint_every": 0}


def study_parser(doc: str):
    """The argument parser every study script starts from: its description (the first line of
    ``doc``) and the options they all take: ``--workers`` (sweep workers, default 2),
    ``--plot-only`` and ``--smoke``."""
    import argparse

    parser = argparse.ArgumentParser(description=doc.split("\n")[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--plot-only", action="store_true",
                        help="do not run anything: tables and figures from the finished cases")
    parser.add_argument("--smoke", action="store_true",
                        help="a tiny version in a temporary directory (seconds)")
    return parser


def markdown_table(columns: Sequence[tuple[str, str]], rows: Iterable[Sequence[str]]) -> str:
    """A Markdown table: ``columns`` are ``(title, align)``, align ``"l"`` (``---``) or ``"r"``
    (``---:``, numbers); ``rows`` the cells of each row, already formatted."""
    out = ["| " + " | ".join(title for title, _ in columns) + " |",
           "| " + " | ".join("---:" if align == "r" else "---" for _, align in columns) + " |"]
    out += ["| " + " | ".join(cells) + " |" for cells in rows]
    return "\n".join(out)


def machine_note() -> str:
    """``"2 cores, load 2.31/2.40/2.30"`` (os.getloadavg over 1, 5, 15 min)."""
    la = os.getloadavg()
    return f"{os.cpu_count()} cores, load {la[0]:.2f}/{la[1]:.2f}/{la[2]:.2f}"


def wall_simulation(scene):
    """A :class:`coupling.simulation.Simulation` of ``scene``, which must resolve to wall
    particles (the studies of the wall and its backstop); SystemExit with a one-line reason
    otherwise."""
    from coupling.simulation import Simulation

    sim = Simulation(scene)
    if sim.wall is None:
        raise SystemExit("this scene has no wall particles (numerics.wall resolved to "
                         "'penalty'): use a finer target.dx or numerics.wall = 'particles'")
    return sim


def reference_depth(scene, velocity: float | np.ndarray) -> float | np.ndarray:
    """Forrestal's depth [m] at ``velocity`` [m/s] for the scene's projectile (mass, diameter,
    CRH) and target (density, strength): ``coupling.reference.forrestal_depth``."""
    from coupling.reference import forrestal_depth

    rho, fc, _ = scene.target.density_and_strength()
    p = scene.projectile
    return forrestal_depth(velocity, p.effective_mass(), p.diameter, p.crh, rho, fc)


def run_tracked(scene, out_dir: str) -> dict[str, Any]:
    """Run one case and track the projectile's peak von Mises stress; return the summary.

    scene: a :class:`coupling.scene.Scene`; out_dir: the case directory (new). The loop is
    :meth:`coupling.simulation.Simulation.frames`; a history row every
    ``scene.output.history_every`` steps and at the end. Frames and checkpoints are not written
    (a stopped sweep restarts such a case from t = 0).

    Extra summary fields: ``peak_von_mises_pa`` (largest element von Mises stress over the run
    [Pa], 0 for a rigid body), ``peak_time_s`` [s], ``peak_depth_m`` (nose depth then [m]),
    ``peak_z_from_tip_m`` (axial distance of that element's centroid behind the nose tip [m]),
    ``peak_p99_von_mises_pa`` (largest over the run of the 99th percentile over the elements
    [Pa]: ignores the one or two elements at the contact tip), ``peak_shank_von_mises_pa``
    (largest over the run and over the elements behind the nose, i.e. more than one nose length
    behind the tip [Pa]),
    ``track_overhead_s`` (wall time spent on the tracking itself [s]).
    """
    from coupling.output import RunWriter
    from coupling.simulation import Simulation

    if not scene.is_resolved():
        scene = scene.resolved()
    writer = RunWriter(out_dir)
    writer.write_scene(scene)
    sim = Simulation(scene)
    elastic = sim.body.model == "elastic"
    peak, t_peak, d_peak, z_peak, overhead = 0.0, 0.0, 0.0, 0.0, 0.0
    p99_peak, shank_peak = 0.0, 0.0
    every = scene.output.history_every

    nose_len = scene.projectile.nose_length()

    def vm_now() -> tuple[float, float, float, float]:
        """(max, centroid z of the max element, 99th percentile, max over the shank) [Pa, m]."""
        f = sim.body.fields()
        vm = f["von_mises"]
        zc = f["x"][sim.body.mesh.t[:3], 1].mean(axis=0)        # element centroids z (n_el,)
        k = int(np.argmax(vm))
        shank = zc < zc.max() - nose_len
        return (float(vm[k]), float(zc[k]), float(np.percentile(vm, 99.0)),
                float(vm[shank].max()) if shank.any() else 0.0)

    row = sim.record()
    row["von_mises_max_pa"] = 0.0
    writer.append_history(row)
    for frame in sim.frames(every=1):
        vm = 0.0
        if elastic:
            t0 = time.perf_counter()
            vm, z_c, p99, shank = vm_now()
            p99_peak, shank_peak = max(p99_peak, p99), max(shank_peak, shank)
            if vm > peak:
                tip = sim.body.nose_tip()[0][1]
                peak, t_peak, d_peak, z_peak = vm, sim.t, float(tip), float(tip - z_c)
            overhead += time.perf_counter() - t0
        if frame.status is not None or frame.step % every == 0:
            row = dict(frame.record)
            row["von_mises_max_pa"] = vm
            writer.append_history(row)
    summary = sim.summary()
    summary.update(peak_von_mises_pa=peak, peak_time_s=t_peak, peak_depth_m=d_peak,
                   peak_z_from_tip_m=z_peak, peak_p99_von_mises_pa=p99_peak,
                   peak_shank_von_mises_pa=shank_peak, track_overhead_s=overhead,
                   projectile_mesh_size_m=float(scene.projectile.mesh_size))
    writer.write_summary(summary)
    writer.close()
    return summary


def case_summaries(sweep_dir: str | Path) -> dict[str, dict[str, Any]]:
    """``{case name: summary dict}`` of the finished cases in ``sweep_dir`` (sorted by name)."""
    out: dict[str, dict[str, Any]] = {}
    for path in sorted(Path(sweep_dir).glob("*/summary.json")):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if data.get("status") in DONE:
            out[path.parent.name] = data
    return out


def history(case_dir: str | Path) -> dict[str, np.ndarray]:
    """``case_dir/history.csv`` as ``{column: array}`` (SI)."""
    from coupling.simulation import read_history

    return read_history(Path(case_dir) / "history.csv")


def save_figure(fig, png: Path, dpi: int = 120) -> Path:
    """Lay out, write and close a matplotlib figure (creating its folder); returns the path."""
    import matplotlib.pyplot as plt

    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=dpi)
    plt.close(fig)
    return png
