"""``penetrate sweep``: every (velocity, dx, projectile model) combination of a scene, on Dask.

Each case is one ``penetrate run`` (:func:`run_case`, a wrapper of
:func:`coupling.simulation.run_scene`) writing its own run directory ``DIR/<case>/``, named
deterministically by :func:`case_name` (``v0670_dx0.002_rigid``). The sweep rewrites
``DIR/sweep.csv`` atomically every time a case finishes (``dask.distributed.as_completed``):
one row per case with ``case``, ``status``, ``error`` and the fields of the case's summary
(``pending`` rows for cases not finished yet).

Statuses: a run's own (``stopped``, ``rebounded``, ``perforated``, ``end_time``, ``unstable``:
:data:`TERMINAL_STATUSES`; or ``interrupted``), ``failed`` (the runner raised; ``error`` holds
the exception in one line), ``worker_died`` (the worker process died while running it:
``KilledWorker``, or the task was cancelled), ``interrupted`` (the sweep was stopped by Ctrl-C
while the case ran) or ``pending``. A failed or dead case's directory holds ``error.txt`` (the
message and the worker's traceback); a failed case never stops the others. Running the same
sweep again skips the cases whose directory holds a ``summary.json`` with a terminal status,
resumes the interrupted ones that have a checkpoint (:func:`resumable`) and runs the others again
from the start (their stale directory is removed first).

Where the cases run: a local Dask cluster sized to the cores, or an existing one
(:mod:`coupling.cluster`). Tasks are submitted with ``retries=0`` and at most as many at a time
as the cluster has worker threads, so a worker that dies takes only its own case with it (a
task queued on a worker is counted as "running there" by the scheduler when that worker dies).

Python API (research scripts)::

    from coupling.sweep import sweep
    rows = sweep("forrestal", [371, 590, 670, 722, 1126], dxs=[0.002], models=["rigid"],
                 out_dir="runs/sweep", overrides={"output.frames": 0})
    depths = {r["case"]: r["penetration_depth_m"] for r in rows}

The local workers are started with ``spawn``: a script that calls :func:`sweep` must do so under
``if __name__ == "__main__":``. A custom ``runner`` must be importable by the workers (a
module-level function of an importable module).

Command line (parsed in ``coupling/cli.py``, which calls :func:`sweep`)::

    penetrate sweep forrestal --velocities 371,590,670,722,1126 --dx 0.002 \\
        --projectile rigid,elastic --set output.frames=0 --out runs/sweep
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import logging
import os
import shutil
import uuid
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from fem import MODELS

from .cluster import (available_cores, connect, plan_workers, quiet_distributed,
                      start_local_cluster, threads_per_host)
from .errors import OutputError, SceneError

log = logging.getLogger(__name__)

#: Run statuses after which a case counts as done: a re-run skips it.
TERMINAL_STATUSES = ("stopped", "rebounded", "perforated", "end_time", "unstable")
#: Statuses the sweep itself gives a case.
FAILED, WORKER_DIED, PENDING, INTERRUPTED = "failed", "worker_died", "pending", "interrupted"

CSV_NAME = "sweep.csv"
#: Written into a case directory whose case failed: status, message, worker traceback.
ERROR_NAME = "error.txt"
#: The first columns of sweep.csv; the summary's other fields follow (:data:`SUMMARY_ORDER`
#: first, then any others in the order they appear).
LEAD_COLUMNS = ("case", "status", "error", "impact_velocity_m_s", "dx_m", "projectile_model")
SUMMARY_ORDER = ("penetration_depth_m", "reference_depth_m", "final_velocity_m_s",
                 "residual_velocity_m_s", "n_particles", "n_steps", "time_s", "wall_time_s",
                 "threads", "energy_error", "momentum_error", "message")

#: The signature of a per-case runner: ``runner(scene, out_dir) -> summary dict``.
Runner = Callable[[Any, str], Mapping[str, Any]]


# --------------------------------------------------------------------------------------------
# cases
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One run of a sweep.

    name: directory name (:func:`case_name`); velocity [m/s]; dx finest spacing [m]; model
    ``"rigid"|"elastic"``; scene: the resolved :class:`coupling.scene.Scene` it runs.
    """

    name: str
    velocity: float
    dx: float
    model: str
    scene: Any

    def cost(self) -> float:
        """Relative cost estimate, particles x steps ~ radius thickness end_time / dx^3."""
        t, n = self.scene.target, self.scene.numerics
        return float(t.radius * t.thickness * n.end_time / t.dx**3)


