"""Bad gait input: one clear GaitError naming file, line/column, expectation and remedy."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hipdyn.errors import GaitError
from hipdyn.gait import read_hipdyn_csv, read_opensim, read_orthoload_csv, read_storage
from hipdyn.gait.opensim import read_opensim_trial
from hipdyn.gait.options import add_gait_input_arguments
from hipdyn.gait.show import add_gait_show_arguments, gait_show

RAW = Path(__file__).resolve().parents[1] / "gait_data" / "opensim_subject01"
KIN = RAW / "subject01_walk1_Kinematics.sto"
JR = RAW / "subject01_JointReaction_ReactionLoads.sto"

HEADER = "time [s],flexion [deg],adduction [deg],rotation [deg],Fx [N],Fy [N],Fz [N]"
GOOD_ROWS = ["0,10,1,2,0,-500,50", "0.25,20,2,1,10,-900,60", "0.5,0,0,0,5,-700,40",
             "0.75,-10,-1,-2,0,-300,30"]


def _csv(tmp_path, lines, meta=("# force_frame: pelvis",), name="walk.csv"):
    path = tmp_path / name
    path.write_text("\n".join([*meta, *lines]) + "\n")
    return path


def _message(fn, *args, **kwargs) -> str:
    with pytest.raises(GaitError) as exc:
        fn(*args, **kwargs)
    message = str(exc.value)
    assert "\n" not in message                     # one line for the CLI
    return message


def _csv_error(tmp_path, lines, meta=("# force_frame: pelvis",), **kw) -> str:
    return _message(read_hipdyn_csv, _csv(tmp_path, lines, meta), **kw)


# -- hipdyn CSV ---------------------------------------------------------------------


def test_empty_file(tmp_path):
    path = tmp_path / "walk.csv"
    path.write_text("  \n")
    msg = _message(read_hipdyn_csv, path)
    assert "walk.csv: the gait CSV is empty" in msg and "docs/gait_input.md" in msg


def test_binary_garbage(tmp_path):
    path = tmp_path / "walk.csv"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    msg = _message(read_hipdyn_csv, path)
    assert "walk.csv: line 2: binary byte 0x1a" in msg and "expected a text gait CSV" in msg


def test_missing_file_and_directory(tmp_path):
    assert "nope.csv: no such gait CSV; check the path" in _message(
        read_hipdyn_csv, tmp_path / "nope.csv")
    assert "is a directory" in _message(read_hipdyn_csv, tmp_path)


def test_missing_column(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace(",Fz [N]", ""), *(r[:r.rfind(",")]
                                                                 for r in GOOD_ROWS)])
    assert "walk.csv: no 'fz' column" in msg and "'Fy [N]'" in msg and "add it" in msg


def test_duplicate_column(tmp_path):
    msg = _csv_error(tmp_path, [HEADER + ",fy [N]", *(r + ",1" for r in GOOD_ROWS)])
    assert "walk.csv: line 2: column 8 'fy [N]' duplicates column 6 'Fy [N]'" in msg


@pytest.mark.parametrize("bad", ["nan", "inf", "-Infinity"])
def test_nan_and_inf(tmp_path, bad):
    rows = [*GOOD_ROWS[:2], f"0.5,{bad},0,0,5,-700,40", GOOD_ROWS[3]]
    msg = _csv_error(tmp_path, [HEADER, *rows])
    assert f"walk.csv: line 5, column 2 'flexion [deg]': {bad} is not a finite number" in msg


def test_not_a_number(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, GOOD_ROWS[0], "0.25,20,2,1,abc,-900,60", *GOOD_ROWS[2:]])
    assert "walk.csv: line 4, column 5 'Fx [N]': 'abc' is not a number" in msg


def test_single_sample(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, GOOD_ROWS[0]])
    assert "walk.csv: a single sample (line 3)" in msg and "at least 4" in msg


@pytest.mark.parametrize(("t", "word"), [("0.25", "repeats"), ("0.1", "goes back from")])
def test_non_monotonic_or_repeated_time(tmp_path, t, word):
    rows = [*GOOD_ROWS[:2], f"{t},0,0,0,5,-700,40", GOOD_ROWS[3]]
    msg = _csv_error(tmp_path, [HEADER, *rows])
    assert f"walk.csv: line 5, column 1 'time [s]': time {t} {word} the previous row (line 4)" \
        in msg


def test_unknown_unit(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("Fx [N]", "Fx [lbf]"), *GOOD_ROWS])
    assert "walk.csv: column 5 'Fx [lbf]': unknown unit [lbf]" in msg
    assert "[N], [kN], [%BW], [BW]" in msg


def test_missing_unit(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("flexion [deg]", "flexion"), *GOOD_ROWS])
    assert "walk.csv: column 2 'flexion' has no unit" in msg and "[deg], [rad]" in msg


def test_units_in_a_row_of_their_own(tmp_path):
    """A spreadsheet export's unit row under a unit-less header is named as such (it was
    reported as a missing unit, the row itself as a row of gaps); a header that is merely
    repeated, or a text cell in one column, is not taken for units."""
    bare = "time,flexion,adduction,rotation,Fx,Fy,Fz"
    msg = _csv_error(tmp_path, [bare, "s,deg,deg,deg,N,N,N", *GOOD_ROWS])
    assert "walk.csv: line 3 holds the units ('s', 'deg', 'deg', 'deg', ...)" in msg
    assert "'time [s]' in the header on line 2 and remove line 3" in msg
    for units in ("s,deg,deg,deg,N,N,N,", ",deg,deg,deg,N,N,N"):     # trailing comma, blank
        msg = _csv_error(tmp_path, [bare, units, *GOOD_ROWS])
        assert "line 3 holds the units" in msg and "remove line 3" in msg, units
    timed = _csv_error(tmp_path, ["time [s]" + bare[4:], ",deg,deg,deg,N,N,N", *GOOD_ROWS])
    assert "line 3 holds the units" in timed and "'flexion [deg]'" in timed
    again = _csv_error(tmp_path, [bare, bare, *GOOD_ROWS])
    assert "row of their own" not in again and "has no unit" in again
    text = _csv_error(tmp_path, [bare, "0,10,1,2,0,HS,50", *GOOD_ROWS])
    assert "row of their own" not in text and "has no unit" in text


def test_missing_force_frame(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS], meta=("# force_fram: pelvis",))
    assert "walk.csv: no '# force_frame:' line" in msg and "'force_fram'" in msg
    assert "'# force_frame: femur'" in msg


def test_unknown_force_frame(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS], meta=("# force_frame: cup",))
    assert "walk.csv: line 1: force frame 'cup' unknown; expected one of pelvis, femur" in msg


def test_percent_bw_without_body_mass(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("[N]", "[%BW]"), *GOOD_ROWS])
    assert "walk.csv: column 5 'Fx [%BW]' is in body weights" in msg and "--body-mass" in msg


def test_wrong_number_of_values(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, GOOD_ROWS[0], "0.25,20,2,1,10,-900", *GOOD_ROWS[2:]])
    assert "walk.csv: line 4: 6 values, expected 7" in msg


def test_rows_beyond_the_period(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS], meta=("# force_frame: pelvis",
                                                          "# period_s: 0.6"))
    assert "walk.csv: line 7, column 1 'time [s]': t = 0.75 s lies beyond the period 0.6 s" in msg


def test_closing_row_must_repeat_first(tmp_path, caplog):
    """A closing row far off the first row is refused; one slightly off (a 101-point export
    of a recorded cycle) is dropped with a warning, the first row kept as the start."""
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS, "1.0,10,1,2,0,-620,50"],
                     meta=("# force_frame: pelvis", "# period_s: 1"))
    assert "walk.csv: line 8: the row at t = period (closing row)" in msg
    assert "(line 4)" in msg and "column 6 'Fy [N]' by 20 % of its range" in msg
    assert "remove the row or make it equal" in msg
    path = _csv(tmp_path, [HEADER, *GOOD_ROWS, "1.0,10,1,2,0,-520,50"],
                meta=("# force_frame: pelvis", "# period_s: 1"))
    with caplog.at_level(logging.WARNING, logger="hipdyn"):
        cycle = read_hipdyn_csv(path)
    assert len(cycle.time_s) == 4 and cycle.force_N[0, 1] == -500.0
    assert "column 6 'Fy [N]' by 3.3 % of its range; the first row is kept" in caplog.text
    # without period_s the row cannot be told from a sample: read as one, and said so on a
    # 0-100 % grid of 11 rows (not on a grid of 10, which no closing row ends)
    rows = [f"{0.1 * k:.1f},{10 + 5 * np.sin(0.2 * np.pi * k):.4f},1,2,0,"
            f"{-900 + 400 * np.cos(0.2 * np.pi * k) + (10 if k == 10 else 0):.1f},50"
            for k in range(11)]
    for n, said in ((11, True), (10, False)):
        caplog.clear()
        path = _csv(tmp_path, [HEADER, *rows[:n]], name=f"e{n}.csv")
        with caplog.at_level(logging.WARNING, logger="hipdyn"):
            cycle = read_hipdyn_csv(path)
        assert len(cycle.time_s) == n
        assert ("add '# period_s: 1'" in caplog.text) is said, caplog.text


def test_force_beyond_physical_bound(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("Fy [N]", "Fy [kN]"), *GOOD_ROWS])
    assert "walk.csv: line 3, column 6 'Fy [kN]': -500 is beyond 100000 N" in msg
    assert "check the unit" in msg


def test_radians_declared_but_degrees_given(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("flexion [deg]", "flexion [rad]"), *GOOD_ROWS])
    assert "walk.csv: line 3, column 2 'flexion [rad]': 10 is beyond 6.28319 rad" in msg


def test_no_header_and_no_rows(tmp_path):
    assert "walk.csv: no header line" in _csv_error(tmp_path, [], meta=("# force_frame: pelvis",
                                                                      "# note: x"))
    assert "walk.csv: no data rows after the header on line 2" in _csv_error(tmp_path, [HEADER])


def test_percent_cycle_without_period(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace("time [s]", "cycle [%]"), *GOOD_ROWS])
    assert "walk.csv: column 1 'cycle [%]' gives the phase in %" in msg and "# period_s" in msg


def test_bad_and_repeated_metadata(tmp_path):
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS], meta=("# force_frame: pelvis",
                                                          "# period_s: soon"))
    assert "walk.csv: line 2: '# period_s: soon' is not a positive number" in msg
    msg = _csv_error(tmp_path, [HEADER, *GOOD_ROWS], meta=("# force_frame: pelvis",
                                                          "# force_frame: femur"))
    assert "walk.csv: line 2: '# force_frame:' given twice (first on line 1)" in msg


def test_semicolon_separated(tmp_path):
    msg = _csv_error(tmp_path, [HEADER.replace(",", ";"), *(r.replace(",", ";")
                                                           for r in GOOD_ROWS)])
    assert "walk.csv: line 2: the header is not comma-separated" in msg


def test_degrees_looking_like_radians_only_warn(tmp_path, caplog):
    rows = [f"{0.25 * i},{0.3 * i},0.05,0.01,0,-500,0" for i in range(4)]
    with caplog.at_level(logging.WARNING, logger="hipdyn"):
        read_hipdyn_csv(_csv(tmp_path, [HEADER, *rows]))
    assert "walk.csv: angle columns are declared in degrees" in caplog.text
    assert "looks like radians" in caplog.text


# -- OpenSim ---------------------------------------------------------------------------


def _sto(tmp_path, text, name="trial.sto"):
    path = tmp_path / name
    path.write_text(text)
    return path


STO_HEAD = "Coordinates\nversion=1\nnRows=5\nnColumns=4\ninDegrees=yes\nendheader\n"
STO_LABELS = "time\thip_flexion_r\thip_adduction_r\thip_rotation_r\n"
STO_ROWS = "".join(f"{0.1 * i:.2f}\t{10 + i}\t1\t-2\n" for i in range(5))


def test_storage_without_endheader(tmp_path):
    msg = _message(read_storage, _sto(tmp_path, "time\thip_flexion_r\n0\t1\n"))
    assert "trial.sto: no 'endheader' line; expected an OpenSim .mot/.sto file" in msg


def test_storage_row_with_missing_value(tmp_path):
    rows = STO_ROWS.replace("0.20\t12\t1\t-2", "0.20\t12\t1")
    msg = _message(read_storage, _sto(tmp_path, STO_HEAD + STO_LABELS + rows))
    assert "trial.sto: line 10: 3 values, expected 4 (one per label on line 7)" in msg


def test_storage_nan_names_line_and_label(tmp_path):
    """A gap in a column hipdyn reads stops it at that line and column; a gap in one it does
    not read (a knee angle) is no error (it was: any NaN anywhere was fatal)."""
    from hipdyn.gait.opensim import hip_angles

    rows = STO_ROWS.replace("0.30\t13", "0.30\tNaN")
    path = _sto(tmp_path, STO_HEAD + STO_LABELS + rows)
    msg = _message(lambda p: hip_angles(read_storage(p), "r"), path)
    assert "trial.sto: line 11, column 2 'hip_flexion_r': nan is not a finite number" in msg
    knee = "".join(f"{0.1 * i:.2f}\t{10 + i}\t1\t-2\t{'NaN' if i == 3 else 5}\n"
                   for i in range(5))
    head = STO_HEAD.replace("nColumns=4", "nColumns=5")
    path = _sto(tmp_path, head + STO_LABELS.rstrip("\n") + "\tknee_angle_r\n" + knee,
                "knee.sto")
    angles = hip_angles(read_storage(path), "r")
    assert np.all(np.isfinite(angles)) and angles.shape == (5, 3)
    for bad in ("inf", "-Infinity"):
        msg = _message(read_storage, _sto(tmp_path, STO_HEAD + STO_LABELS
                                          + STO_ROWS.replace("0.30\t13", f"0.30\t{bad}")))
        assert "line 11, column 2 'hip_flexion_r'" in msg and "not a finite number" in msg


def test_storage_repeated_time(tmp_path):
    rows = STO_ROWS.replace("0.30\t", "0.20\t")
    msg = _message(read_storage, _sto(tmp_path, STO_HEAD + STO_LABELS + rows))
    assert "trial.sto: line 11, column 1 'time': time 0.2 repeats the previous row (line 10)" \
        in msg


def test_storage_bad_in_degrees_flag_and_first_label(tmp_path):
    msg = _message(read_storage, _sto(tmp_path, STO_HEAD.replace("=yes", "=maybe")
                                      + STO_LABELS + STO_ROWS))
    assert "trial.sto: line 5: inDegrees=maybe; expected 'yes' or 'no'" in msg
    msg = _message(read_storage, _sto(tmp_path, STO_HEAD + STO_LABELS.replace("time", "frame")
                                      + STO_ROWS))
    assert "trial.sto: line 7: first column label is 'frame'; expected 'time'" in msg


def test_side_with_no_columns(tmp_path):
    path = _sto(tmp_path, STO_HEAD + STO_LABELS + STO_ROWS)
    msg = _message(read_opensim_trial, path, side="l")
    assert "trial.sto: no 'hip_flexion_l' column for the left hip" in msg
    assert "the file has the right hip; use --side r" in msg
    msg = _message(read_opensim, KIN, JR, side="l")       # left angles exist, forces do not
    assert "subject01_JointReaction_ReactionLoads.sto: no hip_l_* reaction columns" in msg
    assert "the file has the right hip; use --side r" in msg


def test_reaction_file_without_hip_columns(tmp_path):
    msg = _message(read_opensim, KIN, _sto(tmp_path, STO_HEAD + STO_LABELS + STO_ROWS))
    assert "trial.sto: no hip joint reaction columns; expected hip_r_on_femur_r_in_femur_r" in msg


def test_reaction_component_missing(tmp_path):
    text = (STO_HEAD.replace("inDegrees=yes", "inDegrees=no")
            + "time\thip_r_on_femur_r_in_femur_r_fx\thip_r_on_femur_r_in_femur_r_fy\tother\n"
            + "".join(f"{0.1 * i:.2f}\t-100\t-900\t0\n" for i in range(5)))
    msg = _message(read_opensim, KIN, _sto(tmp_path, text, "jr.sto"))
    assert "jr.sto: column 'hip_r_on_femur_r_in_femur_r_fz' missing" in msg


def test_reaction_in_unsupported_frame(tmp_path):
    labels = "\t".join(["time"] + [f"hip_r_on_femur_r_in_tibia_r_f{a}" for a in "xyz"])
    text = STO_HEAD + labels + "\n" + "".join(f"{0.6 + 0.1 * i:.2f}\t-100\t-900\t50\n"
                                              for i in range(5))
    msg = _message(read_opensim, KIN, _sto(tmp_path, text, "jr.sto"))
    assert "jr.sto: hip_r reaction expressed in ['tibia_r']" in msg
    assert "hip_r_on_femur_r_in_ground_f[xyz]" in msg and "express_in_frame" in msg


def test_ground_frame_needs_pelvis_angles(tmp_path):
    labels = "\t".join(["time"] + [f"hip_r_on_femur_r_in_ground_f{a}" for a in "xyz"])
    jr = _sto(tmp_path, STO_HEAD + labels + "\n" + STO_ROWS, "jr.sto")
    msg = _message(read_opensim, _sto(tmp_path, STO_HEAD + STO_LABELS + STO_ROWS), jr)
    assert "trial.sto: no column 'pelvis_tilt' (pelvis orientation" in msg


def test_files_that_do_not_overlap(tmp_path):
    late = _sto(tmp_path, STO_HEAD + STO_LABELS + "".join(f"{5 + 0.1 * i:.2f}\t10\t1\t-2\n"
                                                           for i in range(5)))
    msg = _message(read_opensim, late, JR)
    assert "subject01_JointReaction_ReactionLoads.sto: times 0.5–1.999 s do not overlap" in msg
    assert "trial.sto (5–5.4 s)" in msg


def test_window_outside_the_data():
    msg = _message(read_opensim, KIN, JR, window=(0.2, 3.0))
    assert "subject01_walk1_Kinematics.sto + subject01_JointReaction_ReactionLoads.sto" in msg
    assert "window 0.2:3 s lies outside the data (0.5–1.999 s)" in msg


def test_radian_header_with_degree_values(tmp_path):
    path = _sto(tmp_path, STO_HEAD.replace("=yes", "=no") + STO_LABELS + STO_ROWS)
    msg = _message(read_opensim_trial, path)
    assert "trial.sto: line 8, column 2 'hip_flexion_r': 10 is beyond 6.28319 rad" in msg
    assert "set inDegrees=yes" in msg


def test_files_swapped():
    msg = _message(read_opensim, JR, KIN)
    assert "subject01_JointReaction_ReactionLoads.sto: no hip coordinates" in msg
    assert "pass it as --forces" in msg


# -- OrthoLoad and the command-line functions -------------------------------------------


def test_orthoload_percent_bw_without_body_weight(tmp_path):
    path = tmp_path / "ol.csv"
    path.write_text("# period_s: 1\ncycle [%],Fx [%BW],Fy [%BW],Fz [%BW]\n"
                    + "\n".join(f"{25 * i},50,-20,-200" for i in range(4)) + "\n")
    msg = _message(read_orthoload_csv, path)
    assert "ol.csv: column 2 'Fx [%BW]' is in body weights" in msg


def _show_args(*argv):
    p = argparse.ArgumentParser()
    add_gait_input_arguments(p, allow_angles_only=True)
    add_gait_show_arguments(p)
    return p.parse_args(list(argv))


def test_gait_show_with_bad_inputs(tmp_path):
    bad = _csv(tmp_path, [HEADER.replace("Fz [N]", "Fz [N/m]"), *GOOD_ROWS])
    msg = _message(gait_show, _show_args("--gait", str(bad)))
    assert "walk.csv: column 7 'Fz [N/m]': unknown unit [N/m]" in msg
    msg = _message(gait_show, _show_args("--angles", str(KIN), "--window", "0:0.7"))
    assert "window 0:0.7 s lies outside the data (0.5–1.999 s)" in msg


# -- property: arbitrary bytes raise GaitError only ---------------------------------------

VALID_CSV = ("# force_frame: femur\n# period_s: 1\n# body_mass_kg: 70\n" + HEADER + "\n"
             + "\n".join(GOOD_ROWS) + "\n").encode()
VALID_STO = (STO_HEAD + STO_LABELS + STO_ROWS).encode()
VALID_OLD_STO = ("name old\n\ndatacolumns 4\ndatarows 5\nrange 0 0.4\nendheader\n" + STO_LABELS
                 + STO_ROWS).encode()
VALID_OL = ("# body_weight_N: 700\n# period_s: 1\ncycle [%],Fx [%BW],Fy [%BW],Fz [%BW]\n"
            + "\n".join(f"{25 * i},50,-20,{-200 - i}" for i in range(4)) + "\n").encode()
READERS = [read_hipdyn_csv, read_orthoload_csv, read_opensim]
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def _only_gait_error(tmp_path, data: bytes) -> None:
    path = tmp_path / "fuzz.dat"
    path.write_bytes(data)
    for reader in READERS:
        try:
            cycle = reader(path)
        except GaitError as exc:
            assert str(exc)
        else:
            assert np.all(np.isfinite(cycle.force_N)) and cycle.period_s > 0


@SETTINGS
@given(data=st.binary(max_size=400))
def test_arbitrary_bytes_raise_only_gait_error(tmp_path, data):
    _only_gait_error(tmp_path, data)


def _mutate(base: bytes, edits) -> bytes:
    out = bytearray(base)
    for pos, chunk, cut in edits:
        i = pos % (len(out) + 1)
        out[i:i + cut] = chunk
    return bytes(out)


EDITS = st.lists(st.tuples(st.integers(0, 10_000),
                           st.sampled_from([b"", b",", b"\t", b"\n", b"-", b"e9", b"nan", b".",
                                            b"0", b"#", b"[", b"]", b"%BW", b"\r", b" ", b"=",
                                            b"1e400", b"\xff", b"endheader\n", b"time"])
                           | st.binary(max_size=4),
                           st.integers(0, 6)), max_size=6)


@pytest.mark.slow
@SETTINGS
@given(base=st.sampled_from([VALID_CSV, VALID_STO, VALID_OLD_STO, VALID_OL]), edits=EDITS)
def test_mutated_valid_files_raise_only_gait_error(tmp_path, base, edits):
    _only_gait_error(tmp_path, _mutate(base, edits))
