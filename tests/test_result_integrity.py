"""A result directory that cannot lie: no stale files, one writer, checked readers, honest
resume, a live status, reproducible case.toml, ParaView files that VTK reads back."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import default_sigint

from hipdyn.atomic import atomic_target, remove_stale_temporaries
from hipdyn.dirlock import DirectoryLock
from hipdyn.errors import DislocationError, ResultsError
from hipdyn.gait import GaitCycle, iso14242_1
from hipdyn.params import Case
from hipdyn.resultdir import ResultDir, write_npz_atomic
from hipdyn.results import load_results, read_state
from hipdyn.run_inputs import gait_warnings
from hipdyn.runner import run_case
from hipdyn.vtkxml import read_pvd, read_vtp

ROOT = Path(__file__).resolve().parents[1]
OPENSIM = ROOT / "gait_data" / "opensim_subject01"
#: a wear run of 200 updates on a coarse mesh: it runs for minutes unless interrupted
#: (the fixed schedule of the Hertz-patch mode: a checkpoint after every update)
LONG_CASE = """
[friction]
law = "none"
[wear]
mesh_level = 4
horizon_Mc = 250.0
update_interval_Mc = 0.25
pressure = "hertz"
"""
#: updates of LONG_CASE: long enough (~6 min) that the run is still going when the test
#: interrupts it, even when the commands the test runs meanwhile compile kernels first
LONG_UPDATES = 1000


def hipdyn(*args, **kw):
    return subprocess.run([sys.executable, "-m", "hipdyn.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=600, **kw)


def _start(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "hipdyn.cli", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)


def _wait_for(predicate, proc: subprocess.Popen, timeout: float = 180.0) -> None:
    start = time.monotonic()
    while not predicate():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < timeout, "timed out"
        time.sleep(0.02)


def _summary(out: Path) -> dict:
    s = json.loads((out / "summary.json").read_text())
    s.pop("wall_time_s")
    return s


# ---- stale results -----------------------------------------------------------------------

@pytest.mark.slow
def test_force_replaces_a_wear_run_and_leaves_no_stale_wear(small_result_dir, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    (out / "notes.txt").write_text("mine")
    (out / ".summary.json.abc123.hipdyn-tmp.json").write_text("{")  # left by a killed writer
    proc = hipdyn("run", "--no-wear", "--friction", "none", "--out", out, "--quiet")
    assert proc.returncode == 2 and "already holds a hipdyn run" in proc.stderr
    assert (out / "wear_cup.npz").is_file(), "a refused run touches nothing"
    proc = hipdyn("run", "--no-wear", "--friction", "none", "--out", out, "--quiet", "--force")
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in out.iterdir()}
    assert not {n for n in names if n.startswith("wear_")}, names
    assert "vtk" not in names and "checkpoint.npz" not in names
    assert (out / "notes.txt").read_text() == "mine", "--force deletes only hipdyn's files"
    assert not any("hipdyn-tmp" in n for n in names)
    assert read_state(out)["state"] == "complete"
    assert not load_results(out).wear


def test_readers_refuse_incomplete_runs_unless_asked(small_result_dir, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    status = json.loads((out / "status.json").read_text())
    for state, fragment in (("failed", "the run failed"), ("running", "interrupted")):
        (out / "status.json").write_text(json.dumps({**status, "state": state}))
        with pytest.raises(ResultsError, match=fragment):
            load_results(out)
        assert load_results(out, allow_incomplete=True).state["state"] == state


def test_atomic_writer_unlinks_its_temporary_on_failure(tmp_path):
    with pytest.raises(RuntimeError), atomic_target(tmp_path / "x.json") as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / ".a.json.k2j3_x.hipdyn-tmp.json").write_text("{")
    (tmp_path / ".hidden").write_text("not ours")
    removed = remove_stale_temporaries(tmp_path)
    assert [p.name for p in removed] == [".a.json.k2j3_x.hipdyn-tmp.json"]
    assert (tmp_path / ".hidden").is_file()


def test_a_refused_resume_leaves_the_runs_status_as_it_was(tmp_path, small_result_dir,
                                                         small_case, iso_gait):
    """Resuming a complete run is refused, and the run stays complete: the refusal used to
    mark it failed at update 0, and a second --resume then ran it all again."""
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    before = (out / "status.json").read_bytes()
    with pytest.raises(ResultsError, match="complete"):
        run_case(small_case, iso_gait, out, resume=True)
    assert (out / "status.json").read_bytes() == before
    assert read_state(out)["state"] == "complete"
    load_results(out)                              # still reads as a whole run


def test_a_full_disk_says_what_to_do_and_keeps_the_old_file(tmp_path):
    """A write that runs out of disk (ENOSPC, as a checkpoint on a full disk) is one
    ResultsError saying the disk is full and how to go on; the file it was replacing and the
    folder are as they were."""
    import errno

    target = tmp_path / "checkpoint.npz"
    target.write_bytes(b"old")
    with pytest.raises(ResultsError) as exc, atomic_target(target) as tmp:
        tmp.write_bytes(b"partial")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert "the disk is full" in str(exc.value) and "--resume" in str(exc.value)
    assert target.read_bytes() == b"old" and list(tmp_path.iterdir()) == [target]
    with pytest.raises(ResultsError) as other, atomic_target(target) as tmp:
        raise OSError(errno.EACCES, "Permission denied")
    assert "disk is full" not in str(other.value)


# ---- one writer at a time ----------------------------------------------------------------

def test_lock_is_exclusive_and_released(tmp_path):
    with DirectoryLock(tmp_path):
        assert (tmp_path / ".hipdyn.lock").read_text().strip() == str(os.getpid())
        with pytest.raises(ResultsError, match=f"pid {os.getpid()}"):
            DirectoryLock(tmp_path).acquire()
    assert not (tmp_path / ".hipdyn.lock").exists()
    DirectoryLock(tmp_path).acquire().release()


@pytest.mark.slow
def test_concurrent_writer_is_refused_and_status_is_live(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(LONG_CASE)
    out = tmp_path / "run"
    first = _start("run", case, "--out", out, "--quiet")
    try:
        # the checkpoint is written first, then the live status that reports it
        _wait_for(lambda: (out / "checkpoint.npz").is_file()
                  and read_state(out).get("update", 0) >= 1, first)
        status = read_state(out)
        assert status["state"] == "running" and status["updates"] == LONG_UPDATES
        assert status["update"] >= 1 and status["mc_done"] == pytest.approx(
            0.25 * status["update"], abs=0)
        assert status["pid"] == first.pid
        second = hipdyn("run", "--no-wear", "--out", out, "--force", "--quiet")
        assert second.returncode == 2
        err = second.stderr.strip()
        assert err.count("\n") == 0 and f"another hipdyn process (pid {first.pid})" in err
        view = hipdyn("view", out, "--png", tmp_path / "m.png")
        assert view.returncode == 2 and "still in progress" in view.stderr
        resume = hipdyn("run", "--resume", out)
        assert resume.returncode == 2 and "another hipdyn process" in resume.stderr
        later = read_state(out)["update"]
        assert later >= status["update"]
    finally:
        first.send_signal(signal.SIGINT)
        # generous: on a cold kernel cache under load the run may be inside a compile
        # when the interrupt comes, and Python handles it only when the compile returns
        assert first.wait(timeout=300) == 130, first.communicate()
    # Ctrl-C is no failure: the state stays running (the lock is gone), which readers
    # report as an interrupted run to resume ("failed" told the user to fix the input)
    state = read_state(out)
    assert state["state"] == "running" and "interrupted" in state["interrupted"]
    view = hipdyn("view", out, "--png", tmp_path / "m2.png")
    assert view.returncode == 2 and "interrupted" in view.stderr and "--resume" in view.stderr
    assert not (out / ".hipdyn.lock").exists()
    assert (out / "checkpoint.npz").is_file() and not (out / "summary.json").exists()
    assert 'law = "none"' in (out / "case.toml").read_text()


# ---- resume ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def two_updates():
    # the fixed two-update schedule of the Hertz-patch mode (checkpoint after update 1);
    # the solved schedule's resume: tests/test_reliability.py, tests/test_running_in.py
    return Case().replace(friction={"law": "none"},
                          wear={"mesh_level": 4, "horizon_Mc": 0.5, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})


@pytest.fixture(scope="module")
def reference(two_updates, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref") / "run"
    run_case(two_updates, iso14242_1(), out)
    return out


@pytest.mark.slow
def test_resume_without_a_checkpoint_starts_from_scratch(two_updates, reference, tmp_path):
    """Killed before the first checkpoint: case.toml and gait.npz suffice."""
    out = tmp_path / "run"
    out.mkdir()
    for name in ("case.toml", "gait.npz"):
        shutil.copy2(reference / name, out / name)
    ResultDir(out).set_state("running", update=0)
    (out / ".checkpoint.npz.zz9_q.hipdyn-tmp.npz").write_bytes(b"PK")
    proc = hipdyn("run", "--resume", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert _summary(out) == _summary(reference)
    assert not any("hipdyn-tmp" in p.name for p in out.iterdir())


@pytest.mark.slow
def test_resume_continues_from_the_checkpoint(two_updates, reference, tmp_path, monkeypatch):
    from helpers import kill_in_update

    out = tmp_path / "run"
    restore = kill_in_update(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        run_case(two_updates, iso14242_1(), out)
    restore()
    assert read_state(out)["update"] == 1
    proc = hipdyn("run", "--resume", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert _summary(out) == _summary(reference)
    assert [t for t, _ in read_pvd(out / "wear_cup.pvd")] == [0.25, 0.5]


@pytest.mark.slow
def test_resume_after_a_geometry_edit_names_the_edit(two_updates, tmp_path, monkeypatch):
    """A cup inclination edited in DIR/case.toml after the first checkpoint: the refusal
    names the edit (it named the mesh sizes, as if wear.mesh_level had changed, because the
    rim's cut moves the cup's nodes)."""
    from helpers import kill_in_update

    out = tmp_path / "run"
    restore = kill_in_update(monkeypatch, 2)
    with pytest.raises(KeyboardInterrupt):
        run_case(two_updates, iso14242_1(), out)
    restore()
    text = (out / "case.toml").read_text()
    assert "cup_inclination_deg = 45.0" in text
    (out / "case.toml").write_text(text.replace("cup_inclination_deg = 45.0",
                                                "cup_inclination_deg = 50.0"))
    proc = hipdyn("run", "--resume", out, "--quiet")
    assert proc.returncode == 2
    assert "was changed after the run started" in proc.stderr
    assert "cup_inclination" in proc.stderr and "mesh_level" not in proc.stderr


def test_resume_refuses_a_case_that_differs_from_case_toml(two_updates, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "case.toml").write_text(two_updates.to_toml())
    ResultDir(out).set_state("running")
    ResultDir(out).save_gait(iso14242_1())
    other = two_updates.replace(friction={"law": "stribeck"})
    with pytest.raises(ResultsError, match=r"friction\.law"):
        run_case(other, iso14242_1(), out, resume=True)


def test_resume_refuses_an_edited_case_toml_before_the_first_checkpoint(two_updates, tmp_path):
    """Killed before its first checkpoint, then DIR/case.toml edited: the resume is refused
    (it ran the edited case as the run's own, and left a case.toml the manifest no longer
    proves); unedited, the same directory resumes (tests above)."""
    out = tmp_path / "run"
    d = ResultDir(out)
    d.write_text("case.toml", two_updates.to_toml())
    d.save_gait(iso14242_1())
    d.set_state("running", update=0)
    edited = two_updates.replace(friction={"law": "stribeck"})
    (out / "case.toml").write_text(edited.to_toml())
    with pytest.raises(ResultsError, match=r"case\.toml was changed after the run started"):
        run_case(edited, iso14242_1(), out, resume=True)
    assert (out / "case.toml").read_text() == edited.to_toml()


# ---- what the summary says ---------------------------------------------------------------

@pytest.mark.slow
def test_quasistatic_with_friction_says_friction_is_ignored(tmp_path):
    proc = hipdyn("run", "--mode", "quasistatic", "--no-wear", "--out", tmp_path / "q")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "q" / "summary.json").read_text())
    assert any("friction is ignored" in w for w in summary["warnings"])
    assert "friction is ignored" in proc.stdout


@pytest.mark.slow
def test_zero_load_and_wear_beyond_the_clearance_are_warned(tmp_path):
    iso = iso14242_1()
    zero = GaitCycle(iso.time_s, iso.angles_rad, np.zeros_like(iso.force_N), iso.period_s,
                     name="no load")
    # unloaded, nothing holds the head in the open cup: it leaves over the rim and the run
    # stops with one clear error; the zero load itself is the gait's warning
    case = Case().replace(friction={"law": "none"}, wear={"enabled": False})
    with pytest.raises(DislocationError, match="the hip load does not hold it"):
        run_case(case, zero, tmp_path / "zero")
    assert any("hip load is zero" in w for w in gait_warnings(zero))
    # an absurd horizon in one fixed update (Hertz-patch mode): metres of wear
    huge = Case().replace(friction={"law": "none"},
                          wear={"mesh_level": 4, "horizon_Mc": 400.0, "update_interval_Mc": 400.0,
                                "pressure": "hertz"})
    summary = run_case(huge, iso, tmp_path / "huge")
    assert any("exceeds the radial clearance" in w for w in summary["warnings"])


@pytest.mark.slow
def test_a_horizon_no_implant_lives_is_refused_before_anything_runs(tmp_path):
    """1e9 Mc as one update used to run on for minutes with no output."""
    proc = hipdyn("run", "--mc", "1e9", "--update-every", "1e9", "--out", tmp_path / "r")
    assert proc.returncode == 2 and "wear.horizon_Mc = 1e+09" in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_progress_lines_when_stderr_is_not_a_terminal(tmp_path):
    proc = hipdyn("run", "--friction", "none", "--mc", "0.5", "--update-every", "0.25",
                  "--out", tmp_path / "p")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    # the default (solved) schedule chooses ΔN <= 0.25 Mc (its count is not known ahead)
    # and reports at its checkpoints (before each re-run of the dynamics) and at the end
    assert len(lines) >= 1, lines
    assert all("update " in line and "of 0.5 Mc" in line and "µm/Mc" in line for line in lines)
    assert "0.5 of 0.5 Mc" in lines[-1]
    assert "elapsed" in lines[0] and lines[-1].endswith("(complete)")
    quiet = hipdyn("run", "--no-wear", "--out", tmp_path / "q", "--quiet")
    assert quiet.stderr == "" and quiet.stdout == ""


# ---- case.toml reproduces the run --------------------------------------------------------

def _opensim_run(out: Path) -> subprocess.CompletedProcess:
    """The bundled OpenSim trial's one gait cycle, without wear or friction, into ``out``."""
    return hipdyn("run", "--angles", OPENSIM / "subject01_walk1_Kinematics.sto", "--forces",
                  OPENSIM / "subject01_JointReaction_ReactionLoads.sto", "--window",
                  "0.618:1.853", "--body-mass", "72.6", "--no-wear", "--friction", "none",
                  "--out", out, "--quiet")


