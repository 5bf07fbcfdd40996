"""How fast is one SPH step of the concrete target?

Question: particle-steps per second of the uncoupled SPH target (neighbour list, rates, HJC
update, integration) at a given particle count and numba thread count, and where the time goes.
Goal: >= 1e6 particle-steps/s with 2 threads at 100k particles.

Set-up: a uniform lattice (sph.lattice.uniform) over a half-section of radius 0.15 m and thickness
about 0.3 m, dx chosen so that it holds about --particles particles, Song & Cai's HJC concrete
(sph.materials.song_cai_2003), axis mirror, free faces; impact-like loading: the particles with
r <= 6.45 mm (the Forrestal projectile's radius) and z <= 10 mm start with v_z = +670 m/s, so a
compressive wave runs in and the neighbour list is rebuilt as particles move.

Run::

    python benchmarks/sph_step.py --particles 100000 --threads 2      # < 1 min
    python benchmarks/sph_step.py --sweep                              # 5k/20k/100k/400k x 1/2 threads
    python benchmarks/sph_step.py --profile --threads 1                # CPU time per numba kernel
    python benchmarks/sph_step.py --neighbours --threads 2             # neighbour-list build only
    python benchmarks/sph_step.py --numerics scene --threads 2         # the scenes' numerics

``--numerics``: ``paper`` (default; ``sph.SPHNumerics()``: eqs. 8-9 as printed, h from the area),
``balsara`` (the scenes' numerics before the numerics issue: Balsara's factor, h from the area)
or ``scene`` (the scenes' defaults now: the Cullen & Dehnen switch, h from the density; the
wall particles of a coupled run are not part of this uncoupled benchmark).

Output: wall times, particle-steps/s, the split between neighbour search, rates, material update
and integration (sph.target.Target.timings), bytes per particle (arrays and RSS), the load average,
and as the LAST line one JSON object (particles, threads, steps, particle_steps_per_s, ...).
``--sweep`` runs each case in a fresh process and prints a table (and a JSON list last).

Measured (2026-12-12, 2-core virtual machine, shared; the calibration line tells how free the
cores were): 100k particles, 2 threads, 1.6-2.5e6 particle-steps/s in six runs (median 1.9e6;
49-62 ms/step: rates ~78 %, neighbours ~9 % with a rebuild every ~3 steps, integration ~9 %,
material ~2 %), 741 B per particle in arrays at every size; 1 thread 1.1-1.4e6 from 5k to 400k.
The README's performance section has the --sweep table and what limits the step. Cost: ~30 s
per run, ``--sweep`` ~4 min.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
from numba import njit, prange

FORRESTAL_RADIUS = 0.00645   # projectile radius [m]

#: the ``--numerics`` choices: keyword arguments of sph.SPHNumerics
NUMERICS = {"paper": {}, "balsara": {"viscosity_switch": "balsara"},
            "scene": {"viscosity_switch": "cullen_dehnen", "smoothing": "density"}}
IMPACT_DEPTH = 0.010         # depth of the moving block [m]
V_IMPACT = 670.0             # [m/s]


def rss_bytes() -> int:
    """Current resident set size of this process [bytes] (Linux /proc; 0 if unavailable)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


@njit(cache=True, parallel=True)
def _calibration_work(a):
    """A fixed, purely compute-bound parallel loop (100 sines per element)."""
    out = np.empty(a.size)
    for i in prange(a.size):
        acc = 0.0
        for k in range(100):
            acc += math.sin(a[i] + k)
        out[i] = acc
    return out


def calibrate(threads: int) -> dict:
    """How much CPU the machine gives us now: a fixed compute loop (0.4 G flop-ish) timed with
    1 thread and with ``threads``; speedup ~ threads on an idle machine, ~1 when another job holds
    the other core. Returns {"t1_s", "tn_s", "speedup"}."""
    import numba

    work = _calibration_work
    a = np.linspace(0.0, 1.0, 100_000)
    work(a)
    res = {}
    for key, t in (("t1_s", 1), ("tn_s", threads)):
        numba.set_num_threads(t)
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            work(a)
            best = min(best, time.perf_counter() - t0)
        res[key] = best
    numba.set_num_threads(threads)
    res["speedup"] = res["t1_s"] / res["tn_s"]
    return res


