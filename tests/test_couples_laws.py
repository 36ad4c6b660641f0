"""Wear laws per surface (hipdyn.wear.laws): each against its closed form, in SI, abs=0."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.errors import CaseError
from hipdyn.params import Case
from hipdyn.wear.deposit import deposit as _deposit
from hipdyn.wear.laws import WEAR_LAWS, CrossShear, cross_shear_ratio, stability_factor
from hipdyn.wear.solved import CycleKinematics, SolvedWear
from hipdyn.wear.surface import surfaces_for


def _tensor_of_track(velocities, dt=1e-3, pressure=1.0):
    """Σ p v vᵀ/|v| dt as (xx, yy, zz, xy, xz, yz) for one node's velocity samples."""
    t = np.zeros(6)
    for v in velocities:
        s = np.linalg.norm(v)
        if s == 0:
            continue
        w = pressure * dt / s
        t += w * np.array([v[0] * v[0], v[1] * v[1], v[2] * v[2], v[0] * v[1], v[0] * v[2],
                           v[1] * v[2]])
    return t[None, :]


def test_cross_shear_of_a_straight_reciprocating_track_is_zero():
    back_forth = [np.array([0.0, 0.0, s]) for s in np.sin(np.linspace(0, 2 * np.pi, 400))]
    assert cross_shear_ratio(_tensor_of_track(back_forth))[0] == pytest.approx(0.0, abs=1e-9)


def test_cross_shear_of_a_circular_track_is_one_half():
    th = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    circle = [np.array([math.cos(a), 0.0, math.sin(a)]) * 0.02 for a in th]
    assert cross_shear_ratio(_tensor_of_track(circle))[0] == pytest.approx(0.5, rel=1e-9, abs=0)


def test_cross_shear_of_a_rectangular_track_is_short_over_perimeter_half():
    """A rectangle a × b slid at any speed: T = diag(2a, 2b) → CS = b/(a + b)."""
    a, b = 3e-3, 1e-3
    v = 0.01
    legs = [np.array([v, 0, 0])] * 300 + [np.array([0, 0, v])] * 100 \
        + [np.array([-v, 0, 0])] * 300 + [np.array([0, 0, -v])] * 100
    dt = a / (300 * v)
    assert cross_shear_ratio(_tensor_of_track(legs, dt))[0] == pytest.approx(b / (a + b),
                                                                              rel=1e-9, abs=0)
    # tilted out of the coordinate planes (tangent plane of a node not on an axis): same CS
    rot = np.linalg.qr(np.array([[1.0, 0.3, 0.2], [0.1, 1.0, 0.4], [0.2, 0.5, 1.0]]))[0]
    tilted = [rot @ u for u in legs]
    assert cross_shear_ratio(_tensor_of_track(tilted, dt))[0] == pytest.approx(b / (a + b),
                                                                                rel=1e-9, abs=0)


@pytest.mark.slow
def test_deposit_accumulates_the_tensor_of_the_node_track():
    """The solved-pressure wear's own accumulation gives the rectangle's CS = b/(a+b)."""
    dirs = np.array([[0.0, 1.0, 0.0]])           # one cup node on the y axis
    areas = np.array([1e-6])
    idx, val, cosn = np.array([0]), np.array([2e6]), np.array([1.0])
    work, slide, tensor = np.zeros(1), np.zeros(1), np.zeros((1, 6))
    r, w, dt = 0.014, 1.0, 1e-3
    # ω about x slides the node along ±z, ω about z along ∓x: 3 legs of 30, 10 steps
    for om, n in (((w, 0, 0), 30), ((0, 0, w), 10), ((-w, 0, 0), 30), ((0, 0, -w), 10)):
        for _ in range(n):
            _deposit(dirs, np.eye(3), areas, idx, val, cosn, 1, 2.0, np.zeros(3),
                     np.array(om, dtype=float), r, dt, work, slide, tensor, math.inf,
                     math.inf, None, 0.0)
    a, b = 30 * r * w * dt, 10 * r * w * dt
    assert slide[0] == pytest.approx(2 * (a + b), rel=1e-12, abs=0)
    p = 2.0 / 1e-6                                  # the force over the node's area
    assert work[0] == pytest.approx(p * 2 * (a + b), rel=1e-12, abs=0)
    assert cross_shear_ratio(tensor)[0] == pytest.approx(b / (a + b), rel=1e-9, abs=0)


