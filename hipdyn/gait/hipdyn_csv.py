"""The hipdyn gait CSV schema: one cycle per file, read as a :class:`GaitCycle`.

The schema (docs/gait_input.md)::

    # force_frame: pelvis            required: frame of Fx, Fy, Fz (pelvis or femur)
    # period_s: 1.0                  optional: cycle duration [s]
    # body_mass_kg: 72.6             optional (required for forces in %BW or BW)
    # name: ISO 14242-1 walking      optional label
    # source: where the numbers come from
    time [s],flexion [deg],adduction [deg],rotation [deg],Fx [N],Fy [N],Fz [N]
    0.000,25.0,-0.0,2.0,0.0,-300.0,0.0
    ...

One cycle per file.  Time runs from the first row (its value is the cycle's
origin) to before ``period_s``; a last row at exactly one period after the
first, repeating the first row, is accepted as the closing row and dropped (one off
by up to a tenth of a channel's range is dropped with a warning, as a 101-point export of a
recorded cycle ends).
Without ``# period_s`` the period is that closing row's time, or else the last
time plus the median step.  Instead of ``time [s|ms]`` a ``cycle [%]`` column
(0–100, needs ``period_s``) may give the phase.  Angles are hipdyn's flexion,
adduction, internal rotation (intrinsic Z–X′–Y″); the force acts on the
femoral head.  Column order is free, names are case-insensitive, other
columns are ignored.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import FORCE_FRAMES, GaitCycle
from hipdyn.gait.cycle_table import cycle_from_table
from hipdyn.gait.readers import (
    angles_from_table,
    forces_from_table,
    read_csv_table,
    resolve_body_mass,
)

log = logging.getLogger("hipdyn")


def read_hipdyn_csv(path: str | os.PathLike, *, period_s: float | None = None,
                    body_mass_kg: float | None = None) -> GaitCycle:
    """Read one gait cycle in the hipdyn CSV schema (module docstring).

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    period_s : float, optional
        Run the cycle at this duration [s] (time axis stretched); default: the
        file's own period.
    body_mass_kg : float, optional
        Patient mass [kg]; overrides ``# body_mass_kg`` (needed for %BW forces).

    Returns
    -------
    GaitCycle
    """
    table = read_csv_table(path)
    frame_meta = table.meta.get("force_frame")
    if frame_meta is None:
        found = ", ".join(f"'{k}'" for k in table.meta) or "none"
        if angles_from_table(table, required=False) is None:
            # no frame and no angles: the OrthoLoad-style load, whose Fx, Fy, Fz are
            # OrthoLoad's implant axes; stating a frame would read them as hipdyn's
            raise GaitError(f"{table.path}: no angle columns and no '# force_frame:' line: "
                            "this looks like an OrthoLoad-style load (Fx, Fy, Fz on "
                            f"OrthoLoad's implant axes); give it as --forces {table.path} "
                            "(with --angles CYCLE, or its zero angles), not as --gait")
        raise GaitError(f"{table.path}: no '# force_frame:' line (metadata keys found: {found});"
                        f" add '# force_frame: pelvis' or '# force_frame: femur' above the "
                        "header to state the frame of Fx, Fy, Fz")
    frame = frame_meta[0].casefold()
    if frame not in FORCE_FRAMES:
        raise GaitError(f"{table.path}: line {frame_meta[1]}: force frame '{frame_meta[0]}' "
                        f"unknown; expected one of {', '.join(FORCE_FRAMES)}")
    mass = resolve_body_mass(table, body_mass_kg)
    angles = angles_from_table(table)
    force = forces_from_table(table, mass, f"hip contact force on the head, {frame} frame")
    cycle = cycle_from_table(table, angles, force, frame, table.meta_float("period_s"), mass,
                             Path(table.path).stem)
    if period_s is not None and abs(period_s - cycle.period_s) > 1e-9 * cycle.period_s:
        log.info("%s: cycle of %g s run at %g s", table.path, cycle.period_s, period_s)
        cycle = cycle.with_period(period_s)
    return cycle
