"""The worn-gap solves of a measured cycle, in chains that run side by side on threads.

A cycle's solves (the middle rows of its solve groups,
:func:`solve_groups`) depend on each other only through the warm start:
each starts from the previous solve's pressure and head centre, and the grid a solve grew
to carries on.  The solved field does not depend on where the iteration started, to the
solver's tolerance.  So the solve rows are cut into
:data:`CYCLE_CHAINS` runs of consecutive rows: each run is one warm-started chain on
its own copy of the solver, its first solve cold, and the chains run on
:func:`hipdyn.threads.solve_threads` threads (the solves' compiled kernels release
the GIL).  The cut is fixed, so a cycle gives the same fields on any number of
threads, and a resumed run repeats an uninterrupted one.  The wear itself (the nodes
reading the fields, in row order) stays on the calling thread, which reads each field as
soon as its chain has solved it (:class:`RowFields`): the deposits run beside the solves.
"""

from __future__ import annotations

import copy
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from hipdyn.threads import solve_threads

# the solvers here are hipdyn.wear.solved.SolvedWear, which imports this module: they
# are not annotated with it (the import would close a circle)

#: how many chains a cycle's solve rows are cut into.  A chain's first solve is cold
#: (about twice a warm one's iterations): two chains cost one such solve more per
#: cycle (of ~84 on the default run), and halve the solves' wall time on two cores
CYCLE_CHAINS = 2


def at_peak(values: np.ndarray, i_peak: int, owner: dict[int, int]) -> float:
    """A per-solve figure (contact radius, approach) at the peak-force row: its group's
    solve's (which may lie after the peak), else the last one before the peak (a rim row's
    approach is its own)."""
    j = owner.get(i_peak, i_peak)
    if values[j] != 0:
        return float(values[j])
    before = values[:i_peak + 1][values[:i_peak + 1] != 0]
    return float(before[-1]) if before.size else 0.0


def solve_groups(loaded: np.ndarray, edge: np.ndarray, every: int) -> dict[int, int]:
    """Each loaded sphere row's solve row: ``{row: the row whose solved field it reads}``.

    The loaded rows off the rim edge are cut into runs of consecutive rows (a rim episode or
    an unloaded row ends a run: the head bears elsewhere, or in another phase of the
    cycle, on either side of it), each run into groups of
    ``every`` rows, and each group reads the field solved at its middle row.  Held from
    the group's first row instead, a field lags the load by ``every/2`` rows on average,
    a bias of one sign through each loading and each unloading (the rows' pressure is
    scaled to their force, its shape is not).

    Parameters
    ----------
    loaded, edge : (m,) bool
        Rows carrying load; rows bearing on the rim edge (the band solver's).
    every : int
        Rows per group (>= 1).
    """
    owner: dict[int, int] = {}
    run: list[int] = []

    def close(rows: list[int]) -> None:
        for start in range(0, len(rows), every):
            group = rows[start:start + every]
            middle = group[(len(group) - 1) // 2]
            owner.update((j, middle) for j in group)
        rows.clear()

    for j in range(len(loaded)):
        if edge[j] or not loaded[j]:
            close(run)
        else:
            run.append(j)
    close(run)
    return owner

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


class RowFields:
    """The solved fields of a cycle's solve rows, handed over as their chains produce them.

    Every chain runs on a :func:`solver_copy` of ``solver`` (the first from its warm start);
    the solver itself is left to the calling thread until :meth:`close` hands it the
    chains' counts, their widest grid and the last chain's state.

    ``j in fields`` says whether row j is a solve row; ``fields[j]`` waits until its
    chain has solved it (the wear of the rows before it runs meanwhile on the calling
    thread), and raises what the chain raised if it failed before row j.  :meth:`close`
    waits for the chains and leaves ``solver`` in their final state.
    """

    def __init__(self, solver, kin, rows: list[int], grids):
        cuts = np.array_split(np.asarray(rows, dtype=np.int64), CYCLE_CHAINS)
        self._chains = [[int(j) for j in c] for c in cuts if len(c)]
        self._rows = set(int(j) for j in rows)
        self._done: dict[int, tuple] = {}
        self._ready = {j: threading.Event() for j in self._rows}
        self._errors: list[BaseException] = []
        self._solver = solver
        # every chain on a copy, the first continuing from the solver's own warm start: the
        # calling thread keeps the solver itself (its rim solves and counters) meanwhile
        self._solvers = [solver_copy(solver) for _ in self._chains]
        if self._solvers:
            first = self._solvers[0]
            first._solver, first._warm, first._reach = solver._solver, solver._warm, solver._reach
        self._kin, self._grids = kin, grids
        workers = solve_threads(len(self._chains))
        self._pool = None
        if workers == 1 or len(self._chains) <= 1:
            for chain, twin in zip(self._chains, self._solvers, strict=False):
                self._run(chain, twin)
        else:
            self._pool = ThreadPoolExecutor(workers, thread_name_prefix="hipdyn-cycle")
            for chain, twin in zip(self._chains, self._solvers, strict=True):
                self._pool.submit(self._run, chain, twin)   # _run hands over its errors

    def _run(self, chain: list[int], twin) -> None:
        kin = self._kin
        try:
            for j in chain:
                self._done[j] = twin.solve(kin.normal[j], kin.rotation[j], float(kin.force_N[j]),
                                           self._grids)
                self._ready[j].set()
        except BaseException as exc:   # handed to the row's reader, on the calling thread
            self._errors.append(exc)
        finally:
            for j in chain:            # nobody waits for a row its failed chain never solves
                self._ready[j].set()

    def __contains__(self, j: int) -> bool:
        return j in self._rows

    def __getitem__(self, j: int) -> tuple:
        self._ready[j].wait()
        if j not in self._done:
            raise self._errors[0]
        return self._done[j]

    def close(self) -> None:
        """Wait for the chains; the solver takes their counts, widest grid and last state."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._errors:
            raise self._errors[0]
        if not self._solvers:
            return
        solver, last = self._solver, self._solvers[-1]
        adopt(solver, self._solvers)
        if solver.half_width == last.half_width:
            # the next cycle (or row) warm-starts where the cycle's last solve ended
            solver._solver, solver._warm, solver._reach = last._solver, last._warm, last._reach
