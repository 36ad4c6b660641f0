"""Automatic strides (--window auto, --grf, --stride), the mean cycle, and a seam blend that
stays inside the data (hipdyn.gait.strides, hipdyn.gait.seam)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import gait_cli_args

from hipdyn.errors import GaitError
from hipdyn.gait import GaitTrial
from hipdyn.gait.opensim import read_opensim_trial, write_storage
from hipdyn.gait.options import (
    gait_for_case,
    prepare_gait,
)
from hipdyn.gait.seam import SPLINE_TOLERANCE, close_seam
from hipdyn.gait.show import gait_show
from hipdyn.gait.strides import find_strides, flexion_maxima, grf_events
from hipdyn.params import case_from_dict

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "gait_data" / "opensim_subject01"
KIN = str(RAW / "subject01_walk1_Kinematics.sto")
IK = str(RAW / "subject01_walk1_ik.mot")
JR = str(RAW / "subject01_JointReaction_ReactionLoads.sto")
GRF = str(RAW / "subject01_walk1_grf.mot")


# -- a synthetic multi-stride trial with a known mean cycle -----------------------------


def known_cycle(phase):
    """Angles [deg] and femur-frame force [N] of the known cycle at ``phase`` in [0, 1).

    Flexion has its single maximum at phase 0 (the event the kinematic rule finds);
    its range is about −30…48°, as in a running trial.
    """
    w = 2 * np.pi * np.asarray(phase)
    ang = np.column_stack([9.0 + 39.2 * np.cos(w), 4.0 * np.sin(w) + 2.0 * np.cos(2 * w),
                           5.0 * np.sin(2 * w + 0.3)])
    force = np.column_stack([-200 - 100 * np.sin(w), -1200 - 900 * np.cos(w - 0.6 * np.pi),
                             150 + 50 * np.cos(w)])
    return ang, force


def synthetic_trial(durations, *, start=0.5, end=None, rate=200.0, noise_deg=0.0,
                    noise_N=0.0, seed=1):
    """A trial whose strides last ``durations`` [s]: the known cycle on a phase that runs
    linearly from one event to the next; returns the trial and the event times.

    With ``start`` = 0.5 s and strides of ~1 s the trial begins before the first swing
    (the kinematic rule needs the whole swing of an event)."""
    durations = np.asarray(durations, dtype=float)
    events = start + np.r_[0.0, np.cumsum(durations)]
    end = events[-1] + 0.3 if end is None else end
    t = np.arange(0.0, end, 1.0 / rate)
    knots = np.r_[events[0] - durations[0], events, events[-1] + durations[-1]]
    phase = np.interp(t, knots, np.arange(knots.size) - 1.0, left=-1.0 - (knots[0] - t[0]) /
                      durations[0])
    ang, force = known_cycle(np.mod(phase, 1.0))
    rng = np.random.default_rng(seed)
    ang = ang + noise_deg * rng.standard_normal(ang.shape)
    force = force + noise_N * rng.standard_normal(force.shape)
    return GaitTrial(t, np.deg2rad(ang), force, "femur", "synthetic"), events


def write_trial(folder: Path, trial: GaitTrial, stem: str = "run") -> tuple[str, str]:
    """The trial as an OpenSim IK .mot (degrees) and a JointReaction .sto (femur frame)."""
    angles = folder / f"{stem}_ik.mot"
    write_storage(angles, ["time", "hip_flexion_r", "hip_adduction_r", "hip_rotation_r"],
                  np.column_stack([trial.time_s, np.rad2deg(trial.angles_rad)]),
                  in_degrees=True)
    forces = folder / f"{stem}_jr.sto"
    write_storage(forces, ["time", *(f"hip_r_on_femur_r_in_femur_r_f{a}" for a in "xyz")],
                  np.column_stack([trial.time_s, trial.force_N]), in_degrees=False)
    return str(angles), str(forces)


_args = gait_cli_args


RNG = np.random.default_rng(16)
#: 13 running strides of ~0.72 s in 10 s
RUN_DURATIONS = 0.72 + 0.03 * RNG.standard_normal(13)


@pytest.fixture(scope="module")
def running(tmp_path_factory):
    trial, events = synthetic_trial(RUN_DURATIONS, start=0.3, end=10.0, noise_deg=0.3,
                                    noise_N=10.0)
    assert events[-1] < 9.85                      # the last swing lies inside the 10 s
    folder = tmp_path_factory.mktemp("running")
    return trial, events, *write_trial(folder, trial)


# -- events ------------------------------------------------------------------------------


def test_flexion_maxima_find_the_known_events_without_noise():
    trial, events = synthetic_trial(RUN_DURATIONS, start=0.3, end=10.0)
    found = flexion_maxima(trial)
    assert found.size == events.size == 14
    # the phase runs at different rates either side of an event, which biases the fitted
    # vertex a little; 3 ms is under one 5 ms sample
    assert np.max(np.abs(found - events)) < 3e-3


def test_running_trial_has_13_strides_of_the_known_durations(running):
    trial, events, _, _ = running
    strides = find_strides(trial)
    assert len(strides) == 13
    assert np.max(np.abs(strides.durations_s - RUN_DURATIONS)) < 0.01
    assert np.max(np.abs(strides.events_s - events)) < 0.006


def test_mean_cycle_equals_the_known_cycle(running):
    trial, _, _, _ = running
    cycle, blend, sd = find_strides(trial).mean_cycle()
    assert cycle.period_s == pytest.approx(np.mean(RUN_DURATIONS), abs=2e-3)
    phase = np.arange(500) / 500
    ang, _, _, force = cycle.evaluate(phase * cycle.period_s)
    want_ang, want_force = known_cycle(phase)
    # noise 0.3° / 10 N per sample, 13 strides: the mean is within a few noise SDs
    assert np.max(np.abs(np.rad2deg(ang) - want_ang)) < 0.6
    assert np.max(np.abs(force - want_force)) < 15.0        # < 1 % of the 1800 N range
    # the stride-to-stride SD is the noise
    assert np.median(np.rad2deg(sd[:, :3])) == pytest.approx(0.3, rel=0.3, abs=0)
    assert np.median(sd[:, 3:]) == pytest.approx(10.0, rel=0.3, abs=0)
    assert blend.method == "periodic extension"
    assert np.all(np.rad2deg(blend.change[:3]) < 1.0)


def test_mean_of_identical_strides_is_that_stride():
    trial, _ = synthetic_trial([1.0, 1.1, 0.9, 1.05], rate=500.0)
    cycle, _, sd = find_strides(trial).mean_cycle()
    phase = np.arange(200) / 200
    want_ang, want_force = known_cycle(phase)
    ang, _, _, force = cycle.evaluate(phase * cycle.period_s)
    # the events sit within a few ms of the true ones (see above): < 0.1°, < 3 N
    assert np.max(np.abs(np.rad2deg(ang) - want_ang)) < 0.1
    assert np.max(np.abs(force - want_force)) < 3.0
    assert cycle.period_s == pytest.approx(1.0125, abs=2e-3)
    assert np.max(np.rad2deg(sd[:, 0])) < 0.5


def test_min_stride_time_drops_a_second_bump():
    """A small re-flexion 0.2 s after each maximum is not a stride."""
    trial, events = synthetic_trial([1.0] * 5, rate=500.0)
    flex = trial.angles_rad.copy()
    bump = np.zeros_like(trial.time_s)
    for e in events:
        bump += np.deg2rad(3.0) * np.exp(-((trial.time_s - e - 0.2) / 0.03) ** 2)
    flex[:, 0] += bump
    trial = GaitTrial(trial.time_s, flex, trial.force_N, "femur", "bumpy")
    assert len(find_strides(trial)) == 5


def test_grf_heel_strikes_of_subject01():
    trial = read_opensim_trial(KIN, JR, body_mass_kg=72.6)
    strides = find_strides(trial, GRF, "r")
    assert len(strides) == 1
    assert strides.events_s == pytest.approx([0.618, 1.853], abs=1e-3)
    assert "ground_force_vy" in strides.detected_by
    # the left foot ('1_ground_force_vy') strikes once inside the trial: no stride
    with pytest.raises(GaitError, match=r"1 heel strike\(s\) from subject01_walk1_grf.mot "
                                        r"inside it \(1.24\d s\)"):
        find_strides(read_opensim_trial(KIN, None, side="l"), GRF, "l")


# -- options, gait show, case files ----------------------------------------------------


def test_subject01_auto_with_grf_equals_the_hand_window():
    auto = prepare_gait(_args("--angles", KIN, "--forces", JR, "--window", "auto", "--grf",
                              GRF, "--body-mass", "72.6"))
    hand = prepare_gait(_args("--angles", KIN, "--forces", JR, "--window", "0.6182:1.8525"))
    assert len(auto.strides) == 1 and auto.cycle.period_s == pytest.approx(1.2343, abs=1e-3)
    assert auto.cycle.peak_force_N() == pytest.approx(hand.cycle.peak_force_N(), rel=2e-3, abs=0)
    assert auto.cycle.peak_force_N() == pytest.approx(2680, rel=2e-3, abs=0)


def test_stride_option_picks_one_stride(running):
    _, _, angles, forces = running
    picked = prepare_gait(_args("--angles", angles, "--forces", forces, "--stride", "3"))
    assert picked.stride == 3
    assert picked.cycle.period_s == pytest.approx(RUN_DURATIONS[2], abs=0.01)
    window = prepare_gait(_args("--angles", angles, "--forces", forces, "--window",
                                f"{picked.strides.windows[2][0]}:{picked.strides.windows[2][1]}"))
    t = np.linspace(0, picked.cycle.period_s, 50, endpoint=False)
    assert np.allclose(picked.cycle.evaluate(t)[3], window.cycle.evaluate(t)[3], rtol=1e-5, atol=0)


@pytest.mark.slow
def test_gait_show_reports_strides_and_ranges(running, capsys, tmp_path):
    _, _, angles, forces = running
    plot = tmp_path / "mean.png"
    assert gait_show(_args("--angles", angles, "--forces", forces, "--window", "auto",
                           "--plot", str(plot), show=True)) == 0
    out = capsys.readouterr().out
    assert "13 strides" in out and "mean of 13 strides" in out
    durations = re.search(r"durations +([0-9., ]+) s", out).group(1)
    assert len(durations.split(",")) == 13
    assert "seam blend     periodic extension" in out
    assert re.search(r"flexion +-30\.\d+ +48\.\d+", out)
    assert plot.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(("argv", "message"), [
    (["--window", "auto", "--stride", "0"], "expected a stride number"),
    (["--window", "0.6:1.8", "--grf", GRF], "--grf goes with --window auto"),
    (["--window", "0.6:1.8", "--stride", "1"], "--stride goes with --window auto"),
    (["--grf-column", "x"], "needs --grf FILE"),
    (["--window", "auto", "--stride", "2", "--grf", GRF], "has 1 complete stride(s)"),
    (["--grf", GRF, "--grf-column", "nope_vy"], "no column 'nope_vy'"),
])
def test_auto_misuse_is_one_clear_line(argv, message):
    with pytest.raises(GaitError) as exc:
        prepare_gait(_args("--angles", KIN, "--forces", JR, *argv))
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_grf_without_angles_is_refused():
    with pytest.raises(GaitError, match="--grf applies to OpenSim files only"):
        prepare_gait(_args("--grf", GRF))


def test_fewer_than_one_stride_is_one_clear_line():
    with pytest.raises(GaitError) as exc:
        prepare_gait(_args("--angles", IK, "--window", "auto"), allow_angles_only=True)
    msg = str(exc.value)
    assert msg.startswith("subject01_walk1_ik.mot: --window auto found no complete stride in "
                          "0.4–1.6 s")
    assert "a stride needs two" in msg and "--window T0:T1" in msg
    with pytest.raises(GaitError, match=r"1 heel strike\(s\) from subject01_walk1_grf.mot"):
        prepare_gait(_args("--angles", IK, "--grf", GRF), allow_angles_only=True)


def test_case_file_gait_auto(running, tmp_path):
    _, _, angles, forces = running
    case = case_from_dict({"gait": {"angles": Path(angles).name, "forces": Path(forces).name,
                                    "window": "auto", "stride": 2}})
    cycle = gait_for_case(case, Path(angles).parent)
    assert cycle.period_s == pytest.approx(RUN_DURATIONS[1], abs=0.01)
    mean = gait_for_case(case.replace(gait={"stride": 0}), Path(angles).parent)
    assert "mean of 13 strides" in mean.name
    with pytest.raises(GaitError, match=r"^c\.toml \[gait\]: gait\.window applies to OpenSim "
                                        r"files only"):
        gait_for_case(case_from_dict({"gait": {"window": "auto"}}), where="c.toml")


@pytest.mark.slow
def test_cli_gait_show_short_trial_is_one_line():
    """`hipdyn gait show` end to end: exit code 2 and one line for a short trial."""
    fail = subprocess.run([sys.executable, "-m", "hipdyn.cli", "gait", "show", "--angles", IK,
                           "--window", "auto"], capture_output=True, text=True, cwd=ROOT)
    assert fail.returncode == 2 and len(fail.stderr.strip().splitlines()) == 1
    assert "no complete stride" in fail.stderr and "Traceback" not in fail.stderr


@pytest.mark.slow
def test_cli_run_case_with_gait_auto(tmp_path):
    """`hipdyn run CASE.toml` with [gait] window = "auto" and a GRF file, paths relative to
    the case file; the mean cycle drives the run and case.toml reruns it."""
    import json
    import shutil

    for f in (KIN, JR, GRF):
        shutil.copy(f, tmp_path)
    case = tmp_path / "case.toml"
    case.write_text('[gait]\nangles = "subject01_walk1_Kinematics.sto"\n'
                    'forces = "subject01_JointReaction_ReactionLoads.sto"\n'
                    'window = "auto"\ngrf = "subject01_walk1_grf.mot"\n'
                    "[wear]\nenabled = false\n")
    out = tmp_path / "out"
    ok = subprocess.run([sys.executable, "-m", "hipdyn.cli", "run", str(case), "--out", str(out),
                         "--quiet"], capture_output=True, text=True, cwd=ROOT)
    assert ok.returncode == 0, ok.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert "mean of 1 strides" in summary["gait"]
    assert summary["peak_load_N"] == pytest.approx(2680, rel=2e-3, abs=0)
    # case.toml points at the exact mean cycle saved with the run, and reruns it
    assert 'file = "gait.csv"' in (out / "case.toml").read_text()
    again = tmp_path / "again"
    ok = subprocess.run([sys.executable, "-m", "hipdyn.cli", "run", str(out / "case.toml"),
                         "--out", str(again), "--quiet"], capture_output=True, text=True,
                        cwd=ROOT)
    assert ok.returncode == 0, ok.stderr
    rerun = json.loads((again / "summary.json").read_text())
    assert rerun["peak_load_N"] == summary["peak_load_N"]


# -- the seam blend ------------------------------------------------------------------------


@pytest.mark.slow
def test_gait_show_whole_running_trial_reports_the_data_range(running, capsys):
    """The issue's case: angles only, no window; the cycle's range is the data's."""
    _, _, angles, _ = running
    assert gait_show(_args("--angles", angles, show=True)) == 0
    out = capsys.readouterr().out
    row = re.search(r"flexion +(\S+) +(\S+) +\S+ +(\S+) +(\S+) +(\S+)", out)
    lo, hi, cyc_lo, cyc_hi, change = map(float, row.groups())
    tol = SPLINE_TOLERANCE * (hi - lo)
    assert lo - tol <= cyc_lo and cyc_hi <= hi + tol
    assert lo < -29 and hi > 47                     # the data span about −30…48°
    assert "seam blend     start tangent" in out and change > 10


