"""Archard wear: analytic slide, global identity, quasi-static cross-check, convergence."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import hertz_closed_form

from hipdyn.contact.laws import HertzContact
from hipdyn.couples import COUPLES
from hipdyn.layout import DepthGrids, WearSurfaces, new_scratch
from hipdyn.params import Case
from hipdyn.results import load_results
from hipdyn.runner import run_case, surfaces_for
from hipdyn.simulate import kernel_params
from hipdyn.wear.archard import archard_step

_NO_DEPTH = DepthGrids(np.zeros((2, 2)), np.zeros((2, 2)))


def _slide(case: Case, force: float, omega: float, duration: float, steps: int):
    """Drive the compiled Archard kernel through a uniform rotation about z."""
    from hipdyn.model import HipModel

    head, cup = surfaces_for(case)
    wear = WearSurfaces(head.kernel_nodes(3), cup.kernel_nodes(3))
    p = kernel_params(case, HipModel(), worn=False, wear_on=True)
    s = new_scratch()
    s.omega_rad_per_s[:] = [0.0, 0.0, omega]
    s.normal[:] = [0.0, 1.0, 0.0]
    s.state["normal_force_N"] = force
    y = np.zeros(6)
    dt = duration / steps
    for i in range(steps):
        angle = omega * (i + 0.5) * dt - 0.5 * omega * duration
        c, sn = np.cos(angle), np.sin(angle)
        s.rotation[:] = [[c, -sn, 0], [sn, c, 0], [0, 0, 1]]
        archard_step(y, p, s, wear, dt, None, _NO_DEPTH)
    return head, cup, wear.head.depth_increment_m, wear.cup.depth_increment_m


def test_archard_on_an_analytic_slide():
    """Constant load, uniform sliding: depth = k ∫ p ds, volume = k F s on each surface."""
    case = Case().replace(wear={"mesh_level": 6})
    force, omega, duration = 2000.0, 2.0, 0.5          # rad/s, s: 1 rad of sliding
    head, cup, dh_head, dh_cup = _slide(case, force, omega, duration, 5000)
    k = case.material.wear_factor_m2_per_N
    hertz = HertzContact.from_case(case)
    a, p0 = float(hertz.contact_radius(force)), float(hertz.peak_pressure(force))
    s = omega * case.geometry.head_radius_m * duration
    # cup: the patch stays put, its centre node slides the whole distance under p0.  The
    # kernel scales p0 so that the patch nodes carry F; their sum of A·√(1−ρ²/a²) exceeds
    # the continuum 2πa²/3 by 1.7 % at mesh level 6 (2.8 % at 5, 1.2 % at 7), so the
    # centre node sits ~1.6 % below k p0 s: 2 % is this mesh's real accuracy.
    centre = np.argmax(cup.directions @ [0, 1, 0])
    assert dh_cup[centre] == pytest.approx(k * p0 * s, rel=0.02, abs=0)
    # head: a node on the track centre line sees the whole Hertz ellipse pass: k p0 π a / 2
    on_track = (np.abs(head.directions[:, 2]) < 1e-3) & (np.abs(
        np.arctan2(head.directions[:, 0], head.directions[:, 1])) < 0.3)
    assert on_track.sum() > 5
    assert dh_head[on_track].max() == pytest.approx(k * p0 * np.pi * a / 2, rel=0.02, abs=0)
    # global Archard: V = k F s on both components
    assert dh_cup @ cup.areas_m2 == pytest.approx(k * force * s, rel=0.01, abs=0)
    assert dh_head @ head.areas_m2 == pytest.approx(k * force * s, rel=0.01, abs=0)


def test_pressure_modes_order():
    case = Case().replace(wear={"mesh_level": 5})
    from hipdyn.model import HipModel

    head, cup = surfaces_for(case)
    depths = {}
    for mode in (0, 1, 2):
        wear = WearSurfaces(head.kernel_nodes(3), cup.kernel_nodes(3))
        p = kernel_params(case, HipModel(), False, True, mode)
        s = new_scratch()
        s.rotation[:] = np.eye(3)
        s.omega_rad_per_s[:] = [0.0, 0.0, 1.0]
        s.normal[:] = [0.0, 1.0, 0.0]
        s.state["normal_force_N"] = 3000.0
        archard_step(np.zeros(6), p, s, wear, 1e-3, None, _NO_DEPTH)
        depths[mode] = wear.cup.depth_increment_m.max()
    assert depths[1] == pytest.approx(2 / 3 * depths[2], rel=1e-9, abs=0), "mean = 2/3 peak"
    # level 5: the patch nodes' discrete pressure integral is 2.8 % above the continuum one,
    # so the normalised centre pressure is ~2.7 % below p0 (see the analytic slide)
    assert depths[0] == pytest.approx(depths[2], rel=0.03, abs=0), "Hertz centre node sees ~p0"


@pytest.fixture(scope="module")
def dynamic_and_quasistatic(tmp_path_factory, small_case, iso_gait):
    root = tmp_path_factory.mktemp("wear")
    dyn = run_case(small_case, iso_gait, root / "dynamic")
    qs = run_case(small_case.replace(run={"mode": "quasistatic"}), iso_gait, root / "qs")
    return root, dyn, qs


@pytest.mark.slow
def test_dynamic_frictionless_within_5_percent_of_quasistatic(dynamic_and_quasistatic):
    _, dyn, qs = dynamic_and_quasistatic
    for key in ("volumetric_wear_total_mm3_per_Mc", "volumetric_wear_cup_mm3_per_Mc",
                "volumetric_wear_head_mm3_per_Mc", "linear_wear_cup_um_per_Mc"):
        assert dyn[key] == pytest.approx(qs[key], rel=0.05, abs=0), key


@pytest.mark.slow
def test_frictionless_founding_case_in_literature_band(dynamic_and_quasistatic):
    _, dyn, _ = dynamic_and_quasistatic
    assert 1.0 <= dyn["linear_wear_cup_um_per_Mc"] <= 5.0
    assert 0.1 <= dyn["volumetric_wear_total_mm3_per_Mc"] <= 0.3
    # hard-on-hard: both components lose the same volume (same k, same ∫F ds)
    assert dyn["volumetric_wear_head_mm3_per_Mc"] == pytest.approx(
        dyn["volumetric_wear_cup_mm3_per_Mc"], rel=0.03, abs=0)


@pytest.mark.slow
def test_archard_global_identity_from_the_time_series(dynamic_and_quasistatic, small_case):
    """V per cycle = k Σ F_N |v_T| Δt: the wear fields agree with the time series."""
    root, _, _ = dynamic_and_quasistatic
    res = load_results(root / "qs")
    ts = res.timeseries[res.timeseries["update"] == 1]
    dt = np.diff(ts.time_s.to_numpy()).mean()
    work = (ts.contact_force_N * ts.slip_speed_mm_s * 1e-3).sum() * dt
    k = small_case.material.wear_factor_m2_per_N
    history = (root / "qs" / "wear_history.csv").read_text().splitlines()
    assert len(history) == 3
    first_rate = float(history[1].split(",")[history[0].split(",").index(
        "volumetric_rate_cup_mm3_per_Mc")])
    assert first_rate == pytest.approx(k * work * 1e6 * 1e9, rel=0.01, abs=0)


@pytest.mark.slow
def test_result_files(dynamic_and_quasistatic):
    root, dyn, _ = dynamic_and_quasistatic
    for key in ("linear_wear_cup_um_per_Mc", "linear_wear_head_um_per_Mc",
                "volumetric_wear_cup_mm3_per_Mc", "volumetric_wear_head_mm3_per_Mc",
                "volumetric_wear_total_mm3_per_Mc", "cycles_simulated", "mc_predicted"):
        assert key in dyn
    assert dyn["mc_predicted"] == pytest.approx(0.5, rel=1e-6, abs=0)
    res = load_results(root / "dynamic")
    assert set(res.wear) == {"head", "cup"}
    cup = res.wear["cup"]
    assert cup.frame == "pelvis" and res.wear["head"].frame == "femur"
    assert cup.depth_m.shape == cup.areas_m2.shape == (len(cup.vertices_m),)
    assert cup.depth_m.max() * 1e6 == pytest.approx(dyn["linear_wear_cup_um_per_Mc"] * 0.5,
                                                    rel=1e-6, abs=0)
    ply = (root / "dynamic" / "wear_cup.ply").read_text().splitlines()
    assert ply[0] == "ply" and "property float wear_depth_um" in ply
    assert json.loads((root / "dynamic" / "status.json").read_text())["state"] == "complete"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COUPLES))
def test_each_couple(name, tmp_path, iso_gait):
    """Each named set loads, runs, obeys Archard's V = k ∫F ds per surface, carries its caveats.

    Hertz contact on purpose (the quasi-static path has no foundation), so the polyethylene
    couples carry the Hertz caveat here.
    """
    case = Case().replace(material={"couple": name}, friction={"law": "none"},
                          contact={"model": "hertz"}, run={"mode": "quasistatic"},
                          wear={"mesh_level": 4, "horizon_Mc": 0.25, "update_interval_Mc": 0.25,
                                "pressure": "hertz"})
    couple = COUPLES[name]
    assert case.material == couple.material
    assert case.geometry.radial_clearance_m == couple.radial_clearance_m
    assert couple.sources
    s = run_case(case, iso_gait, tmp_path / name)
    res = load_results(tmp_path / name)
    ts = res.timeseries
    ts = ts[ts["update"] == 1]  # the first update's cycle (updates are numbered from 1)
    work = (ts.contact_force_N * ts.slip_speed_mm_s * 1e-3).sum() * 1e-3
    k_cup = couple.material.cup_wear_factor_m2_per_N
    k_head = couple.material.head_wear_factor_m2_per_N
    # p0 of the couple's own moduli, written out independently of the law classes
    p0 = hertz_closed_form(case, s["peak_contact_force_N"])[1]
    if case.wear_pressure == "solved":
        # hard-on-hard: the largest pressure solved on the (barely worn) gap, the unworn
        # first update's: Hertz's p0 within the 4-cell resolution of the peak at level 4
        assert s["peak_contact_pressure_MPa"] == pytest.approx(p0 * 1e-6, rel=0.04, abs=0)
    else:
        assert s["peak_contact_pressure_MPa"] == pytest.approx(p0 * 1e-6, rel=1e-9, abs=0)
    # the ISO 3 kN peak less the femur's weight (4.4 N, nearly parallel at the peak)
    assert s["peak_contact_force_N"] == pytest.approx(3000.0 - 4.4, rel=1e-3, abs=0)
    assert bool(s["warnings"]) == (not couple.hertz_adequate)
    # each surface wears by its own factor: the volume ratio is the factor ratio
    assert s["volumetric_wear_head_mm3_per_Mc"] / s["volumetric_wear_cup_mm3_per_Mc"] == \
        pytest.approx(k_head / k_cup, rel=0.05, abs=0)
    if couple.hertz_adequate:
        assert s["volumetric_wear_cup_mm3_per_Mc"] == pytest.approx(k_cup * work * 1e15,
                                                                    rel=0.02, abs=0)
    else:
        # a Hertz patch of tens of degrees on a soft liner: the slip speed varies across
        # it and the cap's rim cuts it, so k∫F v_centre ds is only an estimate
        assert s["volumetric_wear_cup_mm3_per_Mc"] == pytest.approx(k_cup * work * 1e15,
                                                                    rel=0.2, abs=0)
        assert "Hertz" in s["warnings"][0]


@pytest.mark.slow
def test_archard_identity_holds_on_the_solved_path_too(small_case, iso_gait, tmp_path):
    """The same identity on the other wear path: the pressure solved on the gap, mapped to
    the nodes and deposited with each node's slip, wears V = k Σ F_N |v_T| Δt per cycle
    (quasi-static, unworn: the first update), as the kernel's Archard does above."""
    case = small_case.replace(run={"mode": "quasistatic"},
                              wear={"pressure": "solved", "horizon_Mc": 0.05,
                                    "update_interval_Mc": 0.05, "adaptive_interval": False})
    run_case(case, iso_gait, tmp_path / "solved")
    res = load_results(tmp_path / "solved")
    ts = res.timeseries[res.timeseries["update"] == 1]
    dt = np.diff(ts.time_s.to_numpy()).mean()
    work = (ts.contact_force_N * ts.slip_speed_mm_s * 1e-3).sum() * dt
    k = case.material.wear_factor_m2_per_N
    import pandas as pd

    first = pd.read_csv(tmp_path / "solved" / "wear_history.csv").iloc[0]
    # nodes off the patch centre slide by R θ̇ ẑ×(u − n) more: ~(a/R)² ≈ 1 % for CoC
    for surface in ("cup", "head"):
        assert first[f"volumetric_rate_{surface}_mm3_per_Mc"] == pytest.approx(
            k * work * 1e6 * 1e9, rel=0.02, abs=0), surface
