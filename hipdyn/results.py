"""Result directories: every file in them, written and read back, and the rules that keep
a directory honest.

Layout of a result directory ``DIR`` (one run of ``hipdyn run``)::

    DIR/case.toml            fully resolved inputs (SI keys); `hipdyn run DIR/case.toml` reruns it
    DIR/gait.npz             the exact gait samples (float64) the run used
    DIR/gait.csv             the same as a hipdyn gait CSV when the gait came from files
                             (case.toml's gait.file points at it)
    DIR/status.json          {"state": "running" | "complete" | "failed", "update", "updates",
                             "mc_done", "horizon_Mc", "pid", ...}, rewritten after every update
    DIR/summary.json         scalar results, units in the key names
    DIR/timeseries.parquet   one row per output time of the first and last measured cycles
    DIR/wear_head.npz        head wear field, femur frame     (wear runs)
    DIR/wear_cup.npz         cup wear field, pelvis frame     (wear runs)
    DIR/wear_head.vtp, DIR/wear_cup.vtp   the same as VTK XML PolyData for ParaView
    DIR/wear_head.pvd, DIR/wear_cup.pvd   ParaView collections over the geometry updates
    DIR/vtk/wear_<surface>_uNNNN.vtp      the field after update NNNN (listed by the .pvd)
    DIR/wear_head.ply, DIR/wear_cup.ply   the same fields as ASCII PLY (geometry only in ParaView)
    DIR/wear_history.csv     cumulative wear after each geometry update
    DIR/checkpoint.npz       state to resume a multi-update wear run (removed when complete)
    DIR/.hipdyn.lock         held by the process writing DIR (its pid inside)

Wear field ``.npz`` arrays: ``directions`` (n, 3) unit node directions,
``vertices_m`` (n, 3) unworn node positions, ``faces`` (m, 3) int, ``areas_m2``
(n,), ``depth_m`` (n,) accumulated wear depth, ``rate_m_per_Mc`` (n,) depth
per 10⁶ cycles, and the scalars ``radius_m`` and ``frame``.

The rules:

* every file is written to a temporary name in the same directory, fsynced and
  renamed (:mod:`hipdyn.atomic`), so a killed run never leaves a truncated
  file; the writer deletes temporaries a killed predecessor left;
* one writer at a time: :class:`DirectoryLock` (``fcntl`` lock on
  ``.hipdyn.lock``, released by the kernel when the process dies);
* a directory that already holds a run is refused unless ``force``, which first
  deletes hipdyn's own files (:data:`RUN_FILES`) and nothing else;
* :func:`load_results` reads only complete runs: it refuses a directory whose
  ``status.json`` says running or failed, and anything malformed is a
  :class:`~hipdyn.errors.ResultsError` naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import json
import logging
import os
import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hipdyn.atomic import (
    make_folder,
    remove_stale_temporaries,
    write_bytes_atomic,
    write_text_atomic,
)
from hipdyn.errors import ResultsError
from hipdyn.units import M_TO_UM

__all__ = ["DirectoryLock", "Results", "WearField", "load_results", "prepare_run_directory",
           "read_state", "set_state", "write_bytes_atomic", "write_json_atomic",
           "write_npz_atomic", "write_parquet_atomic", "write_text_atomic"]

log = logging.getLogger("hipdyn")

STATE_RUNNING, STATE_COMPLETE, STATE_FAILED = "running", "complete", "failed"
STATES = (STATE_RUNNING, STATE_COMPLETE, STATE_FAILED)
LOCK_FILE = ".hipdyn.lock"
VTK_DIR = "vtk"
#: every file (and the one folder) a run writes; --force deletes these and nothing else
RUN_FILES = ("case.toml", "gait.npz", "gait.csv", "status.json", "summary.json",
             "timeseries.parquet", "wear_history.csv", "checkpoint.npz",
             *(f"wear_{s}.{ext}" for s in ("head", "cup") for ext in ("npz", "ply", "vtp", "pvd")))
#: files whose presence means the directory holds (or held) a run
_RUN_MARKERS = ("case.toml", "status.json", "summary.json", "checkpoint.npz")
#: largest JSON/TOML side file read into memory [bytes]
_MAX_SIDE_FILE = 64 * 1024 * 1024


# ---- writing -----------------------------------------------------------------------

def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json_atomic(path: str | Path, data: dict) -> None:
    write_text_atomic(path, json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")


def write_parquet_atomic(path: str | Path, frame) -> None:
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    write_bytes_atomic(path, buf.getvalue())


def write_npz_atomic(path: str | Path, **arrays) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    write_bytes_atomic(path, buf.getvalue())


def set_state(out_dir: str | Path, state: str, **info) -> None:
    """Mark the directory's run state (``running``, ``complete`` or ``failed``)."""
    write_json_atomic(Path(out_dir) / "status.json", {"state": state, "pid": os.getpid(), **info})