def build_target(particles: int, radius: float = 0.15, numerics: str = "paper"):
    """HJC target on a uniform lattice of about ``particles`` particles, impact block moving.

    The section is radius x 2 radius; dx = radius / n_r with n_r = round(sqrt(particles / 2)).
    """
    from sph import Target, lattice, materials
    from sph.target import SPHNumerics

    n_r = max(4, int(round(math.sqrt(particles / 2.0))))
    dx = radius / n_r
    mat = materials.song_cai_2003()
    parts = lattice.uniform(radius, 2 * n_r * dx, dx, rho0=mat)
    hit = (parts.x[:, 0] <= max(FORRESTAL_RADIUS, 2 * dx)) & (parts.x[:, 1] <= max(IMPACT_DEPTH, 3 * dx))
    parts.v[hit, 1] = V_IMPACT
    target = Target(parts, mat, numerics=SPHNumerics(**NUMERICS[numerics]))
    target.serial_below = 0          # measure the thread count asked for, even for small targets
    return target, dx


def array_bytes(target) -> int:
    """Bytes held in numpy arrays by the target (state, work arrays, neighbour list)."""
    seen, total = set(), 0

    def add(a):
        nonlocal total
        if isinstance(a, np.ndarray) and id(a) not in seen:
            seen.add(id(a))
            total += a.nbytes

    for a in target.state:
        add(a)
    for obj in (target, target.nlist):
        for v in vars(obj).values():
            add(v)
    return total


def run(particles: int, threads: int, steps: int | None, warmup: int = 3, seconds: float = 20.0,
        calibration: bool = True, numerics: str = "paper") -> dict:
    """Build, warm up, time ``steps`` steps (None: as many as fit in ``seconds``); return the figures.

    calibration: time a fixed compute loop before and after (see ``calibrate``)."""
    import numba

    if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
        raise SystemExit(f"--threads = {threads} is out of range: 1..{numba.config.NUMBA_NUM_THREADS}")
    cal0 = calibrate(min(2, numba.config.NUMBA_NUM_THREADS)) if calibration else None
    numba.set_num_threads(threads)
    load0 = os.getloadavg()
    rss0 = rss_bytes()
    t0 = time.perf_counter()
    target, dx = build_target(particles, numerics=numerics)
    t_build = time.perf_counter() - t0
    n = target.state.x.shape[0]
    t0 = time.perf_counter()
    for _ in range(warmup):
        target.step()
    t_warm = time.perf_counter() - t0
    tim0 = dict(target.timings)
    builds0 = target.nlist.n_builds
    cpu0 = time.process_time()
    t0 = time.perf_counter()
    dts = []
    while len(dts) < (steps if steps is not None else 10**9):
        dts.append(target.step())
        if steps is None and time.perf_counter() - t0 >= seconds:
            break
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    steps = len(dts)
    split = {k: target.timings[k] - tim0[k] for k in target.timings}
    msg = target.check_finite()
    out = {
        "particles": int(n),
        "threads": int(threads),
        "numerics": numerics,
        "steps": int(steps),
        "wall_s": wall,
        "step_ms": 1e3 * wall / steps,
        "particle_steps_per_s": n * steps / wall,
        "cpu_s": cpu,
        "particle_steps_per_cpu_s": n * steps / cpu,
        "split_s": split,
        "other_s": wall - sum(split.values()),
        "neighbour_builds": int(target.nlist.n_builds - builds0),
        "neighbour_build_ms": 1e3 * target.nlist.build_time,
        "mean_neighbours": float(target.nlist.cnt.mean()),
        "bytes_per_particle_arrays": array_bytes(target) / n,
        "bytes_per_particle_rss": (rss_bytes() - rss0) / n,
        "dx_m": dx,
        "dt_s": float(np.mean(dts)),
        "setup_s": t_build,
        "warmup_s": t_warm,
        "loadavg_before": load0,
        "loadavg_after": os.getloadavg(),
        "calibration_before": cal0,
        "calibration_after": calibrate(min(2, numba.config.NUMBA_NUM_THREADS)) if calibration else None,
        "finite": msg is None,
    }
    return out


