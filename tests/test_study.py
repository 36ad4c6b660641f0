"""hipdyn study: closed-form indices through the whole pipeline, resumption, failures,
bad input, the result directory's rules, and a Dask cluster killed mid-study.

Tolerances (stated once): an index passes when it lies within its own bootstrap
confidence half-width (95 %) of the exact value *and* that half-width is below
``MAX_CONF`` (a test that any wide interval would pass could not fail).  The planted-bug
tests break one step (the ppf, the column order) and check the same checks fail.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm, spearmanr

from hipdyn.cli import main
from hipdyn.errors import CaseError, ResultsError
from hipdyn.study import FunctionEvaluator, run_study, study_from_dict
from hipdyn.study import design as design_module
from hipdyn.study.analytic import ISHIGAMI_S1, ISHIGAMI_ST, LinearModel, ishigami
from hipdyn.study.distributions import Choice, LogNormal, Normal, TruncNormal, Uniform

ROOT = Path(__file__).resolve().parents[1]
#: widest bootstrap half-width an index check accepts
MAX_CONF = 0.12
PI = math.pi


def ishigami_study(samples: int = 256, **extra) -> dict:
    return {"design": "sobol", "samples": samples, "seed": 3, "outputs": ["y"],
            "bootstrap_resamples": 200, **extra,
            "inputs": {f"x{i}": {"distribution": "uniform", "lower": -PI, "upper": PI}
                       for i in (1, 2, 3)}}


def index_misses(indices, exact: dict[str, tuple[float, float]]) -> list[str]:
    """The indices outside their bootstrap interval of the exact value (or too wide)."""
    misses = []
    for _, row in indices.iterrows():
        for col, value in zip(("S1", "ST"), exact[row["input"]], strict=True):
            conf = row[f"{col}_conf"]
            if not (abs(row[col] - value) <= conf and conf < MAX_CONF):
                misses.append(f"{row['input']} {col} = {row[col]:.3f} ± {conf:.3f}, exact "
                              f"{value:.3f}")
    return misses


def run_ishigami(tmp_path, samples=1024):
    study = study_from_dict(ishigami_study(samples), model="function")
    return run_study(study, tmp_path / "ishigami", evaluator=FunctionEvaluator(ishigami),
                     plots=False)


ISHIGAMI_EXACT = {f"x{i + 1}": (ISHIGAMI_S1[i], ISHIGAMI_ST[i]) for i in range(3)}

# ---- closed forms ----------------------------------------------------------------------


def test_ishigami_indices_within_their_intervals(tmp_path):
    result = run_ishigami(tmp_path)
    assert index_misses(result.indices, ISHIGAMI_EXACT) == []
    assert (result.indices["blocks_used"] == 1024).all()
    assert result.n_failed == 0 and result.n_run == 1024 * 5


def test_ishigami_catches_swapped_columns(tmp_path, monkeypatch):
    """Planted bug: the design's columns x1 and x3 swapped before the ppf."""
    real = design_module.design_points

    def swapped(study):
        X, U = real(study)
        return X, U[:, [2, 1, 0]]

    monkeypatch.setattr(design_module, "design_points", swapped)
    assert index_misses(run_ishigami(tmp_path).indices, ISHIGAMI_EXACT)


LINEAR = LinearModel({"a": 1.0, "b": -2.0, "c": 0.5})
SD = {"a": 1.0, "b": 0.8, "c": 3.0}


def run_linear(tmp_path):
    data = {"design": "sobol", "samples": 1024, "seed": 5, "outputs": ["y"],
            "bootstrap_resamples": 200,
            "inputs": {k: {"distribution": "normal", "mean": 10.0 * i, "sd": SD[k]}
                       for i, k in enumerate(SD)}}
    study = study_from_dict(data, model="function")
    return run_study(study, tmp_path / "linear", evaluator=FunctionEvaluator(LINEAR),
                     plots=False)


def linear_misses(result) -> list[str]:
    """Index misses, and sampled inputs whose mean or sd is off by more than 2 % of sd."""
    exact = {k: (s, s) for k, s in LINEAR.indices(SD).items()}
    misses = index_misses(result.indices, exact)
    for i, (k, sd) in enumerate(SD.items()):
        column = result.table[k].to_numpy(dtype=float)
        if abs(column.mean() - 10.0 * i) > 0.02 * sd or abs(column.std() - sd) > 0.02 * sd:
            misses.append(f"{k}: sampled mean {column.mean():.3f}, sd {column.std():.3f}")
    return misses


