"""Contact laws against closed forms and independent computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn.contact.law_kernels import normal_force
from hipdyn.contact.laws import (
    DAMPING,
    FRICTION_LAWS,
    FrictionLaw,
    HertzContact,
    damping_from_case,
)
from hipdyn.contact.proximity import CupProximity
from hipdyn.integrate import solve
from hipdyn.params import Case
from hipdyn.wear.surface import cup_surface


def _check_case(clearance_um: float) -> Case:
    return Case().replace(
        geometry={"radial_clearance_um": clearance_um},
        material={"head_youngs_modulus_GPa": 380, "cup_youngs_modulus_GPa": 380,
                  "head_poisson_ratio": 0.22, "cup_poisson_ratio": 0.22})


@pytest.mark.parametrize(("clearance_um", "a_mm", "p0_mpa", "delta_um"),
                         [(40, 3.81, 98.6, 2.96), (50, 3.54, 114, 3.18)])
def test_hertz_check_values(clearance_um, a_mm, p0_mpa, delta_um):
    """Hertz check values, founding geometry (F = 3000 N, E = 380 GPa, ν = 0.22, 28 mm head)."""
    h = HertzContact.from_case(_check_case(clearance_um))
    f = 3000.0
    assert h.contact_radius(f) * 1e3 == pytest.approx(a_mm, rel=5e-3, abs=0)
    assert h.peak_pressure(f) * 1e-6 == pytest.approx(p0_mpa, rel=5e-3, abs=0)
    assert h.penetration(f) * 1e6 == pytest.approx(delta_um, rel=5e-3, abs=0)


def test_hertz_identities():
    h = HertzContact.from_case(Case())
    f = np.array([10.0, 300.0, 3000.0])
    delta = h.penetration(f)
    assert np.allclose(h.force(delta), f, rtol=1e-12, atol=0)
    assert np.allclose(delta, h.contact_radius(f) ** 2 / h.effective_radius_m, rtol=1e-12, atol=0)
    # the Hertz ellipsoid integrates to the load
    rho = np.linspace(0, h.contact_radius(3000.0), 20001)
    total = np.trapezoid(h.pressure(3000.0, rho) * 2 * np.pi * rho, rho)
    assert total == pytest.approx(3000.0, rel=1e-4, abs=0)
    assert h.force(-1e-6) == 0.0


def _rebound_ratio(chi: float, v0: float = 0.05, k: float = 5.45e11, m: float = 0.45) -> float:
    """Effective restitution of one normal impact, integrated with hipdyn's stepper."""

    def rhs(t, y, ctx, out):
        out[0] = y[1]
        out[1] = -normal_force(k, chi, y[0], y[1], v0) / m

    res = solve(rhs, (0.0, 2e-4), [0.0, v0], atol=[1e-13, 1e-8], rtol=1e-10)
    assert res["y"][0] < 0, "the body left the contact"
    return -res["y"][1] / v0


@pytest.mark.slow
@pytest.mark.parametrize(("law", "restitution", "tolerance"),
                         [("lankarani-nikravesh", 0.9, 0.02), ("lankarani-nikravesh", 0.95, 0.01),
                          ("hunt-crossley", 0.9, 0.02), ("flores", 0.9, 0.01),
                          ("flores", 0.7, 0.03)])
def test_damping_reproduces_restitution(law, restitution, tolerance):
    chi = DAMPING[law](restitution).chi()
    assert _rebound_ratio(chi) == pytest.approx(restitution, rel=tolerance, abs=0)


def test_undamped_impact_is_elastic():
    assert _rebound_ratio(0.0) == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize(("law", "chi"), [("lankarani-nikravesh", 3 * (1 - 0.81) / 4),
                                          ("flores", 8 * 0.1 / (5 * 0.9)),
                                          ("hunt-crossley", 3 * 0.1 / 2), ("none", 0.0)])
