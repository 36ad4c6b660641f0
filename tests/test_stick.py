"""The elastic stick (hipdyn.contact.stick): zero-slip friction as the contact's compliance.

Checked against closed forms: Mindlin's tangential stiffness ``8 G* a`` of two elastic
spheres, the liner's ``G/t`` per area, Coulomb's cap ``µ F_N``; and the anchors'
bookkeeping: a new spring carries the force the regularised law had, a dragged one keeps
the force it had, so the force never jumps at an accepted step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.contact.kernel import contact
from hipdyn.contact.laws import (
    STICK_LAWS,
    ElasticFoundationModel,
    ElasticStick,
    HertzContact,
    HertzModel,
    RegularisedStick,
    stick_from_case,
)
from hipdyn.contact.stick import spring_extension, update_anchors
from hipdyn.lubrication import (
    composite_roughness_m,
    effective_modulus_Pa,
    equivalent_radius_m,
    min_film_thickness_m,
)
from hipdyn.params import Case
from hipdyn.simulate import Simulation


def _mindlin_stiffness(case, force_N):
    """``8 G* a`` [N/m] with Johnson's ``1/G* = (2−ν₁)/G₁ + (2−ν₂)/G₂`` (Contact Mechanics §7.2)."""
    m = case.material
    g1 = m.head_youngs_modulus_Pa / (2 * (1 + m.head_poisson_ratio))
    g2 = m.cup_youngs_modulus_Pa / (2 * (1 + m.cup_poisson_ratio))
    g_star = 1.0 / ((2 - m.head_poisson_ratio) / g1 + (2 - m.cup_poisson_ratio) / g2)
    return 8.0 * g_star * float(HertzContact.from_case(case).contact_radius(force_N))


@pytest.mark.parametrize("couple", ["coc-alumina", "mom-cocrmo", "mop-xlpe"])
def test_hertz_ratio_is_mindlins(couple):
    case = Case().replace(material={"couple": couple})
    m = case.material
    kappa = HertzModel.tangential_stiffness_ratio(case)
    if m.head_poisson_ratio == m.cup_poisson_ratio and \
            m.head_youngs_modulus_Pa == m.cup_youngs_modulus_Pa:
        nu = m.head_poisson_ratio
        assert kappa == pytest.approx(2 * (1 - nu) / (2 - nu), rel=1e-12, abs=0)
    # k_t = κ k_n with Hertz's k_n = 2 a E*: Mindlin's 8 G* a
    f = 2000.0
    hertz = HertzContact.from_case(case)
    k_n = 2 * float(hertz.contact_radius(f)) * hertz.effective_modulus_Pa
    assert kappa * k_n == pytest.approx(_mindlin_stiffness(case, f), rel=1e-12, abs=0)


def test_foundation_ratio_is_shear_over_confined_modulus():
    case = Case().replace(material={"couple": "mop-xlpe"}, contact={"model": "elastic-foundation"})
    m, t = case.material, case.contact.liner_thickness_m
    shear_per_area = m.cup_youngs_modulus_Pa / (2 * (1 + m.cup_poisson_ratio)) / t
    kappa = ElasticFoundationModel.tangential_stiffness_ratio(case)
    assert kappa * ElasticFoundationModel.modulus(case) == pytest.approx(shear_per_area,
                                                                        rel=1e-12, abs=0)
    # ν = 0.4: 1/6, the confined liner far stiffer in compression than in shear
    assert kappa == pytest.approx(1 / 6, rel=1e-12, abs=0)


def test_stick_law_choice():
    assert STICK_LAWS["elastic"] is ElasticStick and Case().friction.stick == "elastic"
    assert isinstance(stick_from_case(Case()), ElasticStick)
    assert isinstance(stick_from_case(Case().replace(friction={"stick": "regularised"})),
                      RegularisedStick)
    # the laws that vanish at zero slip by their published forms keep them
    for law in ("ambrosio", "threlfall", "none"):
        assert isinstance(stick_from_case(Case().replace(friction={"law": law})),
                          RegularisedStick)
    scaled = stick_from_case(Case().replace(friction={"stick_stiffness_scale": 2.5}))
    assert scaled.ratio == pytest.approx(2.5 * stick_from_case(Case()).ratio, rel=1e-12, abs=0)


# ---- the kernel -------------------------------------------------------------------------

DELTA = 1.5e-6


