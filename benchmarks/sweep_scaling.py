"""Sweep throughput on a local Dask cluster of 1 and of 2 worker processes.

Runs the same sweep (``--cases`` small founding-case variants differing in radial
clearance) twice through :func:`hipdyn.sweep.run_sweep`, once per cluster size,
and prints throughput in cases per minute and the speed-up of 2 workers over 1.

numba compiles the simulation kernels once per worker process (several seconds,
more when both workers compile at once).  Two figures are reported per cluster:

* warm: the workers first run a tiny case (:func:`hipdyn.sweep.warm_up_worker`),
  then the sweep alone is timed -- the steady throughput of a long sweep;
* cold: cluster start + compilation + sweep, everything a one-off
  ``hipdyn sweep`` of this size pays.

It also prints how busy the workers were during the sweep (sum of the case
times over workers x sweep time): the overhead of Dask and of the table
writing, which does not depend on how fast the machine runs each case; from it
the speed-up at equal case speed, 2 x busy(2 workers) / busy(1 worker).

Usage::

    python benchmarks/sweep_scaling.py [--cases 8] [--mesh-level 5] [--horizon 0.5] [--repeat 1]

The machine should be otherwise idle.  Because other processes on a 2-core
machine distort the ratio, the script also prints the load average around each
measurement and the machine's *parallel capacity* before and after: the
speed-up of two concurrent pure-Python busy loops over one (2.0 on an idle
2-core machine), and the speed-up two plain hipdyn processes (no Dask) get on
two of the cases -- a sweep cannot scale better than that.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def _spin(n: int) -> float:
    """Pure-Python busy loop of ``n`` iterations; its wall time [s]."""
    start = time.perf_counter()
    total = 0
    for i in range(n):
        total += i
    return time.perf_counter() - start


def parallel_capacity(n: int = 20_000_000) -> float:
    """How many cores this machine gives two CPU-bound processes right now (ideal 2.0).

    The same busy loop runs alone, then twice at once in two processes; other
    users' processes on a shared machine show up as a capacity below 2.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        pool.map(_spin, [1000, 1000])  # start both processes before timing
        alone = pool.apply(_spin, (n,))
        start = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        together = time.perf_counter() - start
    return 2.0 * alone / together


def _run_cases(cases) -> float:
    """Run ``cases`` one after another in this process (no Dask); wall time [s]."""
    from hipdyn.gait import load_gait
    from hipdyn.runner import run_case

    gait = load_gait("iso14242-1")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hipdyn-ceiling-") as tmp:
        for k, case in enumerate(cases):
            run_case(case, gait, Path(tmp) / str(k))
    return time.perf_counter() - start


def _warm(_) -> float:
    from hipdyn.sweep import warm_up_worker

    return warm_up_worker()


def hipdyn_ceiling(cases) -> float:
    """Speed-up two plain processes (no Dask) get on ``cases`` on this machine right now.

    Both processes compile first; then one runs ``cases`` alone, then both run
    them at the same time.  This is the most any scheduler can get out of the
    machine for this workload at this moment (memory bandwidth, shared caches
    and other users' processes all count).
    """
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(2) as pool:
        pool.map(_warm, [0, 1], chunksize=1)
        alone = pool.apply(_run_cases, (cases,))
        start = time.perf_counter()
        pool.map(_run_cases, [cases, cases], chunksize=1)
        together = time.perf_counter() - start
    return 2.0 * alone / together


def build_sweep(n_cases: int, mesh_level: int, horizon_Mc: float):
    """``n_cases`` frictionless founding-case variants, clearances 30-100 µm."""
    from hipdyn.sweep import sweep_from_dict

    step = 70.0 / max(n_cases - 1, 1)
    clearances = [round(30.0 + k * step, 3) for k in range(n_cases)]
    return sweep_from_dict({
        "name": "scaling",
        "base": {"friction": {"law": "none"},
                 "wear": {"mesh_level": mesh_level, "horizon_Mc": horizon_Mc,
                          "update_interval_Mc": 0.25}},
        "grid": {"geometry.radial_clearance_um": clearances},
    }, where="benchmark")


