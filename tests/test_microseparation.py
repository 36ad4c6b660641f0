"""Microseparation (issue 13, items 3, 4, 9): the swing-phase spring, rim contact, relocation.

The spring law and its window against their closed forms; the largest separation
against the rim geometry of hipdyn.contact.rim; an integrated ISO cycle with
0.5 mm separation (rim contact through swing, relocation at heel strike, the
separation held by the stop, the relocation's momentum balance, the wear on
the head stripe); the centred run without edge loading; bad input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hipdyn import layout
from hipdyn.cli import main
from hipdyn.contact.rim import ON_EDGE, CupRim, rim_contact
from hipdyn.contact.rim_standin import band_semi_axes_m, elliptic_hertz_stiffness, rim_law
from hipdyn.microseparation import Microseparation, max_separation_m
from hipdyn.microseparation_spring import lateral_spring, spring_force, window_weight
from hipdyn.params import Case, case_from_dict
from hipdyn.simulate import Simulation
from hipdyn.wear.surface import surfaces_for

COL = {name: i for i, name in enumerate(layout.TIMESERIES_COLUMNS)}
SET_M = 0.5e-3


# ---- the spring law (static) -----------------------------------------------------------

def test_window_weight_closed_form():
    start, length, ramp = 0.62, 0.48, 0.03        # 0.62 -> 0.10, wrapping past 1
    assert window_weight(0.3, start, length, ramp) == 0.0
    assert window_weight(0.61, start, length, ramp) == 0.0
    assert window_weight(0.80, start, length, ramp) == 1.0
    assert window_weight(0.02, start, length, ramp) == 1.0       # after the wrap
    assert window_weight(0.11, start, length, ramp) == 0.0
    # smoothstep 3s² − 2s³ on both ramps: 1/2 at mid-ramp, 0.104 at s = 0.2
    assert window_weight(0.635, start, length, ramp) == pytest.approx(0.5, abs=1e-12)
    assert window_weight(0.094, start, length, ramp) == pytest.approx(0.104, abs=1e-9)
    # periodic in the cycle
    assert window_weight(1.80, start, length, ramp) == window_weight(0.80, start, length, ramp)


def test_spring_force_closed_form_and_continuity():
    d, k, m, k_stop, c_stop = 0.5e-3, 1e5, 4e-3, 1e8, 1e4
    for s in (-50e-6, 0.0, 0.2e-3, d):
        assert spring_force(s, 0.0, 1.0, d, k, m, k_stop, c_stop) == pytest.approx(
            k * (m - s), rel=1e-12, abs=0)
    # half the window weight halves the spring; the stop's restoring force is not weighted
    assert spring_force(0.2e-3, 0.0, 0.5, d, k, m, k_stop, c_stop) == pytest.approx(
        0.5 * k * (m - 0.2e-3), rel=1e-12, abs=0)
    # continuous at the stop, and beyond it the stop pulls back: k(m−d) − k_stop x
    at = k * (m - d)
    assert spring_force(d + 1e-12, 0.0, 1.0, d, k, m, k_stop, c_stop) == pytest.approx(
        at, rel=1e-6, abs=0)
    x = 10e-6
    assert spring_force(d + x, 0.0, 1.0, d, k, m, k_stop, c_stop) == pytest.approx(
        at - k_stop * x, rel=1e-12, abs=0)
    # the stop's damping is faded in over the first µm (continuous), full beyond it
    assert spring_force(d + x, 0.01, 1.0, d, k, m, k_stop, c_stop) == pytest.approx(
        at - k_stop * x - c_stop * 0.01, rel=1e-12, abs=0)
    # outside the window only the stop acts
    assert lateral_spring(0.3, 0.2e-3, 0.0, 1.0, 0.62, 0.48, 0.03, d, k, m, k_stop,
                          c_stop) == 0.0
    assert lateral_spring(0.3, d + x, 0.0, 1.0, 0.62, 0.48, 0.03, d, k, m, k_stop,
                          c_stop) == pytest.approx(-k_stop * x, rel=1e-12, abs=0)


def test_rim_standin_is_hertz_for_a_sphere():
    """The Hamrock–Brewe form used by the stand-in reduces to Hertz's 4/3 E* √R."""
    k, ellipticity = elliptic_hertz_stiffness(2e11, 0.01, 0.01)
    assert k == pytest.approx(4 / 3 * 2e11 * math.sqrt(0.01), rel=1e-12, abs=0)
    assert ellipticity == pytest.approx(1.0, abs=1e-12)
    law = rim_law(Case())
    # the band is long along the rim (conformal) and thin across (the 1 mm edge)
    across, along = band_semi_axes_m(Case(), 500.0)
    assert law.exponent == 1.5 and along / across > 100
    assert float(law.force(1e-6)) == pytest.approx(law.stiffness_N_per_m_pow * 1e-9,
                                                   rel=1e-12, abs=0)


