"""Creep of the liner, penetration (creep + wear), the counterface law and the validation table.

Closed forms: the power law at constant stress, its strain-hardening steps, the duty
rule's equivalent stress, the counterface multiplier.  Published test: the compressive
creep of Lee & Pienkowski 1998 (hipdyn's reading of it: unirradiated extruded GUR 4150HP,
37 °C bovine serum, static 2 / 4 / 8 MPa for 10 000 min; creep strain 0.5 / 1.1 / 2.5 %
at 10 000 min and half of that at 100 min; these strains are unverified, see
docs/creep.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import approx_rel

from hipdyn.clinical import (
    CLINICAL,
    VALIDATE_COUPLES,
    CoupleResult,
    _is_polyethylene,
    comparison_rows,
    couple_figures,
)
from hipdyn.couples import COUPLES, UHMWPE_CREEP, UHMWPE_FACTOR_M2_PER_N, XLPE_FACTOR_M2_PER_N
from hipdyn.params import Case
from hipdyn.penetration import WALKING_CYCLES_PER_YEAR, Projection, project, summary_keys
from hipdyn.roughness import COUNTERFACE_LAWS, HEAD_RA_M, counterface_multiplier
from hipdyn.wear.creep import (
    CREEP_LAWS,
    CREEP_STRESS_LIMIT_PA,
    LinerCreep,
    PowerLaw,
    equivalent_stress,
)
from hipdyn.wear.schedule import Step, penetration_fields
from hipdyn.wear.surface import cup_surface, head_surface

MPA, HOUR, MINUTE = 1e6, 3600.0, 60.0


@pytest.fixture(scope="module")
def pe_case() -> Case:
    return Case().replace(material={"couple": "mop-uhmwpe"}, wear={"mesh_level": 3})


@pytest.fixture(scope="module")
def pe(pe_case):
    return pe_case.material


# ---- the law against its closed form --------------------------------------------------

def test_power_law_constant_stress_closed_form(pe):
    """ε = ε_ref (σ/1 MPa)^n (t/1 h)^m, written out here with the couple's constants."""
    a, n, m = (UHMWPE_CREEP[k] for k in ("cup_creep_reference_strain",
                                          "cup_creep_stress_exponent",
                                          "cup_creep_time_exponent"))
    law = CREEP_LAWS["power-law"]
    for sigma_mpa, hours in ((1.0, 1.0), (3.0, 20.0), (8.0, 1e4)):
        expected = a * sigma_mpa ** n * hours ** m
        got = float(law.strain(pe, sigma_mpa * MPA, hours * HOUR))
        assert got == approx_rel(expected, 1e-12)
    assert float(law.strain(pe, 1.0 * MPA, 1.0 * HOUR)) == approx_rel(a, 1e-12)


def test_steps_at_constant_stress_give_the_closed_form(pe):
    """Strain hardening: 200 uneven steps at one stress end on the constant-stress curve."""
    law = CREEP_LAWS["power-law"]
    sigma = np.array([2.0, 5.0, 9.0]) * MPA
    steps = np.geomspace(1.0, 5e4, 200)
    eps = np.zeros(3)
    for dt in steps:
        eps = law.advance(pe, eps, sigma, dt)
    expected = law.strain(pe, sigma, steps.sum())
    assert np.allclose(eps, expected, rtol=1e-9, atol=0.0)
    # from zero, one step is the creep test itself
    assert np.allclose(law.advance(pe, np.zeros(3), sigma, 7200.0),
                       law.strain(pe, sigma, 7200.0), rtol=1e-12, atol=0.0)


def test_stress_step_follows_strain_hardening(pe):
    """After a stress change the curve continues at the new stress from the equivalent time
    t* with ε(σ₂, t*) = ε₁: ε = ε_ref s₂^n (t* + Δt)^m (closed form)."""
    law = PowerLaw()
    a, n, m = (UHMWPE_CREEP[k] for k in ("cup_creep_reference_strain",
                                          "cup_creep_stress_exponent",
                                          "cup_creep_time_exponent"))
    eps1 = a * 8.0 ** n * 10.0 ** m                     # 10 h at 8 MPa
    t_star = (eps1 / (a * 4.0 ** n)) ** (1.0 / m)       # hours at 4 MPa for the same strain
    expected = a * 4.0 ** n * (t_star + 5.0) ** m
    got = float(law.advance(pe, eps1, 4.0 * MPA, 5.0 * HOUR))
    assert got == approx_rel(expected, 1e-10)
    # an unloaded node keeps its strain (no recovery in the law)
    assert float(law.advance(pe, eps1, 0.0, 1e6)) == approx_rel(eps1, 1e-15)


def test_interval_inverts_advance(pe):
    law = PowerLaw()
    eps = np.array([1e-3, 5e-3, 2e-2])
    sigma = np.array([3.0, 6.0, 9.0]) * MPA
    dt = law.interval_s(pe, eps, sigma, 1e-3)
    assert np.allclose(law.advance(pe, eps, sigma, 0.0) + 1e-3,
                       np.array([law.advance(pe, e, s, t) for e, s, t in zip(eps, sigma, dt,
                                                                              strict=True)]),
                       rtol=1e-9, atol=0.0)
    assert np.all(np.isinf(CREEP_LAWS["none"].interval_s(pe, eps, sigma, 1e-3)))


def test_duty_rule_equivalent_stress_closed_form():
    """A node at p₀ for a share d of the cycle creeps as at p₀ d^(1/n), the rate average of
    the strain-hardening law (not at the mean pressure p₀ d)."""
    n, p0, d, period = 1.161, 10.0 * MPA, 0.4, 1.1
    power = p0 ** n * d * period
    assert float(equivalent_stress(power, period, n)) == approx_rel(p0 * d ** (1.0 / n), 1e-12)
    # beyond the law's domain (plastic flow, pressure spikes at a truncated patch): capped
    assert float(equivalent_stress((1e9) ** n * period, period, n)) == approx_rel(
        CREEP_STRESS_LIMIT_PA, 1e-12)