def measure(sweep, n_workers: int, out: Path) -> dict:
    """Cold and warm timings of ``sweep`` on a new local cluster of ``n_workers``."""
    from hipdyn.sweep import dask_client, run_sweep, warm_up_worker

    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    with dask_client(None, n_workers) as client:
        client.wait_for_workers(n_workers)
        t_up = time.perf_counter()
        # as ordinary tasks pinned one per worker (client.run would block the worker's
        # event loop for the whole compilation)
        workers = list(client.scheduler_info()["workers"])
        futures = [client.submit(warm_up_worker, workers=[w], allow_other_workers=False,
                                 pure=False) for w in workers]
        warm = dict(zip(workers, client.gather(futures), strict=True))
        t_warm = time.perf_counter()
        result = run_sweep(sweep, out, client=client, plots=False)
        t_done = time.perf_counter()
    if result.n_failed:
        errors = result.table.loc[result.table["status"] == "failed", "error"]
        raise SystemExit(f"{result.n_failed} benchmark cases failed:\n{errors.to_string()}")
    n = len(sweep.cases)
    sweep_s = t_done - t_warm
    cold_s = t_done - t0
    return {
        "workers": n_workers, "cases": n,
        "cluster_start_s": t_up - t0,
        "warm_up_s": t_warm - t_up,
        "warm_up_per_worker_s": sorted(round(v, 1) for v in warm.values()),
        "sweep_s": sweep_s,
        "cold_s": cold_s,
        "warm_cases_per_min": 60.0 * n / sweep_s,
        # cold: the same work from nothing, i.e. with the tiny warm-up cases counted as time
        "cold_cases_per_min": 60.0 * n / cold_s,
        "mean_case_wall_time_s": float(result.table["case_wall_time_s"].mean()),
        # share of the sweep's worker time spent inside cases: what Dask and the table
        # writing cost, independent of how fast the machine runs each case
        "busy_fraction": float(result.table["case_wall_time_s"].sum()) / (n_workers * sweep_s),
        "load_before": load0, "load_after": os.getloadavg()[0],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cases", type=int, default=8, help="cases in the sweep (default 8)")
    p.add_argument("--mesh-level", type=int, default=5, help="wear mesh level (default 5)")
    p.add_argument("--horizon", type=float, default=0.5,
                   help="wear horizon [Mc] per case, updates every 0.25 Mc (default 0.5)")
    p.add_argument("--repeat", type=int, default=1,
                   help="measure each cluster size this many times, alternating, and keep the "
                        "fastest (least disturbed by other processes); default 1")
    args = p.parse_args(argv)
    sweep = build_sweep(args.cases, args.mesh_level, args.horizon)
    print(f"sweep: {len(sweep.cases)} cases, frictionless founding case, mesh level "
          f"{args.mesh_level}, {args.horizon} Mc (updates every 0.25 Mc); "
          f"{os.cpu_count()} CPUs", flush=True)
    capacity = [parallel_capacity()]
    print(f"parallel capacity of the machine before: {capacity[0]:.2f} cores (ideal 2.00)",
          flush=True)
    runs: dict[int, list[dict]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="hipdyn-scaling-") as tmp:
        for k, n in enumerate([1, 2] * max(args.repeat, 1)):
            row = measure(sweep, n, Path(tmp) / f"run{k}-w{n}")
            runs[n].append(row)
            print(f"{n} worker(s): cluster {row['cluster_start_s']:.1f} s, warm-up "
                  f"{row['warm_up_s']:.1f} s (per worker {row['warm_up_per_worker_s']} s), "
                  f"sweep {row['sweep_s']:.1f} s, mean case {row['mean_case_wall_time_s']:.2f} "
                  f"s, workers busy {100 * row['busy_fraction']:.0f} % of the sweep; load "
                  f"{row['load_before']:.2f} -> {row['load_after']:.2f}", flush=True)
    capacity.append(parallel_capacity())
    print(f"parallel capacity of the machine after: {capacity[1]:.2f} cores", flush=True)
    ceiling = hipdyn_ceiling([c.case for c in sweep.cases[:2]])
    print(f"two plain hipdyn processes (no Dask) on 2 of these cases: {ceiling:.2f}x one",
          flush=True)
    # the fastest run of each size: interference from other processes only ever slows down
    rows = [min(runs[n], key=lambda r: r["sweep_s"]) for n in (1, 2)]
    one, two = rows
    warm_ratio = two["warm_cases_per_min"] / one["warm_cases_per_min"]
    cold_ratio = two["cold_cases_per_min"] / one["cold_cases_per_min"]
    print()
    print(f"{'workers':>7} {'warm cases/min':>15} {'cold cases/min':>15} {'cold total s':>13}")
    for r in rows:
        print(f"{r['workers']:>7} {r['warm_cases_per_min']:>15.2f} "
              f"{r['cold_cases_per_min']:>15.2f} {r['cold_s']:>13.1f}")
    print(f"speed-up 2 vs 1 worker: warm {warm_ratio:.2f}x, cold {cold_ratio:.2f}x "
          f"(target >= 1.8x warm: {'met' if warm_ratio >= 1.8 else 'NOT met'}); the machine "
          f"offered {min(capacity):.2f}-{max(capacity):.2f} cores to two busy processes")
    pairs = []
    for k, (a, b) in enumerate(zip(runs[1], runs[2], strict=True), start=1):
        pairs.append(b["warm_cases_per_min"] / a["warm_cases_per_min"])
        print(f"  pair {k}: warm {pairs[-1]:.2f}x (mean case {a['mean_case_wall_time_s']:.2f} s "
              f"with 1 worker, {b['mean_case_wall_time_s']:.2f} s with 2)")
    if len(pairs) > 1:
        print(f"  median of the pairs: {statistics.median(pairs):.2f}x")
    # what the sweep machinery delivers if each case ran as fast with 2 workers as with 1:
    # 2 x the ratio of worker busy fractions; other users' load cancels out
    ideal = 2.0 * two["busy_fraction"] / one["busy_fraction"]
    print(f"speed-up at equal case speed (Dask and table overhead only): {ideal:.2f}x; "
          f"the machine gave two plain hipdyn processes {ceiling:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
