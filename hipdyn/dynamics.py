"""Equations of motion of the head centre: the compiled reduced path.

With all three rotations prescribed, the KKT system of :mod:`hipdyn.model` is
exactly equivalent to three translational ODEs for the head centre ``e``
(pelvis frame)::

    m ë = F_contact + F_friction − F_hip(t) + m g − m (α × r_c + ω × (ω × r_c))

with ``r_c = R(t) c`` the centre-of-mass offset and R, ω, α known from the
gait.  The friction force acts at the contact point, not at the head centre,
but its moment is carried by the driving constraints (λ), so it enters the
translation as a plain force.  State ``y = [e (m), ė (m/s)]``.

Everything here is numba-compiled: one RHS evaluation costs well under a
microsecond, so an ISO cycle (~10⁵–10⁶ evaluations) runs in a fraction of a
second.  The kernels are also callable from Python; the KKT reference path and
the tests use them.

Context tuple ``ctx`` passed to every kernel (built by :func:`build_context`)::

    (P, coef, depth_cup, depth_head, mem, acc, rows, wear, scratch)

* ``P``      float64 parameters, indices ``P_*``.
* ``coef``   gait spline table (grid, 6, 4), see :meth:`GaitCycle.spline_table`.
* ``depth_cup``, ``depth_head``  wear depth [m] on latitude–longitude grids
  (cup in the pelvis frame, head in the femur frame), used for the locally
  enlarged clearance ``c_eff(n) = c + h_cup(n) + h_head(Rᵀn)``.
* ``mem``    contact-event memory (impact velocity, in-contact flag, ...).
* ``acc``    per-cycle accumulators (sliding distance, peaks, ...), ``A_*``.
* ``rows``   (n_out, n_columns) time series filled at output times.
* ``wear``   tuple of wear-accumulation arrays (see :mod:`hipdyn.wear.archard`).
* ``scratch`` tuple of small work arrays (no allocation in the hot loop).
"""

from __future__ import annotations

import math

import numba

from hipdyn.contact.laws import friction_coefficient, normal_force
from hipdyn.layout import (
    A_EVENTS,
    A_IMPULSE,
    A_MAX_PEN,
    A_MAX_SLIP,
    A_PEAK_FN,
    A_PEAK_FT,
    A_SLIDE,
    A_TIME,
    M_FN_PREV,
    M_INCONTACT,
    M_SLIP_PREV,
    M_VIMPACT,
    OBS_PENETRATION,
    P_AV0,
    P_AV1,
    P_CHI,
    P_CLEAR,
    P_COM,
    P_DTGRID,
    P_ESTAR,
    P_FFRAME,
    P_FRIC,
    P_GRAV,
    P_K,
    P_KEF,
    P_MASS,
    P_MAX_PEN,
    P_MODEL,
    P_MUK,
    P_MUS,
    P_PERIOD,
    P_PEXP,
    P_RHEAD,
    P_RSTAR,
    P_TV0,
    P_VEPS,
    P_VFLOOR,
    P_VS,
    P_WEAR_ON,
    P_WORN,
    S_CEFF,
    S_DELTA,
    S_DELTA_DOT,
    S_FN,
    S_MU,
    S_NORM_E,
    S_SLIP,
)
from hipdyn.wear.archard import archard_step
from hipdyn.wear.lookup import depth_lookup


@numba.njit(cache=True)
def gait_channels(t, period, dt, coef, val, d1, d2):
    """Evaluate the six gait channels and two derivatives at time ``t``.

    The spline is periodic: ``t`` is taken modulo ``period``.
    """
    ph = t - period * math.floor(t / period)
    n = coef.shape[0]
    i = int(ph / dt)
    if i >= n:
        i = n - 1
    tau = ph - i * dt
    for ch in range(6):
        c3 = coef[i, ch, 0]
        c2 = coef[i, ch, 1]
        c1 = coef[i, ch, 2]
        c0 = coef[i, ch, 3]
        val[ch] = ((c3 * tau + c2) * tau + c1) * tau + c0
        d1[ch] = (3.0 * c3 * tau + 2.0 * c2) * tau + c1
        d2[ch] = 6.0 * c3 * tau + 2.0 * c2