def test_max_separation_from_the_rim_geometry():
    """At the limit the head rests on the edge (δ = 0, ON_EDGE) and the edge's normal
    no longer opposes the lateral push (n ⟂ z): checked with hipdyn.contact.rim."""
    g = Case().geometry
    limit = max_separation_m(g)
    assert 1e-3 < limit < g.head_radius_m
    rim = CupRim.of(g)
    a = rim.axis
    w = np.array([0.0, 0.0, 1.0]) - a[2] * a
    w /= np.linalg.norm(w)
    # walk the head centre outwards in the meridional plane of z, on the edge (δ = 0)
    best = None
    for gamma in np.linspace(0.0, rim.half_angle_rad, 20001):
        beta = rim.half_angle_rad - gamma
        m = -math.sin(beta) * w - math.cos(beta) * a
        e = rim.tube_height_m * a + rim.tube_radius_m * w + (g.head_radius_m
                                                             + rim.edge_radius_m) * m
        status, delta, _, _, nz, *_ = rim_contact(*e, g.head_radius_m, *rim.as_tuple())
        assert status == ON_EDGE and abs(delta) < 1e-9
        if nz <= 0.0:       # n (towards the contact) has lost its lateral component
            best = float(np.linalg.norm(e)) - g.radial_clearance_m
            break
    assert best == pytest.approx(limit, rel=1e-3, abs=0)
    # a steeper cup holds less
    steep = Case().replace(geometry={"cup_inclination_deg": 65.0}).geometry
    assert max_separation_m(steep) < limit


# ---- integrated cycles -----------------------------------------------------------------

@pytest.fixture(scope="module")
def separated(iso_gait):
    """Second cycle of 0.5 mm microseparation, frictionless, fine output, wear collected."""
    case = Case().replace(microseparation={"displacement_mm": 0.5},
                          friction={"law": "none"},
                          integrator={"output_interval_s": 1e-4},
                          wear={"pressure": "hertz", "mesh_level": 5})
    head, cup = surfaces_for(case)
    sim = Simulation(case, iso_gait, head, cup, accumulate_wear=True)
    sim.run_cycle()
    return sim, sim.run_cycle()


@pytest.fixture(scope="module")
def centred(iso_gait):
    case = Case().replace(friction={"law": "none"}, wear={"pressure": "hertz",
                                                          "mesh_level": 5})
    head, cup = surfaces_for(case)
    sim = Simulation(case, iso_gait, head, cup, accumulate_wear=True)
    sim.run_cycle()
    return sim, sim.run_cycle()


def _phase(rows):
    return rows[:, COL["time_s"]] % 1.0


