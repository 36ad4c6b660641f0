"""Equations of motion: closed forms, conservation, KKT path = reduced path."""

from __future__ import annotations

import numpy as np
import pytest

from hipdyn.contact.laws import HertzContact
from hipdyn.dynamics import gait_channels, prescribed_motion
from hipdyn.gait import GaitCycle
from hipdyn.layout import new_scratch
from hipdyn.params import Case
from hipdyn.simulate import Simulation, timeseries_frame

FRICTIONLESS = {"friction": {"law": "none"}}


def constant_load(force_n: float, period_s: float = 0.2, angles_deg=(0.0, 0.0, 0.0)) -> GaitCycle:
    t = np.linspace(0, period_s, 8, endpoint=False)
    force = np.tile([0.0, -force_n, 0.0], (8, 1))
    angles = np.tile(np.deg2rad(angles_deg), (8, 1))
    return GaitCycle(t, angles, force, period_s, "pelvis", "constant load")


def test_compiled_gait_matches_python(iso_gait):
    coef, dt = iso_gait.spline_table()
    val, d1, d2 = np.zeros(6), np.zeros(6), np.zeros(6)
    for t in (0.0, 0.123, 0.5, 0.999, 1.37):
        gait_channels(t, iso_gait.period_s, dt, coef, val, d1, d2)
        ang, rate, acc, force = iso_gait.evaluate(t)
        assert np.allclose(val, np.r_[ang, force], rtol=1e-12, atol=1e-9)
        assert np.allclose(d1[:3], rate, rtol=1e-10, atol=1e-12)
        assert np.allclose(d2[:3], acc, rtol=1e-9, atol=1e-9)


def test_prescribed_rotation_and_angular_velocity(iso_gait):
    """R against scipy's intrinsic ZXY; ω and α against finite differences of R."""
    case = Case()
    sim = Simulation(case, iso_gait)
    s = new_scratch()
    h = 1e-6
    for t in (0.05, 0.3, 0.62, 0.9):
        prescribed_motion(t, sim.gait_table, s)
        r = s.rotation.copy()
        omega, alpha = s.omega_rad_per_s.copy(), s.alpha_rad_per_s2.copy()
        assert np.allclose(r, iso_gait.rotation(t).as_matrix()[0], atol=1e-12)
        rots = iso_gait.rotation(np.array([t - h, t + h]))
        w_fd = (rots[1] * rots[0].inv()).as_rotvec() / (2 * h)
        assert np.allclose(omega, w_fd, rtol=1e-6, atol=1e-8)
        prescribed_motion(t + h, sim.gait_table, s)
        w_plus = s.omega_rad_per_s.copy()
        prescribed_motion(t - h, sim.gait_table, s)
        assert np.allclose(alpha, (w_plus - s.omega_rad_per_s) / (2 * h), rtol=1e-4, atol=1e-4)
        # femur anterior axis after pure flexion check is in the gait tests; here: orthonormal
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, rel=1e-12, abs=0), "proper rotation"


def test_static_hertz_penetration_patch_and_pressure():
    """Constant 2 kN load, no motion: settles at (F/K)^(2/3), a and p0 of Hertz (0.5 %)."""
    force = 2000.0
    case = Case().replace(friction={"law": "none"}, body={"gravity_m_per_s2": [0, 0, 0]},
                          gait={"period_s": 0.2})
    sim = Simulation(case, constant_load(force))
    res = sim.run_cycle()
    last = timeseries_frame(res.rows).iloc[-1]
    hertz = HertzContact.from_case(case)
    assert last.penetration_um * 1e-6 == pytest.approx(float(hertz.penetration(force)), rel=5e-3,
                                                       abs=0)
    assert last.contact_force_N == pytest.approx(force, rel=5e-3, abs=0)
    assert last.contact_radius_mm * 1e-3 == pytest.approx(float(hertz.contact_radius(force)),
                                                          rel=5e-3, abs=0)
    assert last.contact_pressure_MPa * 1e6 == pytest.approx(float(hertz.peak_pressure(force)),
                                                            rel=5e-3, abs=0)


