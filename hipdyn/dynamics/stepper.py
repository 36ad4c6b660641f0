"""The compiled RKF45 loop of the head problem, specialised so numba caches it on disk.

:func:`hipdyn.integrate.integrate` is the one embedded Runge–Kutta algorithm.
Called with the RHS and observer as arguments it cannot be cached (numba
cannot store a function that takes other functions), so every process used to
spend seconds compiling it.  Here the same algorithm is inlined into a
module-level function that names its RHS and observer directly: numba then
caches the whole loop once per context type (Hertz or foundation, with or
without wear, with or without a worn-gap table), and a new process loads it.
The cache folder is keyed to the source of every kernel module and what it
imports (:mod:`hipdyn.jitcache`), so an edit anywhere in the loop's kernels
selects a fresh folder: nothing to delete by hand.
"""

from __future__ import annotations

import numba

from hipdyn.dynamics.reduced import head_observer, head_rhs
from hipdyn.integrate import integrate_inline


@numba.njit(cache=True)
def integrate_head(ctx, t0, y, t_out, a, b, e, c, err_exp, atol, rtol, h0, h_max, h_min,
                   max_steps, counters):
    """:func:`hipdyn.integrate.integrate` with ``head_rhs`` and ``head_observer``.

    Arguments and returns as there, without ``rhs`` and ``observer``; ``ctx`` is a
    :class:`hipdyn.layout.HeadContext`.
    """
    return integrate_inline(head_rhs, head_observer, ctx, t0, y, t_out, a, b, e, c, err_exp,
                            atol, rtol, h0, h_max, h_min, max_steps, counters)