def test_rim_contact_in_swing_and_relocation_at_heel_strike(separated):
    _, r = separated
    rows, ph = r.rows, _phase(r.rows)
    rim = rows[:, COL["rim_contact"]]
    sep = rows[:, COL["separation_mm"]]
    swing = (ph > 0.70) & (ph < 0.95)
    assert rim[swing].min() == 1.0, "the head rides the rim through swing"
    assert sep[swing].min() > 0.45, "separated by about the set value in swing"
    assert rows[swing, COL["rim_force_N"]].min() > 0.0
    # relocation: back on the bearing sphere under the heel-strike load
    # (frictionless, the relocated head rattles at the edge of the bearing for a few ms:
    # separation < 10 µm after 5 %, no rim contact after 6 %)
    stance = (ph > 0.06) & (ph < 0.55)
    assert rim[stance].max() == 0.0
    assert sep[(ph > 0.05) & (ph < 0.55)].max() < 1e-2
    assert rim[(ph > 0.0) & (ph < 0.02)].min() == 1.0, "on the rim at heel strike"
    assert sep[(ph > 0.0) & (ph < 0.02)].min() > 0.45
    assert r.stats["rim_contact_events"] >= 1
    assert r.stats["peak_rim_force_N"] > 300.0


def test_separation_held_by_the_set_value(separated):
    _, r = separated
    # the stop's static compression is k (m − d)/k_stop = 3.5 µm; the arrival overshoot a
    # few µm more (critically damped stop)
    assert SET_M * 0.95 < r.stats["max_separation_m"] < SET_M * 1.03
    assert r.rows[:, COL["separation_mm"]].max() < SET_M * 1.03 * 1e3


def test_centred_run_has_no_edge_loading(centred):
    _, r = centred
    assert r.stats["rim_contact_time_s"] == 0.0
    assert r.stats["peak_rim_force_N"] == 0.0
    assert r.stats["max_separation_m"] == 0.0
    assert r.rows[:, COL["rim_contact"]].max() == 0.0
    assert r.rows[:, COL["spring_force_N"]].max() == 0.0


def test_relocation_impulse_matches_the_momentum_change(iso_gait):
    """Over the relocation, m Δv equals the impulse of every force on the head, with the
    contact force −F_N n and the tangential damping rebuilt from the recorded state (n from
    rim_contact or e/|e|), sampled every 10 µs (the impacts last ~0.1 ms)."""
    case = Case().replace(microseparation={"displacement_mm": 0.5}, friction={"law": "none"},
                          integrator={"output_interval_s": 1e-5})
    sim = Simulation(case, iso_gait)
    sim.run_cycle()
    r = sim.run_cycle(0.05)
    rows, ph = r.rows, _phase(r.rows)
    p = sim.params[0]
    rim_args = CupRim.of(sim.case.geometry).as_tuple()
    rh = sim.case.geometry.head_radius_m
    sel = np.nonzero((ph > 0.025) & (ph < 0.045))[0]
    assert rows[sel, COL["rim_contact"]].max() == 1 and rows[sel, COL["rim_contact"]].min() == 0
    t = rows[sel, COL["time_s"]]
    e = rows[sel][:, [COL[f"head_centre_{a}_um"] for a in "xyz"]] * 1e-6
    v = rows[sel][:, [COL[f"head_velocity_{a}_mm_s"] for a in "xyz"]] * 1e-3
    force = np.zeros((sel.size, 3))
    mass = p["mass_kg"]
    zeta_t = case.contact.tangential_damping_ratio
    for j, i in enumerate(sel):
        _, _, nx, ny, nz, *_ = rim_contact(*e[j], rh, *rim_args)
        n = np.array([nx, ny, nz])
        fn = rows[i, COL["contact_force_N"]]
        force[j] = -fn * n
        # the tangential damping of the head centre's motion along the wall (contact.
        # tangential_damping_ratio), c_t = 2 ζ_t √(m F_N / |e|), on its tangential velocity
        if fn > 0.0:
            c_t = 2.0 * zeta_t * np.sqrt(mass * fn / np.linalg.norm(e[j]))
            force[j] -= c_t * (v[j] - (v[j] @ n) * n)
        force[j] -= rows[i, [COL["load_x_N"], COL["load_y_N"], COL["load_z_N"]]]
        force[j, 2] += rows[i, COL["spring_force_N"]]
    force += mass * np.array([p["gravity_x_m_per_s2"], p["gravity_y_m_per_s2"],
                              p["gravity_z_m_per_s2"]])
    impulse = np.trapezoid(force, t, axis=0)
    dp = mass * (v[-1] - v[0])
    contact_impulse = np.trapezoid(rows[sel, COL["contact_force_N"]], t)
    # the omitted centre-of-mass inertia term and the sampling stay within 2 % of the
    # contact impulse
    assert np.linalg.norm(impulse - dp) < 0.02 * contact_impulse
    assert np.linalg.norm(dp) < 0.05 * contact_impulse  # the relocation ends at rest