def profile_kernels(particles: int, threads: int, steps: int = 10) -> list[tuple[str, int, float]]:
    """CPU time per function (numba kernels appear by name) over ``steps`` steps, by cProfile.

    CPU time of the process (all threads), so the figures hold when other jobs share the cores;
    with 1 thread it is the work of each kernel. Returns [(function, calls, total CPU s)].
    """
    import cProfile
    import pstats

    import numba

    numba.set_num_threads(threads)
    target, _ = build_target(particles)
    for _ in range(3):
        target.step()
    prof = cProfile.Profile(time.process_time)  # CPU time: robust when the cores are shared
    prof.enable()
    for _ in range(steps):
        target.step()
    prof.disable()
    st = pstats.Stats(prof)
    rows = [(f"{os.path.basename(k[0])}:{k[2]}", v[1], v[2]) for k, v in st.stats.items()]
    rows = sorted(rows, key=lambda r: -r[2])
    # the idempotent phases again, as the minimum wall time of 15 calls (robust to shared cores)
    for name, fn in (("min of 15: Target.compute_rates", target.compute_rates),
                     ("min of 15: NeighbourList.build",
                      lambda: target.nlist.build(target.state.x, target.nlist._hh_ref))):
        best = math.inf
        for _ in range(15):
            t0 = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - t0)
        rows.insert(0, (name, 1, best * steps))  # scaled like the per-step totals
    return rows


def time_neighbour_build(particles: int, threads: int, repeats: int = 10) -> dict:
    """Wall time of a full neighbour-list build (sph.neighbours) on a uniform lattice of about
    ``particles`` and on a 3-level graded lattice of similar count: min and median [s]."""
    import numba

    from sph import lattice
    from sph.kernel import half_h
    from sph.neighbours import NeighbourList

    numba.set_num_threads(threads)
    n_r = max(4, int(round(math.sqrt(particles / 2.0))))
    dx = 0.15 / n_r
    lats = {"uniform": lattice.uniform(0.15, 2 * n_r * dx, dx),
            # fine core 1/4 of the radius and 1/3 of the depth, 2 dx and 4 dx outside
            "graded": lattice.graded(0.3, 0.6, 0.75 * dx, 0.075, 0.2, levels=3)}
    out = {}
    for name, lat in lats.items():
        hh = half_h(lat.area)
        nl = NeighbourList()
        nl.build(lat.x, hh)
        times = []
        for _ in range(repeats):
            nl.build(lat.x, hh)
            times.append(nl.build_time)
        out[name] = {"particles": int(len(lat.x)), "min_s": min(times),
                     "median_s": float(np.median(times)), "mean_neighbours": float(nl.cnt.mean())}
    return out


def report(r: dict) -> None:
    print(f"particles {r['particles']}, threads {r['threads']}, dx {1e3 * r['dx_m']:.3f} mm, "
          f"dt {1e9 * r['dt_s']:.1f} ns, mean neighbours {r['mean_neighbours']:.1f}")
    print(f"setup {r['setup_s']:.2f} s, warm-up {r['warmup_s']:.2f} s")
    print(f"{r['steps']} steps in {r['wall_s']:.2f} s: {r['step_ms']:.1f} ms/step, "
          f"{r['particle_steps_per_s']:.3g} particle-steps/s (process CPU {r['cpu_s']:.1f} s: "
          f"{r['particle_steps_per_cpu_s']:.3g} particle-steps per CPU-second)")
    for k, v in list(r["split_s"].items()) + [("other", r["other_s"])]:
        print(f"  {k:<11s} {v:7.2f} s  {100 * v / r['wall_s']:5.1f} %  {1e3 * v / r['steps']:7.2f} ms/step")
    print(f"  neighbour builds {r['neighbour_builds']} (last {r['neighbour_build_ms']:.1f} ms)")
    print(f"memory: {r['bytes_per_particle_arrays']:.0f} B/particle in arrays, "
          f"{r['bytes_per_particle_rss']:.0f} B/particle RSS growth")
    print(f"load average before {r['loadavg_before'][0]:.2f}, after {r['loadavg_after'][0]:.2f}"
          f" (2 cores{'' if r['finite'] else '; WARNING: non-finite state'})")
    c0, c1 = r["calibration_before"], r["calibration_after"]
    if c0 is None:
        return
    print(f"calibration loop: 1 thread {1e3 * c0['t1_s']:.0f} / {1e3 * c1['t1_s']:.0f} ms, "
          f"2 threads speedup {c0['speedup']:.2f} / {c1['speedup']:.2f} (before / after;"
          f" a speedup near 2 means both cores were free)")