# ---- the published creep test ---------------------------------------------------------

@pytest.mark.parametrize(("sigma_mpa", "strain_10000_min"), [(2.0, 0.005), (4.0, 0.011),
                                                               (8.0, 0.025)])
def test_lee_pienkowski_static_compression(pe, sigma_mpa, strain_10000_min):
    """Lee & Pienkowski 1998 (as read here): static compression, 37 °C serum, 10 000 min.

    The law was fitted to these points by hipdyn (three strains, one time exponent), so
    this checks the constants reproduce the test within 10 % and that 100 min gives about
    half of 10 000 min (within 10 %)."""
    law = CREEP_LAWS["power-law"]
    at_end = float(law.strain(pe, sigma_mpa * MPA, 1e4 * MINUTE))
    assert at_end == approx_rel(strain_10000_min, 0.10)
    early = float(law.strain(pe, sigma_mpa * MPA, 100 * MINUTE))
    assert early / at_end == approx_rel(0.5, 0.10)


# ---- experiments the law was not fitted to -------------------------------------------
# Both are quoted from a secondary account (the documentation and source of an open-source
# liner-creep calculator, "HipCreep"), not read in the papers; docs/creep.md says so.

def _dynamic_creep_through_the_run_path(case, p_max_pa: float, minutes: float) -> float:
    """Creep strain after ``minutes`` of a 1 Hz sinusoid from 0.1 p_max to p_max, computed
    as a run computes it: ``Σ p^n Δt`` over one cycle, the duty rule's stress
    (:func:`equivalent_stress`), and :class:`LinerCreep` over uneven geometry updates."""
    law = CREEP_LAWS["power-law"]
    n = law.stress_exponent(case.material)
    t = (np.arange(2000) + 0.5) / 2000.0                 # one 1-s cycle, 0.5 ms rows
    p = p_max_pa * (0.55 + 0.45 * np.cos(2.0 * np.pi * t))
    cup = cup_surface(0.0141, np.array([0.0, 0.0, -1.0]), 90.0, 3)
    power = np.zeros(len(cup.depth_m))
    power[0] = np.sum(p ** n) / 2000.0                   # Σ p^n Δt of node 0 [Pa^n s]
    stress = equivalent_stress(power, 1.0, n)
    creep = LinerCreep(case, period_s=1.0)
    total_mc = minutes * MINUTE / 1e6                    # a cycle is a second of load
    for share in (0.001, 0.009, 0.09, 0.3, 0.6):         # uneven updates, as the bound cuts them
        cup.add_creep(creep.increment_m(cup, stress, share * total_mc))
    return float(creep.strain(cup)[0])


@pytest.mark.parametrize(("p_max_mpa", "ratio_band"),
                         [(8.0, (1 / 1.5, 1.0)), (4.0, (1 / 1.5, 1.0)), (2.0, (0.55, 1 / 1.5))])
def test_dynamic_compression_lee_2003_not_fitted(pe_case, p_max_mpa, ratio_band):
    """Lee, Pienkowski & Lee 2003 (KSME Int J 17:1332): extruded GUR 4151HP, 37 °C serum,
    1 Hz sinusoidal compression from 0.1 p_max to p_max; after 10 000 min the creep strain
    is 2.076e-3 per MPa of p_max (their fit as quoted).  hipdyn was fitted to the static
    test of the same group, not to this one.

    Criterion: the project's factor 1.5.  Measured 2026-12-23 (hipdyn / test): 0.78 at
    8 MPa, 0.70 at 4 MPa, 0.62 at 2 MPa: the law and duty rule under-predict the dynamic
    test, and at 2 MPa by more than the factor (the duty rule creeps the cycle as at
    0.566 p_max, the test behaves as static creep at 0.61–0.70 p_max).  The 2 MPa band pins
    that documented miss."""
    measured = 2.076e-3 * p_max_mpa
    got = _dynamic_creep_through_the_run_path(pe_case, p_max_mpa * MPA, 1e4)
    lo, hi = ratio_band
    assert lo <= got / measured < hi


@pytest.mark.parametrize(("days", "ratio"), [(1.0, 1.035), (10.0, 1.244), (30.0, 1.375)])
def test_static_compression_deng_1998_not_fitted(pe, days, ratio):
    """Deng, Latour, Ogale & Shalaby 1998 (J Biomed Mater Res 40:214): compression-moulded
    GUR 405, static 1 MPa, 37 °C; creep compliance D(t) = 1.294 (log₁₀ t/s)^0.507 GPa⁻¹
    (their Eq. 2 as quoted, validated to 30 days), creep strain σ (D(t) − D(10 s)).

    Within the factor 1.5 up to 30 days; hipdyn creeps faster in time (its t^0.15 against
    the test's log-time growth): 1.035, 1.244, 1.375 of the test at 1, 10, 30 days
    (pinned to 1 %)."""
    law = CREEP_LAWS["power-law"]
    seconds = days * 86400.0
    measured = 1.294e-3 * (math.log10(seconds) ** 0.507 - 1.0) * 1.0   # σ = 1 MPa, GPa⁻¹
    got = float(law.strain(pe, 1.0 * MPA, seconds))
    assert got / measured == approx_rel(ratio, 0.01)
    assert 1 / 1.5 <= got / measured <= 1.5