def _read_side_file(path: Path) -> str:
    try:
        if path.stat().st_size > _MAX_SIDE_FILE:
            raise ResultsError(f"{path}: {path.stat().st_size} bytes, far too large for a "
                               "hipdyn result file; it is not one")
        return path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read ({exc})") from None


def read_json_object(path: str | Path, what: str) -> dict:
    """A JSON file that must hold one object (``{...}``); ResultsError otherwise."""
    path = Path(path)
    try:
        data = json.loads(_read_side_file(path))
    except ValueError as exc:
        raise ResultsError(f"{path}: not valid JSON ({exc}); the {what} is damaged — rerun "
                           "the case (hipdyn run --force --out DIR)") from None
    if not isinstance(data, dict):
        raise ResultsError(f"{path}: expected a JSON object {{...}} ({what}), found "
                           f"{type(data).__name__}; the file is damaged or not hipdyn's")
    return data


def read_state(out_dir: str | Path) -> dict:
    """Content of ``status.json`` (``{"state": "unknown"}`` when there is none).

    Raises
    ------
    ResultsError
        If the file is not a JSON object with a known ``state``.
    """
    path = Path(out_dir) / "status.json"
    if not path.is_file():
        return {"state": "unknown"}
    data = read_json_object(path, "run status")
    if data.get("state") not in STATES:
        raise ResultsError(f"{path}: state {data.get('state')!r} is not one of "
                           f"{', '.join(STATES)}; the file is damaged or not hipdyn's")
    return data


# ---- one writer at a time ------------------------------------------------------------

class DirectoryLock:
    """An exclusive, non-blocking lock on a result directory (``DIR/.hipdyn.lock``).

    ``fcntl.flock`` on the lock file: the kernel drops it when the holder dies,
    so a killed run never leaves the directory locked.  The file holds the
    holder's pid, for the message a second writer gets.

    Raises
    ------
    ResultsError
        From :meth:`acquire` when another process holds the lock.
    """

    def __init__(self, out_dir: str | Path):
        self.path = Path(out_dir) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> DirectoryLock:
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise ResultsError(f"{self.path.parent}: cannot create the lock file "
                                   f"({exc.strerror or exc}); check that the folder is "
                                   "writable") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES):
                    raise ResultsError(f"{self.path}: cannot lock ({exc.strerror})") from None
                raise ResultsError(f"{self.path.parent}: another hipdyn process "
                                   f"({holder_text(self.path)}) is writing this result "
                                   "directory; wait for it to finish or choose another "
                                   "--out") from None
            # the previous holder may have unlinked the file between our open and lock
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> DirectoryLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def holder_text(lock_path: Path) -> str:
    try:
        pid = lock_path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        pid = ""
    return f"pid {pid}" if pid.isdigit() else "pid unknown"


def is_locked(out_dir: str | Path) -> bool:
    """True while a live process holds the directory's lock."""
    path = Path(out_dir) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


def check_out_path(out: str | Path, option: str = "--out") -> Path:
    """The result directory ``out`` as a Path, refusing an empty name or a file."""
    if not str(out).strip():
        raise ResultsError(f"{option} '': empty directory name; name the result directory, "
                           "e.g. --out hipdyn-results")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ResultsError(f"{option} {path}: a file of that name exists; a result directory "
                           "is a folder: choose another name")
    return path


def holds_run(out_dir: str | Path) -> bool:
    """True when ``out_dir`` holds (part of) a hipdyn run."""
    out = Path(out_dir)
    return any((out / name).exists() for name in _RUN_MARKERS) or (out / VTK_DIR).is_dir()


def remove_run_files(out_dir: str | Path) -> None:
    """Delete hipdyn's own files of a run in ``out_dir`` (:data:`RUN_FILES`, ``vtk/``)."""
    out = Path(out_dir)
    try:
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
        vtk = out / VTK_DIR
        if vtk.is_dir():
            for f in vtk.glob("wear_*_u*.vtp"):
                f.unlink()
            with contextlib.suppress(OSError):
                vtk.rmdir()  # only if nothing else is in it
    except OSError as exc:
        raise ResultsError(f"{out}: cannot remove the previous run's files "
                           f"({exc.strerror or exc})") from None