@numba.njit(cache=True)
def rotation_zxy(a1, a2, a3, r):
    """``R = Rz(a1) Rx(a2) Ry(a3)`` written into ``r`` (3, 3)."""
    c1, s1 = math.cos(a1), math.sin(a1)
    c2, s2 = math.cos(a2), math.sin(a2)
    c3, s3 = math.cos(a3), math.sin(a3)
    r[0, 0] = c1 * c3 - s1 * s2 * s3
    r[0, 1] = -s1 * c2
    r[0, 2] = c1 * s3 + s1 * s2 * c3
    r[1, 0] = s1 * c3 + c1 * s2 * s3
    r[1, 1] = c1 * c2
    r[1, 2] = s1 * s3 - c1 * s2 * c3
    r[2, 0] = -c2 * s3
    r[2, 1] = s2
    r[2, 2] = c2 * c3


@numba.njit(cache=True)
def prescribed_motion(t, P, coef, scratch):
    """Femur rotation R, angular velocity ω, acceleration α (pelvis frame) and the
    hip contact force F_hip in the pelvis frame at time ``t``, into ``scratch``."""
    r, om, al, f = scratch[0], scratch[1], scratch[2], scratch[3]
    sc = scratch[7]
    val, d1, d2 = sc[8:14], sc[14:20], sc[20:26]
    gait_channels(t, P[P_PERIOD], P[P_DTGRID], coef, val, d1, d2)
    a1, a2, a3 = val[0], val[1], val[2]
    rotation_zxy(a1, a2, a3, r)
    c1, s1 = math.cos(a1), math.sin(a1)
    # Joint axes in the pelvis frame: u1 = z, u2 = Rz x, u3 = Rz Rx y = R y.
    u2x, u2y = c1, s1
    u3x, u3y, u3z = r[0, 1], r[1, 1], r[2, 1]
    w1, w2, w3 = d1[0], d1[1], d1[2]
    om[0] = w2 * u2x + w3 * u3x
    om[1] = w2 * u2y + w3 * u3y
    om[2] = w1 + w3 * u3z
    # α = Σ θ̈_i u_i + (θ̇1 u1) × (θ̇2 u2) + (θ̇1 u1 + θ̇2 u2) × (θ̇3 u3)
    ax = d2[1] * u2x + d2[2] * u3x
    ay = d2[1] * u2y + d2[2] * u3y
    az = d2[0] + d2[2] * u3z
    # (w1 z) × (w2 u2) = w1 w2 (-u2y, u2x, 0)
    ax += -w1 * w2 * u2y
    ay += w1 * w2 * u2x
    # (w1 z + w2 u2) × (w3 u3)
    px, py, pz = w2 * u2x, w2 * u2y, w1
    ax += w3 * (py * u3z - pz * u3y)
    ay += w3 * (pz * u3x - px * u3z)
    az += w3 * (px * u3y - py * u3x)
    al[0], al[1], al[2] = ax, ay, az
    fx, fy, fz = val[3], val[4], val[5]
    if P[P_FFRAME] > 0.5:
        f[0] = r[0, 0] * fx + r[0, 1] * fy + r[0, 2] * fz
        f[1] = r[1, 0] * fx + r[1, 1] * fy + r[1, 2] * fz
        f[2] = r[2, 0] * fx + r[2, 1] * fy + r[2, 2] * fz
    else:
        f[0], f[1], f[2] = fx, fy, fz


@numba.njit(cache=True)
def effective_clearance(P, depth_cup, depth_head, r, nx, ny, nz):
    """``c_eff(n) = c + h_cup(n) + h_head(Rᵀn)`` [m] for the unit direction n (pelvis frame).

    Wear deepens the local clearance (PHYSICS.md §2); the depth gradient's effect
    on the normal direction and on δ̇ is neglected (µm over mm: slope ~1e-3).
    """
    c_eff = P[P_CLEAR]
    if P[P_WORN] > 0.5:
        c_eff += depth_lookup(depth_cup, nx, ny, nz)
        hx = r[0, 0] * nx + r[1, 0] * ny + r[2, 0] * nz
        hy = r[0, 1] * nx + r[1, 1] * ny + r[2, 1] * nz
        hz = r[0, 2] * nx + r[1, 2] * ny + r[2, 2] * nz
        c_eff += depth_lookup(depth_head, hx, hy, hz)
    return c_eff