def test_damping_factor_and_force(law, chi):
    case = Case().replace(contact={"damping": law, "restitution_coefficient": 0.9})
    damping = damping_from_case(case)
    assert damping.chi() == pytest.approx(chi, rel=1e-12, abs=0)
    k, d, v = 5e11, 2e-6, 0.01
    assert damping.force(k, d, 0.002, v) == pytest.approx(k * d**1.5 * (1 + chi * 0.2),
                                                          rel=1e-6, abs=0)
    assert damping.force(k, -1e-9, 0.002, v) == 0.0
    if chi > 0:
        assert damping.force(k, d, -1e3, v) == 0.0, "clipped: the contact never pulls"


def _friction(law: str) -> FrictionLaw:
    return FrictionLaw.from_case(Case().replace(friction={"law": law}))


@pytest.mark.parametrize("law", sorted(FRICTION_LAWS))
def test_friction_contract(law):
    f = _friction(law)
    v = np.array([0.0, 1e-6, 1e-4, 1e-3, 1e-2, 0.05, 1.0])
    mu = f.coefficient(v)
    assert mu[0] == 0.0, "no force without slip (regularised)"
    assert np.all(mu >= 0) and np.all(mu <= f.mu_s + 1e-15)
    if law == "none":
        assert np.all(mu == 0)
    else:
        assert mu[-1] == pytest.approx(f.mu_k, rel=1e-6, abs=0), "kinetic coefficient at high speed"


def test_stribeck_closed_form_and_negative_slope():
    f = _friction("stribeck")
    v = f.v_s
    expected = (f.mu_k + (f.mu_s - f.mu_k) * math.exp(-1.0)) * math.tanh(v / f.v_eps)
    assert f.coefficient(v) == pytest.approx(expected, rel=1e-12, abs=0)
    speeds = np.linspace(3 * f.v_eps, 3 * f.v_s, 50)
    assert np.all(np.diff(f.coefficient(speeds)) < 0), "velocity weakening"
    assert f.coefficient(10 * f.v_eps) == pytest.approx(
        f.mu_k + (f.mu_s - f.mu_k) * math.exp(-((10 * f.v_eps / f.v_s) ** 2)), rel=1e-6, abs=0)


def test_ambrosio_and_threlfall_closed_forms():
    a = _friction("ambrosio")
    assert a.coefficient(a.v0) == 0.0
    assert a.coefficient(0.5 * (a.v0 + a.v1)) == pytest.approx(0.5 * a.mu_k, rel=1e-6, abs=0)
    assert a.coefficient(a.v1) == pytest.approx(a.mu_k, rel=1e-6, abs=0)
    t = _friction("threlfall")
    assert t.coefficient(t.v_threlfall) == pytest.approx(t.mu_k * (1 - math.exp(-3)),
                                                         rel=1e-6, abs=0)


@pytest.fixture(scope="module")
def proximity():
    case = Case()
    g = case.geometry
    cup = cup_surface(g.cup_radius_m, np.array([0.0, 1.0, 0.0]), 80.0, level=5)
    return CupProximity(cup, g.head_radius_m), case


def test_coal_penetration_matches_analytic_depth(proximity):
    """coal on the faceted cup = analytic sphere-in-cup depth, within the chord sag."""
    prox, case = proximity
    c = case.geometry.radial_clearance_m
    sag = prox.max_sag()
    rng = np.random.default_rng(7)
    for _ in range(12):
        n = rng.normal(size=3)
        n[1] = abs(n[1]) + 1.5  # inside the cap
        n /= np.linalg.norm(n)
        for delta in (1e-6, 5e-6, 20e-6):
            depth, normal = prox.penetration((c + delta) * n)
            assert delta <= depth <= delta + sag + 1e-12
            assert np.degrees(np.arccos(abs(normal @ n))) < 20.0


def test_coal_gap_when_separated(proximity):
    prox, case = proximity
    c = case.geometry.radial_clearance_m
    n = np.array([0.0, 1.0, 0.0])
    for gap in (5e-6, 20e-6):
        measured = prox.gap((c - gap) * n)
        # a facet plane lies inside the sphere by at most the sag
        assert gap - prox.max_sag() - 1e-12 <= measured <= gap + 1e-12
    assert prox.penetration((c - 5e-6) * n)[0] == 0.0