def test_law_depths_follow_their_closed_forms():
    m = Case().replace(material={"couple": "mop-uhmwpe", "cup_wear_area_coefficient": 5e-9,
                                 "cup_wear_law": "archard"}).material
    work, slide = np.array([1e6, 2e6]), np.array([0.01, 0.03])
    cs = np.array([0.0, 0.5])
    k = m.cup_wear_factor_m2_per_N
    np.testing.assert_allclose(WEAR_LAWS["archard"].depth(m, "cup", work, slide, cs),
                               k * work, rtol=1e-15, atol=0)
    # contact-area: depth per metre slid, independent of the pressure
    np.testing.assert_allclose(WEAR_LAWS["contact-area"].depth(m, "cup", work, slide, cs),
                               5e-9 * slide, rtol=1e-15, atol=0)
    # k(CS): ε k on a straight track, k at the reference CS, capped at CS_sat
    mult = CrossShear.multiplier(m, np.array([0.0, m.cross_shear_reference_ratio, 0.5]))
    np.testing.assert_allclose(mult, [m.cross_shear_floor_fraction, 1.0,
                                      0.1 + 0.9 * 0.25 / 0.193], rtol=1e-12, atol=0)
    np.testing.assert_allclose(WEAR_LAWS["cross-shear"].depth(m, "cup", work, slide, cs),
                               k * work * mult[[0, 2]], rtol=1e-15, atol=0)


@pytest.mark.parametrize("law", ["cross-shear", "contact-area"])
def test_laws_that_need_the_track_reject_the_kernel_pressures(law):
    with pytest.raises(CaseError, match=rf"material.cup_wear_law = '{law}' needs "
                                        r"wear.pressure = \"solved\""):
        Case().replace(material={"couple": "mop-uhmwpe", "cup_wear_law": law,
                                 "cup_wear_area_coefficient": 5e-9}, wear={"pressure": "hertz"})


def test_unknown_wear_law_names_the_key_and_the_closest_law():
    with pytest.raises(CaseError, match=r"material.head_wear_law: unknown wear law "
                                        r"'archad'; did you mean 'archard'"):
        Case().replace(material={"head_wear_law": "archad"})


def _solved_cycle(iso_gait, **material):
    case = Case().replace(material={"couple": "mop-uhmwpe", **material},
                          geometry={"cup_inclination_deg": 30.0},
                          wear={"pressure": "solved", "mesh_level": 4})
    head, cup = surfaces_for(case)
    kin = CycleKinematics.quasistatic(iso_gait, 250, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32, solve_every=1)
    return case, head, cup, kin, solver.cycle(kin)


@pytest.mark.slow
def test_solved_wear_area_law_volume_is_C_times_area_times_sliding(iso_gait):
    """Contact-area law on the ISO cycle: V_cup = C Σ_nodes a_i s_i ≈ C ∫A ds_centre."""
    c = 6e-9
    case, head, cup, kin, cw = _solved_cycle(iso_gait, cup_wear_law="contact-area",
                                             cup_wear_area_coefficient=c)
    vol = float(cw.cup_dh_m @ cup.areas_m2)
    assert vol == pytest.approx(c * float(cw.cup_slide_m @ cup.areas_m2), rel=1e-12, abs=0)
    # the nodes' areas lie on the sphere: a patch of projected radius a covers the cap
    # 2πR²(1 − cos θ), sin θ = a/R (11 % more than πa² for this wide PE patch, a ≈ 8 mm)
    rc = case.geometry.cup_radius_m
    a = np.minimum(cw.series["contact_radius_m"], rc)
    area = 2 * np.pi * rc**2 * (1 - np.sqrt(1 - (a / rc) ** 2))
    rh = case.geometry.head_radius_m
    v = np.cross(kin.omega_rad_per_s, rh * kin.normal)
    speed = np.linalg.norm(v - np.sum(v * kin.normal, axis=1)[:, None] * kin.normal, axis=1)
    estimate = c * float(np.sum(area * speed * kin.dt_s))
    # measured 1.036–1.040 at mesh levels 4–6 (the nodes' own slip varies over the patch);
    # a node set that misses the patch's edge (the grid grows within this first cycle from
    # the Hertz width, 4.9 → 10.8 mm) gave 0.90
    assert 0.98 < vol / estimate < 1.08
    # the head keeps Archard with its own, tiny factor: V_head ≈ k_head ∫F ds (the wide
    # patch's resultant is F along n, so Σ p a exceeds F by 1/cos over the patch)
    k_head = case.material.head_wear_factor_m2_per_N
    v_head = float(cw.head_dh_m @ head.areas_m2)
    assert 0.9 < v_head / (k_head * kin.archard_work_Nm(rh)) < 1.15
    assert v_head < 3e-3 * vol


