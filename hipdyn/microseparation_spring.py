"""The microseparation rig's lateral spring and travel stop (compiled; the RHS calls it).

The spring's parameters, their validation and the summary's edge-loading keys are in
:mod:`hipdyn.microseparation`, which the case imports without numba.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def window_weight(phase, start, length, ramp):
    """w(φ) ∈ [0, 1]: the spring's phase window with C¹ smoothstep ramps.

    ``phase`` in cycle fractions (any real), ``start`` and ``length`` of the
    window, ``ramp`` the length of each ramp (2 ramp <= length).
    """
    x = (phase - start) % 1.0
    if x >= length:
        return 0.0
    if x < ramp:
        s = x / ramp
    elif x > length - ramp:
        s = (length - x) / ramp
    else:
        return 1.0
    return s * s * (3.0 - 2.0 * s)


#: the stop's damping is faded in over this much travel past d [m] (keeps F continuous)
STOP_DAMPING_FADE_M = 1e-6


@numba.njit(cache=True)
def spring_force(separation, rate, weight, d, k, mismatch, k_stop, c_stop):
    """The lateral force on the head [N] at separation s [m], its rate ṡ [m/s] and the
    window weight w.

    ``w k (m − s)`` up to the set displacement d; beyond it the stop adds the
    restoring ``−(k_stop x + c_stop min(1, x/x_f) ṡ)₊`` with ``x = s − d`` (at every
    phase: the stop is the rig's travel limit), continuous at s = d.
    """
    if separation <= d:
        return weight * k * (mismatch - separation)
    x = separation - d
    restoring = k_stop * x + c_stop * min(1.0, x / STOP_DAMPING_FADE_M) * rate
    restoring = restoring if restoring > 0.0 else 0.0
    return weight * k * (mismatch - d) - restoring


@numba.njit(cache=True)
def lateral_spring(t, separation, rate, period, start, length, ramp, d, k, mismatch, k_stop,
                   c_stop):
    """The spring's and the stop's lateral force on the head [N] at time t [s],
    separation s [m] and its rate ṡ [m/s]."""
    w = window_weight(t / period, start, length, ramp)
    if w == 0.0 and separation <= d:
        return 0.0
    return spring_force(separation, rate, w, d, k, mismatch, k_stop, c_stop)
