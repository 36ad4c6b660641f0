"""The compiled contact kernel: normal and friction force on the head, every contact model.

One function, :func:`contact`, serves every normal-contact model of
:data:`hipdyn.contact.laws.NORMAL_CONTACT`; the model is chosen by the type of
its ``foundation`` argument (``None``: Hertz), so numba compiles one version per
model and drops the other branches (see the kernel rule in :mod:`hipdyn.layout`).

Geometry (pelvis frame): the head centre sits at ``e`` from the cup centre; the
contact normal ``n`` points from the cup centre towards the head centre and
the penetration is ``δ = |e| − c_eff(n)`` with the locally worn clearance
``c_eff(n) = c + h_cup(n) + h_head(Rᵀn)``.  The force on the head is
``−F_N n + F_T``.  With a :class:`hipdyn.layout.WornTable` (``table``) the
elastic force, approach and normal come instead from the force table calibrated
on the worn-gap solver at the current geometry
(:func:`hipdyn.contact.table_law.table_contact`): the worn pocket's walls tilt
n off e/|e|.

The cup's bearing sphere ends at the rim (:mod:`hipdyn.contact.rim`).  A head
centre outside the bearing cone touches the rounded rim edge instead: there
δ and n come from :func:`hipdyn.contact.rim.rim_contact` (n from the head centre
towards the contact point p), the elastic force is the rim law ``K δ^m``
(:mod:`hipdyn.contact.rim_law`: K and m at the contact's edge angle with
microseparation, else the constant ``rim_stiffness_N_per_m_pow``, ``rim_exponent``)
on the locally worn edge
(δ less the cup's depth at p/|p| and the head's at Rᵀn), and the damping and
friction laws are the sphere's.  Beyond the edge (the head has left the cup)
the kernel applies no force and flags ``rim_status = BEYOND_EDGE``; the
observer stops the run.
"""

from __future__ import annotations

import math

import numba

from hipdyn.cells import cap_candidates
from hipdyn.contact.law_kernels import (
    friction_coefficient,
    normal_force,
    stiffness_damping_coefficient,
    tangential_damping_coefficient,
)
from hipdyn.contact.lookup import depth_lookup, head_depth_lookup
from hipdyn.contact.rim import ON_EDGE, ON_SPHERE, rim_contact
from hipdyn.contact.rim_law import rim_law_at
from hipdyn.contact.stick import stick_force
from hipdyn.contact.table_law import table_stiffness


@numba.njit(cache=True)
def effective_clearance(clearance_m, worn, cup_grid, head_grid, r, nx, ny, nz):
    """``c_eff(n) = c + h_cup(n) + h_head(Rᵀn)`` [m] for the unit direction n (pelvis frame).

    Wear deepens the local clearance; the depth gradient's effect on the normal
    direction and on δ̇ is neglected (µm over mm: slope ~1e-3).
    """
    c_eff = clearance_m
    if worn:
        c_eff += depth_lookup(cup_grid, nx, ny, nz)
        c_eff += head_depth_lookup(head_grid, r, nx, ny, nz)
    return c_eff


@numba.njit(cache=True)
def foundation_force(ex, ey, ez, norm_e, clearance_m, foundation, offset, out):
    """Elastic-foundation resultant over the cup nodes (cup liner on a rigid backing).

    Each cup node i at direction u_i carries ``p_i = K_ef · ov_i`` on its area A_i,
    with the overlap ``ov_i = e·u_i − c − h_cup,i − offset`` (linearised: |e|²/2R is
    1e-7 m), ``offset`` being the head's wear depth at the contact centre.  Writes
    ``Σ p_i A_i u_i`` [N] into ``out`` (3,) and returns the largest overlap [m] (or
    −1 when no node overlaps).
    """
    cup = foundation.cup
    nodes, areas, candidates = cup.directions, cup.areas_m2, cup.candidates
    depth, k = foundation.cup_depth_m, foundation.modulus_Pa_per_m
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    clear = clearance_m
    x0 = clear / norm_e
    if x0 >= 1.0:
        return -1.0
    s0 = math.sqrt(1.0 - x0 * x0)
    nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
    ov_max = -1.0
    # ov > 0 needs cos(angle(u, n)) > c/|e|: visit the cells that reach that cap
    count = cap_candidates(cup, nx, ny, nz, x0, s0)
    for j in range(count):
        i = candidates[j]
        ux, uy, uz = nodes[i, 0], nodes[i, 1], nodes[i, 2]
        ov = ex * ux + ey * uy + ez * uz - clear - depth[i] - offset
        if ov > 0.0:
            w = k * ov * areas[i]
            out[0] += w * ux
            out[1] += w * uy
            out[2] += w * uz
            if ov > ov_max:
                ov_max = ov
    return ov_max


