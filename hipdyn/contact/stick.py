"""The elastic stick: friction at zero slip as the contact's tangential compliance.

A regularised friction law (``µ tanh(v/v_ε)``) makes a stuck head creep: below v_ε the
friction is a viscous force of slope ``µ F_N/v_ε``, 3e5 N·s/m at 3 kN, which on the
0.45-kg head is a decay rate of 7e5 /s and holds an explicit step to a few µs for as
long as the head sticks.  Physically a stuck contact does not creep: it deforms.  Here
the two material points that touched when the head stuck, one on the head and one on
the cup, are joined by a tangential spring of the contact's stiffness k_t, and the
friction force on the head is

    F_T = −k_t z_T,   |F_T| <= µ(|v_T|) F_N,

z_T the head point's displacement from the cup point projected on the contact's
tangent plane and µ the law's sliding coefficient (without ``tanh``).  Where the cap
binds the head slides: after each accepted step the cup point is dragged along so
that ``|z_T| = µ F_N/k_t`` (a return mapping, as in rate-independent plasticity), and
the head point moves to the present contact point.  Within a step the spring's
anchors are fixed, so the force is a function of the state and the step's error
estimate sees all of it.

The spring is opened where a contact starts (and wherever its anchors were lost) at
the force the regularised law gives there, so the force does not jump.  Its natural
frequency on the head, ``√(k_t/m)``, is at most the normal contact's (κ <= 1), and
the head's tangential damping (:func:`hipdyn.contact.law_kernels.tangential_damping_coefficient`)
damps it; in sliding the force depends on the slip speed only through µ.

Both kernels follow the kernel rule of :mod:`hipdyn.layout`: they take the records'
fields they read, nothing else.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def spring_extension(ex, ey, ez, r, mem, nx, ny, nz):
    """z_T [m]: the anchored head point's displacement from the anchored cup point, in the
    tangent plane of the unit normal n (pelvis frame; ``r`` the femur rotation)."""
    ahx, ahy, ahz = mem.anchor_head_x_m, mem.anchor_head_y_m, mem.anchor_head_z_m
    zx = ex + r[0, 0] * ahx + r[0, 1] * ahy + r[0, 2] * ahz - mem.anchor_cup_x_m
    zy = ey + r[1, 0] * ahx + r[1, 1] * ahy + r[1, 2] * ahz - mem.anchor_cup_y_m
    zz = ez + r[2, 0] * ahx + r[2, 1] * ahy + r[2, 2] * ahz - mem.anchor_cup_z_m
    zn = zx * nx + zy * ny + zz * nz
    return zx - zn * nx, zy - zn * ny, zz - zn * nz


@numba.njit(cache=True)
def stick_force(ex, ey, ez, r, mem, nx, ny, nz, stiffness_N_per_m, limit_N, out):
    """Write the spring's friction force on the head [N] into ``out`` (3,); return its size.

    ``−k_t z_T``, scaled down to ``limit_N`` (µ F_N) where it would exceed it.
    """
    zx, zy, zz = spring_extension(ex, ey, ez, r, mem, nx, ny, nz)
    size = stiffness_N_per_m * math.sqrt(zx * zx + zy * zy + zz * zz)
    g = -stiffness_N_per_m
    if size > limit_N:
        g *= limit_N / size
        size = limit_N
    out[0], out[1], out[2] = g * zx, g * zy, g * zz
    return size


@numba.njit(cache=True)
def update_anchors(y, head_radius_m, memory, scratch):
    """After an accepted step: open, hold or drag the spring's anchors (the observer's part).

    Out of contact the anchors are dropped.  A spring beyond ``µ F_N/k_t`` is returned to
    that length along z_T (the head slides); one within it is left (the head sticks).  A
    new spring carries the present regularised force ``F_T``: ``z_T = −F_T/k_t``.
    """
    mem, st = memory[0], scratch.state[0]
    r, nrm, vt = scratch.rotation, scratch.normal, scratch.slip_velocity_m_per_s
    fn, kt = st.normal_force_N, st.tangential_stiffness_N_per_m
    if fn <= 0.0 or st.penetration_m <= 0.0 or kt <= 0.0:
        mem.anchored = False
        return
    nx, ny, nz = nrm[0], nrm[1], nrm[2]
    if mem.anchored:
        zx, zy, zz = spring_extension(y[0], y[1], y[2], r, mem, nx, ny, nz)
        size = math.sqrt(zx * zx + zy * zy + zz * zz)
        reach = st.friction_limit_N / kt
        if size <= reach:
            return
        g = reach / size
    else:
        # the regularised force F_T = −µ_reg F_N v/|v| (µ_reg left in the state by the kernel)
        slip = st.slip_speed_m_per_s
        g = st.friction_coefficient * fn / (kt * slip) if slip > 0.0 else 0.0
        zx, zy, zz = vt[0], vt[1], vt[2]
    zx, zy, zz = g * zx, g * zy, g * zz
    qx, qy, qz = head_radius_m * nx, head_radius_m * ny, head_radius_m * nz
    mem.anchor_cup_x_m = y[0] + qx - zx
    mem.anchor_cup_y_m = y[1] + qy - zy
    mem.anchor_cup_z_m = y[2] + qz - zz
    mem.anchor_head_x_m = r[0, 0] * qx + r[1, 0] * qy + r[2, 0] * qz
    mem.anchor_head_y_m = r[0, 1] * qx + r[1, 1] * qy + r[2, 1] * qz
    mem.anchor_head_z_m = r[0, 2] * qx + r[1, 2] * qy + r[2, 2] * qz
    mem.anchored = True
