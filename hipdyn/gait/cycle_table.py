"""One gait cycle from a parsed table: its time axis, its closing row, the cycle itself.

Shared by the table readers (:mod:`hipdyn.gait.hipdyn_csv`, :mod:`hipdyn.gait.orthoload`)
on :class:`hipdyn.gait.readers.CsvTable`: the sample times from a ``time [s|ms]`` or
``cycle [%]`` column within one period, a last row at one period (the closing row: dropped
when it repeats the first, warned of when it nearly does, refused when far off), and the
:class:`~hipdyn.gait.cycle.GaitCycle` with its name and source from the metadata.
"""

from __future__ import annotations

import logging

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import ANGLE_NAMES, GaitCycle
from hipdyn.gait.readers import (
    FORCE_COLUMNS,
    MAX_ABS_TIME_S,
    TIME_UNITS,
    Column,
    CsvTable,
    check_times,
)

log = logging.getLogger("hipdyn")


def time_axis(table: CsvTable, period_s: float | None) -> tuple[np.ndarray, float, bool]:
    """Sample times [s] of one cycle from a ``time [s|ms]`` or ``cycle [%]`` column.

    Parameters
    ----------
    table : CsvTable
    period_s : float or None
        Cycle duration [s] if known (metadata), else inferred.

    Returns
    -------
    t : numpy.ndarray, shape (n_rows,)
        Times [s] from the first row (origin subtracted).
    period_s : float
        Cycle duration [s].
    closing : bool
        Whether the last row is the closing row at one period (to be dropped).
    """
    if period_s is not None and period_s > MAX_ABS_TIME_S:
        raise GaitError(f"{table.path}: a period of {period_s:g} s is no gait cycle; give "
                        "'# period_s:' in seconds")
    time_col, cycle_col = table.find("time"), table.find("cycle")
    if time_col is not None and cycle_col is not None:
        raise GaitError(f"{table.path}: both {time_col.where()} and {cycle_col.where()}; "
                        "keep one of them")
    if cycle_col is not None:
        col, pct = table.require("cycle", {"%": 0.01}, "phase in % of the cycle")
        if period_s is None:
            raise GaitError(f"{table.path}: {col.where()} gives the phase in %, so the cycle "
                            "duration is needed; add '# period_s: <seconds>'")
        with np.errstate(over="ignore"):  # an overflow to inf is refused by check_times
            t = pct * 0.01 * period_s
    else:
        col, raw = table.require("time", TIME_UNITS, "sample times")
        t = raw * TIME_UNITS[col.unit.casefold()]
    check_times(table.path, col.where(), t, table.row_lines, "a cycle needs at least 4 samples")
    step = np.diff(t)
    t = t - t[0]
    median = float(np.median(step))
    tol = 1e-6 * t[-1]
    if period_s is None:
        closing = _repeats_first_row(table)
        period_s = float(t[-1]) if closing else float(t[-1] + median)
        if not closing:
            _warn_possible_closing_row(table, step, float(t[-1]))
        return t, period_s, closing
    beyond = np.flatnonzero(t > period_s + tol)
    if beyond.size:
        i = int(beyond[0])
        raise GaitError(f"{table.path}: line {table.row_lines[i]}, {col.where()}: "
                        f"t = {t[i]:g} s lies beyond the period {period_s:g} s; the file "
                        "must hold one cycle (remove the rows or correct '# period_s')")
    if period_s - t[-1] > 5.0 * float(np.max(step)) + tol:
        raise GaitError(f"{table.path}: the rows end at t = {t[-1]:g} s (line "
                        f"{table.row_lines[-1]}), far short of the period {period_s:g} s; the "
                        "file must cover the whole cycle (add rows or correct '# period_s')")
    return t, float(period_s), bool(abs(t[-1] - period_s) <= tol)


