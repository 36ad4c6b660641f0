"""Neck–rim impingement: coal clearance against closed forms, motions that must and must not
impinge, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hipdyn.errors import CaseError, ModelError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.impingement import (
    impingement_lines,
    impingement_summary,
    neck_rim_clearance,
    rim_mesh,
    urdf_neck,
)
from hipdyn.orientation import convert, opening_axis
from hipdyn.params import Case, Geometry

NECK_RADIUS_M = 0.006
R_CUP = 0.01405


def _neck_axis(ccd_deg=135.0, anteversion_deg=10.0):
    """Neck axis from the head centre towards the neck base (femur frame), from anatomy:
    the neck-shaft (CCD) angle is measured between the shaft (−y) and the neck pointing to
    the head; femoral anteversion turns the head anteriorly, so the base lies posterior."""
    tilt = math.radians(180.0 - ccd_deg)
    av = math.radians(anteversion_deg)
    return np.array([-math.sin(tilt) * math.sin(av), -math.cos(tilt),
                     math.sin(tilt) * math.cos(av)])


def _closed_form_deg(rotations, geometry=None):
    """Hemispherical cup, neck through the head centre: (180° − θ_b) − ∠(neck, opening)
    − asin(r_neck / R_cup)."""
    geometry = geometry or Geometry()
    o = opening_axis(geometry.cup_inclination_deg, geometry.cup_anteversion_deg,
                     geometry.cup_angle_convention)
    d = rotations.apply(_neck_axis())
    between = np.degrees(np.arccos(np.clip(d @ o, -1, 1)))
    return (180.0 - geometry.cup_half_angle_deg - between
            - math.degrees(math.asin(NECK_RADIUS_M / geometry.cup_radius_m)))


def _brute_force_deg(rotations, geometry, width_m=0.004, n=4000, radial=40):
    """Any cup: min over rim-face points X of ∠(neck axis, X) − asin(r_neck / |X|)."""
    pole = -opening_axis(geometry.cup_inclination_deg, geometry.cup_anteversion_deg,
                         geometry.cup_angle_convention)
    e1 = np.cross(pole, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(pole, e1)
    half = math.radians(geometry.cup_half_angle_deg)
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rho = geometry.cup_radius_m * math.sin(half) + np.linspace(0, width_m, radial)
    ring = np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2
    pts = (geometry.cup_radius_m * math.cos(half) * pole
           + rho[None, :, None] * ring[:, None, :]).reshape(-1, 3)
    dist = np.linalg.norm(pts, axis=1)
    out = []
    for d in rotations.apply(_neck_axis()).reshape(-1, 3):
        ang = np.degrees(np.arccos(np.clip(pts @ d / dist, -1, 1)))
        out.append(np.min(ang - np.degrees(np.arcsin(NECK_RADIUS_M / dist))))
    return np.array(out)


def _motion(peaks_deg, n=60):
    """Periodic motion from rest to the given (flexion, adduction, rotation) and back."""
    t = np.linspace(0, 1, n, endpoint=False)
    s = 0.5 - 0.5 * np.cos(2 * np.pi * t)
    angles = np.radians(np.outer(s, peaks_deg))
    return GaitCycle(t, angles, np.tile([0.0, -1000.0, 0.0], (n, 1)), 1.0, "pelvis",
                     name="test motion")


def test_urdf_neck_is_the_anatomical_neck():
    (neck,) = urdf_neck()
    assert neck.radius_m == pytest.approx(NECK_RADIUS_M, rel=1e-6, abs=0)
    assert neck.length_m == pytest.approx(0.035, rel=1e-6, abs=0)
    assert np.allclose(neck.axis, _neck_axis(), atol=1e-7)
    assert np.allclose(neck.centre_m, 0.0175 * _neck_axis(), atol=1e-7)


def test_rim_mesh_lies_on_the_bearing_edge():
    g = Geometry(bearing_arc_deg=160.0)
    v, f = rim_mesh(g)
    pole = -opening_axis(45, 15)
    inner = v[: len(v) // 2]
    assert np.allclose(np.linalg.norm(inner, axis=1), g.cup_radius_m, rtol=1e-12, atol=0)
    assert np.allclose(np.degrees(np.arccos(inner @ pole / g.cup_radius_m)), 80.0, rtol=1e-5,
                       atol=0)
    assert np.allclose(v @ pole, g.cup_radius_m * math.cos(math.radians(80.0)), rtol=1e-5, atol=0)
    assert f.max() == len(v) - 1 and len(f) == len(v)


def test_iso_walking_does_not_impinge(iso_gait):
    r = neck_rim_clearance(iso_gait, Geometry(), samples=100)
    expected = _closed_form_deg(iso_gait.rotation(r.time_s))
    assert np.allclose(r.clearance_deg, expected, atol=0.02)
    assert not r.impinging.any() and r.time_fraction == 0.0
    assert r.min_clearance_deg == pytest.approx(29.70, abs=0.05)
    assert r.min_distance_mm > 3.0
    assert r.warning() is None
    assert r.summary() == {"min_neck_rim_clearance_deg": r.min_clearance_deg,
                           "impingement_time_fraction": 0.0}


@pytest.mark.slow
def test_deep_flexion_with_internal_rotation_impinges():
    """Flexion 110° with 30° internal rotation (rising from a low chair) takes the neck
    onto the anterior rim."""
    motion = _motion([110.0, 0.0, 30.0], n=80)
    r = neck_rim_clearance(motion, Geometry(), samples=80)
    expected = _closed_form_deg(motion.rotation(r.time_s))
    assert np.allclose(r.clearance_deg, expected, atol=0.02)
    assert r.impinging.any()
    assert np.array_equal(r.impinging, expected < 0)
    assert r.min_clearance_deg == pytest.approx(-2.79, abs=0.05)
    assert 0.1 < r.time_fraction < 0.4
    assert r.phase_of_min == pytest.approx(50.0, abs=1.0)
    text = r.warning()
    assert text.startswith("neck-rim impingement over") and "\n" not in text
    summary, warnings = impingement_summary(motion, Case(), samples=80)
    assert summary["impingement_time_fraction"] == pytest.approx(r.time_fraction, rel=1e-6, abs=0)
    assert warnings == [text]


def test_flexion_alone_clears_more_than_with_internal_rotation():
    flex = neck_rim_clearance(_motion([110.0, 0.0, 0.0]), Geometry(), samples=30)
    both = neck_rim_clearance(_motion([110.0, 0.0, 30.0]), Geometry(), samples=30)
    assert flex.min_clearance_deg > both.min_clearance_deg + 5


@pytest.mark.parametrize("half_angle", [80.0, 85.0])
def test_subhemispherical_cup_against_brute_force(half_angle):
    g = Geometry(bearing_arc_deg=2 * half_angle)
    rots = Rotation.from_euler("ZXY", np.radians([[0, 0, 0], [-18, 7, -10], [60, 0, 20],
                                                  [100, -5, 25]]))
    r = neck_rim_clearance(None, g, rotations=rots)
    assert np.allclose(r.clearance_deg, _brute_force_deg(rots, g), atol=0.03)


def test_hooded_liner_loses_exactly_the_extra_arc():
    rots = Rotation.from_euler("ZXY", np.radians([[0, 0, 0], [-18, 7, -10], [40, 0, 10]]))
    base = neck_rim_clearance(None, Geometry(bearing_arc_deg=180.0), rotations=rots).clearance_deg
    hooded = neck_rim_clearance(None, Geometry(bearing_arc_deg=200.0),
                                rotations=rots).clearance_deg
    assert np.allclose(base - hooded, 10.0, atol=0.02)


def test_cup_convention_is_respected():
    """The same cup given in anatomical angles gives the same clearance."""
    ai, aa = convert(45.0, 15.0, "radiographic", "anatomical")
    rots = Rotation.from_euler("ZXY", np.radians([[0, 0, 0], [-18, 7, -10], [90, 0, 20]]))
    a = neck_rim_clearance(None, Geometry(), rotations=rots).clearance_deg
    b = neck_rim_clearance(None, Geometry(cup_inclination_deg=ai, cup_anteversion_deg=aa,
                                          cup_angle_convention="anatomical"),
                           rotations=rots).clearance_deg
    c = neck_rim_clearance(None, Geometry(cup_angle_convention="anatomical"),
                           rotations=rots).clearance_deg
    assert np.allclose(a, b, atol=1e-3)
    assert not np.allclose(a, c, atol=0.5)


def test_gait_show_lines(iso_gait):
    lines = impingement_lines(iso_gait, samples=40)
    assert lines[0].startswith("neck-rim") and "no impingement" in lines[0]
    assert "radiographic 45.0°/15.0°" in lines[1] and "bearing arc 168°" in lines[1]


def test_urdf_without_a_neck(tmp_path):
    path = tmp_path / "hip.urdf"
    path.write_text('<robot name="x"><link name="femur"><visual><geometry>'
                    '<sphere radius="0.014"/></geometry></visual></link></robot>')
    with pytest.raises(ModelError) as err:
        urdf_neck(path)
    assert 'add a <visual name="neck"> cylinder' in str(err.value)
    assert "\n" not in str(err.value)


def test_unnamed_cylinders_are_used_when_no_neck_is_named(tmp_path):
    path = tmp_path / "hip.urdf"
    path.write_text('<robot name="x"><link name="femur"><visual><origin xyz="0 -0.07 0" '
                    'rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.006" '
                    'length="0.12"/></geometry></visual></link></robot>')
    (stem,) = urdf_neck(path)
    assert np.allclose(stem.axis, [0, -1, 0], atol=1e-12)


def test_bad_rim_width():
    with pytest.raises(CaseError, match="rim width"):
        rim_mesh(Geometry(), width_m=0.0)


@pytest.mark.parametrize("peaks", [None, [110.0, 0.0, 30.0]], ids=["iso", "deep-flexion"])
def test_warm_started_bisection_gives_the_cold_answer(iso_gait, monkeypatch, peaks):
    """Each instant's bisection starts about the clearance extrapolated from the last two:
    the clearances and contact flags are those of the search from the rim target (within
    the bisection's tolerance), through an impinging stretch too, in fewer queries."""
    import hipdyn.impingement as imp

    motion = iso_gait if peaks is None else _motion(peaks, n=80)
    calls = {"n": 0}
    collides = imp._Scene.collides

    def counted(self, rotation):
        calls["n"] += 1
        return collides(self, rotation)

    monkeypatch.setattr(imp._Scene, "collides", counted)
    warm = neck_rim_clearance(motion, Geometry(), samples=80)
    warm_calls, calls["n"] = calls["n"], 0
    cold_clearance = imp._Scene.clearance_deg
    monkeypatch.setattr(imp._Scene, "clearance_deg",
                        lambda self, rot, guess=None: cold_clearance(self, rot, None))
    cold = neck_rim_clearance(motion, Geometry(), samples=80)
    assert np.allclose(warm.clearance_deg, cold.clearance_deg, rtol=0,
                       atol=imp.TOLERANCE_DEG)
    assert np.array_equal(warm.impinging, cold.impinging)
    assert warm_calls < 0.7 * calls["n"]


def test_warm_bisection_reads_the_contact_flag_at_zero_turn():
    """Brackets near 0 (the neck just touching): the flag is the contact at zero turn,
    as the cold search reads it, for a pose 0.004° into contact and one 0.004° clear."""
    import hipdyn.impingement as imp

    g = Geometry()
    scene = imp._Scene(urdf_neck()[0], *rim_mesh(g))
    rot = _motion([110.0, 0.0, 30.0], n=8).rotation(np.array([0.25])).as_matrix()[0]
    clearance, _ = scene.clearance_deg(rot)
    axis = rot @ scene.neck.axis
    target = scene.rim_dirs[int(np.argmax(scene.rim_dirs @ axis))]
    turn = np.cross(axis, target)
    turn /= np.linalg.norm(turn)
    for offset, inside in ((0.004, True), (-0.004, False)):
        pose = Rotation.from_rotvec(math.radians(clearance + offset) * turn).as_matrix() @ rot
        cold = scene.clearance_deg(pose)
        assert cold[1] is inside
        # brackets about several guesses, so that some end straddling zero turn
        for guess in (0.0, 0.013, -0.021, 0.037, -0.008, 0.002):
            warm = scene.clearance_deg(pose, guess)
            assert warm[1] is inside, guess
            assert abs(warm[0] - cold[0]) <= imp.TOLERANCE_DEG


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# proposed additions to tests/test_impingement.py (uses its imports and helpers: math, np,
# pytest, Rotation, Geometry, neck_rim_clearance, urdf_neck, opening_axis, _neck_axis,
# _motion, NECK_RADIUS_M, iso_gait)

NECK_VISUAL = ('<visual name="neck"><origin xyz="-0.00214879 -0.01237437 0.01218637" '
               'rpy="0.79305228 -0.12309846 -0.0515956"/><geometry><cylinder radius="0.006" '
               'length="0.035"/></geometry></visual>')
STEM_VISUAL = ('<visual name="neck"><origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>'
               '<geometry><cylinder radius="0.006" length="0.12"/></geometry></visual>')


def _urdf(path, *visuals):
    path.write_text('<robot name="x"><link name="femur">' + "".join(visuals) + "</link></robot>")
    return path


def test_urdf_rpy_is_fixed_axis_roll_pitch_yaw(tmp_path):
    """URDF rpy = roll about x, then pitch about y, then yaw about z, all fixed axes:
    R = Rz(yaw) Ry(pitch) Rx(roll); the cylinder axis is R's third column."""
    roll, pitch, yaw = 0.3, 0.2, 0.5
    path = _urdf(tmp_path / "hip.urdf", f'<visual name="neck"><origin xyz="0 0 0.02" '
                 f'rpy="{roll} {pitch} {yaw}"/><geometry><cylinder radius="0.006" '
                 'length="0.035"/></geometry></visual>')
    (neck,) = urdf_neck(path)
    c, s = math.cos, math.sin
    rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    assert np.allclose(neck.rotation, rz @ ry @ rx, rtol=0, atol=1e-12)
    assert np.allclose(neck.axis, (rz @ ry @ rx)[:, 2], rtol=0, atol=1e-12)


def test_two_cylinders_give_the_least_clearance_and_either_contact(tmp_path):
    """With two neck cylinders the clearance is the smaller of the two and the pose
    impinges when either does."""
    motion = _motion([110.0, 0.0, 30.0], n=40)
    both = neck_rim_clearance(motion, Geometry(), samples=40,
                              urdf=_urdf(tmp_path / "both.urdf", NECK_VISUAL, STEM_VISUAL))
    neck = neck_rim_clearance(motion, Geometry(), samples=40,
                              urdf=_urdf(tmp_path / "neck.urdf", NECK_VISUAL))
    stem = neck_rim_clearance(motion, Geometry(), samples=40,
                              urdf=_urdf(tmp_path / "stem.urdf", STEM_VISUAL))
    assert (neck.impinging != stem.impinging).any()     # the case the rule decides
    assert not np.allclose(neck.clearance_deg, stem.clearance_deg, rtol=0, atol=1.0)
    assert np.allclose(both.clearance_deg, np.minimum(neck.clearance_deg, stem.clearance_deg),
                       rtol=0, atol=0.02)
    assert np.array_equal(both.impinging, neck.impinging | stem.impinging)


def test_min_distance_is_the_closed_form_in_mm(iso_gait):
    """Hemispherical cup: the rim's inner edge is the circle of radius R_cup in the plane of
    the opening, so at the instant of least clearance the neck-rim distance is
    R_cup sin(90° − ∠(neck, opening)) − r_neck (the foot of the perpendicular lies on the
    neck, R_cup cos(...) < its 35 mm)."""
    g = Geometry(bearing_arc_deg=180.0)
    r = neck_rim_clearance(iso_gait, g, samples=50)
    assert not r.impinging.any()
    k = int(np.argmin(r.clearance_deg))
    o = opening_axis(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
    d = iso_gait.rotation(r.time_s[k : k + 1]).apply(_neck_axis())[0]
    between = math.acos(float(np.clip(d @ o, -1.0, 1.0)))
    expected_mm = 1e3 * (g.cup_radius_m * math.sin(math.pi / 2 - between) - NECK_RADIUS_M)
    assert 3.0 < expected_mm < 10.0
    assert r.min_distance_mm == pytest.approx(expected_mm, rel=0, abs=0.01)


def test_instants_are_uniform_over_one_period(iso_gait):
    """samples instants i·P/samples: t = 0 is not sampled twice (as t = P)."""
    r = neck_rim_clearance(iso_gait, Geometry(), samples=20)
    assert np.allclose(r.time_s, np.arange(20) * iso_gait.period_s / 20, rtol=0, atol=1e-12)


def test_phase_of_min_for_given_rotations():
    """Given rotations are instants 0, 1, ... of a period of len(rotations): the deep
    flexion with internal rotation (index 2 of 4) is the least clearance, at 50 %."""
    rots = Rotation.from_euler("ZXY", np.radians([[0, 0, 0], [60, 0, 20], [100, -5, 25],
                                                  [-18, 7, -10]]))
    r = neck_rim_clearance(None, Geometry(), rotations=rots)
    assert int(np.argmin(r.clearance_deg)) == 2
    assert r.phase_of_min == pytest.approx(50.0, rel=0, abs=1e-9)
