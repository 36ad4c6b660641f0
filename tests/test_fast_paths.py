"""The fast paths of issue 24 against their references.

* the half-space solver's direct displacement updates (one FFT per iteration)
  against the solve that convolves at every step;
* the lazily built command line: the sub-commands it builds without importing
  their modules are the ones the full parser has.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hipdyn.contact.halfspace import HalfSpaceSolver

ESTAR = 200e9


def _dimpled_gap(n: int, dx: float) -> np.ndarray:
    """A conformal gap with an off-centre worn dimple (the contact set changes a lot)."""
    x = (np.arange(n) + 0.5 - n / 2) * dx
    xx, yy = np.meshgrid(x, x, indexing="ij")
    r = 0.014
    gap = (xx**2 + yy**2) / (2 * r) * 0.2
    gap -= 2e-6 * np.exp(-((xx - 0.8e-3) ** 2 + (yy + 0.5e-3) ** 2) / (2 * (0.7e-3) ** 2))
    return gap - gap.min()


@pytest.mark.parametrize("warm", [False, True])
def test_direct_update_equals_full_convolution(warm):
    n, dx = 40, 0.12e-3
    solver = HalfSpaceSolver(n, dx, ESTAR)
    gap = _dimpled_gap(n, dx)
    start = None
    if warm:
        # a warm start from another load and a shifted field: many cells leave and enter
        start = np.roll(solver.solve(gap, 900.0, tol=1e-8).pressure_Pa, 3, axis=0)
    fast = solver.solve(gap, 2500.0, warm=start, tol=1e-9, box=False)
    assert solver.direct_updates > 0
    ref = HalfSpaceSolver(n, dx, ESTAR).solve(gap, 2500.0, warm=start, tol=1e-9, direct=False,
                                              box=False)
    # the same iterates: the fields agree to round-off, not just to the tolerance
    assert fast.iterations == ref.iterations
    np.testing.assert_allclose(fast.pressure_Pa, ref.pressure_Pa, rtol=0,
                               atol=1e-9 * ref.pressure_Pa.max())
    assert fast.approach_m == pytest.approx(ref.approach_m, rel=1e-10, abs=0)
    # and the displacement the fast path carried equals a fresh convolution of its field
    w = solver.displacement(fast.pressure_Pa)
    gap_def = gap + w - fast.approach_m
    on = fast.pressure_Pa > 0
    assert np.abs(gap_def[on]).max() < 1e-3 * np.abs(w).max()
    assert gap_def[~on].min() > -1e-3 * np.abs(w).max()


@pytest.mark.parametrize("force", [300.0, 2500.0, 6000.0])
def test_box_solve_equals_whole_grid(force):
    """The solve on a box around the contact (guessed from the last solve) is the whole
    grid's, also when the guess misses the contact and the box must grow."""
    n, dx = 40, 0.12e-3
    gap = _dimpled_gap(n, dx)
    solver = HalfSpaceSolver(n, dx, ESTAR)
    start = solver.solve(gap, 200.0, tol=1e-9).pressure_Pa       # sets the box guess
    fast = solver.solve(gap, force, warm=start, tol=1e-9)
    # a guess far too small: a box of a few cells that has to grow
    solver._last = (1e-3 * fast.approach_m, force)
    grown = solver.solve(gap, force, warm=start, tol=1e-9)
    assert solver.box_misses > 0
    ref = HalfSpaceSolver(n, dx, ESTAR).solve(gap, force, warm=start, tol=1e-9, box=False)
    # the same problem solved to 1e-9: the fields agree to a few times the tolerance
    assert np.abs(fast.pressure_Pa - ref.pressure_Pa).sum() < 1e-7 * ref.pressure_Pa.sum()
    assert fast.approach_m == pytest.approx(ref.approach_m, rel=1e-7, abs=0)
    assert np.array_equal(fast.pressure_Pa > 0, ref.pressure_Pa > 0)
    assert np.abs(grown.pressure_Pa - ref.pressure_Pa).sum() < 1e-7 * ref.pressure_Pa.sum()
    assert grown.approach_m == pytest.approx(ref.approach_m, rel=1e-7, abs=0)


def test_lazy_parser_knows_every_command():
    from hipdyn.cli import _BUILT_IN, REGISTERED_COMMANDS, _command_of, build_parser

    full = build_parser()
    sub = next(a for a in full._actions if a.dest == "command")
    names = set(_BUILT_IN).union(*REGISTERED_COMMANDS.values())
    assert set(sub.choices) <= names
    assert _command_of(["--version"]) is None
    assert _command_of(["--verbose", "run", "--help"]) == "run"
    assert _command_of(["rnu"]) == "all"
    for name in sub.choices:
        one = build_parser(name)
        choices = next(a for a in one._actions if a.dest == "command").choices
        # the command, and only what its own module registers beside it
        assert name in choices and len(choices) <= 2


