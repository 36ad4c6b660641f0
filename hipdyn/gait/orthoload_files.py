"""OrthoLoad's own download layouts: read them, never ship them.

OrthoLoad (Bergmann et al.) data may not be redistributed; hipdyn reads the
files a user downloaded.  Three layouts, as published tools read them (the
tests use small files hipdyn writes in the same layout):

``<Activity>_H<n>.xlsx`` ("Standardized Loads", Bergmann et al. 2016)
    Sheet ``BW``.  The first row holding a number gives the body weight [N] in
    its second column (B).  Columns B–E are Fx, Fy, Fz and Fres in %BW, and a
    later column (K, or the one whose header says "cycle") the load cycle in %
    from 0 to 100; the cycle runs from the row where both the first column and
    the cycle are 0 to the row where the cycle is 100.  One average cycle per
    subject and activity, no duration (it runs at the angles' period).
``*.HIP`` text export
    A first line with the peak resultant force, then a tab-separated table
    with the header ``Cycle [%]``, ``Fx``, ``Fy``, ``Fz``, ``F [N]``, ``Time [s]``
    (forces in N; a decimal comma is accepted).  One cycle with its duration.
Motion-capture trial ``*.csv``
    ``key: value`` (or ``key;value``) header lines with the body weight [N]
    and the patient code, then a table on a common 960 Hz grid with ``time``,
    the implant force ``Fx``, ``Fy``, ``Fz`` and resultant ``FRES`` in N, and
    force-plate columns (``plate``/``FP`` in the name) whose ``Fz`` is stored
    in kN although labelled N (hipdyn converts values below
    :data:`PLATE_KN_BELOW` in magnitude).  Several strides: the plate's heel
    strikes cut them (``--window auto``) and their mean is used.

Every layout gives the force **on the femoral head** in the femur-fixed
implant frame x′ lateral, y′ anterior, z′ superior (left implants mirrored
to the right), converted to hipdyn's femur frame with
:func:`hipdyn.gait.orthoload.orthoload_to_hipdyn`.  OrthoLoad records no hip
angles: they come from ``--angles`` (an OpenSim file, a hipdyn CSV or a
built-in cycle), run at the load's duration when it has one.
"""

from __future__ import annotations

import logging
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import STANDARD_GRAVITY_M_PER_S2, GaitCycle, GaitTrial
from hipdyn.gait.orthoload import orthoload_to_hipdyn
from hipdyn.gait.readers import MAX_ABS_FORCE_N, check_times, read_lines

log = logging.getLogger("hipdyn")

#: body weights the Standardized Loads workbooks hold (the published tool's bounds) [N]
BODY_WEIGHT_RANGE_N = (300.0, 2000.0)
#: a force-plate column whose |values| stay below this is in kN (labelled N) [N]
PLATE_KN_BELOW = 10.0
#: resultant and |(Fx, Fy, Fz)| may differ by this share before the file is refused
RESULTANT_TOLERANCE = 0.03
#: column (1-based) of the load cycle in a Standardized Loads sheet without header labels
XLSX_CYCLE_COLUMN = 11
ORTHOLOAD_SUFFIXES = (".xlsx", ".hip")
#: a Standardized Loads resultant above this (in %BW) is no hip load but a unit error: the
#: hip contact forces measured in vivo stay below 10 × body weight even in stumbling, the
#: worst case recorded (walking peaks at about 2.5 ×), while a walking sheet in newtons
#: reads as 2.5 × (body weight in N) %BW: 19 × body weight at 767 N (caught from a body
#: weight of about 400 N up; the header units catch the rest)
MAX_PERCENT_BW = 1000.0


@dataclass
class OrthoLoadCycle:
    """One OrthoLoad load cycle.

    Attributes
    ----------
    phase : numpy.ndarray, shape (n,)
        Phase in [0, 1), increasing (the 100 % row is dropped).
    force_N : numpy.ndarray, shape (n, 3)
        Force on the head [N], OrthoLoad implant frame (x′ lateral, y′ anterior,
        z′ superior).
    period_s : float or None
        Duration of the cycle [s] when the file gives it.
    body_weight_N : float or None
        Patient's body weight [N] when the file gives it.
    name, source : str
    """

    phase: np.ndarray
    force_N: np.ndarray
    period_s: float | None
    body_weight_N: float | None
    name: str
    source: str

    @property
    def body_mass_kg(self) -> float | None:
        """Body weight / standard gravity [kg]."""
        bw = self.body_weight_N
        return None if bw is None else bw / STANDARD_GRAVITY_M_PER_S2


