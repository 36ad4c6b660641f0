"""Quasi-static mode: inertia-free, frictionless equilibrium with the same wear bookkeeping.

At every time step the contact force balances the applied load and gravity
exactly: the head sits along ``u = (m g − F_hip)/|m g − F_hip|`` at
``e = (c_eff(u) + δ) u`` with ``δ = (|m g − F_hip| / K)^(2/3)``; the head-centre
velocity is the central difference of that path.  Each state is handed to the
same observer as the dynamics (:func:`hipdyn.dynamics.head_observer`), so
sliding distance, time series and Archard wear are computed by identical code;
with damping and friction switched off the observer's contact force equals the
balanced load.  It is the fast cross-check of the dynamic frictionless case.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hipdyn.dynamics import effective_clearance, head_observer, prescribed_motion
from hipdyn.layout import P_GRAV, P_K, P_MASS


@numba.njit(cache=True)
def _equilibrium(t, P, coef, depth_cup, depth_head, scratch, e):
    prescribed_motion(t, P, coef, scratch)
    r, fhip = scratch[0], scratch[3]
    m = P[P_MASS]
    fx = m * P[P_GRAV] - fhip[0]
    fy = m * P[P_GRAV + 1] - fhip[1]
    fz = m * P[P_GRAV + 2] - fhip[2]
    f = math.sqrt(fx * fx + fy * fy + fz * fz)
    if f <= 0.0:
        e[0], e[1], e[2] = 0.0, 0.0, 0.0
        return
    ux, uy, uz = fx / f, fy / f, fz / f
    c_eff = effective_clearance(P, depth_cup, depth_head, r, ux, uy, uz)
    reach = c_eff + (f / P[P_K]) ** (2.0 / 3.0)
    e[0], e[1], e[2] = reach * ux, reach * uy, reach * uz


@numba.njit(cache=True)
def quasistatic_cycle(ctx, t0, period, n_steps, t_out):
    """March one cycle of equilibrium states; rows at the times ``t_out``.

    Returns the observer's status (0 = fine).
    """
    P, coef, depth_cup, depth_head, scratch = ctx[0], ctx[1], ctx[2], ctx[3], ctx[8]
    dt = period / n_steps
    y_old = np.zeros(6)
    y_new = np.zeros(6)
    e_a = np.zeros(3)
    e_b = np.zeros(3)
    j = 0
    for k in range(n_steps + 1):
        t = t0 + k * dt
        _equilibrium(t - 0.5 * dt, P, coef, depth_cup, depth_head, scratch, e_a)
        _equilibrium(t + 0.5 * dt, P, coef, depth_cup, depth_head, scratch, e_b)
        _equilibrium(t, P, coef, depth_cup, depth_head, scratch, y_new)
        for i in range(3):
            y_new[3 + i] = (e_b[i] - e_a[i]) / dt
        if k > 0:
            out = -1
            if j < t_out.size and abs(t - t_out[j]) < 0.25 * dt:
                out = j
                j += 1
            code = head_observer(t - dt, y_old, t, y_new, dt, out, ctx)
            if code != 0:
                return code
        for i in range(6):
            y_old[i] = y_new[i]
    return 0
