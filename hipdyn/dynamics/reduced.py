"""Equations of motion of the head centre: the compiled reduced path.

With all three rotations prescribed, the KKT system of :mod:`hipdyn.model` is
exactly equivalent to three translational ODEs for the head centre ``e``
(pelvis frame)::

    m ë = F_contact + F_friction − F_hip(t) + m g − m (α × r_c + ω × (ω × r_c))

with ``r_c = R(t) c`` the centre-of-mass offset and R, ω, α known from the
gait.  The friction force acts at the contact point, not at the head centre,
but its moment is carried by the driving constraints (λ), so it enters the
translation as a plain force.  State ``y = [e (m), ė (m/s)]``.  With
``[microseparation]`` the swing-phase spring adds ``F_s(t, s) ẑ`` (lateral, pelvis
frame; :mod:`hipdyn.microseparation`).

Everything here is numba-compiled and takes a :class:`hipdyn.layout.HeadContext`
(see the kernel rule there): one RHS evaluation costs well under a microsecond,
so an ISO cycle (~10⁵–10⁶ evaluations) runs in a fraction of a second.  The
kernels are also callable from Python; the KKT reference path and the tests use
them.  :mod:`hipdyn.dynamics.stepper` compiles the RKF45 loop around them.
"""

from __future__ import annotations

import math

import numba

from hipdyn.contact.kernel import contact
from hipdyn.contact.rim import BEYOND_EDGE, ON_EDGE, ON_SPHERE, rim_contact
from hipdyn.contact.stick import update_anchors
from hipdyn.contact.table_law import pendulum_curvature
from hipdyn.dynamics.kinematics import prescribed_motion, quat_from_matrix
from hipdyn.layout import (
    COL_CENTRE,
    COL_DIR_CUP,
    COL_DIR_HEAD,
    COL_FORCE,
    COL_FRICTION,
    COL_LOAD,
    COL_MOMENT,
    COL_PENETRATION,
    COL_PRESSURE,
    COL_QUAT,
    COL_RADIUS,
    COL_RIM,
    COL_RIM_FORCE,
    COL_SEPARATION,
    COL_SLIP,
    COL_SPRING,
    COL_TIME,
    COL_VELOCITY,
    OBS_DISLOCATION,
    OBS_PENETRATION,
)
from hipdyn.microseparation_spring import lateral_spring
from hipdyn.units import M_PER_S_TO_MM_PER_S, M_TO_MM, M_TO_UM, PA_TO_MPA
from hipdyn.wear.archard import archard_step


@numba.njit(cache=True)
def head_rhs(t, y, ctx, dydt):
    """Reduced-path right-hand side ``dy/dt`` for ``y = [e, ė]``, every contact model."""
    params, gait, depths, memory = ctx.params, ctx.gait, ctx.depths, ctx.memory
    scratch, foundation, table = ctx.scratch, ctx.foundation, ctx.table
    p = params[0]
    m, cmx, cmy, cmz = p.mass_kg, p.com_x_m, p.com_y_m, p.com_z_m
    gx, gy, gz = p.gravity_x_m_per_s2, p.gravity_y_m_per_s2, p.gravity_z_m_per_s2
    r, om, al = scratch.rotation, scratch.omega_rad_per_s, scratch.alpha_rad_per_s2
    fhip, nrm, ft = scratch.hip_force_N, scratch.normal, scratch.friction_force_N
    st = scratch.state[0]
    ms_on = p.microseparation_on

    prescribed_motion(t, gait, scratch)
    contact(t, y, params, depths, memory, scratch, foundation, table)
    fs = 0.0
    if ms_on:
        ne = st.centre_offset_m
        rate = (y[0] * y[3] + y[1] * y[4] + y[2] * y[5]) / ne if ne > 0.0 else 0.0
        fs = lateral_spring(t, st.separation_m, rate, p.period_s,
                            p.microseparation_phase_start, p.microseparation_window_length,
                            p.microseparation_ramp_fraction, p.microseparation_displacement_m,
                            p.microseparation_stiffness_N_per_m, p.microseparation_mismatch_m,
                            p.microseparation_stop_stiffness_N_per_m,
                            p.microseparation_stop_damping_N_s_per_m)
        st.spring_force_N = fs
    # centre-of-mass offset in the pelvis frame
    cx = r[0, 0] * cmx + r[0, 1] * cmy + r[0, 2] * cmz
    cy = r[1, 0] * cmx + r[1, 1] * cmy + r[1, 2] * cmz
    cz = r[2, 0] * cmx + r[2, 1] * cmy + r[2, 2] * cmz
    # ω × r_c, then ω × (ω × r_c) + α × r_c
    wx, wy, wz = om[1] * cz - om[2] * cy, om[2] * cx - om[0] * cz, om[0] * cy - om[1] * cx
    ix = al[1] * cz - al[2] * cy + om[1] * wz - om[2] * wy
    iy = al[2] * cx - al[0] * cz + om[2] * wx - om[0] * wz
    iz = al[0] * cy - al[1] * cx + om[0] * wy - om[1] * wx
    fn = st.normal_force_N
    inv_m = 1.0 / m
    dydt[0] = y[3]
    dydt[1] = y[4]
    dydt[2] = y[5]
    dydt[3] = (-fn * nrm[0] + ft[0] - fhip[0]) * inv_m + gx - ix
    dydt[4] = (-fn * nrm[1] + ft[1] - fhip[1]) * inv_m + gy - iy
    dydt[5] = (-fn * nrm[2] + ft[2] - fhip[2] + fs) * inv_m + gz - iz