def _mismatched_trial(noise_deg=0.3):
    """Running-like angles whose window ends mismatch badly (the whole 10 s trial)."""
    trial, _ = synthetic_trial(RUN_DURATIONS, start=0.3, end=10.0, noise_deg=noise_deg)
    return trial


def test_whole_trial_window_never_leaves_the_data_range():
    """The old C¹ blend gave −115.6° flexion from data spanning −30.2…48.2°."""
    trial = _mismatched_trial()
    cycle, blend = trial.to_cycle_with_blend()
    assert blend.method == "start tangent"
    t = np.linspace(0.0, cycle.period_s, 40_000, endpoint=False)
    ang, _, _, force = cycle.evaluate(t)
    span = blend.hi - blend.lo
    tol = SPLINE_TOLERANCE * span
    assert np.all(ang.min(axis=0) >= blend.lo[:3] - tol[:3])
    assert np.all(ang.max(axis=0) <= blend.hi[:3] + tol[:3])
    assert np.all(force.min(axis=0) >= blend.lo[3:] - tol[3:])
    assert np.all(force.max(axis=0) <= blend.hi[3:] + tol[3:])
    # the data range is the recorded one
    flex = np.rad2deg(trial.angles_rad[:, 0])
    assert np.rad2deg(blend.lo[0]) == pytest.approx(flex.min(), abs=1e-9)
    assert np.rad2deg(blend.hi[0]) == pytest.approx(flex.max(), abs=1e-9)
    # and the blend's size is reported: here large, the window is no cycle
    assert np.rad2deg(blend.change[0]) > 10.0


