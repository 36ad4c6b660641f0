"""The text-table checks every gait reader shares: raw text, the CSV table (metadata,
header cells ``name [unit]``, rows), sample times, units, bounds, angles, forces and body
mass.  The cycle's time axis and closing row are :mod:`hipdyn.gait.cycle_table`'s; the hipdyn
gait CSV schema itself is read by :mod:`hipdyn.gait.hipdyn_csv`, the OrthoLoad-style load by
:mod:`hipdyn.gait.orthoload`.
"""
from __future__ import annotations

import csv
import logging
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import (
    ANGLE_NAMES,
    STANDARD_GRAVITY_M_PER_S2,
    body_weight_N,
)

log = logging.getLogger("hipdyn")

#: files larger than this are refused rather than read into memory [bytes]
MAX_FILE_BYTES = 200 * 1024 * 1024
#: |angle| beyond a full turn cannot be a hip angle: a unit error [rad]
MAX_ABS_ANGLE_RAD = 2.0 * math.pi
#: |F| beyond 100 kN cannot be a hip contact force: a unit error [N]
MAX_ABS_FORCE_N = 1e5
#: |time| beyond this is no gait recording (and would overflow differences) [s]
MAX_ABS_TIME_S = 1e6
#: a declared-degree angle set whose largest |value| stays below this looks like radians
RADIAN_LOOKALIKE_DEG = 3.2
#: no hip angle spans more than this over a trial (flexion ~140° at most): a declared-radian
#: column with a wider range holds degrees [rad] (3 rad = 172°)
MAX_HIP_RANGE_RAD = 3.0

TIME_UNITS = {"s": 1.0, "ms": 1e-3}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
#: other spellings of the angle units that the reader accepts (spreadsheets write "°")
ANGLE_UNIT_ALIASES = {"°": "deg", "degree": "deg", "degrees": "deg", "radian": "rad",
                      "radians": "rad"}
_ANGLE_UNITS_READ = {**ANGLE_UNITS, **{a: ANGLE_UNITS[u] for a, u in ANGLE_UNIT_ALIASES.items()}}
#: force units; the body-weight ones are resolved with a body mass
FORCE_UNITS = {"n": 1.0, "kn": 1e3, "%bw": None, "bw": None}
FORCE_COLUMNS = ("fx", "fy", "fz")
CSV_DOC = "see docs/gait_input.md"

_META = re.compile(r"^#\s*([A-Za-z_][A-Za-z0-9_]*)\s*:\s*(.*?)\s*$")
_HEADER_CELL = re.compile(r"^(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?$")
#: a unit in parentheses, "flexion (deg)", as many exports write it
_PAREN_UNIT = re.compile(r"^(?P<name>[^()\[\]]*?)\s*\((?P<unit>[^()\[\]]*)\)$")


# -- raw text ------------------------------------------------------------------------


