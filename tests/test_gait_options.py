"""Gait options (gait_from_args, load_gait) and ``gait show`` through their functions."""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import gait_cli_args

from hipdyn.errors import GaitError
from hipdyn.gait import BUILTIN, load_gait
from hipdyn.gait.options import gait_for_case, gait_for_run, gait_from_args, parse_window
from hipdyn.gait.show import gait_show
from hipdyn.params import case_from_dict

DATA = Path(__file__).resolve().parents[1] / "gait_data"
KIN = str(DATA / "opensim_subject01" / "subject01_walk1_Kinematics.sto")
JR = str(DATA / "opensim_subject01" / "subject01_JointReaction_ReactionLoads.sto")
SUBJECT_CSV = str(DATA / "opensim_subject01_walk_r.csv")


_args = gait_cli_args


def test_default_is_builtin_iso():
    cycle = gait_from_args(_args())
    assert cycle.name.startswith("ISO 14242-1:2002")
    assert cycle.peak_force_N() == pytest.approx(3000, rel=1e-6, abs=0)


def test_builtin_names_and_periods():
    for name in BUILTIN:
        assert load_gait(name).period_s == 1.0
    assert load_gait("iso14242-1", period_s=1.2).period_s == 1.2
    assert load_gait("iso14242-1:2014").angles_rad[:, 2].min() == pytest.approx(np.deg2rad(-11),
                                                                                rel=1e-6, abs=0)


def test_gait_csv_and_body_mass():
    cycle = gait_from_args(_args("--gait", SUBJECT_CSV))
    assert cycle.period_s == pytest.approx(1.235, rel=1e-6, abs=0) and cycle.body_mass_kg == 72.6
    iso = gait_from_args(_args("--gait", "iso14242-1", "--body-mass", "80"))
    assert iso.peak_force_bw() == pytest.approx(3000 / (80 * 9.80665) * 100, rel=1e-6, abs=0)


def test_opensim_pair_with_window_equals_shipped_csv():
    cycle = gait_from_args(_args("--angles", KIN, "--forces", JR, "--window", "0.618:1.853",
                                 "--body-mass", "72.6"))
    shipped = load_gait(SUBJECT_CSV)
    t = np.linspace(0, 1.235, 100, endpoint=False)
    assert np.allclose(cycle.evaluate(t)[3], shipped.evaluate(t)[3], atol=1e-5)


def test_orthoload_forces_with_opensim_angles(tmp_path):
    csv = tmp_path / "ol.csv"
    csv.write_text("# body_weight_N: 767\ncycle [%],Fx [%BW],Fy [%BW],Fz [%BW]\n"
                   + "\n".join(f"{i * 10},58,-24,{-100 - 14 * i}" for i in range(10)))
    cycle = gait_from_args(_args("--angles", KIN, "--forces", str(csv), "--window", "0.618:1.853"))
    assert cycle.force_frame == "femur" and cycle.period_s == pytest.approx(1.235, rel=1e-6, abs=0)
    assert cycle.force_N[0] == pytest.approx([-24 * 7.67, -100 * 7.67, 58 * 7.67], rel=1e-6, abs=0)


@pytest.mark.parametrize(("argv", "message"), [
    (["--gait", "iso14242-1", "--angles", KIN], "--gait cannot be combined with --angles"),
    (["--forces", JR], "needs --angles FILE"),
    (["--angles", KIN], "needs --forces FILE"),
    (["--window", "0.6:1.8"], "--window applies to OpenSim files only"),
    (["--gait", SUBJECT_CSV, "--side", "l"], "--side applies to OpenSim files only"),
    (["--angles", KIN, "--forces", JR, "--window", "0.6-1.8"], "expected T0:T1 in seconds"),
    (["--angles", KIN, "--forces", JR, "--window", "1.8:0.6"], "need finite T0 < T1"),
    (["--angles", KIN, "--forces", JR, "--body-mass", "-70"], "--body-mass -70"),
    (["--gait", "iso-typo"], "neither a built-in name (iso14242-1"),
    (["--gait", KIN], "an OpenSim file is not a hipdyn gait CSV"),
])
def test_misuse_is_a_clear_gait_error(argv, message):
    with pytest.raises(GaitError) as exc:
        gait_from_args(_args(*argv))
    assert message in str(exc.value)


