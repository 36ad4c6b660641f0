"""The worn rim: the edge's wear enters the contact as a larger rounding radius.

Rim rows (the head centre on the edge) wear both surfaces' nodes, but a
node-scale groove fed back into the band's gap wears unstably under the severe factor;
hipdyn keeps that wear as ``WornSurface.rim_depth_m`` (in the volumes and maps, not in the
contact's lookups) and rounds the edge off by the volume it removed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.checkpoint import RunState, checkpoint_arrays, read_checkpoint
from hipdyn.contact.rim import CupRim, round_off, rounding_area_m2
from hipdyn.contact.rim_solver import RimSolver, head_at_separation
from hipdyn.params import Case
from hipdyn.resultdir import write_npz_atomic
from hipdyn.wear.solved import CycleKinematics, SolvedWear
from hipdyn.wear.surface import surfaces_for


def _rim(cup_radius=14e-3, half_angle_deg=84.0, edge=1e-3):
    return CupRim(np.array([0.0, 0.0, 1.0]), cup_radius, math.radians(half_angle_deg), edge)


def test_rounded_rim_keeps_sphere_and_face_tangent():
    """The larger rounding touches the same sphere (tube centre at R_c + r′) and the same
    face plane (tube centre r′ above it); the bearing arc ends earlier."""
    rim = _rim()
    r2 = rim.rounded(2.5e-3)
    q = np.array([r2.tube_radius_m, r2.tube_height_m])
    assert np.hypot(*q) == pytest.approx(rim.cup_radius_m + 2.5e-3, rel=1e-12, abs=0)
    assert r2.face_height_m == pytest.approx(rim.face_height_m, rel=1e-12, abs=0)
    assert r2.half_angle_rad < rim.half_angle_rad
    assert rim.rounded(rim.edge_radius_m).half_angle_rad == pytest.approx(
        rim.half_angle_rad, rel=1e-12, abs=0)


@pytest.mark.parametrize("half_angle_deg", [60.0, 84.0])
def test_rounding_area_matches_the_flat_corner_closed_form(half_angle_deg):
    """On a huge cup the corner is two straight lines turning by θ_b: the area between
    fillets r₁ and r₂ is (r₂² − r₁²)(tan(θ_b/2) − θ_b/2)."""
    rim = _rim(cup_radius=50.0, half_angle_deg=half_angle_deg)
    b = rim.half_angle_rad
    for r2 in (1.5e-3, 3e-3):
        area = rounding_area_m2(rim, rim.rounded(r2))
        exact = (r2 ** 2 - 1e-6) * (math.tan(b / 2) - b / 2)
        assert area == pytest.approx(exact, rel=2e-3, abs=0)


def test_round_off_inverts_the_area_and_is_capped():
    rim = _rim()
    for r2 in (1.2e-3, 2e-3, 4e-3):
        area = rounding_area_m2(rim, rim.rounded(r2))
        assert round_off(rim, area).edge_radius_m == pytest.approx(r2, rel=1e-6, abs=0)
    assert round_off(rim, 0.0) is rim
    assert round_off(rim, 1.0).edge_radius_m == pytest.approx(8e-3, rel=1e-12, abs=0)


def test_contact_lookups_leave_the_rim_depth_out():
    """Volumes and maps count the rim's wear; the contact's lookup grid does not."""
    case = Case().replace(wear={"mesh_level": 4})
    _head, cup = surfaces_for(case)
    inc = np.full(len(cup.depth_m), 2e-6)
    cup.add_depth(inc, rim_share=np.full(len(inc), 0.75))
    assert cup.volume_m3 == pytest.approx(float(inc @ cup.areas_m2), rel=1e-12, abs=0)
    assert cup.rim_volume_m3 == pytest.approx(0.75 * cup.volume_m3, rel=1e-12, abs=0)
    np.testing.assert_allclose(cup.contact_depth_m, 0.5e-6, rtol=1e-12, atol=0)
    grid = cup.derived()["grid"]
    assert grid.max() == pytest.approx(0.5e-6, rel=1e-9, abs=0)


def _edge_rows(case, rows=20, force=1000.0, omega=2.0):
    rim = CupRim.of(case.geometry)
    a = rim.axis
    w = np.cross(a, [1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    e = head_at_separation(rim, case.geometry.head_radius_m, 0.5e-3, w)
    dt = 1e-3
    t = dt * np.arange(1, rows + 1)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    rot = np.array([np.eye(3) + math.sin(x) * k + (1 - math.cos(x)) * k @ k
                    for x in omega * t])
    n = e / np.linalg.norm(e)
    return rim, e, CycleKinematics(t, np.full(rows, dt), np.full(rows, force),
                                   np.tile(n, (rows, 1)), np.tile(e, (rows, 1)),
                                   np.zeros((rows, 3)), rot, np.tile(omega * a, (rows, 1)))


def test_rim_rows_wear_is_the_rims_and_rounds_the_edge():
    """A cycle on the edge: every worn node's depth is the rim's (share 1); once the cup's
    rim volume is added the band lies on the rounder edge, whose peak is lower, by exactly
    the rounding round_off gives for volume / worn length."""
    case = Case().replace(wear={"mesh_level": 5})
    head, cup = surfaces_for(case)
    rim, e, kin = _edge_rows(case)
    solved = SolvedWear(case, head, cup)
    wear = solved.cycle(kin)
    for dh, share in ((wear.cup_dh_m, wear.cup_rim_share), (wear.head_dh_m, wear.head_rim_share)):
        assert np.all(share[dh > 0] == pytest.approx(1.0, rel=1e-12, abs=0))
        assert not np.any(share[dh == 0])
    length = solved.rim_worn_length_m
    assert 0.5e-3 < length < 20e-3
    peak0 = wear.stats["rim_peak_pressure_Pa"]
    cup.add_depth(wear.cup_dh_m * 2e5, rim_share=wear.cup_rim_share)
    head.add_depth(wear.head_dh_m * 2e5, rim_share=wear.head_rim_share)
    worn = solved.worn.rounded()
    expected = round_off(rim, cup.rim_volume_m3 / length)
    assert worn.edge_radius_m == pytest.approx(expected.edge_radius_m, rel=1e-12, abs=0)
    assert worn.edge_radius_m > 1.01 * rim.edge_radius_m
    again = solved.cycle(kin)
    ref = RimSolver(worn, case.geometry.head_radius_m, solved.estar).solve(e, 1000.0)
    # (the solver's tolerance and warm start: 0.1 %)
    assert again.stats["rim_peak_pressure_Pa"] == pytest.approx(ref.peak_pressure_Pa,
                                                                rel=5e-3, abs=0)
    assert again.stats["rim_peak_pressure_Pa"] < 0.99 * peak0
    # the contact never saw the groove: its lookups are unworn
    assert not np.any(cup.derived()["grid"]) and not np.any(head.derived()["grid"])


def test_centred_rows_wear_nothing_on_the_rim():
    case = Case().replace(wear={"mesh_level": 4})
    head, cup = surfaces_for(case)
    n = CupRim.of(case.geometry).axis
    kin = CycleKinematics(np.array([1e-3, 2e-3]), np.full(2, 1e-3), np.full(2, 1000.0),
                          np.tile(n, (2, 1)),
                          np.tile(case.geometry.radial_clearance_m * n, (2, 1)),
                          np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)),
                          np.tile([0.0, 0.0, 1.0], (2, 1)))
    wear = SolvedWear(case, head, cup).cycle(kin)
    assert wear.cup_dh_m.any() and not wear.cup_rim_share.any()
    assert not wear.head_rim_share.any()


def test_checkpoint_keeps_the_rim_depths(tmp_path):
    class Surface:
        def __init__(self, depth, share):
            self.depth_m, self.rim_depth_m = depth, share * depth
            # the checkpoint also carries the creep and the severe depth
            self.creep_depth_m = self.severe_depth_m = np.zeros_like(depth)
            self.stripe_moments, self.stripe_frame = np.zeros(6), None

    head_d, cup_d = np.linspace(0, 1e-6, 7), np.linspace(0, 2e-6, 9)
    arrays = checkpoint_arrays(RunState(update=3, mc_done=0.4), Surface(head_d, 0.5),
                               Surface(cup_d, 0.25), "")
    write_npz_atomic(tmp_path / "checkpoint.npz", **arrays)
    z = read_checkpoint(tmp_path / "checkpoint.npz", 7, 9)
    np.testing.assert_array_equal(z["head_rim_depth_m"], 0.5 * head_d)
    np.testing.assert_array_equal(z["cup_rim_depth_m"], 0.25 * cup_d)


def test_a_rerun_on_a_worn_cup_starts_at_the_worn_wall():
    """A dynamics re-run starts ``initial_gap_m`` short of the *worn* wall along the first
    load: from the unworn clearance the head fell tens of µm onto a worn cup, and a 50-Mc
    Hertz run went through the wall at 5.75 Mc."""
    from hipdyn.gait import iso14242_1
    from hipdyn.simulate import Simulation

    case = Case().replace(wear={"mesh_level": 4})
    gait = iso14242_1()
    head, cup = surfaces_for(case)
    fresh = Simulation(case, gait, head=head, cup=cup, compile_now=False).y[:3]
    reach = case.geometry.radial_clearance_m - case.contact.initial_gap_m
    assert np.linalg.norm(fresh) == pytest.approx(reach, rel=1e-12, abs=0)
    cup.add_depth(np.full(len(cup.depth_m), 20e-6))
    worn = Simulation(case, gait, head=head, cup=cup, compile_now=False).y[:3]
    assert np.linalg.norm(worn) == pytest.approx(reach + 20e-6, rel=1e-3, abs=0)
    np.testing.assert_allclose(worn / np.linalg.norm(worn), fresh / np.linalg.norm(fresh),
                               rtol=0, atol=1e-12)


def _conforming_cycle():
    """A cycle of rim rows on the level-5 founding pair with the conforming worn rim:
    (case, head, cup, rim, kin, solved, its wear)."""
    case = Case().replace(wear={"mesh_level": 5},
                          microseparation={"rim_wear_shape": "conforming"})
    head, cup = surfaces_for(case)
    rim, _, kin = _edge_rows(case)
    solved = SolvedWear(case, head, cup)
    return case, head, cup, rim, kin, solved, solved.cycle(kin)


def test_conforming_rim_cuts_the_worn_section_from_where_the_head_rests():
    """With ``rim_wear_shape = "conforming"`` the band lies on the unworn rim cut by the
    head's circle (conform_off of volume / worn length from the cycle's most separated
    rim row), not on a rounder edge.  A head at the rest position sits in the facet cut
    to its own shape: the peak falls to under half the sharp edge's (the crest on the
    way back: tests/test_rim_conforming.py)."""
    from hipdyn.contact.rim import conform_off

    case, _, cup, rim, kin, solved, wear = _conforming_cycle()
    assert solved.worn.cut() is None                 # nothing worn yet
    centres = np.asarray(kin.centre_m)
    rest = centres[np.argmax(np.linalg.norm(centres, axis=1))]
    np.testing.assert_array_equal(solved.worn.rest_centre_m, rest)
    peak0 = wear.stats["rim_peak_pressure_Pa"]
    cup.add_depth(wear.cup_dh_m * 2e5, rim_share=wear.cup_rim_share)
    cut = solved.worn.cut()
    expected = conform_off(rim, cup.rim_volume_m3 / solved.rim_worn_length_m,
                           case.geometry.head_radius_m, rest)
    assert cut == expected
    again = solved.cycle(kin)
    assert solved._rim_solver.cut == cut and solved._rim_solver.rim is solved.rim
    assert again.stats["rim_peak_pressure_Pa"] < 0.5 * peak0
    # once the cup carries a stripe, its band's length (the accumulated wear's, not the
    # last cycle's) divides the volume: a uniform band 6 mm long
    length = 6e-3
    cup.stripe_moments = np.array([1.0, 0.0, 0.0, length ** 2 / 12, 1e-8 / 12, 0.0])
    assert solved.worn.cut() == conform_off(rim, cup.rim_volume_m3 / length,
                                            case.geometry.head_radius_m, rest)