def read_lines(path: str | os.PathLike, what: str = "gait file") -> list[str]:
    """The lines of a text file, line endings removed (LF, CRLF or CR).

    Raises :class:`GaitError` for a missing, unreadable, empty, oversized or
    binary file.  UTF-8 is expected (a BOM is ignored); other bytes are read as
    Latin-1 with a warning.
    """
    name = str(path)
    try:
        size = os.path.getsize(path)
        if size > MAX_FILE_BYTES:
            raise GaitError(f"{name}: {what} is {size / 2**20:.0f} MiB, larger than the "
                            f"{MAX_FILE_BYTES // 2**20} MiB hipdyn reads; cut it down first")
        with open(path, "rb") as fh:
            raw = fh.read()
    except IsADirectoryError:
        raise GaitError(f"{name}: is a directory, expected a {what}") from None
    except FileNotFoundError:
        raise GaitError(f"{name}: no such {what}; check the path") from None
    except OSError as exc:
        raise GaitError(f"{name}: cannot read the {what} ({exc.strerror or exc}); "
                        "check the path and permissions") from None
    if not raw.strip():
        raise GaitError(f"{name}: the {what} is empty; expected a text table ({CSV_DOC})")
    bad = re.search(rb"[\x00-\x08\x0b\x0e-\x1f\x7f]", raw)
    if bad:
        line = raw.count(b"\n", 0, bad.start()) + 1
        raise GaitError(f"{name}: line {line}: binary byte 0x{raw[bad.start()]:02x} at offset "
                        f"{bad.start()}; expected a text {what} (CSV or OpenSim .mot/.sto)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        log.warning("%s: line %d is not UTF-8; reading the file as Latin-1", name, line)
        text = raw.decode("latin-1")
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


# -- the CSV table ------------------------------------------------------------------


@dataclass
class Column:
    """One CSV column: its header cell, normalised name, unit and position."""

    header: str
    key: str
    unit: str | None
    index: int

    def where(self) -> str:
        """``column 5 'Fx [N]'``, for messages."""
        return f"column {self.index + 1} '{self.header}'"


@dataclass
class CsvTable:
    """A parsed CSV: ``# key: value`` metadata, header and numbers.

    Attributes
    ----------
    path : str
        File name, for messages.
    meta : dict[str, tuple[str, int]]
        Lower-case key → (value, line number).
    columns : list[Column]
        Header columns.
    data : numpy.ndarray, shape (n_rows, n_columns)
        The numbers; NaN where a cell held no finite number.
    row_lines : numpy.ndarray of int, shape (n_rows,)
        1-based file line of each row.
    problems : dict[int, str]
        Column index → the message of its first cell that is not a finite number, raised
        when the column is read (:meth:`require`): an extra column hipdyn does not read
        (an event label, an EMG channel with gaps) is ignored, as the schema says.
    """

    path: str
    meta: dict[str, tuple[str, int]]
    columns: list[Column]
    data: np.ndarray
    row_lines: np.ndarray
    problems: dict = field(default_factory=dict)

    def find(self, key: str) -> Column | None:
        """The column named ``key`` (case-insensitive), or None."""
        return next((c for c in self.columns if c.key == key), None)

    def header_list(self) -> str:
        """The header cells, quoted, for messages."""
        return ", ".join(f"'{c.header}'" for c in self.columns)

    def meta_float(self, key: str) -> float | None:
        """A numeric metadata value, or None when the key is absent."""
        if key not in self.meta:
            return None
        text, line = self.meta[key]
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value) or value <= 0:
            raise GaitError(f"{self.path}: line {line}: '# {key}: {text}' is not a positive "
                            f"number; write e.g. '# {key}: 1.0'")
        return value

    def require(self, key: str, units: dict, what: str) -> tuple[Column, np.ndarray]:
        """Column ``key`` and its values in SI, checking that its unit is one of ``units``."""
        col = self.find(key)
        if col is None:
            raise GaitError(f"{self.path}: no '{key}' column ({what}); the header has "
                            f"{self.header_list()}; add it ({CSV_DOC})")
        unit = (col.unit or "").casefold()
        allowed = ", ".join(f"[{u}]" for u in _unit_labels(units))
        if not col.unit:
            raise GaitError(f"{self.path}: {col.where()} has no unit; write it in brackets, "
                            f"one of {allowed}")
        if unit not in units:
            raise GaitError(f"{self.path}: {col.where()}: unknown unit [{col.unit}]; expected "
                            f"one of {allowed}")
        if col.index in self.problems:
            raise GaitError(self.problems[col.index])
        return col, self.data[:, col.index]

    def check_bound(self, col: Column, values_si: np.ndarray, bound: float, unit: str) -> None:
        """Refuse values beyond a physical bound (a unit or column mix-up)."""
        refuse_beyond(self.path, col.where(), values_si, self.data[:, col.index],
                      self.row_lines, bound, unit,
                      "check the unit in the header and the column order")


def refuse_beyond(path: str, column: str, values_si: np.ndarray, raw: np.ndarray,
                  row_lines: np.ndarray, bound: float, unit: str, advice: str) -> None:
    """Raise :class:`GaitError` at the first |value| beyond ``bound`` (SI ``unit``).

    The message names ``path``, the file line and ``column``, quotes the value
    as written (``raw``) and ends with ``advice``.
    """
    over = np.flatnonzero(np.abs(values_si) > bound)
    if over.size:
        i = int(over[0])
        raise GaitError(f"{path}: line {row_lines[i]}, {column}: {raw[i]:g} is beyond "
                        f"{bound:g} {unit}; {advice}")


