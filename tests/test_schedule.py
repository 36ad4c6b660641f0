"""The wear schedule: a horizon that is not a multiple of the interval, several measured
cycles, warm-up cycles that record no wear.  Tiny quasi-static cases (mesh level 4,
0.01 Mc updates) except where the dynamics matter."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hipdyn.params import Case
from hipdyn.results import load_results
from hipdyn.runner import run_case


def _case(**wear) -> Case:
    return Case().replace(friction={"law": "none"}, run={"mode": "quasistatic"},
                          wear={"mesh_level": 4, "update_interval_Mc": 0.01, **wear})


def _history(out) -> pd.DataFrame:
    return pd.read_csv(out / "wear_history.csv")


@pytest.mark.slow
def test_last_update_is_cut_at_the_horizon(tmp_path, iso_gait):
    """0.025 Mc in 0.01 Mc updates: 0.01 + 0.01 + 0.005, and the worn volume is the sum of
    each update's rate times its own length."""
    s = run_case(_case(horizon_Mc=0.025), iso_gait, tmp_path / "cut")
    h = _history(tmp_path / "cut")
    assert h["Mc"].tolist() == pytest.approx([0.01, 0.02, 0.025], rel=1e-12, abs=0)
    assert s["mc_predicted"] == pytest.approx(0.025, rel=1e-12, abs=0)
    assert s["geometry_updates"] == 3
    steps = np.diff(np.r_[0.0, h["Mc"].to_numpy()])
    rate = h["volumetric_rate_cup_mm3_per_Mc"] + h["volumetric_rate_head_mm3_per_Mc"]
    assert s["volumetric_wear_total_mm3"] == pytest.approx(float(rate @ steps), rel=1e-9, abs=0)
    # the rate per Mc does not depend on where the horizon falls
    whole = run_case(_case(horizon_Mc=0.02), iso_gait, tmp_path / "whole")
    assert s["volumetric_wear_total_mm3_per_Mc"] == pytest.approx(
        whole["volumetric_wear_total_mm3_per_Mc"], rel=1e-3, abs=0)


@pytest.mark.slow
def test_several_measured_cycles_are_averaged_not_summed(tmp_path, iso_gait):
    """Quasi-static cycles are identical: two measured cycles give one cycle's rate."""
    one = run_case(_case(horizon_Mc=0.01), iso_gait, tmp_path / "one")
    two = run_case(_case(horizon_Mc=0.01).replace(run={"cycles": 2}), iso_gait, tmp_path / "two")
    assert two["cycles_simulated"] == 2
    for key in ("volumetric_wear_total_mm3_per_Mc", "linear_wear_cup_um_per_Mc",
                "linear_wear_head_um_per_Mc"):
        assert two[key] == pytest.approx(one[key], rel=1e-9, abs=0), key


def test_warmup_cycles_record_no_wear(small_result_dir, small_case):
    """Dynamic run with one warm-up and one measured cycle per update: the update's rate is
    k ∫ F_N |v_T| dt of the measured cycle alone (its time series), not of both cycles."""
    assert small_case.wear.warmup_cycles == 1 and small_case.run.cycles == 1
    res = load_results(small_result_dir)
    ts = res.timeseries[res.timeseries["update"] == 1]
    assert ts["cycle"].nunique() == 1, "only the measured cycle is stored"
    t = ts.time_s.to_numpy()
    power = ts.contact_force_N.to_numpy() * ts.slip_speed_mm_s.to_numpy() * 1e-3
    work = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
    k = small_case.material.wear_factor_m2_per_N
    h = _history(small_result_dir)
    expected = k * work * 1e6 * 1e9                      # m³ per cycle -> mm³ per Mc
    assert h["volumetric_rate_cup_mm3_per_Mc"].iloc[0] == pytest.approx(expected, rel=0.03,
                                                                        abs=0)
    assert h["volumetric_rate_head_mm3_per_Mc"].iloc[0] == pytest.approx(expected, rel=0.03,
                                                                         abs=0)


@pytest.mark.slow
def test_resume_before_the_cut_last_update(tmp_path, iso_gait, monkeypatch):
    """A run of 0.025 Mc in 0.01 Mc updates killed after its second update resumes into
    the cut third one and ends with the numbers of an uninterrupted run."""
    from helpers import kill_in_update

    case = _case(horizon_Mc=0.025)
    whole = run_case(case, iso_gait, tmp_path / "whole")
    restore = kill_in_update(monkeypatch, 3)     # a SIGINT in the middle of the last update
    with pytest.raises(KeyboardInterrupt):
        run_case(case, iso_gait, tmp_path / "resumed")
    restore()
    resumed = run_case(case, iso_gait, tmp_path / "resumed", resume=True)
    assert resumed["mc_predicted"] == pytest.approx(0.025, rel=1e-12, abs=0)
    for key in ("volumetric_wear_total_mm3", "linear_wear_cup_um"):
        assert resumed[key] == pytest.approx(whole[key], rel=1e-12, abs=0), key


@pytest.mark.slow
def test_a_run_on_two_threads_is_the_run_on_one(tmp_path, iso_gait, monkeypatch):
    """The force tables' rows and the cycle's solve chains on threads: a dynamic run with
    friction (two updates, a re-run of the dynamics on a worn-gap table) gives the same
    summary and wear fields on two threads as on one, to the last bit."""
    case = Case().replace(wear={"mesh_level": 4, "update_interval_Mc": 0.5, "horizon_Mc": 1.0},
                          run={"cycles": 2})
    got = {}
    for threads in ("1", "2"):
        monkeypatch.setenv("HIPDYN_THREADS", threads)
        summary = run_case(case, iso_gait, tmp_path / threads)
        got[threads] = (summary, load_results(tmp_path / threads))
    (s1, r1), (s2, r2) = got["1"], got["2"]
    assert _history(tmp_path / "1")["dynamics_rerun"].astype(bool).sum() >= 1  # on a table
    for key, value in s1.items():
        if not key.endswith("_s"):               # not the wall times
            assert s2[key] == value, key
    for side in ("head", "cup"):
        np.testing.assert_array_equal(r1.wear[side].depth_m, r2.wear[side].depth_m)


@pytest.mark.slow
def test_a_conforming_rim_run_resumes_into_the_uninterrupted_numbers(tmp_path, iso_gait,
                                                                    monkeypatch):
    """microseparation with the conforming worn rim (its cut rebuilt from the checkpointed
    rim volume and stripe moments and the measured cycle's rest row): killed in its third
    update and resumed, it ends with the numbers of an uninterrupted run."""
    from helpers import kill_in_update

    case = Case().replace(
        wear={"mesh_level": 5, "horizon_Mc": 0.3, "update_interval_Mc": 0.1,
              "adaptive_interval": False},
        microseparation={"displacement_m": 0.5e-3, "rim_wear_shape": "conforming"})
    whole = run_case(case, iso_gait, tmp_path / "whole")
    restore = kill_in_update(monkeypatch, 3)
    with pytest.raises(KeyboardInterrupt):
        run_case(case, iso_gait, tmp_path / "resumed")
    restore()
    resumed = run_case(case, iso_gait, tmp_path / "resumed", resume=True)
    assert whole["rim_peak_pressure_MPa"] > 4000.0          # the crest was in the contact
    for key in ("volumetric_wear_total_mm3", "linear_wear_cup_um", "rim_peak_pressure_MPa"):
        assert resumed[key] == pytest.approx(whole[key], rel=1e-12, abs=0), key