@numba.njit(cache=True, inline="never")
def edge_contact(ex, ey, ez, rh, ax, ay, az, r_cup, cos_b, sin_b, r_edge, p, worn, cup_grid,
                 head_grid, r):
    """The head on the rim edge: status, δ on the worn edge [m], n, ``K(γ) δ^m(γ)`` [N],
    the law's exponent m and the contact point's direction p/|p| on the cup.

    δ is :func:`hipdyn.contact.rim.rim_contact`'s less the cup's depth at p/|p|
    and the head's at Rᵀn; the law is read at the contact's edge angle
    ``γ = θ_b − ∠(n, axis)`` (:func:`hipdyn.contact.rim_law.rim_law_at`).  (A function
    of its own, so that the sphere's path keeps its speed.)
    """
    status, delta, nx, ny, nz, qx, qy, qz = rim_contact(
        ex, ey, ez, rh, ax, ay, az, r_cup, cos_b, sin_b, r_edge)
    norm_q = math.sqrt(qx * qx + qy * qy + qz * qz)
    ux, uy, uz = qx / norm_q, qy / norm_q, qz / norm_q
    if status == ON_EDGE and worn:
        delta -= depth_lookup(cup_grid, ux, uy, uz)
        delta -= head_depth_lookup(head_grid, r, nx, ny, nz)
    gamma = math.atan2(sin_b, cos_b) - math.acos(min(max(nx * ax + ny * ay + nz * az, -1.0),
                                                      1.0))
    k_rim, m_rim = rim_law_at(p, gamma)
    f_elastic = k_rim * delta ** m_rim if delta > 0.0 else 0.0
    return status, delta, nx, ny, nz, f_elastic, m_rim, ux, uy, uz