def _number_text(value: float, width: int) -> str:
    """``670 -> '0670'`` (zero-padded integer part), ``670.5 -> '0670.5'``."""
    whole, frac = f"{float(value):.6f}".split(".")
    frac = frac.rstrip("0")
    return f"{int(whole):0{width}d}" + (f".{frac}" if frac else "")


def case_name(velocity: float, dx: float, model: str) -> str:
    """The case's directory name, e.g. ``case_name(670, 0.002, "rigid") == "v0670_dx0.002_rigid"``.

    velocity [m/s] zero-padded to 4 digits (names sort by velocity), up to 6 decimals;
    dx [m] in ``%g`` form; the projectile model.
    """
    return f"v{_number_text(velocity, 4)}_dx{dx:g}_{model}"


def _as_list(values: Any) -> list:
    """A list from a list, one value, None ([]) or a comma-separated string."""
    if values is None:
        return []
    if isinstance(values, str):
        return [item.strip() for item in values.split(",")]
    if not isinstance(values, Iterable):
        values = [values]
    return [v.item() if hasattr(v, "item") else v for v in values]      # numpy scalars


def _checked(option: str, fn: Callable[[], Any]) -> Any:
    """Run ``fn`` and prefix the option to a SceneError it raises (one line)."""
    try:
        return fn()
    except SceneError as exc:
        raise SceneError(f"{option}: {exc}") from exc


def make_cases(scene, velocities: Any, dxs: Any = None, models: Any = None,
               overrides: Mapping[str, Any] | None = None, threads: int | None = None
               ) -> list[Case]:
    """The resolved cases of a sweep, in the order velocity, dx, model (nested loops).

    scene: a :class:`~coupling.scene.Scene`, a built-in scene name or a TOML path;
    velocities [m/s], dxs [m] (default: the scene's ``target.dx``), models (default: the
    scene's ``projectile.model``): lists of numbers or strings with units (``"1.1 km/s"``), or
    one comma-separated string; overrides: ``{"section.key": value}`` applied first;
    threads: ``numerics.threads`` of every case (None: keep the scene's).

    Raises :class:`SceneError` naming the option (``--velocities``, ``--dx``, ``--projectile``,
    ``--set``) for an empty velocity list, a non-number, a value out of range, an unknown model
    or two values that give the same case name. Repeated values are run once.
    """
    from .scene import Scene, load_scene

    base = scene if isinstance(scene, Scene) else load_scene(scene)
    if overrides:
        base = _checked("--set", lambda: base.with_values(dict(overrides)))
    v_list = _as_list(velocities)
    if not v_list or any(isinstance(v, str) and not v for v in v_list):
        raise SceneError(f"--velocities = {velocities!r} has an empty entry or is empty: give a "
                         "comma-separated list of striking velocities > 0 and <= 5000 m/s")
    dx_list = _as_list(dxs) or [base.target.dx]
    if any(isinstance(d, str) and not d for d in dx_list):
        raise SceneError(f"--dx = {dxs!r} has an empty entry: give a comma-separated list of "
                         "particle spacings [m] > 0 (the scene limits target.dx)")
    model_list = _as_list(models) or [base.projectile.model]
    for m in model_list:
        if m not in MODELS:
            raise SceneError(f"--projectile = {m!r} is not allowed: choose from "
                             f"{', '.join(MODELS)} (comma-separated)")
    if threads is not None:
        base = _checked("numerics.threads", lambda: base.with_threads(int(threads)))

    by_velocity = [_checked("--velocities", lambda v=v: base.with_velocity(v)) for v in v_list]
    cases: list[Case] = []
    seen: dict[str, tuple] = {}
    for sv in by_velocity:
        for dx in dx_list:
            sd = _checked("--dx", lambda: sv.with_dx(dx)) if dxs else sv   # (a wall has no dx)
            for model in model_list:
                s = _checked("--projectile", lambda: sd.with_projectile_model(model))
                s = _checked("scene", s.resolved)
                key = (s.impact.velocity, s.target.dx, s.projectile.model)
                name = case_name(*key)
                if name in seen:
                    if seen[name] == key:
                        continue                       # a repeated value: run it once
                    raise SceneError(f"--velocities/--dx: {seen[name]} and {key} give the same "
                                     f"case name {name!r}: use values that differ more")
                seen[name] = key
                cases.append(Case(name, *key, scene=s))
    return cases


