"""Sweeps: SWEEP.toml expansion and validation, case names, failure isolation, reruns,
and a real sweep on a local Dask cluster of two workers."""

from __future__ import annotations

import json
import logging
import math
import multiprocessing
import re
import time
from pathlib import Path

import pandas as pd
import pytest
from dask.distributed import LocalCluster

from hipdyn.cli import main
from hipdyn.couples import COUPLES
from hipdyn.errors import CaseError
from hipdyn.params import Case
from hipdyn.resultdir import ResultDir, write_json_atomic
from hipdyn.results import read_state
from hipdyn.sweep import (
    STATUS_COMPLETE,
    STATUS_FAILED,
    SweepCase,
    case_name,
    finished_row,
    load_sweep,
    parameter_keys,
    plot_metric,
    plotted_metrics,
    run_sweep,
    run_sweep_case,
    summary_columns,
    sweep_from_dict,
    sweep_table,
    value_in_case,
    write_sweep_outputs,
    write_table,
)

TINY = {"friction": {"law": "none"},
        "wear": {"mesh_level": 4, "horizon_Mc": 0.25, "update_interval_Mc": 0.25}}


def _sweep(grid=None, cases=None, base=None, root=".", **top):
    data = {"base": base if base is not None else {}, **top}
    if grid is not None:
        data["grid"] = grid
    if cases is not None:
        data["cases"] = cases
    return sweep_from_dict(data, where="test.toml", root=root)


def _error(exc_info) -> str:
    return str(exc_info.value)


# ---- expansion -------------------------------------------------------------------------

def test_grid_is_the_full_factorial_in_file_order():
    sweep = _sweep({"geometry.radial_clearance_um": [20, 50, 100],
                    "friction.law": ["none", "stribeck"]})
    assert sweep.keys == ("geometry.radial_clearance_um", "friction.law")
    assert len(sweep.cases) == 6
    got = [(c.params["geometry.radial_clearance_um"], c.params["friction.law"])
           for c in sweep.cases]
    assert got == [(20, "none"), (20, "stribeck"), (50, "none"), (50, "stribeck"),
                   (100, "none"), (100, "stribeck")]
    for c in sweep.cases:
        assert c.error == ""
        assert c.case.geometry.radial_clearance_m == pytest.approx(
            c.params["geometry.radial_clearance_um"] * 1e-6, rel=1e-15, abs=0)
        assert c.case.friction.law == c.params["friction.law"]
        # what is not swept stays at the founding case
        assert c.case.geometry.head_radius_m == 0.014


def test_nested_tables_and_quoted_dotted_keys_are_the_same_parameter():
    quoted = _sweep({"geometry.head_radius_mm": [14, 18]})
    nested = _sweep({"geometry": {"head_radius_mm": [14, 18]}})
    assert quoted.keys == nested.keys == ("geometry.head_radius_mm",)
    assert [c.case for c in quoted.cases] == [c.case for c in nested.cases]
    assert [c.case.geometry.head_radius_m for c in nested.cases] == pytest.approx([0.014, 0.018],
                                                                                  rel=1e-6, abs=0)


def test_base_layers_and_grid_override_in_order():
    sweep = _sweep({"geometry.radial_clearance_um": [30]},
                   base={"wear": {"horizon_Mc": 1.0}, "geometry": {"radial_clearance_m": 8e-5}})
    (case,) = [c.case for c in sweep.cases]
    assert case.wear.horizon_Mc == 1.0  # from [base]
    # grid wins over [base]
    assert case.geometry.radial_clearance_m == pytest.approx(30e-6, rel=1e-6, abs=0)


def test_base_file_is_read_relative_to_the_sweep(tmp_path):
    (tmp_path / "b.toml").write_text("[geometry]\nhead_radius_mm = 16\n[wear]\nmesh_level = 5\n")
    (tmp_path / "s.toml").write_text('[base]\nfile = "b.toml"\nwear.mesh_level = 4\n'
                                     '[grid]\n"friction.law" = ["none", "ambrosio"]\n')
    sweep = load_sweep(tmp_path / "s.toml")
    assert sweep.name == "s"
    assert "[grid]" in sweep.source
    for c in sweep.cases:
        assert c.case.geometry.head_radius_m == pytest.approx(0.016,
                                                              rel=1e-6, abs=0)  # from the base file
        assert c.case.wear.mesh_level == 4  # [base] table over the base file


