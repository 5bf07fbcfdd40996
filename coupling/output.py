"""The files of one run: scene, history, VTK frames, checkpoints and the summary.

Layout of a run directory::

    scene.toml                  the resolved scene (write_scene)
    history.csv                 one row every few steps (append_history), flushed per row
    frames/particles_000012.vtu target particles of step 12 (VTK vertex cells, points (r, z, 0))
    frames/projectile_000012.vtu the projectile mesh of step 12
    frames/particles.pvd        ParaView time index of the particle frames (rewritten atomically)
    frames/projectile.pvd       the same for the projectile
    checkpoint.npz              the last checkpoint (atomic: written to a temporary file, then
                                os.replace, so a crash leaves the previous one intact)
    summary.json                the final numbers (atomic)

:class:`RunWriter` checks before any computing that the directory can be written and has free
disk, and raises :class:`coupling.errors.OutputError` (one line) when not.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Any, Mapping
from xml.sax.saxutils import quoteattr

import numpy as np

from .errors import OutputError

#: Columns every history row must carry (SI units; the suffix names the unit).
HISTORY_COLUMNS = ("time_s", "nose_depth_m", "velocity_m_s", "deceleration_m_s2",
                   "contact_force_n", "kinetic_energy_j", "internal_energy_j")

#: Free disk required by default before a run starts [bytes].
MIN_FREE_BYTES = 100 * 2**20

_TIME_KEY = "__checkpoint_time__"
_SEP = "/"


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: a temporary file in the same directory, fsync,
    then ``os.replace`` (a crash before the replace leaves the old file untouched).

    An ``OSError`` (disk full, permissions) becomes :class:`OutputError`.
    """
    path = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        if isinstance(exc, OSError):     # disk full, permissions: one line for the user
            raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _format(value: Any) -> str:
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (np.integer,)):
        return str(int(value))
    return str(value)


def _flatten(state: Mapping[str, Any], prefix: str = "") -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for key, value in state.items():
        if _SEP in key:
            raise ValueError(f"checkpoint key {key!r} may not contain {_SEP!r}")
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, prefix=name + _SEP))
        else:
            array = np.asarray(value)
            if array.dtype == object:
                raise ValueError(f"checkpoint entry {name!r} is not a numeric array or scalar")
            out[name] = array
    return out


