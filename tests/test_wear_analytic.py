"""Where wear lands and how deep: run_case against closed forms, not against the kernel.

A constant load fixed in the pelvis and a sinusoidal flexion θ(t) = θ0 + A sin(2πt/T)
about the pelvis z axis: the Hertz patch stays put on the cup (centre n = +y) while
the head slides under it.  Then, with Hertz quantities computed here from the raw
moduli (``hertz_closed_form`` of tests/helpers.py, not hipdyn's law classes):

* a cup node u inside the patch wears ``k p(ρ) R |ẑ × u| · 4A`` per cycle, with
  ``p = p0 √(1 − ρ²/a²)`` (Hertz), ``2p0/3`` (mean mode) or ``p0`` (peak mode);
* the head track in the femur frame is the arc of longitudes θ0 ± A on the
  equator, and across it the depth profile of a fully swept node at distance d
  from the centre line is ``∝ (1 − d²/a²)`` (the ellipsoid integrated along the
  track);
* a head centre that moves as fast as the surface slides changes the slip:
  ``|θ̇R − (c + δ)φ̇|`` for a load direction swinging by φ(t) in the same plane;
* a pulsing load's normal approach velocity is not slip.

Every run is quasi-static, one cycle of 1 s, 0.01 Mc, mesh level 5 (a few seconds each).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import hertz_closed_form

from hipdyn.gait import GaitCycle
from hipdyn.params import Case
from hipdyn.results import load_results
from hipdyn.runner import run_case

FORCE_N = 2000.0
AMPLITUDE_RAD = 0.5
OFFSET_RAD = 0.3
SAMPLES = 128


def base_case(**wear) -> Case:
    return Case().replace(
        geometry={"cup_inclination_deg": 0.0},           # cup pole on +y: patch far from the rim
        friction={"law": "none"}, body={"gravity_m_per_s2": [0.0, 0.0, 0.0]},
        run={"mode": "quasistatic"},
        wear={"mesh_level": 5, "horizon_Mc": 0.01, "update_interval_Mc": 0.01, **wear})


def swing_gait(amplitude=AMPLITUDE_RAD, offset=OFFSET_RAD, load_swing=0.0,
               force=FORCE_N) -> GaitCycle:
    """Flexion offset + amplitude·sin(2πt); pelvis-frame load of constant magnitude whose
    direction swings by load_swing·sin(2πt) in the x–y plane (head pushed towards
    n = (sin φ, cos φ, 0))."""
    t = np.arange(SAMPLES) / SAMPLES
    s = np.sin(2 * np.pi * t)
    angles = np.zeros((SAMPLES, 3))
    angles[:, 0] = offset + amplitude * s
    phi = load_swing * s
    load = -force * np.column_stack([np.sin(phi), np.cos(phi), np.zeros(SAMPLES)])
    return GaitCycle(t, angles, load, 1.0, "pelvis", "swing", grid_points=2000)


class _Runs(dict):
    """One run per pressure mode, made when a test first asks for it."""

    def __init__(self, root):
        super().__init__()
        self.root = root

    def __missing__(self, mode):
        case = base_case(pressure=mode)
        summary = run_case(case, swing_gait(), self.root / mode)
        self[mode] = (case, summary, load_results(self.root / mode))
        return self[mode]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return _Runs(tmp_path_factory.mktemp("analytic"))


def _per_cycle(depth_m, case):
    """Depth per cycle from a result's depth field (one update of update_interval_Mc)."""
    return depth_m / (case.wear.update_interval_Mc * 1e6)


@pytest.mark.slow
@pytest.mark.parametrize(("mode", "factor"), [("peak", 1.0), ("mean", 2.0 / 3.0)])
def test_uniform_pressure_modes_wear_at_p0_and_two_thirds_p0(runs, mode, factor):
    """Peak and mean modes: the deepest cup node wears k·(p0 or 2p0/3)·R·4A per cycle."""
    case, summary, _ = runs[mode]
    _, p0, _ = hertz_closed_form(case, FORCE_N)
    k, r = case.material.wear_factor_m2_per_N, case.geometry.head_radius_m
    expected_um_per_Mc = k * factor * p0 * r * 4 * AMPLITUDE_RAD * 1e6 * 1e6
    assert summary["linear_wear_cup_um_per_Mc"] == pytest.approx(expected_um_per_Mc,
                                                                 rel=0.005, abs=0)


