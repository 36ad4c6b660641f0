"""A generic hip load for a trial that records hip angles only.

Most public motion data (OpenSim IK results, OpenCap) hold joint angles and no hip
contact force.  ``--forces generic`` (``gait.forces = "generic"`` in a case) gives such a
trial a load that is **not measured**: the ISO 14242-1 load waveform (twin peaks at 12 %
and 50 % of the cycle, swing at a tenth of the peak; :func:`hipdyn.gait.iso14242.load_waveform`)
scaled so that its peak is :data:`PEAK_BODY_WEIGHTS` times the patient's body weight,
time-normalised to the trial's cycle (0 % of the load at the cycle's start, which is heel
strike for a window from heel strike to heel strike) and, as in the standard, fixed along
−y of the pelvis frame (the cup pushes the head inferiorly).

The peak: instrumented hip implants measure about 2.4–2.5 times body weight at the main
peak of level walking.  Bergmann et al. (2001, J Biomech 34:859) report 238 %BW for their
average patient walking at about 4 km/h; the per-patient average cycles of OrthoLoad's
Standardized Loads (Bergmann et al. 2016, PLoS ONE 11:e0155612) peak at 217–282 %BW in
walking, about 247 %BW on average over ten patients.  hipdyn rounds this to 2.5.

The load is a walking pattern: for another activity (a squat, stairs, sit-to-stand) its
timing and size are no estimate at all.  It is labelled as generic in the cycle's name
(and so in the run's summary) and source, and a warning says so.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import GaitCycle, body_weight_N
from hipdyn.gait.iso14242 import LOAD_PEAK_N, load_waveform

log = logging.getLogger("hipdyn")

#: the ``--forces`` value that asks for the generic load
GENERIC_FORCES = "generic"
#: peak of the generic load in body weights (module docstring)
PEAK_BODY_WEIGHTS = 2.5
#: marks the cycle's name and source (:func:`is_generic`)
GENERIC_LABEL = "GENERIC hip load"


def is_generic_forces(value) -> bool:
    """Whether a ``--forces`` / ``gait.forces`` value asks for the generic load.

    A case reader that pins relative paths (a sweep, a result's case.toml) may have
    turned the keyword into ``/some/folder/generic``; a name ``generic`` that is no
    existing file is taken as the keyword too.
    """
    if value is None or not str(value).strip():
        return False
    text = str(value).strip()
    if text.casefold() == GENERIC_FORCES:
        return True
    return Path(text).name.casefold() == GENERIC_FORCES and not Path(text).exists()


def is_generic(cycle: GaitCycle) -> bool:
    """Whether ``cycle`` carries the generic load of :func:`generic_load`."""
    return GENERIC_LABEL in cycle.source


def generic_body_weight_N(body_mass_kg: float | None) -> float:
    """The body weight [N] the generic load is scaled by; a GaitError without a mass."""
    if body_mass_kg is None:
        raise GaitError(f"--forces {GENERIC_FORCES}: the generic load is "
                        f"{PEAK_BODY_WEIGHTS:g} × body weight at its peak; give the patient's "
                        "mass with --body-mass KG (e.g. --body-mass 72.6; in a case file "
                        "[gait] body_mass_kg = 72.6)")
    return body_weight_N(body_mass_kg, f"--forces {GENERIC_FORCES}")


def generic_load(motion: GaitCycle, body_mass_kg: float | None) -> GaitCycle:
    """``motion``'s angles with the generic walking load (module docstring).

    Parameters
    ----------
    motion : GaitCycle
        The trial's cycle (its force is ignored).
    body_mass_kg : float
        Patient mass [kg]; the load's peak is :data:`PEAK_BODY_WEIGHTS` × its weight.

    Returns
    -------
    GaitCycle
        Same times, period and angles; force in the pelvis frame [N], shape (n, 3).

    Raises
    ------
    GaitError
        Without a body mass.
    """
    peak = PEAK_BODY_WEIGHTS * generic_body_weight_N(body_mass_kg)
    phase = (motion.time_s - motion.time_s[0]) / motion.period_s
    force = np.zeros((phase.size, 3))
    force[:, 1] = -load_waveform(phase) * (peak / LOAD_PEAK_N)
    what = (f"{GENERIC_LABEL}, not measured: the ISO 14242-1 walking waveform scaled to a "
            f"{PEAK_BODY_WEIGHTS:g} × body-weight peak ({peak:.0f} N at {body_mass_kg:g} kg), "
            "along −y of the pelvis frame, time-normalised to the cycle")
    log.warning("%s: the hip load is generic, not measured (%s × body weight, ISO 14242-1 "
                "shape; docs/gait_input.md): treat forces and wear as indicative only",
                motion.name, f"{PEAK_BODY_WEIGHTS:g}")
    return GaitCycle(motion.time_s.copy(), motion.angles_rad.copy(), force, motion.period_s,
                     "pelvis", f"{motion.name} + generic load ({PEAK_BODY_WEIGHTS:g} × BW)",
                     f"{motion.source}; {what}", body_mass_kg,
                     grid_points=motion.grid_points)


def generic_load_warning(cycle: GaitCycle) -> str | None:
    """The line a run prints when its gait carries the generic load, else None."""
    if not is_generic(cycle):
        return None
    return (f"gait '{cycle.name}': the hip load is generic ({PEAK_BODY_WEIGHTS:g} × body "
            "weight, ISO 14242-1 waveform), not measured for this trial; forces, pressures "
            "and wear are indicative only")
