"""OrthoLoad's own layouts (Standardized Loads .xlsx, .HIP export, motion-capture trial CSV),
read from small files written here in the same layouts (OrthoLoad data is never shipped)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from helpers import gait_cli_args

from hipdyn.errors import GaitError
from hipdyn.gait import iso14242_1, load_gait
from hipdyn.gait.options import gait_for_case, prepare_gait
from hipdyn.gait.orthoload_files import (
    is_orthoload_file,
    pair_with_angles,
    read_orthoload_hip,
    read_orthoload_trial_csv,
    read_orthoload_xlsx,
)
from hipdyn.gait.show import gait_show
from hipdyn.params import case_from_dict

openpyxl = pytest.importorskip("openpyxl")

BW_N = 767.0


def known_load(phase):
    """OrthoLoad-frame force (x′ lateral, y′ anterior, z′ superior) in %BW at ``phase``."""
    w = 2 * np.pi * np.asarray(phase)
    fx = 20 + 30 * np.sin(w / 2) ** 2
    fy = -10 - 14 * np.sin(w)
    fz = -(50 + 190 * np.sin(w / 2) ** 2)
    return np.column_stack([fx, fy, fz])


def write_xlsx(path, *, bw=BW_N, labels=True, sheet="BW", last=100.0, swap=False):
    """A Standardized Loads workbook: body weight in B1, Fx..Fres %BW in B–E, cycle in K."""
    book = openpyxl.Workbook()
    ws = book.active
    ws.title = sheet
    ws.append(["Body weight [N]", bw])
    if labels:
        ws.append(["Time [s]", "Fx [%BW]", "Fy [%BW]", "Fz [%BW]", "Fres [%BW]", "Fx [N]",
                   "Fy [N]", "Fz [N]", "Fres [N]", "", "Cycle [%]"])
    pct = np.linspace(0.0, last, 101)
    f = known_load(pct / 100.0)
    for p, row in zip(pct, f, strict=True):
        res = float(np.linalg.norm(row))
        fx, fy, fz = row
        cols = [fx, fy, res, fz] if swap else [fx, fy, fz, res]   # swap: Fz and Fres swapped
        ws.append([p / 100 * 1.1, *cols, *(row * bw / 100), res * bw / 100, None, p])
    book.save(path)
    return path


def write_hip(path, *, period=1.2, peak_text=None, header=None, bad_cell=None):
    pct = np.linspace(0.0, 100.0, 101)
    f = known_load(pct / 100.0) * BW_N / 100.0
    res = np.linalg.norm(f, axis=1)
    head = header or "Cycle [%]\tFx [N]\tFy [N]\tFz [N]\tF [N]\tTime [s]"
    lines = [peak_text or f"Fres max = {res.max():.1f} N", head]
    for k, (p, row, r) in enumerate(zip(pct, f, res, strict=True)):
        cells = [f"{p:.1f}", *(f"{v:.4f}" for v in row), f"{r:.4f}", f"{p / 100 * period:.4f}"]
        if bad_cell is not None and k == 5:
            cells[1] = bad_cell
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


#: stride durations of the written trial [s]
TRIAL_STRIDES = np.array([1.08, 1.12, 1.10, 1.05])


def write_trial_csv(path, *, plate=True, kn=True, fres_scale=1.0):
    """A motion-capture trial at 960 Hz: header lines, implant force, plate Fz in kN."""
    rate = 960.0
    events = 0.3 + np.r_[0.0, np.cumsum(TRIAL_STRIDES)]
    t = np.arange(0.0, events[-1] + 0.25, 1 / rate)
    knots = np.r_[events[0] - TRIAL_STRIDES[0], events, events[-1] + TRIAL_STRIDES[-1]]
    phase = np.mod(np.interp(t, knots, np.arange(knots.size) - 1.0), 1.0)
    force = known_load(phase) * 8.6                 # 860 N body weight, in N
    res = np.linalg.norm(force, axis=1) * fres_scale
    stance = np.where(phase < 0.6, 0.8 * np.sin(np.pi * phase / 0.6), 0.0)  # kN
    fz_plate = stance if kn else stance * 1e3
    head = "time [s];Fx [N];Fy [N];Fz [N];FRES [N]" + (";FP1 Fz [N]" if plate else "")
    lines = ["Patient: H2R", "Body weight [N]: 860", "Sampling rate [Hz]: 960", "", head]
    for k in range(t.size):
        cells = [f"{t[k]:.6f}", *(f"{v:.3f}" for v in force[k]), f"{res[k]:.3f}"]
        if plate:
            cells.append(f"{fz_plate[k]:.5f}")
        lines.append(";".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path, events


_args = gait_cli_args


# -- the three layouts ---------------------------------------------------------------------


@pytest.mark.parametrize("labels", [True, False])
def test_xlsx_reads_body_weight_and_the_cycle(tmp_path, labels):
    path = write_xlsx(tmp_path / "Walking_H1.xlsx", labels=labels)
    loads = read_orthoload_xlsx(path)
    assert loads.body_weight_N == BW_N and loads.period_s is None
    assert loads.phase.size == 100 and loads.phase[-1] == pytest.approx(0.99, rel=1e-6, abs=0)
    assert loads.force_N == pytest.approx(known_load(loads.phase) * BW_N / 100, rel=1e-9, abs=0)


def test_xlsx_forces_in_hipdyn_femur_frame(tmp_path):
    path = write_xlsx(tmp_path / "Walking_H1.xlsx")
    cycle = prepare_gait(_args("--forces", str(path), "--angles", "iso14242-1")).cycle
    assert cycle.force_frame == "femur" and cycle.period_s == 1.0      # the angles' period
    assert cycle.body_mass_kg == pytest.approx(BW_N / 9.80665, rel=1e-6, abs=0)
    phase = np.array([0.0, 0.25, 0.5])
    want = known_load(phase) * BW_N / 100
    # hipdyn (x anterior, y superior, z lateral) = OrthoLoad (y′, z′, x′)
    assert cycle.evaluate(phase)[3] == pytest.approx(want[:, [1, 2, 0]], rel=1e-4, abs=0)
    iso = iso14242_1()
    assert cycle.evaluate(phase)[0] == pytest.approx(iso.evaluate(phase)[0], abs=1e-9)
    assert "angles: iso14242-1 cycle" in cycle.source


def test_hip_export_runs_at_its_duration_with_scaled_angles(tmp_path, caplog):
    path = write_hip(tmp_path / "H2R_walk.HIP", period=1.2)
    loads = read_orthoload_hip(path)
    assert loads.period_s == pytest.approx(1.2, rel=1e-6, abs=0) and loads.body_weight_N is None
    cycle = prepare_gait(_args("--forces", str(path))).cycle          # no --angles: ISO
    assert "no --angles given" in caplog.text
    assert cycle.period_s == pytest.approx(1.2, rel=1e-6, abs=0)
    assert "scaled from 1 s to the load's 1.2 s" in cycle.source
    iso = iso14242_1()
    # the ISO angles at the same phase, on the load's time scale
    assert cycle.evaluate(0.6)[0] == pytest.approx(iso.evaluate(0.5)[0], abs=1e-9)
    peak = np.max(np.linalg.norm(known_load(np.linspace(0, 1, 2001)), axis=1)) * BW_N / 100
    assert cycle.peak_force_N() == pytest.approx(peak, rel=1e-3, abs=0)


def test_hip_decimal_comma(tmp_path):
    path = write_hip(tmp_path / "c.HIP")
    path.write_text(path.read_text().replace(".", ","))
    assert read_orthoload_hip(path).period_s == pytest.approx(1.2, rel=1e-6, abs=0)


def test_trial_csv_mean_of_plate_strides(tmp_path):
    path, events = write_trial_csv(tmp_path / "H2R_walking_trial.csv")
    assert is_orthoload_file(path)
    olt = read_orthoload_trial_csv(path)
    assert olt.body_weight_N == 860 and olt.patient == "H2R"
    assert olt.heel_strikes_s.size == events.size
    # the plate rises through 20 N (kN read ×1000) just after each event
    assert np.max(np.abs(olt.heel_strikes_s - events)) < 0.01
    prepared = prepare_gait(_args("--forces", str(path), "--angles", "iso14242-1"))
    assert len(prepared.strides) == 4
    assert prepared.cycle.period_s == pytest.approx(np.mean(np.diff(olt.heel_strikes_s)),
                                                    rel=1e-9, abs=0)
    phase = np.linspace(0.05, 0.95, 10)
    got = prepared.cycle.evaluate(phase * prepared.cycle.period_s)[3]
    # events found 0-10 ms late: compare at the phase of the found strides
    want = known_load(phase + 0.004)[:, [1, 2, 0]] * 8.6
    assert np.max(np.abs(got - want)) < 0.02 * np.max(np.abs(want))


def test_trial_csv_plate_in_newtons_is_kept(tmp_path):
    path, events = write_trial_csv(tmp_path / "t.csv", kn=False)
    assert np.max(np.abs(read_orthoload_trial_csv(path).heel_strikes_s - events)) < 0.01


def test_case_with_orthoload_forces_and_iso_angles(tmp_path):
    write_xlsx(tmp_path / "StandUp_H3.xlsx")
    case = case_from_dict({"gait": {"forces": "StandUp_H3.xlsx", "angles": "iso14242-1"}})
    cycle = gait_for_case(case, tmp_path)
    assert "OrthoLoad StandUp_H3" in cycle.name and "iso14242-1" in cycle.source


@pytest.mark.slow
def test_gait_show_states_where_the_angles_come_from(tmp_path, capsys):
    path = write_hip(tmp_path / "x.HIP")
    assert gait_show(_args("--forces", str(path), "--angles", "iso14242-1", show=True)) == 0
    out = capsys.readouterr().out
    assert re.search(r"source .*angles: iso14242-1 cycle scaled from 1 s", out)


def test_pairing_takes_the_load_duration():
    from hipdyn.gait.orthoload_files import OrthoLoadCycle

    phase = np.arange(50) / 50
    loads = OrthoLoadCycle(phase, known_load(phase) * 7, 1.4, 700.0, "L", "s")
    cycle = pair_with_angles(loads, load_gait("iso14242-1"), "ISO")
    assert cycle.period_s == 1.4
    assert cycle.body_mass_kg == pytest.approx(700 / 9.80665, rel=1e-6, abs=0)


# -- malformed files: one clear line each --------------------------------------------------


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"sheet": "N"}, "no sheet 'BW' (sheets: N)"),
    ({"bw": 76.7}, "row 1, column B: expected the body weight in N (300–2000)"),
    ({"last": 90.0}, "never reaches 100 %"),
    ({"swap": True}, "differs from |(Fx, Fy, Fz)|"),
])
def test_bad_xlsx_is_one_line(tmp_path, kwargs, message):
    path = write_xlsx(tmp_path / "Walking_H1.xlsx", **kwargs)
    with pytest.raises(GaitError) as exc:
        read_orthoload_xlsx(path)
    assert message in str(exc.value) and "Walking_H1.xlsx" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_xlsx_that_is_no_workbook(tmp_path):
    path = tmp_path / "Walking_H1.xlsx"
    path.write_text("not a workbook")
    with pytest.raises(GaitError, match=r"Walking_H1\.xlsx: not a readable \.xlsx workbook"):
        read_orthoload_xlsx(path)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"header": "Cycle [%]\tFx [N]\tFy [N]\tFz [N]\tTime [s]"}, "no column 'F [N]'"),
    ({"header": "Phase\tFx\tFy\tFz\tF\tTime"}, "no tab-separated header line with 'Cycle [%]'"),
    ({"bad_cell": "n/a"}, "line 8, column 'Fx': 'n/a' is not a number"),
])
def test_bad_hip_is_one_line(tmp_path, kwargs, message):
    path = write_hip(tmp_path / "bad.HIP", **kwargs)
    with pytest.raises(GaitError) as exc:
        read_orthoload_hip(path)
    assert message in str(exc.value) and "bad.HIP" in str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.slow
def test_bad_trial_csv_is_one_line(tmp_path):
    path, _ = write_trial_csv(tmp_path / "t.csv", fres_scale=1.2)
    with pytest.raises(GaitError, match=r"t\.csv: the table, line \d+: the resultant [\d.]+ "
                                        r"differs"):
        read_orthoload_trial_csv(path)
    nop, _ = write_trial_csv(tmp_path / "np.csv", plate=False)
    with pytest.raises(GaitError, match=r"np\.csv: no force-plate column"):
        prepare_gait(_args("--forces", str(nop)))
    # without a plate a window by hand works
    cycle = prepare_gait(_args("--forces", str(nop), "--window", "0.3:1.38")).cycle
    assert cycle.period_s == pytest.approx(1.08, rel=1e-6, abs=0)


def test_orthoload_misuse(tmp_path):
    path, _ = write_trial_csv(tmp_path / "t.csv")
    with pytest.raises(GaitError, match="give the angles as one cycle"):
        prepare_gait(_args("--forces", str(path), "--angles", "ik.mot"))
    hip = write_hip(tmp_path / "x.HIP")
    with pytest.raises(GaitError, match="drop the window options"):
        prepare_gait(_args("--forces", str(hip), "--angles", "iso14242-1", "--window", "auto"))


def test_orthoload_style_csv_with_fres_is_not_a_trial(tmp_path):
    path = tmp_path / "ol.csv"
    path.write_text("# body_weight_N: 767\n# period_s: 1.1\ncycle [%],Fx [%BW],Fy [%BW],Fz [%BW],"
                    "Fres [%BW]\n" + "\n".join(f"{i * 10},58,-24,-240,250" for i in range(10)))
    assert not is_orthoload_file(path)
    trial, _ = write_trial_csv(tmp_path / "t.csv")
    assert is_orthoload_file(trial)


@pytest.mark.slow
def test_gait_show_plot_of_an_orthoload_trial(tmp_path, capsys):
    path, _ = write_trial_csv(tmp_path / "t.csv")
    plot = tmp_path / "t.png"
    assert gait_show(_args("--forces", str(path), "--plot", str(plot), show=True)) == 0
    out = capsys.readouterr().out
    assert "4 strides (heel strikes from the force plate of t.csv)" in out
    assert plot.read_bytes()[:4] == b"\x89PNG"


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# additions for tests/test_gait_orthoload_files.py (uses its known_load, write_xlsx, write_hip,
# write_trial_csv, BW_N, _args and its imports)
# put the import at the top of the file


def test_hip_samples_and_period_with_a_time_column_not_starting_at_zero(tmp_path):
    path = write_hip(tmp_path / "late.HIP", period=1.2)
    lines = path.read_text().splitlines()
    # the same cycle cut from a longer recording: Time [s] runs 3.5 … 4.7 s
    shifted = [line.rsplit("\t", 1)[0] + f"\t{float(line.rsplit(chr(9), 1)[1]) + 3.5:.4f}"
               for line in lines[2:]]
    path.write_text("\n".join(lines[:2] + shifted) + "\n")
    loads = read_orthoload_hip(path)
    assert loads.period_s == pytest.approx(1.2, rel=1e-6, abs=0)
    assert loads.phase.size == 100 and loads.phase[0] == 0.0
    # sample k is the force at phase k / 100 (the 100 % row dropped, not the 0 % one)
    want = known_load(loads.phase) * BW_N / 100
    assert np.max(np.abs(loads.force_N - want)) < 1e-3


def test_xlsx_body_mass_option_wins_over_the_sheet(tmp_path):
    path = write_xlsx(tmp_path / "Walking_H1.xlsx")
    cycle = prepare_gait(_args("--forces", str(path), "--angles", "iso14242-1",
                               "--body-mass", "80")).cycle
    assert cycle.body_mass_kg == pytest.approx(80.0, rel=1e-12, abs=0)
    # the newtons still come from the sheet's %BW × its body weight
    want = known_load(np.array([0.25]))[:, [1, 2, 0]] * BW_N / 100
    assert cycle.evaluate(np.array([0.25]))[3] == pytest.approx(want, rel=1e-4, abs=0)


def test_trial_csv_body_mass_and_sd_channels(tmp_path):
    path, _ = write_trial_csv(tmp_path / "t.csv")
    prepared = prepare_gait(_args("--forces", str(path), "--angles", "iso14242-1"))
    assert prepared.cycle.body_mass_kg == pytest.approx(860 / 9.80665, rel=1e-9, abs=0)
    # angles come from elsewhere: their SD is unknown; the load's SD is the strides'
    assert prepared.blended == "force"
    assert np.isnan(prepared.sd[:, :3]).all() and np.isfinite(prepared.sd[:, 3:]).all()


def test_trial_csv_body_weight_in_kg(tmp_path):
    path, _ = write_trial_csv(tmp_path / "t.csv")
    path.write_text(path.read_text().replace("Body weight [N]: 860", "Body weight: 87.7 kg"))
    olt = read_orthoload_trial_csv(path)
    assert olt.body_weight_N == pytest.approx(87.7 * 9.80665, rel=1e-12, abs=0)


def test_trial_csv_negative_plate_load(tmp_path):
    path, events = write_trial_csv(tmp_path / "t.csv")
    lines = path.read_text().splitlines()
    flipped = [line.rsplit(";", 1)[0] + ";" + f"{-float(line.rsplit(';', 1)[1]):.5f}"
               for line in lines[5:]]
    path.write_text("\n".join(lines[:5] + flipped) + "\n")
    strikes = read_orthoload_trial_csv(path).heel_strikes_s
    assert strikes.size == events.size and np.max(np.abs(strikes - events)) < 0.01


def test_hip_loads_with_opensim_angles_take_the_side(tmp_path):
    kin = str(Path(__file__).resolve().parents[1] / "gait_data" / "opensim_subject01"
              / "subject01_walk1_Kinematics.sto")
    hip = write_hip(tmp_path / "x.HIP", period=1.2)
    phase = np.linspace(0.0, 0.95, 20)
    for side in (None, "r", "l"):
        opts = ("--side", side) if side else ()
        cycle = prepare_gait(_args("--forces", str(hip), "--angles", kin,
                                   "--window", "0.618:1.853", *opts)).cycle
        motion = prepare_gait(_args("--angles", kin, "--window", "0.618:1.853",
                                    "--side", side or "r", show=True),
                              allow_angles_only=True).cycle
        assert cycle.period_s == pytest.approx(1.2, rel=1e-9, abs=0)
        got = cycle.evaluate(phase * cycle.period_s)[0]
        want = motion.evaluate(phase * motion.period_s)[0]
        assert np.max(np.abs(got - want)) < 1e-6