@pytest.mark.slow
def test_cup_wear_sits_under_the_patch_with_the_hertz_shape(runs):
    """Hertz mode: depth ∝ √(1 − ρ²/a²)·|ẑ × u| inside ρ < a, nothing outside."""
    case, _, res = runs["hertz"]
    cup = res.wear["cup"]
    a, p0, _ = hertz_closed_form(case, FORCE_N)
    r = case.geometry.head_radius_m
    k = case.material.wear_factor_m2_per_N
    u = cup.directions
    n = np.array([0.0, 1.0, 0.0])
    rho = r * np.sqrt(2 * (1 - u @ n))                  # chord from the patch centre
    slip = r * np.linalg.norm(np.cross([0.0, 0.0, 1.0], u), axis=1) * 4 * AMPLITUDE_RAD
    assert np.all(cup.depth_m[rho > 1.01 * a] == 0.0), "no wear outside the Hertz patch"
    inner = rho < 0.9 * a
    assert inner.sum() > 50
    # what each node was pressed with
    pressure = _per_cycle(cup.depth_m[inner], case) / (k * slip[inner])
    shape = np.sqrt(1 - (rho[inner] / a) ** 2)
    scale = (pressure @ shape) / (shape @ shape)
    # the shape holds node by node (the paraboloid 1 − ρ²/a² would miss by up to 0.16)
    assert np.max(np.abs(pressure / scale - shape)) < 0.01
    # the scale is p0, less the level-5 patch quadrature error (the nodes carry exactly F)
    assert scale == pytest.approx(p0, rel=0.035, abs=0)
    # the deepest node is the patch centre's
    assert rho[np.argmax(cup.depth_m)] < 0.05 * a


@pytest.mark.slow
def test_head_track_lies_on_the_flexion_arc_with_the_swept_ellipsoid_profile(runs):
    """Head (femur frame): wear only on the arc of longitudes θ0 ± A, ±a wide; across the
    fully swept middle the depth is ∝ 1 − d²/a² and equals 2·k·p0·πa/2·(1 − d²/a²)."""
    case, _, res = runs["hertz"]
    head = res.wear["head"]
    a, p0, _ = hertz_closed_form(case, FORCE_N)
    r = case.geometry.head_radius_m
    k = case.material.wear_factor_m2_per_N
    u = head.directions
    longitude = np.arctan2(u[:, 0], u[:, 1])             # n_femur = (sin θ, cos θ, 0)
    d = r * np.arcsin(np.clip(u[:, 2], -1, 1))           # distance from the track centre line
    worn = head.depth_m > 0
    reach = a / r * 1.02
    assert np.all(np.abs(d[worn]) < 1.02 * a), "the track is ±a wide"
    assert np.all(longitude[worn] > OFFSET_RAD - AMPLITUDE_RAD - reach)
    assert np.all(longitude[worn] < OFFSET_RAD + AMPLITUDE_RAD + reach)
    assert np.any(longitude[worn] > OFFSET_RAD + AMPLITUDE_RAD - reach / 2), "it reaches θ0 + A"
    middle = (np.abs(longitude - OFFSET_RAD) < AMPLITUDE_RAD - 1.2 * a / r) & (np.abs(d) < 0.9 * a)
    assert middle.sum() > 30
    # two passes per cycle; the patch moves at R θ̇ and a node at latitude d/R slides at
    # R θ̇ cos(d/R): its depth per pass is k p0 (π/2)(a² − d²)/a · cos(d/R) to O((a/R)²)
    profile = 1 - (d[middle] / a) ** 2
    expected = 2 * k * p0 * np.pi / 2 * a * profile * np.cos(d[middle] / r)
    got = _per_cycle(head.depth_m[middle], case)
    ratio = got / expected
    # absolute: the level-5 normalisation error (2-3 %) and the O((a/R)^2) curvature
    assert np.median(ratio) == pytest.approx(1.0, rel=0.05, abs=0)
    # the shape: flat ratio across the track (the paraboloid gives a ratio ∝ √profile)
    assert np.max(ratio) / np.min(ratio) < 1.06