def prepare_run_directory(out_dir: str | Path, *, force: bool = False) -> DirectoryLock:
    """Create/lock ``out_dir`` for a new run; refuse one holding a run unless ``force``.

    Returns
    -------
    DirectoryLock
        Held; the caller releases it when the run ends.
    """
    out = check_out_path(out_dir)
    make_folder(out, ResultsError, "result directory")
    lock = DirectoryLock(out).acquire()
    try:
        if holds_run(out):
            if not force:
                state = read_state_lenient(out)
                raise ResultsError(
                    f"{out}: already holds a hipdyn run (state: {state}); choose another "
                    "--out, continue it with 'hipdyn run --resume DIR', or add --force to "
                    "replace it")
            remove_run_files(out)
        remove_stale_temporaries(out)
    except BaseException:
        lock.release()
        raise
    return lock


def read_state_lenient(out_dir: str | Path) -> str:
    """The state word of ``status.json``; "damaged" or "unknown" instead of raising."""
    try:
        return str(read_state(out_dir).get("state"))
    except ResultsError:
        return "damaged status.json"


def clean_vtk_folder(out_dir: str | Path) -> None:
    """Delete per-update ``.vtp`` files of updates not in the checkpoint (a resume)."""
    vtk = Path(out_dir) / VTK_DIR
    if vtk.is_dir():
        shutil.rmtree(vtk, ignore_errors=True)


# ---- reading ---------------------------------------------------------------------------

@dataclass
class WearField:
    """A wear field read back from ``wear_<name>.npz``."""

    name: str
    frame: str
    radius_m: float
    directions: np.ndarray
    vertices_m: np.ndarray
    faces: np.ndarray
    areas_m2: np.ndarray
    depth_m: np.ndarray
    rate_m_per_Mc: np.ndarray


@dataclass
class Results:
    """A result directory loaded into memory.

    Attributes
    ----------
    path : Path
    state : dict
        Content of status.json.
    summary : pandas.Series
        summary.json (units in the index names).
    timeseries : pandas.DataFrame
        timeseries.parquet.
    wear : dict of WearField
        ``"head"`` and ``"cup"`` when the run computed wear.
    case : dict
        case.toml as nested dictionaries.
    """

    path: Path
    state: dict
    summary: object
    timeseries: object
    case: dict
    wear: dict = field(default_factory=dict)


def open_npz(path: str | Path, what: str):
    """``np.load`` of a hipdyn ``.npz`` with one-line errors for damaged files."""
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ResultsError(f"{path}: not a readable {what} ({type(exc).__name__}: {exc}); the "
                           "file is truncated or not hipdyn's") from None