def test_coal_bvh_refitted_on_wear_equals_a_fresh_build():
    """A worn cup's BVH is refitted in place (WornSurface.bvh): coal then finds the depth a
    freshly built BVH of the same worn mesh gives, and the wear's own depth there."""
    case = Case()
    g = case.geometry
    cup = cup_surface(g.cup_radius_m, np.array([0.0, 1.0, 0.0]), 80.0, level=5)
    prox = CupProximity(cup, g.head_radius_m)
    e = (g.radial_clearance_m + 4e-6) * np.array([0.0, 1.0, 0.0])
    first = cup.bvh()
    unworn = prox.penetration(e)[0]
    depth = np.zeros(len(cup.depth_m))
    depth[cup.directions[:, 1] > 0.9] = 3e-6           # a 3 µm plateau under the head
    cup.depth_m = depth
    refitted = prox.penetration(e)[0]
    assert cup.bvh() is first                           # the same model, refitted
    cup._bvh_box = None                                 # forget it: build afresh
    cup._cache = {}
    fresh = prox.penetration(e)[0]
    assert cup.bvh() is not first
    assert refitted == fresh
    assert refitted == pytest.approx(unworn - 3e-6, abs=0.2e-6)


def test_a_copied_surface_keeps_its_own_bvh_when_the_original_wears():
    """A copy of a surface (sharing the original's cache until it changes) keeps the
    geometry of its own depths when the original wears and refits its BVH; a pickled
    surface leaves the coal model out and rebuilds it."""
    import copy
    import pickle

    case = Case()
    g = case.geometry
    cup = cup_surface(g.cup_radius_m, np.array([0.0, 1.0, 0.0]), 80.0, level=5)
    e = (g.radial_clearance_m + 4e-6) * np.array([0.0, 1.0, 0.0])
    prox = CupProximity(cup, g.head_radius_m)
    unworn = prox.penetration(e)[0]
    twin = copy.copy(cup)
    depth = np.zeros(len(cup.depth_m))
    depth[cup.directions[:, 1] > 0.9] = 3e-6
    cup.depth_m = depth
    assert prox.penetration(e)[0] == pytest.approx(unworn - 3e-6, abs=0.2e-6)
    assert CupProximity(twin, g.head_radius_m).penetration(e)[0] == unworn
    back = pickle.loads(pickle.dumps(cup))
    assert not hasattr(back, "_bvh_box") and "bvh" not in back._cache
    assert CupProximity(back, g.head_radius_m).penetration(e)[0] == prox.penetration(e)[0]


@pytest.mark.parametrize("law", sorted(FRICTION_LAWS))
def test_contact_kernel_applies_the_case_laws_by_name(law, iso_gait):
    """The compiled contact reads each law's numbers from the parameter record by name."""
    from hipdyn.contact.kernel import contact
    from hipdyn.simulate import Simulation

    case = Case().replace(friction={"law": law})
    sim = Simulation(case, iso_gait, compile_now=False)
    s = sim.scratch
    s.rotation[:] = np.eye(3)
    s.omega_rad_per_s[:] = [0.0, 0.0, 2.0]
    delta = 1e-6
    y = np.array([0.0, case.geometry.radial_clearance_m + delta, 0.0, 0.0, 0.0, 0.0])
    contact(0.0, y, sim.params, sim.depths, sim.memory, s, None, None)
    state = s.state[0]
    hertz = HertzContact.from_case(case)
    assert state["normal_force_N"] == pytest.approx(float(hertz.force(delta)), rel=1e-12, abs=0)
    slip = state["slip_speed_m_per_s"]
    assert slip == pytest.approx(2.0 * case.geometry.head_radius_m, rel=1e-12, abs=0)
    mu = float(_friction(law).coefficient(slip))
    if law == "lubricated":  # µ(λ) also reads the load: entraining speed ωR/2 = slip/2 here
        mu = float(_friction(law).coefficient_at(slip, 0.5 * slip, state["normal_force_N"]))
    assert state["friction_coefficient"] == pytest.approx(mu, rel=1e-12, abs=0)
    assert np.linalg.norm(s.friction_force_N) == pytest.approx(mu * state["normal_force_N"],
                                                               rel=1e-12, abs=0)