def test_liner_creep_depth_is_thickness_times_strain(pe_case):
    cup = cup_surface(0.0141, np.array([0, 0, -1.0]), 90.0, 3)
    creep = LinerCreep(pe_case, 1.0)
    sigma = np.zeros(len(cup.depth_m))
    sigma[:5] = 6.0 * MPA
    dmc = 0.01
    inc = creep.increment_m(cup, sigma, dmc)
    strain = CREEP_LAWS["power-law"].strain(pe_case.material, sigma, dmc * 1e6 * 1.0)
    assert np.allclose(inc, strain * pe_case.contact.liner_thickness_m, rtol=1e-12, atol=0.0)
    assert np.all(inc[5:] == 0.0)
    # the bound: over its interval the loaded core gains 0.8 of its elastic strain σ/E_f
    cup.add_creep(inc)
    bound = creep.interval_Mc(cup, sigma)
    gained = creep.increment_m(cup, sigma, bound)[:5] / pe_case.contact.liner_thickness_m
    assert np.allclose(gained, 0.8 * sigma[:5] / creep.layer_modulus_Pa, rtol=1e-6, atol=0.0)


# ---- creep as geometry, not volume ----------------------------------------------------

def _surfaces():
    head = head_surface(0.014, 3)
    cup = cup_surface(0.0141, np.array([0.0, 0.0, -1.0]), 80.0, 3)
    return head, cup


def test_creep_moves_the_surface_but_removes_no_volume():
    _, cup = _surfaces()
    rng = np.random.default_rng(3)
    wear = rng.uniform(0, 5e-6, len(cup.depth_m))
    creep = rng.uniform(0, 4e-5, len(cup.depth_m))
    cup.add_depth(wear)
    grid_before = cup.derived()["grid"].copy()
    cup.add_creep(creep)
    assert cup.volume_m3 == approx_rel(float(wear @ cup.areas_m2), 1e-12)
    assert cup.linear_m == approx_rel(float(wear.max()), 1e-12)
    assert np.allclose(cup.contact_depth_m, wear + creep, rtol=1e-12, atol=0.0)
    # the derived lookup grid is rebuilt from the crept depth (its key includes creep)
    assert cup.derived()["grid"].max() > grid_before.max() + 1e-6
    radii = np.linalg.norm(cup.vertices_m(), axis=1)
    assert np.allclose(radii, cup.node_radii_m + wear + creep, rtol=1e-12, atol=0.0)


def test_penetration_split_sums_to_total():
    head, cup = _surfaces()
    n = len(cup.depth_m)
    wear, creep = np.zeros(n), np.zeros(n)
    wear[[3, 7]] = [20e-6, 5e-6]
    creep[[3, 7]] = [10e-6, 40e-6]      # node 7 is deepest in total, not in wear
    cup.add_depth(wear)
    cup.add_creep(creep)
    head.add_depth(np.full(len(head.depth_m), 1e-7))
    f = penetration_fields(head, cup)
    assert f["penetration_um"] == approx_rel(45.1, 1e-9)
    assert f["penetration_wear_um"] == approx_rel(5.1, 1e-9)
    assert f["penetration_creep_um"] == approx_rel(40.0, 1e-9)
    assert f["penetration_wear_um"] + f["penetration_creep_um"] == approx_rel(
        f["penetration_um"], 1e-12)


def test_history_split_keeps_the_creep_part_when_the_deepest_node_changes():
    """The history rows' split (PenetrationSplit through penetration_fields): node 3 is
    deepest by creep at the first update, node 7 overtakes it by wear at the second.
    Closed form: the creep part is c3 after the first, then c3 + ΔP Δc7/(Δc7 + Δw7);
    the deepest node's own creep (the old reading) would fall from 30 to 12 µm."""
    from hipdyn.wear.schedule import PenetrationSplit

    head, cup = _surfaces()
    n = len(cup.depth_m)
    split = PenetrationSplit(cup.depth_m, cup.creep_depth_m, head.linear_m, 0.0)
    w1, c1 = np.zeros(n), np.zeros(n)
    w1[[3, 7]], c1[[3, 7]] = [10e-6, 20e-6], [30e-6, 10e-6]
    cup.add_depth(w1)
    cup.add_creep(c1)
    f1 = penetration_fields(head, cup, split)
    assert f1["penetration_um"] == approx_rel(40.0, 1e-9)
    assert f1["penetration_creep_um"] == approx_rel(30.0, 1e-9)
    w2, c2 = np.zeros(n), np.zeros(n)
    w2[[3, 7]], c2[[3, 7]] = [1e-6, 28e-6], [0.0, 2e-6]   # node 7: 48 + 12 = 60 µm
    cup.add_depth(w2)
    cup.add_creep(c2)
    f2 = penetration_fields(head, cup, split)
    assert f2["penetration_um"] == approx_rel(60.0, 1e-9)
    assert f2["penetration_creep_um"] == approx_rel(30.0 + 20.0 * 2.0 / 30.0, 1e-9)
    assert f2["penetration_wear_um"] + f2["penetration_creep_um"] == approx_rel(60.0, 1e-12)
    assert penetration_fields(head, cup)["penetration_creep_um"] == approx_rel(12.0, 1e-9)