@pytest.mark.parametrize(("t0", "t1"), [(0.3, 1.1), (2.0, 2.5), (4.05, 6.31), (0.0, 9.99)])
def test_mismatched_windows_stay_in_range(t0, t1):
    # noise-free: with noisy samples the interpolation between samples (not the blend)
    # strays outside the sample range by a share of the noise
    trial = _mismatched_trial(noise_deg=0.0)
    cycle, blend = trial.to_cycle_with_blend(t0, t1)
    ang = cycle.evaluate(np.linspace(0, cycle.period_s, 20_000, endpoint=False))[0]
    tol = SPLINE_TOLERANCE * (blend.hi[:3] - blend.lo[:3])
    assert np.all(ang >= blend.lo[:3] - tol) and np.all(ang <= blend.hi[:3] + tol)


def test_close_seam_is_a_convex_combination_and_c1():
    n, dt = 100_000, 1e-5
    t = dt * np.arange(n)
    x = np.column_stack([np.sin(2 * np.pi * t) - 3 * t] * 6)      # end 3 units below start
    slope = np.full(6, 2 * np.pi - 3.0)
    y, blend = close_seam(x, dt, 0.1, slope)
    assert np.all(y >= x.min(axis=0) - 1e-12) and np.all(y <= x.max(axis=0) + 1e-12)
    assert np.array_equal(y[t <= 0.9], x[t <= 0.9])           # untouched before the blend
    # C¹ at the seam: the last step runs into the first sample at the start's slope
    assert (y[0, 0] - y[-1, 0]) / dt == pytest.approx(slope[0], rel=5e-3, abs=0)
    assert (y[-1, 0] - y[-2, 0]) / dt == pytest.approx(slope[0], rel=2e-2, abs=0)
    assert blend.change[0] == pytest.approx(np.max(np.abs(y - x)[:, 0]), rel=1e-6, abs=0)
    assert blend.mismatch[0] == pytest.approx(x[-1, 0] - x[0, 0], rel=1e-6, abs=0)