@pytest.mark.slow
def test_energy_conserved_without_dissipation():
    """No damping, no friction, constant load: E = T + (2/5)Kδ^2.5 − F·e drifts < 1e-6.

    Relative to the mechanical energy of the oscillation, T + (2/5)Kδ^2.5 (the
    load potential −F·e has an arbitrary zero).  At the default tolerances the
    drift is ~4e-5: the bound is met only by genuinely tight integration.
    """
    force = 2000.0
    case = Case().replace(
        friction={"law": "none"}, contact={"damping": "none"},
        body={"gravity_m_per_s2": [0, 0, 0]}, gait={"period_s": 0.1},
        integrator={"atol_position_m": 1e-14, "atol_velocity_m_per_s": 1e-10, "rtol": 1e-11,
                    "output_interval_s": 1e-4})
    sim = Simulation(case, constant_load(force, period_s=0.1))
    hertz = HertzContact.from_case(case)
    c = case.geometry.radial_clearance_m
    # in contact near equilibrium, with a normal and a tangential velocity perturbation
    sim.y[:] = [0.0, c + float(hertz.penetration(force)), 0.0, 3e-3, 2e-3, -1e-3]
    res = sim.run_cycle()
    df = timeseries_frame(res.rows)
    assert (df.penetration_um > 0).all(), "the head stays in contact"
    v = df[[f"head_velocity_{a}_mm_s" for a in "xyz"]].to_numpy() * 1e-3
    kinetic = 0.5 * case.body.mass_kg * np.sum(v * v, axis=1)
    delta = df.penetration_um.to_numpy() * 1e-6
    elastic = 0.4 * hertz.stiffness * delta**2.5
    energy = kinetic + elastic - force * df.head_centre_y_um.to_numpy() * 1e-6
    scale = (kinetic + elastic).max()
    assert kinetic.max() > 1e-7, "the perturbation really moves the head"
    assert (energy.max() - energy.min()) / scale < 1e-6


def test_iso_cycle_peak_force_and_sliding_distance(iso_gait):
    sim = Simulation(Case().replace(**FRICTIONLESS), iso_gait)
    sim.run_cycle()
    res = sim.run_cycle()
    assert res.stats["peak_contact_force_N"] == pytest.approx(3000.0, rel=0.02, abs=0)
    assert 20e-3 <= res.stats["sliding_distance_m"] <= 30e-3


def test_the_observer_times_the_force_above_the_overload_level(iso_gait):
    """``overload_time_s`` is the time the contact force spends above ``overload_force_N``
    (the peak-force guard's level, 1.2× the peak load, set by Simulation): with the level
    at 2 kN it matches the time series' time above 2 kN, and at the guard's own level an
    ISO cycle spends none."""
    sim = Simulation(Case().replace(**FRICTIONLESS), iso_gait)
    assert sim.params["overload_force_N"][0] == pytest.approx(1.2 * iso_gait.peak_force_N(),
                                                              rel=1e-12, abs=0)
    sim.run_cycle()
    assert sim.run_cycle().stats["overload_time_s"] == 0.0
    sim.params["overload_force_N"] = 2000.0
    res = sim.run_cycle()
    force = timeseries_frame(res.rows)["contact_force_N"].to_numpy()
    above = np.count_nonzero(force > 2000.0) * sim.case.integrator.output_interval_s
    assert above > 0.1
    assert res.stats["overload_time_s"] == pytest.approx(above, rel=0, abs=2e-3)
    # to within a step: on a 0.1-ms output grid, its crossings interpolated, at three levels
    # (5-31 µs apart; counting a step whose start was above the level as well added 120 µs)
    fine = Simulation(Case().replace(**FRICTIONLESS, integrator={"output_interval_s": 1e-4}),
                      iso_gait)
    fine.run_cycle()
    for level in (2000.0, 2500.0, 2900.0):
        fine.params["overload_force_N"] = level
        res = fine.run_cycle()
        frame = timeseries_frame(res.rows)
        t, f = frame["time_s"].to_numpy(), frame["contact_force_N"].to_numpy() - level
        lo, hi, dt = f[:-1], f[1:], np.diff(t)
        both = (lo > 0) & (hi > 0)
        up, down = (hi > 0) & (lo <= 0), (lo > 0) & (hi <= 0)
        above = (dt[both].sum() + (dt * hi / (hi - lo))[up].sum()
                 + (dt * lo / (lo - hi))[down].sum())
        assert res.stats["overload_time_s"] == pytest.approx(above, rel=0, abs=8e-5), level