@numba.njit(cache=True)
def foundation_force(ex, ey, ez, norm_e, P, ef, offset, out):
    """Elastic-foundation resultant over the cup nodes (cup liner on a rigid backing).

    Each cup node i at direction u_i carries ``p_i = K_ef · ov_i`` on its area A_i,
    with the overlap ``ov_i = e·u_i − c − h_cup,i − offset`` (linearised: |e|²/2R is
    1e-7 m), ``offset`` being the head's wear depth at the contact centre.  Writes
    ``Σ p_i A_i u_i`` into ``out`` and returns the largest overlap [m] (or −1 when
    no node overlaps).
    """
    nodes, areas, depth, centres, ccos, csin, start, members = (
        ef[0], ef[1], ef[2], ef[3], ef[4], ef[5], ef[6], ef[7])
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    clear = P[P_CLEAR]
    x0 = clear / norm_e
    if x0 >= 1.0:
        return -1.0
    s0 = math.sqrt(1.0 - x0 * x0)
    nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
    k = P[P_KEF]
    ov_max = -1.0
    for c in range(centres.shape[0]):
        d = centres[c, 0] * nx + centres[c, 1] * ny + centres[c, 2] * nz
        # ov > 0 needs cos(angle(u, n)) > c/|e|: visit cells that reach that cap
        if d < x0 * ccos[c] - s0 * csin[c]:
            continue
        for m in range(start[c], start[c + 1]):
            i = members[m]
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


@numba.njit(cache=True)
def contact(y, P, depth_cup, depth_head, mem, scratch):
    """Normal and friction force on the head for state ``y`` (after prescribed_motion).

    Fills n, v_T, F_T and the scalars δ, δ̇, F_N, |v_T|, |e|, c_eff, µ in scratch.
    Hertz: the contact normal is n = e/|e| (head centre away from cup centre); the
    contact force on the head is −F_N n + F_T.  See :func:`contact_foundation`.
    """
    r, om, nrm, vt, ft, sc = scratch[0], scratch[1], scratch[4], scratch[5], scratch[6], scratch[7]
    ex, ey, ez = y[0], y[1], y[2]
    norm_e = math.sqrt(ex * ex + ey * ey + ez * ez)
    sc[S_NORM_E] = norm_e
    ft[0] = 0.0
    ft[1] = 0.0
    ft[2] = 0.0
    vt[0] = 0.0
    vt[1] = 0.0
    vt[2] = 0.0
    sc[S_FN] = 0.0
    sc[S_SLIP] = 0.0
    sc[S_MU] = 0.0
    if norm_e < 1e-15:
        nrm[0], nrm[1], nrm[2] = 0.0, 1.0, 0.0
        sc[S_DELTA] = -P[P_CLEAR]
        sc[S_DELTA_DOT] = 0.0
        sc[S_CEFF] = P[P_CLEAR]
        return
    nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
    nrm[0], nrm[1], nrm[2] = nx, ny, nz
    c_eff = effective_clearance(P, depth_cup, depth_head, r, nx, ny, nz)
    sc[S_CEFF] = c_eff
    delta = norm_e - c_eff
    vx, vy, vz = y[3], y[4], y[5]
    delta_dot = vx * nx + vy * ny + vz * nz
    sc[S_DELTA] = delta
    sc[S_DELTA_DOT] = delta_dot
    if delta <= 0.0:
        return
    # Within the event the impact velocity is remembered.  A state that penetrates
    # before the observer has opened an event (an RK stage of the step that crosses
    # δ = 0) is at its own impact: its normal speed |δ̇| is the impact velocity.
    # (Flooring a rebounding stage's δ̇ < 0 instead would cancel the force and let
    # the step pass the wall unseen by the error estimate.)
    if mem[M_INCONTACT] > 0.5:
        v_imp = max(mem[M_VIMPACT], P[P_VFLOOR])
    else:
        v_imp = max(abs(delta_dot), P[P_VFLOOR])
    fn = normal_force(P[P_K], P[P_CHI], delta, delta_dot, v_imp)
    sc[S_FN] = fn
    # slip velocity of the head's contact point: v = ė + ω × (R_head n)
    rh = P[P_RHEAD]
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
    sc[S_SLIP] = slip
    if slip > 0.0 and fn > 0.0:
        mu = friction_coefficient(int(P[P_FRIC]), P[P_MUS], P[P_MUK], P[P_VS], P[P_PEXP],
                                  P[P_VEPS], P[P_AV0], P[P_AV1], P[P_TV0], slip)
        sc[S_MU] = mu
        g = -mu * fn / slip
        ft[0], ft[1], ft[2] = g * sx, g * sy, g * sz