def test_wear_lands_on_the_head_stripe(separated, centred):
    """Archard depth collected on the rim lands at Rᵀn on the head, away from the
    centred run's track: the head's worn nodes spread over a wider band."""
    sim, r = separated
    _, r0 = centred
    head = sim.wear_nodes.head.directions
    rows = r.rows
    on_rim = rows[:, COL["rim_contact"]] == 1
    stripe = rows[on_rim][:, [COL[f"contact_dir_head_{a}"] for a in "xyz"]]
    worn = r.head_dh_m > 0
    # every rim contact direction on the head has worn nodes close by (within 2°)
    near = head[worn] @ stripe[::50].T
    assert np.all(near.max(axis=0) > math.cos(math.radians(2.0)))
    # and the centred run does not wear there
    worn0 = r0.head_dh_m > 0
    near0 = head[worn0] @ stripe[::50].T
    assert np.mean(near0.max(axis=0) > math.cos(math.radians(2.0))) < 0.5
    # the cup wears at the rim: nodes near the bearing edge (polar angle > θ_b − 3°)
    cup = sim.wear_nodes.cup.directions
    axis = CupRim.of(sim.case.geometry).axis
    polar = np.degrees(np.arccos(np.clip(cup @ axis, -1, 1)))
    edge = polar > sim.case.geometry.cup_half_angle_deg - 3.0
    assert r.cup_dh_m[edge].sum() > 0.0
    assert r0.cup_dh_m[edge].sum() == 0.0


def test_viewer_draws_the_separation_at_true_scale():
    from hipdyn.viz.scene import displayed_offset

    c, scale = 50e-6, 20.0
    inside = np.array([0.0, 30e-6, 0.0])
    assert np.allclose(displayed_offset(inside, c, scale), inside * scale, rtol=1e-12, atol=0)
    out = np.array([0.0, 0.0, 0.55e-3])             # 0.5 mm beyond the clearance
    drawn = displayed_offset(out, c, scale)
    assert np.linalg.norm(drawn) == pytest.approx(c * scale + 0.5e-3, rel=1e-12, abs=0)
    assert drawn[2] > 0 and abs(drawn[0]) + abs(drawn[1]) == 0.0
    edge = np.array([0.0, c, 0.0])                  # continuous at the clearance
    assert np.allclose(displayed_offset(edge * (1 + 1e-9), c, scale), edge * scale,
                       rtol=1e-6, atol=0)


# ---- bad input -------------------------------------------------------------------------

BAD = [
    ("separation beyond the rim", "[microseparation]\ndisplacement_mm = 30\n",
     "microseparation.displacement_m"),
    ("negative separation", "[microseparation]\ndisplacement_mm = -0.5\n",
     "microseparation.displacement_m"),
    ("negative stiffness", "[microseparation]\ndisplacement_mm = 0.5\n"
                           "spring_stiffness_N_per_mm = -100\n",
     "microseparation.spring_stiffness_N_per_m"),
    ("phase window past 1", "[microseparation]\ndisplacement_mm = 0.5\nphase_end = 1.2\n",
     "microseparation.phase_end"),
    ("phase window below 0", "[microseparation]\nphase_start = -0.1\n",
     "microseparation.phase_start"),
    ("mismatch below the separation", "[microseparation]\ndisplacement_mm = 1\n"
                                      "spring_mismatch_mm = 0.5\n",
     "microseparation.spring_mismatch_m"),
]


