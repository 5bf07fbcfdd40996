"""What do the wall options cost per step of a coupled run?

Question: the wall time of one coupled step (``coupling.simulation.Simulation.step``: the SPH
target with its wall particles, the penalty backstop, the rigid projectile) with
``numerics.wall_stress = "image"`` (default) and ``"extrapolated"`` (sph/wall.py: two more loops
over the wall rows and a share in the strain rate), from the same state in mid-penetration;
or, with ``--density M``, with ``numerics.wall_density = 1`` (default) and ``M`` (M times the
wall particles along the surface, coupling/wall.py).

Set-up: the default scene at 670 m/s and --dx (default 2 mm), run in image mode up to --t0
(default 150 us), its state copied into a second run with the extrapolated wall stress (with
``--density``: a second run of the other layout from t = 0 to --t0, since a state does not
carry over between wall layouts); then --blocks blocks of --steps steps, alternating between
the two runs (A B A B ..., so that a change of the machine's load hits both), each block timed.
Both runs go on from where their last block stopped (their states part as they go: the option
changes the answer).

Run::

    python benchmarks/wall_stress.py                       # about 3 min on one loaded core
    python benchmarks/wall_stress.py --dx 0.001 --t0 1e-4  # the fine end
    python benchmarks/wall_stress.py --density 4           # the denser wall, about 4 min

Output: per mode the median and the range of ms/step over the blocks and the median
particle-steps/s (target particles, wall rows not counted), the ratio of the medians, the
load average before and after, and as the LAST line one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def _load() -> str:
    return "load {:.2f}/{:.2f}/{:.2f}".format(*os.getloadavg())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.002)
    ap.add_argument("--velocity", type=float, default=670.0)
    ap.add_argument("--t0", type=float, default=1.5e-4, help="start of the timed blocks [s]")
    ap.add_argument("--steps", type=int, default=50, help="steps per block")
    ap.add_argument("--blocks", type=int, default=6, help="blocks per mode")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--density", type=int, default=0,
                    help="compare numerics.wall_density 1 against this (0: compare the wall "
                         "stresses instead)")
    args = ap.parse_args(argv)
    if args.density < 0 or args.density > 8:
        ap.error(f"--density = {args.density}: must be 0 (off) or 1-8")

    from coupling.scene import load_scene
    from coupling.simulation import Simulation

    values = {"output.frames": 0, "output.render": False, "numerics.threads": args.threads,
              "output.checkpoint_every": 0.0}
    base = load_scene("forrestal").with_velocity(args.velocity).with_dx(args.dx)
    before = _load()
    if args.density:
        a, b = "density 1", f"density {args.density}"
        sims = {a: Simulation(base.with_values({**values, "numerics.wall_density": 1})),
                b: Simulation(base.with_values({**values, "numerics.wall_density": args.density}))}
        for s in sims.values():
            while s.t < args.t0:
                s.step()
        sim = sims[a]
    else:
        a, b = "image", "extrapolated"
        sims = {a: Simulation(base.with_values({**values, "numerics.wall_stress": "image"}))}
        sim = sims[a]
        while sim.t < args.t0:
            sim.step()
        ext = Simulation(base.with_values({**values, "numerics.wall_stress": "extrapolated"}))
        ext.set_state(sim.get_state())
        sims[b] = ext
    for s in sims.values():          # compile and warm both paths
        for _ in range(3):
            s.step()
    times = {k: [] for k in sims}
    for _ in range(args.blocks):
        for mode, s in sims.items():
            t = time.perf_counter()
            for _ in range(args.steps):
                s.step()
            times[mode].append(1e3 * (time.perf_counter() - t) / args.steps)
    n = sim.target.state.x.shape[0]
    out = {"dx_m": args.dx, "particles": n,
           "wall_particles": {mode: len(s.wall) for mode, s in sims.items()},
           "steps_per_block": args.steps, "blocks": args.blocks, "threads": args.threads}
    for mode, ms in times.items():
        med = float(np.median(ms))
        key = mode.replace(" ", "_")
        out[f"{key}_ms_per_step"] = med
        out[f"{key}_particle_steps_per_s"] = n / (1e-3 * med)
        print(f"{mode:>12s}: {med:6.2f} ms/step (blocks {min(ms):.2f}-{max(ms):.2f}), "
              f"{n / (1e-3 * med):.3g} particle-steps/s, {len(sims[mode].wall)} wall particles")
    out["ratio"] = float(np.median(times[b]) / np.median(times[a]))
    print(f"{b} / {a}: {out['ratio']:.3f} ({n} particles, {args.threads} thread(s)); "
          f"{before} before, {_load()} after")
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
