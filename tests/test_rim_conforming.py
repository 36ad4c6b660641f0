"""The worn rim conforming to the head (``microseparation.rim_wear_shape = "conforming"``).

The rim's worn section is cut into the edge by the head's own circle from where the head
rests on the edge in swing (:func:`hipdyn.contact.rim.conform_off`); where the arc meets
the bearing sphere it leaves a crest whose angle follows from the two radii and the
separation.  Checked against closed forms: the section's area, the arc's radius and the
crest's angle; and the band solver on the cut rim against the cut's geometry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.contact.rim import CupRim, RimCut, conform_off
from hipdyn.contact.rim_solver import RimSolver, head_at_separation, profile_points
from hipdyn.errors import CaseError
from hipdyn.params import Case
from hipdyn.validation import validate

R_HEAD, R_CUP = 14.0e-3, 14.05e-3


def _rim(half_angle_deg=80.0, edge=1e-3):
    return CupRim(np.array([0.0, 0.0, 1.0]), R_CUP, math.radians(half_angle_deg), edge)


def _rest(rim, separation=0.5e-3):
    return head_at_separation(rim, R_HEAD, separation, np.array([1.0, 0.0, 0.0]))


def _profile(rim, cut, s):
    rho, z = profile_points(rim, s)
    pts = z[:, None] * rim.axis + rho[:, None] * np.array([1.0, 0.0, 0.0])
    return pts if cut is None else cut.apply(rim.axis, pts)


@pytest.mark.parametrize("area", [1e-10, 1e-8, 2e-7])
def test_cut_removes_the_requested_section_by_the_heads_circle(area):
    """The cut's section is the requested area; its circle has the head's radius and lies
    on the line from the rest centre towards the rounding's centre line."""
    rim = _rim()
    rest = _rest(rim)
    cut = conform_off(rim, area, R_HEAD, rest)
    across, depth, got = cut.section(rim)
    assert got == pytest.approx(area, rel=1e-6, abs=0)
    assert cut.radius_m == R_HEAD
    c0 = np.array([rest[0], rest[2]])
    toward = np.array([rim.tube_radius_m, rim.tube_height_m]) - c0
    moved = np.array([cut.rho_m, cut.z_m]) - c0
    assert abs(toward[0] * moved[1] - toward[1] * moved[0]) < 1e-9 * np.linalg.norm(toward)
    assert moved @ toward > 0.0
    assert 0.0 < depth < across


def test_small_cut_section_is_the_depth_integral_along_the_profile():
    """For a cut a few µm deep the section is ∫ (R − |P(s) − c|) ds over the profile points
    inside the circle (first order in depth over the edge's radius: within 1 %)."""
    rim = _rim()
    cut = conform_off(rim, 1e-10, R_HEAD, _rest(rim))
    s = np.linspace(-2e-3, 2e-3, 400001)
    pts = _profile(rim, None, s)
    d = np.hypot(np.linalg.norm(pts[:, :2], axis=1) - cut.rho_m, pts[:, 2] - cut.z_m)
    integral = np.sum(np.clip(cut.radius_m - d, 0.0, None)) * (s[1] - s[0])
    assert integral == pytest.approx(1e-10, rel=1e-2, abs=0)


def test_cut_points_lie_on_the_arc_and_the_rest_is_unchanged():
    rim = _rim()
    cut = conform_off(rim, 5e-8, R_HEAD, _rest(rim))
    s = np.linspace(-3e-3, 3e-3, 3001)
    before, after = _profile(rim, None, s), _profile(rim, cut, s)
    dist = np.hypot(np.linalg.norm(before[:, :2], axis=1) - cut.rho_m, before[:, 2] - cut.z_m)
    inside = dist < cut.radius_m
    assert inside.any() and (~inside).any()
    np.testing.assert_array_equal(after[~inside], before[~inside])
    moved = np.hypot(np.linalg.norm(after[inside, :2], axis=1) - cut.rho_m,
                     after[inside, 2] - cut.z_m)
    np.testing.assert_allclose(moved, cut.radius_m, rtol=1e-12)
    # the meridional plane is kept (y = 0 here) and the material side only loses
    assert np.all(after[:, 1] == 0.0)
    assert np.all(np.linalg.norm(after[inside], axis=1) >= np.linalg.norm(before[inside],
                                                                         axis=1) - 1e-12)


