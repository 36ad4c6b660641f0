"""The rim force law along the edge: the kernel's ``K(γ) δ^m(γ)`` against the band solver
at the contact's own edge angle, from the edge's tangent point to beyond the riding angle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.contact.kernel import contact
from hipdyn.contact.rim_law import (
    EDGE_ANGLE_FRACTIONS,
    edge_law_table,
    riding_edge_angle,
    rim_law_at,
    write_edge_law,
)
from hipdyn.contact.rim_solver import head_on_edge, meridian_of, rim_solver
from hipdyn.layout import new_params
from hipdyn.params import Case
from hipdyn.simulate import Simulation


@pytest.fixture(scope="module")
def case():
    return Case().replace(microseparation={"displacement_mm": 0.5}, friction={"law": "none"})


def _kernel_force(sim, e):
    """The compiled contact's normal force [N] at head centre e at rest (no damping)."""
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    sim.scratch.rotation[:] = np.eye(3)
    contact(0.0, np.concatenate([e, np.zeros(3)]), sim.params, sim.depths, sim.memory,
            sim.scratch, sim.foundation, None)
    return float(sim.scratch.state[0]["normal_force_N"]), int(sim.scratch.state[0]["rim_status"])


def test_the_kernel_follows_the_band_solver_along_the_edge(case, iso_gait):
    """At edge angles from 5 % of the riding angle (the head 1.6 µm past the tangent point)
    to 1.5× it, and between the fitted angles, the kernel's edge force at the band
    solver's loaded head centre is the solver's load within 4 %.  The one law fitted where
    the head rides (the kernel's until 2026-12-25) gives 1.9× too little force at the
    smallest of these angles (2.4× at 2 µm approach at the tangent point itself)."""
    sim = Simulation(case, iso_gait, compile_now=False)
    solver = rim_solver(case)
    rim = solver.rim
    w = meridian_of(rim, np.zeros(3))
    ride = riding_edge_angle(rim, solver.head_radius, case.geometry.radial_clearance_m
                             + case.microseparation.displacement_m)
    worst_constant = 0.0
    for fraction in (0.05, 0.13, 0.3, 0.65, 1.0, 1.5):
        gamma = fraction * ride
        touching = head_on_edge(rim, solver.head_radius, gamma, w)
        for load in (300.0, 1500.0):
            res = solver.solve(touching, load)
            delta = res.solution.approach_m
            # pressed along the contact normal (head centre towards the edge's tube centre)
            beta = rim.half_angle_rad - gamma
            n = math.sin(beta) * w + math.cos(beta) * rim.axis
            e = res.touching_centre_m + delta * n
            force, status = _kernel_force(sim, e)
            assert status == 1, (fraction, load)
            assert force == pytest.approx(load, rel=0.04, abs=0), (fraction, load)
            points = int(sim.params["rim_law_points"][0])
            sim.params["rim_law_points"] = 0
            worst_constant = max(worst_constant, load / _kernel_force(sim, e)[0])
            sim.params["rim_law_points"] = points
    assert worst_constant > 1.8, worst_constant


def test_the_law_is_log_linear_between_its_points_and_held_beyond():
    p = new_params()
    gammas = np.array([1e-4, 1e-3, 1e-2])
    from hipdyn.contact.rim import RimLaw

    laws = [RimLaw(8e11, 1.6), RimLaw(3e11, 1.55), RimLaw(1e11, 1.5)]
    write_edge_law(p, gammas, laws)
    rec = p[0]
    for g, law in zip(gammas, laws, strict=True):
        k, m = rim_law_at(rec, g)
        assert k == pytest.approx(law.stiffness_N_per_m_pow, rel=1e-12, abs=0)
        assert m == pytest.approx(law.exponent, rel=1e-12, abs=0)
    # half-way in log γ between the second and third points
    k, m = rim_law_at(rec, math.sqrt(1e-3 * 1e-2))
    assert k == pytest.approx(math.sqrt(3e11 * 1e11), rel=1e-12, abs=0)
    assert m == pytest.approx(1.525, rel=1e-12, abs=0)
    assert rim_law_at(rec, 1e-6) == pytest.approx((8e11, 1.6), rel=1e-12, abs=0)
    assert rim_law_at(rec, -0.1) == pytest.approx((8e11, 1.6), rel=1e-12, abs=0)
    assert rim_law_at(rec, 1.0) == pytest.approx((1e11, 1.5), rel=1e-12, abs=0)
    p["rim_law_points"] = 0
    p["rim_stiffness_N_per_m_pow"], p["rim_exponent"] = 2e11, 1.45
    assert rim_law_at(p[0], 1e-3) == pytest.approx((2e11, 1.45), rel=1e-12, abs=0)


def test_the_table_spans_the_tangent_point_to_beyond_the_riding_angle(case):
    """Eight log-spaced angles, 1 % to 2× the riding angle, stiffest at the tangent point."""
    gammas, laws = edge_law_table(case, 0.55e-3)
    ride = riding_edge_angle(rim_solver(case).rim, case.geometry.head_radius_m, 0.55e-3)
    np.testing.assert_allclose(gammas, ride * np.array(EDGE_ANGLE_FRACTIONS), rtol=1e-12)
    k = np.array([law.stiffness_N_per_m_pow for law in laws])
    assert np.all(np.diff(k[1:]) < 0.0) and k[0] > 5.0 * k[-1]
    with pytest.raises(ValueError, match="inside the clearance"):
        edge_law_table(case, 0.5 * case.geometry.radial_clearance_m)