def test_linear_model_with_normal_inputs(tmp_path):
    """S_i = a_i² σ_i² / Σ a_j² σ_j² (here 0.172, 0.441, 0.387): checks the normal ppf."""
    result = run_linear(tmp_path)
    assert linear_misses(result) == []
    # the report names the drivers, largest ST first (0.441, 0.387, 0.172: all above
    # 25 % of the largest)
    import json

    from hipdyn.study.report import drivers

    keys = list(SD)
    study = study_from_dict({"design": "sobol", "samples": 4, "outputs": ["y"], "inputs": {
        k: {"distribution": "normal", "mean": 0.0, "sd": 1.0} for k in SD}}, model="function")
    found = drivers(study, result.indices)
    assert [r["input"] for r in found["y"]] == [keys[1], keys[2], keys[0]]
    saved = json.loads((tmp_path / "linear" / "study.json").read_text())
    assert saved["drivers"] == found
    page = (tmp_path / "linear" / "study.html").read_text()
    assert "What drives each output" in page and f"y: {keys[1]} (ST 0.4" in page


@pytest.mark.parametrize("wrong_ppf", [
    # the scale forgotten: every input gets sd 1, so S_i ∝ a_i² (the indices catch it)
    lambda self, u: self.mean + __import__("scipy.stats").stats.norm.ppf(u),
    # no inverse transform at all: u scaled by sd (the indices cannot tell; the moments do)
    lambda self, u: self.mean + self.sd * np.asarray(u),
])
def test_linear_model_catches_a_wrong_ppf(tmp_path, monkeypatch, wrong_ppf):
    """Planted bugs in the normal ppf."""
    monkeypatch.setattr(Normal, "ppf", wrong_ppf)
    assert linear_misses(run_linear(tmp_path))


def test_distributions_ppf():
    u = (np.arange(20000) + 0.5) / 20000
    assert np.allclose(Uniform(2, 4).ppf(u).mean(), 3.0, atol=1e-6)
    v = Normal(45, 7.6).ppf(u)
    assert abs(v.mean() - 45) < 1e-6 and abs(v.std() - 7.6) < 0.02
    t = TruncNormal(20, 9.6, -5, 45).ppf(u)
    assert t.min() >= -5 and t.max() <= 45
    ln = LogNormal(0.0, 0.5).ppf(u)
    assert abs(np.median(ln) - 1.0) < 1e-3
    picks = Choice(("coc-alumina", "mop-xlpe"), (1.0, 3.0)).ppf(u)
    assert abs(np.mean(picks == "mop-xlpe") - 0.75) < 1e-3


def test_morris_ranks_a_linear_model(tmp_path, monkeypatch):
    """Morris µ* of y = Σ a_i x_i with uniform inputs is |a_i| × (range) × the probability
    step (the grid's bins): the order of the inputs follows |a_i| σ_i, and σ = 0."""
    data = {"design": "morris", "samples": 12, "seed": 1, "outputs": ["y"],
            "bootstrap_resamples": 100,
            "inputs": {k: {"distribution": "uniform", "lower": 0.0, "upper": 1.0}
                       for k in ("a", "b", "c")}}
    study = study_from_dict(data, model="function")
    model = LinearModel({"a": 1.0, "b": -4.0, "c": 2.0})
    result = run_study(study, tmp_path / "m", evaluator=FunctionEvaluator(model), plots=False)
    ind = result.indices.set_index("input")
    # levels 4 → probability step 0.5 per Δ = 2/3 of the grid: µ* = |a| × 0.5 / (2/3)
    assert np.allclose(ind["mu_star"], [0.75, 3.0, 1.5], rtol=1e-9, atol=0)
    assert np.allclose(ind["sigma"], 0.0, atol=1e-9)
    # drivers: µ* at least 30 % of the largest (0.9): b (falling) and c (rising), not a
    from hipdyn.study import report

    monkeypatch.setattr(report, "DRIVER_SHARE", 0.3)
    found = report.drivers(study, result.indices)["y"]
    assert [(r["input"], r["sign"]) for r in found] == [("b", -1.0), ("c", 1.0)]
    assert report.drivers_text(study, {"y": found}) == ["y: b (µ* 3 ± 0, −), c (µ* 1.5 ± 0, +)"]