@numba.njit(cache=True)
def hertz_patch(fn, estar, rstar):
    """Hertz contact radius a [m] and peak pressure p0 [Pa] for force fn [N]."""
    if fn <= 0.0:
        return 0.0, 0.0
    a = (3.0 * fn * rstar / (4.0 * estar)) ** (1.0 / 3.0)
    return a, 3.0 * fn / (2.0 * math.pi * a * a)


@numba.njit(cache=True)
def separation_beyond_contact(offset_beyond_clearance, penetration, rim_status):
    """The reported separation [m]: 0 inside the bearing cone (there ``|e| − c`` is the
    contact's own approach and the wear depth, µm), and outside it ``|e| − c`` less
    the elastic approach δ on the edge: the head's lift-off from the concentric clearance.
    """
    if rim_status == ON_SPHERE:
        return 0.0
    s = offset_beyond_clearance - max(penetration, 0.0)
    return s if s > 0.0 else 0.0


@numba.njit(cache=True)
def write_row(t, y, params, scratch, foundation, row):
    """One time-series row (units and order as in layout.TIMESERIES_COLUMNS)."""
    p = params[0]
    rh, clear = p.head_radius_m, p.radial_clearance_m
    estar, rstar = p.effective_modulus_Pa, p.effective_radius_m
    r, fhip, nrm = scratch.rotation, scratch.hip_force_N, scratch.normal
    ft, st = scratch.friction_force_N, scratch.state[0]
    c_rim_p, c_rim_a = p.rim_pressure_Pa_per_N_cbrt, p.rim_band_radius_m_per_N_cbrt

    fn = st.normal_force_N
    on_rim = st.rim_status == ON_EDGE
    cdir = (st.cup_direction_x, st.cup_direction_y, st.cup_direction_z)
    row[COL_TIME] = t
    row[COL_FORCE] = fn
    row[COL_FRICTION] = math.sqrt(ft[0] ** 2 + ft[1] ** 2 + ft[2] ** 2)
    row[COL_PENETRATION] = st.penetration_m * M_TO_UM
    row[COL_SLIP] = st.slip_speed_m_per_s * M_PER_S_TO_MM_PER_S
    for k in range(3):
        row[COL_CENTRE + k] = y[k] * M_TO_UM
        row[COL_VELOCITY + k] = y[3 + k] * M_PER_S_TO_MM_PER_S
        row[COL_LOAD + k] = fhip[k]
        # the contact point's direction on the cup (on the rim edge p/|p|, not n)
        row[COL_DIR_CUP + k] = cdir[k] if on_rim else nrm[k]
        row[COL_DIR_HEAD + k] = r[0, k] * nrm[0] + r[1, k] * nrm[1] + r[2, k] * nrm[2]
    quat_from_matrix(r, row[COL_QUAT:COL_QUAT + 4])
    qx, qy, qz = rh * nrm[0], rh * nrm[1], rh * nrm[2]
    row[COL_MOMENT] = qy * ft[2] - qz * ft[1]
    row[COL_MOMENT + 1] = qz * ft[0] - qx * ft[2]
    row[COL_MOMENT + 2] = qx * ft[1] - qy * ft[0]
    row[COL_SEPARATION] = separation_beyond_contact(st.separation_m, st.penetration_m,
                                                       st.rim_status) * M_TO_MM
    row[COL_RIM] = 1.0 if on_rim and fn > 0.0 else 0.0
    row[COL_RIM_FORCE] = st.rim_force_N
    row[COL_SPRING] = st.spring_force_N
    if on_rim:
        # the stand-in's band estimate (hipdyn.contact.rim_standin), not the sphere's patch
        cube = fn ** (1.0 / 3.0)
        row[COL_PRESSURE] = c_rim_p * cube * PA_TO_MPA
        row[COL_RADIUS] = c_rim_a * cube * M_TO_MM
    elif foundation is None:
        a, p0 = hertz_patch(fn, estar, rstar)
        row[COL_PRESSURE] = p0 * PA_TO_MPA
        row[COL_RADIUS] = a * M_TO_MM
    else:
        # foundation: the largest node pressure and the rim of the overlap cap
        delta = max(st.penetration_m, 0.0)
        x0 = min(clear / max(st.centre_offset_m, 1e-15), 1.0)
        kef = foundation.modulus_Pa_per_m
        row[COL_PRESSURE] = kef * delta * PA_TO_MPA if fn > 0.0 else 0.0
        row[COL_RADIUS] = rh * math.sqrt(1.0 - x0 * x0) * M_TO_MM if fn > 0.0 else 0.0


