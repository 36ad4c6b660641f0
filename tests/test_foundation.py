"""Elastic-foundation contact: closed form, equilibrium, and wear with a soft liner."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from hipdyn.contact.kernel import foundation_force
from hipdyn.gait import GaitCycle
from hipdyn.mesh import cup_axis
from hipdyn.params import Case
from hipdyn.results import load_results
from hipdyn.runner import run_case
from hipdyn.simulate import Simulation, foundation_modulus, timeseries_frame

FOUNDATION = {"model": "elastic-foundation"}


def closed_form_force(reach: float, case: Case) -> float:
    """|F| of a rigid sphere at centre offset ``reach`` in a spherical liner (unworn).

    Integrating p = K (|e| cos θ − c) over the cap cos θ > c/|e| of the cup sphere:
    F = 2π R² K [|e| (1 − x0³)/3 − c (1 − x0²)/2], x0 = c/|e|.
    """
    c, r = case.geometry.radial_clearance_m, case.geometry.cup_radius_m
    x0 = c / reach
    k = foundation_modulus(case)
    return 2 * np.pi * r**2 * k * (reach * (1 - x0**3) / 3 - c * (1 - x0**2) / 2)


def test_foundation_modulus_closed_form():
    case = Case().replace(contact=FOUNDATION, material={"couple": "mop-uhmwpe"})
    e, nu, t = 1.0e9, 0.4, 0.006
    assert foundation_modulus(case) == pytest.approx((1 - nu) * e / ((1 + nu) * (1 - 2 * nu) * t),
                                                     rel=1e-6, abs=0)


@pytest.mark.slow
@pytest.mark.parametrize("delta_um", [2.0, 10.0, 40.0])
def test_foundation_force_matches_the_closed_form(delta_um, iso_gait):
    case = Case().replace(contact=FOUNDATION)
    sim = Simulation(case, iso_gait)
    g = case.geometry
    axis = cup_axis(g.cup_inclination_deg, g.cup_anteversion_deg)
    reach = g.radial_clearance_m + delta_um * 1e-6
    e = reach * axis
    out = np.zeros(3)
    ov_max = foundation_force(e[0], e[1], e[2], reach, g.radial_clearance_m, sim.foundation, 0.0,
                              out)
    assert ov_max == pytest.approx(delta_um * 1e-6, rel=2e-3, abs=0)
    assert np.linalg.norm(out) == pytest.approx(closed_form_force(reach, case), rel=0.01, abs=0)
    assert np.degrees(np.arccos(out @ axis / np.linalg.norm(out))) < 0.5, "resultant along e"


@pytest.mark.slow
def test_constant_load_settles_at_the_foundation_equilibrium():
    force = 2000.0
    case = Case().replace(contact=FOUNDATION, friction={"law": "none"},
                          body={"gravity_m_per_s2": [0, 0, 0]}, gait={"period_s": 0.2})
    t = np.linspace(0, 0.2, 8, endpoint=False)
    gait = GaitCycle(t, np.zeros((8, 3)), np.tile([0.0, -force, 0.0], (8, 1)), 0.2, "pelvis")
    sim = Simulation(case, gait)
    last = timeseries_frame(sim.run_cycle().rows).iloc[-1]
    reach = np.linalg.norm(last[[f"head_centre_{a}_um" for a in "xyz"]].to_numpy(float)) * 1e-6
    c = case.geometry.radial_clearance_m
    expected = brentq(lambda r: closed_form_force(r, case) - force, c * (1 + 1e-9), 2 * c)
    assert (reach - c) == pytest.approx(expected - c, rel=0.01, abs=0)
    assert last.contact_force_N == pytest.approx(force, rel=2e-3, abs=0)


@pytest.mark.slow
def test_polyethylene_liner_with_the_foundation(tmp_path, iso_gait):
    """MoP on the elastic foundation: runs, obeys Archard's V = k ∫F ds, no Hertz caveat."""
    # a 30° simulator cup keeps the wide polyethylene patch clear of the rim
    case = Case().replace(material={"couple": "mop-uhmwpe"}, contact=FOUNDATION,
                          friction={"law": "none"}, geometry={"cup_inclination_deg": 30.0},
                          wear={"mesh_level": 5, "horizon_Mc": 0.25, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})
    s = run_case(case, iso_gait, tmp_path / "mop")
    assert not any("Hertz theory" in w for w in s["warnings"])
    ts = load_results(tmp_path / "mop").timeseries
    work = (ts.contact_force_N * ts.slip_speed_mm_s * 1e-3).sum() * 1e-3
    k = case.material.cup_wear_factor_m2_per_N
    # The patch spans ~55°: its nodes away from the centre lie nearer the rotation axes
    # and slide slower than the centre, so the node sum falls a little below k ∫F v_c dt.
    ratio = s["volumetric_wear_cup_mm3_per_Mc"] / (k * work * 1e15)
    assert 0.85 < ratio < 1.0
    # the CoCr head wears by its own, ~1000× smaller factor
    k_head = case.material.head_wear_factor_m2_per_N
    assert s["volumetric_wear_head_mm3_per_Mc"] / s["volumetric_wear_cup_mm3_per_Mc"] == \
        pytest.approx(k_head / k, rel=0.1, abs=0)
    assert 3.0 < s["peak_contact_pressure_MPa"] < 40.0, "polyethylene-range pressure"
    assert s["peak_contact_force_N"] == pytest.approx(3000.0, rel=0.03, abs=0)


def test_quasistatic_rejects_the_foundation():
    from hipdyn.errors import CaseError

    with pytest.raises(CaseError, match="quasistatic"):
        Case().replace(contact=FOUNDATION, run={"mode": "quasistatic"})