@pytest.mark.parametrize("argv", [["--version"], ["run", "--help"]])
def test_help_and_version_do_not_load_the_compiled_kernels(argv):
    """``hipdyn --version`` and ``hipdyn run --help`` (the case's defaults and the laws'
    registries) import neither numba nor scipy: numba alone cost 0.45 s of the 0.8 s that
    ``run --help`` took (the laws' registries and the wear registries the case validation
    read shared modules with their compiled kernels)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys\nfrom hipdyn.cli import main\nsys.argv = ['hipdyn', *sys.argv[1:]]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('LOADED', sorted(m for m in ('numba', 'scipy', 'pinocchio', 'coal')"
            " if m in sys.modules))")
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code, *argv], cwd=root, capture_output=True,
                         text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(root)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "LOADED []", out.stdout[-300:]


def test_grouped_rows_equal_every_row_within_the_quadrature(iso_gait):
    """Rows between two solves read the field together while the femur turns less than
    half a head node spacing (SolvedWear.group_rows; deposit.sphere_rows): against every
    row on its own, the worn volume of each surface within 0.1 %, its deepest node within
    0.5 % and the field within 1 % (L1; measured 0.04, 0.14 and 0.28 % on the head), the
    cup's peak pressures row by row to rounding."""
    from helpers import cycles_with_switch

    from hipdyn.params import Case
    from hipdyn.wear.solved import CycleKinematics

    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 5})
    kin = CycleKinematics.quasistatic(iso_gait, 1000, case.geometry.radial_clearance_m)
    (fast, head, cup), (ref, _, _) = cycles_with_switch(case, kin, "group_rows", cells=32,
                                                        solve_every=8)
    for name, surf in (("head_dh_m", head), ("cup_dh_m", cup)):
        a, b = getattr(fast, name), getattr(ref, name)
        assert not np.array_equal(a, b)          # the rows were grouped
        assert surf.areas_m2 @ a == pytest.approx(surf.areas_m2 @ b, rel=1e-3, abs=0), name
        assert a.max() == pytest.approx(b.max(), rel=5e-3, abs=0), name
        assert np.abs(a - b).sum() < 0.01 * np.abs(b).sum(), name
    np.testing.assert_allclose(fast.series["peak_pressure_Pa"], ref.series["peak_pressure_Pa"],
                               rtol=1e-12, atol=0)


def test_compiled_kernels_called_from_python_take_no_defaults():
    """A numba kernel called from Python with an argument left to its default takes
    numba's slow dispatch path at every call (0.27 ms against 3.5 µs for the deposit
    kernel: the rim rows of a 2-Mc microseparation run lost seconds to it), so the
    kernels Python calls have no defaults; those with one are called from compiled code
    only (listed here)."""
    import importlib
    import inspect
    import pkgutil

    import numba

    import hipdyn

    compiled_only = {"hipdyn.contact.law_kernels.viscous_damping_coefficient"}
    found = []
    for info in pkgutil.walk_packages(hipdyn.__path__, "hipdyn."):
        if info.name.startswith(("hipdyn.gait_data", "hipdyn.urdf")):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if isinstance(obj, numba.core.registry.CPUDispatcher) \
                    and obj.py_func.__module__ == info.name:
                defaults = [p for p in inspect.signature(obj.py_func).parameters.values()
                            if p.default is not inspect.Parameter.empty]
                if defaults:
                    found.append(f"{info.name}.{name}")
    assert found and set(found) <= compiled_only, found


def _pocketed_cycle(iso_gait, monkeypatch, threads: str, chains: int) -> tuple:
    """(cycle, solver): one solved cycle on a cup with a 6 µm pocket about the peak load."""
    from hipdyn.params import Case
    from hipdyn.wear import solve_chains
    from hipdyn.wear.solved import CycleKinematics, SolvedWear
    from hipdyn.wear.surface import surfaces_for

    monkeypatch.setenv("HIPDYN_THREADS", threads)
    monkeypatch.setattr(solve_chains, "CYCLE_CHAINS", chains)
    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 5})
    kin = CycleKinematics.quasistatic(iso_gait, 400, case.geometry.radial_clearance_m)
    head, cup = surfaces_for(case)
    p = kin.normal[int(np.argmax(kin.force_N))]
    phi = np.arccos(np.clip(cup.directions @ p, -1.0, 1.0))
    width = np.radians(30.0)
    cup.add_depth(np.where(phi < width, 6e-6 * (1.0 - (phi / width) ** 2) ** 2, 0.0))
    kin.centre_m = kin.normal * (case.geometry.radial_clearance_m + 6e-6)
    solver = SolvedWear(case, head, cup, cells=32, solve_every=8)
    return solver.cycle(kin), solver


def test_a_cycles_solve_chains_give_one_answer_on_any_thread_count(iso_gait, monkeypatch):
    """The chains are fixed: on one thread and on three (rows finishing out of order) the
    cycle's wear is the same to the last bit, with the same solve count."""
    one, s1 = _pocketed_cycle(iso_gait, monkeypatch, "1", 2)
    three, s3 = _pocketed_cycle(iso_gait, monkeypatch, "3", 2)
    for name in ("head_dh_m", "cup_dh_m", "head_slide_m", "cup_slide_m"):
        np.testing.assert_array_equal(getattr(one, name), getattr(three, name), err_msg=name)
    np.testing.assert_array_equal(one.series["approach_m"], three.series["approach_m"])
    assert s1.solves == s3.solves > 0


