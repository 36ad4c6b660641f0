"""Hostile input through the command line: every case is one line on stderr, the right exit
code, and never a traceback.

Each case builds its input in a fresh folder (damaged result files, paths that cannot be
written, absurd numbers, bad scheduler addresses, ...) and runs ``python -m hipdyn.cli`` in
a subprocess, as a user's shell would.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from hipdyn.errors import NonPhysicalStateError
from hipdyn.gait import iso14242_1
from hipdyn.params import Case


def hipdyn(*args: str, cwd: Path | None = None, timeout: float = 300):
    # wide help text: argparse would otherwise wrap names at their hyphens
    env = {**os.environ, "COLUMNS": "250"}
    return subprocess.run([sys.executable, "-m", "hipdyn.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=env)


def assert_one_line(proc, code: int = 2, fragment: str = "") -> str:
    err = proc.stderr.strip()
    assert "Traceback" not in err, err
    assert proc.returncode == code, (proc.returncode, err)
    assert err.count("\n") == 0, err
    assert err.startswith("hipdyn: "), err
    assert fragment in err, err
    return err


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory) -> Path:
    """A wear run stopped after its first of two geometry updates (checkpoint written)."""
    import hipdyn.runner as runner

    out = tmp_path_factory.mktemp("interrupted") / "run"
    # the fixed two-update schedule of the Hertz-patch mode (the solved schedule's own
    # resume is tested in tests/test_running_in.py)
    case = Case().replace(friction={"law": "none"},
                          wear={"mesh_level": 4, "horizon_Mc": 0.5, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})
    original = runner.CaseRunner._update
    calls = {"n": 0}

    def failing(self, st):
        calls["n"] += 1
        if calls["n"] == 2:
            raise NonPhysicalStateError("injected failure in update 2", t=0.5)
        return original(self, st)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner.CaseRunner, "_update", failing)
        with pytest.raises(NonPhysicalStateError):
            runner.run_case(case, iso14242_1(), out)
    assert (out / "checkpoint.npz").is_file()
    return out


def _copy(src: Path, tmp: Path, name: str = "r") -> Path:
    dest = tmp / name
    shutil.copytree(src, dest)
    return dest


def _edit_json(path: Path, data) -> None:
    path.write_text(json.dumps(data))


def _npz_with(path: Path, **changes) -> None:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    np.savez(path, **arrays)


def _junk_server(payload: bytes) -> int:
    """A TCP server on 127.0.0.1 that answers every connection with ``payload`` (one thread,
    stops by itself after a few connections or 30 s)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    srv.settimeout(30)

    def serve():
        with srv:
            for _ in range(4):
                try:
                    conn, _ = srv.accept()
                except OSError:
                    return
                with conn:
                    conn.sendall(payload)

    threading.Thread(target=serve, daemon=True).start()
    return srv.getsockname()[1]


def _sweep_file(tmp: Path, grid: str = '"friction.law" = ["none"]') -> Path:
    path = tmp / "s.toml"
    path.write_text(f"[grid]\n{grid}\n")
    return path


#: a peer answering with a huge "length" (Dask would try to allocate it) and an HTTP server
JUNK = b"\xff" * 64
HTTP_REPLY = b"HTTP/1.1 400 Bad Request\r\n\r\n"