@pytest.fixture()
def stuck(iso_gait):
    """The default pair pressed DELTA into the cup along +y, at rest (no slip), tangential
    damping off (it would add to the spring's force), femur at the identity."""
    case = Case().replace(contact={"tangential_damping_ratio": 0.0})
    sim = Simulation(case, iso_gait, compile_now=False)
    s = sim.scratch
    s.rotation[:] = np.eye(3)
    s.omega_rad_per_s[:] = 0.0
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    n = np.array([0.0, 1.0, 0.0])
    y = np.r_[n * (case.geometry.radial_clearance_m + DELTA), 0.0, 0.0, 0.0]
    return case, sim, y, n


def _anchor(sim, case, y, n, z):
    """Anchors whose spring extension is z (femur at the identity)."""
    q = case.geometry.head_radius_m * n
    mem = sim.memory
    mem["anchored"] = True
    mem["anchor_head_x_m"], mem["anchor_head_y_m"], mem["anchor_head_z_m"] = q
    mem["anchor_cup_x_m"], mem["anchor_cup_y_m"], mem["anchor_cup_z_m"] = y[:3] + q - z


def _contact(sim, y):
    contact(0.3, y, sim.params, sim.depths, sim.memory, sim.scratch, None, None)
    return sim.scratch.friction_force_N.copy(), sim.scratch.state[0]


def test_stuck_spring_is_mindlins(stuck):
    """Below the cap the force is −k_t z_T, k_t = 8 G* a at the present elastic force;
    z's normal part is no extension."""
    case, sim, y, n = stuck
    z = np.array([3e-9, 0.0, -4e-9])
    _anchor(sim, case, y, n, z + 7e-9 * n)
    force, st = _contact(sim, y)
    f_elastic = float(HertzContact.from_case(case).force(DELTA))
    k_t = _mindlin_stiffness(case, f_elastic)
    assert st["tangential_stiffness_N_per_m"] == pytest.approx(k_t, rel=1e-9, abs=0)
    np.testing.assert_allclose(force, -k_t * z, rtol=1e-9, atol=0)
    assert np.linalg.norm(force) < st["friction_limit_N"]
    assert st["friction_coefficient"] == pytest.approx(
        np.linalg.norm(force) / st["normal_force_N"], rel=1e-12, abs=0)


def test_a_spring_beyond_the_cap_carries_coulombs_force(stuck):
    """At rest µ is the static coefficient: |F_T| = µ_s F_N along −z_T."""
    case, sim, y, n = stuck
    z = np.array([2e-6, 0.0, 1e-6])
    _anchor(sim, case, y, n, z)
    force, st = _contact(sim, y)
    mu_s = case.friction.static_coefficient
    assert np.linalg.norm(force) == pytest.approx(mu_s * st["normal_force_N"], rel=1e-12, abs=0)
    np.testing.assert_allclose(force / np.linalg.norm(force), -z / np.linalg.norm(z),
                               rtol=0, atol=1e-12)


def test_anchors_open_and_drag_without_a_jump(stuck):
    """A new spring carries the regularised law's force; a spring dragged past its reach
    keeps the capped force, at the length µ F_N/k_t; a spring within reach is left."""
    case, sim, y, n = stuck
    y = y.copy()
    y[3:] = [4e-4, 0.0, 2e-4]  # sliding slowly (below v_ε: the regularised law's slope)
    rh = case.geometry.head_radius_m
    regularised, st = _contact(sim, y)
    assert not sim.memory["anchored"][0]
    assert 0.0 < np.linalg.norm(regularised) < st["friction_limit_N"]
    update_anchors(y, rh, sim.memory, sim.scratch)
    assert sim.memory["anchored"][0]
    opened, st = _contact(sim, y)
    np.testing.assert_allclose(opened, regularised, rtol=1e-9, atol=0)
    # the head slides on: the spring stretches past its reach, and the cap holds the force
    y[:3] += np.array([1e-6, 0.0, 0.5e-6])
    capped, st = _contact(sim, y)
    assert np.linalg.norm(capped) == pytest.approx(st["friction_limit_N"], rel=1e-12, abs=0)
    update_anchors(y, rh, sim.memory, sim.scratch)
    dragged, st = _contact(sim, y)
    np.testing.assert_allclose(dragged, capped, rtol=1e-9, atol=0)
    z = np.array(spring_extension(*y[:3], sim.scratch.rotation, sim.memory[0],
                                  *sim.scratch.normal))
    assert np.linalg.norm(z) == pytest.approx(
        st["friction_limit_N"] / st["tangential_stiffness_N_per_m"], rel=1e-9, abs=0)
    # a step back within reach: the anchors hold
    before = {k: float(sim.memory[k][0]) for k in ("anchor_cup_x_m", "anchor_cup_z_m")}
    y[:3] -= 0.3 * z
    _contact(sim, y)
    update_anchors(y, rh, sim.memory, sim.scratch)
    assert {k: float(sim.memory[k][0]) for k in before} == before
    # out of contact the spring is dropped
    y[:3] = n * (case.geometry.radial_clearance_m - 1e-6)
    _contact(sim, y)
    update_anchors(y, rh, sim.memory, sim.scratch)
    assert not sim.memory["anchored"][0]