@pytest.mark.parametrize("separation", [0.25e-3, 0.5e-3, 1.0e-3])
def test_crest_angle_is_that_of_the_two_circles(separation):
    """Where the arc meets the bearing sphere the profile turns by the angle between two
    circles of radii R_c and R_h whose centres lie D apart:
    cos α = (R_c² + R_h² − D²) / (2 R_c R_h) — about D/R, 2° at 0.5 mm."""
    rim = _rim()
    cut = conform_off(rim, 1e-7, R_HEAD, _rest(rim, separation))
    d = math.hypot(cut.rho_m, cut.z_m)
    alpha = math.acos((R_CUP ** 2 + R_HEAD ** 2 - d * d) / (2 * R_CUP * R_HEAD))
    s = np.linspace(-4e-3, 0.0, 400001)
    unworn, pts = _profile(rim, None, s), _profile(rim, cut, s)
    dist = np.hypot(np.linalg.norm(unworn[:, :2], axis=1) - cut.rho_m, unworn[:, 2] - cut.z_m)
    k = int(np.flatnonzero(dist < cut.radius_m)[0])     # the first point the cut moved
    assert 2000 < k < len(s) - 2000                     # the crest lies on the sphere
    # chords of 1 µm either side: their own turn (1 µm / R) is 4 % of the crest's at 0.25 mm
    before = pts[k - 1] - pts[k - 101]
    after = pts[k + 101] - pts[k + 1]
    turn = math.acos(before @ after / np.linalg.norm(before) / np.linalg.norm(after))
    assert turn == pytest.approx(alpha, rel=0.02, abs=0)
    assert math.degrees(alpha) == pytest.approx(math.degrees(separation / R_CUP), rel=0.25, abs=0)


def test_band_on_the_cut_rim_touches_it_and_peaks_at_the_crest():
    """The band solver on the cut rim puts the head where it touches the worn profile
    (nearest profile point R_h from the centre), carries the force, and its pressure peaks
    at the crest (the arc's inner end), far above the unworn edge's peak."""
    rim = _rim()
    rest = _rest(rim)
    cut = conform_off(rim, 5e-8, R_HEAD, rest)
    plain = RimSolver(rim, R_HEAD, 2.0e11)
    worn = RimSolver(rim, R_HEAD, 2.0e11)
    worn.cut = cut
    # the head on its way back: between the rest centre and the cup's centre
    centre = 0.6 * rest
    res = worn.solve(centre, 800.0)
    s = np.linspace(-4e-3, 3e-3, 70001)
    pts = _profile(rim, cut, s)
    nearest = np.linalg.norm(pts - res.touching_centre_m, axis=1).min()
    assert nearest == pytest.approx(R_HEAD, abs=2e-8)
    band = res.band
    force = float(res.solution.pressure_Pa.sum() * band.dx_m * band.dy_m)
    assert force == pytest.approx(800.0, rel=2e-2, abs=0)
    # the crest: where the arc begins along the profile
    unworn = _profile(rim, None, s)
    dist = np.hypot(np.linalg.norm(unworn[:, :2], axis=1) - cut.rho_m, unworn[:, 2] - cut.z_m)
    s_crest = s[int(np.flatnonzero(dist < cut.radius_m)[0])]
    line = res.solution.pressure_Pa.max(axis=0)
    s_peak = band.s_m()[int(np.argmax(line))]
    assert abs(s_peak - s_crest) < 3.0 * band.dy_m
    assert res.peak_pressure_Pa > 1.3 * plain.solve(centre, 800.0).peak_pressure_Pa


def test_rim_wear_shape_is_validated_and_rounding_is_the_default():
    assert Case().microseparation.rim_wear_shape == "rounding"
    validate(Case().replace(microseparation={"rim_wear_shape": "conforming"}))
    with pytest.raises(CaseError, match=r"microseparation\.rim_wear_shape"):
        validate(Case().replace(microseparation={"rim_wear_shape": "flat"}))


def test_no_cut_without_worn_section():
    rim = _rim()
    assert conform_off(rim, 0.0, R_HEAD, _rest(rim)) is None
    assert isinstance(conform_off(rim, 1e-9, R_HEAD, _rest(rim)), RimCut)