def _unit_labels(units: dict) -> list[str]:
    return [{"n": "N", "kn": "kN", "%bw": "%BW", "bw": "BW"}.get(u, u) for u in units]


def read_csv_table(path: str | os.PathLike, what: str = "gait CSV") -> CsvTable:
    """Parse a comma-separated table with ``# key: value`` lines before its header.

    Every header cell reads ``name [unit]``; rows must have as many numbers as
    the header has cells.  Lines starting with ``#`` after the header and
    blank lines are skipped.
    """
    name = str(path)
    lines = read_lines(path, what)
    meta: dict[str, tuple[str, int]] = {}
    header_at = None
    for no, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            m = _META.match(stripped)
            if m:
                key = m.group(1).casefold()
                if key in meta:
                    raise GaitError(f"{name}: line {no}: '# {key}:' given twice (first on line "
                                    f"{meta[key][1]}); keep one")
                meta[key] = (m.group(2), no)
            continue
        header_at = no
        break
    if header_at is None:
        raise GaitError(f"{name}: no header line; expected a line such as "
                        f"'time [s],flexion [deg],...,Fz [N]' after the '#' lines ({CSV_DOC})")
    columns = _parse_header(name, header_at, lines[header_at - 1])
    _refuse_unit_row(name, lines, header_at, columns)
    rows, row_lines, problems = [], [], {}
    for no in range(header_at + 1, len(lines) + 1):
        line = lines[no - 1]
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        rows.append(_parse_row(name, no, line, columns, problems))
        row_lines.append(no)
    if not rows:
        raise GaitError(f"{name}: no data rows after the header on line {header_at}; "
                        "add one row of numbers per sample")
    return CsvTable(name, meta, columns, np.array(rows, dtype=float),
                    np.array(row_lines, dtype=int), problems)