def test_creep_relaxes_the_solved_pressure(pe_case):
    """A crept liner is more conforming: the pressure solved on it at the peak load is lower,
    and the patch wider, than on the unworn one."""
    from hipdyn.mesh import cup_axis
    from hipdyn.wear.solved import SolvedWear
    from hipdyn.wear.surface import surfaces_for

    head, cup = surfaces_for(pe_case)
    g = pe_case.geometry
    normal = cup_axis(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
    solver = SolvedWear(pe_case, head, cup, cells=32, peak_force_N=3000.0)
    _, unworn, _ = solver.solve(normal, np.eye(3), 3000.0)
    # creep in proportion to the unworn pressure's shape: deepest under the load
    cos = cup.directions @ normal
    cup.add_creep(np.clip(cos - 0.9, 0.0, None) / 0.1 * 60e-6)
    solver = SolvedWear(pe_case, head, cup, cells=32, peak_force_N=3000.0)
    _, crept, _ = solver.solve(normal, np.eye(3), 3000.0)
    # 60 µm of creep, about the first months' (measured: 14.1 -> 13.4 MPa, area +6 %)
    assert crept.pressure_Pa.max() < 0.97 * unworn.pressure_Pa.max()
    assert crept.contact_area_m2 > 1.03 * unworn.contact_area_m2


def test_the_cup_map_made_once_per_solve_equals_mapping_every_row(pe_case, iso_gait):
    """Between solves every row maps the same field (p = p_unit F) onto the cup's fixed
    nodes, so the cycle makes that map once per solve and scales it by the row's force:
    the cup's wear, sliding, cross-shear and creep stress equal mapping every row afresh
    (what the cycle did until 2026-12-24) to rounding; a map kept across solves is far off.
    Also the compiled creep sum of rows sharing a map against its closed form, row by row."""
    from helpers import cycles_with_switch

    from hipdyn.wear.deposit import add_power_sum
    from hipdyn.wear.solved import CycleKinematics

    case = pe_case.replace(wear={"mesh_level": 5})
    kin = CycleKinematics.quasistatic(iso_gait, 120, case.geometry.radial_clearance_m)
    (fast, _, _), (ref, _, _) = cycles_with_switch(case, kin, "reuse_cup_map", cells=32,
                                                   solve_every=6)
    assert ref.cup_dh_m.max() > 0 and ref.cup_creep_stress_Pa.max() > 0
    for name in ("cup_dh_m", "cup_slide_m", "cup_cross_shear", "cup_creep_stress_Pa",
                 "head_dh_m"):
        a, b = getattr(fast, name), getattr(ref, name)
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max(),
                                   err_msg=name)

    rng = np.random.default_rng(5)
    areas, val, cosn = rng.uniform(1e-7, 2e-7, 50), rng.uniform(0, 2e7, 30), rng.uniform(
        0.5, 1.0, 30)
    idx = rng.permutation(50)[:30]
    # three rows on one map: each row's pressures scaled to carry its force, p^n Δt summed
    forces, steps = np.array([1500.0, 2200.0, 900.0]), np.array([1e-3, 2e-3, 1.5e-3])
    before = rng.uniform(1e5, 2e5, 50)       # what earlier maps added: kept, not overwritten
    acc = before.copy()
    add_power_sum(acc, areas, idx, val, cosn, 30, float(np.sum(forces ** 1.161 * steps)),
                  1.161)
    want = before.copy()
    for f, dt in zip(forces, steps, strict=True):
        p = val * f / np.sum(areas[idx] * val * cosn)
        want[idx] += p ** 1.161 * dt
    np.testing.assert_allclose(acc, want, rtol=1e-13, atol=0)
    assert np.all(acc[idx] > before[idx])
    # a map that carries no load, or rows without load, add nothing
    for unit, load in ((np.zeros(30), 1.0), (val, 0.0)):
        acc = before.copy()
        add_power_sum(acc, areas, idx, unit, cosn, 30, load, 1.161)
        np.testing.assert_array_equal(acc, before)


# ---- counterface roughness ------------------------------------------------------------

def test_counterface_law_closed_form():
    law = COUNTERFACE_LAWS["wang-1998"]
    assert law.multiplier(5e-9) == approx_rel(1.0, 1e-12)
    assert law.multiplier(20e-9) == approx_rel(2.0, 1e-12)            # (20/5)^0.5
    # an order of magnitude rougher: sqrt(10) = 3.16, the study's "2- to 3-fold" (rounded)
    assert law.multiplier(50e-9) == approx_rel(math.sqrt(10.0), 1e-12)
    assert law.multiplier(1e-6) == approx_rel(law.multiplier(100e-9), 1e-12)  # no extrapolation
    assert counterface_multiplier("cocr") == approx_rel(
        math.sqrt(HEAD_RA_M["cocr"] / HEAD_RA_M["ceramic"]), 1e-12)


def test_liner_factor_is_one_per_material_times_the_head():
    k = {name: c.material.cup_wear_factor_m2_per_N for name, c in COUPLES.items()}
    root2 = math.sqrt(2.0)
    assert k["cop-uhmwpe"] == approx_rel(UHMWPE_FACTOR_M2_PER_N, 1e-12)
    assert k["mop-uhmwpe"] == approx_rel(UHMWPE_FACTOR_M2_PER_N * root2, 1e-12)
    assert k["cop-xlpe"] == approx_rel(XLPE_FACTOR_M2_PER_N, 1e-12)
    assert k["mop-xlpe"] == approx_rel(XLPE_FACTOR_M2_PER_N * root2, 1e-12)
    assert approx_rel(UHMWPE_FACTOR_M2_PER_N / 8.0, 1e-12) == XLPE_FACTOR_M2_PER_N
    # hard couples carry no creep
    for name in ("coc-alumina", "coc-biolox-delta", "mom-cocrmo"):
        assert COUPLES[name].material.cup_creep_law == "none"


def test_bad_creep_law_is_refused():
    from hipdyn.errors import CaseError
    from hipdyn.params import case_from_dict

    with pytest.raises(CaseError, match="unknown creep law 'powerlaw'"):
        case_from_dict({"material": {"couple": "mop-uhmwpe", "cup_creep_law": "powerlaw"}})
    with pytest.raises(CaseError, match="cup_creep_time_exponent"):
        case_from_dict({"material": {"couple": "mop-uhmwpe", "cup_creep_time_exponent": 2.0}})


# ---- projection over years ------------------------------------------------------------