def test_cases_list_is_crossed_with_the_grid_and_a_couple_replaces_material():
    sweep = _sweep({"geometry.radial_clearance_um": [40, 80]},
                   cases=[{"label": "coc"},
                          {"label": "mom", "material.couple": "mom-cocrmo"},
                          {"label": "mom-k", "material": {"couple": "mom-cocrmo",
                                                          "wear_factor_mm3_per_N_m": 5e-8}}],
                   base={"material": {"head_youngs_modulus_GPa": 300}})
    assert sweep.keys == ("material.couple", "material.wear_factor_mm3_per_N_m",
                          "geometry.radial_clearance_um")
    assert len(sweep.cases) == 6
    by_label = {c.name.split("__")[0]: c.case for c in sweep.cases}
    assert by_label["coc"].material.head_youngs_modulus_Pa == 300e9  # the base's override
    # a swept couple brings its own elastic constants, as --couple does
    assert by_label["mom"].material.head_youngs_modulus_Pa == 210e9
    assert by_label["mom"].material.wear_factor_m2_per_N == pytest.approx(
        COUPLES["mom-cocrmo"].material.cup_wear_factor_m2_per_N, rel=1e-12, abs=0)
    assert by_label["mom-k"].material.wear_factor_m2_per_N == pytest.approx(5e-17, rel=1e-6,
                                                                            abs=0)
    assert sweep.cases[0].name == "coc__geometry.radial_clearance_um-40"


def test_gait_is_sweepable_by_name_and_by_csv_relative_to_the_sweep(tmp_path):
    src = Path(__file__).resolve().parents[1] / "gait_data" / "iso14242-1.csv"
    (tmp_path / "walk.csv").write_text(src.read_text())
    sweep = _sweep({"gait": ["iso14242-1:2014", "walk.csv"]}, root=tmp_path)
    named, csv = (c.case for c in sweep.cases)
    assert (named.gait.name, named.gait.file) == ("iso14242-1:2014", "")
    assert csv.gait.file == str((tmp_path / "walk.csv").resolve())
    # a path in the name becomes a hash-suffixed, filesystem-safe directory name
    assert re.fullmatch(r"gait-walk~[0-9a-f]{8}", sweep.cases[1].name)


def test_impossible_combination_becomes_a_failed_case_not_an_error():
    sweep = _sweep({"geometry.radial_clearance_um": [50, -5]})
    ok, bad = sweep.cases
    assert ok.case is not None and ok.error == ""
    assert bad.case is None
    assert "radial_clearance" in bad.error and "must be > 0" in bad.error
    assert "geometry.radial_clearance_um = -5" in bad.error  # says which case


# ---- validation ------------------------------------------------------------------------

@pytest.mark.parametrize(("grid", "expected"), [
    ({"geometry.radial_clearence_um": [20]},
     "unknown parameter 'geometry.radial_clearence_um'; did you mean "
     "'geometry.radial_clearance_um'?"),
    ({"radial_clearance_um": [20]},
     "unknown parameter 'radial_clearance_um'; did you mean 'geometry.radial_clearance_um'?"),
    ({"frction.law": ["none"]}, "unknown parameter 'frction.law'; did you mean 'friction.law'?"),
    ({"friction.law": ["none", "stribek"]},
     "friction.law: unknown value 'stribek'; did you mean 'stribeck'?"),
    ({"material.couple": ["mom-cocrm"]}, "did you mean 'mom-cocrmo'?"),
    ({"geometry.radial_clearance_um": 20}, "geometry.radial_clearance_um: expected a non-empty "
                                           "list of values"),
    ({"geometry.radial_clearance_um": []}, "expected a non-empty list"),
    ({"geometry.radial_clearance_um": [20, "wide"]}, "geometry.radial_clearance_um: expected a "
                                                     "number, got 'wide'"),
    ({"wear.mesh_level": [4, 4.5]}, "wear.mesh_level: expected a whole number, got 4.5"),
    ({"geometry.radial_clearance_um": [20, 20.0]}, "value 20.0 is listed twice"),
    ({"geometry.radial_clearance_um": [20], "geometry.radial_clearance_m": [1e-4]},
     "set the same parameter"),
    ({"gait": ["iso14242-2"]}, "unknown gait 'iso14242-2'; did you mean 'iso14242-1'?"),
])
def test_bad_grid_names_the_key_and_what_to_do(grid, expected):
    with pytest.raises(CaseError) as exc:
        _sweep(grid)
    assert expected in _error(exc)
    assert _error(exc).startswith("test.toml: [grid]")