# each builder gets (tmp, done, interrupted) and returns the argument list
HOSTILE = {
    # ---- paths ------------------------------------------------------------------------
    "run --out ''": (lambda t, d, i: ["run", "--out", ""], "empty directory name"),
    "run --gait ''": (lambda t, d, i: ["run", "--gait", "", "--out", t / "o"], "--gait ''"),
    "gait show --gait ''": (lambda t, d, i: ["gait", "show", "--gait", ""], "names no gait"),
    "run --angles ''": (lambda t, d, i: ["run", "--angles", "", "--out", t / "o"], "--angles"),
    "run --out at a file": (lambda t, d, i: ["run", "--out", _touch(t / "f")], "a file of that"),
    "run --out inside a sweep's folder": (lambda t, d, i: [
        "run", "--no-wear", "--out", _sweep_folder(t) / "extra"], "inside a sweep's folder"),
    "run --out inside a study's folder": (lambda t, d, i: [
        "run", "--no-wear", "--out", _study_folder(t) / "cases" / "x"],
        "inside a population study's folder"),
    # a failure of the dynamics names the input it came from
    "run with a load out of the cup": (lambda t, d, i: [
        "run", "--no-wear", "--cycles", "1", "--gait", _outward_load_csv(t), "--out", t / "o"],
        "(gait input: --gait "),
    "run --out below a file": (lambda t, d, i: ["run", "--out", _touch(t / "f") / "sub"],
                               "cannot create"),
    "run --out in /proc": (lambda t, d, i: ["run", "--out", "/proc/hipdyn-no/such"],
                           "cannot create"),
    "run --out over a complete run": (lambda t, d, i: ["run", "--no-wear", "--out",
                                                       _copy(d, t)], "already holds"),
    "view --png below a file": (lambda t, d, i: ["view", _copy(d, t), "--png",
                                                 _touch(t / "f") / "m.png"], "cannot create"),
    "view --html at a folder": (lambda t, d, i: ["view", _copy(d, t), "--html", t],
                                "is a folder"),
    "view --png ''": (lambda t, d, i: ["view", _copy(d, t), "--png", ""], "empty file name"),
    "compare --csv below a file": (lambda t, d, i: ["compare", _copy(d, t), "--csv",
                                                    _touch(t / "f") / "x.csv"], "cannot"),
    # ---- resume -----------------------------------------------------------------------
    "resume with --friction": (lambda t, d, i: ["run", "--resume", _copy(i, t), "--friction",
                                                "stribeck"], "--friction cannot be given"),
    "resume with --couple": (lambda t, d, i: ["run", "--resume", _copy(i, t), "--couple",
                                              "mop-cocrmo-uhmwpe"], "--couple"),
    "resume with --mc": (lambda t, d, i: ["run", "--resume", _copy(i, t), "--mc", "5"], "--mc"),
    "resume with --out": (lambda t, d, i: ["run", "--resume", _copy(i, t), "--out", t / "x"],
                          "--out"),
    "resume a missing folder": (lambda t, d, i: ["run", "--resume", t / "nothing"],
                                "no case.toml"),
    "resume ''": (lambda t, d, i: ["run", "--resume", ""], "empty directory name"),
    "resume a complete run": (lambda t, d, i: ["run", "--resume", _copy(d, t)], "complete"),
    "resume after case.toml was edited": (lambda t, d, i: ["run", "--resume", _edited_case(
        _copy(i, t))], "was changed after the run started"),
    "resume a truncated checkpoint": (lambda t, d, i: ["run", "--resume", _truncate(
        _copy(i, t) / "checkpoint.npz")], "checkpoint"),
    "resume a checkpoint that is text": (lambda t, d, i: ["run", "--resume", _write(
        _copy(i, t) / "checkpoint.npz", "hello")], "checkpoint"),
    "resume a checkpoint of another mesh level": (lambda t, d, i: ["run", "--resume",
                                                                   _other_mesh(_copy(i, t))],
                                                  "wear.mesh_level"),
    "resume with garbage status.json": (lambda t, d, i: ["run", "--resume", _write(
        _copy(i, t) / "status.json", "{not json")], "status.json"),
    "resume with a damaged gait.npz": (lambda t, d, i: ["run", "--resume", _truncate(
        _copy(i, t) / "gait.npz")], "gait.npz"),
    # ---- readers ----------------------------------------------------------------------
    "view a failed run": (lambda t, d, i: ["view", _copy(i, t), "--png", t / "m.png"],
                          "the run failed"),
    "view an interrupted run": (lambda t, d, i: ["view", _state(_copy(d, t), "running"),
                                                 "--png", t / "m.png"], "interrupted"),
    "compare a failed run": (lambda t, d, i: ["compare", _copy(d, t, "a"), _copy(i, t, "b")],
                             "the run failed"),
    "view with summary.json null": (lambda t, d, i: ["view", _write(_copy(d, t) / "summary.json",
                                                                    "null"), "--png", t / "m.png"],
                                    "expected a JSON object"),
    "view with summary.json a list": (lambda t, d, i: ["view", _write(
        _copy(d, t) / "summary.json", "[1, 2]"), "--png", t / "m.png"], "found list"),
    "view with status.json a list": (lambda t, d, i: ["view", _write(
        _copy(d, t) / "status.json", "[]"), "--png", t / "m.png"], "status"),
    "view with status.json garbage": (lambda t, d, i: ["view", _write(
        _copy(d, t) / "status.json", "\x00\x01"), "--png", t / "m.png"], "status.json"),
    "view a truncated wear npz": (lambda t, d, i: ["view", _truncate(
        _copy(d, t) / "wear_cup.npz"), "--png", t / "m.png"], "wear_cup.npz"),
    "view a wear npz that is text": (lambda t, d, i: ["view", _write(
        _copy(d, t) / "wear_head.npz", "PK junk"), "--png", t / "m.png"], "wear_head.npz"),
    "view wear arrays of mismatched length": (lambda t, d, i: ["view", _short_depth(
        _copy(d, t)), "--png", t / "m.png"], "one value per node"),
    "view a truncated timeseries": (lambda t, d, i: ["view", _truncate(
        _copy(d, t) / "timeseries.parquet"), "--png", t / "m.png"], "timeseries.parquet"),
    # ---- viewer options ---------------------------------------------------------------
    "view --port 99999": (lambda t, d, i: ["view", _copy(d, t), "--port", "99999"], "65535"),
    "view --port 0": (lambda t, d, i: ["view", _copy(d, t), "--port", "0"], "65535"),
    "view --host junk": (lambda t, d, i: ["view", _copy(d, t), "--host", "no such host!"],
                         "--host"),
    "view --host ''": (lambda t, d, i: ["view", _copy(d, t), "--host", ""], "--host"),
    "view --map-extent -5": (lambda t, d, i: ["view", _copy(d, t), "--png", t / "m.png",
                                              "--map-extent", "-5"], "(0, 180]"),
    "compare --digits 0": (lambda t, d, i: ["compare", _copy(d, t), "--digits", "0"], "1–17"),
    # ---- case numbers -----------------------------------------------------------------
    "output interval of 1e-12 s": (lambda t, d, i: ["run", _write(
        t / "c.toml", "[integrator]\noutput_interval_s = 1e-12\n"), "--out", t / "o"],
        "output_interval_s"),
    "step budget 1e20": (lambda t, d, i: ["run", _write(
        t / "c.toml", "[integrator]\nmax_steps_per_cycle = 100000000000000000000\n"),
        "--out", t / "o"], "max_steps_per_cycle"),
    "a million cycles per update": (lambda t, d, i: ["run", "--cycles", "1000000", "--out",
                                                     t / "o"], "run.cycles"),
    "1e9 Mc in 10 000 000 updates": (lambda t, d, i: ["run", "--mc", "1e9", "--update-every",
                                                      "100", "--out", t / "o"], "10 000"),
    "negative horizon": (lambda t, d, i: ["run", "--mc", "-1", "--out", t / "o"], "horizon_Mc"),
    "nan horizon": (lambda t, d, i: ["run", "--mc", "nan", "--out", t / "o"], "finite"),
    "a 50 ps gait cycle": (lambda t, d, i: ["run", "--gait", _tiny_period_csv(t), "--out",
                                            t / "o"], "a cycle of"),
    "misspelt key keeps its unit": (lambda t, d, i: ["run", _write(
        t / "c.toml", "[geometry]\nradial_clearence_um = 50\n"), "--out", t / "o"],
        "radial_clearance_um"),
    "case file that is a folder": (lambda t, d, i: ["run", t, "--out", t / "o"], "case file"),
    "case file that is binary": (lambda t, d, i: ["run", _bytes(t / "c.toml", b"\xff\xfe\x00"),
                                                  "--out", t / "o"], "UTF-8"),
    "gait CSV that is a folder": (lambda t, d, i: ["run", "--gait", _mkdir(t / "g.csv"),
                                                   "--out", t / "o"], "g.csv"),
    "--cycles 0": (lambda t, d, i: ["run", "--cycles", "0", "--out", t / "o"], "run.cycles"),
    "--update-every 0": (lambda t, d, i: ["run", "--update-every", "0", "--out", t / "o"],
                         "update_interval_Mc"),
    "--body-mass -1": (lambda t, d, i: ["run", "--gait", "iso14242-1", "--body-mass", "-1",
                                        "--out", t / "o"], "--body-mass"),
    "--window with --gait": (lambda t, d, i: ["run", "--window", "0:1", "--out", t / "o"],
                             "--window"),
    "unknown couple": (lambda t, d, i: ["run", "--couple", "coc-alumnia", "--out", t / "o"],
                       "coc-alumina"),
    "view an empty folder": (lambda t, d, i: ["view", _mkdir(t / "empty"), "--png",
                                              t / "m.png"], "not a hipdyn result directory"),
    "view a missing folder": (lambda t, d, i: ["view", t / "nothing", "--png", t / "m.png"],
                              "no such result directory"),
    "compare a missing folder": (lambda t, d, i: ["compare", _copy(d, t), t / "nothing"],
                                 "no such result directory"),
    # ---- sweep ------------------------------------------------------------------------
    "sweep --scheduler ''": (lambda t, d, i: ["sweep", _sweep_file(t), "--out", t / "o",
                                              "--scheduler", ""], "empty address"),
    "sweep --scheduler ucx://": (lambda t, d, i: ["sweep", _sweep_file(t), "--out", t / "o",
                                                  "--scheduler", "ucx://127.0.0.1:8786"],
                                 "not supported"),
    "sweep --scheduler bad port": (lambda t, d, i: ["sweep", _sweep_file(t), "--out", t / "o",
                                                    "--scheduler", "tcp://127.0.0.1:99999"],
                                   "1–65535"),
    "sweep --scheduler junk answer": (lambda t, d, i: [
        "sweep", _sweep_file(t), "--out", t / "o", "--scheduler",
        f"tcp://127.0.0.1:{_junk_server(JUNK)}"], "not a Dask scheduler"),
    "sweep --scheduler HTTP answer": (lambda t, d, i: [
        "sweep", _sweep_file(t), "--out", t / "o", "--scheduler",
        f"127.0.0.1:{_junk_server(HTTP_REPLY)}"],
        "not a Dask scheduler"),
    "sweep of 90 000 cases, dry run": (lambda t, d, i: [
        "sweep", _sweep_file(t, "\n".join(
            f'"geometry.{k}" = [{", ".join(str(v) for v in vals)}]' for k, vals in (
                ("radial_clearance_um", range(20, 50)), ("cup_inclination_deg", range(30, 60)),
                ("cup_anteversion_deg", range(0, 100))))), "--dry-run"], "90,000 cases"),
    "sweep --workers 0": (lambda t, d, i: ["sweep", _sweep_file(t), "--workers", "0"],
                          "--workers 0"),
    "sweep --mc on a swept horizon": (lambda t, d, i: [
        "sweep", _sweep_file(t, '"wear.horizon_Mc" = [1.0, 2.0]'), "--mc", "0.5", "--dry-run"],
        "is swept"),
    "sweep --out at a file": (lambda t, d, i: ["sweep", _sweep_file(t), "--out",
                                               _touch(t / "f")], "a file of that"),
}