@pytest.mark.slow
@pytest.mark.parametrize("pressure", ["hertz", "solved"])
def test_head_centre_velocity_enters_the_slip(tmp_path, pressure):
    """Load swinging by φ = B sin(2πt) while the femur flexes by A sin(2πt): the head
    centre moves at (c + δ)φ̇ against the surface's R θ̇, so the slip of the contact
    point is |R A − (c + δ) B|·2π|cos 2πt| and the sliding distance per cycle
    4|R A − (c + δ) B| (not 4 (R A + (c + δ) B)).  On both wear paths: the kernel's
    Archard (Hertz patch) and the solved pressure's own per-node slip."""
    force = 1000.0
    case = base_case(pressure=pressure)
    _, _, delta = hertz_closed_form(case, force)
    g = case.geometry
    amp = 0.005                                   # R A = 70 µm
    reach = g.radial_clearance_m + delta
    swing = g.head_radius_m * amp / (3 * reach)   # (c + δ) B = R A / 3
    summary = run_case(case, swing_gait(amplitude=amp, offset=0.0, load_swing=swing,
                                        force=force), tmp_path / "velocity")
    sliding = 4 * (g.head_radius_m * amp - reach * swing)       # = (8/3) R A
    assert summary["sliding_distance_mm_per_cycle"] == pytest.approx(sliding * 1e3, rel=0.01,
                                                                     abs=0)
    # Archard with the same slip on every patch node: V = k F s per cycle and surface.
    # Nodes off the centre slide by R θ̇ ẑ×(u − n) more; that adds ~(a/R)² ≈ 3 % at most.
    k = case.material.wear_factor_m2_per_N
    v_mm3 = k * force * sliding * 1e9
    for surface in ("cup", "head"):
        per_cycle = summary[f"volumetric_wear_{surface}_mm3_per_Mc"] / 1e6
        assert 0.98 <= per_cycle / v_mm3 < 1.04, surface


@pytest.mark.slow
def test_normal_approach_is_not_slip(tmp_path):
    """A load pulsing at 20 Hz makes the head centre approach and leave the cup at
    δ̇ ~ 0.2 mm/s, comparable to the sliding speed R θ̇ of a 0.005 rad flexion: Archard
    counts only the tangential velocity, V = k ∫ F R |θ̇| dt per cycle (the normal
    component added in quadrature would raise it by ~20 %)."""
    n = 4000
    t = np.arange(n) / n
    force = 1500.0 + 1400.0 * np.sin(2 * np.pi * 20 * t)
    amp = 0.005
    angles = np.zeros((n, 3))
    angles[:, 0] = amp * np.sin(2 * np.pi * t)
    load = np.column_stack([np.zeros(n), -force, np.zeros(n)])
    gait = GaitCycle(t, angles, load, 1.0, "pelvis", "pulsing", grid_points=4000)
    case = base_case()
    summary = run_case(case, gait, tmp_path / "pulse")
    r, k = case.geometry.head_radius_m, case.material.wear_factor_m2_per_N
    fine = np.arange(200_000) / 200_000
    theta_dot = amp * 2 * np.pi * np.abs(np.cos(2 * np.pi * fine))
    f = 1500.0 + 1400.0 * np.sin(2 * np.pi * 20 * fine)
    v_mm3 = k * np.mean(f * r * theta_dot) * 1e9
    for surface in ("cup", "head"):
        per_cycle = summary[f"volumetric_wear_{surface}_mm3_per_Mc"] / 1e6
        assert 0.97 <= per_cycle / v_mm3 < 1.01, surface