def _unflatten(flat: Mapping[str, np.ndarray]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, array in flat.items():
        *parents, leaf = name.split(_SEP)
        node = out
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = array.item() if array.ndim == 0 else array
    return out


def _cell_type(n_columns: int) -> str:
    try:
        return {1: "vertex", 2: "line", 3: "triangle", 4: "quad", 6: "triangle6",
                9: "quad9"}[n_columns]
    except KeyError:
        raise ValueError(f"body cells with {n_columns} nodes are not supported") from None


def _vtk_array(name: str, values: Any, n: int) -> np.ndarray:
    """A point or cell array for VTK: (n,) or (n, k); 2-component vectors padded to 3."""
    array = np.asarray(values)
    if array.shape[:1] != (n,):
        raise ValueError(f"field {name!r} has shape {array.shape}, expected ({n}, ...)")
    if array.dtype == bool:
        array = array.astype(np.uint8)
    if array.ndim == 2 and array.shape[1] == 2:
        array = np.column_stack([array, np.zeros(n, dtype=array.dtype)])
    return np.ascontiguousarray(array)


def _points3(points: Any) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must be (N, 2) as (r, z), got shape {pts.shape}")
    return np.column_stack([pts, np.zeros(len(pts))])


class RunWriter:
    """Writes the files of one run into ``out_dir`` (see the module docstring).

    Parameters
    ----------
    out_dir : the run directory; created (with parents) if missing.
    resume : continue a run: the directory must hold ``checkpoint.npz``; the history and the
        frame indices are kept and, on :meth:`load_checkpoint`, cut back to the checkpoint time.
        Without ``resume`` a directory that already holds a run is refused.
    min_free_bytes : free disk required [bytes].

    Raises
    ------
    OutputError : the directory cannot be created or written, has too little free disk, already
        holds a run (without ``resume``) or holds no checkpoint (with ``resume``).
    """

    def __init__(self, out_dir: str | Path, resume: bool = False,
                 min_free_bytes: int = MIN_FREE_BYTES) -> None:
        self.out_dir = Path(out_dir)
        self.resume = resume
        self.frames_dir = self.out_dir / "frames"
        self.scene_path = self.out_dir / "scene.toml"
        self.history_path = self.out_dir / "history.csv"
        self.checkpoint_path = self.out_dir / "checkpoint.npz"
        self.summary_path = self.out_dir / "summary.json"
        self._columns: list[str] | None = None
        self._history = None                 # open append handle of history.csv
        self._pvd: dict[str, list[tuple[float, str]]] = {"particles": [], "projectile": []}
        self._check_directory(min_free_bytes)
        if resume:
            self._columns = self._read_history_columns()
            for series in self._pvd:
                self._pvd[series] = self._read_pvd(series)

    # -- paths --------------------------------------------------------------------------------
    def pvd_path(self, series: str) -> Path:
        """``frames/<series>.pvd`` for ``series`` in ``("particles", "projectile")``."""
        return self.frames_dir / f"{series}.pvd"

    # -- checks -------------------------------------------------------------------------------
    def _check_directory(self, min_free_bytes: int) -> None:
        where = str(self.out_dir)
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise OutputError(f"output directory {where!r} is an existing file, not a directory")
        if self.resume:
            if not self.out_dir.is_dir():
                raise OutputError(f"cannot resume {where!r}: it holds no checkpoint.npz "
                                  "(there is no such directory)")
            if not self.checkpoint_path.is_file():
                raise OutputError(f"cannot resume {where!r}: it holds no checkpoint.npz")
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the output directory {where!r}: "
                              f"{exc.strerror or exc}") from exc
        try:
            fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=self.out_dir)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise OutputError(f"output directory {where!r} is not writable: "
                              f"{exc.strerror or exc}") from exc
        free = shutil.disk_usage(self.out_dir).free
        if free < min_free_bytes:
            raise OutputError(f"output directory {where!r} has {free / 2**20:.0f} MiB free: "
                              f"need at least {min_free_bytes / 2**20:.0f} MiB")
        if self.resume and not self.checkpoint_path.is_file():
            raise OutputError(f"cannot resume {where!r}: it holds no checkpoint.npz")
        if not self.resume:
            held = [p.name for p in (self.history_path, self.checkpoint_path, self.summary_path)
                    if p.exists()]
            if held:
                raise OutputError(f"output directory {where!r} already holds a run "
                                  f"({', '.join(held)}): choose another directory or resume it")

    # -- scene and summary --------------------------------------------------------------------
    def write_scene(self, scene) -> Path:
        """Write ``scene.to_toml()`` (the resolved scene) to ``scene.toml``, atomically."""
        atomic_write_text(self.scene_path, scene.to_toml())
        return self.scene_path

    def read_scene(self):
        """The scene stored in ``scene.toml`` (for resuming)."""
        from .scene import load_scene
        if not self.scene_path.is_file():
            raise OutputError(f"{str(self.out_dir)!r} holds no scene.toml")
        return load_scene(self.scene_path)

    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """Write ``summary`` as ``summary.json`` (numpy values converted), atomically."""
        text = json.dumps(dict(summary), indent=2, sort_keys=False, default=_json_default,
                          allow_nan=True)
        atomic_write_text(self.summary_path, text + "\n")
        return self.summary_path

    # -- history ------------------------------------------------------------------------------
    def _read_history_columns(self) -> list[str] | None:
        if not self.history_path.is_file():
            return None
        with open(self.history_path, newline="", encoding="utf-8") as handle:
            header = next(csv.reader(handle), None)
        return header or None

    def append_history(self, row: Mapping[str, Any]) -> None:
        """Append one row to ``history.csv``, flushed at once (the file is kept open; it is
        fsync'ed with every checkpoint and on :meth:`close`).

        The first row fixes the header and must hold :data:`HISTORY_COLUMNS`; later rows may
        leave columns out (written empty) but not add new ones. Floats are written with
        ``repr`` (exact round trip).
        """
        try:
            self._append_history(row)
        except OSError as exc:        # disk full, permissions: one line for the user
            raise OutputError(f"cannot write {str(self.history_path)!r}: "
                              f"{exc.strerror or exc}") from exc

    def _append_history(self, row: Mapping[str, Any]) -> None:
        if self._columns is None:
            missing = [c for c in HISTORY_COLUMNS if c not in row]
            if missing:
                raise ValueError(f"the first history row lacks the columns {', '.join(missing)}")
            self._columns = list(row)
            self._close_history()
            with open(self.history_path, "w", newline="", encoding="utf-8") as handle:
                csv.writer(handle).writerow(self._columns)
        extra = [k for k in row if k not in self._columns]
        if extra:
            raise ValueError(f"history row has columns {', '.join(extra)} not in the header")
        if self._history is None:
            self._history = open(self.history_path, "a", newline="", encoding="utf-8")
        csv.writer(self._history).writerow([_format(row[c]) if c in row else ""
                                            for c in self._columns])
        self._history.flush()

    def _close_history(self, sync: bool = False) -> None:
        if self._history is not None:
            self._history.flush()
            if sync:
                os.fsync(self._history.fileno())
            self._history.close()
            self._history = None

    def close(self) -> None:
        """Flush and close the history file (appending again reopens it)."""
        self._close_history(sync=True)

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self._close_history()
        except Exception:  # noqa: BLE001 - never raise from a finaliser
            pass

    def read_history(self) -> dict[str, np.ndarray]:
        """``history.csv`` as ``{column: float array}`` (empty cells are NaN)."""
        if self._history is not None:
            self._history.flush()
        return read_history(self.history_path)

    def truncate_history(self, time: float) -> int:
        """Drop the history rows with ``time_s > time`` (atomically); returns the rows kept."""
        self._close_history()
        if not self.history_path.is_file():
            return 0
        with open(self.history_path, newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
        if not rows:
            return 0
        header, body = rows[0], rows[1:]
        i_time = header.index("time_s")

        def row_time(r: list[str]) -> float:
            """The row's time, +inf for a torn row (wrong width or an unparsable time)."""
            if len(r) != len(header):
                return math.inf
            try:
                return float(r[i_time])
            except ValueError:
                return math.inf

        kept = [r for r in body if row_time(r) <= time]
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(header)
        writer.writerows(kept)
        atomic_write_text(self.history_path, buffer.getvalue())
        return len(kept)

    # -- frames -------------------------------------------------------------------------------
    def write_frame(self, step: int, time: float, points: Any,
                    point_data: Mapping[str, Any] | None = None,
                    body_points: Any = None, body_cells: Any = None,
                    body_point_data: Mapping[str, Any] | None = None,
                    body_cell_data: Mapping[str, Any] | None = None) -> list[Path]:
        """Write the VTK frame of ``step`` at ``time`` [s] and update the ``.pvd`` indices.

        points : (N, 2) particle positions (r, z) [m]; written as (r, z, 0) vertex cells (none
            when N = 0).
        point_data : {name: (N,) or (N, k)} particle fields (SI); (N, 2) vectors padded to 3.
        body_points, body_cells : (n, 2) node positions and (ne, 3) triangles (also (ne, 6)
            quadratic triangles or (ne, 4) quads) of the projectile; None to skip it.
        body_point_data, body_cell_data : {name: (n, ...)} and {name: (ne, ...)}.

        Returns the paths written.
        """
        import meshio

        self.frames_dir.mkdir(exist_ok=True)
        pts = _points3(points)
        n = len(pts)
        particles = meshio.Mesh(
            pts, [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))],
            point_data={k: _vtk_array(k, v, n) for k, v in (point_data or {}).items()})
        # a target without particles (a rigid wall) writes no particle series
        written = [self._write_vtu("particles", step, time, particles)] if n else []
        if body_points is not None and body_cells is not None:
            bpts = _points3(body_points)
            cells = np.asarray(body_cells, dtype=np.int64)
            if cells.ndim != 2:
                raise ValueError(f"body_cells must be (ne, k), got shape {cells.shape}")
            ne = len(cells)
            body = meshio.Mesh(
                bpts, [(_cell_type(cells.shape[1]), cells)],
                point_data={k: _vtk_array(k, v, len(bpts))
                            for k, v in (body_point_data or {}).items()},
                cell_data={k: [_vtk_array(k, v, ne)] for k, v in (body_cell_data or {}).items()})
            written.append(self._write_vtu("projectile", step, time, body))
        return written

    def _write_vtu(self, series: str, step: int, time: float, mesh) -> Path:
        path = self.frames_dir / f"{series}_{int(step):06d}.vtu"
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".vtu", dir=self.frames_dir)
        os.close(fd)
        try:
            mesh.write(tmp, file_format="vtu")
            os.replace(tmp, path)
        except BaseException as exc:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if isinstance(exc, OSError):
                raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc
            raise
        entries = [(t, f) for t, f in self._pvd[series] if f != path.name]
        entries.append((float(time), path.name))
        entries.sort(key=lambda e: e[0])
        self._pvd[series] = entries
        self._write_pvd(series)
        return path

    def _write_pvd(self, series: str) -> None:
        lines = ['<?xml version="1.0"?>',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                 "  <Collection>"]
        lines += [f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(f)}/>'
                  for t, f in self._pvd[series]]
        lines += ["  </Collection>", "</VTKFile>", ""]
        atomic_write_text(self.pvd_path(series), "\n".join(lines))

    def _read_pvd(self, series: str) -> list[tuple[float, str]]:
        return read_pvd(self.pvd_path(series))

    # -- checkpoints --------------------------------------------------------------------------
    def save_checkpoint(self, state: Mapping[str, Any], time: float | None = None) -> Path:
        """Save ``state`` to ``checkpoint.npz`` atomically.

        state : {name: numpy array or scalar, or a nested dict of them} (nested keys are
            stored as ``outer/inner``; names may not contain ``/``).
        time : the simulated time of the state [s]; if None, ``state["time"]`` or
            ``state["t"]`` is used when present. :meth:`load_checkpoint` cuts the history and the
            frame indices back to it on resume.
        """
        if self._history is not None:                 # the history up to here survives a crash
            self._history.flush()
            os.fsync(self._history.fileno())
        flat = _flatten(state)
        if time is None:
            for key in ("time", "t"):
                if key in flat and flat[key].ndim == 0:
                    time = float(flat[key])
                    break
        if time is not None:
            flat[_TIME_KEY] = np.asarray(float(time))
        buffer = io.BytesIO()
        np.savez(buffer, **flat)
        atomic_write_bytes(self.checkpoint_path, buffer.getvalue())
        return self.checkpoint_path

    def load_checkpoint(self) -> dict[str, Any]:
        """The state saved by :meth:`save_checkpoint` (nested dicts restored; 0-d entries as
        Python scalars; arrays bit-identical).

        On a resumed writer, history rows and frames after the checkpoint time are dropped.
        """
        if not self.checkpoint_path.is_file():
            raise OutputError(f"{str(self.out_dir)!r} holds no checkpoint.npz")
        state, time = read_checkpoint(self.checkpoint_path)
        if self.resume and time is not None:
            t = float(time)
            self.truncate_history(t)
            for series in self._pvd:
                kept = [(tf, f) for tf, f in self._pvd[series] if tf <= t]
                if kept != self._pvd[series]:
                    self._pvd[series] = kept
                    self._write_pvd(series)
        return state

    def checkpoint_time(self) -> float | None:
        """The simulated time stored with the checkpoint [s], or None."""
        if not self.checkpoint_path.is_file():
            return None
        with np.load(self.checkpoint_path, allow_pickle=False) as data:
            return float(data[_TIME_KEY]) if _TIME_KEY in data.files else None