def _touch(path: Path) -> Path:
    path.write_text("not a folder\n")
    return path


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path.parent if path.name in ("checkpoint.npz", "summary.json", "status.json",
                                        "wear_head.npz", "wear_cup.npz", "gait.npz") else path


def _bytes(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _mkdir(path: Path) -> Path:
    path.mkdir()
    return path


def _truncate(path: Path) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    return path.parent


def _state(out: Path, state: str) -> Path:
    _edit_json(out / "status.json", {"state": state, "update": 1, "updates": 2})
    return out


def _edited_case(out: Path) -> Path:
    # the friction law only (other sections carry law keys too, e.g. the creep law)
    text = (out / "case.toml").read_text().replace('\nlaw = "none"', '\nlaw = "stribeck"')
    (out / "case.toml").write_text(text)
    return out


def _other_mesh(out: Path) -> Path:
    # the case says mesh level 5 now, consistently in case.toml and the checkpoint
    text = (out / "case.toml").read_text().replace("mesh_level = 4", "mesh_level = 5")
    (out / "case.toml").write_text(text)
    _npz_with(out / "checkpoint.npz", case_toml=np.array(text))
    return out


def _short_depth(out: Path) -> Path:
    with np.load(out / "wear_cup.npz") as z:
        depth = z["depth_m"][:-7]
    _npz_with(out / "wear_cup.npz", depth_m=depth)
    return out


def _sweep_folder(tmp: Path) -> Path:
    """A sweep's folder as hipdyn writes it from its start (no manifest at its root)."""
    folder = _mkdir(tmp / "sweep")
    _write(folder / "sweep.toml", '[sweep]\n"friction.law" = ["none"]\n')
    _mkdir(folder / "cases")
    return folder


def _study_folder(tmp: Path) -> Path:
    """A finished study's folder: its manifest and its table."""
    folder = _mkdir(tmp / "study")
    _write(folder / ".hipdyn-manifest.json", '{"files": {}}')
    _write(folder / "study.csv", "sample,volumetric_wear_total_mm3_per_Mc\n")
    return folder


def _outward_load_csv(tmp: Path) -> Path:
    rows = "\n".join(f"{k * 0.05:.2f},0,0,0,0,1000,0" for k in range(20))
    return _write(tmp / "out.csv", "# force_frame: pelvis\ntime [s],flexion [deg],adduction "
                  f"[deg],rotation [deg],Fx [N],Fy [N],Fz [N]\n{rows}\n")


def _tiny_period_csv(tmp: Path) -> Path:
    rows = "\n".join(f"{k * 1e-11:.3e},0,0,0,0,-1000,0" for k in range(5))
    return _write(tmp / "tiny.csv", "# force_frame: pelvis\ntime [s],flexion [deg],adduction "
                  f"[deg],rotation [deg],Fx [N],Fy [N],Fz [N]\n{rows}\n")


@pytest.mark.slow
@pytest.mark.parametrize("label", list(HOSTILE))
def test_hostile_input_is_one_line(label, tmp_path, small_result_dir, interrupted):
    build, fragment = HOSTILE[label]
    args = build(tmp_path, small_result_dir, interrupted)
    assert_one_line(hipdyn(*args, cwd=tmp_path), 2, fragment)


def test_internal_error_is_exit_1_with_a_pointer_to_verbose(monkeypatch, capsys):
    import hipdyn.cli as cli

    def broken(args):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(cli, "cmd_run", broken)  # the parser is built inside main()
    assert cli.main(["run"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "internal error: ZeroDivisionError: planted" in err
    assert "--verbose" in err and "Traceback" not in err
    # --verbose after the sub-command shows the traceback too
    assert cli.main(["run", "--verbose"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError" in err


def test_oserror_is_exit_2(monkeypatch, capsys):
    import hipdyn.cli as cli

    def broken(args):
        raise PermissionError(13, "Permission denied", "/some/file")

    monkeypatch.setattr(cli, "cmd_run", broken)
    assert cli.main(["run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("hipdyn: error: /some/file: Permission denied; check the path and that it is "
                   "writable (and the free disk space)")


@pytest.mark.slow
def test_version_and_help():
    from hipdyn import __version__
    from hipdyn.couples import COUPLES

    proc = hipdyn("--version")
    assert proc.returncode == 0 and proc.stdout.strip() == f"hipdyn {__version__}"
    text = hipdyn("run", "--help").stdout
    for name in COUPLES:
        assert name in text
    assert "default stribeck" in text and "default hipdyn-results" in text
    assert "--force" in text
    sweep = hipdyn("sweep", "--help").stdout
    assert "--mc" in sweep and "--no-wear" in sweep and "--friction" in sweep


@pytest.mark.slow
def test_failed_sweep_with_quiet_says_one_line(tmp_path):
    sweep = _sweep_file(tmp_path, '"geometry.radial_clearance_um" = [0.001]')
    proc = hipdyn("sweep", sweep, "--out", tmp_path / "o", "--quiet", "--workers", "1",
                  "--no-plots")
    assert proc.returncode == 1
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and "1 of 1 cases failed" in err and "Traceback" not in err
    assert proc.stdout == ""
