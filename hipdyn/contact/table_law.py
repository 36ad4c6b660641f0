"""The compiled lookup of the worn-gap force table (the dynamics RHS reads it).

Kept apart from :mod:`hipdyn.wear.calibrated`, which builds the table on the
solver: the contact kernel imports only this small compiled module.  Table
layout: :func:`hipdyn.wear.calibrated.table_arrays`.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def _row_force(row, levels, norm, nx, ny, nz):
    """F_N [N] and δ [m] of one table row for the head-centre distance and direction."""
    dx, dy, dz = nx - row[0], ny - row[1], nz - row[2]
    s = (row[9] + row[10] * (row[3] * dx + row[4] * dy + row[5] * dz)
         + row[11] * (row[6] * dx + row[7] * dy + row[8] * dz))
    d = norm - s
    if d <= 0.0:
        return 0.0, d
    x = math.log(d)
    base = 12
    i = 0
    while i < levels - 2 and x > row[base + i + 1]:
        i += 1
    x0, x1 = row[base + i], row[base + i + 1]
    y0, y1 = row[base + levels + i], row[base + levels + i + 1]
    if x1 <= x0:
        # two levels at one approach (a solver's δ that did not grow with the load, seen
        # on a worn polyethylene cup): the larger force, not a division by zero
        return math.exp(max(y0, y1)), d
    return math.exp(y0 + (y1 - y0) / (x1 - x0) * (x - x0)), d


@numba.njit(cache=True)
def table_contact(t, period, ex, ey, ez, phase, rows, levels):
    """Elastic normal force F_N [N] and approach δ [m] of the table at time t (compiled).

    The form the dynamics kernel calls in place of ``δ = |e| − c_eff(n)`` and
    ``K δ^1.5`` (arrays from :func:`table_arrays`; ``levels`` = L).  Linear in phase
    between the two rows around t (periodic); the normal stays ``n = e/|e|``.
    """
    norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    if norm <= 0.0:
        return 0.0, -1.0
    nx, ny, nz = ex / norm, ey / norm, ez / norm
    ph = t - period * math.floor(t / period)
    m = phase.shape[0]
    j = 0
    while j < m and phase[j] < ph:
        j += 1
    i = j - 1
    if j == m:
        j = 0
    t0 = phase[i] - (period if i < 0 else 0.0)
    t1 = phase[j] + (period if j <= i and i >= 0 else 0.0)
    w = (ph - t0) / (t1 - t0) if t1 > t0 else 0.0
    w = min(max(w, 0.0), 1.0)
    f0, d0 = _row_force(rows[i], levels, norm, nx, ny, nz)
    f1, d1 = _row_force(rows[j], levels, norm, nx, ny, nz)
    return (1.0 - w) * f0 + w * f1, (1.0 - w) * d0 + w * d1