@numba.njit(cache=True)
def contact_foundation(y, P, depth_cup, depth_head, mem, scratch, ef):
    """:func:`contact` for the elastic foundation (``P[P_MODEL]`` set).

    n is the direction of the foundation's resultant and δ the largest node
    overlap.  It is a separate function, not a branch of :func:`contact`, and it
    repeats contact's opening and friction lines on purpose: the Hertz hot path
    must stay one function small enough for LLVM to inline (with the branch, or
    with those lines moved into shared helpers, a Hertz RHS evaluation cost
    1.7–2.0 instead of 0.9–1.1 µs).
    """
    r, om, nrm, vt, ft, sc = scratch[0], scratch[1], scratch[4], scratch[5], scratch[6], scratch[7]
    ex, ey, ez = y[0], y[1], y[2]
    norm_e = math.sqrt(ex * ex + ey * ey + ez * ez)
    sc[S_NORM_E] = norm_e
    ft[0] = 0.0
    ft[1] = 0.0
    ft[2] = 0.0
    vt[0] = 0.0
    vt[1] = 0.0
    vt[2] = 0.0
    sc[S_FN] = 0.0
    sc[S_SLIP] = 0.0
    sc[S_MU] = 0.0
    if norm_e < 1e-15:
        nrm[0], nrm[1], nrm[2] = 0.0, 1.0, 0.0
        sc[S_DELTA] = -P[P_CLEAR]
        sc[S_DELTA_DOT] = 0.0
        sc[S_CEFF] = P[P_CLEAR]
        return
    nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
    nrm[0], nrm[1], nrm[2] = nx, ny, nz
    c_eff = effective_clearance(P, depth_cup, depth_head, r, nx, ny, nz)
    sc[S_CEFF] = c_eff
    delta = norm_e - c_eff
    offset = 0.0
    if P[P_WORN] > 0.5:
        hx = r[0, 0] * nx + r[1, 0] * ny + r[2, 0] * nz
        hy = r[0, 1] * nx + r[1, 1] * ny + r[2, 1] * nz
        hz = r[0, 2] * nx + r[1, 2] * ny + r[2, 2] * nz
        offset = depth_lookup(depth_head, hx, hy, hz)
    fv = sc[26:29]
    ov_max = foundation_force(ex, ey, ez, norm_e, P, ef, offset, fv)
    f_elastic = math.sqrt(fv[0] ** 2 + fv[1] ** 2 + fv[2] ** 2)
    if ov_max > 0.0 and f_elastic > 0.0:
        delta = ov_max
        nx, ny, nz = fv[0] / f_elastic, fv[1] / f_elastic, fv[2] / f_elastic
        nrm[0], nrm[1], nrm[2] = nx, ny, nz
    vx, vy, vz = y[3], y[4], y[5]
    delta_dot = vx * nx + vy * ny + vz * nz
    sc[S_DELTA] = delta
    sc[S_DELTA_DOT] = delta_dot
    if delta <= 0.0:
        return
    # Within the event the impact velocity is remembered.  A state that penetrates
    # before the observer has opened an event (an RK stage of the step that crosses
    # δ = 0) is at its own impact: its normal speed |δ̇| is the impact velocity.
    # (Flooring a rebounding stage's δ̇ < 0 instead would cancel the force and let
    # the step pass the wall unseen by the error estimate.)
    if mem[M_INCONTACT] > 0.5:
        v_imp = max(mem[M_VIMPACT], P[P_VFLOOR])
    else:
        v_imp = max(abs(delta_dot), P[P_VFLOOR])
    # the hysteresis factor of the Hertz laws, applied to the foundation's resultant
    fn = f_elastic * (1.0 + P[P_CHI] * delta_dot / v_imp)
    fn = fn if fn > 0.0 else 0.0
    sc[S_FN] = fn
    # slip velocity of the head's contact point: v = ė + ω × (R_head n)
    rh = P[P_RHEAD]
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
    sc[S_SLIP] = slip
    if slip > 0.0 and fn > 0.0:
        mu = friction_coefficient(int(P[P_FRIC]), P[P_MUS], P[P_MUK], P[P_VS], P[P_PEXP],
                                  P[P_VEPS], P[P_AV0], P[P_AV1], P[P_TV0], slip)
        sc[S_MU] = mu
        g = -mu * fn / slip
        ft[0], ft[1], ft[2] = g * sx, g * sy, g * sz