# --------------------------------------------------------------------------------------------
# one case (runs on a worker)
# --------------------------------------------------------------------------------------------

def run_case(scene, out_dir: str) -> dict[str, Any]:
    """The default runner: ``coupling.simulation.run_scene(scene, out_dir)`` without a
    progress bar (``penetrate run`` of one case). Returns the summary dict.

    ``out_dir`` is either new or holds an interrupted run of this scene with its checkpoint
    (the sweep leaves nothing else there, :func:`resumable`): that run is resumed
    (``penetrate run --resume``)."""
    from . import simulation

    resume = (Path(out_dir) / "checkpoint.npz").is_file()
    return dict(simulation.run_scene(scene, out_dir, resume=resume, progress=False))


def resumable(case_dir: Path, scene) -> bool:
    """True when ``case_dir`` holds an interrupted run of ``scene`` that can go on: a
    checkpoint.npz and scene.toml of the same physics, no terminal summary, and no
    ``error.txt`` (a case that failed or killed its worker starts again from t = 0)."""
    case_dir = Path(case_dir)
    return ((case_dir / "checkpoint.npz").is_file() and (case_dir / "scene.toml").is_file()
            and not (case_dir / ERROR_NAME).exists() and finished_summary(case_dir) is None
            and _scene_difference(case_dir, scene) is None)