def test_bad_top_level_and_base_keys():
    with pytest.raises(CaseError, match="unknown top-level key 'grids'; did you mean 'grid'"):
        sweep_from_dict({"grids": {}}, "s.toml")
    with pytest.raises(CaseError, match=r"belong under \[base\], e.g. \[base.wear\]"):
        sweep_from_dict({"wear": {"horizon_Mc": 1}}, "s.toml")
    with pytest.raises(CaseError, match=r"\[base\]: unknown parameter 'wear.horizon_mc'; did "
                                        "you mean 'wear.horizon_Mc'"):
        sweep_from_dict({"base": {"wear": {"horizon_mc": 1}}}, "s.toml")
    with pytest.raises(CaseError, match=r"\[base\]: .*must be > 0"):
        sweep_from_dict({"base": {"geometry": {"head_radius_mm": -1}}}, "s.toml")
    with pytest.raises(CaseError, match="in both"):
        sweep_from_dict({"grid": {"friction.law": ["none"]},
                         "cases": [{"friction.law": "stribeck"}]}, "s.toml")
    with pytest.raises(CaseError, match="label 'a' is used twice"):
        sweep_from_dict({"cases": [{"label": "a"}, {"label": "a", "run.cycles": 2}]}, "s.toml")


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(CaseError, match="no such sweep file"):
        load_sweep(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid]\n'friction.law' = [none]\n")
    with pytest.raises(CaseError, match=r"bad.toml: not valid TOML: .*line 2"):
        load_sweep(bad)
    missing_base = tmp_path / "mb.toml"
    missing_base.write_text('base = "nowhere.toml"\n')
    with pytest.raises(CaseError, match=r"nowhere\.toml: no such case file"):
        load_sweep(missing_base)


def test_parameter_keys_cover_aliases():
    keys = set(parameter_keys())
    assert {"gait", "geometry.radial_clearance_m", "geometry.radial_clearance_um",
            "material.wear_factor_mm3_per_N_m", "friction.stribeck_velocity_mm_per_s",
            "body.mass_g"} <= keys


# ---- names -----------------------------------------------------------------------------

def test_case_names_are_stable_safe_and_distinct():
    a = case_name({"geometry.radial_clearance_um": 20, "friction.law": "none"})
    assert a == "geometry.radial_clearance_um-20__friction.law-none"
    assert case_name({"geometry.radial_clearance_um": 20, "friction.law": "none"}) == a
    assert case_name({"friction.static_coefficient": 0.1}) == "friction.static_coefficient-0.1"
    assert case_name({"x.y": 2.0}) == "x.y-2"
    assert case_name({}) == "base"
    odd = [case_name({"gait.name": "a b"}), case_name({"gait.name": "a/b"}),
           case_name({"gait.name": "a_b"})]
    assert len(set(odd)) == 3
    assert odd[2] == "gait.name-a_b"  # nothing replaced: no hash
    for name in odd:
        assert re.fullmatch(r"[A-Za-z0-9._+~-]+", name)
    long = case_name({f"k.p{i}": i for i in range(40)})
    assert len(long) <= 129 and re.search(r"~[0-9a-f]{8}$", long)


# ---- single-case mechanics (no cluster) ------------------------------------------------