def test_projection_extends_wear_linearly_and_creep_by_the_law(pe_case):
    from hipdyn.penetration import project, summary_keys

    head, cup = _surfaces()
    n = len(cup.depth_m)
    t = pe_case.contact.liner_thickness_m
    sigma = np.zeros(n)
    sigma[0] = 5.0 * MPA
    law = CREEP_LAWS["power-law"]
    cycles = 2.24e6 * 0.25                                      # a quarter of a year
    cup.add_creep(law.strain(pe_case.material, sigma, cycles * 1.0) * t)
    cup.add_depth(np.where(np.arange(n) == 0, 30e-6, 0.0))
    inc = np.where(np.arange(n) == 0, 1e-10, 0.0)               # m per cycle
    history = [{"Mc": cycles / 1e6, "penetration_um": 1e6 * (30e-6 + cup.creep_depth_m[0]),
                "penetration_wear_um": 30.0, "penetration_creep_um": 1e6 *
                cup.creep_depth_m[0]}]
    step = Step(np.zeros(len(head.depth_m)), inc, 0.1)
    p = project(pe_case, head, cup, history, step, sigma, period_s=1.0)
    total, wear, creep = p.at(10.0)
    n10 = 10 * 2.24e6
    assert wear == approx_rel((30e-6 + 1e-10 * (n10 - cycles)) * 1e3, 1e-9)
    assert creep == approx_rel(float(law.strain(pe_case.material, 5 * MPA, n10)) * t * 1e3,
                               1e-9)
    assert total == approx_rel(wear + creep, 1e-12)
    keys = summary_keys(p)
    assert keys["penetration_mm_10yr"] == approx_rel(total, 1e-9)
    assert keys["penetration_creep_mm_1yr"] + keys["penetration_wear_mm_1yr"] == approx_rel(
        keys["penetration_mm_1yr"], 1e-12)
    assert keys["penetration_rate_mm_per_year"] == approx_rel(
        (total - p.at(0.25)[0]) / 9.75, 1e-9)


def test_projected_creep_part_never_falls_when_the_deepest_node_changes(pe_case):
    """Two cup nodes, closed forms: A creeps at 8 MPa and does not wear, B creeps at
    2 MPa and wears at w' per cycle, chosen so that B's wear + creep overtakes A's creep
    at N* = 3 years.  The penetration is A's creep up to N*, B's wear + creep after; its
    creep part is A's creep up to N*, then grows by B's creep only:
    ``c_A(N*) + c_B(N) − c_B(N*)``.  (Read off the deepest node, it fell from c_A(N*)
    to c_B(N*) at N*.)"""
    from hipdyn.penetration import WALKING_CYCLES_PER_YEAR, project

    head, cup = _surfaces()
    n = len(cup.depth_m)
    t = pe_case.contact.liner_thickness_m
    law = CREEP_LAWS["power-law"]
    year = WALKING_CYCLES_PER_YEAR
    sigma = np.zeros(n)
    sigma[:2] = (8.0 * MPA, 2.0 * MPA)

    def creep_m(node, cycles):                  # period 1 s: a cycle is a second of load
        return float(law.strain(pe_case.material, sigma[node], cycles)) * t

    n0, n_star = 0.25 * year, 3.0 * year
    rate = (creep_m(0, n_star) - creep_m(1, n_star)) / n_star     # B's wear [m/cycle]
    cup.add_creep(np.where(np.arange(n) < 2, law.strain(pe_case.material, sigma, n0) * t,
                           0.0))
    cup.add_depth(np.where(np.arange(n) == 1, rate * n0, 0.0))
    assert cup.penetration_node == 0                 # A is the deepest at the start
    history = [{"Mc": n0 / 1e6, "penetration_um": creep_m(0, n0) * 1e6,
                "penetration_wear_um": 0.0, "penetration_creep_um": creep_m(0, n0) * 1e6}]
    step = Step(np.zeros(len(head.depth_m)), np.where(np.arange(n) == 1, rate, 0.0), 0.1)
    p = project(pe_case, head, cup, history, step, sigma, period_s=1.0)

    assert np.all(np.diff(p.creep_mm) >= 0.0)
    assert np.all(np.diff(p.wear_mm) >= 0.0)
    assert np.allclose(p.wear_mm + p.creep_mm, p.total_mm, rtol=1e-12, atol=0.0)
    for y in (1.0, 2.0, 5.0, 10.0):
        cycles = y * year
        if cycles < n_star:
            total, creep = creep_m(0, cycles), creep_m(0, cycles)
        else:
            total = rate * cycles + creep_m(1, cycles)
            creep = creep_m(0, n_star) + creep_m(1, cycles) - creep_m(1, n_star)
        got = p.at(y)
        assert got[0] == approx_rel(total * 1e3, 1e-9)
        # the split is summed over the projection's points: the one rise during which the
        # deepest node changes is shared by the later node's increments (0.9 % of the
        # cycles per point); measured 0.10 % at 5 and 10 years
        assert got[2] == approx_rel(creep * 1e3, 2e-3)


# ---- the validation table -------------------------------------------------------------

def _res(name, wear, creep, vol_mc):
    """A couple's result whose penetration is ``wear + creep`` at 0, 0.25 and 10 years."""
    years = np.array([0.0, 0.25, 10.0])
    p = Projection(years, np.add(wear, creep), np.asarray(wear), np.asarray(creep), 0.25, 2.24e6)
    s = {"volumetric_wear_total_mm3_per_Mc": vol_mc, "mc_predicted": 0.5}
    r = CoupleResult(name, s, p, 1.0)
    r.figures = couple_figures(s, p)
    return r


