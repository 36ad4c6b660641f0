"""Film thickness and lubrication regime: worked values, scaling laws, kinematics, bad input."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from hipdyn.couples import COUPLES
from hipdyn.errors import CaseError
from hipdyn.gait import iso14242_1
from hipdyn.gait.cycle import GaitCycle
from hipdyn.layout import TIMESERIES_COLUMNS
from hipdyn.lubrication import (
    ROUGHNESS,
    add_film_columns,
    composite_roughness_m,
    effective_modulus_Pa,
    entraining_velocity_m_per_s,
    equivalent_radius_m,
    femur_angular_velocity,
    film_timeseries,
    lubrication_summary,
    min_film_thickness_m,
    regime_fractions,
)
from hipdyn.params import Case, case_from_dict

FOUNDING = Case()
R_STAR = equivalent_radius_m(FOUNDING)
E_PRIME = effective_modulus_Pa(FOUNDING)


def _hand_film_nm(load_N, u_m_per_s, eta=2e-3):
    """The founding case by hand: R* = 14 × 14.05 / 0.05 mm, E′ = 2 · 375 GPa / (2 · 0.91)."""
    r = 0.014 * 0.01405 / 50e-6
    e = 375e9 / 0.91
    return 2.8 * r * (eta * u_m_per_s / (e * r)) ** 0.65 * (load_N / (e * r * r)) ** -0.21 * 1e9


def _iso_frame(gait, n=1000, contact_dir=(0.0, 1.0, 0.0)):
    """A time series as the runner writes it, for the ISO cycle with a centred contact."""
    t = np.arange(n) / n * gait.period_s
    force = gait.force_in_pelvis(t)
    frame = pd.DataFrame(0.0, index=range(n), columns=list(TIMESERIES_COLUMNS))
    frame["time_s"] = t
    frame["contact_force_N"] = np.linalg.norm(force, axis=1)
    for j, a in enumerate("xyz"):
        frame[f"load_{a}_N"] = force[:, j]
        frame[f"contact_dir_cup_{a}"] = contact_dir[j]
    return frame


def test_founding_constants():
    assert pytest.approx(3.934, rel=1e-4, abs=0) == R_STAR
    assert pytest.approx(412.09e9, rel=1e-4, abs=0) == E_PRIME


@pytest.mark.parametrize(("load_N", "expected_nm"), [(3000.0, 11.2), (300.0, 18.2)])
def test_founding_worked_value(load_N, expected_nm):
    """η = 2 mPa·s, u = 11.5 mm/s: ~11 nm at 3 kN, ~18 nm at 300 N (Jin-type estimate)."""
    h = min_film_thickness_m([load_N], [11.5e-3], 2e-3, R_STAR, E_PRIME)[0] * 1e9
    assert h == pytest.approx(_hand_film_nm(load_N, 11.5e-3), rel=1e-10, abs=0)
    assert h == pytest.approx(expected_nm, abs=0.1)


def test_dimensionless_form():
    """H = h/R* = 2.8 U^0.65 W^-0.21 with U = ηu/(E′R*), W = w/(E′R*²)."""
    u_dim, w_dim = 1e-17, 5e-10
    u = u_dim * E_PRIME * R_STAR / 2e-3
    w = w_dim * E_PRIME * R_STAR**2
    h = min_film_thickness_m([w], [u], 2e-3, R_STAR, E_PRIME)[0]
    assert h / R_STAR == pytest.approx(2.8 * u_dim**0.65 * w_dim**-0.21, rel=1e-12, abs=0)


@pytest.mark.parametrize(("what", "factor", "exponent"), [
    ("u", 2.0, 0.65), ("w", 2.0, -0.21), ("eta", 3.0, 0.65),
    ("R", 2.0, 1.0 - 0.65 + 2 * 0.21), ("E", 2.0, -0.65 + 0.21)])
def test_scaling_laws(what, factor, exponent):
    """h ∝ u^0.65 η^0.65 w^−0.21 R*^0.77 E′^−0.44."""
    base = {"w": 1000.0, "u": 0.01, "eta": 2e-3, "R": R_STAR, "E": E_PRIME}
    scaled = dict(base, **{what: base[what] * factor})

    def h(p):
        return min_film_thickness_m([p["w"]], [p["u"]], p["eta"], p["R"], p["E"])[0]

    assert h(scaled) / h(base) == pytest.approx(factor**exponent, rel=1e-12, abs=0)


def test_zero_load_and_zero_speed():
    h = min_film_thickness_m([0.0, 1000.0, -5.0], [0.01, 0.0, 0.01], 2e-3, R_STAR, E_PRIME)
    assert np.isnan(h[0]) and h[1] == 0.0 and np.isnan(h[2])


def test_angular_velocity_matches_differentiated_rotation(iso_gait):
    t = np.linspace(0.0, 1.0, 37, endpoint=False)
    step = 1e-6
    r0, r1 = iso_gait.rotation(t - step), iso_gait.rotation(t + step)
    numeric = (r1 * r0.inv()).as_rotvec() / (2 * step)      # pelvis-frame angular velocity
    assert np.allclose(femur_angular_velocity(iso_gait, t), numeric, atol=1e-6)


def test_entraining_velocity_is_half_the_surface_speed(iso_gait):
    """u = |ω × n| R / 2: the head surface point at n moves at ω × R n, the cup not at all."""
    frame = _iso_frame(iso_gait, 200, contact_dir=(0.3, 0.9, 0.1))
    n = np.array([0.3, 0.9, 0.1]) / np.linalg.norm([0.3, 0.9, 0.1])
    omega = femur_angular_velocity(iso_gait, frame.time_s.to_numpy())
    surface = np.cross(omega, 0.014 * n)
    u = entraining_velocity_m_per_s(frame, FOUNDING, iso_gait)
    assert np.allclose(u, 0.5 * np.linalg.norm(surface, axis=1), rtol=1e-12, atol=0)


def test_spin_about_the_contact_normal_entrains_nothing():
    """Pure internal rotation (about the femur's y = pelvis y at zero flexion) with the
    contact at the superior pole: ω ∥ n, so u = 0 although the head turns."""
    t = np.linspace(0, 1, 50, endpoint=False)
    angles = np.column_stack([np.zeros(50), np.zeros(50), 0.3 * np.sin(2 * np.pi * t)])
    spin = GaitCycle(t, angles, np.tile([0.0, -1000.0, 0.0], (50, 1)), 1.0, "pelvis")
    frame = _iso_frame(spin, 100)
    assert np.max(np.linalg.norm(femur_angular_velocity(spin, frame.time_s), axis=1)) > 1.0
    assert np.max(entraining_velocity_m_per_s(frame, FOUNDING, spin)) < 1e-15


def test_iso_cycle_founding_case(iso_gait):
    """The founding case on ISO 14242-1: mean u 11.5 mm/s, film 11–18 nm, mixed lubrication."""
    frame = _iso_frame(iso_gait)
    s = lubrication_summary(frame, FOUNDING, iso_gait)
    assert s["mean_entraining_velocity_mm_s"] == pytest.approx(11.5, abs=0.1)
    assert s["composite_roughness_nm"] == pytest.approx(math.hypot(5, 5), rel=1e-12, abs=0)
    assert 3 < s["min_film_thickness_nm"] < 11.2 < s["mean_film_thickness_nm"] < 25
    assert s["lambda_ratio_min"] == pytest.approx(s["min_film_thickness_nm"] / math.hypot(5, 5),
                                                  rel=1e-6, abs=0)
    fractions = [s[f"{k}_lubrication_fraction"] for k in ("boundary", "mixed", "full_film")]
    assert sum(fractions) == pytest.approx(1.0, abs=1e-12)
    assert s["mixed_lubrication_fraction"] > 0.5
    # the rows themselves, against the hand formula
    film = add_film_columns(frame, FOUNDING, iso_gait)
    u = entraining_velocity_m_per_s(frame, FOUNDING, iso_gait)
    k = 120
    assert film.film_thickness_nm[k] == pytest.approx(
        _hand_film_nm(frame.contact_force_N[k], u[k]), rel=1e-10, abs=0)
    assert film.lambda_ratio[k] == pytest.approx(film.film_thickness_nm[k] / math.hypot(5, 5),
                                                 rel=1e-6, abs=0)
    assert list(film.columns[-2:]) == ["film_thickness_nm", "lambda_ratio"]


def test_slip_reading_equals_gait_reading(iso_gait):
    """Half the slip speed equals the gait-based u when the head centre stands still."""
    frame = _iso_frame(iso_gait, 300)
    u = entraining_velocity_m_per_s(frame, FOUNDING, iso_gait)
    frame["slip_speed_mm_s"] = 2 * u * 1e3
    slip_case = FOUNDING.replace(lubrication={"entraining_velocity": "slip"})
    a = lubrication_summary(frame, FOUNDING, iso_gait)
    b = lubrication_summary(frame, slip_case)
    assert a == pytest.approx(b, rel=1e-12, abs=0)


def test_regime_fractions_thresholds():
    lam = np.array([0.5, 0.99, 1.0, 2.0, 3.0, 3.01, 10.0, np.nan])
    f = regime_fractions(lam)
    assert f["boundary_lubrication_fraction"] == pytest.approx(2 / 7, rel=1e-6, abs=0)
    assert f["mixed_lubrication_fraction"] == pytest.approx(3 / 7, rel=1e-6, abs=0)
    assert f["full_film_lubrication_fraction"] == pytest.approx(2 / 7, rel=1e-6, abs=0)
    g = regime_fractions(lam, 0.8, 5.0)
    assert g["boundary_lubrication_fraction"] == pytest.approx(1 / 7, rel=1e-6, abs=0)


def test_roughness_per_couple_and_override():
    assert set(ROUGHNESS) == set(COUPLES)
    mop = Case().replace(material={"couple": "mop-uhmwpe"})
    assert composite_roughness_m(mop) == pytest.approx(math.hypot(10e-9, 100e-9), rel=1e-12, abs=0)
    given = case_from_dict({"lubrication": {"composite_roughness_nm": 8.0,
                                            "viscosity_mPa_s": 1.0}})
    assert composite_roughness_m(given) == pytest.approx(8e-9, rel=1e-12, abs=0)
    assert given.lubrication.viscosity_Pa_s == pytest.approx(1e-3, rel=1e-12, abs=0)


def test_softer_couple_thicker_film(iso_gait):
    frame = _iso_frame(iso_gait, 200)
    coc = lubrication_summary(frame, FOUNDING, iso_gait)
    mop = lubrication_summary(frame, Case().replace(material={"couple": "mop-uhmwpe"}), iso_gait)
    assert mop["mean_film_thickness_nm"] > 5 * coc["mean_film_thickness_nm"]
    assert mop["lambda_ratio_mean"] < coc["lambda_ratio_mean"]


@pytest.mark.parametrize(("values", "needle"), [
    ({"viscosity_Pa_s": 0.0}, "lubrication.viscosity_Pa_s = 0.0: must be > 0"),
    ({"viscosity_mPa_s": -1.0}, "lubrication.viscosity_Pa_s"),
    ({"viscosity_Pa_s": 2.0}, "use viscosity_mPa_s"),
    ({"composite_roughness_nm": 0.0}, "lubrication.composite_roughness_m = 0.0: must be > 0"),
    ({"composite_roughness_m": -1e-9}, "lubrication.composite_roughness_m"),
    ({"boundary_lambda": 3.0, "full_film_lambda": 1.0}, "boundary_lambda"),
    ({"entraining_velocity": "gaits"}, "did you mean 'gait'"),
    ({"viscosity": 1.0}, "unknown key in [lubrication]"),
])
def test_bad_lubrication_input(values, needle):
    with pytest.raises(CaseError) as err:
        case_from_dict({"lubrication": values}, "case.toml")
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_gait_reading_needs_the_gait(iso_gait):
    with pytest.raises(CaseError, match="needs the gait cycle"):
        lubrication_summary(_iso_frame(iso_gait, 10), FOUNDING)


def test_case_round_trip_keeps_unset_roughness(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(Case().to_toml())
    from hipdyn.params import load_case

    back = load_case(path)
    assert back.lubrication.composite_roughness_m is None and back == Case()


@pytest.mark.slow
def test_simulated_cycle_gait_and_slip_readings_agree(iso_gait):
    """Frictionless, the simulator's own slip speed (ṙ + ω × R n at the contact, compiled
    kernel) halves to the gait-based entraining velocity: same film statistics."""
    from hipdyn.simulate import Simulation, timeseries_frame

    case = Case().replace(friction={"law": "none"})
    sim = Simulation(case, iso_gait)
    sim.run_cycle()
    frame = timeseries_frame(sim.run_cycle().rows)
    a = lubrication_summary(frame, case, iso_gait)
    b = lubrication_summary(frame, case.replace(lubrication={"entraining_velocity": "slip"}))
    assert a["mean_entraining_velocity_mm_s"] == pytest.approx(11.52, abs=0.02)
    assert b["mean_film_thickness_nm"] == pytest.approx(a["mean_film_thickness_nm"], rel=1e-3,
                                                        abs=0)
    assert b["min_film_thickness_nm"] == pytest.approx(a["min_film_thickness_nm"], rel=0.01, abs=0)
    assert 6.0 < a["min_film_thickness_nm"] < 7.0 and 14.0 < a["mean_film_thickness_nm"] < 14.8


def test_rows_without_contact_are_left_out(iso_gait):
    """Separated rows (zero force, zero contact direction) carry no film and no regime."""
    frame = _iso_frame(iso_gait, 100)
    frame.insert(0, "update", 0)
    frame.insert(0, "cycle", 0)
    full = lubrication_summary(frame, FOUNDING, iso_gait)
    gap = frame.copy()
    gap.loc[10:19, "contact_force_N"] = 0.0
    for a in "xyz":
        gap.loc[10:19, f"contact_dir_cup_{a}"] = 0.0
    film = add_film_columns(gap, FOUNDING, iso_gait)
    assert film.film_thickness_nm[10:20].isna().all() and film.lambda_ratio[10:20].isna().all()
    assert film.film_thickness_nm.drop(range(10, 20)).notna().all()
    s = lubrication_summary(gap, FOUNDING, iso_gait)
    fractions = [s[f"{k}_lubrication_fraction"] for k in ("boundary", "mixed", "full_film")]
    assert sum(fractions) == pytest.approx(1.0, abs=1e-12)
    kept = lubrication_summary(frame.drop(range(10, 20)), FOUNDING, iso_gait)
    assert s["mean_film_thickness_nm"] == pytest.approx(kept["mean_film_thickness_nm"], rel=1e-12,
                                                        abs=0)
    assert s["min_film_thickness_nm"] >= full["min_film_thickness_nm"]


# ---- surviving mutants of 2026-12-24: the load-line fallback, the case's thresholds ----

def test_missing_contact_direction_falls_back_to_the_load_line():
    """Rows without a contact direction take n = -F/|F| of their own row (a gait whose
    load turns, unlike ISO 14242-1's fixed load axis)."""
    s = np.linspace(0, 1, 100, endpoint=False)
    angles = np.column_stack([0.4 * np.sin(2 * np.pi * s), 0.1 * np.cos(2 * np.pi * s),
                              0.1 * np.sin(4 * np.pi * s)])
    force = np.column_stack([400 * np.sin(2 * np.pi * s), -1500 - 500 * np.cos(2 * np.pi * s),
                             300 * np.cos(2 * np.pi * s)])
    gait = GaitCycle(s, angles, force, 1.0, "pelvis")
    frame = _iso_frame(gait, 200)
    gap = slice(100, 150)
    for a in "xyz":
        frame.loc[100:149, f"contact_dir_cup_{a}"] = 0.0
    u = entraining_velocity_m_per_s(frame, Case(), gait)
    load = frame[[f"load_{a}_N" for a in "xyz"]].to_numpy()[gap]
    n = -load / np.linalg.norm(load, axis=1, keepdims=True)
    omega = femur_angular_velocity(gait, frame.time_s.to_numpy()[gap])
    expected = 0.5 * 0.014 * np.linalg.norm(np.cross(omega, n), axis=1)
    np.testing.assert_allclose(u[gap], expected, rtol=1e-10, atol=1e-9 * expected.max())


def test_summary_uses_the_case_thresholds():
    gait = iso14242_1()
    frame = _iso_frame(gait, 300)
    case = Case().replace(lubrication={"boundary_lambda": 0.8, "full_film_lambda": 2.0})
    lam = film_timeseries(frame, case, gait)["lambda_ratio"].to_numpy()
    s = lubrication_summary(frame, case, gait)
    expected = regime_fractions(lam, 0.8, 2.0)
    assert expected != regime_fractions(lam)          # the thresholds matter on this cycle
    for key, value in expected.items():
        assert s[key] == pytest.approx(value, rel=1e-12, abs=1e-12)