def test_a_crashing_case_is_recorded_with_its_traceback(tmp_path):
    out = tmp_path / "c"
    row = run_sweep_case({"name": "c", "dir": str(out), "case": None, "record": {"x": 1}})
    assert row["status"] == STATUS_FAILED
    assert row["error"].startswith("AttributeError:")
    state = read_state(out)
    assert state["state"] == "failed" and state["error"] == row["error"]
    assert "Traceback" in state["traceback"]


def test_finished_row_needs_complete_state_and_the_same_inputs(tmp_path, small_case):
    sc = SweepCase("c", {"wear.mesh_level": 5}, small_case)
    out = tmp_path / "c"
    write_json_atomic(out / "sweep_case.json", sc.record())
    write_json_atomic(out / "summary.json", {"peak_contact_force_N": 3000.0})
    ResultDir(out).set_state("running")
    assert finished_row(out, sc) is None
    ResultDir(out).set_state("complete")
    assert finished_row(out, sc)["peak_contact_force_N"] == 3000.0
    changed = SweepCase("c", sc.params, small_case.replace(wear={"horizon_Mc": 1.0}))
    assert finished_row(out, changed) is None


# ---- a real sweep on a local cluster ---------------------------------------------------

def _children():
    """Live child processes, except multiprocessing's resource tracker (started with the
    first spawned process, it lives as long as this interpreter by design)."""
    import psutil

    out = []
    for p in psutil.Process().children(recursive=True):
        try:
            if p.status() == psutil.STATUS_ZOMBIE or "resource_tracker" in " ".join(p.cmdline()):
                continue
        except psutil.NoSuchProcess:
            continue
        out.append(p)
    return out


def _wait_no_children(timeout_s: float = 15.0):
    deadline = time.monotonic() + timeout_s
    while _children() and time.monotonic() < deadline:
        time.sleep(0.2)
    multiprocessing.active_children()  # reap
    return _children()


@pytest.fixture(scope="module")
def real_sweep(tmp_path_factory):
    """Two tiny cases that run, two with an impossible clearance, two whose gait CSV is
    broken (they fail on the worker), on a LocalCluster of 2 workers."""
    root = tmp_path_factory.mktemp("sweep")
    (root / "broken.csv").write_text("# not a gait\ntime_s,flexion_deg\n0,1\n")
    (root / "tiny.toml").write_text(
        'name = "tiny"\n'
        '[base]\nfriction.law = "none"\nwear.mesh_level = 4\nwear.horizon_Mc = 0.25\n'
        'wear.update_interval_Mc = 0.25\n'
        '[grid]\n"geometry.radial_clearance_um" = [20, 50, -5]\n'
        'gait = ["iso14242-1", "broken.csv"]\n')
    sweep = load_sweep(root / "tiny.toml")
    assert not _children()
    start = time.perf_counter()
    # an existing cluster, reached by its address as with --scheduler
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL) as cluster:
        result = run_sweep(sweep, root / "out", scheduler=cluster.scheduler_address)
    elapsed = time.perf_counter() - start
    leftovers = _wait_no_children()
    return sweep, result, elapsed, leftovers, root


@pytest.mark.slow
def test_real_sweep_runs_the_good_cases_and_records_the_failures(real_sweep):
    sweep, result, elapsed, leftovers, _ = real_sweep
    assert elapsed < 100
    assert not leftovers, "the local Dask cluster left processes behind"
    table = result.table
    assert list(table["case"]) == [c.name for c in sweep.cases]
    status = dict(zip(zip(table["geometry.radial_clearance_um"], table["gait"].map(
        lambda g: Path(g).name), strict=True), table["status"], strict=True))
    assert status == {(20, "iso14242-1"): "complete", (50, "iso14242-1"): "complete",
                      (20, "broken.csv"): "failed", (50, "broken.csv"): "failed",
                      (-5, "iso14242-1"): "failed", (-5, "broken.csv"): "failed"}
    assert (result.n_run, result.n_reused, result.n_failed) == (4, 0, 4)
    failed = table[table["status"] == STATUS_FAILED]
    for _, row in failed.iterrows():
        if row["geometry.radial_clearance_um"] == -5:
            assert "must be > 0" in row["error"]
        else:
            assert "broken.csv" in row["error"]  # the gait reader names the file
        assert read_state(result.out_dir / row["result_dir"])["error"] == row["error"]
        assert pd.isna(row["peak_contact_force_N"])


