"""How many threads hipdyn's compiled solves may run on at once.

The worn-gap force table's rows and a cycle's solve chains
(:mod:`hipdyn.wear.solve_chains`) are independent solves whose compiled kernels release
the GIL, so they run side by side on threads.  The count is the CPUs this process may
use (its affinity mask), at most :data:`MAX_THREADS`, or the environment variable
``HIPDYN_THREADS`` when it is set (``1``: everything on the calling thread; a sweep's
local Dask workers get their share of the CPUs, the test suite's workers 1).
"""

from __future__ import annotations

import os

from hipdyn.errors import CaseError

#: most threads a table build uses (its rows come in tens; more threads than cores only
#: contend)
MAX_THREADS = 8
#: the environment variable that overrides the count
THREADS_ENV = "HIPDYN_THREADS"


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:             # macOS, Windows
        return max(os.cpu_count() or 1, 1)


def solve_threads(tasks: int) -> int:
    """Threads for ``tasks`` independent solves: never more than the tasks.

    Raises
    ------
    CaseError
        ``HIPDYN_THREADS`` is set but not a whole number ≥ 1.
    """
    text = os.environ.get(THREADS_ENV, "").strip()
    if text:
        try:
            count = int(text)
        except ValueError:
            count = 0
        if count < 1:
            raise CaseError(f"environment variable {THREADS_ENV}={text!r}: expected a whole "
                            "number of threads ≥ 1; unset it to use the CPUs available")
    else:
        count = min(available_cpus(), MAX_THREADS)
    return max(1, min(count, tasks))