@numba.njit(cache=True)
def _radial(y, clearance_m, rim):
    """Unworn penetration δ [m] and its rate [m/s] for state y: ``|e| − c`` inside the
    bearing cone, the rim edge's (:func:`hipdyn.contact.rim.rim_contact`) outside it.

    ``rim`` is :meth:`hipdyn.contact.rim.CupRim.as_tuple` with the head radius first.
    """
    ne = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    if ne < 1e-15:
        return -clearance_m, 0.0
    rh, ax, ay, az, r_cup, cos_b, sin_b, r_edge = rim
    if y[0] * ax + y[1] * ay + y[2] * az < ne * cos_b:
        _, delta, nx, ny, nz, _, _, _ = rim_contact(y[0], y[1], y[2], rh, ax, ay, az, r_cup,
                                                    cos_b, sin_b, r_edge)
        return delta, y[3] * nx + y[4] * ny + y[5] * nz
    return ne - clearance_m, (y[0] * y[3] + y[1] * y[4] + y[2] * y[5]) / ne


@numba.njit(cache=True)
def _crossing_rate(t_old, y_old, t_new, y_new, clearance_m, rim):
    """δ̇ at the zero crossing of δ inside a step (Hermite interpolation, bisection)."""
    d0, r0 = _radial(y_old, clearance_m, rim)
    d1, r1 = _radial(y_new, clearance_m, rim)
    h = t_new - t_old
    if d0 >= 0.0 or d1 <= 0.0 or h <= 0.0:
        return r1
    m0, m1 = r0 * h, r1 * h
    lo, hi = 0.0, 1.0
    for _ in range(40):
        s = 0.5 * (lo + hi)
        s2, s3 = s * s, s * s * s
        val = (2 * s3 - 3 * s2 + 1) * d0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * d1 \
            + (s3 - s2) * m1
        if val > 0.0:
            hi = s
        else:
            lo = s
    s = 0.5 * (lo + hi)
    s2 = s * s
    slope = (6 * s2 - 6 * s) * d0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * d1 \
        + (3 * s2 - 2 * s) * m1
    return slope / h


#: how long a measured pendulum stiffness serves the tangential damping [s]: it follows the
#: gait's phase and the head's place on the table, which change over milliseconds (every
#: accepted step cost 50 % more table lookups, the dynamics 1.6 -> 2.3 s of the default run)
PENDULUM_REFRESH_S = 1e-3


@numba.njit(cache=True)
def measure_pendulum(t, y, normal_force_N, normal, memory, table):
    """Store the worn-gap table's pendulum curvature at (t, y) in the memory, at most every
    :data:`PENDULUM_REFRESH_S` of the run (its own function: numba drops the branch for
    ``table`` None only on an argument)."""
    if table is None:
        return
    mem = memory[0]
    if normal_force_N <= 0.0:
        mem.pendulum_curvature_per_m = 0.0
        return
    if mem.pendulum_curvature_per_m > 0.0 and abs(t - mem.pendulum_time_s) < PENDULUM_REFRESH_S:
        return
    period, phase, rows, levels, cells = (table.period_s, table.phase_s, table.rows,
                                          table.levels, table.cells)
    mem.pendulum_curvature_per_m = pendulum_curvature(
        t, period, y[0], y[1], y[2], normal[0], normal[1], normal[2], phase, rows, levels, cells)
    mem.pendulum_time_s = t