def test_elastic_and_regularised_stick_slide_alike(iso_gait):
    """Over the default unworn cycle the head slides nearly everywhere: both stick laws give
    the same sliding distance and peak force, and the elastic one no more steps."""
    out = {}
    for stick in ("elastic", "regularised"):
        case = Case().replace(friction={"stick": stick}, wear={"enabled": False})
        sim = Simulation(case, iso_gait)
        sim.run_cycle()
        r = sim.run_cycle()
        out[stick] = r
    e, r = out["elastic"], out["regularised"]
    assert e.stats["sliding_distance_m"] == pytest.approx(r.stats["sliding_distance_m"],
                                                          rel=2e-3, abs=0)
    assert e.stats["peak_contact_force_N"] == pytest.approx(r.stats["peak_contact_force_N"],
                                                            rel=5e-3, abs=0)
    assert e.counters["rhs_evaluations"] <= 1.05 * r.counters["rhs_evaluations"]
    assert math.isfinite(e.stats["peak_friction_force_N"])


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

# reuses DELTA, _anchor and _contact of tests/test_stick.py


@pytest.mark.parametrize("omega", [0.0, 1.64])  # at rest (λ = 0); spinning: mixed film
def test_lubricated_cap_is_the_unregularised_film_coefficient(iso_gait, omega):
    """The elastic stick caps its spring at the *sliding* µ(λ) F_N of the lubricated law,
    not at the regularised µ tanh(v/v_ε), which vanishes with the slip: a stuck contact
    (slip 0, the head centre's velocity cancelling the spin) holds µ(λ(u, F_N)) F_N."""
    case = Case().replace(friction={"law": "lubricated"},
                          contact={"tangential_damping_ratio": 0.0})
    assert isinstance(stick_from_case(case), ElasticStick)
    sim = Simulation(case, iso_gait, compile_now=False)
    s = sim.scratch
    s.rotation[:] = np.eye(3)
    s.omega_rad_per_s[:] = [0.0, 0.0, omega]
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    n = np.array([0.0, 1.0, 0.0])
    rh = case.geometry.head_radius_m
    spin = np.cross(s.omega_rad_per_s, rh * n)      # contact-point speed of the spin
    y = np.r_[n * (case.geometry.radial_clearance_m + DELTA), -spin]   # slip 0
    z = np.array([2e-6, 0.0, 1e-6])                 # far beyond the cap
    _anchor(sim, case, y, n, z)
    force, st = _contact(sim, y)
    fn = float(st["normal_force_N"])
    assert float(st["slip_speed_m_per_s"]) == pytest.approx(0.0, abs=1e-15)
    # closed form of the film law: λ = h_min/σ (Hamrock–Dowson), C¹ step from λ_b to λ_f
    u = 0.5 * rh * abs(omega)
    lub, f = case.lubrication, case.friction
    lam = 0.0
    if u > 0:
        lam = float(min_film_thickness_m(fn, u, lub.viscosity_Pa_s, equivalent_radius_m(case),
                                         effective_modulus_Pa(case))
                    / composite_roughness_m(case))
    x = min(max((lam - lub.boundary_lambda) / (lub.full_film_lambda - lub.boundary_lambda),
                0.0), 1.0)
    mu = f.boundary_coefficient + (f.full_film_coefficient - f.boundary_coefficient) * (
        3 * x**2 - 2 * x**3)
    if omega > 0:
        assert f.full_film_coefficient < mu < f.boundary_coefficient, "mixed film covered"
    assert float(st["friction_limit_N"]) == pytest.approx(mu * fn, rel=1e-9, abs=0)
    assert np.linalg.norm(force) == pytest.approx(mu * fn, rel=1e-9, abs=0)
