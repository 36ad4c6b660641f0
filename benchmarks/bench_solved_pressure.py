"""Benchmark: the worn-gap pressure of one measured cycle and one force table (issue 24).

The founding case on the ISO 14242-1 cycle: one warm-up and one measured
cycle of the dynamics give the kinematics (cached in ``--kin``); the surfaces
carry the depths of a result directory (``--worn DIR``: its ``wear_cup.npz``
and ``wear_head.npz``; default unworn).  Then, each timed on the CPU clock
(user + sys of this process):

* ``SolvedWear.cycle`` at the run's settings (48 cells, every 8th loaded row),
  its solves and iterations;
* ``build_table`` as the runner builds it (25 rows);
* the FFT convolutions of each (a count the machine's load does not move);
* with ``--check``: the same cycle and table solved to a tolerance of 1e-7,
  and the relative difference of the depth fields (largest depth, L1, volume)
  and of the table's log-approach values.

Run:  python benchmarks/bench_solved_pressure.py [--worn /tmp/runs/base_default] [--check]
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

from hipdyn.contact.halfspace import HalfSpaceSolver
from hipdyn.gait import iso14242_1
from hipdyn.params import Case
from hipdyn.simulate import Simulation
from hipdyn.wear.calibrated import build_table
from hipdyn.wear.solve_chains import solver_copy
from hipdyn.wear.solved import CycleKinematics, SolvedWear
from hipdyn.wear.surface import surfaces_for


def kinematics(case, gait, path: Path) -> CycleKinematics:
    """The measured cycle's kinematics (dynamics run once, rows cached in ``path``)."""
    if path.is_file():
        rows = np.load(path)["rows"]
    else:
        sim = Simulation(case, gait)
        sim.run_cycle()
        rows = sim.run_cycle().rows
        np.savez(path, rows=rows)
    return CycleKinematics.from_rows(rows, gait)


def worn_surfaces(case, worn: str | None):
    head, cup = surfaces_for(case)
    if worn:
        for surf in (head, cup):
            d = np.load(Path(worn) / f"wear_{surf.name}.npz")
            surf.depth_m = np.array(d["depth_m"], dtype=float)
    return head, cup


#: every half-space solver made so far (the copies the chains and table rows run on too)
SOLVERS: list = []
_init = HalfSpaceSolver.__init__


def _registered(self, *args, **kwargs):
    _init(self, *args, **kwargs)
    SOLVERS.append(self)


HalfSpaceSolver.__init__ = _registered


def convolutions() -> int:
    """FFT convolutions of all half-space solves so far (the deterministic cost measure)."""
    return sum(s.convolutions for s in SOLVERS)


def timed(fn):
    c0, w0, k0 = time.process_time(), time.perf_counter(), convolutions()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0, convolutions() - k0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worn", default=None, help="result directory whose depths to load")
    ap.add_argument("--kin", default="/tmp/hipdyn_bench_kin.npz", help="kinematics cache")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--check", action="store_true", help="compare with cold tight solves")
    ap.add_argument("--spacing", type=int, nargs="*", default=None, metavar="N",
                    help="only compare one cycle's depth increments solved every N rows "
                         "(solve groups of N rows, each reading its middle row's field) "
                         "with a solve at every row")
    opts = ap.parse_args()
    case = Case()
    gait = iso14242_1()
    kin = kinematics(case, gait, Path(opts.kin))
    head, cup = worn_surfaces(case, opts.worn)
    w = case.wear

    def fresh(**kw):
        return SolvedWear(case, head, cup, cells=w.contact_grid_cells,
                          solve_every=w.solve_every_rows, peak_force_N=gait.peak_force_N(), **kw)

    # a cycle moves its rows' placements (SolvedWear._track): every cycle here runs on its
    # own copy of the measured kinematics, so the timed cycles and the reference solve
    # the same states (until 2026-12-25 the reference ran one placement step later, and
    # the check reported that step, ~9 % L1, as the tolerance's error)
    solver = fresh()
    solver.cycle(copy.deepcopy(kin))        # the grid grows to the contact, kernels load
    if opts.spacing:
        return compare_spacings(solver, kin, opts.spacing, (cup, head))
    for _ in range(opts.repeat):
        solver._warm = solver._reach = None
        rows = copy.deepcopy(kin)           # copied outside the timed call
        cw, cpu, wall, conv = timed(lambda: solver.cycle(rows))  # noqa: B023
        s = cw.stats
        print(f"cycle: {cpu:.3f} s CPU {wall:.3f} s wall, {s['solves']} solves, "
              f"{s['mean_iterations']:.2f} iterations, {conv} FFT convolutions, half-width "
              f"{solver.half_width * 1e3:.3f} mm")
    for _ in range(opts.repeat):
        table, cpu, wall, conv = timed(lambda: build_table(solver, kin, rows=25))
        print(f"table: {cpu:.3f} s CPU {wall:.3f} s wall, {conv} FFT convolutions")
    if opts.check:
        ref = fresh()
        ref.half_width = solver.half_width
        ref.tol = 1e-7
        rows = copy.deepcopy(kin)
        cr, cpu, _, _ = timed(lambda: ref.cycle(rows))
        print(f"reference cycle (tolerance 1e-7): {cpu:.3f} s CPU")
        for surf in (cup, head):
            a, b = getattr(cw, f"{surf.name}_dh_m"), getattr(cr, f"{surf.name}_dh_m")
            volume = (a @ surf.areas_m2) / (b @ surf.areas_m2) - 1
            print(f"  {surf.name}: largest depth {a.max() / b.max() - 1:+.2e}, "
                  f"L1 {np.abs(a - b).sum() / np.abs(b).sum():.2e}, volume {volume:+.2e}")
        tr = build_table(ref, kin, rows=25)
        diff = np.abs(tr.log_approach - table.log_approach).max()
        print(f"  table: largest |Δ log δ| {diff:.2e}")
    return 0


def compare_spacings(grown: SolvedWear, kin, spacings: list[int], surfaces) -> int:
    """One cycle's depth increments solved every N rows against a solve at every row
    (each on its own copy of the kinematics and on the grid ``grown`` grew to)."""
    def cycle(every: int):
        solver = solver_copy(grown)
        solver.solve_every = every
        return timed(lambda: solver.cycle(copy.deepcopy(kin)))

    ref, cpu, _, _ = cycle(1)
    print(f"every row: {ref.stats['solves']} solves, {cpu:.2f} s CPU")
    for every in spacings:
        cw, cpu, _, _ = cycle(every)
        text = []
        for surf in surfaces:
            a, b = getattr(cw, f"{surf.name}_dh_m"), getattr(ref, f"{surf.name}_dh_m")
            volume = (a @ surf.areas_m2) / (b @ surf.areas_m2) - 1
            text.append(f"{surf.name}: largest depth {a.max() / b.max() - 1:+.2%}, "
                        f"L1 {np.abs(a - b).sum() / np.abs(b).sum():.2%}, volume {volume:+.2%}")
        print(f"every {every} rows: {cw.stats['solves']} solves, {cpu:.2f} s CPU; "
              + "; ".join(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
