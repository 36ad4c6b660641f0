"""Viscous damping, λ-driven friction and wear, vibration metrics, contact-point sliding."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hipdyn.cli import main
from hipdyn.contact.law_kernels import viscous_damping_coefficient
from hipdyn.contact.laws import (
    DAMPING,
    FrictionLaw,
    HertzContact,
    Lubricated,
    damping_from_case,
)
from hipdyn.dynamics import head_rhs
from hipdyn.errors import CaseError
from hipdyn.gait import iso14242_1
from hipdyn.layout import N_COLUMNS
from hipdyn.lubrication import (
    composite_roughness_m,
    effective_modulus_Pa,
    equivalent_radius_m,
    min_film_thickness_m,
)
from hipdyn.params import Case, case_from_dict
from hipdyn.simulate import Simulation, timeseries_frame
from hipdyn.tribology import (
    contact_point_sliding,
    lambda_wear_multiplier,
    smoothstep,
    tribology_summary,
    wear_multiplier,
)
from hipdyn.vibration import CUTOFF_HZ, vibration_spectrum, vibration_summary

# ---- viscous damping ------------------------------------------------------------------


def test_viscous_force_closed_form():
    law = damping_from_case(Case())
    assert law.name == "viscous" and DAMPING["viscous"] is type(law), "the default law"
    k, m, d, v = 5e11, 0.45, 2e-6, 0.01
    zeta = Case().contact.damping_ratio
    expected = k * d**1.5 + 2 * zeta * math.sqrt(m * 1.5 * k * math.sqrt(d)) * v
    assert law.force(k, d, v, mass_kg=m) == pytest.approx(expected, rel=1e-12, abs=0)
    assert law.force(k, -1e-9, v, mass_kg=m) == 0.0
    assert law.force(k, d, -1e3, mass_kg=m) == 0.0, "clipped: the contact never pulls"


def test_viscous_ringdown_has_the_stated_damping_ratio():
    """A preloaded mass on the Hertz contact rings down with ζ (logarithmic decrement)."""
    from scipy.integrate import solve_ivp

    zeta, k, m, f0 = 0.1, 5.45e11, 0.45, 3000.0
    law = DAMPING["viscous"](0.9, 0.0, zeta)
    d0 = (f0 / k) ** (2 / 3)
    omega = math.sqrt(1.5 * k * math.sqrt(d0) / m)

    def rhs(t, y):
        return [y[1], (f0 - float(law.force(k, y[0], y[1], mass_kg=m))) / m]

    period = 2 * math.pi / omega
    t = np.linspace(0, 3.2 * period, 6401)
    sol = solve_ivp(rhs, (0, t[-1]), [1.01 * d0, 0.0], t_eval=t, rtol=1e-10, atol=1e-16,
                    method="DOP853")
    x = sol.y[0] - d0
    peaks = [x[i] for i in range(1, len(x) - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1]]
    ratio = peaks[1] / peaks[0]
    expected = math.exp(-2 * math.pi * zeta / math.sqrt(1 - zeta**2))
    assert ratio == pytest.approx(expected, rel=0.02, abs=0)


def _kernel_state(case: Case, e_dir, depth_m: float, velocity):
    """Call the compiled RHS once at a chosen state; return the simulation and the rhs."""
    sim = Simulation(case, iso14242_1())
    rows = np.zeros((1, N_COLUMNS))
    ctx = sim.context(rows)
    n = np.asarray(e_dir, float) / np.linalg.norm(e_dir)
    y = np.concatenate([n * (case.geometry.radial_clearance_m + depth_m), velocity])
    out = np.zeros(6)
    head_rhs(0.3, y, ctx, out)
    return sim, y, n


def test_kernel_viscous_normal_and_tangential_damping():
    case = Case().replace(friction={"law": "none"})
    v = np.array([2e-3, -1e-3, 5e-4])
    sim, y, n = _kernel_state(case, [0.3, 0.9, 0.2], 2e-6, v)  # inside the bearing arc
    st = sim.scratch.state
    m = float(sim.params["mass_kg"][0])
    k = HertzContact.from_case(case).stiffness
    c = case.contact
    d, ddot = 2e-6, float(v @ n)
    fn = k * d**1.5 + 2 * c.damping_ratio * math.sqrt(m * 1.5 * k * math.sqrt(d)) * ddot
    assert float(st["normal_force_N"][0]) == pytest.approx(fn, rel=1e-9, abs=0)
    e_norm = float(np.linalg.norm(y[:3]))
    c_t = 2 * c.tangential_damping_ratio * math.sqrt(m * fn / e_norm)
    expected = -c_t * (v - ddot * n)
    np.testing.assert_allclose(sim.scratch.friction_force_N, expected, rtol=1e-9, atol=0)


# ---- λ-driven friction ----------------------------------------------------------------


def _mu_closed_form(case: Case, u, w):
    lam = min_film_thickness_m(w, u, case.lubrication.viscosity_Pa_s, equivalent_radius_m(case),
                               effective_modulus_Pa(case)) / composite_roughness_m(case)
    lub, f = case.lubrication, case.friction
    x = np.clip((lam - lub.boundary_lambda) / (lub.full_film_lambda - lub.boundary_lambda), 0, 1)
    return f.boundary_coefficient + (f.full_film_coefficient - f.boundary_coefficient) * (
        3 * x**2 - 2 * x**3), lam


def test_kernel_film_constants_are_the_lubrication_modules():
    from hipdyn import lubrication
    from hipdyn.contact import law_codes as laws

    assert (laws.FILM_COEFFICIENT, laws.FILM_SPEED_EXPONENT, laws.FILM_LOAD_EXPONENT) == (
        lubrication.HD_COEFFICIENT, lubrication.HD_SPEED_EXPONENT, lubrication.HD_LOAD_EXPONENT)


def test_lubricated_friction_follows_the_film():
    case = Case().replace(friction={"law": "lubricated"})
    law = FrictionLaw.from_case(case)
    assert isinstance(law, Lubricated)
    u = np.array([1e-3, 0.0115, 0.0115, 0.05, 0.2])
    w = np.array([3000.0, 3000.0, 300.0, 300.0, 100.0])
    expected, lam = _mu_closed_form(case, u, w)
    assert lam.min() < 1 < lam[1] < 3 < lam.max(), "boundary, mixed and full film covered"
    got = law.coefficient_at(1.0, u, w)  # tanh(1000) = 1
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=0)
    assert got[0] == pytest.approx(0.1, rel=1e-12, abs=0)
    assert got[-1] == pytest.approx(0.01, rel=1e-12, abs=0)


def test_kernel_uses_the_lubricated_coefficient():
    case = Case().replace(friction={"law": "lubricated"},
                          contact={"tangential_damping_ratio": 0.0})
    sim, _, n = _kernel_state(case, [0.2, 1.0, 0.1], 3e-6, np.zeros(3))  # inside the arc
    st = sim.scratch.state
    om = sim.scratch.omega_rad_per_s
    u = 0.5 * case.geometry.head_radius_m * np.linalg.norm(np.cross(om, n))
    expected, _ = _mu_closed_form(case, np.array([u]), np.array([float(st["normal_force_N"][0])]))
    mu = expected[0] * math.tanh(float(st["slip_speed_m_per_s"][0])
                                 / case.friction.regularisation_velocity_m_per_s)
    assert float(st["friction_coefficient"][0]) == pytest.approx(mu, rel=1e-9, abs=0)
    assert np.linalg.norm(sim.scratch.friction_force_N) == pytest.approx(
        mu * float(st["normal_force_N"][0]), rel=1e-9, abs=0)


# ---- λ wear multiplier ----------------------------------------------------------------


def test_wear_multiplier_closed_form():
    m = wear_multiplier([0.5, 1.0, 2.0, 3.0, 4.0, np.nan], 1.0, 3.0, 0.2)
    np.testing.assert_allclose(m, [1.0, 1.0, 0.6, 0.2, 0.2, 1.0], rtol=1e-12, atol=0)
    frame = pd.DataFrame({"contact_force_N": [1000.0, 3000.0, 0.0],
                          "slip_speed_mm_s": [10.0, 10.0, 10.0],
                          "lambda_ratio": [0.5, 4.0, np.nan]})
    case = Case().replace(wear={"lambda_factor": "regime", "full_film_wear_multiplier": 0.2})
    # weights 1:3 on m = 1 and 0.2
    assert lambda_wear_multiplier(frame, case) == pytest.approx((1 + 3 * 0.2) / 4, rel=1e-12, abs=0)


# ---- vibration metrics ----------------------------------------------------------------


def test_vibration_metric_on_a_synthetic_signal():
    dt, n = 1e-4, 10_000  # one second
    t = np.arange(n) * dt
    slow = np.column_stack([20 * np.sin(2 * np.pi * t), 5 * np.cos(2 * np.pi * 3 * t),
                            np.zeros(n)])
    amp, f = 0.7, 1200.0
    fast = np.column_stack([np.zeros(n), amp * np.sin(2 * np.pi * f * t),
                            0.3 * amp * np.sin(2 * np.pi * 700 * t)])
    out = vibration_spectrum(t, slow + fast, cutoff_hz=300.0)
    rms = math.sqrt(amp**2 / 2 + (0.3 * amp) ** 2 / 2)
    assert out["vibration_rms_um"] == pytest.approx(rms, rel=1e-9, abs=0)
    assert out["vibration_peak_frequency_Hz"] == pytest.approx(f, abs=1e-6)
    quiet = vibration_spectrum(t, slow, cutoff_hz=300.0)
    assert quiet["vibration_rms_um"] < 1e-9
    assert math.isnan(vibration_spectrum(t, slow, cutoff_hz=6000.0)["vibration_rms_um"]), \
        "above the Nyquist frequency there is no band"


def _vibration(damping: str, gap_m: float) -> dict:
    # a lightly damped tangential mode (ζ_t 0.01, the default until 2026-12-24) keeps ringing
    # from the start-up, so a law that remembered the start would show it in the spectrum
    case = Case().replace(friction={"law": "none"},
                          contact={"damping": damping, "initial_gap_m": gap_m,
                                   "tangential_damping_ratio": 0.01},
                          integrator={"output_interval_s": 1e-4})
    sim = Simulation(case, iso14242_1())
    sim.run_cycle()
    return vibration_summary(timeseries_frame(sim.run_cycle().rows))


def test_vibration_does_not_depend_on_the_initial_gap():
    """The default (viscous) damping forgets the start: 0.1 µm and 5 µm gaps agree.

    Measured: equal to 6 digits.  With contact.damping = "lankarani-nikravesh" the
    same pair differs by 0.6 % in RMS (that law keeps the start-up impact velocity
    for the whole run), so the 0.1 % bound tells the laws apart.
    """
    a, b = _vibration("viscous", 1e-7), _vibration("viscous", 5e-6)
    assert b["vibration_rms_um"] == pytest.approx(a["vibration_rms_um"], rel=1e-3, abs=0)
    assert abs(b["vibration_peak_frequency_Hz"] - a["vibration_peak_frequency_Hz"]) <= 5.0


# ---- contact-point sliding ------------------------------------------------------------


def test_contact_point_sliding_closed_form():
    case = Case()
    g, k = case.geometry, case.material.wear_factor_m2_per_N
    theta = np.linspace(0.0, 0.3, 3001)  # the cup contact point turns 0.3 rad about z
    force = np.full(theta.size, 2000.0)
    force[-1000:] = 0.0  # unloaded rows carry no wear
    cup = np.column_stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)])
    head = np.tile([0.0, -1.0, 0.0], (theta.size, 1))
    frame = pd.DataFrame({"contact_force_N": force,
                          **{f"contact_dir_cup_{a}": cup[:, i] for i, a in enumerate("xyz")},
                          **{f"contact_dir_head_{a}": head[:, i] for i, a in enumerate("xyz")}})
    out = contact_point_sliding(frame, case)
    assert out["sliding_distance_contact_point_cup_mm_per_cycle"] == pytest.approx(
        g.cup_radius_m * 0.3 * 1e3, rel=1e-6, abs=0)
    assert out["sliding_distance_contact_point_head_mm_per_cycle"] == 0.0
    loaded_arc = g.cup_radius_m * 0.2 + g.cup_radius_m * 1e-4 / 2  # the half-loaded step
    assert out["volumetric_wear_contact_point_cup_mm3_per_Mc"] == pytest.approx(
        k * 2000.0 * loaded_arc * 1e6 * 1e9, rel=1e-6, abs=0)
    assert out["volumetric_wear_contact_point_total_mm3_per_Mc"] == pytest.approx(
        out["volumetric_wear_contact_point_cup_mm3_per_Mc"], rel=1e-12, abs=0)


# ---- bad input ------------------------------------------------------------------------

BAD = [
    ('[contact]\ndamping = "viscus"\n', "contact.damping: unknown damping law 'viscus'"),
    ("[contact]\ndamping_ratio = -0.1\n", "contact.damping_ratio = -0.1"),
    ("[contact]\ntangential_damping_ratio = -1\n", "contact.tangential_damping_ratio"),
    ('[friction]\nlaw = "lubricate"\n', "did you mean 'lubricated'"),
    ("[friction]\nboundary_coefficient = 0.01\nfull_film_coefficient = 0.1\n",
     "full_film_coefficient (0.1) <= boundary_coefficient"),
    ('[wear]\nsliding_definition = "contact"\n', "wear.sliding_definition: unknown"),
    ('[wear]\nlambda_factor = "yes"\n', "wear.lambda_factor: unknown"),
    ("[wear]\nfull_film_wear_multiplier = 2\n", "wear.full_film_wear_multiplier = 2"),
]


@pytest.mark.parametrize(("toml", "fragment"), BAD)
def test_bad_tribology_input(toml, fragment, tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(toml)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("hipdyn: error: ") and err.count("\n") == 0
    assert fragment in err, err


# ---- surviving mutants of 2026-12-24: the step's shape, the contact point's travel, the
# summary's volumes, the vibration band ----

def test_wear_multiplier_off_the_midpoint_is_the_c1_step():
    x = np.array([0.25, 0.75])
    np.testing.assert_allclose(smoothstep(x), 3 * x**2 - 2 * x**3, rtol=1e-12, atol=0)
    m = wear_multiplier([1.5, 2.5], 1.0, 3.0, 0.2)
    np.testing.assert_allclose(m, [1 - 0.8 * 0.15625, 1 - 0.8 * 0.84375], rtol=1e-12, atol=0)


def test_lambda_multiplier_weights_by_sliding_speed():
    frame = pd.DataFrame({"contact_force_N": [1000.0, 1000.0],
                          "slip_speed_mm_s": [10.0, 30.0], "lambda_ratio": [0.5, 4.0]})
    case = Case().replace(wear={"lambda_factor": "regime", "full_film_wear_multiplier": 0.2})
    assert lambda_wear_multiplier(frame, case) == pytest.approx((1 + 3 * 0.2) / 4, rel=1e-12,
                                                                abs=0)


def _head_turning_frame(cycles=2, rows=1001, turn=0.2):
    theta = np.linspace(0.0, turn, rows)
    head = np.column_stack([np.zeros(rows), np.cos(theta), np.sin(theta)])
    cup = np.tile([0.0, 1.0, 0.0], (rows, 1))
    frame = pd.DataFrame({"cycle": np.repeat(np.arange(cycles), -(-rows // cycles))[:rows],
                          "contact_force_N": np.full(rows, 1500.0),
                          **{f"contact_dir_cup_{a}": cup[:, i] for i, a in enumerate("xyz")},
                          **{f"contact_dir_head_{a}": head[:, i] for i, a in enumerate("xyz")}})
    return frame


def test_contact_point_sliding_head_radius_factor_and_cycles():
    case = case_from_dict({"material": {"head_wear_factor_mm3_per_N_m": 1e-7}})
    k_head = case.material.head_wear_factor_m2_per_N
    assert k_head != case.material.cup_wear_factor_m2_per_N
    out = contact_point_sliding(_head_turning_frame(), case)
    chord = 1000 * 2 * math.sin(0.2 / 2000)            # 1000 chords of 0.2 mrad
    dist_m = 0.014 * chord / 2                          # per cycle, two cycles
    assert out["sliding_distance_contact_point_head_mm_per_cycle"] == pytest.approx(
        dist_m * 1e3, rel=1e-9, abs=0)
    assert out["volumetric_wear_contact_point_head_mm3_per_Mc"] == pytest.approx(
        k_head * 1500.0 * dist_m * 1e6 * 1e9, rel=1e-9, abs=0)
    assert out["sliding_distance_contact_point_cup_mm_per_cycle"] == 0.0


def test_contact_point_travel_breaks_at_a_gap():
    frame = _head_turning_frame(cycles=1)
    for a in "xyz":
        frame.loc[400:599, f"contact_dir_head_{a}"] = 0.0
    out = contact_point_sliding(frame, Case())
    steps = (399 + 400) * 2 * math.sin(0.2 / 2000)     # rows 0-399 and 600-1000 only
    assert out["sliding_distance_contact_point_head_mm_per_cycle"] == pytest.approx(
        0.014 * steps * 1e3, rel=1e-9, abs=0)


def test_tribology_summary_selected_and_lubricated_volumes():
    frame = _head_turning_frame(cycles=1)
    frame["slip_speed_mm_s"] = 10.0
    frame["lambda_ratio"] = np.where(np.arange(len(frame)) < 500, 0.5, 4.0)
    cp = Case().replace(wear={"sliding_definition": "contact-point"})
    s = tribology_summary(frame, cp, 7.0)
    assert s["volumetric_wear_selected_total_mm3_per_Mc"] == pytest.approx(
        s["volumetric_wear_contact_point_total_mm3_per_Mc"], rel=1e-12, abs=0)
    assert tribology_summary(frame, Case(), 7.0)[
        "volumetric_wear_selected_total_mm3_per_Mc"] == 7.0
    reg = Case().replace(wear={"lambda_factor": "regime", "full_film_wear_multiplier": 0.2})
    s = tribology_summary(frame, reg, 7.0)
    assert s["wear_lambda_multiplier"] == pytest.approx((500 + 501 * 0.2) / 1001, rel=1e-12,
                                                        abs=0)
    assert s["volumetric_wear_lubricated_total_mm3_per_Mc"] == pytest.approx(
        7.0 * s["wear_lambda_multiplier"], rel=1e-12, abs=0)


def test_vibration_rms_of_an_odd_length_series():
    dt, n = 1e-4, 9999
    t = np.arange(n) * dt
    f = 1200 / (n * dt)                                 # on a bin: periodic over the window
    e = np.column_stack([np.zeros(n), 0.7 * np.sin(2 * np.pi * f * t), np.zeros(n)])
    out = vibration_spectrum(t, e, 300.0)
    assert out["vibration_rms_um"] == pytest.approx(0.7 / math.sqrt(2), rel=1e-9, abs=0)


def test_vibration_peak_is_by_power_summed_over_axes():
    dt, n = 1e-4, 10_000
    t = np.arange(n) * dt
    s1, s2 = np.sin(2 * np.pi * 1200 * t), np.sin(2 * np.pi * 700 * t)
    e = np.column_stack([0.5 * s1, 0.5 * s1, 0.8 * s2])  # power 0.5 at 1200 Hz, 0.64 at 700
    assert vibration_spectrum(t, e, 300.0)["vibration_peak_frequency_Hz"] == pytest.approx(
        700.0, abs=1e-6)


def test_vibration_rejects_non_uniform_sampling():
    t = np.arange(100) * 1e-3
    t[50:] += 0.3e-3
    with pytest.raises(CaseError, match="uniformly sampled"):
        vibration_spectrum(t, np.zeros((100, 3)))


def test_vibration_band_starts_at_the_cutoff_and_defaults_to_300_hz():
    dt, n = 1 / 1024, 1024                  # exact binary grid: the 300 Hz bin is 300.0
    t = np.arange(n) * dt
    at_cut = np.column_stack([np.sin(2 * np.pi * 300 * t), np.zeros(n), np.zeros(n)])
    out = vibration_spectrum(t, at_cut, 300.0)
    assert out["vibration_rms_um"] == pytest.approx(1 / math.sqrt(2), rel=1e-9, abs=0)
    assert out["vibration_peak_frequency_Hz"] == pytest.approx(300.0, abs=1e-6)
    slow = np.column_stack([np.sin(2 * np.pi * 200 * t), np.zeros(n), np.zeros(n)])
    frame = pd.DataFrame({"time_s": t, **{f"head_centre_{a}_um": slow[:, i]
                                          for i, a in enumerate("xyz")}})
    s = vibration_summary(frame)
    assert CUTOFF_HZ == 300.0 and s["vibration_cutoff_Hz"] == 300.0
    assert s["vibration_rms_um"] < 1e-9


# ---- surviving mutants of 2026-12-24 ----------------------------------------------------

@pytest.mark.parametrize("n", [1.0, 1.5, 2.3])
def test_viscous_coefficient_uses_the_elastic_laws_exponent(n):
    """c = 2ζ√(m · n F_el/δ) with the elastic law's own exponent n (the foundation's and
    the rim law's, not Hertz's 1.5), the default n = 1.5 for Hertz."""
    scale = 2 * 0.2 * math.sqrt(0.45)             # 2ζ√m [√kg]
    f_el, d = 2500.0, 3e-6                         # [N], [m]: c ≈ 1e4 N·s/m
    assert viscous_damping_coefficient(scale, f_el, d, n) == pytest.approx(
        scale * math.sqrt(n * f_el / d), rel=1e-12, abs=0)
    assert viscous_damping_coefficient(scale, f_el, d) == pytest.approx(
        scale * math.sqrt(1.5 * f_el / d), rel=1e-12, abs=0)
