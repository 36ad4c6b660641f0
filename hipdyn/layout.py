"""The named data model of the compiled layer: every kernel input, one type per concept.

The numba kernels of :mod:`hipdyn.dynamics`, :mod:`hipdyn.contact.kernel` and
:mod:`hipdyn.wear.archard` take their inputs as the named tuples and records
defined here, never as positional slots.  Field names carry their units.

=====================  =====================================================  ==================
concept                type                                                   made by
=====================  =====================================================  ==================
parameters             :data:`PARAMS` record, ``params[0].head_radius_m``     ``new_params()``
gait table             :class:`GaitTable` (spline coefficients and timing)    ``GaitTable(...)``
wear-depth grids       :class:`DepthGrids` (cup and head, lat–lon)            ``DepthGrids(...)``
contact memory         :data:`MEMORY` record                                  ``new_memory()``
accumulators           :data:`ACCUMULATORS` record (per cycle)                ``new_accumulators()``
wear surfaces          :class:`WearSurfaces` of two :class:`SurfaceNodes`     ``WornSurface``
elastic foundation     :class:`Foundation`, or ``None`` for Hertz contact     the contact model
worn-gap force table   :class:`WornTable`, or ``None`` (Hertz / foundation)   ``worn_table(...)``
scratch                :class:`Scratch` work arrays + :data:`CONTACT_STATE`   ``new_scratch()``
everything for a step  :class:`HeadContext`                                   ``Simulation``
=====================  =====================================================  ==================

A *record* here is a one-element numpy structured array: numba reads and
writes its fields by name at the cost of an array element, and the kernels'
writes reach the caller (also when a kernel is called from Python).  The
dtypes are aligned (``align=True``): a packed dtype puts floats after a bool
field at odd offsets, and numba then compiles slower unaligned access.

The kernel rule
---------------
1. A kernel unpacks its inputs once, at the top: ``p = params[0]``,
   ``r = scratch.rotation``, ``clearance = p.radial_clearance_m`` ...; below
   that line it uses locals only.  Never take a tuple field inside a call's
   argument list, and pass a sub-kernel only the fields it reads: both make
   numba count references of the whole tuple on every call (measured: +0.7 µs
   per right-hand side).
2. Variants by type, not by flag: an optional model is an argument that is
   ``None`` when absent (``foundation``, ``wear``), tested with
   ``if foundation is None:``.  numba compiles one version per type and drops
   the dead branch, so each variant runs at its own speed; no dummy arrays.
3. No slot integers outside this module; a new quantity is a new named field.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

#: points of the rim law along the edge (``rim_law_*`` of PARAMS)
RIM_LAW_POINTS = 8

# ---- parameters: one record, SI units in the names -------------------------------------

#: dtype of the kernel parameter record (built from a Case by hipdyn.simulate.kernel_params)
PARAMS = np.dtype([
    ("mass_kg", "f8"),
    ("com_x_m", "f8"), ("com_y_m", "f8"), ("com_z_m", "f8"),       # femur frame
    ("gravity_x_m_per_s2", "f8"), ("gravity_y_m_per_s2", "f8"), ("gravity_z_m_per_s2", "f8"),
    ("head_radius_m", "f8"),
    ("radial_clearance_m", "f8"),
    ("hertz_stiffness_N_per_m1_5", "f8"),
    ("damping_chi", "f8"),                       # hysteresis factor χ of the damping law
    ("impact_velocity_floor_m_per_s", "f8"),
    ("normal_damping_scale_sqrt_kg", "f8"),      # 2ζ√m of the viscous damping law (0: none)
    ("tangential_damping_scale_sqrt_kg", "f8"),  # 2ζ_t√m of the tangential damping (0: none)
    ("friction_code", "i8"),                     # FrictionLaw.code
    ("static_coefficient", "f8"),
    ("kinetic_coefficient", "f8"),
    ("stribeck_velocity_m_per_s", "f8"),
    ("stribeck_exponent", "f8"),
    ("regularisation_velocity_m_per_s", "f8"),
    ("stick_elastic", "?"),                      # the elastic stick (hipdyn.contact.stick)
    ("tangential_stiffness_ratio", "f8"),        # its κ = k_t / k_n
    ("ambrosio_v0_m_per_s", "f8"),
    ("ambrosio_v1_m_per_s", "f8"),
    ("threlfall_v0_m_per_s", "f8"),
    ("film_lambda_coefficient", "f8"),           # friction "lubricated": λ = A u^0.65 F^-0.21
    ("boundary_lambda", "f8"),
    ("full_film_lambda", "f8"),
    ("boundary_coefficient", "f8"),              # µ_b
    ("full_film_coefficient", "f8"),             # µ_f
    ("effective_modulus_Pa", "f8"),              # Hertz E*
    ("effective_radius_m", "f8"),                # Hertz R*
    ("worn", "?"),                               # the depth grids are not all zero
    ("wear_on", "?"),                            # accumulate Archard depth this cycle
    ("head_wear_factor_m2_per_N", "f8"),        # each surface's Archard factor
    ("cup_wear_factor_m2_per_N", "f8"),
    ("pressure_code", "i8"),                     # WearPressure.code (Hertz-shaped patch)
    ("max_penetration_m", "f8"),                 # the observer stops beyond it
    # the cup rim (hipdyn.contact.rim.CupRim.as_tuple) and its force law F = K δ^m
    ("rim_axis_x", "f8"), ("rim_axis_y", "f8"), ("rim_axis_z", "f8"),
    ("cup_radius_m", "f8"),
    ("rim_cos_half_angle", "f8"), ("rim_sin_half_angle", "f8"),
    ("rim_edge_radius_m", "f8"),
    ("rim_stiffness_N_per_m_pow", "f8"),         # K of the rim law [N/m^m]
    ("rim_exponent", "f8"),                      # m of the rim law
    # the rim law along the edge, F = K(γ) δ^m(γ) at the contact's edge angle γ past the
    # tangent point (hipdyn.contact.rim_law): points in use (0: the constant K, m above),
    # log γ [rad], log K and m at each
    ("rim_law_points", "i8"),
    ("rim_law_log_gamma", "f8", (RIM_LAW_POINTS,)),
    ("rim_law_log_stiffness", "f8", (RIM_LAW_POINTS,)),
    ("rim_law_exponents", "f8", (RIM_LAW_POINTS,)),
    ("rim_blend_cos", "f8"),                     # cos(θ_b − α): the sphere-to-edge blend starts
    ("rim_blend_width_rad", "f8"),               # α: the blend band inside the cone [rad]
    ("rim_patch_radius_m", "f8"),                # radius of the wear kernel's rim patch
    ("rim_pressure_Pa_per_N_cbrt", "f8"),        # band peak pressure p0 = C F^(1/3) (stand-in)
    ("rim_band_radius_m_per_N_cbrt", "f8"),      # band equivalent radius √(ab) = C F^(1/3)
    # the swing-phase lateral spring (hipdyn.microseparation)
    ("microseparation_on", "?"),
    ("microseparation_displacement_m", "f8"),
    ("microseparation_stiffness_N_per_m", "f8"),
    ("microseparation_mismatch_m", "f8"),
    ("microseparation_stop_stiffness_N_per_m", "f8"),
    ("microseparation_stop_damping_N_s_per_m", "f8"),
    ("microseparation_phase_start", "f8"),
    ("microseparation_window_length", "f8"),
    ("microseparation_ramp_fraction", "f8"),
    ("period_s", "f8"),                          # the gait period, for the spring's phase
    ("overload_force_N", "f8"),                  # the observer times the force above it (0: off)
], align=True)


def new_params() -> np.ndarray:
    """A zeroed parameter record, shape (1,)."""
    return np.zeros(1, dtype=PARAMS)


#: Gait spline table: ``coef`` (n_grid, 6, 4) cubic coefficients of the three joint
#: angles [rad] and three hip-force components [N] (see GaitCycle.spline_table),
#: ``period_s``, ``step_s`` (grid spacing) and whether the force is given in the
#: femur frame (else the pelvis frame).
GaitTable = namedtuple("GaitTable", ["coef", "period_s", "step_s", "force_in_femur_frame"])

#: Wear depth [m] on latitude–longitude grids (n_lat+1, n_lon+1) for
#: hipdyn.contact.lookup.depth_lookup: the cup's in the pelvis frame, the head's in
#: the femur frame.  All zeros for unworn surfaces.
DepthGrids = namedtuple("DepthGrids", ["cup_m", "head_m"])

# ---- contact memory and per-cycle accumulators -----------------------------------------

#: contact-event memory kept by the observer between steps
MEMORY = np.dtype([
    ("impact_velocity_m_per_s", "f8"),   # |δ̇| where δ crossed zero, for the damping
    ("in_contact", "?"),
    ("slip_speed_prev_m_per_s", "f8"),   # at the previous accepted step (trapezoid rule)
    ("normal_force_prev_N", "f8"),
    ("on_rim", "?"),                     # in contact with the rim edge at the last step
    # the elastic stick's spring (hipdyn.contact.stick): the head's material point (femur
    # frame, from the head centre) and the cup's (pelvis frame, from the cup centre)
    ("anchored", "?"),
    ("anchor_head_x_m", "f8"), ("anchor_head_y_m", "f8"), ("anchor_head_z_m", "f8"),
    ("anchor_cup_x_m", "f8"), ("anchor_cup_y_m", "f8"), ("anchor_cup_z_m", "f8"),
    # the pendulum stiffness per unit force of the worn-gap table at the last step [1/m]
    # (hipdyn.contact.table_law.pendulum_curvature; 0: the sphere's 1/|e|)
    ("pendulum_curvature_per_m", "f8"),
    ("pendulum_time_s", "f8"),           # when it was measured
], align=True)

#: per-cycle accumulators (reset at the start of each cycle)
ACCUMULATORS = np.dtype([
    ("sliding_distance_m", "f8"),
    ("peak_normal_force_N", "f8"),
    ("max_penetration_m", "f8"),
    ("contact_events", "i8"),
    ("contact_impulse_Ns", "f8"),
    ("contact_time_s", "f8"),
    ("max_slip_speed_m_per_s", "f8"),
    ("peak_friction_force_N", "f8"),
    ("rim_contact_time_s", "f8"),        # time in contact with the rim edge
    ("peak_rim_force_N", "f8"),
    ("max_separation_m", "f8"),
    ("rim_contact_events", "i8"),        # entries onto the edge (from the sphere or free flight)
    ("overload_time_s", "f8"),           # time with the contact force above overload_force_N
], align=True)


def new_memory() -> np.ndarray:
    """Zeroed contact memory, shape (1,)."""
    return np.zeros(1, dtype=MEMORY)


def new_accumulators() -> np.ndarray:
    """Zeroed accumulators, shape (1,)."""
    return np.zeros(1, dtype=ACCUMULATORS)


# ---- surfaces ----------------------------------------------------------------------------

#: One surface's nodes for the wear kernel (head in the femur frame, cup in the
#: pelvis frame): ``directions`` (n, 3) unit vectors, ``depth_increment_m`` (n,)
#: Archard depth accumulated this cycle, ``areas_m2`` (n,), and the coarse cells
#: that find the patch (hipdyn.cells): ``cell_centres`` (c, 3), ``cell_cos`` /
#: ``cell_sin`` (c,) of each cell's angular radius, ``cell_start`` (c + 1,) int64
#: offsets into ``cell_members`` (n,) int64 node indices, and ``candidates`` (n,)
#: int64, the work array cells.cap_candidates fills.
SurfaceNodes = namedtuple("SurfaceNodes", [
    "directions", "depth_increment_m", "areas_m2", "cell_centres", "cell_cos", "cell_sin",
    "cell_start", "cell_members", "candidates"])

#: Both surfaces that receive wear; ``None`` in place of it when wear is not collected.
WearSurfaces = namedtuple("WearSurfaces", ["head", "cup"])

#: Elastic-foundation contact data: the cup nodes (``cup``, SurfaceNodes), their
#: current wear depth ``cup_depth_m`` (n,), the head nodes' ``head_depth_m``
#: (m,) (the wear kernel's overlaps) and the liner modulus ``modulus_Pa_per_m``.
Foundation = namedtuple("Foundation", ["cup", "cup_depth_m", "head_depth_m",
                                       "modulus_Pa_per_m"])

#: The force table calibrated on the worn-gap solver (hipdyn.wear.calibrated):
#: ``phase_s`` (m,) table phases in the cycle [s], ``rows`` (m, row_length) per phase
#: the calibration direction and tangents, the map's half range, the force–approach
#: curve and the reach and approach-scale maps (layout: hipdyn.contact.table_law),
#: ``levels`` (int) points of each curve, ``cells`` (int) map nodes per side,
#: ``period_s`` the cycle.  ``None`` for the other normal-contact models.
WornTable = namedtuple("WornTable", ["phase_s", "rows", "levels", "cells", "period_s"])

# ---- scratch -------------------------------------------------------------------------

#: scalars the contact kernel leaves for the RHS, the observer and the wear kernel
CONTACT_STATE = np.dtype([
    ("penetration_m", "f8"),              # δ
    ("penetration_rate_m_per_s", "f8"),   # δ̇
    ("normal_force_N", "f8"),
    ("slip_speed_m_per_s", "f8"),
    ("centre_offset_m", "f8"),            # |e|
    ("effective_clearance_m", "f8"),
    ("friction_coefficient", "f8"),
    ("rim_status", "i8"),                 # hipdyn.contact.rim: ON_SPHERE, ON_EDGE, BEYOND_EDGE
    ("rim_force_N", "f8"),                # the normal force when on the edge, else 0
    ("separation_m", "f8"),               # |e| − c: beyond the concentric clearance (the
                                          # spring's s; reported less δ: reduced.py)
    ("spring_force_N", "f8"),             # the microseparation spring's lateral force
    # on the rim edge: the unit direction p/|p| of the contact point on the cup (written and
    # read only there; a record field, not a Scratch array: a longer Scratch tuple costs
    # reference counting on every call that takes it)
    ("cup_direction_x", "f8"), ("cup_direction_y", "f8"), ("cup_direction_z", "f8"),
    # the elastic stick: k_t [N/m] and the friction cap µ F_N [N] at this state
    ("tangential_stiffness_N_per_m", "f8"),
    ("friction_limit_N", "f8"),
], align=True)

#: Work arrays (no allocation in the hot loop).  Pelvis frame: femur ``rotation``
#: (3, 3), ``omega_rad_per_s``, ``alpha_rad_per_s2``, ``hip_force_N``, contact
#: ``normal`` (unit, from the head centre towards the contact point: cup → head on
#: the sphere), ``slip_velocity_m_per_s``, ``friction_force_N``,
#: ``foundation_force_N`` (3,) each; the gait channels ``gait_values`` /
#: ``gait_rates`` / ``gait_accels`` (6,) (rad or N, per s, per s²); ``state``, a
#: CONTACT_STATE record.
Scratch = namedtuple("Scratch", [
    "rotation", "omega_rad_per_s", "alpha_rad_per_s2", "hip_force_N", "normal",
    "slip_velocity_m_per_s", "friction_force_N", "foundation_force_N", "gait_values",
    "gait_rates", "gait_accels", "state"])


def new_scratch() -> Scratch:
    """Zeroed work arrays."""
    v3 = [np.zeros(3) for _ in range(7)]
    return Scratch(np.zeros((3, 3)), *v3, np.zeros(6), np.zeros(6), np.zeros(6),
                   np.zeros(1, dtype=CONTACT_STATE))


#: Everything one integration of the head problem reads and writes: ``params``,
#: ``gait`` (GaitTable), ``depths`` (DepthGrids), ``memory``, ``accumulators``,
#: ``rows`` (n_out, N_COLUMNS) time series, ``wear`` (WearSurfaces or None),
#: ``scratch``, ``foundation`` (Foundation, or None for Hertz contact) and ``table``
#: (WornTable: the worn-gap law replaces Hertz / the foundation; or None).
HeadContext = namedtuple("HeadContext", [
    "params", "gait", "depths", "memory", "accumulators", "rows", "wear", "scratch",
    "foundation", "table"])

# ---- output --------------------------------------------------------------------------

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
    "separation_mm", "rim_contact", "rim_force_N", "spring_force_N",
)
N_COLUMNS = len(TIMESERIES_COLUMNS)
#: where write_row puts each group of columns (the row is written by name ranges)
COL_TIME, COL_FORCE, COL_FRICTION, COL_PENETRATION, COL_SLIP = 0, 1, 2, 3, 4
COL_CENTRE, COL_VELOCITY, COL_LOAD, COL_DIR_CUP, COL_DIR_HEAD = 5, 8, 11, 14, 17
COL_QUAT, COL_MOMENT, COL_PRESSURE, COL_RADIUS = 20, 24, 27, 28
COL_SEPARATION, COL_RIM, COL_RIM_FORCE, COL_SPRING = 29, 30, 31, 32

#: status returned by the observer when the penetration exceeds its bound
OBS_PENETRATION = 1
#: status returned by the observer when the head has left over the rim (BEYOND_EDGE)
OBS_DISLOCATION = 2