@pytest.mark.parametrize(("label", "toml", "fragment"), BAD, ids=[b[0] for b in BAD])
def test_bad_microseparation_case(label, toml, fragment, tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(toml)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2, label
    assert err.startswith("hipdyn: error: ") and err.count("\n") == 0, err
    assert fragment in err, err
    assert not (tmp_path / "out").exists()


def test_cli_flag_beyond_the_rim(tmp_path, capsys):
    code = main(["run", "--microseparation", "25", "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0
    assert "microseparation.displacement_m" in err and "passes over the rim" in err


def test_case_section_units_and_round_trip():
    case = case_from_dict({"microseparation": {"displacement_mm": 0.5,
                                               "spring_stiffness_N_per_mm": 100}})
    ms = case.microseparation
    assert ms == Microseparation(displacement_m=5e-4, spring_stiffness_N_per_m=1e5)
    import tomllib

    again = case_from_dict(tomllib.loads(case.to_toml()))
    assert again.microseparation == ms


@pytest.mark.slow
def test_run_writes_the_keys_and_case_toml_reproduces_the_flag(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text('[wear]\npressure = "hertz"\nmesh_level = 5\n')
    out = tmp_path / "run"
    code = main(["run", str(path), "--microseparation", "0.5", "--mc", "0.1", "--out", str(out),
                 "--quiet"])
    assert code == 0, capsys.readouterr().err
    import json
    import tomllib

    summary = json.loads((out / "summary.json").read_text())
    assert 0.3 < summary["edge_loading_time_fraction"] < 0.5
    assert 0.45 < summary["max_separation_mm"] < 0.52
    assert summary["rim_contact_peak_force_N"] > 300.0
    assert "rim_peak_pressure_MPa" not in summary, "no rim solver on the Hertz-patch path"
    again = case_from_dict(tomllib.loads((out / "case.toml").read_text()))
    assert again.microseparation.displacement_m == pytest.approx(5e-4, rel=1e-12, abs=0)


def test_edge_loading_summary_closed_form():
    from hipdyn.microseparation import edge_loading_summary

    stats = [{"simulated_time_s": 1.0, "rim_contact_time_s": 0.25, "max_separation_m": 4e-4,
              "peak_rim_force_N": 900.0, "rim_contact_events": 2},
             {"simulated_time_s": 1.0, "rim_contact_time_s": 0.35, "max_separation_m": 5e-4,
              "peak_rim_force_N": 700.0, "rim_contact_events": 1}]
    out = edge_loading_summary(stats, [{"rim_peak_pressure_MPa": 3000.0},
                                       {"rim_peak_pressure_MPa": 4500.0}, {}])
    assert out["rim_contact_time_fraction"] == pytest.approx(0.3, rel=1e-12, abs=0)
    assert out["max_separation_mm"] == pytest.approx(0.5, rel=1e-12, abs=0)
    assert out["rim_contact_peak_force_N"] == 900.0
    assert out["rim_contact_events_last_cycle"] == 1
    assert out["rim_peak_pressure_MPa"] == 4500.0
    assert "rim_peak_pressure_MPa" not in edge_loading_summary(stats, [])


def _elastic_force(sim, e):
    """The kernel's normal force at rest (no damping) for head centre e."""
    from hipdyn.contact.kernel import contact

    s = sim.scratch
    s.rotation[:] = np.eye(3)
    s.omega_rad_per_s[:] = 0.0
    y = np.concatenate([e, np.zeros(3)])
    contact(0.0, y, sim.params, sim.depths, sim.memory, s, sim.foundation, None)
    return float(s.state[0]["normal_force_N"]), int(s.state[0]["rim_status"])


def _meridian(case):
    """The case's rim, its axis a and a unit w ⟂ a: the meridional plane (a, w) of a cut
    through the edge."""
    rim = CupRim.of(case.geometry)
    w = np.cross(rim.axis, [1.0, 0.0, 0.0])
    return rim, rim.axis, w / np.linalg.norm(w)


def test_force_is_continuous_from_the_sphere_to_the_edge(iso_gait):
    """Across the bearing cone the sphere's law has passed to the edge's: no jump in F.

    Without the blend the conformal Hertz force (K_h δ^1.5) meets the edge's K_r δ^m at
    the cone, a factor ~4 for the founding couple; inside the band the force lies
    between the two laws, and at its start it is the sphere's exactly.
    """
    from hipdyn.contact.laws import HertzContact
    from hipdyn.contact.rim_solver import rim_law
    from hipdyn.simulate import rim_blend_width_rad

    case = Case().replace(friction={"law": "none"})
    sim = Simulation(case, iso_gait, compile_now=False)
    rim, a, w = _meridian(case)
    delta = 2e-6
    radius = case.geometry.radial_clearance_m + delta

    def at(theta):
        return radius * (math.cos(theta) * a + math.sin(theta) * w)

    theta_b = rim.half_angle_rad
    inside, s_in = _elastic_force(sim, at(theta_b - 1e-7))
    outside, s_out = _elastic_force(sim, at(theta_b + 1e-7))
    assert (s_in, s_out) == (0, ON_EDGE)
    assert inside == pytest.approx(outside, rel=1e-4, abs=0)
    law = rim_law(case)
    assert outside == pytest.approx(law.force(delta), rel=1e-4, abs=0)
    hertz = float(HertzContact.from_case(case).force(delta))
    assert hertz > 2.0 * outside        # the jump the blend removes
    width = rim_blend_width_rad(case)
    start, _ = _elastic_force(sim, at(theta_b - width - 1e-6))
    assert start == pytest.approx(hertz, rel=1e-9, abs=0)
    middle, _ = _elastic_force(sim, at(theta_b - 0.5 * width))
    assert middle == pytest.approx(0.5 * (hertz + law.force(delta)), rel=1e-3, abs=0)


@pytest.mark.parametrize("with_table", [False, True])
def test_the_edge_angle_law_meets_the_blend_at_the_cone(iso_gait, with_table):
    """With microseparation the edge reads its law at the contact's edge angle, the blend
    band inside the cone the law at the tangent point on the geometric approach: the force
    is continuous across the cone without and with a worn-gap table (whose approach, here
    1 µm more than the geometric one, the blend's edge part must not read).  Read in the
    blend band, the riding law gave 343 -> 857 N at the cone, the table's approach
    647 -> 352 N."""
    from test_worn_table import _hertz_table

    from hipdyn.contact.laws import HertzContact
    from hipdyn.dynamics import head_rhs
    from hipdyn.layout import N_COLUMNS
    from hipdyn.wear.calibrated import worn_table

    case = Case().replace(friction={"law": "none"}, microseparation={"displacement_m": 5e-4})
    rim, a, w = _meridian(case)
    c = case.geometry.radial_clearance_m
    theta_b = rim.half_angle_rad
    u_b = math.cos(theta_b) * a + math.sin(theta_b) * w
    table = None
    if with_table:
        k = HertzContact.from_case(case).stiffness
        table = worn_table(_hertz_table([u_b, u_b], k, c - 1e-6))
    sim = Simulation(case, iso_gait, table=table, compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    ctx = sim.context(np.zeros((1, N_COLUMNS)))

    def force(theta, delta):
        e = (c + delta) * (math.cos(theta) * a + math.sin(theta) * w)
        head_rhs(0.3, np.concatenate([e, np.zeros(3)]), ctx, np.zeros(6))
        st = sim.scratch.state[0]
        return float(st["normal_force_N"]), int(st["rim_status"])

    for delta in (0.5e-6, 2e-6, 5e-6):
        inside, s_in = force(theta_b - 1e-7, delta)
        outside, s_out = force(theta_b + 1e-7, delta)
        assert (s_in, s_out) == (0, ON_EDGE)
        assert inside > 0.0
        assert inside == pytest.approx(outside, rel=1e-3, abs=0), delta


def test_the_blend_bands_damping_reads_the_blended_laws_own_stiffness(iso_gait):
    """Inside the blend band the viscous damping's linearised stiffness is dF/dδ of the
    blended law, ``((1 − b) 1.5 F_s + b m F_r)/δ`` (at a fixed blend: the band is a cone, a
    radial motion stays in it), not 1.5 F/δ, which misses the rim law's exponent
    (1.58 at the tangent point of the edge-angle law)."""
    from hipdyn.dynamics import head_rhs
    from hipdyn.layout import N_COLUMNS
    from hipdyn.simulate import rim_blend_width_rad

    case = Case().replace(friction={"law": "none"}, microseparation={"displacement_m": 5e-4})
    sim = Simulation(case, iso_gait, compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    ctx = sim.context(np.zeros((1, N_COLUMNS)))
    rim, a, w = _meridian(case)
    theta = rim.half_angle_rad - 0.5 * rim_blend_width_rad(case)
    u = math.cos(theta) * a + math.sin(theta) * w
    c = case.geometry.radial_clearance_m

    def fn(delta, rate=0.0):
        head_rhs(0.3, np.concatenate([(c + delta) * u, rate * u]), ctx, np.zeros(6))
        return float(sim.scratch.state[0]["normal_force_N"])

    delta, h, rate = 2e-6, 1e-10, 1e-3
    f0 = fn(delta)
    slope = (fn(delta + h) - fn(delta - h)) / (2 * h)
    zn, chi = sim.params[0]["normal_damping_scale_sqrt_kg"], sim.params[0]["damping_chi"]
    assert zn > 0.0
    k_lin = ((fn(delta, rate) - f0 * (1.0 + chi * rate)) / (zn * rate)) ** 2
    assert k_lin == pytest.approx(slope, rel=2e-4, abs=0)
    assert abs(slope / (1.5 * f0 / delta) - 1.0) > 5e-3     # the case tells the two apart


@pytest.mark.slow
def test_foundation_nodes_carry_the_edge_rise():
    """The elastic foundation's cup node clearances hold the edge's rise above the sphere."""
    from hipdyn.contact.laws import ElasticFoundationModel

    case = case_from_dict({"material": {"couple": "mop-uhmwpe"}})
    head, cup = surfaces_for(case)
    data = ElasticFoundationModel.kernel_data(case, head, cup, case.wear.cell_level)
    rise = data.cup_depth_m
    assert np.allclose(rise, cup.node_radii_m - cup.radius_m, rtol=0, atol=1e-15)
    on_edge = cup.node_radii_m > cup.radius_m + 1e-12
    assert on_edge.any() and np.all(rise[~on_edge] == 0.0)
    assert rise.max() > 0.5 * case.geometry.rim_edge_radius_m * (1 - math.cos(math.radians(
        90.0 - case.geometry.cup_half_angle_deg)))


@pytest.mark.slow
def test_steep_polyethylene_cup_runs_its_cycle_with_edge_loading(tmp_path):
    """A 65° MoP cup puts the patch over the rim: the cycle completes and reports it.

    (Before the sphere-to-edge blend and the foundation's edge rise the integrator's step
    budget ran out at 52 % of the cycle.)
    """
    from hipdyn.gait import iso14242_1
    from hipdyn.runner import run_case

    case = case_from_dict({"material": {"couple": "mop-uhmwpe"},
                           "geometry": {"cup_inclination_deg": 65.0},
                           "wear": {"enabled": False}})
    summary = run_case(case, iso14242_1(), tmp_path / "steep")
    assert summary["rim_margin_min_deg"] < -10.0
    assert summary["edge_loading_time_fraction"] > 0.05
    assert summary["peak_contact_force_N"] < 1.2 * 3000.0
    assert any("crosses the cup rim" in w for w in summary["warnings"])


@pytest.mark.slow
def test_worn_rerun_with_microseparation_starts_where_the_head_rides_the_rim(tmp_path):
    """A re-run of the dynamics on the worn geometry with microseparation: the head begins
    the cycle on the rim (the relocation is still to come), off the worn-gap table's path.
    Started on the load line at the table's reach, the founding 0.5-mm case's re-run was
    thrown 108 µm out within 0.5 ms and failed (its wear then solved along the unworn
    kinematics for the rest of the run); started where the last trusted cycle had the
    head at that phase, it runs, within the peak-force guard."""
    import pandas as pd

    from hipdyn.gait import iso14242_1
    from hipdyn.runner import run_case

    case = case_from_dict({"microseparation": {"displacement_m": 0.5e-3},
                           "wear": {"mesh_level": 4, "horizon_Mc": 0.4,
                                    "update_interval_Mc": 0.2, "dynamics_interval_Mc": 0.2,
                                    "adaptive_interval": False}})
    summary = run_case(case, iso14242_1(), tmp_path / "ms")
    history = pd.read_csv(tmp_path / "ms" / "wear_history.csv")
    assert not [w for w in summary["warnings"] if "broken dynamics" in w]
    assert history["dynamics_rerun"].sum() >= 2, "the case must re-run on a worn geometry"
    assert summary["peak_contact_force_N"] < 1.05 * 3000.0


def test_resolved_stripe_of_a_run(tmp_path):
    """End to end (hipdyn.stripe): a short solved run with 0.5 mm microseparation carries
    each surface's stripe moments with the weight of its rim volume (within 5 %: the band
    cells' and the nodes' quadratures of the same work) and their mean where the nodes' rim
    wear lies (within 0.1 mm on the head, whose cells placed in the wrong frame land 5.6 mm
    off; within half a node spacing on the cup, whose few rim nodes at mesh level 4, 1 mm
    apart, put the nodes' mean 0.33 mm from the band's);
    the summary reports the resolved figures, L W D = the rim volume on both surfaces."""
    from hipdyn.gait import iso14242_1
    from hipdyn.runner import CaseRunner
    from hipdyn.wear.stability import node_spacing_m
    from hipdyn.wear.stripe_band import add_moments, moment_band, projected

    case = case_from_dict({"microseparation": {"displacement_m": 0.5e-3},
                           "wear": {"mesh_level": 4, "horizon_Mc": 0.2,
                                    "update_interval_Mc": 0.1, "adaptive_interval": False}})
    runner = CaseRunner(case, iso14242_1(), tmp_path / "ms")
    summary = runner.run()
    for surf in (runner.head, runner.cup):
        name = surf.name
        assert surf.stripe_frame is not None and summary[f"stripe_{name}_resolved"] is True
        volume = surf.rim_volume_m3
        assert surf.stripe_moments[0] == pytest.approx(volume, rel=0.05, abs=0)
        nodes = np.zeros(6)
        add_moments(nodes, projected(surf.stripe_frame, surf.directions, surf.radius_m),
                    surf.rim_depth_m * surf.areas_m2)
        _, _, mean, _ = moment_band(surf.stripe_moments)
        _, _, node_mean, _ = moment_band(nodes)
        reach = 0.1e-3 if name == "head" else 0.5 * node_spacing_m(surf)
        assert np.linalg.norm(mean - node_mean) < reach, name
        lwd = (summary[f"stripe_{name}_length_mm"] * summary[f"stripe_{name}_width_mm"]
               * summary[f"stripe_{name}_depth_um"] * 1e-12)
        assert lwd == pytest.approx(volume, rel=1e-9, abs=0)
        assert summary[f"stripe_{name}_length_mm"] > 2.0