def npz_arrays(path: str | Path, what: str, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Named arrays of a ``.npz``; ResultsError naming a missing or unreadable one."""
    with open_npz(path, what) as z:
        missing = [k for k in keys if k not in z.files]
        if missing:
            raise ResultsError(f"{path}: {what} lacks {', '.join(missing)}; the file is not "
                               "hipdyn's or from an incompatible version")
        try:
            return {k: z[k] for k in keys}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ResultsError(f"{path}: {what} is damaged ({type(exc).__name__}: "
                               f"{exc})") from None


_WEAR_KEYS = ("frame", "radius_m", "directions", "vertices_m", "faces", "areas_m2", "depth_m",
              "rate_m_per_Mc")


def load_wear_field(path: str | Path) -> WearField:
    """Read ``wear_<name>.npz``, checking shapes, finiteness and face indices."""
    z = npz_arrays(path, "wear field", _WEAR_KEYS)
    n = len(z["directions"])
    bad = ""
    if z["directions"].shape != (n, 3) or z["vertices_m"].shape != (n, 3):
        bad = "directions and vertices_m must both be (n, 3)"
    elif any(z[k].shape != (n,) for k in ("areas_m2", "depth_m", "rate_m_per_Mc")):
        sizes = ", ".join(str(len(z[k])) for k in ("areas_m2", "depth_m", "rate_m_per_Mc"))
        bad = (f"areas_m2, depth_m and rate_m_per_Mc must have one value per node ({n}); "
               f"found {sizes}")
    elif z["faces"].ndim != 2 or z["faces"].shape[1] != 3 or not np.issubdtype(
            z["faces"].dtype, np.integer):
        bad = "faces must be an (m, 3) integer array"
    elif z["faces"].size and (z["faces"].min() < 0 or z["faces"].max() >= n):
        bad = f"faces refer to nodes outside 0..{n - 1}"
    elif not all(np.all(np.isfinite(z[k])) for k in ("vertices_m", "depth_m", "rate_m_per_Mc")):
        bad = "it contains NaN or inf"
    if bad:
        raise ResultsError(f"{path}: inconsistent wear field: {bad}; the file is damaged")
    return WearField(name=Path(path).stem.removeprefix("wear_"), frame=str(z["frame"]),
                     radius_m=float(z["radius_m"]), directions=z["directions"],
                     vertices_m=z["vertices_m"], faces=z["faces"], areas_m2=z["areas_m2"],
                     depth_m=z["depth_m"], rate_m_per_Mc=z["rate_m_per_Mc"])


def check_complete(path: Path, state: dict) -> None:
    """Refuse a directory whose run is still going, was interrupted or failed."""
    word = state.get("state")
    if word == STATE_RUNNING:
        if is_locked(path):
            holder = holder_text(path / LOCK_FILE)
            raise ResultsError(f"{path}: the run is still in progress ({holder}, update "
                               f"{state.get('update', '?')} of {state.get('updates', '?')}); "
                               "wait for it to finish")
        raise ResultsError(f"{path}: the run was interrupted (update {state.get('update', '?')} "
                           f"of {state.get('updates', '?')}); finish it with 'hipdyn run "
                           f"--resume {path}'")
    if word == STATE_FAILED:
        raise ResultsError(f"{path}: the run failed ({state.get('error', 'no reason given')}); "
                           "its files are partial — fix the input and run it again")


def load_results(out_dir: str | Path, *, allow_incomplete: bool = False) -> Results:
    """Read a result directory written by ``hipdyn run``.

    Parameters
    ----------
    out_dir : path
    allow_incomplete : bool
        Also read a run that is in progress, interrupted or failed (whatever
        files it has); ``Results.state`` then says which.

    Raises
    ------
    ResultsError
        If the directory is missing, its run is not complete (unless
        ``allow_incomplete``), or any of its files is malformed.
    """
    import tomllib

    import pandas as pd

    path = Path(out_dir)
    if not path.is_dir():
        raise ResultsError(f"{path}: no such result directory; run 'hipdyn run --out {path}'")
    state = read_state(path)
    if not allow_incomplete:
        check_complete(path, state)
    if state["state"] == "unknown" and (path / "summary.json").is_file():
        raw = read_json_object(path / "summary.json", "summary")
        if "activities" in raw and "protocol" in raw:
            folders = ", ".join(str(d) for d in sorted(path.iterdir())
                                if (d / "summary.json").is_file()) or "none found"
            raise ResultsError(f"{path}: an activity protocol's totals, not one run; its "
                               f"activity folders are runs on the shared surfaces (the last "
                               f"one holds the protocol's final wear): {folders}")
        log.warning("%s: no status.json; reading it as a complete run", path)
    summary_file = path / "summary.json"
    if not summary_file.is_file():
        raise ResultsError(f"{path}: no summary.json (run state: {state['state']}); the run did "
                           "not finish — resume it with 'hipdyn run --resume DIR' or run it again")
    summary = pd.Series(read_json_object(summary_file, "summary"))
    ts_file = path / "timeseries.parquet"
    try:
        timeseries = pd.read_parquet(ts_file) if ts_file.is_file() else pd.DataFrame()
    except Exception as exc:  # pyarrow raises its own types for a damaged file
        raise ResultsError(f"{ts_file}: not a readable Parquet table ({type(exc).__name__}: "
                           f"{exc}); the file is damaged") from None
    case_file = path / "case.toml"
    try:
        case = tomllib.loads(_read_side_file(case_file)) if case_file.is_file() else {}
    except tomllib.TOMLDecodeError as exc:
        raise ResultsError(f"{case_file}: not valid TOML ({exc})") from None
    wear = {}
    for name in ("head", "cup"):
        f = path / f"wear_{name}.npz"
        if f.is_file():
            wear[name] = load_wear_field(f)
    return Results(path, state, summary, timeseries, case, wear)


# ---- the files of a run ------------------------------------------------------------------


def save_gait(gait, path: Path) -> None:
    """The exact gait samples of a run (float64), so a resumed run uses the same cycle."""
    write_npz_atomic(path, time_s=gait.time_s, angles_rad=gait.angles_rad, force_N=gait.force_N,
                     period_s=np.array(gait.period_s), force_frame=np.array(gait.force_frame),
                     name=np.array(gait.name), source=np.array(gait.source),
                     body_mass_kg=np.array(np.nan if gait.body_mass_kg is None
                                           else gait.body_mass_kg),
                     grid_points=np.array(gait.grid_points))


_GAIT_KEYS = ("time_s", "angles_rad", "force_N", "period_s", "force_frame", "name", "source",
              "body_mass_kg", "grid_points")


def load_saved_gait(path: Path):
    """The gait a run was started with (see :func:`save_gait`)."""
    from hipdyn.errors import HipdynError
    from hipdyn.gait.cycle import GaitCycle

    if not path.is_file():
        raise ResultsError(f"{path}: missing; this result directory cannot be resumed")
    z = npz_arrays(path, "saved gait", _GAIT_KEYS)
    try:
        mass = float(z["body_mass_kg"])
        return GaitCycle(z["time_s"], z["angles_rad"], z["force_N"], float(z["period_s"]),
                         str(z["force_frame"]), str(z["name"]), str(z["source"]),
                         None if np.isnan(mass) else mass, int(z["grid_points"]))
    except (HipdynError, TypeError, ValueError) as exc:
        raise ResultsError(f"{path}: the saved gait is damaged ({exc})") from None


def write_gait_csv(gait, path: Path) -> Path:
    """The gait as a hipdyn gait CSV (radians, newtons, 17 significant digits: exact).

    ``case.toml`` points at it (``gait.file``) when the gait came from files, so
    ``hipdyn run DIR/case.toml`` reruns the same cycle.
    """
    from hipdyn.gait.cycle import ANGLE_NAMES

    def one_line(text) -> str:
        return " ".join(str(text).split())

    head = ["# hipdyn gait cycle saved with a run, CSV schema in docs/gait_input.md",
            f"# name: {one_line(gait.name)}", f"# source: {one_line(gait.source)}",
            f"# force_frame: {gait.force_frame}", f"# period_s: {gait.period_s!r}"]
    if gait.body_mass_kg is not None:
        head.append(f"# body_mass_kg: {gait.body_mass_kg!r}")
    head.append(",".join(["time [s]", *(f"{a} [rad]" for a in ANGLE_NAMES), "Fx [N]", "Fy [N]",
                          "Fz [N]"]))
    rows = np.column_stack([gait.time_s, gait.angles_rad, gait.force_N])
    body = [",".join(repr(float(v)) for v in row) for row in rows]
    return write_text_atomic(path, "\n".join(head + body) + "\n")


def write_checkpoint(out: Path, st, head_depth_m: np.ndarray, cup_depth_m: np.ndarray,
                     case_toml: str, head_rim_depth_m: np.ndarray,
                     cup_rim_depth_m: np.ndarray) -> None:
    """``checkpoint.npz``: the run state after an update, and the case it belongs to
    (the rim-edge parts of the depths, ``WornSurface.rim_depth_m``, with them)."""
    arrays = {
        "update": np.array(st.update), "mc_done": np.array(st.mc_done),
        "head_depth_m": head_depth_m, "cup_depth_m": cup_depth_m,
        "head_rim_depth_m": head_rim_depth_m, "cup_rim_depth_m": cup_rim_depth_m,
        "history_json": np.array(json.dumps(st.history)),
        "totals_json": np.array(json.dumps(st.totals)),
        "case_toml": np.array(case_toml),
    }
    if st.first_rows is not None:
        arrays["first_rows"] = st.first_rows
    if getattr(st, "last_rows", None) is not None:
        arrays["last_rows"] = st.last_rows  # the solved schedule's kinematics (force table)
    write_npz_atomic(out / "checkpoint.npz", **arrays)


def read_checkpoint(path: Path, n_head: int, n_cup: int) -> dict:
    """``checkpoint.npz`` as a dict, checked against the current mesh sizes.

    Returns
    -------
    dict
        ``update``, ``mc_done``, ``history``, ``totals``, ``first_rows`` (or
        None), ``head_depth_m``, ``cup_depth_m`` and ``case_toml`` ("" for a
        checkpoint of an older version).
    """
    keys = ("update", "mc_done", "head_depth_m", "cup_depth_m", "history_json", "totals_json")
    z = npz_arrays(path, "checkpoint", keys)
    with open_npz(path, "checkpoint") as f:
        extra = {k: f[k] for k in ("first_rows", "case_toml", "last_rows", "head_rim_depth_m",
                                   "cup_rim_depth_m") if k in f.files}
    try:
        out = {"update": int(z["update"]), "mc_done": float(z["mc_done"]),
               "history": json.loads(str(z["history_json"])),
               "totals": json.loads(str(z["totals_json"])),
               "first_rows": extra.get("first_rows"), "last_rows": extra.get("last_rows"),
               "head_depth_m": np.asarray(z["head_depth_m"], dtype=float).copy(),
               "cup_depth_m": np.asarray(z["cup_depth_m"], dtype=float).copy(),
               # older checkpoints have no rim parts: nothing worn on the rim
               "head_rim_depth_m": np.asarray(extra.get(
                   "head_rim_depth_m", np.zeros(np.shape(z["head_depth_m"]))), dtype=float).copy(),
               "cup_rim_depth_m": np.asarray(extra.get(
                   "cup_rim_depth_m", np.zeros(np.shape(z["cup_depth_m"]))), dtype=float).copy(),
               "case_toml": str(extra.get("case_toml", ""))}
    except (TypeError, ValueError) as exc:
        raise ResultsError(f"{path}: the checkpoint is damaged ({exc}); start the run again "
                           "with --force") from None
    if not isinstance(out["history"], list) or not isinstance(out["totals"], dict):
        raise ResultsError(f"{path}: the checkpoint is damaged (history/totals); start the run "
                           "again with --force")
    if len(out["head_depth_m"]) != n_head or len(out["cup_depth_m"]) != n_cup:
        raise ResultsError(
            f"{path}: the checkpoint's wear fields have {len(out['head_depth_m'])} head and "
            f"{len(out['cup_depth_m'])} cup nodes, but this case's meshes have {n_head} and "
            f"{n_cup} (another wear.mesh_level); resume with the case it was written for, or "
            "start again with --force")
    return out


def write_wear_field(out: Path, surf, mc: float, *, update: int | None = None) -> None:
    """Write one surface's wear field: ``.npz``, ``.ply``, ``.vtp`` and the ``.pvd`` entry.

    Parameters
    ----------
    out : Path
        Result directory.
    surf : WornSurface
        Its ``depth_m`` is the accumulated depth after ``mc`` Mc.
    mc : float
        Millions of cycles predicted so far (> 0).
    update : int, optional
        Geometry update number (1-based): also write ``vtk/wear_<name>_u<update>.vtp``
        and add it to ``wear_<name>.pvd``.  None: the final field only.
    """
    from hipdyn.mesh import write_ply
    from hipdyn.vtkxml import write_pvd, write_vtp

    verts = surf.unworn_vertices_m()
    rate = surf.depth_m / mc
    arrays = {"wear_depth_um": surf.depth_m * M_TO_UM, "wear_rate_um_per_Mc": rate * M_TO_UM,
              "node_area_mm2": surf.areas_m2 * 1e6}
    if update is not None:
        rel = f"{VTK_DIR}/wear_{surf.name}_u{update:04d}.vtp"
        write_vtp(out / rel, verts * 1e3, surf.faces, arrays)
        entries = [(t, f) for t, f in _pvd_entries(out / f"wear_{surf.name}.pvd")
                   if f != rel and (out / f).is_file()]
        write_pvd(out / f"wear_{surf.name}.pvd", [*entries, (mc, rel)])
        return
    write_npz_atomic(out / f"wear_{surf.name}.npz", directions=surf.directions,
                     vertices_m=verts, faces=surf.faces, areas_m2=surf.areas_m2,
                     depth_m=surf.depth_m, rate_m_per_Mc=rate,
                     radius_m=np.array(surf.radius_m), frame=np.array(surf.frame))
    write_ply(out / f"wear_{surf.name}.ply", verts * 1e3, surf.faces,
              {"wear_depth_um": arrays["wear_depth_um"],
               "wear_rate_um_per_Mc": arrays["wear_rate_um_per_Mc"]})
    write_vtp(out / f"wear_{surf.name}.vtp", verts * 1e3, surf.faces, arrays)


def _pvd_entries(path: Path) -> list[tuple[float, str]]:
    from xml.etree.ElementTree import ParseError

    from hipdyn.vtkxml import read_pvd

    if not path.is_file():
        return []
    try:
        return read_pvd(path)
    except (OSError, ParseError, TypeError, ValueError):
        return []  # rebuilt from the updates that follow
