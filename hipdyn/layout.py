"""Memory layout shared by the compiled kernels (parameters, memory, scratch).

numba kernels take flat float arrays; these integer constants name their slots.
:func:`hipdyn.simulate.build_context` fills them from a :class:`~hipdyn.params.Case`.
"""

from __future__ import annotations

import numpy as np

# ---- parameter vector layout ----------------------------------------------------------
P_MASS, P_COM, P_GRAV = 0, 1, 4
P_RHEAD, P_CLEAR, P_K, P_CHI, P_VFLOOR = 7, 8, 9, 10, 11
P_FRIC, P_MUS, P_MUK, P_VS, P_PEXP, P_VEPS, P_AV0, P_AV1, P_TV0 = 12, 13, 14, 15, 16, 17, 18, 19, 20
P_PERIOD, P_DTGRID, P_FFRAME, P_ESTAR, P_RSTAR, P_WORN = 21, 22, 23, 24, 25, 26
P_WEAR_ON, P_WEAR_K, P_PRESSURE_MODE, P_MAX_PEN = 27, 28, 29, 30
#: normal contact model (0 Hertz, 1 elastic foundation) and the foundation modulus [Pa/m]
P_MODEL, P_KEF = 31, 32
P_SIZE = 34

MODEL_HERTZ, MODEL_FOUNDATION = 0, 1
#: pressure mode of the wear kernel for the elastic foundation (pressure from the overlap)
PRESSURE_FOUNDATION = 3

# ---- contact memory -------------------------------------------------------------------
M_VIMPACT, M_INCONTACT, M_SLIP_PREV, M_FN_PREV = 0, 1, 2, 3
M_SIZE = 8

# ---- per-cycle accumulators -----------------------------------------------------------
A_SLIDE, A_PEAK_FN, A_MAX_PEN, A_EVENTS, A_IMPULSE, A_TIME, A_MAX_SLIP, A_PEAK_FT = range(8)
A_SIZE = 8

#: time-series columns (units in the names), in the order of ``rows``
TIMESERIES_COLUMNS = (
    "time_s", "contact_force_N", "friction_force_N", "penetration_um", "slip_speed_mm_s",
    "head_centre_x_um", "head_centre_y_um", "head_centre_z_um",
    "head_velocity_x_mm_s", "head_velocity_y_mm_s", "head_velocity_z_mm_s",
    "load_x_N", "load_y_N", "load_z_N",
    "contact_dir_cup_x", "contact_dir_cup_y", "contact_dir_cup_z",
    "contact_dir_head_x", "contact_dir_head_y", "contact_dir_head_z",
    "femur_quat_w", "femur_quat_x", "femur_quat_y", "femur_quat_z",
    "friction_moment_x_Nm", "friction_moment_y_Nm", "friction_moment_z_Nm",
    "contact_pressure_MPa", "contact_radius_mm",
)
N_COLUMNS = len(TIMESERIES_COLUMNS)

#: status returned by the observer when the penetration exceeds its bound
OBS_PENETRATION = 1


def new_scratch():
    """Work arrays: R, ω, α, F_hip, n, v_T, F_T, scalars."""
    return (np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
            np.zeros(3), np.zeros(3), np.zeros(32))


# scalar slots in scratch[7]; slots 8-25 hold the gait channels and derivatives
S_DELTA, S_DELTA_DOT, S_FN, S_SLIP, S_NORM_E, S_CEFF, S_MU = 0, 1, 2, 3, 4, 5, 6


