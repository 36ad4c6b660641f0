"""Writing the hipdyn gait CSV (docs/gait_input.md), and the gait package's atomic writers."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hipdyn.atomic import atomic_target as _atomic_target
from hipdyn.atomic import write_text_atomic as _write_text_atomic
from hipdyn.errors import GaitError
from hipdyn.gait.cycle import ANGLE_NAMES, GaitCycle, newton_to_percent_bw
from hipdyn.gait.readers import ANGLE_UNITS, FORCE_UNITS

__all__ = ["atomic_target", "gait_csv_text", "write_hipdyn_csv", "write_text_atomic"]


def gait_csv_text(cycle: GaitCycle, *, angle_unit: str = "deg", force_unit: str = "N",
                  comment: str = "", exact: bool = False, where: str = "gait CSV") -> str:
    """``cycle``'s samples as hipdyn gait CSV text.

    Parameters
    ----------
    cycle : GaitCycle
    angle_unit : {"deg", "rad"}
    force_unit : {"N", "kN", "%BW"}
        "%BW" needs ``cycle.body_mass_kg``.
    comment : str
        Free text written as ``#`` lines at the top (one per line of text).
    exact : bool
        Every number as Python's shortest round-trip repr (17 significant digits at most),
        so that reading the file back gives the same floats bit for bit (a result
        directory's copy of its gait); otherwise 10 significant digits.
    where : str
        Named in errors (the target file).
    """
    if angle_unit not in ANGLE_UNITS:
        raise GaitError(f"angle unit '{angle_unit}' unknown; use one of {list(ANGLE_UNITS)}")
    if force_unit == "%BW":
        if cycle.body_mass_kg is None:
            raise GaitError(f"{where}: forces in %BW need the body mass; set it first "
                            "(cycle.with_body_mass(kg)) or write them in N")
        force = newton_to_percent_bw(cycle.force_N, cycle.body_mass_kg)
    elif force_unit in ("N", "kN"):
        force = cycle.force_N / FORCE_UNITS[force_unit.casefold()]
    else:
        raise GaitError(f"force unit '{force_unit}' unknown; use N, kN or %BW")
    angles = cycle.angles_rad / ANGLE_UNITS[angle_unit]
    number = (lambda v: repr(float(v))) if exact else (lambda v: f"{v:.10g}")
    meta = (lambda v: repr(float(v))) if exact else (lambda v: f"{v:.12g}")

    def one_line(text: str) -> str:
        return " ".join(str(text).split())

    head = [f"# {one_line(c)}" for c in comment.splitlines()]
    head.append("# hipdyn gait cycle, CSV schema in docs/gait_input.md")
    head += [f"# name: {one_line(cycle.name)}", f"# source: {one_line(cycle.source)}",
             f"# force_frame: {cycle.force_frame}", f"# period_s: {meta(cycle.period_s)}"]
    if cycle.body_mass_kg is not None:
        head.append(f"# body_mass_kg: {meta(cycle.body_mass_kg)}")
    head.append(",".join(["time [s]", *(f"{a} [{angle_unit}]" for a in ANGLE_NAMES),
                          *(f"{c} [{force_unit}]" for c in ("Fx", "Fy", "Fz"))]))
    rows = np.column_stack([cycle.time_s, angles, force])
    body = [",".join(number(v) for v in row) for row in rows]
    return "\n".join(head + body) + "\n"


def write_hipdyn_csv(cycle: GaitCycle, path: str | os.PathLike, *, angle_unit: str = "deg",
                     force_unit: str = "N", comment: str = "") -> Path:
    """Write ``cycle``'s samples in the hipdyn CSV schema, atomically.

    Parameters
    ----------
    cycle : GaitCycle
    path : str or path-like
        Target file (written to a temporary file in the same folder, then renamed).
    angle_unit, force_unit, comment
        As for :func:`gait_csv_text`.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    return write_text_atomic(path, gait_csv_text(cycle, angle_unit=angle_unit,
                                                 force_unit=force_unit, comment=comment,
                                                 where=str(path)))


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically; a folder that cannot be written is a GaitError."""
    return _write_text_atomic(path, text, GaitError)


def atomic_target(path: str | os.PathLike):
    """:func:`hipdyn.atomic.atomic_target` reporting failures as GaitError."""
    return _atomic_target(path, GaitError)
