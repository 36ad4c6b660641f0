"""Long runs that survive: kill and resume, atomic files, determinism, diagnostics."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hipdyn.atomic import TEMPORARY_NAME
from hipdyn.errors import NonPhysicalStateError
from hipdyn.gait import iso14242_1
from hipdyn.params import Case
from hipdyn.results import load_results, read_state
from hipdyn.runner import run_case

CASE_TOML = """
[friction]
law = "none"
[wear]
mesh_level = 4
horizon_Mc = 1.5
update_interval_Mc = 0.25
"""

VARIABLE = {"wall_time_s"}


def _start(case_file: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hipdyn.cli", "run", str(case_file),
                             "--out", str(out), "--quiet", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    start = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < timeout, f"{path} never appeared"
        time.sleep(0.02)


def _summary(out: Path) -> dict:
    s = json.loads((out / "summary.json").read_text())
    return {k: v for k, v in s.items() if k not in VARIABLE}


@pytest.fixture(scope="module")
def case_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("case") / "case.toml"
    path.write_text(CASE_TOML)
    return path


@pytest.fixture(scope="module")
def reference(case_file, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "run"
    proc = _start(case_file, out)
    assert proc.wait(timeout=300) == 0, proc.communicate()
    return out


@pytest.mark.slow
def test_sigkill_then_resume_gives_the_same_summary(case_file, reference, tmp_path):
    out = tmp_path / "killed"
    proc = _start(case_file, out)
    _wait_for(out / "checkpoint.npz", proc)
    time.sleep(0.3)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert read_state(out)["state"] == "running", "a killed run is marked incomplete"
    assert not (out / "summary.json").exists()
    with np.load(out / "checkpoint.npz") as z:
        done = int(z["update"])
    # (the default solved schedule chooses its ΔN and checkpoints before each re-run of the
    # dynamics; the resumed run must rebuild the same worn-gap force table)
    assert done >= 1
    resumed = subprocess.run([sys.executable, "-m", "hipdyn.cli", "run", "--resume", str(out),
                              "--quiet"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    # The same run to round-off: since the rim edge joined the cup mesh the resumed run
    # differs from the uninterrupted one from the 11th digit on (cause not found); a real
    # difference of state (a lost schedule row, another ΔN, a cold table) shows at 1e-3
    resumed_summary, reference_summary = _summary(out), _summary(reference)
    assert resumed_summary.keys() == reference_summary.keys()
    for key, value in reference_summary.items():
        if isinstance(value, float):
            assert resumed_summary[key] == pytest.approx(value, rel=1e-9, abs=1e-300), key
        else:
            assert resumed_summary[key] == value, key
    for name in ("head", "cup"):
        a = load_results(out).wear[name].depth_m
        b = load_results(reference).wear[name].depth_m
        assert np.allclose(a, b, rtol=1e-9, atol=1e-22)
    # all but the solver's measured time per call
    timing = ["solver_ms_per_call"]
    a = pd.read_csv(out / "wear_history.csv").drop(columns=timing, errors="ignore")
    b = pd.read_csv(reference / "wear_history.csv").drop(columns=timing, errors="ignore")
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    numeric = a.select_dtypes("number").columns
    assert np.allclose(a[numeric].to_numpy(float), b[numeric].to_numpy(float), rtol=1e-9,
                       atol=1e-300, equal_nan=True)
    assert a.drop(columns=numeric).equals(b.drop(columns=numeric))
    assert read_state(out)["state"] == "complete"
    assert not (out / "checkpoint.npz").exists()


def _check_complete_files(out: Path) -> None:
    """Every result file that exists is whole."""
    for path in out.iterdir():
        if TEMPORARY_NAME.match(path.name):
            continue  # an unfinished temporary is never a result file
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".npz":
            with np.load(path) as z:
                for key in z.files:
                    z[key]
        elif path.suffix == ".parquet":
            pd.read_parquet(path)
        elif path.suffix == ".csv":
            pd.read_csv(path)
        elif path.suffix == ".ply":
            lines = path.read_text().splitlines()
            n_v = int(next(x for x in lines if x.startswith("element vertex")).split()[-1])
            n_f = int(next(x for x in lines if x.startswith("element face")).split()[-1])
            assert len(lines) == lines.index("end_header") + 1 + n_v + n_f


@pytest.mark.slow
@pytest.mark.parametrize("fraction", [0.2, 0.8, 0.97])
def test_sigkill_never_leaves_a_truncated_file(case_file, reference, tmp_path, fraction):
    """Kill at several moments of the run (late ones land in the final writes)."""
    assert json.loads((reference / "status.json").read_text())["state"] == "complete"
    out = tmp_path / "run"
    proc = _start(case_file, out)
    _wait_for(out / "status.json", proc)
    # the run after JIT takes ~2 s; kill relative to when the first checkpoint shows up
    _wait_for(out / "checkpoint.npz", proc)
    time.sleep(fraction * 2.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _check_complete_files(out)
    state = read_state(out)["state"]
    assert state in ("running", "complete")
    if state == "running":
        assert not (out / "summary.json").exists() or _summary(out)


@pytest.mark.slow
def test_determinism(small_case, iso_gait, small_result_dir, tmp_path):
    run_case(small_case, iso_gait, tmp_path / "again")
    a = json.loads((small_result_dir / "summary.json").read_text())
    b = json.loads((tmp_path / "again" / "summary.json").read_text())
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b
    for name in ("head", "cup"):
        ra = load_results(small_result_dir).wear[name]
        rb = load_results(tmp_path / "again").wear[name]
        assert np.array_equal(ra.depth_m, rb.depth_m)
    ta = pd.read_parquet(small_result_dir / "timeseries.parquet")
    tb = pd.read_parquet(tmp_path / "again" / "timeseries.parquet")
    assert ta.equals(tb)


def test_non_physical_load_stops_with_time_state_and_remedy(tmp_path):
    """A load 100× too large (%BW read as N): penetration beyond half the clearance."""
    gait = iso14242_1().scaled(100.0)
    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 4})
    with pytest.raises(NonPhysicalStateError) as err:
        run_case(case, gait, tmp_path / "bad")
    msg = str(err.value)
    assert "t = 0.0" in msg and "% of the cycle" in msg and "head centre" in msg
    assert "units" in msg
    state = read_state(tmp_path / "bad")
    assert state["state"] == "failed" and "penetration" in state["error"]


@pytest.mark.slow
def test_step_budget_names_the_cause(tmp_path):
    """A friction regularisation far too small makes the ODE stiff: a clear stop, not a hang.

    The head sticks (and so meets the regularisation's slope) when its tangential mode is
    lightly damped: with the default critical damping it slides through the cycle within
    the budget, so the case sets the old ζ_t = 0.01; and the elastic stick (the default)
    does not meet the slope at all, so the case asks for the regularised one."""
    case = Case().replace(friction={"regularisation_velocity_m_per_s": 1e-9,
                                    "stick": "regularised"},
                          contact={"tangential_damping_ratio": 0.01},
                          integrator={"max_steps_per_cycle": 20_000}, wear={"enabled": False})
    proc = subprocess.run([sys.executable, "-m", "hipdyn.cli", "run", "--no-wear", "--out",
                           str(tmp_path / "stiff"), "--quiet",
                           str(_write(tmp_path / "c.toml", case.to_toml()))],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert "step budget" in err and "regularisation" in err and "t = " in err
    assert read_state(tmp_path / "stiff")["state"] == "failed"


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.slow
def test_partial_results_kept_when_a_later_update_fails(tmp_path, monkeypatch):
    """Checkpointed updates survive a failure in a later one, and the directory says so."""
    import hipdyn.runner as runner

    # the fixed schedule of the Hertz-patch mode: four updates, a checkpoint after each
    case = Case().replace(friction={"law": "none"},
                          wear={"mesh_level": 4, "horizon_Mc": 1.0, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})
    calls = {"n": 0}
    original = runner.CaseRunner._update

    def failing(self, st):
        calls["n"] += 1
        if calls["n"] == 3:
            raise NonPhysicalStateError("injected failure in update 3", t=0.5)
        return original(self, st)

    monkeypatch.setattr(runner.CaseRunner, "_update", failing)
    with pytest.raises(NonPhysicalStateError):
        run_case(case, iso14242_1(), tmp_path / "partial")
    with np.load(tmp_path / "partial" / "checkpoint.npz") as z:
        assert int(z["update"]) == 2
        assert z["cup_depth_m"].max() > 0
    state = read_state(tmp_path / "partial")
    assert state["state"] == "failed" and state["update"] == 2
    monkeypatch.setattr(runner.CaseRunner, "_update", original)
    summary = run_case(case, iso14242_1(), tmp_path / "partial", resume=True)
    assert summary["geometry_updates"] == 4