@numba.njit(cache=True)
def contact(t, y, params, depths, memory, scratch, foundation, table):
    """Normal and friction force on the head for state ``y`` (after prescribed_motion).

    Parameters
    ----------
    t : time [s] (read by the table only: its rows are phases of the cycle).
    y : (6,) head centre e [m] and velocity ė [m/s], pelvis frame.
    params, memory : PARAMS and MEMORY records (shape (1,)), see hipdyn.layout.
    depths : DepthGrids
    scratch : Scratch; reads rotation and omega, writes normal, slip and friction
        vectors and the CONTACT_STATE scalars (δ, δ̇, F_N, |v_T|, |e|, c_eff, µ).
    foundation : Foundation or None
        The normal-contact model: None is Hertz (``n = e/|e|``, ``F = K δ^1.5``);
        a Foundation takes n along the resultant of the node pressures and δ as
        the largest node overlap.  Both share the hysteresis damping and friction.
    table : WornTable or None
        The worn-gap force table: F, δ and the normal n (the direction of the
        table potential's gradient) at the phase of t, in place of Hertz (or the
        foundation) on ``c_eff``.
    """
    p, mem = params[0], memory[0]
    r, om, nrm = scratch.rotation, scratch.omega_rad_per_s, scratch.normal
    vt, ft, fv = scratch.slip_velocity_m_per_s, scratch.friction_force_N, scratch.foundation_force_N
    st = scratch.state[0]
    cup_grid, head_grid = depths.cup_m, depths.head_m
    clear, worn, rh = p.radial_clearance_m, p.worn, p.head_radius_m
    stiffness, chi = p.hertz_stiffness_N_per_m1_5, p.damping_chi
    v_floor = p.impact_velocity_floor_m_per_s
    zn, zt = p.normal_damping_scale_sqrt_kg, p.tangential_damping_scale_sqrt_kg
    rax, ray, raz = p.rim_axis_x, p.rim_axis_y, p.rim_axis_z
    r_cup, rcos, rsin, r_edge = p.cup_radius_m, p.rim_cos_half_angle, p.rim_sin_half_angle, \
        p.rim_edge_radius_m
    stick_elastic, kappa = p.stick_elastic, p.tangential_stiffness_ratio

    ex, ey, ez = y[0], y[1], y[2]
    norm_e = math.sqrt(ex * ex + ey * ey + ez * ez)
    st.centre_offset_m = norm_e
    ft[0] = 0.0
    ft[1] = 0.0
    ft[2] = 0.0
    vt[0] = 0.0
    vt[1] = 0.0
    vt[2] = 0.0
    st.normal_force_N = 0.0
    st.slip_speed_m_per_s = 0.0
    st.friction_coefficient = 0.0
    st.rim_force_N = 0.0
    st.tangential_stiffness_N_per_m = 0.0
    st.friction_limit_N = 0.0
    st.rim_status = ON_SPHERE
    st.separation_m = norm_e - clear
    if norm_e < 1e-15:
        nrm[0], nrm[1], nrm[2] = 0.0, 1.0, 0.0
        st.penetration_m = -clear
        st.penetration_rate_m_per_s = 0.0
        st.effective_clearance_m = clear
        return
    nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
    f_elastic = 0.0
    k_table = 0.0
    k_rim, m_rim, m_e = 0.0, 1.5, 1.5
    # the bearing cone θ(e) <= θ_b (three products: the rim costs nothing inside it)
    cos_axis = ex * rax + ey * ray + ez * raz
    on_edge = cos_axis < norm_e * rcos
    # the elastic foundation's node sum carries the edge itself (its cup nodes' clearances
    # hold the edge profile): the rim law replaces Hertz and the table only (a table, which
    # is calibrated on the sphere's directions, wins over a foundation also passed)
    node_sum = foundation is not None and table is None
    edge_law = on_edge and not node_sum
    if on_edge:
        status, d_e, nxe, nye, nze, f_e, m_e, ux, uy, uz = edge_contact(
            ex, ey, ez, rh, rax, ray, raz, r_cup, rcos, rsin, r_edge, p, worn, cup_grid,
            head_grid, r)
        st.rim_status = status
        st.cup_direction_x, st.cup_direction_y, st.cup_direction_z = ux, uy, uz
        if status != ON_EDGE:
            # BEYOND_EDGE: the head has left over the rim; no force (the observer stops)
            nrm[0], nrm[1], nrm[2] = nxe, nye, nze
            st.penetration_m = 0.0
            st.penetration_rate_m_per_s = 0.0
            st.effective_clearance_m = norm_e
            return
        if edge_law:
            delta, nx, ny, nz, f_elastic = d_e, nxe, nye, nze, f_e
    # (the cup_direction_* state fields are read on the edge only: not written here)
    nrm[0], nrm[1], nrm[2] = nx, ny, nz
    # within α of the rim the sphere's law passes to the edge's (rim_blend_width_rad)
    blend = 0.0
    if not node_sum and not on_edge and cos_axis < norm_e * p.rim_blend_cos:
        width = p.rim_blend_width_rad
        theta = math.acos(min(cos_axis / norm_e, 1.0))
        x = (theta - (math.atan2(rsin, rcos) - width)) / width
        x = min(max(x, 0.0), 1.0)
        blend = x * x * (3.0 - 2.0 * x)
        # the rim law at the edge's tangent point (hipdyn.contact.rim_law)
        k_rim, m_rim = rim_law_at(p, 0.0)
    if edge_law:
        c_eff = norm_e - delta
    elif table is None:
        c_eff = effective_clearance(clear, worn, cup_grid, head_grid, r, nx, ny, nz)
        delta = norm_e - c_eff
    else:
        # the worn-gap law calibrated on the solver (its δ is the approach past touching):
        # the gradient of a potential, so its direction m, not e/|e|, is the contact normal
        # beyond the rows' maps the table passes to Hertz on the worn clearance along e/|e|
        base = effective_clearance(clear, worn, cup_grid, head_grid, r, nx, ny, nz)
        f_elastic, delta, nx, ny, nz, k_table = table_stiffness(
            t, table.period_s, ex, ey, ez, table.phase_s, table.rows, table.levels,
            table.cells, stiffness, base)
        if blend > 0.0:
            # the edge law at the tangent point on the geometric approach along e/|e|, as
            # the edge itself gives it at the cone: the force is continuous there (blended
            # with the table's δ and direction instead, it jumped at the cone, 1096 -> 21 N
            # on a cup worn 4.38 Mc, and RKF45 stepped across with 4-5 kN spikes)
            d_geo = norm_e - base
            f_r = k_rim * d_geo ** m_rim if d_geo > 0.0 else 0.0
            gx = (1.0 - blend) * f_elastic * nx + blend * f_r * ex / norm_e
            gy = (1.0 - blend) * f_elastic * ny + blend * f_r * ey / norm_e
            gz = (1.0 - blend) * f_elastic * nz + blend * f_r * ez / norm_e
            size = math.sqrt(gx * gx + gy * gy + gz * gz)
            if size > 0.0:
                nx, ny, nz = gx / size, gy / size, gz / size
                delta = (1.0 - blend) * max(delta, 0.0) + blend * max(d_geo, 0.0)
                k_r = m_rim * f_r / d_geo if d_geo > 0.0 else 0.0
                k_table = (1.0 - blend) * k_table + blend * k_r
            else:
                delta = (1.0 - blend) * delta + blend * d_geo
            f_elastic = size
        nrm[0], nrm[1], nrm[2] = nx, ny, nz
        c_eff = norm_e - delta
    st.effective_clearance_m = c_eff
    if node_sum:
        offset = 0.0
        if worn:
            offset = head_depth_lookup(head_grid, r, nx, ny, nz)
        ov_max = foundation_force(ex, ey, ez, norm_e, clear, foundation, offset, fv)
        f_elastic = math.sqrt(fv[0] ** 2 + fv[1] ** 2 + fv[2] ** 2)
        if ov_max > 0.0 and f_elastic > 0.0:
            delta = ov_max
            nx, ny, nz = fv[0] / f_elastic, fv[1] / f_elastic, fv[2] / f_elastic
            nrm[0], nrm[1], nrm[2] = nx, ny, nz
    vx, vy, vz = y[3], y[4], y[5]
    delta_dot = vx * nx + vy * ny + vz * nz
    st.penetration_m = delta
    st.penetration_rate_m_per_s = delta_dot
    if delta <= 0.0:
        return
    # Within the event the impact velocity is remembered.  A state that penetrates
    # before the observer has opened an event (an RK stage of the step that crosses
    # δ = 0) is at its own impact: its normal speed |δ̇| is the impact velocity.
    # (Flooring a rebounding stage's δ̇ < 0 instead would cancel the force and let
    # the step pass the wall unseen by the error estimate.)
    if mem.in_contact:
        v_imp = max(mem.impact_velocity_m_per_s, v_floor)
    else:
        v_imp = max(abs(delta_dot), v_floor)
    # the elastic force and its law's exponent (for the viscous damping's k_lin = n F/δ)
    exponent = 1.5
    hertz = foundation is None and table is None and not edge_law
    if edge_law:
        exponent = m_e
    elif table is None and (hertz or blend > 0.0):
        f_elastic = stiffness * delta * math.sqrt(delta)
        if blend > 0.0:
            f_r = k_rim * delta ** m_rim
            # the blend's own exponent, d ln F / d ln δ at a fixed blend: 1.5 F/δ was a few
            # per cent off the rim law's share (m ≈ 1.58; found by review)
            total = (1.0 - blend) * f_elastic + blend * f_r
            if total > 0.0:
                exponent = (1.5 * (1.0 - blend) * f_elastic + m_rim * blend * f_r) / total
            f_elastic = total
    if hertz and blend == 0.0:
        fn = normal_force(stiffness, chi, delta, delta_dot, v_imp)
    else:
        # the hysteresis factor of the Hertz laws, applied to the rim law, the
        # foundation's resultant, the table's force or the blend
        fn = f_elastic * (1.0 + chi * delta_dot / v_imp)
        fn = fn if fn > 0.0 else 0.0
    # the linearised stiffness n F/δ of the damping and the elastic stick; on a table the
    # rows' own, blended (hipdyn.contact.table_law.table_stiffness)
    k_lin = exponent * f_elastic / delta
    if table is not None and not edge_law:
        k_lin = k_table
    if zn > 0.0:
        # fixed-ratio viscous damping (contact.damping = "viscous"): c(δ) δ̇
        fn += stiffness_damping_coefficient(zn, k_lin) * delta_dot
        fn = fn if fn > 0.0 else 0.0
    if on_edge:
        st.rim_force_N = fn
    st.normal_force_N = fn
    # slip velocity of the head's contact point: v = ė + ω × (R_head n)
    qx, qy, qz = rh * nx, rh * ny, rh * nz
    sx = vx + om[1] * qz - om[2] * qy
    sy = vy + om[2] * qx - om[0] * qz
    sz = vz + om[0] * qy - om[1] * qx
    vn = sx * nx + sy * ny + sz * nz
    sx -= vn * nx
    sy -= vn * ny
    sz -= vn * nz
    vt[0], vt[1], vt[2] = sx, sy, sz
    slip = math.sqrt(sx * sx + sy * sy + sz * sz)
    st.slip_speed_m_per_s = slip
    if fn > 0.0 and (slip > 0.0 or stick_elastic):
        # entraining speed |ω × n| R_head / 2 (the cup is still), as hipdyn.lubrication
        wx = om[1] * nz - om[2] * ny
        wy = om[2] * nx - om[0] * nz
        wz = om[0] * ny - om[1] * nx
        u = 0.5 * rh * math.sqrt(wx * wx + wy * wy + wz * wz)
        kt, limit = 0.0, 0.0
        if stick_elastic:
            # the spring of the elastic stick, k_t = κ n F/δ, capped at the sliding µ F_N
            kt = kappa * k_lin
            limit = friction_coefficient(p, slip, fn, u, False) * fn
            st.tangential_stiffness_N_per_m = kt
            st.friction_limit_N = limit
        if stick_elastic and mem.anchored:
            size = stick_force(ex, ey, ez, r, mem, nx, ny, nz, kt, limit, ft)
            st.friction_coefficient = size / fn
        elif slip > 0.0:
            # the case's friction law (friction_code) reads its numbers from the record by
            # name; regularised (a new elastic stick opens at this force: hipdyn.contact.stick)
            mu = friction_coefficient(p, slip, fn, u, True)
            st.friction_coefficient = mu
            g = -mu * fn / slip
            ft[0], ft[1], ft[2] = g * sx, g * sy, g * sz
    if zt > 0.0 and fn > 0.0:
        # tangential viscous damping of the head centre, −c_t (ė − (ė·n) n), added to the
        # tangential contact force (it damps the frictionless run's pendulum mode)
        curvature = 1.0 / norm_e
        if table is not None and mem.pendulum_curvature_per_m > 0.0:
            # the worn pocket's own pendulum (measured by the observer, every 1 ms),
            # never stiffer than the normal contact itself (n F/δ: a pocket that fits the
            # head exactly is held by its walls' normal stiffness)
            curvature = min(mem.pendulum_curvature_per_m, exponent / delta)
        ct = tangential_damping_coefficient(zt, fn, curvature)
        ft[0] -= ct * (vx - delta_dot * nx)
        ft[1] -= ct * (vy - delta_dot * ny)
        ft[2] -= ct * (vz - delta_dot * nz)