@numba.njit(cache=True)
def any_contact(y, P, depth_cup, depth_head, mem, scratch, ef):
    """Hertz or elastic-foundation contact, as ``P[P_MODEL]`` says (see above)."""
    if P[P_MODEL] > 0.5:
        contact_foundation(y, P, depth_cup, depth_head, mem, scratch, ef)
    else:
        contact(y, P, depth_cup, depth_head, mem, scratch)


@numba.njit(cache=True)
def head_rhs(t, y, ctx, dydt):
    """Reduced-path right-hand side ``dy/dt`` for ``y = [e, ė]``, Hertz contact."""
    P, coef, depth_cup, depth_head, mem = ctx[0], ctx[1], ctx[2], ctx[3], ctx[4]
    scratch = ctx[8]
    prescribed_motion(t, P, coef, scratch)
    contact(y, P, depth_cup, depth_head, mem, scratch)
    r, om, al, fhip, nrm, ft, sc = (scratch[0], scratch[1], scratch[2], scratch[3],
                                    scratch[4], scratch[6], scratch[7])
    m = P[P_MASS]
    # centre-of-mass offset in the pelvis frame
    cx = r[0, 0] * P[P_COM] + r[0, 1] * P[P_COM + 1] + r[0, 2] * P[P_COM + 2]
    cy = r[1, 0] * P[P_COM] + r[1, 1] * P[P_COM + 1] + r[1, 2] * P[P_COM + 2]
    cz = r[2, 0] * P[P_COM] + r[2, 1] * P[P_COM + 1] + r[2, 2] * P[P_COM + 2]
    # ω × r_c, then ω × (ω × r_c) + α × r_c
    wx, wy, wz = om[1] * cz - om[2] * cy, om[2] * cx - om[0] * cz, om[0] * cy - om[1] * cx
    ix = al[1] * cz - al[2] * cy + om[1] * wz - om[2] * wy
    iy = al[2] * cx - al[0] * cz + om[2] * wx - om[0] * wz
    iz = al[0] * cy - al[1] * cx + om[0] * wy - om[1] * wx
    fn = sc[S_FN]
    inv_m = 1.0 / m
    dydt[0] = y[3]
    dydt[1] = y[4]
    dydt[2] = y[5]
    dydt[3] = (-fn * nrm[0] + ft[0] - fhip[0]) * inv_m + P[P_GRAV] - ix
    dydt[4] = (-fn * nrm[1] + ft[1] - fhip[1]) * inv_m + P[P_GRAV + 1] - iy
    dydt[5] = (-fn * nrm[2] + ft[2] - fhip[2]) * inv_m + P[P_GRAV + 2] - iz