def sweep(steps: int | None, seconds: float) -> list[dict]:
    rows = []
    for n in (5_000, 20_000, 100_000, 400_000):
        for t in (1, 2):
            cmd = [sys.executable, os.path.abspath(__file__), "--particles", str(n), "--threads", str(t),
                   "--seconds", str(seconds)]
            if steps:
                cmd += ["--steps", str(steps)]
            res = subprocess.run(cmd, capture_output=True, text=True, check=True)
            rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
            r = rows[-1]
            print(f"{r['particles']:>8d} {r['threads']:>2d} {r['steps']:>5d} {r['step_ms']:>9.1f} "
                  f"{r['particle_steps_per_s']:>10.3g} "
                  + " ".join(f"{100 * v / r['wall_s']:>6.1f}" for v in r["split_s"].values())
                  + f" {r['bytes_per_particle_arrays']:>6.0f} {r['loadavg_after'][0]:>5.2f}"
                  + f" {r['calibration_before']['speedup']:>4.2f}/{r['calibration_after']['speedup']:<4.2f}",
                  flush=True)
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=100_000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=None, help="steady steps (default: as many as fit in --seconds)")
    ap.add_argument("--seconds", type=float, default=20.0, help="target duration of the steady steps")
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--sweep", action="store_true", help="5k/20k/100k/400k x 1/2 threads, fresh processes")
    ap.add_argument("--profile", action="store_true", help="CPU time per kernel over 10 steps (cProfile)")
    ap.add_argument("--neighbours", action="store_true", help="time the neighbour-list build only")
    ap.add_argument("--numerics", choices=tuple(NUMERICS), default="paper",
                    help="SPH numerics (module docstring)")
    a = ap.parse_args(argv)
    if a.neighbours:
        res = time_neighbour_build(a.particles, a.threads)
        for name, v in res.items():
            print(f"{name:<8s} {v['particles']:>8d} particles, {a.threads} threads: build "
                  f"{1e3 * v['min_s']:.1f} ms min, {1e3 * v['median_s']:.1f} ms median "
                  f"({v['mean_neighbours']:.1f} neighbours)")
        print(json.dumps({"threads": a.threads, "neighbour_build": res}))
        return
    if a.profile:
        rows = profile_kernels(a.particles, a.threads)
        print(f"{'function (CPU s; min-of-15 rows: wall)':<40s} {'calls':>6s} {'s':>8s} {'ms/step':>8s}")
        for name, calls, tot in rows[:17]:
            print(f"{name:<40s} {calls:>6d} {tot:>8.3f} {100 * tot:>8.2f}")
        print(json.dumps({"particles": a.particles, "threads": a.threads, "steps": 10,
                          "kernels_s": {n: t for n, _, t in rows[:17]}}))
        return
    if a.sweep:
        print("particles th steps  ms/step  p-steps/s  %neigh  %rates  %mat  %integ  B/part  load"
              "  2-thread speedup of the calibration loop before/after (2 = cores free)")
        rows = sweep(a.steps, a.seconds)
        print(json.dumps(rows))
        return
    r = run(a.particles, a.threads, a.steps, a.warmup, a.seconds, numerics=a.numerics)
    report(r)
    print(json.dumps(r))


if __name__ == "__main__":
    main()