@pytest.mark.slow
def test_real_sweep_table_holds_the_summaries(real_sweep):
    _, result, _, _, _ = real_sweep
    table = result.table
    done = table[table["status"] == STATUS_COMPLETE]
    assert len(done) == 2
    for _, row in done.iterrows():
        summary = json.loads((result.out_dir / row["result_dir"] / "summary.json").read_text())
        for key in ("peak_contact_pressure_MPa", "volumetric_wear_total_mm3_per_Mc",
                    "linear_wear_cup_um_per_Mc", "max_penetration_um", "rhs_evaluations"):
            assert row[key] == summary[key]
        assert summary["mc_predicted"] == 0.25
    # the tighter clearance is more conformal: lower Hertz pressure, same load
    p = dict(zip(done["geometry.radial_clearance_um"], done["peak_contact_pressure_MPa"],
                 strict=True))
    assert 40 < p[20] < p[50] < 200
    # files: the table twice, plots of varying metrics, an index that shows them
    csv = pd.read_csv(result.files["csv"])
    parquet = pd.read_parquet(result.files["parquet"])
    assert list(csv.columns) == list(parquet.columns) == list(table.columns)
    assert csv["peak_contact_pressure_MPa"].tolist() == pytest.approx(
        parquet["peak_contact_pressure_MPa"].tolist(), nan_ok=True, rel=1e-9, abs=0)
    assert (result.out_dir / "plots" / "peak_contact_pressure_MPa.png").is_file()
    index = result.files["index"].read_text()
    assert 'src="plots/peak_contact_pressure_MPa.png"' in index
    assert "must be &gt; 0" in index
    assert (result.out_dir / "sweep.toml").read_text().startswith('name = "tiny"')


@pytest.mark.slow
def test_rerun_skips_finished_cases_and_retries_failed_ones(real_sweep, capsys):
    _, result, _, _, root = real_sweep
    done = result.table[result.table["status"] == STATUS_COMPLETE]
    summaries = [result.out_dir / d / "summary.json" for d in done["result_dir"]]
    before = [p.stat().st_mtime_ns for p in summaries]
    rc = main(["sweep", str(root / "tiny.toml"), "--workers", "2", "--out",
               str(root / "out"), "--no-plots"])
    out = capsys.readouterr().out
    assert rc == 1  # some cases failed
    assert "6 cases" in out and "2 complete (2 from an earlier run), 4 failed" in out
    assert [p.stat().st_mtime_ns for p in summaries] == before
    table = pd.read_parquet(root / "out" / "sweep.parquet")
    assert table.loc[table["status"] == STATUS_COMPLETE, "reused"].all()
    # the broken-gait cases ran again, on the sweep's own local cluster, which is gone now
    assert not table.loc[table["status"] == STATUS_FAILED, "reused"].any()
    assert not _wait_no_children(), "the local Dask cluster left processes behind"


