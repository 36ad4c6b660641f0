"""OpenSim .mot/.sto reading, frame variants, sides, and the subject01 cycle."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hipdyn.gait import read_hipdyn_csv, read_opensim, read_opensim_trial, read_storage
from hipdyn.gait.opensim import grf_heel_strikes, write_storage

RAW = Path(__file__).resolve().parents[1] / "gait_data" / "opensim_subject01"
KIN = RAW / "subject01_walk1_Kinematics.sto"
JR = RAW / "subject01_JointReaction_ReactionLoads.sto"
IK = RAW / "subject01_walk1_ik.mot"
WINDOW = (0.618, 1.853)
MASS = 72.6
FEMUR_COLS = [f"hip_r_on_femur_r_in_femur_r_f{a}" for a in "xyz"]


@pytest.fixture(scope="module")
def subject01():
    return read_opensim(KIN, JR, window=WINDOW, body_mass_kg=MASS)


@pytest.fixture(scope="module")
def storages():
    return read_storage(KIN), read_storage(JR)


def _file_force(jr, cols=FEMUR_COLS):
    return jr.data[:, [jr.index(c) for c in cols]]


def test_storage_headers_of_the_real_files(storages):
    kin, jr = storages
    assert kin.data.shape == (1500, 24) and kin.in_degrees is True
    assert jr.data.shape == (151, 28) and jr.in_degrees is False
    assert kin.time_s[0] == 0.5 and jr.time_s[-1] == pytest.approx(1.999, abs=1e-9)
    ik = read_storage(IK)                     # 60 Hz, blank and free-text header lines
    assert ik.data.shape == (73, 24) and ik.header["nrows"] == "73"


def test_ik_ranges_match_provenance():
    trial = read_opensim_trial(IK)
    deg = np.rad2deg(trial.angles_rad)
    assert np.allclose(deg.min(axis=0), [-22.0, -7.5, -10.5], atol=0.15)
    assert np.allclose(deg.max(axis=0), [21.5, 5.9, 3.4], atol=0.15)
    assert np.all(trial.force_N == 0)


def test_reaction_on_pelvis_is_minus_reaction_on_femur(storages):
    _, jr = storages
    on_pelvis = _file_force(jr, [c.replace("on_femur_r", "on_pelvis") for c in FEMUR_COLS])
    assert np.allclose(on_pelvis, -_file_force(jr), atol=1e-6)


def test_subject01_cycle_matches_the_file(subject01, storages):
    _, jr = storages
    assert subject01.period_s == pytest.approx(1.235, rel=1e-6, abs=0)
    assert subject01.force_frame == "femur"
    inside = (jr.time_s >= WINDOW[0]) & (jr.time_s <= WINDOW[1])
    file_mag = np.linalg.norm(_file_force(jr)[inside], axis=1)
    assert file_mag.max() == pytest.approx(2668.8, abs=0.5)
    assert subject01.peak_force_N() == pytest.approx(file_mag.max(), rel=0.01, abs=0)
    assert subject01.peak_force_bw() == pytest.approx(375, abs=3)      # PROVENANCE: 3.75 BW
    # samples away from the blend window are the file's own numbers
    t = jr.time_s[inside][:80]
    assert np.allclose(subject01.evaluate(t - WINDOW[0])[3], _file_force(jr)[inside][:80],
                       atol=1e-6)


def test_subject01_load_presses_head_into_the_dome(subject01):
    t = np.linspace(0, subject01.period_s, 2000, endpoint=False)
    f_femur = subject01.evaluate(t)[3]
    k = int(np.argmax(np.linalg.norm(f_femur, axis=1)))
    fx, fy, fz = f_femur[k]
    assert fx < 0 and fy < 0 and fz > 0          # posterior, inferior, lateral (PROVENANCE)
    f_pelvis = subject01.force_in_pelvis(t)
    up = -f_pelvis[:, 1] / np.linalg.norm(f_pelvis, axis=1)
    assert up[k] > 0.8 and np.all(up > 0.5)      # -F points superiorly all cycle


def test_shipped_subject01_csv_matches_the_raw_files(subject01):
    shipped = read_hipdyn_csv(RAW.parent / "opensim_subject01_walk_r.csv")
    assert shipped.period_s == pytest.approx(1.235,
                                             rel=1e-6, abs=0) and shipped.body_mass_kg == MASS
    assert shipped.force_frame == "femur"
    t = np.linspace(0, 1.235, 500, endpoint=False)
    a, b = shipped.evaluate(t), subject01.evaluate(t)
    assert np.max(np.abs(a[0] - b[0])) < 1e-8 and np.max(np.abs(a[3] - b[3])) < 1e-5


def test_grf_heel_strikes_give_the_window():
    right = grf_heel_strikes(RAW / "subject01_walk1_grf.mot")
    assert np.allclose(right, WINDOW, atol=2e-3)
    left = grf_heel_strikes(RAW / "subject01_walk1_grf.mot", "1_ground_force_vy")
    assert left[0] == pytest.approx(1.247, abs=2e-3)


def _copy_with(tmp_path, src, name, labels, data, in_degrees):
    return write_storage(tmp_path / name, labels, data, in_degrees=in_degrees, name=src.path)


def test_left_hip_mirrors_into_the_right_frame(tmp_path, storages, subject01):
    """A left trial built as the mirror image of the right one reads back identical."""
    kin, jr = storages
    hip = [kin.index(f"hip_{c}_r") for c in ("flexion", "adduction", "rotation")]
    ang = _copy_with(tmp_path, kin, "left.mot",
                     ["time", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l"],
                     np.column_stack([kin.time_s, kin.data[:, hip]]), True)
    f = _file_force(jr) * [1, 1, -1]               # lateral is -z for a left femur
    frc = _copy_with(tmp_path, jr, "left.sto",
                     ["time"] + [c.replace("_r", "_l") for c in FEMUR_COLS],
                     np.column_stack([jr.time_s, f]), False)
    left = read_opensim(ang, frc, side="l", window=WINDOW)
    t = np.linspace(0, 1.235, 300, endpoint=False)
    for x, y in zip(left.evaluate(t), subject01.evaluate(t), strict=True):
        assert np.allclose(x, y, atol=1e-6)
    assert np.all(left.force_N[:, 2] > 0)          # lateral = +z in hipdyn's frame


def test_ground_frame_variant_uses_pelvis_orientation(tmp_path, storages, subject01):
    kin, jr = storages
    cols = ["pelvis_tilt", "pelvis_list", "pelvis_rotation", "hip_flexion_r",
            "hip_adduction_r", "hip_rotation_r"]
    at = np.deg2rad(np.column_stack([np.interp(jr.time_s, kin.time_s, kin.data[:, kin.index(c)])
                                     for c in cols]))
    r_pelvis = Rotation.from_euler("ZXY", at[:, :3])
    r_hip = Rotation.from_euler("ZXY", at[:, 3:])
    f_ground = (r_pelvis * r_hip).apply(_file_force(jr))
    assert np.max(np.abs(at[:, :3])) > np.deg2rad(4)     # the pelvis really moves
    frc = _copy_with(tmp_path, jr, "ground.sto",
                     ["time"] + [f"hip_r_on_femur_r_in_ground_f{a}" for a in "xyz"],
                     np.column_stack([jr.time_s, f_ground]), False)
    ground = read_opensim(KIN, frc, window=WINDOW)
    assert ground.force_frame == "pelvis"
    t = np.linspace(0.05, 1.1, 200)                      # away from the blend window
    # 100 Hz pelvis angles sampled by linear interpolation here: small differences
    assert np.allclose(ground.force_in_pelvis(t), subject01.force_in_pelvis(t), atol=15.0)
    assert np.max(np.abs(ground.force_in_pelvis(t) - f_ground[0])) > 100


def test_pelvis_frame_reaction_on_pelvis_is_negated(tmp_path, storages, subject01):
    kin, jr = storages
    t_in = jr.time_s
    ang = np.deg2rad(np.column_stack([np.interp(t_in, kin.time_s, kin.data[:, kin.index(c)])
                                      for c in ("hip_flexion_r", "hip_adduction_r",
                                                "hip_rotation_r")]))
    on_pelvis_in_pelvis = -Rotation.from_euler("ZXY", ang).apply(_file_force(jr))
    frc = _copy_with(tmp_path, jr, "pelvis.sto",
                     ["time"] + [f"hip_r_on_pelvis_in_pelvis_f{a}" for a in "xyz"],
                     np.column_stack([t_in, on_pelvis_in_pelvis]), False)
    cyc = read_opensim(KIN, frc, window=WINDOW)
    t = np.linspace(0.05, 1.1, 200)
    assert np.allclose(cyc.force_in_pelvis(t), subject01.force_in_pelvis(t), atol=15.0)


def test_old_header_crlf_trailing_tabs_negative_time_irregular_steps(tmp_path, caplog):
    t = np.cumsum(np.r_[-2.2e-7, np.where(np.arange(59) % 2, 0.016, 0.017)])
    flex = 20 * np.sin(2 * np.pi * t)
    rows = "".join(f"{ti:14.8f}\t{fi:14.6f}\t{0.5:10.3f}\t{-3.0:10.3f}\t\r\n"
                   for ti, fi in zip(t, flex, strict=True))
    text = ("name old\t\r\ndatacolumns 4\t\r\ndatarows 901\t\r\nrange 0 15\t\r\nendheader\t\t\r\n"
            "        time\thip_flexion_r\thip_adduction_r\thip_rotation_r\t\r\n" + rows)
    path = tmp_path / "old.mot"
    path.write_bytes(text.encode())
    with caplog.at_level(logging.WARNING, logger="hipdyn"):
        st = read_storage(path)
        trial = read_opensim_trial(path)
    assert st.data.shape == (60, 4) and st.in_degrees is None
    assert "datarows=901" in caplog.text and "holds 60 rows" in caplog.text
    assert trial.time_s[0] < 0
    assert np.rad2deg(trial.angles_rad[:, 0]).max() == pytest.approx(flex.max(),
                                                                     rel=1e-6, abs=0)   # degrees


def test_radians_and_opensim4_state_labels(tmp_path):
    t = np.linspace(0, 1, 50)
    data = np.column_stack([t, 0.3 * np.sin(2 * np.pi * t), 0.05 + 0 * t, -0.1 + 0 * t])
    labels = ["time"] + [f"/jointset/hip_r/hip_{c}_r/value"
                         for c in ("flexion", "adduction", "rotation")]
    path = write_storage(tmp_path / "states.sto", labels, data, in_degrees=False)
    trial = read_opensim_trial(path)
    assert np.allclose(trial.angles_rad, data[:, 1:], rtol=1e-5, atol=0)


@pytest.mark.slow
def test_core_peak_contact_force_matches_the_file(subject01):
    from hipdyn.params import Case
    from hipdyn.simulate import Simulation

    case = Case().replace(friction={"law": "none"}, gait={"period_s": subject01.period_s})
    sim = Simulation(case, subject01)
    sim.run_cycle()
    r = sim.run_cycle()
    assert r.stats["peak_contact_force_N"] / subject01.peak_force_N() == pytest.approx(1, abs=0.02)


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# proposed additions to tests/test_gait_opensim.py (uses its imports: np, pytest, Rotation,
# read_opensim_trial, write_storage)


def test_indegrees_true_means_degrees(tmp_path):
    """OpenSim writes inDegrees=yes, but 'true' is accepted as well and must mean degrees."""
    t = np.linspace(0.0, 1.0, 51)
    flex = 30.0 * np.sin(2 * np.pi * t)
    rows = "".join(f"{a:.6f}\t{b:.6f}\t2.0\t-4.0\n" for a, b in zip(t, flex, strict=True))
    path = tmp_path / "true.mot"
    path.write_text("ik\nversion=1\nnRows=51\nnColumns=4\ninDegrees=true\nendheader\n"
                    "time\thip_flexion_r\thip_adduction_r\thip_rotation_r\n" + rows)
    trial = read_opensim_trial(path)
    want = np.deg2rad(np.column_stack([flex, np.full_like(t, 2.0), np.full_like(t, -4.0)]))
    assert np.allclose(trial.angles_rad, want, rtol=0, atol=1e-8)


def test_forces_on_another_time_base_with_the_same_row_count_are_resampled(tmp_path):
    """A JointReaction file with as many rows as the angles file but other times
    (here 50 Hz over -0.5…1.5 s against 100 Hz over 0…1 s) is interpolated onto the
    angle times, not taken row by row."""
    t_ang = np.linspace(0.0, 1.0, 101)
    ang = write_storage(tmp_path / "a.mot",
                        ["time", "hip_flexion_r", "hip_adduction_r", "hip_rotation_r"],
                        np.column_stack([t_ang, 20 * np.sin(2 * np.pi * t_ang),
                                         0 * t_ang + 3, 0 * t_ang - 5]), in_degrees=True)
    t_frc = np.linspace(-0.5, 1.5, 101)
    slope, offset = np.array([100.0, -800.0, 50.0]), np.array([-300.0, -1500.0, 200.0])
    frc = write_storage(tmp_path / "f.sto",
                        ["time", *(f"hip_r_on_femur_r_in_femur_r_f{a}" for a in "xyz")],
                        np.column_stack([t_frc, offset + np.outer(t_frc, slope)]),
                        in_degrees=False)
    trial = read_opensim_trial(ang, frc)
    assert np.allclose(trial.time_s, t_ang, rtol=0, atol=1e-12)
    # a linear force: the cubic spline reproduces it exactly at the angle times
    assert np.allclose(trial.force_N, offset + np.outer(t_ang, slope), rtol=0, atol=1e-6)


def test_left_hip_ground_frame_equals_its_pelvis_frame(tmp_path):
    """The same left-hip force given in the ground frame (with the pelvis orientation in
    the coordinates file) and in the pelvis frame reads back identical: rotate into the
    pelvis frame first, mirror into hipdyn's right-hip frame after."""
    t = np.linspace(0.0, 1.0, 101)
    pelvis_deg = np.array([10.0, 6.0, 25.0])              # tilt, list, rotation: constant
    ang = write_storage(tmp_path / "left.mot",
                        ["time", "pelvis_tilt", "pelvis_list", "pelvis_rotation",
                         "hip_flexion_l", "hip_adduction_l", "hip_rotation_l"],
                        np.column_stack([t, *(0 * t + p for p in pelvis_deg),
                                         20 * np.sin(2 * np.pi * t), 0 * t + 3, 0 * t - 5]),
                        in_degrees=True)
    f_pelvis = np.column_stack([-300 + 100 * np.sin(2 * np.pi * t),
                                -1500 - 500 * np.cos(2 * np.pi * t), -200 + 0 * t])
    f_ground = Rotation.from_euler("ZXY", np.deg2rad(pelvis_deg)).apply(f_pelvis)

    def forces(name, frame, f):
        return write_storage(tmp_path / name, ["time", *(f"hip_l_on_femur_l_in_{frame}_f{a}"
                                                         for a in "xyz")],
                             np.column_stack([t, f]), in_degrees=False)

    in_pelvis = read_opensim_trial(ang, forces("p.sto", "pelvis", f_pelvis), side="l")
    in_ground = read_opensim_trial(ang, forces("g.sto", "ground", f_ground), side="l")
    assert in_pelvis.force_frame == in_ground.force_frame == "pelvis"
    assert np.allclose(in_pelvis.force_N, f_pelvis * [1, 1, -1], rtol=0, atol=1e-6)
    assert np.allclose(in_ground.force_N, in_pelvis.force_N, rtol=0, atol=1e-6)


