"""OrthoLoad hip contact forces: the implant frame and an OrthoLoad-style CSV.

OrthoLoad (Bergmann et al. 2001, 2016) reports the contact force acting **on
the femoral head** in a femur-fixed frame with its origin at the head centre:
x′ lateral, y′ anterior, z′ superior along the femur axis (−z′ distal), in %BW.
Left implants are reported mirrored to the right side.  hipdyn's femur frame
is x anterior, y superior, z lateral, so

    hipdyn (x, y, z) = OrthoLoad (y′, z′, x′),

a cyclic permutation (a proper rotation, lengths preserved).  Because the axes
are named anatomically (lateral, anterior, superior), the mapping is the same
for either side.

OrthoLoad-style CSV (docs/gait_input.md)::

    # body_weight_N: 767            or '# body_mass_kg: 78.2' (needed for %BW)
    # period_s: 1.1                 needed with a 'cycle [%]' column
    cycle [%],Fx [%BW],Fy [%BW],Fz [%BW]
    0,10.2,-3.1,-25.0
    ...

Time as ``time [s|ms]`` or ``cycle [%]``; forces in ``[%BW]``, ``[BW]``,
``[N]`` or ``[kN]``; optional hipdyn angle columns (``flexion [deg]`` ...).
OrthoLoad measures no angles: without angle columns the angles come from a
given cycle (phase-matched) or are zero.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.gait.cycle_table import cycle_from_table
from hipdyn.gait.readers import (
    angles_from_table,
    forces_from_table,
    read_csv_table,
    resolve_body_mass,
)

log = logging.getLogger("hipdyn")

#: hipdyn axis k takes OrthoLoad axis ORTHOLOAD_TO_HIPDYN[k]: (y′, z′, x′)
ORTHOLOAD_TO_HIPDYN = (1, 2, 0)


def orthoload_to_hipdyn(vectors) -> np.ndarray:
    """OrthoLoad implant-frame vectors (x′ lateral, y′ anterior, z′ superior) → hipdyn femur frame.

    Parameters
    ----------
    vectors : array_like, shape (..., 3)
        (F′x, F′y, F′z) in any unit.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        (x anterior, y superior, z lateral) = (F′y, F′z, F′x), same unit.
    """
    v = np.asarray(vectors, dtype=float)
    if v.shape[-1:] != (3,):
        raise GaitError(f"OrthoLoad vectors need 3 components (x′, y′, z′), got shape {v.shape}")
    return v[..., list(ORTHOLOAD_TO_HIPDYN)]


def hipdyn_to_orthoload(vectors) -> np.ndarray:
    """Inverse of :func:`orthoload_to_hipdyn`: hipdyn femur frame → (x′, y′, z′); same shapes."""
    v = np.asarray(vectors, dtype=float)
    if v.shape[-1:] != (3,):
        raise GaitError(f"hipdyn vectors need 3 components (x, y, z), got shape {v.shape}")
    return v[..., list(np.argsort(ORTHOLOAD_TO_HIPDYN))]


def read_orthoload_csv(path: str | os.PathLike, *, body_mass_kg: float | None = None,
                       angles: GaitCycle | None = None,
                       period_s: float | None = None) -> GaitCycle:
    """Read an OrthoLoad-style CSV (module docstring) as a hipdyn cycle.

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    body_mass_kg : float, optional
        Patient mass [kg]; overrides ``# body_mass_kg`` / ``# body_weight_N``.
    angles : GaitCycle, optional
        Motion to pair with the forces when the file has no angle columns; the
        forces are stretched onto its period (phase-matched) and the result
        runs at ``angles.period_s``.
    period_s : float, optional
        Cycle duration [s] when the file has no ``# period_s`` (needed with
        ``cycle [%]``).

    Returns
    -------
    GaitCycle
        Force in the femur frame [N], hipdyn axes.
    """
    table = read_csv_table(path, "OrthoLoad CSV")
    frame = table.meta.get("force_frame")
    if frame is not None:
        # a hipdyn gait CSV: hipdyn axes and its own angles; read as OrthoLoad, its axes
        # would be permuted and the angles given dropped
        raise GaitError(f"{table.path}: line {frame[1]}: '# force_frame: {frame[0]}' makes this "
                        "a hipdyn gait CSV (hipdyn axes, its own angles), not an OrthoLoad-style "
                        f"load; run it as --gait {table.path} (without --angles/--forces), or "
                        "give --forces an OpenSim JointReaction .sto or an OrthoLoad file")
    mass = resolve_body_mass(table, body_mass_kg)
    own_angles = angles_from_table(table, required=False)
    force = orthoload_to_hipdyn(
        forces_from_table(table, mass, "OrthoLoad force on the head, implant frame x′ lateral, "
                                       "y′ anterior, z′ superior"))
    period = table.meta_float("period_s") or period_s
    if period is None and table.find("cycle") is not None and angles is not None:
        period = angles.period_s
    zero = np.zeros_like(force)
    cycle = cycle_from_table(table, zero if own_angles is None else own_angles, force, "femur",
                             period, mass, Path(table.path).stem)
    if own_angles is not None:
        if angles is not None:
            log.warning("%s: the file has its own angle columns; the angles given are not "
                        "used", table.path)
        return cycle
    if angles is None:
        log.warning("%s: no angle columns and no motion given: angles are zero, so the "
                    "femur frame stays the pelvis frame", table.path)
        return cycle
    return _pair(cycle, angles)


def _pair(forces: GaitCycle, motion: GaitCycle) -> GaitCycle:
    """``motion``'s angles with ``forces``' femur-frame force, matched by phase."""
    n = max(forces.time_s.size, motion.time_s.size)
    phase = np.arange(n) / n
    force = forces.evaluate(phase * forces.period_s)[3]
    ang = motion.evaluate(phase * motion.period_s)[0]
    if abs(forces.period_s - motion.period_s) > 1e-6 * motion.period_s:
        log.info("%s: force cycle of %g s stretched onto the motion's %g s", forces.name,
                 forces.period_s, motion.period_s)
    return GaitCycle(phase * motion.period_s, ang, force, motion.period_s, "femur",
                     f"{motion.name} + {forces.name}", f"{motion.source}; {forces.source}",
                     forces.body_mass_kg if forces.body_mass_kg is not None
                     else motion.body_mass_kg, grid_points=max(motion.grid_points, n))
