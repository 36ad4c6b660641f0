"""hipdyn: wear of artificial hip joints by spatial multibody dynamics.

Main entry points: :func:`hipdyn.runner.run_case` (simulate a case into a result
directory) and :func:`load_results` (read one back).
"""

__version__ = "0.1.0"

import os as _os

# One BLAS thread unless the user's environment asks for more (read when numpy loads its
# BLAS, so only when hipdyn is imported first, as by the command line): hipdyn's linear
# algebra is small (2 × 2 solves, products over a few thousand points), where OpenBLAS's
# threads mostly spin beside the main one.  Measured on the 2-core machine, the default
# run: 23.7 -> 19.1 s of CPU and 21.1 -> 19.5 s wall; a 2-Mc microseparation run 35.0 ->
# 27.9 s of CPU (23.6 -> 28.2 s wall: that one gains wall time from the threads)
for _name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")

# before any kernel is compiled: key numba's disk cache to the kernel sources
from hipdyn import jitcache as _jitcache  # noqa: E402  (after the BLAS setting)

_jitcache.activate()


def load_results(out_dir):
    """Read a result directory; see :func:`hipdyn.results.load_results`."""
    from hipdyn.results import load_results as _load

    return _load(out_dir)


__all__ = ["__version__", "load_results"]