def _execute(runner: Runner, scene, out_dir: str,
             host_threads: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The task body: give a case with ``numerics.threads = 0`` its share of the worker's
    machine, ``cores // (threads of all the workers on that host)`` (``host_threads``:
    :func:`threads_per_host`), run it, and check that the runner returned a summary dict."""
    from distributed import get_worker
    from distributed.comm import get_address_host

    try:
        worker = get_worker()
    except ValueError:                          # outside a worker (tests): keep 0 = all cores
        worker = None
    if scene.numerics.threads == 0 and worker is not None:
        slots = max(int(worker.state.nthreads),
                    (host_threads or {}).get(get_address_host(worker.address), 0))
        scene = scene.with_threads(max(1, available_cores() // slots))
    summary = runner(scene, out_dir)
    if not isinstance(summary, Mapping):
        raise TypeError(f"the runner returned {type(summary).__name__}, not a summary dict")
    return dict(summary)


# --------------------------------------------------------------------------------------------
# the case directories and sweep.csv
# --------------------------------------------------------------------------------------------

def read_summary(case_dir: Path) -> dict[str, Any] | None:
    """``case_dir/summary.json`` as a dict, or None when missing or unreadable."""
    path = Path(case_dir) / "summary.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def finished_summary(case_dir: Path) -> dict[str, Any] | None:
    """The summary of a finished case (status in :data:`TERMINAL_STATUSES`), else None."""
    summary = read_summary(case_dir)
    if summary is not None and summary.get("status") in TERMINAL_STATUSES:
        return summary
    return None


def _flat(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _scene_difference(case_dir: Path, scene) -> str | None:
    """How ``case_dir/scene.toml`` differs from ``scene``, or None (also None when there is no
    readable scene.toml). ``numerics.threads``, the names and the ``[output]`` section are
    ignored: they do not change the physics. A stored scene written before a key existed is
    resolved first (the key's "auto")."""
    from .scene import load_scene

    path = Path(case_dir) / "scene.toml"
    if not path.is_file():
        return None
    try:
        stored = load_scene(path)
        stored = _flat((stored if stored.is_resolved() else stored.resolved()).to_dict())
    except SceneError:
        return None
    wanted = _flat(scene.to_dict())
    for key in sorted(set(stored) | set(wanted)):
        if key in ("numerics.threads", "name", "description") or key.startswith("output."):
            continue                      # not physics: threads, names, what gets written
        if stored.get(key) != wanted.get(key):
            return f"{key} = {stored.get(key)!r} there, {wanted.get(key)!r} now"
    return None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _row(case: Case, status: str, error: str = "",
         summary: Mapping[str, Any] | None = None) -> dict[str, Any]:
    row: dict[str, Any] = {"case": case.name, "status": status, "error": error,
                           "impact_velocity_m_s": case.velocity, "dx_m": case.dx,
                           "projectile_model": case.model}
    for key, value in (summary or {}).items():
        if key not in ("status", "impact_velocity_m_s", "dx_m", "projectile_model") \
                or key not in row:
            row[key] = value
    return row


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return str(value)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write the rows to ``path`` atomically (temporary file + ``os.replace``); columns:
    :data:`LEAD_COLUMNS`, then :data:`SUMMARY_ORDER`, then the rest in order of appearance.
    Floats are written with ``repr`` (exact)."""
    from .output import atomic_write_text

    present: dict[str, None] = {}
    for row in rows:
        present.update(dict.fromkeys(row))
    columns = list(LEAD_COLUMNS) + [c for c in SUMMARY_ORDER if c in present]
    columns += [c for c in present if c not in columns]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_csv_value(row.get(c)) for c in columns])
    atomic_write_text(Path(path), buf.getvalue())


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """``sweep.csv`` as a list of dicts of strings (one per case)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _prepare_out_dir(out_dir: Path) -> None:
    where = str(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"--out {where!r} is an existing file, not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out {where!r} cannot be created: {exc.strerror or exc}") from exc
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise OutputError(f"--out {where!r} is not writable")


# --------------------------------------------------------------------------------------------
# the sweep
# --------------------------------------------------------------------------------------------

def _write_error(case_dir: Path, status: str, error: str, future) -> None:
    """``case_dir/error.txt``: the status, the message and the worker's traceback (if any)."""
    import traceback

    from .output import atomic_write_text

    text = f"{status}: {error}\n"
    with contextlib.suppress(Exception):
        tb = future.traceback()
        if tb is not None:
            text += "\nTraceback (on the worker):\n" + "".join(traceback.format_tb(tb))
    with contextlib.suppress(OSError):
        case_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(case_dir / ERROR_NAME, text)


def _outcome(future) -> tuple[str, str, dict[str, Any] | None]:
    """``(status, error, summary)`` of a completed future."""
    from distributed import KilledWorker

    if future.status == "cancelled":
        return WORKER_DIED, "the task was cancelled (its worker or the scheduler was lost)", None
    try:
        summary = future.result()
    except KilledWorker as exc:
        return WORKER_DIED, f"the worker running it died ({_one_line(exc)})", None
    except Exception as exc:  # noqa: BLE001 - any error of a case is that case's failure
        if "CancelledError" in type(exc).__name__ or "cancelled" in future.status:
            return WORKER_DIED, f"the task was cancelled ({_one_line(exc)})", None
        return FAILED, _one_line(exc), None
    except BaseException as exc:           # asyncio.CancelledError is a BaseException
        if "CancelledError" in type(exc).__name__:
            return WORKER_DIED, f"the task was cancelled ({_one_line(exc)})", None
        raise
    status = summary.get("status")
    return (str(status) if status else "unknown"), "", summary


def sweep(scene, velocities: Any, dxs: Any = None, models: Any = None, *,
          out_dir: str | Path, scheduler=None, workers: int | None = None,
          runner: Runner | None = None, overrides: Mapping[str, Any] | None = None,
          progress: bool = False, connect_timeout: float = 10.0) -> list[dict[str, Any]]:
    """Run every (velocity, dx, model) case of ``scene`` on Dask; return one row per case.

    Parameters
    ----------
    scene : a :class:`~coupling.scene.Scene`, a built-in scene name or a TOML path.
    velocities : striking velocities [m/s] (numbers or strings with units, or "371,590").
    dxs : finest particle spacings [m] (default: the scene's ``target.dx``).
    models : projectile models, ``"rigid"``/``"elastic"`` (default: the scene's).
    out_dir : the sweep directory: ``out_dir/<case>/`` per case and ``out_dir/sweep.csv``.
    scheduler : None (a local cluster), a scheduler address ``"tcp://host:port"``, or a
        ``distributed.Client`` (used as is, not closed).
    workers : local cluster size (default ``min(cases, cores // threads)``); only without
        ``scheduler``.
    runner : ``runner(scene, out_dir) -> summary dict`` run for each case on a worker (default
        :func:`run_case`); must be importable (picklable) by the workers. ``out_dir`` is new
        or holds an interrupted run with a checkpoint (:func:`resumable`).
    overrides : ``{"section.key": value}`` applied to the scene before the cases are made.
    progress : show a tqdm bar counting cases (only on a terminal).
    connect_timeout : seconds to wait for ``scheduler`` [s].

    Returns
    -------
    list of dict : the rows of sweep.csv in case order (``case``, ``status``, ``error``,
    ``impact_velocity_m_s``, ``dx_m``, ``projectile_model`` and the summary's fields).

    Raises
    ------
    SceneError : bad input (see :func:`make_cases`, :func:`plan_workers`), an unreachable
        scheduler, ``workers`` given with ``scheduler``; OutputError: an unusable ``out_dir``
        or a finished case directory that holds a different scene.
    """
    if out_dir is None:
        raise SceneError("--out is required: the sweep directory")
    if scheduler is not None and workers is not None:
        raise SceneError(f"--workers = {workers!r} cannot be given with --scheduler: the "
                         "existing cluster has its own workers")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise SceneError(f"--workers = {workers!r} is out of range: must be an integer >= 1")
    runner = run_case if runner is None else runner
    out_dir = Path(out_dir)

    cases = make_cases(scene, velocities, dxs, models, overrides)
    local = scheduler is None
    if local:                                # check --workers against all cases up front
        plan_workers(len(cases), workers, cases[0].scene.numerics.threads)

    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"--out {str(out_dir)!r} is an existing file, not a directory")
    csv_path = out_dir / CSV_NAME
    rows: dict[str, dict[str, Any]] = {}
    todo: list[Case] = []
    for case in cases:                       # read only: which cases are finished already?
        case_dir = out_dir / case.name
        done = finished_summary(case_dir)
        if done is not None:
            diff = _scene_difference(case_dir, case.scene)
            if diff is not None:
                raise OutputError(f"--out {str(out_dir)!r}: case {case.name} holds a finished run "
                                  f"of another scene ({diff}): use another --out or remove "
                                  "that case directory")
            rows[case.name] = _row(case, str(done["status"]), "", done)
            log.info("%s: already finished (%s), skipped", case.name, done["status"])
            continue
        if case_dir.exists() and not case_dir.is_dir():
            raise OutputError(f"--out {str(out_dir)!r}: {case.name} is a file, not a run "
                              "directory")
        rows[case.name] = _row(case, PENDING)
        todo.append(case)

    def table() -> list[dict[str, Any]]:
        return [rows[c.name] for c in cases]

    with contextlib.ExitStack() as stack:
        quiet = stack.enter_context(quiet_distributed())
        client = None
        if todo and not local:               # an unreachable scheduler fails before any write
            client = scheduler if hasattr(scheduler, "submit") else \
                stack.enter_context(connect(scheduler, connect_timeout))
        _prepare_out_dir(out_dir)
        write_csv(csv_path, table())
        if not todo:
            return table()
        if local:                            # size the cluster for the cases left to run
            from distributed import Client
            n_workers, threads = plan_workers(len(todo), workers, todo[0].scene.numerics.threads)
            todo = [c if c.scene.numerics.threads == threads else
                    Case(c.name, c.velocity, c.dx, c.model, c.scene.with_threads(threads))
                    for c in todo]
            cluster = stack.enter_context(start_local_cluster(n_workers, threads,
                                                              silence_logs=quiet))
            client = stack.enter_context(Client(cluster))
        for case in todo:                    # a failed attempt starts again from t = 0
            case_dir = out_dir / case.name
            if case_dir.exists() and not resumable(case_dir, case.scene):
                shutil.rmtree(case_dir)
        bar = _progress_bar(len(cases), len(cases) - len(todo), progress)
        stack.callback(bar.close)
        _run_cases(client, runner, todo, out_dir, rows, lambda: write_csv(csv_path, table()),
                   bar)
    return table()