def test_frictionless_contact_direction_follows_the_load(iso_gait):
    """A load fixed in the femur rotates with it; the contact normal must follow."""
    t = iso_gait.time_s
    force = np.tile([0.0, -1.0, 0.0], (len(t), 1)) * np.linalg.norm(iso_gait.force_N, axis=1)[
        :, None]
    rotating = GaitCycle(t, iso_gait.angles_rad, force, iso_gait.period_s, "femur", "rotating")
    sim = Simulation(Case().replace(**FRICTIONLESS), rotating)
    sim.run_cycle()
    df = timeseries_frame(sim.run_cycle().rows)
    n = df[[f"contact_dir_cup_{a}" for a in "xyz"]].to_numpy()
    load = rotating.force_in_pelvis(df.time_s.to_numpy())  # the gait's, not the kernel's load
    u = -load / np.linalg.norm(load, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip(np.sum(n * u, axis=1), -1, 1)))
    # the frictionless head swings tangentially (nothing damps that mode): a few
    # tenths of a degree about the load line, most at the 300 N swing load
    assert angle.max() < 1.0
    assert np.median(angle) < 0.3
    heavy = np.linalg.norm(load, axis=1) > 1000
    assert angle[heavy].max() < 0.5
    # and the direction really moved: the test is not trivially satisfied
    assert np.degrees(np.arccos(np.clip(u @ u[0], -1, 1))).max() > 20


@pytest.mark.slow
def test_kkt_path_equals_reduced_path(iso_gait):
    """Full Pinocchio KKT (12 states, Baumgarte) and reduced ODE: same head path (1 nm)."""
    case = Case().replace(**FRICTIONLESS)
    reduced = Simulation(case, iso_gait).run_cycle()
    kkt = Simulation(case, iso_gait).run_cycle_kkt()
    diff_nm = np.abs(reduced.rows[:, 5:8] - kkt.rows[:, 5:8]).max() * 1e3
    assert diff_nm < 1.0
    assert np.isfinite(kkt.stats["constraint_moment_Nm"]).all()


@pytest.mark.slow
@pytest.mark.parametrize("stick, tolerance_nm", [("regularised", 1.0), ("elastic", 5.0)])
def test_kkt_equals_reduced_with_friction_short_window(iso_gait, stick, tolerance_nm):
    """Stribeck friction: both paths agree over the first 50 ms.

    The regularised stick is one ODE on both paths: 1 nm.  The elastic stick's anchors
    move at accepted steps, which the two paths (12 against 6 states, other error norms)
    take at other times: the spring opens at another instant of the contact's start, and
    the paths differ by 2.2 nm at 1 ms, 0.015 nm from 10 ms on."""
    case = Case().replace(integrator={"output_interval_s": 1e-3}, friction={"stick": stick})
    a = Simulation(case, iso_gait).run_cycle(duration_s=0.05)
    b = Simulation(case, iso_gait).run_cycle_kkt(duration_s=0.05)
    assert np.abs(a.rows[:, 5:8] - b.rows[:, 5:8]).max() * 1e3 < tolerance_nm
    assert np.abs(a.rows[10:, 5:8] - b.rows[10:, 5:8]).max() * 1e3 < 0.1 * tolerance_nm
    assert np.abs(a.rows[:, 5:8]).max() > 40.0, "the head centre actually reached the wall"
    assert b.stats["peak_friction_force_N"] > 10.0


def test_pinocchio_kkt_matches_explicit_numpy_kkt():
    """pin.forwardDynamics with J = [0 I] solves exactly the assembled KKT system."""
    from hipdyn.model import HipModel

    model = HipModel()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.r_[rng.normal(size=3) * 2e-5, rng.normal(size=3) * 0.4]
        v = rng.normal(size=6)
        args = (q, v, rng.normal(size=3) * 2000, rng.normal(size=3) * 20,
                rng.normal(size=3) * 1e-6, rng.normal(size=3) * 1e-4)
        a1, lam1 = model.kkt_accelerations(*args)
        a2, lam2 = model.kkt_accelerations_numpy(*args)
        assert np.allclose(a1, a2, rtol=1e-10, atol=1e-8)
        assert np.allclose(lam1, lam2, rtol=1e-10, atol=1e-10)
        # the driving constraints hold: rotational accelerations are the prescribed ones
        assert np.allclose(a1[3:], args[3] - 2 * 5.0 * args[5] - 25.0 * args[4], atol=1e-9)


@pytest.mark.slow
def test_the_hot_loop_is_loaded_from_numba_disk_cache():
    """A second process loads the compiled RKF45 loop instead of compiling it."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("from hipdyn.simulate import compile_kernels\n"
            "from hipdyn.dynamics.stepper import integrate_head\n"
            "compile_kernels()\n"
            "print(sum(integrate_head.stats.cache_hits.values()))\n")
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root)}
    hits = [int(subprocess.run([sys.executable, "-c", code], env=env, cwd=root, check=True,
                               capture_output=True, text=True).stdout.split()[-1])
            for _ in range(2)]
    assert hits[1] >= 1, "the second process compiled the hot loop again"