@numba.njit(cache=True)
def head_rhs_foundation(t, y, ctx, dydt):
    """:func:`head_rhs` with the elastic-foundation contact.

    A separate RHS rather than a branch, and the acceleration lines written out in
    both rather than shared through a helper: each of those made every Hertz
    evaluation ~0.7 µs slower (0.9 → 1.7 µs; numba passes the work tuples by value
    across a call that LLVM does not inline).
    """
    P, coef, depth_cup, depth_head, mem = ctx[0], ctx[1], ctx[2], ctx[3], ctx[4]
    scratch = ctx[8]
    prescribed_motion(t, P, coef, scratch)
    contact_foundation(y, P, depth_cup, depth_head, mem, scratch, ctx[9])
    r, om, al, fhip, nrm, ft, sc = (scratch[0], scratch[1], scratch[2], scratch[3],
                                    scratch[4], scratch[6], scratch[7])
    m = P[P_MASS]
    # centre-of-mass offset in the pelvis frame
    cx = r[0, 0] * P[P_COM] + r[0, 1] * P[P_COM + 1] + r[0, 2] * P[P_COM + 2]
    cy = r[1, 0] * P[P_COM] + r[1, 1] * P[P_COM + 1] + r[1, 2] * P[P_COM + 2]
    cz = r[2, 0] * P[P_COM] + r[2, 1] * P[P_COM + 1] + r[2, 2] * P[P_COM + 2]
    # ω × r_c, then ω × (ω × r_c) + α × r_c
    wx, wy, wz = om[1] * cz - om[2] * cy, om[2] * cx - om[0] * cz, om[0] * cy - om[1] * cx
    ix = al[1] * cz - al[2] * cy + om[1] * wz - om[2] * wy
    iy = al[2] * cx - al[0] * cz + om[2] * wx - om[0] * wz
    iz = al[0] * cy - al[1] * cx + om[0] * wy - om[1] * wx
    fn = sc[S_FN]
    inv_m = 1.0 / m
    dydt[0] = y[3]
    dydt[1] = y[4]
    dydt[2] = y[5]
    dydt[3] = (-fn * nrm[0] + ft[0] - fhip[0]) * inv_m + P[P_GRAV] - ix
    dydt[4] = (-fn * nrm[1] + ft[1] - fhip[1]) * inv_m + P[P_GRAV + 1] - iy
    dydt[5] = (-fn * nrm[2] + ft[2] - fhip[2]) * inv_m + P[P_GRAV + 2] - iz


