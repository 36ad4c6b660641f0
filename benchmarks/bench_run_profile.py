"""Benchmark: where the CPU of the default ``hipdyn run`` goes, part by part (issue 24).

Runs ``hipdyn run`` (default case unless ``--args`` says otherwise) of the
hipdyn tree ``--tree`` in a child process, each part's function wrapped in a
CPU timer (:func:`time.process_time`: user + sys of the process, so a job of
someone else on shared cores inflates it less than the wall time), and prints
the CPU and wall time of each part of the run (the modules holding the parts are imported
before ``main()``, so their import counts in the whole process, not in the
argument parser):

* the whole run (``main()``), and its wall time;
* start-up: importing ``hipdyn.cli``, building the argument parser;
* the worn-gap pressure of the measured cycles (``SolvedWear.cycle``) and, inside
  it and the tables, the half-space solves (``HalfSpaceSolver.solve``, count)
  and the box checks' FFT displacement evaluations (count; the iterations' own
  convolutions run inside the compiled loop and cannot be timed apart: the run's total
  of FFT convolutions and direct displacement updates is counted on the solvers);
* the calibrated force tables (``build_table``, count);
* the dynamics (``integrate_head``, calls);
* the run's end (``_finish``: impingement, film, files);
* the run's peak memory (the child's largest resident set);

then the CPU and wall of ``hipdyn --version`` and ``hipdyn run --help`` in
fresh processes, and what a ``run --no-wear --cycles 1`` costs beyond the simulation
time its summary reports.  The tree is passed explicitly so that the untouched original
and a working tree are measured the same way, one after the other, in one
sitting (``--tree /tmp/base --tree . --repeat 3``: the trees' runs alternated, each
part's min and median printed; on a shared machine whose speed drifts by 1.3x within
the hour, a single pair of runs says little, while the FFT convolution count, which
no load moves, is exact).  Measure warm: the first run in a fresh tree compiles the
kernels (its CPU is mostly numba's).

Run:  python benchmarks/bench_run_profile.py --tree . [--tree OTHER --repeat N]
      [--out DIR] [--args "run ..."]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: (label, module, attribute path): the parts of the run, CPU of each (a part called
#: inside another is also listed under it, e.g. the solves inside the tables)
PARTS = (
    ("worn-gap pressure of the measured cycles", "hipdyn.wear.solved", "SolvedWear.cycle"),
    ("calibrated force tables", "hipdyn.wear.schedule", "SolvedSchedule.contact_table"),
    ("half-space solves", "hipdyn.contact.halfspace", "HalfSpaceSolver.solve"),
    ("FFT displacement evaluations", "hipdyn.contact.halfspace",
     "HalfSpaceSolver.displacement"),
    ("dynamics (integrate_head)", "hipdyn.dynamics.stepper", "integrate_head"),
    ("dynamics set-up (Simulation, kernels from cache)", "hipdyn.simulate",
     "Simulation.__init__"),
    ("coal check of the worn cup", "hipdyn.wear.guards", "geometry_check"),
    ("wear-field files", "hipdyn.resultdir", "ResultDir.write_wear_field"),
    ("checkpoints", "hipdyn.resultdir", "ResultDir.write_checkpoint"),
    ("run's end (_finish)", "hipdyn.runner", "CaseRunner._finish"),
    ("building the argument parser", "hipdyn.cli", "build_parser"),
)

# The child wraps each part's function in a timer and rebinds every module global that
# held the original, so ``from x import f`` callers are timed too.  A timer costs ~1 µs a
# call: unlike cProfile it leaves the run's CPU as it is.  On the main thread a part's
# CPU is the process's (user + sys of all threads: the table's worker threads run while
# the main thread waits in the part); on a worker thread it is that thread's own, and
# the part is listed under the main thread's innermost part.  Wall time beside it.
_CHILD = r"""
import importlib, json, sys, threading, time
from collections import defaultdict
t0 = time.process_time(); w0 = time.perf_counter()
from hipdyn.cli import main
t_import = time.process_time() - t0
PARTS = PARTS_LIST
local, main_stack = threading.local(), []
cpu, walls, calls = defaultdict(float), defaultdict(float), defaultdict(int)
lock = threading.Lock()
def wrap(label, fn):
    def timed(*a, **k):
        on_main = threading.current_thread() is threading.main_thread()
        stack = main_stack if on_main else local.__dict__.setdefault("stack", [])
        where = stack[-1] if stack else (None if on_main or not main_stack else main_stack[-1])
        stack.append(label)
        clock = time.process_time if on_main else time.thread_time
        c, w = clock(), time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            dt, dw = clock() - c, time.perf_counter() - w
            stack.pop()
            if label not in stack:           # recursion: the outermost call only
                with lock:
                    keys = [label] + ([label + " | in " + where] if where is not None else [])
                    for key in keys:
                        cpu[key] += dt
                        walls[key] += dw
                        calls[key] += 1
    return timed