@pytest.mark.parametrize(("separation", "area"), [(0.5e-3, 9e-7), (0.1e-3, 2e-6)])
def test_a_deep_cut_is_found_whole(separation, area):
    """A cut whose crest lies far into the bearing (−6 mm and beyond): its section is the
    requested area (the profile is sampled from the pole) and the band's contact point is
    the nearest point of a dense brute-force scan of the cut profile."""
    rim = _rim()
    rest = _rest(rim, separation)
    cut = conform_off(rim, area, R_HEAD, rest)
    s = np.linspace(-R_CUP * rim.half_angle_rad, 3e-3, 2_000_001)
    unworn = _profile(rim, None, s)
    dist = np.hypot(np.linalg.norm(unworn[:, :2], axis=1) - cut.rho_m, unworn[:, 2] - cut.z_m)
    s_crest = s[int(np.flatnonzero(dist < cut.radius_m)[0])]
    assert s_crest < -5e-3
    # the area removed, independently: in polar coordinates about the circle's centre,
    # ∫ (R² − r(φ)²)/2 dφ over the unworn profile points inside the circle
    rho = np.linalg.norm(unworn[:, :2], axis=1)
    phi = np.arctan2(unworn[:, 2] - cut.z_m, rho - cut.rho_m)
    inside = dist < cut.radius_m
    order = np.argsort(phi[inside])
    removed = np.trapezoid(0.5 * (cut.radius_m ** 2 - dist[inside][order] ** 2),
                           phi[inside][order])
    assert removed == pytest.approx(area, rel=1e-3, abs=0)
    solver = RimSolver(rim, R_HEAD, 2.0e11)
    solver.cut = cut
    centre = 0.6 * rest
    s_touch, touching = solver._touch_cut(centre, np.array([1.0, 0.0, 0.0]))
    pts = _profile(rim, cut, s)
    k = int(np.argmin(np.linalg.norm(pts - centre, axis=1)))
    assert s_touch == pytest.approx(s[k], abs=2e-6)
    assert np.linalg.norm(pts - touching, axis=1).min() == pytest.approx(R_HEAD, abs=2e-8)


def test_the_schedules_accuracy_rate_leaves_the_conforming_rims_nodes_out():
    """The adaptive interval follows the cup's largest node increment; with the conforming
    rim, the largest of its sphere rows' part (the rim rows' is read as one section)."""
    from hipdyn.wear.schedule import accuracy_rate_m

    inc = np.array([1e-9, 5e-9, 2e-9])
    share = np.array([0.0, 1.0, 0.5])
    assert accuracy_rate_m(Case(), inc, share) == 5e-9
    conforming = Case().replace(microseparation={"rim_wear_shape": "conforming"})
    assert accuracy_rate_m(conforming, inc, share) == pytest.approx(1e-9, rel=1e-12, abs=0)
    assert accuracy_rate_m(conforming, np.zeros(0), np.zeros(0)) == 0.0


def test_the_conforming_rim_is_announced_as_experimental_or_without_effect():
    """A run with the conforming rim says it is experimental (the summary's warnings); set
    without microseparation it says it has no effect; the default says nothing."""
    from hipdyn.run_inputs import case_warnings

    assert case_warnings(Case()) == []
    idle = case_warnings(Case().replace(microseparation={"rim_wear_shape": "conforming"}))
    assert len(idle) == 1 and "no effect" in idle[0]
    on = case_warnings(Case().replace(microseparation={"rim_wear_shape": "conforming",
                                                        "displacement_m": 0.5e-3}))
    assert len(on) == 1 and "experimental" in on[0] and "section 12" in on[0]


def test_the_cups_stripe_spans_the_conforming_cut_across_the_edge():
    """With the conforming rim the summary's cup stripe is as wide as the cut's span across
    the edge, and as deep as the rim volume over length × that span (L W D = V)."""
    from types import SimpleNamespace

    from hipdyn.stripe import stripe_summary

    length, width = 6e-3, 1e-3
    moments = np.array([1.0, 0.0, 0.0, length ** 2 / 12, width ** 2 / 12, 0.0])
    surf = SimpleNamespace(stripe_moments=moments, rim_volume_m3=1.0)
    out = stripe_summary(surf, surf, cup_across_m=2.5e-3)
    assert out["stripe_cup_width_mm"] == pytest.approx(2.5, rel=1e-12, abs=0)
    assert out["stripe_cup_depth_um"] == pytest.approx(1.0 / (length * 2.5e-3) * 1e6,
                                                       rel=1e-12, abs=0)
    # the head keeps its own band
    assert out["stripe_head_width_mm"] == pytest.approx(width * 1e3, rel=1e-9, abs=0)
    assert out["stripe_cup_length_mm"] == pytest.approx(length * 1e3, rel=1e-9, abs=0)