def test_opensim4_states_without_indegrees_read_as_radians(tmp_path):
    """An OpenSim-4 states file (coordinates as /jointset/.../value, speeds beside them)
    without inDegrees holds radians, as OpenSim writes its states: the same hip angles as
    the coordinates file they came from (it was read as degrees, the angles 57x too
    small, with a warning); with inDegrees=yes the header still wins."""
    ref = read_opensim_trial(KIN)
    names = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r")
    st = read_storage(KIN)
    cols = [np.deg2rad(st.data[:, st.index(n)]) for n in names]
    labels = ["time"]
    for n in names:
        labels += [f"/jointset/hip_r/{n}/value", f"/jointset/hip_r/{n}/speed"]
    rows = "".join("\t".join([f"{t:.6f}"] + [f"{c[i]:.12g}\t0" for c in cols]) + "\n"
                   for i, t in enumerate(st.time_s))
    head = f"states\nversion=1\nnRows={len(st.time_s)}\nnColumns={len(labels)}\n"
    path = tmp_path / "states.sto"
    path.write_text(head + "endheader\n" + "\t".join(labels) + "\n" + rows)
    trial = read_opensim_trial(path)
    assert np.allclose(trial.angles_rad, ref.angles_rad, rtol=0, atol=1e-9)
    # a path that is no coordinate's value (an actuator's activation) makes no states file
    plain = tmp_path / "plain.sto"
    degrees = "".join("\t".join([f"{t:.6f}"] + [f"{np.rad2deg(c[i]):.12g}" for c in cols]
                                 + ["0.5"]) + "\n" for i, t in enumerate(st.time_s))
    plain.write_text(f"coordinates\nversion=1\nnRows={len(st.time_s)}\nnColumns=5\n"
                     "endheader\ntime\t" + "\t".join(names)
                     + "\t/forceset/soleus_r/activation\n" + degrees)
    assert np.allclose(read_opensim_trial(plain).angles_rad, ref.angles_rad, rtol=0, atol=1e-9)
    flagged = tmp_path / "flagged.sto"
    flagged.write_text(head + "inDegrees=yes\nendheader\n" + "\t".join(labels) + "\n" + rows)
    assert np.allclose(read_opensim_trial(flagged).angles_rad, np.deg2rad(ref.angles_rad),
                       rtol=0, atol=1e-9)