def test_parse_window():
    assert parse_window("0.618:1.853") == (0.618, 1.853)


@pytest.mark.slow
def test_gait_show_prints_summary(capsys):
    assert gait_show(_args("--gait", SUBJECT_CSV, show=True)) == 0
    out = capsys.readouterr().out
    assert "duration       1.235 s" in out and "1000 Hz" in out
    assert "peak 2680.2 N (376.5 %BW)" in out
    assert "force frame    femur" in out and "Z-X'-Y''" in out
    assert re.search(r"flexion +-21\.20 +20\.69 +41\.89", out)


@pytest.mark.slow
def test_gait_show_angles_only_and_left_side(capsys):
    assert gait_show(_args("--angles", KIN, "--side", "r", show=True)) == 0
    out = capsys.readouterr().out
    assert "force          none (angles only)" in out
    with pytest.raises(GaitError, match="use --side r"):
        gait_show(_args("--angles", KIN, "--forces", JR, "--side", "l", show=True))


@pytest.mark.slow
def test_gait_show_plot_is_written(tmp_path, capsys):
    out = tmp_path / "cycle.png"
    assert gait_show(_args("--gait", "iso14242-1", "--body-mass", "75", "--plot", str(out),
                           show=True)) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000
    assert not list(tmp_path.glob(".*"))            # no temporary file left behind
    assert str(out) in capsys.readouterr().out


@pytest.mark.parametrize(("plot", "message"), [("x.jpeg", "unknown image type '.jpeg'"),
                                               ("no/such/dir/x.png", "does not exist")])
def test_gait_show_bad_plot_target(tmp_path, plot, message):
    with pytest.raises(GaitError, match=message):
        gait_show(_args("--plot", str(tmp_path / plot), show=True))


def test_gait_show_warns_of_a_period_run_refuses(tmp_path, capsys):
    """A cycle of 0.05 s (milliseconds read as seconds) is shown with the refusal 'hipdyn
    run' gives it, in the same words; a 1-s cycle gets no such line."""
    from hipdyn.gait.csv_writer import write_hipdyn_csv
    from hipdyn.run_inputs import check_run_inputs

    iso = BUILTIN["iso14242-1"](1.0)
    short = tmp_path / "short.csv"
    write_hipdyn_csv(BUILTIN["iso14242-1"](0.05), short)
    assert gait_show(_args("--gait", str(short), show=True)) == 0
    shown = [line for line in capsys.readouterr().out.splitlines() if "refuses" in line]
    assert len(shown) == 1 and shown[0].startswith("warning") and "0.05 s" in shown[0]
    with pytest.raises(GaitError) as refused:
        check_run_inputs(case_from_dict({}), load_gait(str(short)))
    assert str(refused.value) in shown[0]
    ok = tmp_path / "ok.csv"
    write_hipdyn_csv(iso, ok)
    assert gait_show(_args("--gait", str(ok), show=True)) == 0
    assert "refuses" not in capsys.readouterr().out


def test_gait_show_bad_file_raises(tmp_path):
    with pytest.raises(GaitError, match=r"missing\.csv: no such gait CSV"):
        gait_show(_args("--gait", str(tmp_path / "missing.csv"), show=True))


def _cli_has_gait_show() -> bool:
    exe = shutil.which("hipdyn")
    if exe is None:
        return False
    return subprocess.run([exe, "gait", "show", "--help"], capture_output=True).returncode == 0


@pytest.mark.slow
@pytest.mark.skipif(not _cli_has_gait_show(), reason="'hipdyn gait show' not wired yet")
def test_cli_gait_show_end_to_end(tmp_path):
    ok = subprocess.run(["hipdyn", "gait", "show", "--gait", SUBJECT_CSV], capture_output=True,
                        text=True)
    assert ok.returncode == 0 and "376.5 %BW" in ok.stdout
    bad = tmp_path / "bad.csv"
    bad.write_text("# force_frame: pelvis\ntime [s],flexion [deg]\n0,1\n")
    fail = subprocess.run(["hipdyn", "gait", "show", "--gait", str(bad)], capture_output=True,
                          text=True)
    assert fail.returncode == 2
    assert "bad.csv" in fail.stderr and "adduction" in fail.stderr
    assert len(fail.stderr.strip().splitlines()) == 1 and "Traceback" not in fail.stderr


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# additions for tests/test_gait_options.py (imports go to the top of the file)