def _progress_bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="case", desc="sweep",
                disable=None if enabled else True, dynamic_ncols=True)


def _run_cases(client, runner: Runner, todo: list[Case], out_dir: Path,
               rows: dict[str, dict[str, Any]], flush: Callable[[], None], bar) -> None:
    """Submit the cases (costliest first, at most one per worker thread at a time), record each
    as it completes, and rewrite sweep.csv after each."""
    from distributed import as_completed

    queue = deque(sorted(todo, key=lambda c: -c.cost()))
    running: dict[Any, tuple[Any, Case]] = {}          # key -> (future, case)
    completed = as_completed()

    def submit_more() -> None:
        host_threads = threads_per_host(client.scheduler_info()["workers"])
        slots = max(1, sum(host_threads.values()))
        while queue and len(running) < slots:
            case = queue.popleft()
            future = client.submit(_execute, runner, case.scene, str(out_dir / case.name),
                                   host_threads,
                                   key=f"penetrate-case-{case.name}-{uuid.uuid4().hex[:8]}",
                                   pure=False, retries=0)
            running[future.key] = (future, case)
            completed.add(future)

    try:
        submit_more()
        for future in completed:
            _, case = running.pop(future.key)
            status, error, summary = _outcome(future)
            if summary is not None and read_summary(out_dir / case.name) is None:
                from .output import atomic_write_text       # a runner that wrote no summary
                (out_dir / case.name).mkdir(parents=True, exist_ok=True)
                atomic_write_text(out_dir / case.name / "summary.json",
                                  json.dumps(summary, indent=2, default=str) + "\n")
            rows[case.name] = _row(case, status, error, summary)
            if error:
                _write_error(out_dir / case.name, status, error, future)
                log.warning("%s: %s: %s (details in %s)", case.name, status, error,
                            out_dir / case.name / ERROR_NAME)
            flush()
            bar.set_postfix_str(f"{case.name} {status}", refresh=False)
            future.release()
            bar.update(1)
            submit_more()
    except BaseException:                  # Ctrl-C (or a lost client): record, cancel, re-raise
        for future, case in running.values():
            rows[case.name] = _row(case, INTERRUPTED, "the sweep was interrupted")
        with contextlib.suppress(Exception):
            client.cancel([future for future, _ in running.values()])
        flush()
        raise