def test_cli_dry_run_and_bad_file(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('[grid]\n"geometry.radial_clearance_um" = [20, -1]\n')
    assert main(["sweep", str(tmp_path / "s.toml"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "2 cases" in out
    assert "geometry.radial_clearance_um--1  INVALID:" in out
    (tmp_path / "bad.toml").write_text('[grid]\n"geometry.radial_clearence_um" = [20]\n')
    assert main(["sweep", str(tmp_path / "bad.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "bad.toml: [grid]: unknown parameter 'geometry.radial_clearence_um'" in err[0]
    assert main(["sweep", str(tmp_path / "s.toml"), "--workers", "0"]) == 2
    assert "--workers 0" in capsys.readouterr().err
    assert main(["sweep", str(tmp_path / "s.toml"), "--workers", "2", "--scheduler",
                 "tcp://127.0.0.1:8786"]) == 2
    assert "give only one of them" in capsys.readouterr().err


def test_unreachable_scheduler_is_one_clear_error(tmp_path, capsys, monkeypatch):
    import socket

    import hipdyn.sweep.run

    monkeypatch.setattr(hipdyn.sweep.run, "SCHEDULER_TIMEOUT_S", 1)
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    (tmp_path / "s.toml").write_text('[grid]\n"friction.law" = ["none"]\n')
    rc = main(["sweep", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
               "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"--scheduler tcp://127.0.0.1:{port}: cannot connect" in err[0]


def test_table_shows_the_base_value_of_parameters_an_entry_does_not_set():
    from hipdyn.sweep import sweep_table

    sweep = _sweep(cases=[{"label": "a", "run.cycles": 2, "geometry.radial_clearance_um": 20},
                          {"label": "b", "gait": "iso14242-1:2014"}])
    table = sweep_table(sweep, {c.name: {"status": "complete"} for c in sweep.cases})
    assert table["run.cycles"].tolist() == [2, 1]
    assert table["geometry.radial_clearance_um"].tolist() == [20, 50.0]  # µm, as the key says
    assert table["gait"].tolist() == ["iso14242-1", "iso14242-1:2014"]
    assert table["status"].tolist() == ["complete", "complete"]


def test_a_real_scheduler_passes_the_address_probe():
    from dask.distributed import LocalCluster

    from hipdyn.sweep.run import check_scheduler_address

    with LocalCluster(n_workers=0, processes=False, host="127.0.0.1", protocol="tcp",
                      dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert check_scheduler_address(address) == address
        assert check_scheduler_address(address.removeprefix("tcp://")) == address


def test_command_line_options_apply_to_every_case_and_may_not_repeat_a_swept_key():
    data = {"grid": {"friction.law": ["none", "stribeck"]}}
    sweep = sweep_from_dict(data, overrides={"wear.horizon_Mc": 0.5,
                                             "wear.update_interval_Mc": 0.5,
                                             "wear.enabled": False,
                                             "material.couple": "mom-cocrmo"})
    for sc in sweep.cases:
        assert sc.case.wear.horizon_Mc == 0.5 and not sc.case.wear.enabled
        assert sc.case.material.couple == "mom-cocrmo"
    assert [sc.case.friction.law for sc in sweep.cases] == ["none", "stribeck"]
    with pytest.raises(CaseError, match="is swept"):
        sweep_from_dict(data, overrides={"friction.law": "none"})


def test_sweep_size_is_capped_before_expansion():
    from hipdyn.sweep.spec import MAX_CASES

    grid = {"geometry.radial_clearance_um": list(range(20, 20 + MAX_CASES // 10 + 1)),
            "geometry.cup_inclination_deg": list(range(10))}
    with pytest.raises(CaseError, match="more than the 10,000"):
        sweep_from_dict({"grid": grid})


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# Proposed additions to tests/test_sweep.py (uses its _sweep helper and its imports pd,
# pytest, STATUS_COMPLETE, STATUS_FAILED; the imports below go to the file's top).


def _table_rows(sweep) -> dict:
    """Cases 50, 20, 100, 30 µm: two complete, one failed, one pending (no row)."""
    c50, c20, c100, _ = (c.name for c in sweep.cases)
    return {
        c50: {"status": STATUS_COMPLETE, "reused": True, "peak_contact_pressure_MPa": 80.0,
              "linear_wear_cup_um_per_Mc": 12.3456789012, "wall_time_s": 1.0,
              "case_wall_time_s": 2.0},
        c20: {"status": STATUS_COMPLETE, "peak_contact_pressure_MPa": 60.0,
              "linear_wear_cup_um_per_Mc": 10.0, "wall_time_s": 1.0, "case_wall_time_s": 3.0},
        c100: {"status": STATUS_FAILED, "error": "boom", "peak_contact_pressure_MPa": "n/a"},
    }


def test_sweep_table_values_order_and_missing_metrics():
    sweep = _sweep({"geometry.radial_clearance_um": [50, 20, 100, 30]})
    table = sweep_table(sweep, _table_rows(sweep))
    assert table["case"].tolist() == [c.name for c in sweep.cases]   # sweep order, not sorted
    assert table["geometry.radial_clearance_um"].tolist() == [50, 20, 100, 30]
    assert table["status"].tolist() == [STATUS_COMPLETE, STATUS_COMPLETE, STATUS_FAILED,
                                         "pending"]
    assert table["reused"].tolist() == [True, False, False, False]
    p = table["peak_contact_pressure_MPa"].tolist()
    assert p[:2] == [80.0, 60.0] and math.isnan(p[2]) and math.isnan(p[3])
    w = table["case_wall_time_s"].tolist()
    assert w[:2] == [2.0, 3.0] and math.isnan(w[2]) and math.isnan(w[3])
    assert summary_columns(sweep, table) == [
        "case", "status", "geometry.radial_clearance_um", "linear_wear_cup_um_per_Mc",
        "peak_contact_pressure_MPa", "wall_time_s"]


def test_plotted_metrics_split_varying_from_constant():
    sweep = _sweep({"geometry.radial_clearance_um": [50, 20, 100, 30]})
    table = sweep_table(sweep, _table_rows(sweep))
    varying, constant = plotted_metrics(sweep, table)
    assert sorted(varying) == ["linear_wear_cup_um_per_Mc", "peak_contact_pressure_MPa"]
    assert constant == {"wall_time_s": 1.0}


def test_plot_metric_draws_each_line_in_ascending_parameter_order():
    sweep = _sweep({"geometry.radial_clearance_um": [50, 20, 100, 30]})
    table = sweep_table(sweep, _table_rows(sweep))
    fig = plot_metric(table, "peak_contact_pressure_MPa", sweep.keys)
    (line,) = fig.axes[0].get_lines()
    assert list(line.get_xdata()) == [20.0, 50.0]
    assert list(line.get_ydata()) == [60.0, 80.0]


def test_sweep_csv_keeps_ten_significant_digits(tmp_path):
    sweep = _sweep({"geometry.radial_clearance_um": [50, 20, 100, 30]})
    files = write_table(sweep_table(sweep, _table_rows(sweep)), tmp_path)
    csv = pd.read_csv(files["csv"])
    assert csv["linear_wear_cup_um_per_Mc"][0] == pytest.approx(12.3456789012, rel=1e-9,
                                                                abs=0)


def test_sweep_outputs_index_counts_and_stale_plots(tmp_path):
    sweep = _sweep({"geometry.radial_clearance_um": [50, 20, 100, 30]})
    table = sweep_table(sweep, _table_rows(sweep))
    (tmp_path / "plots").mkdir()
    (tmp_path / "plots" / "stale_metric.png").write_bytes(b"old")
    files = write_sweep_outputs(sweep, table, tmp_path, plots=True)
    assert sorted(p.name for p in (tmp_path / "plots").glob("*.png")) == [
        "linear_wear_cup_um_per_Mc.png", "peak_contact_pressure_MPa.png"]
    index = files["index"].read_text()
    assert "4 cases, 2 complete, 1 failed." in index   # the pending case is neither


def test_value_in_case_keeps_significant_digits_and_names_a_gait_file():
    case = Case().replace(geometry={"radial_clearance_m": 37.123456789e-6},
                          gait={"file": "walk.csv"})
    assert value_in_case(case, "geometry.radial_clearance_um") == 37.123456789
    assert value_in_case(case, "gait") == "walk.csv"


def test_mixed_parameter_column_becomes_text():
    from hipdyn.sweep.table import _uniform_column

    assert _uniform_column(pd.Series([20, "a", None], dtype=object)).tolist() == [
        "20", "a", ""]
    assert _uniform_column(pd.Series([20, [1, 2]], dtype=object)).tolist() == ["20", "1, 2"]
    assert _uniform_column(pd.Series([20, 50.5])).tolist() == [20, 50.5]