def test_periodic_extension_leaves_a_periodic_signal_alone():
    t = np.arange(0, 3.0, 1e-3)
    ang = np.column_stack([0.5 * np.sin(2 * np.pi * t / 1.2)] * 3)
    trial = GaitTrial(t, ang, np.zeros_like(ang), "femur", "periodic")
    _, blend = trial.to_cycle_with_blend(1.0, 2.2)
    assert blend.method == "periodic extension"
    assert np.max(blend.change) < 1e-9


@pytest.mark.parametrize("spec", [str(ROOT / "gait_data" / "opensim_subject01_walk_r.csv"),
                                  "iso14242-1"])
def test_walking_strides_from_flexion_with_noise(spec):
    """Five repeats of a walking cycle with 0.3° noise: its flat late-swing maximum alone
    times a stride to ±2 %, the alignment of whole strides to ±0.3 %."""
    from hipdyn.gait import load_gait

    cycle = load_gait(spec)
    period = cycle.period_s
    t = np.arange(0.1, 5 * period, 0.005)
    ang, _, _, force = cycle.evaluate(t)
    ang = ang + np.deg2rad(0.3) * np.random.default_rng(0).standard_normal(ang.shape)
    strides = find_strides(GaitTrial(t, ang, force, cycle.force_frame, "walking"))
    assert len(strides) >= 3
    assert np.max(np.abs(strides.durations_s - period)) < 0.003 * period
    mean, _, _ = strides.mean_cycle()
    assert mean.peak_force_N() == pytest.approx(cycle.peak_force_N(), rel=2e-3, abs=0)


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# proposed additions to tests/test_gait_strides.py (uses its imports and helpers: np, pytest,
# GaitError, GaitTrial, write_storage, find_strides, synthetic_trial, running, RUN_DURATIONS)