def _fake_results():
    def res(name, bed, rate, vol_mc):
        half = 0.5 * np.array([0.0, bed, bed + 9.75 * rate])
        return _res(name, half, half, vol_mc)

    return {"mop-uhmwpe": res("mop-uhmwpe", 0.40, 0.12, 35.0),
            "mop-xlpe": res("mop-xlpe", 0.30, 0.05, 4.0),
            "cop-uhmwpe": res("cop-uhmwpe", 0.20, 0.02, 60.0)}


def test_validation_rows_pass_and_fail(tmp_path):
    from hipdyn.clinical import comparison_rows, markdown_table, write_tables

    rows = comparison_rows(_fake_results())
    by = {r.comparison: r for r in rows}
    bed = by["conventional PE, CoCr: bedding-in (3 months)"]
    assert bed.predicted == approx_rel(0.40, 1e-12) and bed.passed
    assert bed.band == "0.26–0.585"
    hx = by["HXLPE, CoCr: steady rate (3 months-10 years)"]
    assert hx.predicted == approx_rel(0.05, 1e-9) and not hx.passed      # band 0.0133–0.03
    assert by["HXLPE: proximal penetration rate"].passed                  # 0.05 in 0–0.06
    assert by["steady rate: conventional > HXLPE"].passed
    ratio = by["10 years: CoCr / alumina head"]
    assert ratio.predicted == approx_rel((0.40 + 9.75 * 0.12) / (0.20 + 9.75 * 0.02), 1e-9)
    assert not ratio.passed                                               # 3.97 > 3.43
    sim = [r for r in rows if r.comparison.startswith("simulator")]
    assert [r.passed for r in sim] == [True, True, False]                 # cop-uhmwpe 60 > 32
    # rows of couples that did not run are left out (MoM, CoC)
    assert not any(r.couple in ("mom-cocrmo", "coc-alumina") for r in rows)
    md = markdown_table(rows)
    assert md.splitlines()[0].startswith("| comparison | couple | predicted | measured |")
    assert len(md.splitlines()) == len(rows) + 2
    write_tables(rows, _fake_results(), tmp_path, 1.0,
                 {"years": 0.25, "hard_Mc": 0.5, "mesh_level": 3})
    import pandas as pd

    csv = pd.read_csv(tmp_path / "validation.csv")
    assert list(csv.columns) == ["comparison", "couple", "predicted", "measured", "band",
                                 "unit", "pass", "source"]
    assert set(csv["pass"]) <= {"pass", "FAIL"} and len(csv) == len(rows)
    assert "data:image/png;base64," in (tmp_path / "validation.html").read_text()


@pytest.mark.slow
def test_validate_tiny_run(tmp_path):
    """The whole command on a tiny configuration: one polyethylene and one hard couple,
    a few thousand cycles on a level-3 mesh.  Creep grows, the volumes leave it out, the
    split sums, and the table is written."""
    from hipdyn.clinical import run_couple, validate

    res = run_couple("mop-uhmwpe", tmp_path / "one", years=0.001, mesh_level=3)
    s = res.summary
    assert s["penetration_creep_um"] > 1.0
    assert s["penetration_wear_um"] + s["penetration_creep_um"] == approx_rel(
        s["penetration_um"], 1e-9)
    assert s["creep_volume_cup_mm3"] > 0.0
    assert s["penetration_mm_10yr"] > s["penetration_mm_1yr"] > s["penetration_mm_0.25yr"] > 0
    rows = validate(tmp_path / "v", couples=("mop-uhmwpe", "coc-alumina"), years=0.001,
                    hard_Mc=0.001, mesh_level=3)
    assert {r.couple for r in rows} >= {"mop-uhmwpe", "coc-alumina"}
    for name in ("validation.csv", "validation.md", "validation.html"):
        assert (tmp_path / "v" / name).is_file()


def test_checkpoint_carries_the_creep(tmp_path):
    """A resumed run continues from the crept liner (checkpoint.npz holds creep_depth_m)."""
    from hipdyn.checkpoint import RunState, checkpoint_arrays, read_checkpoint, restore_state

    head, cup = _surfaces()
    creep = np.linspace(0.0, 3e-5, len(cup.depth_m))
    cup.add_creep(creep)
    st = RunState(update=3, mc_done=0.01)
    np.savez(tmp_path / "checkpoint.npz", **checkpoint_arrays(st, head, cup, ""))
    z = read_checkpoint(tmp_path / "checkpoint.npz", len(head.depth_m), len(cup.depth_m))
    head2, cup2 = _surfaces()
    restore_state(z, head2, cup2, [])
    assert np.array_equal(cup2.creep_depth_m, creep)
    assert not np.any(head2.creep_depth_m)


# ---- the creep pits of the wide polyethylene patch (2026-12-23) -----------------------