@numba.njit(cache=True)
def head_observer(t_old, y_old, t_new, y_new, h, out_index, ctx):
    """Per accepted step: contact-event memory, accumulators, wear, output rows.

    Returns 0, ``layout.OBS_PENETRATION`` when δ exceeds ``max_penetration_m``, or
    ``layout.OBS_DISLOCATION`` when the head has left over the rim (BEYOND_EDGE).
    """
    params, gait, depths, memory = ctx.params, ctx.gait, ctx.depths, ctx.memory
    accumulators, rows, wear = ctx.accumulators, ctx.rows, ctx.wear
    scratch, foundation, table = ctx.scratch, ctx.foundation, ctx.table
    p, mem, acc = params[0], memory[0], accumulators[0]
    clear, v_floor = p.radial_clearance_m, p.impact_velocity_floor_m_per_s
    wear_on, max_pen, overload = p.wear_on, p.max_penetration_m, p.overload_force_N
    st, ftn = scratch.state[0], scratch.friction_force_N
    rim = (p.head_radius_m, p.rim_axis_x, p.rim_axis_y, p.rim_axis_z, p.cup_radius_m,
           p.rim_cos_half_angle, p.rim_sin_half_angle, p.rim_edge_radius_m)
    ms_on, stick_on = p.microseparation_on, p.stick_elastic
    nrm_obs = scratch.normal
    damp_t = p.tangential_damping_scale_sqrt_kg > 0.0

    prescribed_motion(t_new, gait, scratch)
    contact(t_new, y_new, params, depths, memory, scratch, foundation, table)
    if st.rim_status == BEYOND_EDGE:
        return OBS_DISLOCATION
    if ms_on:
        ne = st.centre_offset_m
        rate = (y_new[0] * y_new[3] + y_new[1] * y_new[4] + y_new[2] * y_new[5]) / ne \
            if ne > 0.0 else 0.0
        st.spring_force_N = lateral_spring(
            t_new, st.separation_m, rate, p.period_s, p.microseparation_phase_start,
            p.microseparation_window_length, p.microseparation_ramp_fraction,
            p.microseparation_displacement_m, p.microseparation_stiffness_N_per_m,
            p.microseparation_mismatch_m, p.microseparation_stop_stiffness_N_per_m,
            p.microseparation_stop_damping_N_s_per_m)
    delta = st.penetration_m
    fn = st.normal_force_N
    slip = st.slip_speed_m_per_s
    if delta > 0.0:
        if not mem.in_contact:
            # A new contact event: its impact velocity scales the hysteresis damping.
            # Take δ̇ where δ crossed zero (cubic Hermite over the step), so the value
            # does not depend on where the step happened to end.
            mem.impact_velocity_m_per_s = max(
                _crossing_rate(t_old, y_old, t_new, y_new, clear, rim), v_floor)
            mem.in_contact = True
            acc.contact_events += 1
            # the force at the new state uses the new impact velocity
            contact(t_new, y_new, params, depths, memory, scratch, foundation, table)
            fn = st.normal_force_N
    else:
        mem.in_contact = False
    dt = t_new - t_old
    acc.sliding_distance_m += 0.5 * (mem.slip_speed_prev_m_per_s + slip) * dt
    acc.contact_impulse_Ns += 0.5 * (mem.normal_force_prev_N + fn) * dt
    acc.contact_time_s += dt
    mem.slip_speed_prev_m_per_s = slip
    mem.normal_force_prev_N = fn
    acc.peak_normal_force_N = max(acc.peak_normal_force_N, fn)
    if fn > overload > 0.0:
        acc.overload_time_s += dt
    acc.max_penetration_m = max(acc.max_penetration_m, delta)
    acc.max_slip_speed_m_per_s = max(acc.max_slip_speed_m_per_s, slip)
    acc.peak_friction_force_N = max(acc.peak_friction_force_N,
                                    math.sqrt(ftn[0] ** 2 + ftn[1] ** 2 + ftn[2] ** 2))
    on_rim = st.rim_status == ON_EDGE and fn > 0.0
    if on_rim:
        acc.rim_contact_time_s += dt
        acc.peak_rim_force_N = max(acc.peak_rim_force_N, fn)
        if not mem.on_rim:
            acc.rim_contact_events += 1
    mem.on_rim = on_rim
    acc.max_separation_m = max(acc.max_separation_m,
                               separation_beyond_contact(st.separation_m, delta,
                                                         st.rim_status))
    if stick_on:
        update_anchors(y_new, p.head_radius_m, memory, scratch)
    if damp_t:
        # the next step's tangential damping reads the worn pocket's pendulum stiffness
        measure_pendulum(t_new, y_new, fn, nrm_obs, memory, table)
    if wear_on and fn > 0.0:
        archard_step(y_new, params, scratch, wear, dt, foundation, depths)
    if out_index >= 0 and out_index < rows.shape[0]:
        write_row(t_new, y_new, params, scratch, foundation, rows[out_index])
    if delta > max_pen:
        return OBS_PENETRATION
    return 0