def test_case_builtin_runs_at_its_period_and_cli_body_mass():
    case = case_from_dict({"gait": {"name": "iso14242-1", "period_s": 1.2}})
    assert gait_for_case(case).period_s == pytest.approx(1.2, rel=1e-12, abs=0)
    gait, _ = gait_for_run(argparse.Namespace(case=None, body_mass=80.0), case)
    assert gait.period_s == pytest.approx(1.2, rel=1e-12, abs=0)
    assert gait.body_mass_kg == pytest.approx(80.0, rel=1e-12, abs=0)
    assert gait.peak_force_bw() == pytest.approx(3000 / (80 * 9.80665) * 100, rel=1e-6, abs=0)


def test_case_body_mass_scales_the_generic_load_and_the_command_line_wins(tmp_path):
    """``[gait] body_mass_kg`` gives a case file's generic load its mass (it could only come
    from --body-mass); --body-mass wins over it; the run's case records the mass it used;
    an implausible value is refused by its key, and 0 means not given."""
    from hipdyn.gait.generic import PEAK_BODY_WEIGHTS
    from hipdyn.params import load_case

    path = tmp_path / "case.toml"

    def case_with(mass: str):
        path.write_text(f'[gait]\nangles = "{KIN}"\nforces = "generic"\n'
                        f'window = "0.618:1.853"\n{mass}\n')
        return load_case(path)

    case = case_with("body_mass_kg = 80")
    gait, recorded = gait_for_run(argparse.Namespace(case=str(path), body_mass=None), case)
    assert gait.body_mass_kg == pytest.approx(80.0, rel=1e-12, abs=0)
    assert gait.peak_force_bw() == pytest.approx(100 * PEAK_BODY_WEIGHTS, rel=1e-3, abs=0)
    assert recorded.gait.body_mass_kg == pytest.approx(80.0, rel=1e-12, abs=0)
    light, _ = gait_for_run(argparse.Namespace(case=str(path), body_mass=60.0), case)
    assert light.body_mass_kg == pytest.approx(60.0, rel=1e-12, abs=0)
    assert light.peak_force_N() == pytest.approx(0.75 * gait.peak_force_N(), rel=1e-9, abs=0)
    with pytest.raises(GaitError, match="body_mass_kg = -5"):
        gait_for_run(argparse.Namespace(case=str(path), body_mass=None),
                     case_with("body_mass_kg = -5"))
    with pytest.raises(GaitError, match=r"body_mass_kg = 72\.6"):
        gait_for_run(argparse.Namespace(case=str(path), body_mass=None), case_with(""))
    iso, recorded = gait_for_run(argparse.Namespace(case=None, body_mass=None),
                                 case_from_dict({"gait": {"body_mass_kg": 0}}))
    assert iso.body_mass_kg is None and recorded.gait.body_mass_kg == 0.0
    # what the run records is the mass it used: --body-mass over the case's, on the case
    # file's gait and on a command-line gait alike
    _, recorded = gait_for_run(argparse.Namespace(case=str(path), body_mass=60.0), case)
    assert recorded.gait.body_mass_kg == pytest.approx(60.0, rel=1e-12, abs=0)
    args = gait_cli_args("--gait", SUBJECT_CSV, "--body-mass", "90")
    args.case = None
    cli, recorded = gait_for_run(args, case_from_dict({"gait": {"body_mass_kg": 80}}))
    assert cli.body_mass_kg == pytest.approx(90.0, rel=1e-12, abs=0)
    assert recorded.gait.body_mass_kg == pytest.approx(90.0, rel=1e-12, abs=0)
    with pytest.raises(GaitError, match=r"^--body-mass -5"):
        gait_for_run(argparse.Namespace(case=str(path), body_mass=-5.0), case)
