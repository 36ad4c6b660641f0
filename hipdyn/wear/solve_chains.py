"""The worn-gap solves of a measured cycle, in chains that run side by side on threads.

A cycle's solves (every ``solve_every``-th loaded row off the rim) depend on each other
only through the warm start: each starts from the previous solve's pressure and head
centre, and the grid a solve grew to carries on.  The solved field does not depend on
where the iteration started, to the solver's tolerance.  So the solve rows are cut into
:data:`CYCLE_CHAINS` runs of consecutive rows: each run is one warm-started chain on
its own copy of the solver, its first solve cold, and the chains run on
:func:`hipdyn.threads.solve_threads` threads (the solves' compiled kernels release
the GIL).  The cut is fixed, so a cycle gives the same fields on any number of
threads, and a resumed run repeats an uninterrupted one.  The wear itself (the nodes
reading the fields, in row order) stays on the calling thread.
"""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hipdyn.threads import solve_threads

# the solvers here are hipdyn.wear.solved.SolvedWear, which imports this module: they
# are not annotated with it (the import would close a circle)

#: how many chains a cycle's solve rows are cut into.  A chain's first solve is cold
#: (about twice a warm one's iterations): two chains cost one such solve more per
#: cycle (of ~125 on the default run), and halve the solves' wall time on two cores
CYCLE_CHAINS = 2


def solver_copy(solver, tol: float | None = None):
    """A fresh copy of ``solver`` on its grid: its own half-space solver, no warm start,
    its own counters; the case, surfaces and rim are shared (read-only while solving)."""
    twin = copy.copy(solver)
    twin._solver, twin._warm, twin._reach = None, None, None
    twin.solves, twin.solve_seconds = 0, 0.0
    if tol is not None:
        twin.tol = tol
    return twin


def adopt(solver, used: list) -> None:
    """Take the copies' solve counts and the widest grid any of them grew to."""
    for twin in used:
        solver.solves += twin.solves
        solver.solve_seconds += twin.solve_seconds
    widest = max((twin.half_width for twin in used), default=0.0)
    if widest > solver.half_width:
        solver.half_width = widest
        solver._solver = None


def solve_rows(solver, kin, rows: list[int], grids) -> dict[int, tuple]:
    """{row: (grid, solution, head centre)} of :meth:`SolvedWear.solve` at each of ``rows``.

    The first chain continues from ``solver``'s own state and leaves it where its last
    solve was; every other chain runs on a :func:`solver_copy` of it.
    """
    cuts = np.array_split(np.asarray(rows, dtype=np.int64), CYCLE_CHAINS)
    chains = [[int(j) for j in c] for c in cuts if len(c)]
    if not chains:
        return {}
    solvers = [solver] + [solver_copy(solver) for _ in chains[1:]]
    start_width = solver.half_width
    for twin in solvers[1:]:
        twin.half_width = start_width

    def run(chain: list[int], twin) -> dict[int, tuple]:
        return {j: twin.solve(kin.normal[j], kin.rotation[j], float(kin.force_N[j]), grids)
                for j in chain}

    workers = solve_threads(len(chains))
    if workers == 1:
        parts = [run(c, s) for c, s in zip(chains, solvers, strict=True)]
    else:
        with ThreadPoolExecutor(workers, thread_name_prefix="hipdyn-cycle") as pool:
            parts = list(pool.map(run, chains, solvers))
    # the first chain's solver is the caller's own; the others lend it their counts and grid
    last = solvers[-1]
    adopt(solver, solvers[1:])
    if len(solvers) > 1 and solver.half_width == last.half_width:
        # the next cycle (or row) warm-starts where the cycle's last solve ended
        solver._solver, solver._warm, solver._reach = last._solver, last._warm, last._reach
    out: dict[int, tuple] = {}
    for part in parts:
        out.update(part)
    return out