@pytest.mark.slow
def test_opensim_run_is_reproduced_by_its_case_toml(tmp_path):
    first = tmp_path / "first"
    proc = _opensim_run(first)
    assert proc.returncode == 0, proc.stderr
    text = (first / "case.toml").read_text()
    assert 'file = "gait.csv"' in text
    again = tmp_path / "again"
    proc = hipdyn("run", first / "case.toml", "--out", again, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _summary(again) == _summary(first)
    a = pd.read_parquet(first / "timeseries.parquet")
    b = pd.read_parquet(again / "timeseries.parquet")
    assert a.equals(b)


@pytest.mark.slow
def test_csv_gait_lands_in_gait_file(tmp_path):
    csv = ROOT / "gait_data" / "iso14242-1.csv"
    proc = hipdyn("run", "--gait", csv, "--no-wear", "--out", tmp_path / "c", "--quiet")
    assert proc.returncode == 0, proc.stderr
    import tomllib

    # the result directory keeps its own copy: DIR/case.toml reruns it wherever the CSV goes
    gait = tomllib.loads((tmp_path / "c" / "case.toml").read_text())["gait"]
    assert gait["file"] == "gait.csv" and gait["name"] != str(csv)
    assert (tmp_path / "c" / "gait.csv").is_file()


@pytest.mark.slow
def test_a_case_files_relative_gait_reruns_from_the_result_directory(tmp_path):
    """gait.file relative to its case file is recorded absolute, so DIR/case.toml reruns
    the same cycle from DIR (it was kept relative and read against DIR: no such file, or
    a decoy of that name); a run that replaces DIR reading DIR/gait.csv keeps its copy."""
    (tmp_path / "cases").mkdir()
    (tmp_path / "csv").mkdir()
    shutil.copy(ROOT / "gait_data" / "iso14242-1.csv", tmp_path / "csv" / "cycle.csv")
    (tmp_path / "cases" / "c.toml").write_text('[gait]\nfile = "../csv/cycle.csv"\n'
                                               '[friction]\nlaw = "none"\n')
    first = tmp_path / "out" / "first"
    proc = hipdyn("run", tmp_path / "cases" / "c.toml", "--no-wear", "--out", first, "--quiet")
    assert proc.returncode == 0, proc.stderr
    gait = tomllib.loads((first / "case.toml").read_text())["gait"]
    assert gait["file"] == "gait.csv" and (first / "gait.csv").is_file()
    # a decoy where the relative name would land from DIR
    (tmp_path / "out" / "csv").mkdir()
    iso = (ROOT / "gait_data" / "iso14242-1.csv").read_text().splitlines()
    slow = [ln for ln in iso if ln.startswith("#")] + ["# period_s: 1.4"] + [
        ln for ln in iso if not ln.startswith("#")]
    (tmp_path / "out" / "csv" / "cycle.csv").write_text("\n".join(slow) + "\n")
    again = tmp_path / "again"
    proc = hipdyn("run", first / "case.toml", "--out", again, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert _summary(again) == _summary(first)
    # --gait DIR/gait.csv --out DIR --force: DIR/case.toml still names a gait that exists
    opensim = tmp_path / "osim"
    proc = _opensim_run(opensim)
    assert proc.returncode == 0, proc.stderr
    proc = hipdyn("run", "--gait", opensim / "gait.csv", "--no-wear", "--friction", "none",
                  "--out", opensim, "--force", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert tomllib.loads((opensim / "case.toml").read_text())["gait"]["file"] == "gait.csv"
    assert (opensim / "gait.csv").is_file()
    proc = hipdyn("run", opensim / "case.toml", "--out", tmp_path / "o2", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert _summary(tmp_path / "o2") == _summary(opensim)


def test_builtin_gait_stays_a_name(small_result_dir):
    import tomllib

    gait = tomllib.loads((small_result_dir / "case.toml").read_text())["gait"]
    assert {k: gait[k] for k in ("name", "period_s", "file")} == {
        "name": "iso14242-1", "period_s": 1.0, "file": ""}
    # the file-input keys stay empty: nothing but the name loads this gait
    assert not any(gait.get(k) for k in ("angles", "forces", "grf", "window", "stride"))
    assert not (small_result_dir / "gait.csv").exists()


# ---- ParaView ----------------------------------------------------------------------------

def test_vtp_and_pvd_read_back_with_vtk(small_result_dir):
    res = load_results(small_result_dir)
    for name in ("head", "cup"):
        field = res.wear[name]
        points, faces, arrays = read_vtp(small_result_dir / f"wear_{name}.vtp")
        head = (small_result_dir / f"wear_{name}.vtp").read_bytes()[:400]
        assert b'compressor="vtkZLibDataCompressor"' in head
        assert set(arrays) == {"wear_depth_um", "wear_rate_um_per_Mc", "node_area_mm2"}
        np.testing.assert_allclose(points, field.vertices_m * 1e3, rtol=0, atol=1e-12)
        assert np.array_equal(faces, field.faces)
        np.testing.assert_allclose(arrays["wear_depth_um"], field.depth_m * 1e6, rtol=1e-12,
                                   atol=0)
        np.testing.assert_allclose(arrays["wear_rate_um_per_Mc"], field.rate_m_per_Mc * 1e6,
                                   rtol=1e-12, atol=0)
        np.testing.assert_allclose(arrays["node_area_mm2"], field.areas_m2 * 1e6, rtol=1e-12,
                                   atol=0)
        steps = read_pvd(small_result_dir / f"wear_{name}.pvd")
        assert [t for t, _ in steps] == [0.25, 0.5]
        depths = []
        for _, rel in steps:
            pts, tri, a = read_vtp(small_result_dir / rel)
            # the series is single precision, LZ4 (the final field above is double, zlib)
            assert pts.dtype == np.float32 and a["wear_depth_um"].dtype == np.float32
            assert b'compressor="vtkLZ4DataCompressor"' in (small_result_dir / rel
                                                              ).read_bytes()[:400]
            assert np.array_equal(tri, field.faces)
            np.testing.assert_allclose(pts, field.vertices_m * 1e3, rtol=0, atol=2e-6)
            depths.append(float(a["wear_depth_um"].max()))
        assert 0 < depths[0] < depths[1]
        assert depths[1] == pytest.approx(field.depth_m.max() * 1e6, rel=1e-7, abs=0)


def test_vtk_reader_sees_the_arrays(small_result_dir):
    """The reader ParaView uses, called directly: point arrays by name."""
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    reader = vtkXMLPolyDataReader()
    reader.SetFileName(str(small_result_dir / "wear_cup.vtp"))
    reader.Update()
    data = reader.GetOutput().GetPointData()
    names = {data.GetArrayName(k) for k in range(data.GetNumberOfArrays())}
    assert {"wear_depth_um", "wear_rate_um_per_Mc"} <= names
    assert reader.GetOutput().GetNumberOfCells() > 0


@pytest.fixture
def small_disk(tmp_path):
    """A 96 kB tmpfs (root only: skipped where it cannot be mounted)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({proc.stderr.strip()})")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


@pytest.mark.slow
def test_a_full_disk_is_one_line_a_failed_status_and_no_lock(small_disk):
    out = small_disk / "r"
    proc = hipdyn("run", "--no-wear", "--cycles", "1", "--friction", "none", "--out", out,
                  "--quiet")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "No space left on device" in proc.stderr and str(out) in proc.stderr
    assert read_state(out)["state"] == "failed"
    assert not (out / ".hipdyn.lock").exists()
    assert not [p for p in out.iterdir() if "hipdyn-tmp" in p.name]


def test_vtk_on_a_full_disk_names_the_file_and_the_reason(small_disk, capfd):
    from hipdyn.vtkxml import write_vtp

    rng = np.random.default_rng(1)
    points = rng.random((20000, 3))
    with pytest.raises(ResultsError, match=r"a\.vtp: cannot write the ParaView file \(the disk "
                                           r"is full\)"):
        write_vtp(small_disk / "a.vtp", points, rng.integers(0, 20000, (40000, 3)),
                  {"d": rng.random(20000)})
    assert "vtkXMLPolyDataWriter" not in capfd.readouterr().err, "VTK's own report is silenced"
    assert list(small_disk.iterdir()) == []


def test_ply_writer_is_the_plain_ascii_format(tmp_path):
    """write_ply's one-format-call body is byte for byte the row-by-row ASCII PLY."""
    from hipdyn.mesh import icosphere, write_ply

    v, f = icosphere(2)
    scalars = {"wear_depth_um": np.linspace(0.0, 1.2345678901, len(v)),
               "node_area_mm2": np.full(len(v), 1e-3 / 3)}
    write_ply(tmp_path / "m.ply", v * 14.0, f, scalars)
    cols = np.column_stack([v * 14.0, *scalars.values()])
    lines = ["ply", "format ascii 1.0", f"element vertex {len(v)}",
             "property float x", "property float y", "property float z",
             *[f"property float {k}" for k in scalars],
             f"element face {len(f)}", "property list uchar int vertex_indices", "end_header",
             *[" ".join(f"{x:.9g}" for x in row) for row in cols],
             *[f"3 {a} {b} {c}" for a, b, c in f]]
    assert (tmp_path / "m.ply").read_text() == "\n".join(lines) + "\n"


def test_series_frames_are_spaced_in_cycles(tmp_path, small_case, iso_gait, monkeypatch):
    """One frame per horizon / VTK_MAX_SNAPSHOTS: the first update in each, and the last."""
    import hipdyn.runner as runner

    monkeypatch.setattr(runner, "VTK_MAX_SNAPSHOTS", 2)
    case = small_case.replace(wear={"horizon_Mc": 1.0, "update_interval_Mc": 0.25})
    out = tmp_path / "r"
    runner.run_case(case, iso_gait, out)
    # updates end at 0.25, 0.5, 0.75, 1.0 Mc; frames of 0.5 Mc: 0.75 shares 0.5's
    for name in ("head", "cup"):
        assert [t for t, _ in read_pvd(out / f"wear_{name}.pvd")] == [0.25, 0.5, 1.0]
        assert sorted(p.name for p in (out / "vtk").glob(f"wear_{name}_u*.vtp")) == [
            f"wear_{name}_u0001.vtp", f"wear_{name}_u0002.vtp", f"wear_{name}_u0004.vtp"]


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# proposed additions to tests/test_result_integrity.py (new import: write_npz_atomic)


@pytest.mark.parametrize("name", ["wear_history.csv", "summary.json", "wear_cup.npz"])
def test_a_data_file_changed_after_the_run_is_refused(small_result_dir, tmp_path, name):
    """A complete run whose data file no longer hashes to its manifest entry (a truncated
    wear_history.csv was read without a word) is refused by name; the intact copy loads, and
    allow_incomplete still reads whatever is there."""
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    assert load_results(out).summary is not None
    data = (out / name).read_bytes()
    if name == "wear_cup.npz":             # still a valid wear field, with other depths
        with np.load(out / name) as z:
            arrays = dict(z)
        arrays["depth_m"] = arrays["depth_m"] * 0.5
        np.savez_compressed(out / name, **arrays)
    else:
        (out / name).write_bytes(data[: len(data) // 2] if name != "summary.json"
                                 else data.replace(b"}", b', "edited": 1}', 1))
    with pytest.raises(ResultsError, match=rf"{name.replace('.', r'[.]')}: changed since"):
        load_results(out)
    if name == "summary.json":
        assert load_results(out, allow_incomplete=True).summary["edited"] == 1


def test_a_folder_or_file_that_is_no_result_is_named_as_such(tmp_path):
    """An empty folder is 'not a hipdyn result directory' (it was told to resume a run it
    never held), a file is a file (it was told to 'hipdyn run --out' onto it)."""
    with pytest.raises(ResultsError, match="not a hipdyn result directory"):
        load_results(tmp_path)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ResultsError, match="a file, not a result directory"):
        load_results(tmp_path / "afile")


def test_a_failed_status_written_in_place_is_refused(small_result_dir, tmp_path):
    """mark_failed's full-disk fallback writes only {"state", "error"} (no update)."""
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    (out / "status.json").write_text(json.dumps({"state": "failed", "error": "disk full"}))
    with pytest.raises(ResultsError, match=r"the run failed.*disk full"):
        load_results(out)


def test_an_unknown_state_word_is_a_damaged_status(small_result_dir, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    status = json.loads((out / "status.json").read_text())
    for word in ("done", "Complete", None):
        (out / "status.json").write_text(json.dumps({**status, "state": word}))
        with pytest.raises(ResultsError, match=r"is not one of running, complete, failed"):
            read_state(out)
        with pytest.raises(ResultsError, match=r"status\.json"):
            load_results(out)


@pytest.mark.parametrize("damage, fragment", [
    (lambda z, n: z["faces"].__setitem__((0, 0), n), "outside"),
    (lambda z, n: z["rate_m_per_Mc"].__setitem__(0, np.nan), "NaN or inf"),
])
def test_a_damaged_wear_field_is_refused(small_result_dir, tmp_path, damage, fragment):
    out = tmp_path / "r"
    shutil.copytree(small_result_dir, out)
    with np.load(out / "wear_cup.npz") as f:
        z = {k: f[k].copy() for k in f.files}
    damage(z, len(z["directions"]))
    write_npz_atomic(out / "wear_cup.npz", **z)
    with pytest.raises(ResultsError, match=rf"wear_cup\.npz: inconsistent wear field.*{fragment}"):
        load_results(out)