def test_every_node_on_the_loaded_cells_creeps_and_wears(pe_case):
    """On a deep, conforming pocket the foundation patch reaches ~70° from n; every cup node
    the grid loads must take its share of the creep stress and of the wear in a solved cycle.

    The pocket is the head sphere sunk w = 0.3 mm along the cup axis, so the cup's depth is
    ``max(w cos α − c, 0)`` (α from the axis, c the radial clearance) and the pair conforms
    out to cos α = c/w.  The reference set is every node on which the solved grid's
    pressure interpolates to p > 0 (no cap at all).  With the rows' cap read as an arc
    (``cos(support/R)``, the code until 2026-12-23) 401 of these 1025 nodes, beyond ~58°,
    were dropped though their cells carried pressure: they neither crept nor wore, the
    nodes inside the cut carried their force, and in long runs the band grew into
    node-scale creep pits (docs/creep.md).
    """
    from hipdyn.mesh import cup_axis
    from hipdyn.wear.deposit import node_pressure
    from hipdyn.wear.kinematics import CycleKinematics
    from hipdyn.wear.solved import SolvedWear
    from hipdyn.wear.surface import surfaces_for

    case = pe_case.replace(wear={"mesh_level": 4})
    head, cup = surfaces_for(case)
    g = case.geometry
    n = cup_axis(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
    cup.add_creep(np.clip(0.3e-3 * (cup.directions @ n) - g.radial_clearance_m, 0.0, None))
    force = 3000.0

    # the reference: the loaded cells' nodes, from a solve on the same geometry
    grid, sol, e = SolvedWear(case, head, cup, cells=48, peak_force_N=force).solve(
        n, np.eye(3), force)
    x = grid.centres_m()
    reach = float(np.hypot(x[:, None], x[None, :])[sol.pressure_Pa > 0].max())
    # the patch is wide: its loaded cells reach beyond 60° from n
    assert math.degrees(math.asin(min(reach / g.cup_radius_m, 1.0))) > 60.0
    m = len(cup.directions)
    idx, val, cosn = np.empty(m, dtype=np.int64), np.empty(m), np.empty(m)
    cnt = node_pressure(cup.directions, np.arange(m, dtype=np.int64), np.eye(3), e,
                        grid.normal, grid.t1, grid.t2, sol.pressure_Pa, grid.dx_m,
                        grid.half_width_m, g.cup_radius_m, g.head_radius_m, False, -1.0,
                        idx, val, cosn)
    loaded = idx[:cnt]
    assert len(loaded) > 100

    # a solved cycle: the load held along the axis, the femur turning about an axis w ⟂ n,
    # so every loaded node slides (within 72° of n, none lies on w)
    rows, dt, omega = 4, 1e-3, 1.5
    t = dt * np.arange(1, rows + 1)
    w = np.cross(n, [1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    rot = np.array([np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k
                    for a in omega * t])
    kin = CycleKinematics(t, np.full(rows, dt), np.full(rows, force), np.tile(n, (rows, 1)),
                          np.tile(n * g.radial_clearance_m, (rows, 1)), np.zeros((rows, 3)),
                          rot, np.tile(omega * w, (rows, 1)))
    cw = SolvedWear(case, head, cup, cells=48, solve_every=1, peak_force_N=force).cycle(kin)
    missed_creep = int(np.count_nonzero(cw.cup_creep_stress_Pa[loaded] <= 0.0))
    missed_wear = int(np.count_nonzero(cw.cup_dh_m[loaded] <= 0.0))
    assert (missed_creep, missed_wear) == (0, 0)



# ---- surviving mutants of 2026-12-24: the projection's head wear, its period and keys; the
# liner's layer modulus and creep bound; the clinical figures and bands ----

YEAR = WALKING_CYCLES_PER_YEAR


def test_hard_couple_projection_counts_the_head_wear():
    """No creep: P = cup wear + head wear, both linear at the last rates (closed form)."""
    case = Case().replace(material={"couple": "coc-alumina"})
    head, cup = _surfaces()
    nh, nc = len(head.depth_m), len(cup.depth_m)
    cup.add_depth(np.where(np.arange(nc) == 0, 2e-6, 0.0))
    head.add_depth(np.where(np.arange(nh) == 0, 1e-6, 0.0))
    hist = [{"Mc": 0.5, "linear_wear_cup_um": 2.0, "linear_wear_head_um": 1.0}]
    step = Step(np.where(np.arange(nh) == 0, 1e-13, 0.0),
                np.where(np.arange(nc) == 0, 4e-13, 0.0), 0.1)
    p = project(case, head, cup, hist, step, None)
    assert p.at(0.5e6 / YEAR)[0] == approx_rel(3e-3, 1e-12)         # mm, history row
    n = 10 * YEAR - 0.5e6
    want = (3e-6 + 5e-13 * n) * 1e3
    total, wear, creep = p.at(10.0)
    assert total == approx_rel(want, 1e-9) and wear == approx_rel(want, 1e-9)
    assert abs(creep) <= 1e-15


def test_projected_creep_uses_the_gait_period():
    """A cycle is period_s of load time: creep(10 y) = ε(σ, N₁₀ T) t, T = 1.2 s."""
    case = Case().replace(material={"couple": "mop-uhmwpe"}, wear={"mesh_level": 3})
    head, cup = _surfaces()
    n, t, T = len(cup.depth_m), case.contact.liner_thickness_m, 1.2
    law = CREEP_LAWS["power-law"]
    sigma = np.where(np.arange(n) == 0, 5e6, 0.0)
    n0 = 0.25 * YEAR
    cup.add_creep(law.strain(case.material, sigma, n0 * T) * t)
    c0 = cup.creep_depth_m[0] * 1e6
    hist = [{"Mc": n0 / 1e6, "penetration_um": c0, "penetration_wear_um": 0.0,
             "penetration_creep_um": c0}]
    p = project(case, head, cup, hist, Step(np.zeros(len(head.depth_m)), np.zeros(n), 0.1),
                sigma, period_s=T)
    want = float(law.strain(case.material, 5e6, 10 * YEAR * T)) * t * 1e3
    assert p.at(10.0)[2] == approx_rel(want, 1e-9)
    assert p.at(10.0)[0] == approx_rel(want, 1e-9)


def test_summary_keys_name_the_parts_and_rates():
    years = np.array([0.0, 0.25, 10.0])
    wear, creep = np.array([0.0, 0.1, 1.0]), np.array([0.0, 0.3, 0.4])
    p = Projection(years, wear + creep, wear, creep, 0.25, YEAR)
    k = summary_keys(p)
    assert k["penetration_wear_mm_10yr"] == approx_rel(1.0, 1e-12)
    assert k["penetration_creep_mm_10yr"] == approx_rel(0.4, 1e-12)
    assert k["penetration_creep_mm_0.25yr"] == approx_rel(0.3, 1e-12)
    assert k["penetration_wear_rate_mm_per_year"] == approx_rel(0.9 / 9.75, 1e-12)
    assert k["penetration_creep_rate_mm_per_year"] == approx_rel(0.1 / 9.75, 1e-12)
    assert k["linear_wear_rate_um_per_year"] == approx_rel(0.9 / 9.75 * 1e3, 1e-12)


def _oedometric(m):
    e, nu = m.cup_youngs_modulus_Pa, m.cup_poisson_ratio
    return (1 - nu) * e / ((1 + nu) * (1 - 2 * nu))


def test_liner_creep_period_and_layer_modulus_closed_form(pe_case):
    """E_f = (1−ν)E/((1+ν)(1−2ν)) (independent of t); a cycle is T of load time (T=1.25 s):
    increment = ε(σ, ΔN T) t; over the bound the core gains 0.8 σ/E_f."""
    T, t, law = 1.25, pe_case.contact.liner_thickness_m, CREEP_LAWS["power-law"]
    creep = LinerCreep(pe_case, period_s=T)
    ef = _oedometric(pe_case.material)
    assert creep.layer_modulus_Pa == approx_rel(ef, 1e-12)
    cup = cup_surface(0.0141, np.array([0, 0, -1.0]), 90.0, 3)
    sigma = np.where(np.arange(len(cup.depth_m)) < 5, 6e6, 0.0)
    inc = creep.increment_m(cup, sigma, 0.01)
    want = law.strain(pe_case.material, sigma, 0.01e6 * T) * t
    assert np.allclose(inc, want, rtol=1e-12, atol=1e-12 * want.max())
    cup.add_creep(inc)
    bound = creep.interval_Mc(cup, sigma)
    strain = cup.creep_depth_m[:5] / t
    gained = law.advance(pe_case.material, strain, sigma[:5], bound * 1e6 * T) - strain
    assert np.allclose(gained, 0.8 * 6e6 / ef, rtol=1e-6, atol=0.0)


def test_creep_bound_ignores_lightly_loaded_fresh_nodes(pe_case):
    """Node 0 (8 MPa, crept 1e5 s) sets ΔN; node 1 at 2 MPa (< 0.5 × 8) with no strain
    would cut it much shorter and is left out."""
    t, law, m = pe_case.contact.liner_thickness_m, CREEP_LAWS["power-law"], pe_case.material
    creep = LinerCreep(pe_case, period_s=1.0)
    cup = cup_surface(0.0141, np.array([0, 0, -1.0]), 90.0, 3)
    sigma = np.zeros(len(cup.depth_m))
    sigma[:2] = 8e6, 2e6
    cup.add_creep(np.where(np.arange(len(sigma)) == 0, law.strain(m, 8e6, 1e5) * t, 0.0))
    e0 = cup.creep_depth_m[0] / t
    want = float(law.interval_s(m, e0, 8e6, 0.8 * 8e6 / _oedometric(m))) / 1e6
    fresh = float(law.interval_s(m, 0.0, 2e6, 0.8 * 2e6 / _oedometric(m))) / 1e6
    assert fresh < 0.5 * want                     # the test discriminates
    assert creep.interval_Mc(cup, sigma) == approx_rel(want, 1e-9)


def test_couple_figures_closed_form():
    f = _res("x", [0.0, 0.1, 0.9], [0.0, 0.3, 0.5], 2.0).figures
    assert f["bedding_in_mm"] == approx_rel(0.4, 1e-12)
    assert f["penetration_10yr_mm"] == approx_rel(1.4, 1e-12)
    assert f["steady_mm_per_year"] == approx_rel(1.0 / 9.75, 1e-12)
    assert f["linear_um_per_year"] == approx_rel(0.8 / 9.75 * 1e3, 1e-12)    # wear only
    assert f["volume_mm3_per_year"] == approx_rel(2.0 * 2.24, 1e-12)        # 2.24 Mc/yr
    assert f["volume_mm3_per_Mc"] == approx_rel(2.0, 1e-12)


def test_band_edges_and_ties():
    """A zero-wear CoC sits on its band's lower edge (inclusive); equal bedding-in is no
    'conventional > HXLPE'."""
    z = [0.0, 0.0, 0.0]
    res = {"coc-alumina": _res("coc-alumina", z, z, 0.0),
           "mop-uhmwpe": _res("mop-uhmwpe", [0, 0.1, 0.5], [0, 0.2, 0.3], 30.0),
           "mop-xlpe": _res("mop-xlpe", [0, 0.1, 0.2], [0, 0.2, 0.25], 4.0)}
    by = {r.comparison: r for r in comparison_rows(res)}
    assert by["alumina CoC: volumetric wear rate"].passed
    assert not by["bedding-in: conventional > HXLPE"].passed


def test_clinical_table_holds_the_cited_numbers():
    got = {c.label: (c.measured, c.band) for c in CLINICAL}
    assert got["conventional PE, CoCr head: penetration at 10 years"] == (0.96, None)
    assert got["conventional PE, alumina head: penetration at 10 years"] == (0.42, None)
    assert got["MoM: linear wear rate"] == (None, (1.6, 7.5))
    assert got["HXLPE: proximal penetration rate"] == (None, (0.0, 0.06))
    assert got["conventional PE, CoCr: bedding-in (3 months)"] == (0.39, None)
    assert got["HXLPE, CoCr: steady rate (3 months-10 years)"] == (0.02, None)


def test_only_polyethylene_liners_simulate_clinical_years():
    pe = {n for n in VALIDATE_COUPLES if _is_polyethylene(n)}
    assert pe == {"mop-uhmwpe", "mop-xlpe", "cop-uhmwpe", "cop-xlpe"}