for label, mod, attr in PARTS:
    try:
        m = importlib.import_module(mod)
    except ImportError:
        continue
    owner_name, _, name = attr.rpartition(".")
    owner = getattr(m, owner_name, None) if owner_name else m
    if owner is None or not hasattr(owner, name):
        continue
    orig = getattr(owner, name)
    new = wrap(label, orig)
    setattr(owner, name, new)
    if not owner_name:
        for other in list(sys.modules.values()):
            if getattr(other, "__name__", "").startswith("hipdyn") and \
                    getattr(other, name, None) is orig:
                setattr(other, name, new)
# every half-space solver of the run, for its FFT convolution and direct-update counts
# (the iterations' own convolutions run inside the compiled loop, which no timer sees)
solvers = []
try:
    from hipdyn.contact import halfspace as _hs
    _init = _hs.HalfSpaceSolver.__init__
    def _counted(self, *a, **k):
        _init(self, *a, **k)
        solvers.append(self)
    _hs.HalfSpaceSolver.__init__ = _counted
except ImportError:
    pass
rc = main(ARGS)
cpu_all, wall = time.process_time() - t0, time.perf_counter() - w0
counts = {"FFT convolutions (all half-space solves)":
          sum(getattr(s, "convolutions", 0) for s in solvers),
          "direct displacement updates": sum(getattr(s, "direct_updates", 0) for s in solvers)}
import resource
# the child's peak resident memory (Linux reports kB): flat in horizon and update count?
rss_MB = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
json.dump({"rc": rc, "cpu": cpu_all, "wall": wall, "import": t_import, "counts": counts,
           "rss_MB": rss_MB,
           "parts": {k: [cpu[k], calls[k], walls[k]] for k in cpu}}, open(OUT, "w"))
"""


def _child_cpu(cmd: list[str], env: dict, cwd: str) -> tuple[float, float]:
    """CPU (user+sys of the child) and wall [s] of one command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - w0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime), wall