# ---- resumption and failures -----------------------------------------------------------


class Counting:
    def __init__(self, fail_above: float | None = None, stop_after: int | None = None):
        self.calls, self.fail_above, self.stop_after = 0, fail_above, stop_after

    def __call__(self, values):
        self.calls += 1
        if self.stop_after is not None and self.calls > self.stop_after:
            raise KeyboardInterrupt
        if self.fail_above is not None and values["x1"] > self.fail_above:
            raise ValueError(f"x1 = {values['x1']:.3f} out of range")
        return ishigami(values)


def test_resume_reuses_finished_samples(tmp_path):
    study = study_from_dict({**ishigami_study(), "design": "lhs", "samples": 40},
                            model="function")
    first = Counting(stop_after=15)
    with pytest.raises(KeyboardInterrupt):
        run_study(study, tmp_path / "s", evaluator=FunctionEvaluator(first), plots=False)
    again = Counting()
    result = run_study(study, tmp_path / "s", evaluator=FunctionEvaluator(again), plots=False)
    assert again.calls == 40 - 15 and result.n_reused == 15
    third = Counting()
    result = run_study(study, tmp_path / "s", evaluator=FunctionEvaluator(third), plots=False)
    assert third.calls == 0 and result.n_reused == 40
    # --force starts again
    forced = Counting()
    run_study(study, tmp_path / "s", evaluator=FunctionEvaluator(forced), force=True,
              plots=False)
    assert forced.calls == 40


def test_failed_samples_recorded_and_blocks_dropped(tmp_path):
    study = study_from_dict(ishigami_study(64), model="function")
    result = run_study(study, tmp_path / "f", evaluator=FunctionEvaluator(Counting(2.9)))
    failed = result.table[result.table["status"] == "failed"]
    assert len(failed) == result.n_failed > 0
    assert failed["error"].str.contains("out of range").all()
    row = result.indices.iloc[0]
    assert row["blocks_used"] + row["blocks_dropped"] == 64 and row["blocks_dropped"] > 0
    summary = json.loads((tmp_path / "f" / "study.json").read_text())
    assert summary["failed_rows"] == result.n_failed
    assert "dropped whole" in summary["failure_rule"]
    html = (tmp_path / "f" / "study.html").read_text()
    assert "Failed samples" in html and "data:image/png;base64" in html
    # a failure is retried on the next run (it is not a finished sample)
    retry = Counting(2.9)
    run_study(study, tmp_path / "f", evaluator=FunctionEvaluator(retry), plots=False)
    assert retry.calls == failed["sample"].nunique()


# ---- the result directory --------------------------------------------------------------


def test_foreign_file_refused_and_force_keeps_user_files(tmp_path):
    study = study_from_dict({**ishigami_study(), "design": "lhs", "samples": 8},
                            model="function")
    out = tmp_path / "o"
    out.mkdir()
    (out / "study.csv").write_text("mine\n")
    with pytest.raises(ResultsError, match="did not write"):
        run_study(study, out, evaluator=FunctionEvaluator(ishigami), force=True)
    (out / "study.csv").unlink()
    (out / "notes.txt").write_text("keep\n")
    run_study(study, out, evaluator=FunctionEvaluator(ishigami), plots=False)
    run_study(study, out, evaluator=FunctionEvaluator(ishigami), force=True, plots=False)
    assert (out / "notes.txt").read_text() == "keep\n"
    table = (out / "study.csv").read_text().splitlines()
    assert table[0].startswith("row,sample,status,error,reused,x1,x2,x3,y")
    assert len(table) == 9


# ---- bad input: one line, exit code 2 --------------------------------------------------

GOOD = """
design = "morris"
samples = 4
outputs = ["linear_wear_cup_um_per_Mc"]
[inputs."geometry.cup_inclination_deg"]
distribution = "normal"
mean = 45.0
sd = 7.6
"""