def _write_grf(path, columns):
    """A 1 kHz GRF .mot; ``columns`` maps a label to (heel-strike times [s], dip): stance
    pulses of 0.6 s and 800 N starting at the strikes; with ``dip`` the force falls back
    below 20 N for 10 ms, 30 ms after each strike (force-plate noise: a second crossing)."""
    t = np.arange(0.0, 4.0, 1e-3)
    data = [t]
    for strikes, dip in columns.values():
        f = np.zeros_like(t)
        for s in strikes:
            u = (t - s) / 0.6
            f += np.where((u > 0) & (u < 1), 800.0 * np.sin(np.pi * np.clip(u, 0, 1)) ** 0.5, 0.0)
            if dip:
                f[(t > s + 0.03) & (t < s + 0.04)] = 5.0
        data.append(f)
    write_storage(path, ["time", *columns], np.column_stack(data), in_degrees=False)
    return str(path)


def test_grf_crossings_closer_than_a_stride_are_dropped(tmp_path):
    path = _write_grf(tmp_path / "grf.mot", {"ground_force_vy": ([0.5, 1.6, 2.7], True)})
    events, _ = grf_events(path, "r")
    assert events.size == 3
    assert np.allclose(events, [0.5, 1.6, 2.7], rtol=0, atol=2e-3)