@numba.njit(cache=True)
def quat_from_matrix(r, out):
    """Unit quaternion (w, x, y, z), w >= 0, of rotation matrix ``r``."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        w, x = 0.25 * s, (r[2, 1] - r[1, 2]) / s
        y, z = (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2.0
        w, x = (r[2, 1] - r[1, 2]) / s, 0.25 * s
        y, z = (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
    elif r[1, 1] > r[2, 2]:
        s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2.0
        w, x = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s
        y, z = 0.25 * s, (r[1, 2] + r[2, 1]) / s
    else:
        s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2.0
        w, x = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s
        y, z = (r[1, 2] + r[2, 1]) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    out[0], out[1], out[2], out[3] = w, x, y, z


@numba.njit(cache=True)
def hertz_patch(fn, estar, rstar):
    """Hertz contact radius a [m] and peak pressure p0 [Pa] for force fn."""
    if fn <= 0.0:
        return 0.0, 0.0
    a = (3.0 * fn * rstar / (4.0 * estar)) ** (1.0 / 3.0)
    return a, 3.0 * fn / (2.0 * math.pi * a * a)


@numba.njit(cache=True)
def write_row(t, y, P, scratch, row):
    """One time-series row (units as in TIMESERIES_COLUMNS)."""
    r, fhip, nrm, ft, sc = scratch[0], scratch[3], scratch[4], scratch[6], scratch[7]
    fn = sc[S_FN]
    row[0] = t
    row[1] = fn
    row[2] = math.sqrt(ft[0] ** 2 + ft[1] ** 2 + ft[2] ** 2)
    row[3] = sc[S_DELTA] * 1e6
    row[4] = sc[S_SLIP] * 1e3
    for k in range(3):
        row[5 + k] = y[k] * 1e6
        row[8 + k] = y[3 + k] * 1e3
        row[11 + k] = fhip[k]
        row[14 + k] = nrm[k]
        row[17 + k] = r[0, k] * nrm[0] + r[1, k] * nrm[1] + r[2, k] * nrm[2]
    quat_from_matrix(r, row[20:24])
    rh = P[P_RHEAD]
    qx, qy, qz = rh * nrm[0], rh * nrm[1], rh * nrm[2]
    row[24] = qy * ft[2] - qz * ft[1]
    row[25] = qz * ft[0] - qx * ft[2]
    row[26] = qx * ft[1] - qy * ft[0]
    if P[P_MODEL] > 0.5:
        # foundation: the largest node pressure and the rim of the overlap cap
        delta = max(sc[S_DELTA], 0.0)
        x0 = min(P[P_CLEAR] / max(sc[S_NORM_E], 1e-15), 1.0)
        row[27] = P[P_KEF] * delta * 1e-6 if fn > 0.0 else 0.0
        row[28] = rh * math.sqrt(1.0 - x0 * x0) * 1e3 if fn > 0.0 else 0.0
    else:
        a, p0 = hertz_patch(fn, P[P_ESTAR], P[P_RSTAR])
        row[27] = p0 * 1e-6
        row[28] = a * 1e3


@numba.njit(cache=True)
def _radial(y, P):
    """Unworn penetration δ = |e| − c and its rate for state y."""
    ne = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    if ne < 1e-15:
        return -P[P_CLEAR], 0.0
    return ne - P[P_CLEAR], (y[0] * y[3] + y[1] * y[4] + y[2] * y[5]) / ne


@numba.njit(cache=True)
def _crossing_rate(t_old, y_old, t_new, y_new, P):
    """δ̇ at the zero crossing of δ inside a step (Hermite interpolation, bisection)."""
    d0, r0 = _radial(y_old, P)
    d1, r1 = _radial(y_new, P)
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


@numba.njit(cache=True)
def head_observer(t_old, y_old, t_new, y_new, h, out_index, ctx):
    """Per accepted step: contact-event memory, accumulators, wear, output rows."""
    P, coef, depth_cup, depth_head, mem, acc, rows, wear, scratch = (
        ctx[0], ctx[1], ctx[2], ctx[3], ctx[4], ctx[5], ctx[6], ctx[7], ctx[8])
    prescribed_motion(t_new, P, coef, scratch)
    ef = ctx[9]
    any_contact(y_new, P, depth_cup, depth_head, mem, scratch, ef)
    sc = scratch[7]
    delta = sc[S_DELTA]
    fn = sc[S_FN]
    slip = sc[S_SLIP]
    if delta > 0.0:
        if mem[M_INCONTACT] < 0.5:
            # A new contact event: its impact velocity scales the hysteresis damping.
            # Take δ̇ where δ crossed zero (cubic Hermite over the step), so the value
            # does not depend on where the step happened to end.
            mem[M_VIMPACT] = max(_crossing_rate(t_old, y_old, t_new, y_new, P), P[P_VFLOOR])
            mem[M_INCONTACT] = 1.0
            acc[A_EVENTS] += 1.0
            # the force at the new state uses the new impact velocity
            any_contact(y_new, P, depth_cup, depth_head, mem, scratch, ef)
            fn = sc[S_FN]
    else:
        mem[M_INCONTACT] = 0.0
    dt = t_new - t_old
    acc[A_SLIDE] += 0.5 * (mem[M_SLIP_PREV] + slip) * dt
    acc[A_IMPULSE] += 0.5 * (mem[M_FN_PREV] + fn) * dt
    acc[A_TIME] += dt
    mem[M_SLIP_PREV] = slip
    mem[M_FN_PREV] = fn
    acc[A_PEAK_FN] = max(acc[A_PEAK_FN], fn)
    acc[A_MAX_PEN] = max(acc[A_MAX_PEN], delta)
    acc[A_MAX_SLIP] = max(acc[A_MAX_SLIP], slip)
    ftn = scratch[6]
    acc[A_PEAK_FT] = max(acc[A_PEAK_FT], math.sqrt(ftn[0] ** 2 + ftn[1] ** 2 + ftn[2] ** 2))
    if P[P_WEAR_ON] > 0.5 and fn > 0.0:
        archard_step(y_new, P, scratch, wear, dt, ef)
    if out_index >= 0 and out_index < rows.shape[0]:
        write_row(t_new, y_new, P, scratch, rows[out_index])
    if delta > P[P_MAX_PEN]:
        return OBS_PENETRATION
    return 0