@pytest.mark.slow
def test_solved_wear_cross_shear_of_the_iso_cycle(iso_gait):
    """CS of the ISO 14242-1 track: the cup nodes' work-weighted mean is near 0.193, derived
    independently from the gait for the cup node on the load axis (rotations of R(t) applied
    to the load direction); the cross-shear law scales each node's Archard depth by k(CS)/k."""
    case, _, _, _, cw = _solved_cycle(iso_gait, cup_wear_law="cross-shear")
    assert cw.stats["cup_cross_shear_mean"] == pytest.approx(0.193, abs=0.02)
    _, _, _, _, ref = _solved_cycle(iso_gait)
    mult = CrossShear.multiplier(case.material, cw.cup_cross_shear)
    np.testing.assert_allclose(cw.cup_dh_m, ref.cup_dh_m * mult, rtol=1e-9, atol=0)


def test_cross_shear_of_the_nodes_that_slid_is_the_whole_batchs_bit_for_bit():
    """CS is solved only where a node slid; those nodes' values are the full batch's exactly
    and every other node reads 0."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(300, 3))
    tensors = np.column_stack([v[:, 0] ** 2, v[:, 1] ** 2, v[:, 2] ** 2, v[:, 0] * v[:, 1],
                               v[:, 0] * v[:, 2], v[:, 1] * v[:, 2]])
    tensors += np.column_stack([np.abs(rng.normal(size=(300, 3))), np.zeros((300, 3))])
    tensors[rng.random(300) < 0.7] = 0.0
    m = np.zeros((300, 3, 3))
    for k, (a, b) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
        m[:, a, b] = m[:, b, a] = tensors[:, k]
    lam = np.linalg.eigvalsh(m)
    total = lam[:, 1] + lam[:, 2]
    full = np.clip(np.where(total > 0, lam[:, 1] / np.where(total > 0, total, 1.0), 0.0),
                   0.0, 0.5)
    cs = cross_shear_ratio(tensors)
    assert np.array_equal(cs, full)
    assert np.all(cs[~tensors.any(axis=1)] == 0.0) and np.any(cs > 0.0)


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

def test_cross_shear_feedback_factor_is_the_saturated_one():
    """The update-stability bound sees the largest k(CS) a node can reach, the factor at
    CS_sat: k (ε + (1 − ε) CS_sat/CS_ref), not k itself (the factor at CS_ref)."""
    m = Case().replace(material={"couple": "mop-uhmwpe", "cup_wear_law": "cross-shear"},
                       wear={"pressure": "solved"}).material
    k = m.cup_wear_factor_m2_per_N                              # ~1e-16 m²/N
    eps, ref, sat = (m.cross_shear_floor_fraction, m.cross_shear_reference_ratio,
                     m.cross_shear_saturation_ratio)
    assert sat > ref, "the default calibration saturates above the reference"
    expected = k * (eps + (1.0 - eps) * sat / ref)
    assert WEAR_LAWS["cross-shear"].equivalent_factor(m, "cup") == pytest.approx(
        expected, rel=1e-12, abs=0)
    head = WEAR_LAWS[m.head_wear_law].equivalent_factor(m, "head")
    assert stability_factor(m) == pytest.approx(max(expected, head), rel=1e-12, abs=0)
