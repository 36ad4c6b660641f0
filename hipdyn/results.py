"""Result directories: atomic writing, the run-state marker, and reading back.

Layout of a result directory ``DIR``::

    DIR/case.toml            fully resolved inputs (SI keys)
    DIR/status.json          {"state": "running" | "complete" | "failed", ...}
    DIR/summary.json         scalar results, units in the key names
    DIR/timeseries.parquet   one row per output time of every simulated cycle
    DIR/wear_head.npz        head wear field, femur frame     (wear runs)
    DIR/wear_cup.npz         cup wear field, pelvis frame     (wear runs)
    DIR/wear_head.ply, DIR/wear_cup.ply   the same for ParaView
    DIR/wear_history.csv     cumulative wear after each geometry update
    DIR/checkpoint.npz       state to resume a multi-update wear run

Wear field ``.npz`` arrays: ``directions`` (n, 3) unit node directions,
``vertices_m`` (n, 3) unworn node positions, ``faces`` (m, 3) int, ``areas_m2``
(n,), ``depth_m`` (n,) accumulated wear depth, ``rate_m_per_Mc`` (n,) depth
per 10⁶ cycles, and the scalars ``radius_m`` and ``frame``.

Every file is written to a temporary name in the same directory, flushed,
fsynced and renamed, so a killed run never leaves a truncated file; while a run
is in progress ``status.json`` says ``running``.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hipdyn.atomic import write_bytes_atomic, write_text_atomic
from hipdyn.errors import ResultsError

__all__ = ["load_results", "write_bytes_atomic", "write_json_atomic", "write_npz_atomic",
           "write_parquet_atomic", "write_text_atomic"]

STATE_RUNNING, STATE_COMPLETE, STATE_FAILED = "running", "complete", "failed"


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
    write_json_atomic(Path(out_dir) / "status.json", {"state": state, **info})


def read_state(out_dir: str | Path) -> dict:
    path = Path(out_dir) / "status.json"
    if not path.is_file():
        return {"state": "unknown"}
    return json.loads(path.read_text(encoding="utf-8"))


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


def load_wear_field(path: str | Path) -> WearField:
    with np.load(path, allow_pickle=False) as z:
        return WearField(
            name=Path(path).stem.removeprefix("wear_"), frame=str(z["frame"]),
            radius_m=float(z["radius_m"]), directions=z["directions"],
            vertices_m=z["vertices_m"], faces=z["faces"], areas_m2=z["areas_m2"],
            depth_m=z["depth_m"], rate_m_per_Mc=z["rate_m_per_Mc"])


def load_results(out_dir: str | Path) -> Results:
    """Read a result directory written by ``hipdyn run``.

    Raises
    ------
    ResultsError
        If the directory or its summary is missing or unreadable.
    """
    import tomllib

    import pandas as pd

    path = Path(out_dir)
    if not path.is_dir():
        raise ResultsError(f"{path}: no such result directory; run 'hipdyn run --out {path}'")
    summary_file = path / "summary.json"
    if not summary_file.is_file():
        state = read_state(path).get("state", "unknown")
        raise ResultsError(f"{path}: no summary.json (run state: {state}); the run did not "
                           "finish — resume it with 'hipdyn run --resume DIR' or run it again")
    try:
        summary = pd.Series(json.loads(summary_file.read_text(encoding="utf-8")))
        ts_file = path / "timeseries.parquet"
        timeseries = pd.read_parquet(ts_file) if ts_file.is_file() else pd.DataFrame()
        case_file = path / "case.toml"
        case = tomllib.loads(case_file.read_text(encoding="utf-8")) if case_file.is_file() else {}
        wear = {}
        for name in ("head", "cup"):
            f = path / f"wear_{name}.npz"
            if f.is_file():
                wear[name] = load_wear_field(f)
    except (OSError, ValueError, KeyError) as exc:
        raise ResultsError(f"{path}: cannot read the results ({exc})") from None
    return Results(path, read_state(path), summary, timeseries, case, wear)