def read_checkpoint(path: str | Path) -> tuple[dict[str, Any], float | None]:
    """A ``checkpoint.npz`` written by :meth:`RunWriter.save_checkpoint`, read only: (the state,
    nested dicts restored, 0-d entries as Python scalars, arrays bit-identical; the simulated
    time stored with it [s] or None). OutputError if it is unreadable."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            flat = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise OutputError(f"checkpoint {str(path)!r} is unreadable: {exc}") from exc
    time = flat.pop(_TIME_KEY, None)
    return _unflatten(flat), (None if time is None else float(time))


def read_history(path: str | Path) -> dict[str, np.ndarray]:
    """A ``history.csv`` as ``{column: float array}`` (empty cells are NaN; {} if missing)."""
    path = Path(path)
    if not path.is_file():
        return {}
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) if r[i] != "" else math.nan for r in body])
            for i, name in enumerate(header)}


def read_pvd(path: str | Path) -> list[tuple[float, str]]:
    """The ``(time [s], file name)`` entries of a ParaView ``.pvd`` index, sorted by time."""
    import xml.etree.ElementTree as ET

    path = Path(path)
    if not path.is_file():
        return []
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise OutputError(f"{str(path)!r} is not a valid .pvd file: {exc}") from exc
    entries = [(float(ds.get("timestep", "0")), ds.get("file", ""))
               for ds in root.iter("DataSet")]
    return sorted(entries, key=lambda e: e[0])