def _warn_possible_closing_row(table: CsvTable, step: np.ndarray, span_s: float) -> None:
    """Without a period, a last row near the first on a grid of 10k + 1 even steps is
    likely a 0–100 % export's closing row, read here as one more sample (the period one step
    long): say so, and how to have it read as the closing row."""
    n = table.data.shape[0]
    if (n - 1) % 10 or np.ptp(step) > 1e-6 * float(np.median(step)):
        return
    shares = []
    for group in (ANGLE_NAMES, FORCE_COLUMNS):
        cols = [c.index for c in table.columns if c.key in group
                and c.index not in table.problems]
        if not cols:
            continue
        data = table.data[:, cols]
        # a channel that barely moves (a constant Fz) is measured against its group's range
        span = np.ptp(data, axis=0)
        scale = np.maximum(span, max(0.1 * float(span.max()), 1e-12))
        shares.extend(np.abs(data[-1] - data[0]) / scale)
    if shares and max(shares) <= CLOSING_ROW_SHARE:
        log.warning("%s: the last row (line %d) is close to the first and the %d rows are "
                    "evenly spaced, as a 0-100 %% export ends; it is read as one more sample "
                    "(period %.6g s). If it is the closing row, add '# period_s: %.6g'",
                    table.path, table.row_lines[-1], n, span_s + float(np.median(step)),
                    span_s)


def _repeats_first_row(table: CsvTable) -> bool:
    rest = [c.index for c in table.columns if c.key not in ("time", "cycle")
            and c.index not in table.problems]
    first, last = table.data[0, rest], table.data[-1, rest]
    return table.data.shape[0] > 2 and bool(np.allclose(first, last, rtol=1e-9, atol=1e-12))


#: a closing row (at one period) may differ from the first row by this share of a channel's
#: range and is then dropped with a warning: a cycle normalised to 0–100 % and exported at
#: 101 points ends on a 100 % row that a recording or a mean of strides leaves slightly off
#: the 0 % one.  Farther off, the row is no closing row of this cycle.
CLOSING_ROW_SHARE = 0.1


def check_closing_row(table: CsvTable, values: np.ndarray, labels: list[Column]) -> None:
    """A closing row (at one period) repeats the first row; one slightly off is warned of
    (the first row stays the cycle's start), one far off is refused."""
    scale = np.maximum(np.ptp(values, axis=0), 1e-12)
    diff = np.abs(values[-1] - values[0]) / scale
    worst = int(np.argmax(diff))
    if diff[worst] <= 1e-6:
        return
    where = (f"{table.path}: line {table.row_lines[-1]}: the row at t = period (closing row) "
             f"differs from the first row (line {table.row_lines[0]}) in "
             f"{labels[worst].where()} by {100 * diff[worst]:.2g} % of its range")
    if diff[worst] > CLOSING_ROW_SHARE:
        raise GaitError(f"{where}; a closing row repeats the first: remove the row or make it "
                        "equal")
    log.warning("%s; the first row is kept as the cycle's start and the closing row dropped "
                "(make them equal to silence this)", where)


def cycle_from_table(table: CsvTable, angles: np.ndarray, force: np.ndarray, frame: str,
                     period_s: float | None, body_mass_kg: float | None,
                     default_name: str) -> GaitCycle:
    """Build the cycle: time axis, closing row, name and source from the metadata."""
    t, period, closing = time_axis(table, period_s)
    values = np.hstack([angles, force])
    if closing:
        check_closing_row(table, values, _value_columns(table))
        t, values = t[:-1], values[:-1]
    if t.size < 4:
        raise GaitError(f"{table.path}: {t.size} sample(s); a cycle needs at least 4 rows")
    name = table.meta.get("name", (default_name, 0))[0] or default_name
    source = table.meta.get("source", (str(table.path), 0))[0]
    return GaitCycle(t, values[:, :3], values[:, 3:], period, frame, name, source,
                     body_mass_kg, grid_points=int(min(max(1000, t.size), 20000)))


def _value_columns(table: CsvTable) -> list[Column]:
    return [table.find(k) or Column(k, k, None, -1) for k in (*ANGLE_NAMES, *FORCE_COLUMNS)]