def is_orthoload_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` is one of OrthoLoad's own layouts (by suffix, or a trial CSV)."""
    suffix = Path(path).suffix.casefold()
    if suffix in ORTHOLOAD_SUFFIXES:
        return True
    return suffix == ".csv" and _looks_like_trial_csv(path)


def _looks_like_trial_csv(path) -> bool:
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as fh:
            head = [fh.readline() for _ in range(40)]
    except OSError:
        return False
    # a table header with FRES after un-commented header lines naming the patient or
    # body weight (an OrthoLoad-style hipdyn CSV has '# key: value' lines instead)
    at = next((i for i, line in enumerate(head) if not line.startswith("#")
               and re.search(r"(^|[;,\t ])fres\b", line.casefold())), None)
    return at is not None and any(re.search(r"patient|weight", line.casefold())
                                  and not line.startswith("#") for line in head[:at])


# -- Standardized Loads workbook ---------------------------------------------------------


def _number(value) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(float(value)) else None
    return None


def read_orthoload_xlsx(path: str | os.PathLike) -> OrthoLoadCycle:
    """Read a Standardized Loads workbook (module docstring) as one load cycle."""
    name = str(path)
    try:
        from openpyxl import load_workbook
    except ModuleNotFoundError:
        raise GaitError(f"{name}: reading .xlsx needs the openpyxl package; install it "
                        "(pip install openpyxl)") from None
    if not os.path.isfile(path):
        raise GaitError(f"{name}: no such OrthoLoad workbook; check the path")
    try:
        book = load_workbook(path, read_only=True, data_only=True)
    except Exception as exc:  # openpyxl raises many kinds for a damaged file
        raise GaitError(f"{name}: not a readable .xlsx workbook ({type(exc).__name__}); "
                        "give OrthoLoad's <Activity>_H<n>.xlsx as downloaded") from None
    try:
        sheet = next((book[s] for s in book.sheetnames if s.strip().casefold() == "bw"), None)
        if sheet is None:
            raise GaitError(f"{name}: no sheet 'BW' (sheets: {', '.join(book.sheetnames)}); "
                            "OrthoLoad's Standardized Loads workbooks hold the loads in %BW "
                            "there")
        rows = [list(r) for r in sheet.iter_rows(values_only=True)]
    finally:
        book.close()
    return _xlsx_cycle(name, rows)


def _xlsx_cycle(name: str, rows: list[list]) -> OrthoLoadCycle:
    first = next((i for i, r in enumerate(rows) if any(_number(v) is not None for v in r)),
                 None)
    if first is None:
        raise GaitError(f"{name}: sheet 'BW' holds no numbers; expected the body weight and "
                        "the load cycle")
    bw = _number(rows[first][1]) if len(rows[first]) > 1 else None
    lo, hi = BODY_WEIGHT_RANGE_N
    if bw is None or not lo <= bw <= hi:
        raise GaitError(f"{name}: sheet 'BW', row {first + 1}, column B: expected the body "
                        f"weight in N ({lo:g}–{hi:g}), found {rows[first][1]!r}; is this an "
                        "OrthoLoad Standardized Loads workbook?")
    cols = _xlsx_columns(rows)
    table = []
    for i, r in enumerate(rows):
        vals = [_number(r[c]) if c < len(r) else None for c in cols]
        if all(v is not None for v in vals):
            table.append((i + 1, vals))
    cyc = [v[4] for _, v in table]
    starts = [k for k, (_, v) in enumerate(table)
              if v[4] == 0 and (_number(rows[table[k][0] - 1][0]) in (0.0, None))]
    if not starts:
        raise GaitError(f"{name}: sheet 'BW': no row where the load cycle (column "
                        f"{_col(cols[4])}) is 0; expected the cycle 0–100 % there")
    k0 = starts[0]
    ends = [k for k in range(k0 + 1, len(table)) if abs(cyc[k] - 100.0) < 1e-6]
    if not ends:
        raise GaitError(f"{name}: sheet 'BW': the load cycle (column {_col(cols[4])}) never "
                        f"reaches 100 % after row {table[k0][0]}; the file seems cut short")
    block = table[k0:ends[0] + 1]
    data = np.array([v for _, v in block])
    lines = np.array([i for i, _ in block])
    pct = data[:, 4]
    bad = np.flatnonzero(np.diff(pct) <= 0)
    if bad.size:
        raise GaitError(f"{name}: sheet 'BW', row {lines[bad[0] + 1]}: the load cycle "
                        f"{pct[bad[0] + 1]:g} % does not increase; expected 0 … 100 %")
    force_bw = data[:, :3]
    _check_resultant(name, "sheet 'BW'", force_bw, data[:, 3], lines, "row")
    _check_percent_bw(name, rows, cols, data[:, 3], lines, bw)
    force = force_bw * bw / 100.0
    _check_force(name, force, lines, "row")
    stem = Path(name).stem
    return OrthoLoadCycle(pct[:-1] / 100.0, force[:-1], None, bw, f"OrthoLoad {stem}",
                          f"{name} (OrthoLoad Standardized Loads, sheet BW, %BW × {bw:g} N)")


def _check_percent_bw(name: str, rows: list[list], cols: list[int], res: np.ndarray,
                      lines: np.ndarray, bw: float) -> None:
    """Refuse a sheet whose forces are in N (or kN), not the %BW it must hold."""
    for r in rows[:30]:
        for j in cols[:4]:
            cell = r[j] if j < len(r) else None
            if isinstance(cell, str) and re.search(r"\[\s*k?n\s*\]\s*$", cell.casefold()):
                raise GaitError(f"{name}: sheet 'BW', column {_col(j)} '{cell.strip()}': the "
                                "forces must be in %BW, as OrthoLoad's Standardized Loads give "
                                "them; put the %BW columns in B–E (or convert: %BW = 100 · F / "
                                "body weight)")
    k = int(np.argmax(res))
    if res[k] > MAX_PERCENT_BW:
        raise GaitError(f"{name}: sheet 'BW', row {lines[k]}: Fres = {res[k]:g} read as %BW is "
                        f"{res[k] / 100:.3g} × body weight ({res[k] * bw / 1e5:.3g} kN at "
                        f"{bw:g} N), beyond any hip load (< {MAX_PERCENT_BW / 100:g} × BW); the "
                        "forces look like newtons: give them in %BW (100 · F / body weight), "
                        "as OrthoLoad ships them")


def _col(index: int) -> str:
    return chr(ord("A") + index) if index < 26 else str(index + 1)


def _xlsx_columns(rows: list[list]) -> list[int]:
    """0-based columns of Fx, Fy, Fz, Fres and the cycle: by header label, else B–E and K."""
    for r in rows[:30]:
        labels = [str(v).strip().casefold() if isinstance(v, str) else "" for v in r]
        keys = [re.sub(r"\s*\[.*\]\s*$", "", s) for s in labels]
        if {"fx", "fy", "fz"} <= set(keys):
            res = next((j for j, k in enumerate(keys) if k in ("fres", "f", "fr")), None)
            cyc = next((j for j, s in enumerate(labels) if "cycle" in s), None)
            if res is not None and cyc is not None:
                return [keys.index("fx"), keys.index("fy"), keys.index("fz"), res, cyc]
    return [1, 2, 3, 4, XLSX_CYCLE_COLUMN - 1]


# -- .HIP text export ------------------------------------------------------------------


def read_orthoload_hip(path: str | os.PathLike) -> OrthoLoadCycle:
    """Read an OrthoLoad ``.HIP`` export (module docstring) as one load cycle."""
    name = str(path)
    lines = read_lines(path, "OrthoLoad .HIP file")
    head_at = next((i for i, line in enumerate(lines) if "cycle" in line.casefold()
                    and "\t" in line), None)
    if head_at is None:
        raise GaitError(f"{name}: no tab-separated header line with 'Cycle [%]'; expected an "
                        "OrthoLoad .HIP export (peak line, then Cycle [%], Fx, Fy, Fz, F [N], "
                        "Time [s])")
    labels = [c.strip().casefold() for c in lines[head_at].split("\t")]
    keys = [re.sub(r"\s*\[.*\]\s*$", "", c) for c in labels]
    want = {"cycle": "Cycle [%]", "fx": "Fx", "fy": "Fy", "fz": "Fz", "f": "F [N]",
            "time": "Time [s]"}
    idx = {}
    for key, label in want.items():
        if key not in keys:
            raise GaitError(f"{name}: line {head_at + 1}: no column '{label}' (found "
                            f"{', '.join(repr(c) for c in labels)}); expected Cycle [%], Fx, "
                            "Fy, Fz, F [N], Time [s]")
        idx[key] = keys.index(key)
    rows, nos = [], []
    for no in range(head_at + 1, len(lines)):
        cells = [c.strip() for c in lines[no].split("\t")]
        if not any(cells):
            continue
        if len(cells) < len(labels):
            raise GaitError(f"{name}: line {no + 1}: {len(cells)} values, expected "
                            f"{len(labels)} (one per header column); fix or remove the row")
        vals = []
        for key in want:
            text = cells[idx[key]]
            try:
                vals.append(float(text.replace(",", ".") if "." not in text else text))
            except ValueError:
                raise GaitError(f"{name}: line {no + 1}, column '{want[key]}': '{text[:30]}' "
                                "is not a number") from None
            if not math.isfinite(vals[-1]):
                raise GaitError(f"{name}: line {no + 1}, column '{want[key]}': {text} is not "
                                "a finite number")
        rows.append(vals)
        nos.append(no + 1)
    if len(rows) < 4:
        raise GaitError(f"{name}: {len(rows)} data row(s) after line {head_at + 1}; a cycle "
                        "needs at least 4")
    data, nos = np.array(rows), np.array(nos)
    pct, force, res, t = data[:, 0], data[:, 1:4], data[:, 4], data[:, 5]
    check_times(name, "column 'Cycle [%]'", pct, nos, "a cycle needs many samples")
    check_times(name, "column 'Time [s]'", t, nos, "a cycle needs many samples")
    if abs(pct[0]) > 1e-6 or abs(pct[-1] - 100.0) > 1e-6:
        raise GaitError(f"{name}: 'Cycle [%]' runs from {pct[0]:g} to {pct[-1]:g}; expected "
                        "one whole cycle, 0 to 100 %")
    _check_resultant(name, "the table", force, res, nos, "line")
    _check_force(name, force, nos, "line")
    _check_peak_line(name, lines[:head_at], float(np.max(res)))
    period = float(t[-1] - t[0])
    stem = Path(name).stem
    return OrthoLoadCycle(pct[:-1] / 100.0, force[:-1], period, None, f"OrthoLoad {stem}",
                          f"{name} (OrthoLoad .HIP export, N, {period:.4g} s)")


def _check_peak_line(name: str, head: list[str], peak: float) -> None:
    numbers = [float(x.replace(",", ".")) for line in head
               for x in re.findall(r"[-+]?\d+(?:[.,]\d+)?", line)]
    if not numbers:
        log.warning("%s: no peak resultant in the header line; not checked", name)
        return
    close = min(numbers, key=lambda v: abs(v - peak))
    if abs(close - peak) > RESULTANT_TOLERANCE * peak:
        log.warning("%s: the header gives a peak of %g N, the table %.1f N; using the table",
                    name, close, peak)


# -- motion-capture trial CSV ----------------------------------------------------------


@dataclass
class OrthoLoadTrial:
    """An OrthoLoad motion-capture trial: implant force over time and plate heel strikes."""

    trial: GaitTrial
    heel_strikes_s: np.ndarray | None
    body_weight_N: float | None
    patient: str


def read_orthoload_trial_csv(path: str | os.PathLike, threshold_N: float = 20.0
                             ) -> OrthoLoadTrial:
    """Read an OrthoLoad motion-capture trial CSV (module docstring).

    Returns
    -------
    OrthoLoadTrial
        The implant force in hipdyn's femur frame (angles zero: they come from
        elsewhere), the force plate's heel strikes (None without a plate
        column) and the header's body weight and patient code.
    """
    from hipdyn.gait.cycle import heel_strikes

    name = str(path)
    lines = read_lines(path, "OrthoLoad trial CSV")
    head_at = next((i for i, line in enumerate(lines)
                    if re.search(r"(^|[;,\t])\s*fres\b", line.casefold())), None)
    if head_at is None:
        raise GaitError(f"{name}: no table header with an 'FRES' column; expected an "
                        "OrthoLoad trial CSV (header lines, then time, Fx, Fy, Fz, FRES, ...)")
    sep = max((";", "\t", ","), key=lines[head_at].count)
    meta = _trial_meta(lines[:head_at])
    labels = [c.strip() for c in lines[head_at].split(sep)]
    keys = [re.sub(r"\s*\[.*\]\s*$", "", c).casefold() for c in labels]
    plate = [j for j, k in enumerate(keys) if ("plate" in k or k.startswith("fp"))
             and k.replace(" ", "").replace("_", "").endswith("fz")]
    need = {"time": "time", "fx": "Fx", "fy": "Fy", "fz": "Fz", "fres": "FRES"}
    idx = {}
    for key, label in need.items():
        j = next((j for j, k in enumerate(keys) if k == key or k.startswith(key + " ")), None)
        if j is None:
            raise GaitError(f"{name}: line {head_at + 1}: no column '{label}' (found "
                            f"{', '.join(labels)}); the implant force needs time, Fx, Fy, Fz "
                            "and FRES")
        idx[key] = j
    rows, nos = [], []
    for no in range(head_at + 1, len(lines)):
        cells = [c.strip() for c in lines[no].split(sep)]
        if not any(cells):
            continue
        if len(cells) < len(labels):
            raise GaitError(f"{name}: line {no + 1}: {len(cells)} values, expected "
                            f"{len(labels)}; fix or remove the row")
        try:
            row = [float(cells[j].replace(",", ".") if sep != "," else cells[j])
                   for j in [*idx.values(), *plate]]
        except ValueError:
            raise GaitError(f"{name}: line {no + 1}: a value is not a number; expected "
                            "decimal numbers in every column") from None
        if not all(math.isfinite(v) for v in row):
            raise GaitError(f"{name}: line {no + 1}: NaN or inf; fill or remove the row")
        rows.append(row)
        nos.append(no + 1)
    if len(rows) < 4:
        raise GaitError(f"{name}: {len(rows)} data row(s); a trial needs many samples")
    data, nos = np.array(rows), np.array(nos)
    t, force, res = data[:, 0], data[:, 1:4], data[:, 4]
    check_times(name, "column 'time'", t, nos, "a trial needs many samples")
    rate = 1.0 / float(np.median(np.diff(t)))
    if abs(rate - 960.0) > 10.0:
        log.info("%s: sampled at %.4g Hz (OrthoLoad trials use 960 Hz)", name, rate)
    _check_resultant(name, "the table", force, res, nos, "line")
    _check_force(name, force, nos, "line")
    strikes = None
    if plate:
        fz = data[:, 5]
        if np.max(np.abs(fz)) < PLATE_KN_BELOW:
            log.info("%s: force plate '%s' read as kN (labelled N, as OrthoLoad stores it)",
                     name, labels[plate[0]])
            fz = fz * 1e3
        # OrthoLoad plates may report the load on the plate as negative
        fz = np.abs(fz)
        strikes = heel_strikes(t, fz, threshold_N)
    bw = meta.get("bw")
    femur = orthoload_to_hipdyn(force)
    trial = GaitTrial(t, np.zeros_like(femur), femur, "femur", Path(name).name,
                      f"{name} (OrthoLoad trial, patient {meta.get('patient', '?')})",
                      None if bw is None else bw / STANDARD_GRAVITY_M_PER_S2)
    return OrthoLoadTrial(trial, strikes, bw, meta.get("patient", ""))


def _trial_meta(lines: list[str]) -> dict:
    out: dict = {}
    for line in lines:
        m = re.match(r"^\s*([^:;=\t]+?)\s*[:;=\t]\s*(.+?)\s*;*\s*$", line)
        if not m:
            continue
        key, value = m.group(1).casefold(), m.group(2)
        if "weight" in key or key in ("bw", "body weight [n]"):
            num = re.search(r"[-+]?\d+(?:[.,]\d+)?", value)
            if num:
                bw = float(num.group(0).replace(",", "."))
                if "kg" in value.casefold() or "[kg]" in key:
                    bw *= STANDARD_GRAVITY_M_PER_S2
                out["bw"] = bw
        elif "patient" in key or key in ("subject", "code"):
            out["patient"] = value.strip()
    return out


# -- checks shared by the readers ----------------------------------------------------


def _check_resultant(name: str, where: str, force: np.ndarray, res: np.ndarray,
                     lines: np.ndarray, unit: str) -> None:
    """|(Fx, Fy, Fz)| must equal the file's resultant: a column mix-up otherwise."""
    mag = np.linalg.norm(force, axis=1)
    scale = max(float(np.max(np.abs(res))), 1e-9)
    off = np.abs(mag - res) / scale
    worst = int(np.argmax(off))
    if off[worst] > RESULTANT_TOLERANCE:
        raise GaitError(f"{name}: {where}, {unit} {lines[worst]}: the resultant {res[worst]:g} "
                        f"differs from |(Fx, Fy, Fz)| = {mag[worst]:.4g}; the columns are not "
                        "OrthoLoad's Fx, Fy, Fz, Fres (check the file)")


def _check_force(name: str, force: np.ndarray, lines: np.ndarray, unit: str) -> None:
    over = np.flatnonzero(np.max(np.abs(force), axis=1) > MAX_ABS_FORCE_N)
    if over.size:
        raise GaitError(f"{name}: {unit} {lines[over[0]]}: a force beyond {MAX_ABS_FORCE_N:g} N; "
                        "check the unit")


# -- pairing with angles ---------------------------------------------------------------


def orthoload_load_cycle(path: str | os.PathLike) -> OrthoLoadCycle:
    """A one-cycle OrthoLoad file (.xlsx or .HIP) by suffix."""
    suffix = Path(path).suffix.casefold()
    if suffix == ".xlsx":
        return read_orthoload_xlsx(path)
    if suffix == ".hip":
        return read_orthoload_hip(path)
    raise GaitError(f"{path}: not a one-cycle OrthoLoad file (.xlsx or .HIP)")


def pair_with_angles(loads: OrthoLoadCycle, motion: GaitCycle, motion_label: str,
                     body_mass_kg: float | None = None) -> GaitCycle:
    """The load cycle with ``motion``'s angles, matched by phase.

    The cycle runs at the load's duration when the file gives one (the angles
    are stretched onto it), else at the motion's.  ``motion_label`` says where
    the angles come from; it is written into the cycle's source.
    """
    period = loads.period_s if loads.period_s is not None else motion.period_s
    n = max(1000, loads.phase.size, motion.time_s.size)
    phase = np.arange(n) / n
    # periodic cubic through the load samples (the 100 % row was dropped for the 0 % one)
    from scipy.interpolate import CubicSpline  # imported where used: ~0.5 s at start-up

    spline = CubicSpline(np.r_[loads.phase, 1.0], np.vstack([loads.force_N, loads.force_N[:1]]),
                         bc_type="periodic")
    force = spline(phase)
    ang = motion.evaluate(phase * motion.period_s)[0]
    mass = body_mass_kg if body_mass_kg is not None else loads.body_mass_kg
    if mass is None:
        mass = motion.body_mass_kg
    stretch = "" if abs(period - motion.period_s) < 1e-9 * period else (
        f" scaled from {motion.period_s:.4g} s to the load's {period:.4g} s")
    source = f"{loads.source}; angles: {motion_label}{stretch}"
    log.info("%s: angles from %s%s", loads.name, motion_label, stretch)
    return GaitCycle(phase * period, ang, orthoload_to_hipdyn(force), period, "femur",
                     f"{loads.name} + angles of {motion.name}", source, mass, grid_points=n)