def _overhead(code: str, env: dict, tree: Path) -> tuple[float, float]:
    """A one-cycle no-wear run's cost beyond its own simulation: (CPU, wall) of the
    process less the ``wall_time_s`` its summary reports (issue 24's ≤ 1.5 s)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-c", code, "run", "--no-wear", "--cycles", "1",
               "--out", str(Path(tmp) / "r")]
        cpu, wall = _child_cpu(cmd, env, str(tree))
        sim = json.loads((Path(tmp) / "r" / "summary.json").read_text())["wall_time_s"]
    return cpu - sim, wall - sim


def profile_run(tree: Path, args: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "prof.json"
        code = (_CHILD.replace("PARTS_LIST", repr(PARTS)).replace("ARGS", repr(args))
                .replace("OUT", repr(str(out))))
        cpu, wall = _child_cpu([sys.executable, "-c", code], env, str(tree))
        data = json.loads(out.read_text())
    data["child_cpu"] = cpu
    data["child_wall"] = wall
    return data


def _measure(tree: Path, opts) -> tuple[dict, dict]:
    """One profiled run of ``tree``: (profile data, the run's summary)."""
    with tempfile.TemporaryDirectory() as tmp:
        # one result directory per tree: another version's results are not its to replace
        # (it refuses, and the summary read here would be the other tree's)
        out = str(Path(opts.out) / tree.name) if opts.out else str(Path(tmp) / "run")
        args = shlex.split(opts.args)
        if args and args[0] == "run":
            args += ["--out", out, "--force", "--quiet"]
        data = profile_run(tree, args)
        if data.get("rc"):
            raise SystemExit(f"bench_run_profile: {tree}: hipdyn {' '.join(args)} exited with "
                             f"{data['rc']}; nothing measured")
        summary = Path(out) / "summary.json"
        wear = json.loads(summary.read_text()) if summary.is_file() else {}
    return data, wear


def _report(tree: Path, runs: list[tuple[dict, dict]]) -> None:
    """Each part's CPU and wall: the value of one run, or min / median over several."""
    many = len(runs) > 1

    def fmt(values: list[float]) -> str:
        if not many:
            return f"{values[0]:8.2f}"
        return f"{min(values):8.2f} {statistics.median(values):8.2f}"

    head = "  min s   median" if many else "   CPU s"
    print(f"tree {tree}" + (f" ({len(runs)} runs, alternated)" if many else ""))
    print(f"{'part':<44} {head} {'calls':>8}   wall s")
    print(f"{'whole process (user+sys)':<44} {fmt([d['child_cpu'] for d, _ in runs])}   "
          f"wall {fmt([d['child_wall'] for d, _ in runs]).strip()} s")
    print(f"{'main()':<44} {fmt([d['cpu'] for d, _ in runs])}   "
          f"wall {fmt([d['wall'] for d, _ in runs]).strip()} s")
    print(f"{'importing hipdyn.cli':<44} {fmt([d['import'] for d, _ in runs])}")
    if all("rss_MB" in d for d, _ in runs):
        print(f"{'peak memory (max RSS), MB':<44} {fmt([d['rss_MB'] for d, _ in runs])}")
    first = runs[0][0]
    for key in sorted(first["parts"], key=lambda k: -first["parts"][k][0]):
        cpu = [d["parts"].get(key, [0.0, 0, 0.0])[0] for d, _ in runs]
        wall = [d["parts"].get(key, [0.0, 0, 0.0])[2] for d, _ in runs]
        print(f"{key:<44} {fmt(cpu)} {first['parts'][key][1]:8d} {fmt(wall)}")
    for key, count in first.get("counts", {}).items():
        print(f"{key:<44} {'':>8} {count:8d}")
    wear = runs[0][1]
    for key in ("linear_wear_cup_um_per_Mc", "linear_wear_head_um_per_Mc",
                "volumetric_wear_total_mm3_per_Mc", "rhs_evaluations"):
        if key in wear:
            print(f"{key:<44} {wear[key]:.6g}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", action="append", default=None,
                    help="hipdyn source tree to measure (repeat it to compare trees)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of each tree, alternated (min and median reported)")
    ap.add_argument("--out", default=None,
                    help="parent of the runs' result directories, one per tree named after it "
                         "(default: temporary)")
    ap.add_argument("--args", default="run", help="hipdyn arguments (default: 'run')")
    ap.add_argument("--no-startup", action="store_true", help="skip --version/--help timing")
    opts = ap.parse_args()
    trees = [Path(t).resolve() for t in (opts.tree or ["."])]
    runs: dict[Path, list] = {t: [] for t in trees}
    # alternated, so that a change of the shared machine's speed falls on every tree alike
    for _ in range(max(opts.repeat, 1)):
        for tree in trees:
            data, wear = _measure(tree, opts)
            runs[tree].append((data, wear))
    for tree in trees:
        _report(tree, runs[tree])
        if not opts.no_startup:
            env = dict(os.environ, PYTHONPATH=str(tree))
            # the tree's console entry (cli.console where it has one: it skips the
            # interpreter's teardown), as its 'hipdyn' script would call it
            code = ("import sys, hipdyn.cli as c; f = getattr(c, 'console', None)\n"
                    "sys.exit(f() if f else c.main())")
            for extra in (["--version"], ["run", "--help"]):
                best = min(_child_cpu([sys.executable, "-c", code, *extra], env, str(tree))
                           for _ in range(3))
                print(f"{'hipdyn ' + ' '.join(extra) + ' (best of 3)':<44} {best[0]:8.2f}   "
                      f"wall {best[1]:.2f} s")
            best = min(_overhead(code, env, tree) for _ in range(3))
            print(f"{'run --no-wear --cycles 1 beyond its wall_time_s':<44} {best[0]:8.2f}   "
                  f"wall {best[1]:.2f} s (best of 3)")
        print()
    return 0          # a run that failed has stopped the benchmark (_measure)


if __name__ == "__main__":
    sys.exit(main())