def test_grf_side_named_columns_pick_the_foot(tmp_path):
    path = _write_grf(tmp_path / "grf.mot", {"ground_force_r_vy": ([0.5, 1.6, 2.7], False),
                                             "ground_force_l_vy": ([1.05, 2.15, 3.25], False)})
    right, how = grf_events(path, "r")
    left, _ = grf_events(path, "l")
    assert "ground_force_r_vy" in how
    assert np.allclose(right, [0.5, 1.6, 2.7], rtol=0, atol=2e-3)
    assert np.allclose(left, [1.05, 2.15, 3.25], rtol=0, atol=2e-3)


def test_events_on_the_first_and_last_sample_bound_strides():
    trial, _ = synthetic_trial([1.0, 1.0])
    a, b = trial.span_s
    strides = find_strides(trial, events=(np.array([a, 0.5 * (a + b), b]), "given", "test"))
    assert len(strides) == 2
    assert np.allclose(strides.events_s, [a, 0.5 * (a + b), b], rtol=0, atol=1e-12)


def test_mean_cycle_reports_the_mean_end_mismatch():
    """A force that drifts by 50 N/s: every stride ends 50 N/s × its duration above its
    start, and the mean cycle's reported mismatch is the mean of that."""
    trial, _ = synthetic_trial([1.0, 1.1, 0.9, 1.05], rate=500.0)
    force = trial.force_N.copy()
    force[:, 0] += 50.0 * trial.time_s
    trial = GaitTrial(trial.time_s, trial.angles_rad, force, "femur", "drifting")
    strides = find_strides(trial)
    _, blend, _ = strides.mean_cycle()
    assert blend.mismatch[3] == pytest.approx(50.0 * np.mean(strides.durations_s), rel=0, abs=3.0)
    assert abs(blend.mismatch[4]) < 3.0 and abs(blend.mismatch[5]) < 3.0       # no drift


def test_stride_sd_is_the_sample_sd_and_grid_the_mean_stride(running):
    trial = running[0]
    strides = find_strides(trial)
    cycle, _, sd = strides.mean_cycle()
    n = round(float(np.mean(strides.durations_s)) / 0.005)         # 200 Hz samples per stride
    assert cycle.time_s.size == n == sd.shape[0]
    stack = strides.ensemble(n)
    assert np.allclose(sd, stack.std(axis=0, ddof=1), rtol=1e-12, atol=0)