def _refuse_unit_row(name: str, lines: list[str], header_at: int, columns: list[Column]) -> None:
    """Refuse the units given in a row of their own under the header (as spreadsheet and
    motion-capture exports write them): the header lacks them, and the row would be read
    as a row of gaps."""
    if all(c.unit for c in columns):
        return
    for no in range(header_at + 1, len(lines) + 1):
        stripped = lines[no - 1].strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [c.strip() for c in _split(lines[no - 1])]
        if len(cells) == len(columns) + 1 and not cells[-1]:
            cells = cells[:-1]              # a trailing comma, as the data rows may have
        given = [c for c in cells if c]
        # unit-like: short words (a cell may be blank, under a column without a unit or
        # whose unit the header gives), none a number, none repeating its column's name
        if (len(cells) != len(columns) or len(given) * 2 < len(cells)
                or not all(len(c) <= 12 for c in given) or any(_is_number(c) for c in given)
                or any(c.casefold() == col.key for c, col in zip(cells, columns, strict=True))):
            return
        first = next((c for c in columns if not c.unit and cells[c.index]), None)
        if first is None:
            return
        shown = ", ".join(f"'{c}'" for c in given[:4]) + (", ..." if len(given) > 4 else "")
        example = f"{first.header} [{cells[first.index].strip('[]()')}]"
        raise GaitError(f"{name}: line {no} holds the units ({shown}) in a row of their own; "
                        "hipdyn reads each column's unit from its header cell: write e.g. "
                        f"'{example}' in the header on line {header_at} and remove line {no}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _split(line: str) -> list[str]:
    return next(csv.reader([line], skipinitialspace=True))


def _parse_header(name: str, no: int, line: str) -> list[Column]:
    cells = [c.strip() for c in _split(line)]
    if len(cells) == 1 and ("\t" in line or ";" in line):
        raise GaitError(f"{name}: line {no}: the header is not comma-separated; separate the "
                        "columns with ',' (e.g. 'time [s],flexion [deg],...')")
    columns: list[Column] = []
    for i, cell in enumerate(cells):
        m = _PAREN_UNIT.match(cell) or _HEADER_CELL.match(cell)
        if not m or not m.group("name"):
            raise GaitError(f"{name}: line {no}, column {i + 1}: header cell '{cell}' is not "
                            "'name [unit]'; write e.g. 'Fx [N]'")
        key = " ".join(m.group("name").split()).casefold()
        unit = m.group("unit")
        col = Column(cell, key, unit.strip() if unit is not None else None, i)
        twin = next((c for c in columns if c.key == key), None)
        if twin is not None:
            raise GaitError(f"{name}: line {no}: {col.where()} duplicates {twin.where()}; "
                            "keep one column per quantity")
        columns.append(col)
    return columns


def _parse_row(name: str, no: int, line: str, columns: list[Column],
               problems: dict) -> list[float]:
    """The row's numbers; a cell that is not a finite number is NaN, and its column's first
    such cell is entered in ``problems`` (:attr:`CsvTable.problems`)."""
    cells = _split(line)
    if cells and not cells[-1].strip() and len(cells) == len(columns) + 1:
        cells = cells[:-1]  # a trailing comma, as spreadsheets write
    if len(cells) != len(columns):
        raise GaitError(f"{name}: line {no}: {len(cells)} values, expected {len(columns)} "
                        f"(one per header column); fix the row")
    values = []
    for col, cell in zip(columns, cells, strict=True):
        text = cell.strip()
        try:
            value = float(text)
        except ValueError:
            problems.setdefault(col.index, f"{name}: line {no}, {col.where()}: '{text[:40]}' is "
                                "not a number; write a decimal number with '.' as decimal "
                                "point")
            value = math.nan
        if not math.isfinite(value):
            problems.setdefault(col.index, f"{name}: line {no}, {col.where()}: {text} is not a "
                                "finite number; fill or remove the gap")
            value = math.nan
        values.append(value)
    return values


# -- quantities shared by the CSV readers -------------------------------------------


def check_times(path: str, column: str, t: np.ndarray, row_lines: np.ndarray,
                need: str) -> None:
    """Refuse sample times [s] that are out of range, too few, not strictly increasing,
    or stepped unlike any recording.

    Parameters
    ----------
    path, column : str
        File name and column description for the message.
    t : numpy.ndarray, shape (n,)
        Times [s], finite.
    row_lines : numpy.ndarray of int, shape (n,)
        File line of each sample.
    need : str
        What the caller needs, said when there is a single sample.
    """
    over = np.flatnonzero(np.abs(t) > MAX_ABS_TIME_S)
    if over.size:
        i = int(over[0])
        raise GaitError(f"{path}: line {row_lines[i]}, {column}: {t[i]:g} s is beyond "
                        f"{MAX_ABS_TIME_S:g} s; check the time unit")
    if t.size < 2:
        raise GaitError(f"{path}: a single sample (line {row_lines[0]}); {need}")
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        kind = "repeats" if step[i - 1] == 0 else "goes back from"
        raise GaitError(f"{path}: line {row_lines[i]}, {column}: time {t[i]:g} {kind} the "
                        f"previous row (line {row_lines[i - 1]}); times must increase "
                        "strictly: sort the rows and remove duplicates")
    span = t[-1] - t[0]
    if span > 1e5 or np.min(step) < 1e-9 * span:
        raise GaitError(f"{path}: {column}: steps from {np.min(step):g} s over {span:g} s are "
                        "not a gait recording; check the time column and its unit")


def angles_from_table(table: CsvTable, required: bool = True) -> np.ndarray | None:
    """Flexion, adduction, rotation columns → (n, 3) [rad]; None if absent and optional."""
    present = [table.find(k) is not None for k in ANGLE_NAMES]
    if not any(present) and not required:
        return None
    out = np.empty((table.data.shape[0], 3))
    degree_columns = []
    for j, key in enumerate(ANGLE_NAMES):
        col, raw = table.require(key, _ANGLE_UNITS_READ,
                                 f"{key} angle, hipdyn Z-X'-Y'' sequence")
        unit = col.unit.casefold()
        unit = ANGLE_UNIT_ALIASES.get(unit, unit)
        out[:, j] = raw * ANGLE_UNITS[unit]
        table.check_bound(col, out[:, j], MAX_ABS_ANGLE_RAD, "rad")
        if unit == "deg":
            degree_columns.append(raw)
        else:
            refuse_degree_like_radians(table.path, [col.where()], out[:, j:j + 1],
                                       "write the unit as [deg]")
    if degree_columns:
        warn_if_radian_like(np.column_stack(degree_columns), f"{table.path}: angle columns")
    return out


def warn_if_radian_like(values_deg: np.ndarray, where: str) -> None:
    """Warn when angles declared in degrees are so small they look like radians."""
    peak = float(np.max(np.abs(values_deg))) if values_deg.size else 0.0
    if 0.0 < peak < RADIAN_LOOKALIKE_DEG:
        log.warning("%s are declared in degrees but never exceed %.3g°, which looks like "
                    "radians; if they are radians, declare them so ([rad] or inDegrees=no)",
                    where, peak)


def refuse_degree_like_radians(path: str, columns: list[str], values_rad: np.ndarray,
                               advice: str) -> None:
    """Refuse declared-radian hip angles whose range exceeds :data:`MAX_HIP_RANGE_RAD`.

    Degrees read as radians are the usual cause (flexion from −5 to 5 "rad" would
    be 573°, a sliding distance of metres per cycle).

    Parameters
    ----------
    path : str
        File, for the message.
    columns : list of str
        Column descriptions, one per column of ``values_rad``.
    values_rad : numpy.ndarray, shape (n, k)
        The angles as read, in radians.
    advice : str
        What to do, e.g. "set inDegrees=yes".
    """
    span = np.ptp(values_rad, axis=0) if values_rad.size else np.zeros(len(columns))
    for k, name in enumerate(columns):
        if span[k] > MAX_HIP_RANGE_RAD:
            raise GaitError(f"{path}: {name} is declared in radians but spans {span[k]:.3g} rad "
                            f"({np.rad2deg(span[k]):.0f}°), more than the {MAX_HIP_RANGE_RAD:g} "
                            f"rad any hip moves through; if the values are degrees, {advice}")


def resolve_body_mass(table: CsvTable, body_mass_kg: float | None) -> float | None:
    """Body mass [kg]: the caller's value wins over ``# body_mass_kg`` (with a warning)."""
    in_file = table.meta_float("body_mass_kg")
    if in_file is None and table.meta_float("body_weight_n") is not None:
        in_file = table.meta_float("body_weight_n") / STANDARD_GRAVITY_M_PER_S2
    if body_mass_kg is None:
        if in_file is not None:
            body_weight_N(in_file, table.path)
        return in_file
    body_weight_N(body_mass_kg, table.path)
    if in_file is not None and abs(in_file - body_mass_kg) > 1e-6 * body_mass_kg:
        log.warning("%s: the file gives a body mass of %g kg; using %g kg as asked", table.path,
                    in_file, body_mass_kg)
    return float(body_mass_kg)


def forces_from_table(table: CsvTable, body_mass_kg: float | None, what: str) -> np.ndarray:
    """Fx, Fy, Fz columns → (n, 3) [N]; %BW and BW need ``body_mass_kg`` [kg]."""
    out = np.empty((table.data.shape[0], 3))
    for j, key in enumerate(FORCE_COLUMNS):
        col, raw = table.require(key, FORCE_UNITS, what)
        unit = col.unit.casefold()
        if FORCE_UNITS[unit] is None:
            if body_mass_kg is None:
                raise GaitError(f"{table.path}: {col.where()} is in body weights, so the body "
                                "mass is needed; add '# body_mass_kg: <kg>' or pass "
                                "--body-mass KG")
            factor = body_weight_N(body_mass_kg, table.path) * (0.01 if unit == "%bw" else 1.0)
        else:
            factor = FORCE_UNITS[unit]
        with np.errstate(over="ignore"):  # an overflow to inf is caught by the bound
            out[:, j] = raw * factor
        table.check_bound(col, out[:, j], MAX_ABS_FORCE_N, "N")
    return out