@pytest.mark.parametrize(("change", "expected"), [
    (("design = \"morris\"", "design = \"morris\"\nsampels = 3"), "did you mean 'samples'"),
    (("sd = 7.6", "sd = 0"), "sd = 0: the standard deviation must be above 0"),
    (("sd = 7.6", "sd = 7.6\nsdd = 1"), "did you mean 'sd'"),
    (("distribution = \"normal\"", "distribution = \"normall\""), "did you mean 'normal'"),
    (("distribution = \"normal\"\nmean = 45.0\nsd = 7.6",
      "distribution = \"truncnormal\"\nmean = 45.0\nsd = 7.6\nlower = 60\nupper = 30"),
     "truncation bounds inverted"),
    (("linear_wear_cup_um_per_Mc", "linear_wear_cup_um_per_mc"),
     "unknown output 'linear_wear_cup_um_per_mc'; did you mean 'linear_wear_cup_um_per_Mc'"),
    (("geometry.cup_inclination_deg", "geometry.cup_inclinaton_deg"), "did you mean"),
    (("design = \"morris\"\nsamples = 4", "design = \"sobol\"\nsamples = 6"), "power of 2"),
    (("geometry.cup_inclination_deg", "friction.law"), "use distribution = \"choice\""),
])
def test_bad_study_file_one_line_exit_2(tmp_path, capsys, change, expected):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*change))
    assert main(["study", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and expected in err, err
    assert not (tmp_path / "o").exists()


def test_example_study_files_load():
    from hipdyn.study import load_study

    for name in ("study_cup_placement.toml", "study_cup_placement_mop.toml"):
        study = load_study(ROOT / "examples" / name)
        assert len(study.inputs) >= 8 and study.design == "morris" and study.samples >= 10
        _, U = design_module.design_points(study)
        samples = study.make_samples(U)
        assert all(s.case is not None for s in samples), [s.error for s in samples if s.error]


# ---- slow: a real run's summary keys, a real cluster -----------------------------------


@pytest.mark.slow
def test_summary_outputs_match_a_real_run(tmp_path):
    """SUMMARY_OUTPUTS is the numeric keys of a wear run with microseparation."""
    from hipdyn.gait import load_gait
    from hipdyn.params import Case
    from hipdyn.report import is_number
    from hipdyn.runner import run_case
    from hipdyn.study.spec import SUMMARY_OUTPUTS

    case = Case().replace(run={"cycles": 1}, microseparation={"displacement_m": 2e-4},
                          wear={"mesh_level": 3, "horizon_Mc": 0.25,
                                "update_interval_Mc": 0.25, "warmup_cycles": 0,
                                "adaptive_interval": False})
    summary = run_case(case, load_gait("iso14242-1"), tmp_path / "r")
    assert set(SUMMARY_OUTPUTS) == {k for k, v in summary.items() if is_number(v)}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _cluster(port: int) -> list[subprocess.Popen]:
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}"}
    dask = [sys.executable, "-m"]
    procs = [subprocess.Popen([*dask, "distributed.cli.dask_scheduler", "--host",
                               "127.0.0.1", "--port", str(port), "--dashboard-address",
                               "127.0.0.1:0", "--no-show"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for _ in range(2):
        procs.append(subprocess.Popen(
            [*dask, "distributed.cli.dask_worker", f"tcp://127.0.0.1:{port}",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    return procs


RUNNER = textwrap.dedent("""
    import json, sys
    from dask.distributed import Client
    from hipdyn.study import FunctionEvaluator, run_study, study_from_dict
    from study_models import SlowIshigami
    data, out, address = json.loads(sys.argv[1]), sys.argv[2], sys.argv[3]
    with Client(address, timeout="20s") as client:
        client.wait_for_workers(2, timeout=60)
        ev = FunctionEvaluator(SlowIshigami(0.05), client=client)
        r = run_study(study_from_dict(data, model="function"), out, evaluator=ev, plots=False)
    print(json.dumps({"run": r.n_run, "reused": r.n_reused, "failed": r.n_failed}))
""")


@pytest.mark.slow
def test_study_on_scheduler_and_two_workers_resumes_after_the_scheduler_dies(tmp_path):
    """A Sobol study on `dask scheduler` + 2 `dask worker`s; the scheduler is killed
    mid-study; a new cluster finishes it, reusing every sample recorded before."""
    data = ishigami_study(64)
    out = tmp_path / "cluster"
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}"}
    port = _free_port()
    procs = _cluster(port)
    runner = subprocess.Popen([sys.executable, "-c", RUNNER, json.dumps(data), str(out),
                               f"tcp://127.0.0.1:{port}"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list((out / "samples").glob("part-*.json")):
            assert time.monotonic() < deadline and runner.poll() is None, runner.stderr.read()
            time.sleep(0.2)
        procs[0].send_signal(signal.SIGKILL)  # the scheduler dies mid-study
        try:
            # the client may wait long for a dead scheduler; what it recorded is what counts
            runner.wait(timeout=10)
        except subprocess.TimeoutExpired:
            runner.kill()
            runner.wait()
    finally:
        for p in procs:
            p.kill()
            p.wait()
    recorded = sum(len(json.loads(p.read_text())["samples"])
                   for p in (out / "samples").glob("*.json"))
    assert 0 < recorded < 64 * 5
    port = _free_port()
    procs = _cluster(port)
    try:
        done = subprocess.run([sys.executable, "-c", RUNNER, json.dumps(data), str(out),
                               f"tcp://127.0.0.1:{port}"], env=env, capture_output=True,
                              text=True, timeout=300)
    finally:
        for p in procs:
            p.kill()
            p.wait()
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout.strip().splitlines()[-1])
    assert counts["reused"] >= recorded > 0 and counts["run"] + counts["reused"] == 64 * 5
    summary = json.loads((out / "study.json").read_text())
    assert summary["failed_rows"] == 0


class FileWritingEvaluator(FunctionEvaluator):
    """Writes a side file per sample through the study's writer, as the case evaluator
    writes its scaled gaits, then interrupts the study after ``stop_after`` samples."""

    def __init__(self, stop_after: int | None = None):
        super().__init__(ishigami)
        self.stop_after = stop_after

    def evaluate(self, samples, study, writer):
        for k, (s, result) in enumerate(super().evaluate(samples, study, writer)):
            if self.stop_after is not None and k == self.stop_after:
                raise KeyboardInterrupt
            writer.write_text(f"gaits/{s.key}.csv", "side file\n")
            yield s, result


def test_side_files_stay_provably_hipdyns_across_an_interrupted_run(tmp_path):
    """Planted-bug guard: a second Manifest of the study folder (the evaluator's own
    ResultDir) lost these entries, and the resumed study refused its own files."""
    study = study_from_dict({**ishigami_study(), "design": "lhs", "samples": 6},
                            model="function")
    with pytest.raises(KeyboardInterrupt):
        run_study(study, tmp_path / "s", evaluator=FileWritingEvaluator(3), plots=False)
    result = run_study(study, tmp_path / "s", evaluator=FileWritingEvaluator(), plots=False)
    assert result.n_reused == 3 and len(list((tmp_path / "s" / "gaits").glob("*.csv"))) == 6


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# Proposed additions to tests/test_study.py (uses its imports: math, np, pytest,
# FunctionEvaluator, run_study, study_from_dict, design_module, ishigami_study, ishigami,
# LinearModel, Choice, LogNormal, TruncNormal, Uniform; plus the two imports below).


def test_percentiles_closed_form():
    """0, 1, ..., 100 and two failed samples: p_q = q, mean 50, sample sd √(101·102/12)."""
    y = np.concatenate([np.arange(101.0), [np.nan, np.inf]])
    (row,) = design_module.percentiles({"y": y})
    assert row["output"] == "y" and row["samples"] == 101
    assert row["mean"] == pytest.approx(50.0, rel=1e-12, abs=0)
    assert row["sd"] == pytest.approx(math.sqrt(101 * 102 / 12), rel=1e-12, abs=0)
    assert [k for k in row if k.startswith("p")] == ["p5", "p25", "p50", "p75", "p95"]
    for q in (5, 25, 50, 75, 95):
        assert row[f"p{q}"] == pytest.approx(float(q), rel=1e-12, abs=0), q


def test_lhs_rank_correlation_is_each_inputs_own_with_its_sign(tmp_path):
    """spearman_rho of each input is the rank correlation of that input's sampled values
    with the output (the ppf is monotone, so the same as of its coordinate)."""
    data = {"design": "lhs", "samples": 256, "seed": 2, "outputs": ["y"],
            "inputs": {k: {"distribution": "uniform", "lower": 0.0, "upper": 1.0}
                       for k in ("a", "b", "c")}}
    study = study_from_dict(data, model="function")
    model = LinearModel({"a": 1.0, "b": -4.0, "c": 2.0})
    result = run_study(study, tmp_path / "l", evaluator=FunctionEvaluator(model), plots=False)
    rho = result.indices.set_index("input")["spearman_rho"]
    for k in ("a", "b", "c"):
        expected = spearmanr(result.table[k].to_numpy(dtype=float),
                             result.table["y"].to_numpy(dtype=float)).statistic
        assert rho[k] == pytest.approx(expected, rel=1e-12, abs=1e-12), k
    # exact rank correlations ≈ a_i / √21: 0.22, −0.87, 0.44
    assert rho["b"] < -0.7 and rho["c"] > 0.2 and abs(rho["b"]) > abs(rho["c"]) > abs(rho["a"])


def test_an_analysis_runs_on_exactly_min_blocks():
    """Two complete samples of three (MIN_BLOCKS = 2) still give indices."""
    study = study_from_dict({"design": "lhs", "samples": 3, "outputs": ["y"], "inputs": {
        k: {"distribution": "uniform", "lower": 0.0, "upper": 1.0} for k in ("a", "b")}},
        model="function")
    X = np.array([[0.1, 0.9], [0.5, 0.2], [0.8, 0.4]])
    rows = design_module.analyse(study, X, {"y": np.array([1.0, 2.0, np.nan])})
    assert design_module.MIN_BLOCKS == 2
    assert [(r["blocks_used"], r["blocks_dropped"]) for r in rows] == [(2, 1), (2, 1)]
    assert rows[0]["spearman_rho"] == pytest.approx(1.0, rel=1e-9, abs=0)
    assert rows[1]["spearman_rho"] == pytest.approx(-1.0, rel=1e-9, abs=0)


def _interaction(values: dict) -> dict:
    return {"y": values["a"] * values["b"] + 3.0 * values["c"] ** 2}


def test_morris_indices_by_hand_at_six_levels(tmp_path):
    """y = a·b + 3c² at 6 levels (Δ = 0.6 of the grid): µ, µ*, σ from the elementary
    effects computed by hand from the design and the table, σ > 0 apart from µ*_conf."""
    data = {"design": "morris", "samples": 10, "seed": 4, "levels": 6, "outputs": ["y"],
            "bootstrap_resamples": 100,
            "inputs": {k: {"distribution": "uniform", "lower": 0.0, "upper": 1.0}
                       for k in ("a", "b", "c")}}
    study = study_from_dict(data, model="function")
    result = run_study(study, tmp_path / "m6", evaluator=FunctionEvaluator(_interaction),
                       plots=False)
    X, _ = design_module.design_points(study)
    y = result.table.sort_values("row")["y"].to_numpy(dtype=float)
    d = 3
    effects = {j: [] for j in range(d)}
    for t in range(len(y) // (d + 1)):
        for i in range(d):
            r = t * (d + 1) + i
            dx = X[r + 1] - X[r]
            j = int(np.argmax(np.abs(dx)))
            assert abs(abs(dx[j]) - 0.6) < 1e-12      # Δ = p / (2 (p - 1)) at p = 6
            effects[j].append((y[r + 1] - y[r]) / dx[j])
    ind = result.indices.set_index("input")
    for j, k in enumerate(("a", "b", "c")):
        ee = np.array(effects[j])
        assert ind.loc[k, "mu"] == pytest.approx(ee.mean(), rel=1e-9, abs=1e-12), k
        assert ind.loc[k, "mu_star"] == pytest.approx(np.abs(ee).mean(), rel=1e-9, abs=0), k
        assert ind.loc[k, "sigma"] == pytest.approx(ee.std(ddof=1), rel=1e-9, abs=0), k
        assert ind.loc[k, "sigma"] > 0.05
        assert ind.loc[k, "mu_star_conf"] != pytest.approx(ind.loc[k, "sigma"], rel=1e-6, abs=0)


def test_sobol_confidence_level_scales_the_half_widths(tmp_path):
    """The same bootstrap (same seed) at confidence 0.5 and 0.95: the half-widths scale by
    z(0.75) / z(0.975) exactly."""
    conf = {}
    for level in (0.95, 0.5):
        study = study_from_dict(ishigami_study(64, confidence=level), model="function")
        r = run_study(study, tmp_path / f"c{level}", evaluator=FunctionEvaluator(ishigami),
                      plots=False)
        conf[level] = r.indices[["S1_conf", "ST_conf"]].to_numpy(dtype=float)
    ratio = norm.ppf(0.75) / norm.ppf(0.975)
    np.testing.assert_allclose(conf[0.5], ratio * conf[0.95], rtol=1e-9, atol=0)


def test_truncnormal_quantiles_closed_form():
    """An asymmetric window: ppf(u) = m + s Φ⁻¹(Φ(α) + u (Φ(β) − Φ(α))), no mass piled on
    the bounds (clipping a normal would give the untruncated median 20 and put 15.9 % of
    the samples exactly on the lower bound)."""
    m, s, lo, hi = 20.0, 9.6, 10.0, 45.0
    a, b = norm.cdf((lo - m) / s), norm.cdf((hi - m) / s)
    u = np.array([0.01, 0.25, 0.5, 0.75, 0.99])
    expected = m + s * norm.ppf(a + u * (b - a))
    np.testing.assert_allclose(TruncNormal(m, s, lo, hi).ppf(u), expected, rtol=1e-9, atol=0)
    v = TruncNormal(m, s, lo, hi).ppf((np.arange(1000) + 0.5) / 1000)
    assert np.count_nonzero(v == lo) == 0 and v.min() > lo


def test_lognormal_quantiles_closed_form():
    """ln X ~ normal(mu, sigma): ppf(Φ(z)) = exp(mu + sigma z)."""
    z = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    got = LogNormal(0.5, 0.4).ppf(norm.cdf(z))
    np.testing.assert_allclose(got, np.exp(0.5 + 0.4 * z), rtol=1e-9, atol=0)


def test_choice_probabilities_of_three_weighted_values():
    u = (np.arange(20000) + 0.5) / 20000
    picks = Choice(("a", "b", "c"), (1.0, 2.0, 1.0)).ppf(u)
    for value, p in (("a", 0.25), ("b", 0.5), ("c", 0.25)):
        assert abs(np.mean(picks == value) - p) < 1e-3, value


def test_choice_on_an_edge_takes_the_next_value():
    """The index whose cumulative weight first exceeds u: u on an edge (Morris at 2 levels
    over 4 choices hits 0.25 and 0.75) takes the next value."""
    picks = Choice(("a", "b", "c", "d")).ppf(np.array([0.25, 0.5, 0.75]))
    assert list(picks) == ["b", "c", "d"]


def test_degenerate_distributions_are_refused():
    with pytest.raises(CaseError, match="must be below upper"):
        Uniform(1.0, 1.0)
    with pytest.raises(CaseError, match="the truncated normal is empty"):
        TruncNormal(0.0, 1.0, 40.0, 41.0)


def test_a_samples_gait_carries_the_samples_mass(tmp_path):
    """patient.body_mass_kg: the sample's gait is the base load scaled from the reference
    mass to the sample's, labelled with the sample's mass even when the base case gives its
    own gait.body_mass_kg (which relabelled the scaled load, so %BW figures were reported
    for the base patient)."""
    from types import SimpleNamespace

    from hipdyn.gait import iso14242_1
    from hipdyn.gait.options import gait_for_case
    from hipdyn.params import case_from_dict
    from hipdyn.study.run import _with_patient
    from hipdyn.study.spec import BODY_MASS_KEY

    class Writer:
        def write_text(self, rel, text):
            path = tmp_path / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)

    base = case_from_dict({"gait": {"body_mass_kg": 80.0}})
    sample = SimpleNamespace(case=base, values={BODY_MASS_KEY: 95.0}, key="k")
    case = _with_patient(sample, SimpleNamespace(reference_body_mass_kg=78.9), tmp_path,
                         Writer())
    gait = gait_for_case(case)
    assert gait.body_mass_kg == pytest.approx(95.0, rel=1e-12, abs=0)
    assert gait.peak_force_N() == pytest.approx(iso14242_1().peak_force_N() * 95.0 / 78.9,
                                                rel=1e-6, abs=0)