def test_a_chains_cold_start_changes_the_cycle_within_the_solver_tolerance(iso_gait,
                                                                          monkeypatch):
    """Two chains (the second's first solve cold) against one warm-started chain: the
    worn volumes within 1e-5, the deepest nodes within 5e-5, the fields within 2e-4 (L1;
    measured 2.5e-7, 4.7e-6 and 2.4e-5 on the cup); the solve count grows by at most the
    cold start's extra grid growths."""
    ref, s_ref = _pocketed_cycle(iso_gait, monkeypatch, "1", 1)
    two, s_two = _pocketed_cycle(iso_gait, monkeypatch, "2", 2)
    for name in ("head_dh_m", "cup_dh_m"):
        a, b = getattr(two, name), getattr(ref, name)
        assert not np.array_equal(a, b), name        # the second chain did start cold
        assert a.sum() == pytest.approx(b.sum(), rel=1e-5, abs=0), name
        assert a.max() == pytest.approx(b.max(), rel=5e-5, abs=0), name
        assert np.abs(a - b).sum() < 2e-4 * np.abs(b).sum(), name
    assert s_ref.solves <= s_two.solves <= s_ref.solves + 3


class _FailingSolver:
    """Stands in for SolvedWear: solves row j as (j, None, None), raises at ``bad``."""

    def __init__(self, bad: int):
        self.bad, self.half_width, self.solves, self.solve_seconds = bad, 1.0, 0, 0.0
        self._solver = self._warm = self._reach = None

    def solve(self, normal, rotation, force_N, grids):
        if int(force_N) == self.bad:
            raise FloatingPointError(f"row {self.bad}")
        self.solves += 1
        return int(force_N), None, None


@pytest.mark.parametrize("threads", ["1", "2"])
def test_a_failing_chain_hands_its_error_to_the_rows_reader(monkeypatch, threads):
    """A solve that raises in a chain: the rows it solved before are read, the failing
    row raises the chain's own error on the calling thread (no thread is left waiting),
    and so does closing; the other chain's rows are all there."""
    from types import SimpleNamespace

    from hipdyn.wear.solve_chains import RowFields

    monkeypatch.setenv("HIPDYN_THREADS", threads)
    rows = list(range(10))
    kin = SimpleNamespace(normal=np.zeros((10, 3)), rotation=np.zeros((10, 3, 3)),
                          force_N=np.arange(10.0))
    fields = RowFields(_FailingSolver(bad=2), kin, rows, None)
    assert 2 in fields and 11 not in fields
    assert fields[1][0] == 1
    with pytest.raises(FloatingPointError, match="row 2"):
        fields[2]
    with pytest.raises(FloatingPointError, match="row 2"):
        fields[3]                      # after the failure, the chain solved nothing more
    assert [fields[j][0] for j in range(5, 10)] == [5, 6, 7, 8, 9]
    with pytest.raises(FloatingPointError, match="row 2"):
        fields.close()


_GAIT_CSV = str(Path(__file__).resolve().parents[1] / "gait_data" / "iso14242-1.csv")


@pytest.mark.parametrize(("argv", "code", "stream", "text"), [
    (["--version"], 0, "stdout", "hipdyn"),
    (["gait", "show", "--gait", _GAIT_CSV], 0, "stdout", "ISO 14242-1:2002 walking"),
    (["gait", "show", "--gait", "no-such-gait.csv"], 2, "stderr", "hipdyn: error:"),
])
def test_console_exits_with_mains_code_after_flushing_and_exit_handlers(tmp_path, argv, code,
                                                                         stream, text):
    """The console script skips the interpreter's teardown (cli.console): its exit code is
    main's, what it printed reaches the pipe, and exit handlers still run (logging's are
    among them); ``python -m hipdyn`` is the same entry."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    prog = ("import atexit, sys\n"
            "atexit.register(lambda: print('EXIT-HANDLER-RAN', file=sys.stderr))\n"
            "atexit.register(lambda: print('EXIT-HANDLER-STDOUT'))\n"
            "sys.argv = ['hipdyn', *sys.argv[1:]]\n"
            "from hipdyn.cli import console\nconsole()\nprint('NOT REACHED')")
    # block-buffered output, as in a pipe without PYTHONUNBUFFERED: what is not flushed
    # before os._exit is lost
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    env["PYTHONPATH"] = str(root)
    out = subprocess.run([sys.executable, "-c", prog, *argv], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120, env=env)
    assert out.returncode == code, out.stderr
    assert text in getattr(out, stream)
    assert "EXIT-HANDLER-RAN" in out.stderr
    assert "EXIT-HANDLER-STDOUT" in out.stdout
    assert "NOT REACHED" not in out.stdout
    module = subprocess.run([sys.executable, "-m", "hipdyn", *argv], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120, env=env)
    assert module.returncode == code and text in getattr(module, stream)
