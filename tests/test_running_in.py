"""Running-in under the ISO cycle with the solved pressure; stability and convergence of ΔN.

Replaces tests/test_wear.py::test_geometry_update_convergence, which checked the
volume — k∫F ds whatever the geometry does — and so could not fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from quasistatic_oracle import quasistatic_running_in

from hipdyn.params import Case
from hipdyn.wear.stability import (
    AdaptiveSchedule,
    IncrementFilter,
    StabilityBound,
)


@pytest.fixture(scope="module")
def case():
    return Case().replace(friction={"law": "none"}, wear={"mesh_level": 5})


@pytest.fixture(scope="module")
def running_in(case, iso_gait):
    return quasistatic_running_in(case, iso_gait, 1.0, samples=100, cells=32)


@pytest.mark.slow
def test_linear_rate_falls_monotonically_volume_stays_archard(running_in):
    cup = [r["linear_rate_cup_um_per_Mc"] for r in running_in]
    head = [r["linear_rate_head_um_per_Mc"] for r in running_in]
    assert len(cup) >= 5
    assert np.all(np.diff(cup) < 0), cup
    assert np.all(np.diff(head) < 0), head
    assert cup[-1] < 0.7 * cup[0], "the cup conforms within the first Mc"
    for r in running_in:
        for side in ("cup", "head"):
            assert r[f"volumetric_rate_{side}_mm3_per_Mc"] == pytest.approx(
                r["archard_rate_mm3_per_Mc"], rel=0.03, abs=0)
        assert r["amplification"] >= -1e-9          # stable and monotone by construction
    radius = [r["contact_radius_mm"] for r in running_in]
    assert radius[-1] > 1.1 * radius[0], "the contact widens"


@pytest.mark.slow
def test_halving_the_interval_changes_linear_wear_by_under_2_percent(case, iso_gait,
                                                                      running_in):
    fine = quasistatic_running_in(case, iso_gait, 1.0, samples=100, cells=32, scale=0.5)
    assert len(fine) > 1.5 * len(running_in)
    for side in ("cup", "head"):
        key = f"linear_wear_{side}_um"
        assert running_in[-1][key] == pytest.approx(fine[-1][key], rel=0.02, abs=0)


def test_amplification_factor_and_fixed_interval_warning():
    """The CoC 6 mm 'liner' foundation at 0.5 Mc: G = 1 − k s K_ef ΔN ≈ −0.94 (issue 11)."""
    k, s = 2e-18, 23e-3
    e, nu, t = 375e9, 0.3, 6e-3
    kef = (1 - nu) * e / ((1 + nu) * (1 - 2 * nu) * t)
    bound = StabilityBound.foundation(kef)
    g = bound.amplification(0.5e6, k, s)
    assert g == pytest.approx(1 - k * s * kef * 0.5e6, rel=1e-12, abs=0)
    assert -1.0 < g < -0.8
    fixed = AdaptiveSchedule(2.0, 0.5, adaptive=False)
    d_mc, g_fixed, note = fixed.next(0.0, bound, k, s, 1.0)
    assert d_mc == 0.5 and g_fixed == pytest.approx(g, rel=1e-6, abs=0) and "oscillate" in note
    d_mc, g_fixed, note = AdaptiveSchedule(2.0, 1.0, adaptive=False).next(0.0, bound, k, s, 1.0)
    assert g_fixed < -1 and "unstable" in note
    adaptive = AdaptiveSchedule(2.0, 0.5, running_in_cycles=1e7)
    d_mc, g_ad, reason = adaptive.next(0.0, bound, k, s, 1.0)
    assert g_ad >= -1e-12 and reason == "stability"


def test_increment_filter_keeps_volume_and_patch_shape(case):
    from hipdyn.runner import surfaces_for

    _, cup = surfaces_for(case)
    f = IncrementFilter(cup, 0.3e-3)
    r = np.linalg.norm(cup.directions - np.array([0.0, 1.0, 0.0]), axis=1) * cup.radius_m
    patch = np.sqrt(np.clip(1 - (r / 3.5e-3) ** 2, 0, None)) * 1e-12
    out = f(patch)
    assert out @ cup.areas_m2 == pytest.approx(patch @ cup.areas_m2, rel=1e-12, abs=0)
    assert out.max() == pytest.approx(patch.max(), rel=0.03, abs=0)


@pytest.mark.slow
def test_calibrated_law_matches_the_solver_on_worn_surfaces(iso_gait):
    """The RHS table reproduces the solver's force vector between its rows (item 3), and
    its compiled force is the gradient of its potential (no energy from the law)."""
    from test_worn_table import solver_resultant

    from hipdyn.runner import surfaces_for
    from hipdyn.wear.calibrated import build_table
    from hipdyn.wear.solved import CycleKinematics, SolvedWear

    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 5})
    head, cup = surfaces_for(case)
    quasistatic_running_in(case, iso_gait, 0.6, samples=50, cells=32, surfaces=(head, cup))
    assert cup.linear_m > 1e-6
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32)
    table = build_table(solver, kin, rows=50)
    assert np.all(table.exponent > 1.0) and np.all(table.exponent < 1.6)
    rng = np.random.default_rng(3)
    errors = []
    for j in rng.choice(np.flatnonzero(kin.force_N > 200.0), 8, replace=False):
        # off the table rows in phase, and off the measured direction by ~0.5 mrad
        n = kin.normal[j] + rng.normal(scale=3e-4, size=3)
        n /= np.linalg.norm(n)
        f = float(kin.force_N[j])
        solver._warm = None
        solver._reach = None
        solver.tol = 1e-6
        for _ in range(2):
            _, _, e = solver.solve(n, kin.rotation[j], f)
        force = table.force(kin.time_s[j], e)
        errors.append(np.linalg.norm(force - solver_resultant(solver, n, kin.rotation[j], f))
                      / f)
        # −∇U by central differences of the potential (map values and the curve's
        # integral by quadrature): the compiled gradient, the ∇λ term included
        h = 1e-9
        grad = np.array([(table.potential(kin.time_s[j], e + h * d)
                          - table.potential(kin.time_s[j], e - h * d)) / (2 * h)
                         for d in np.eye(3)])
        assert np.linalg.norm(force + grad) / np.linalg.norm(force) < 2e-4, j
    print("table vs solver vector error:", np.round(np.array(errors) * 100, 2), "%")
    # measured 0.8–4.6 % (the radial law of old, blind to the pocket's tilt of up to 5°, is
    # 9 % off on these rows)
    assert max(errors) < 0.05, errors


@pytest.mark.slow
def test_measured_depth_feedback_stays_below_the_stability_bound(case, iso_gait):
    """Seed a 1 nm node-scale roughness on the cup (linear regime) and measure how much one
    cycle's wear feeds back on it: the filtered rate must be positive (it wears the rough
    peaks), below the rate the schedule's bound assumes, and below the unfiltered rate."""
    from hipdyn.runner import surfaces_for
    from hipdyn.wear.solved import CycleKinematics, SolvedWear
    from hipdyn.wear.stability import WearUpdater

    kin = CycleKinematics.quasistatic(iso_gait, 50, case.geometry.radial_clearance_m)
    incs = {}
    for seeded in (False, True):
        head, cup = surfaces_for(case)
        seed = np.random.default_rng(7).choice([0.0, 1e-9], size=len(cup.depth_m))
        if seeded:
            cup.depth_m = seed.copy()
        solver = SolvedWear(case, head, cup, cells=32)
        solver.tol = 1e-8
        updater = WearUpdater(case, head, cup, 2.0, 0.5)
        cw = solver.cycle(kin)
        incs[seeded] = (cw.cup_dh_m, updater.filtered(cw.head_dh_m, cw.cup_dh_m)[1])
    near = cup.directions @ kin.normal[np.argmax(kin.force_N)] > np.cos(0.15)
    pattern = (seed - IncrementFilter(cup, updater.sigma)(seed)) * near
    rate = {k: -float((incs[True][i] - incs[False][i]) @ pattern) / float(seed @ pattern)
            for i, k in enumerate(("bare", "filtered"))}
    bound = updater.k * cw.stats["max_node_sliding_m"] * updater.bound.stiffness_Pa_per_m
    assert 0.0 < rate["filtered"] < bound, (rate, bound)
    assert rate["filtered"] < 0.5 * rate["bare"], rate


@pytest.mark.slow
def test_runner_solved_schedule_history_and_fixed_interval_warning(tmp_path, iso_gait):
    """wear.pressure = "solved" through the runner: ΔN, G and the reason per update in
    wear_history.csv; a fixed unstable-for-monotone interval speaks in the summary."""
    import pandas as pd

    from hipdyn.runner import run_case

    quick = {"pressure": "solved", "mesh_level": 4, "contact_grid_cells": 24,
             "solve_every_rows": 10}
    case = Case().replace(friction={"law": "none"}, run={"mode": "quasistatic"},
                          wear={**quick, "horizon_Mc": 0.3, "update_interval_Mc": 0.3,
                                "dynamics_interval_Mc": 0.1})
    s = run_case(case, iso_gait, tmp_path / "adaptive")
    h = pd.read_csv(tmp_path / "adaptive" / "wear_history.csv")
    assert s["mc_predicted"] == pytest.approx(0.3, rel=1e-6, abs=0)
    assert h["interval_Mc"].sum() == pytest.approx(0.3, rel=1e-6, abs=0)
    assert len(h) >= 3 and (h["amplification_factor"] >= -1e-9).all()
    assert set(h["interval_reason"]) <= {"stability", "accuracy", "upper bound"}
    assert h["dynamics_rerun"].iloc[0] == 1 and h["dynamics_rerun"].sum() < len(h)
    assert np.all(np.diff(h["linear_rate_cup_um_per_Mc"]) < 0)
    assert h["rim_overlap_um"].dropna().max() < 0.5 and not s["warnings"]

    fixed = Case().replace(friction={"law": "none"}, contact={"model": "elastic-foundation"},
                           wear={**quick, "horizon_Mc": 0.5, "update_interval_Mc": 0.5,
                                 "adaptive_interval": False})
    s = run_case(fixed, iso_gait, tmp_path / "fixed")
    h = pd.read_csv(tmp_path / "fixed" / "wear_history.csv")
    assert list(h["interval_reason"]) == ["fixed"]
    assert -1.0 < h["amplification_factor"].iloc[0] < -0.5
    assert any(w.startswith("[update interval]") and "oscillate" in w for w in s["warnings"])


def test_guards_speak():
    from types import SimpleNamespace

    from hipdyn.gait import iso14242_1
    from hipdyn.simulate import Simulation
    from hipdyn.wear.guards import add_warnings, guard_warnings, rim_overlap_warning

    gait = iso14242_1()
    case = Case().replace(friction={"law": "none"})
    res = Simulation(case, gait).run_cycle_quasistatic()
    ok = guard_warnings([res], gait, case.geometry.head_radius_m, 1)
    assert ok == []
    bad = SimpleNamespace(rows=res.rows, stats={**res.stats, "sliding_distance_m":
                                                1.06 * res.stats["sliding_distance_m"],
                                                "peak_contact_force_N": 1.25 * 3000.0,
                                                "overload_time_s": 2e-3})
    kinds = [k for k, _ in guard_warnings([bad], gait, case.geometry.head_radius_m, 2)]
    assert kinds == ["sliding", "peak force"]
    # the same peak for 0.5 ms of the cycle is an impact: no warning
    bad.stats["overload_time_s"] = 0.5e-3
    kinds = [k for k, _ in guard_warnings([bad], gait, case.geometry.head_radius_m, 2)]
    assert kinds == ["sliding"]
    assert rim_overlap_warning(0.4e-6, 3) == [] and rim_overlap_warning(0.6e-6, 3)
    out: list[str] = []
    add_warnings(out, [("sliding", "a"), ("sliding", "b"), ("rim overlap", "c")])
    assert out == ["[sliding] a", "[rim overlap] c"]


def test_the_sliding_guard_keeps_a_relocation_and_leaves_out_a_vibration():
    """The guard's reference sliding is the rotation's plus the head centre's quasi-steady
    motion: a 1-mm relocation out and back in swing (what a microseparation cycle asks for;
    +2.4 % of the cycle's sliding here, added across the rotation's) is in it; a 4-µm,
    569-Hz vibration is not."""
    import dataclasses

    from hipdyn.gait import iso14242_1
    from hipdyn.simulate import Simulation
    from hipdyn.wear.kinematics import CycleKinematics, contact_normals

    gait = iso14242_1()
    case = Case().replace(friction={"law": "none"})
    rows = Simulation(case, gait).run_cycle_quasistatic().rows
    kin = CycleKinematics.from_rows(rows, gait)
    r_head = case.geometry.head_radius_m
    # on the sphere the rows' contact normal (what the guard reads: on the rim edge it
    # points at the edge) is the head centre's direction
    loaded = kin.force_N > 1.0
    np.testing.assert_allclose(contact_normals(rows, kin.rotation)[loaded], kin.normal[loaded],
                               rtol=0, atol=1e-6)
    t = kin.time_s
    lateral = np.array([0.0, 0.0, 1.0])
    x = np.clip((t - 0.7) / 0.1, 0.0, 1.0)
    bump = 0.5e-3 * (1.0 - np.cos(2 * np.pi * x))          # 1 mm out, back by 0.8 s
    rate = 0.5e-3 * 2 * np.pi / 0.1 * np.sin(2 * np.pi * x) * ((t > 0.7) & (t < 0.8))

    def exact(velocity):
        v = np.cross(kin.omega_rad_per_s, r_head * kin.normal) + velocity
        v -= np.sum(v * kin.normal, axis=1, keepdims=True) * kin.normal
        return float(np.sum(np.linalg.norm(v, axis=1) * kin.dt_s))

    still = kin.kinematic_sliding_m(r_head)
    relocated = dataclasses.replace(kin, centre_m=kin.centre_m + bump[:, None] * lateral)
    truth = exact(rate[:, None] * lateral)
    assert truth > 1.02 * still                 # the old reference misses it
    assert relocated.kinematic_sliding_m(r_head, centre_motion=True) == pytest.approx(
        truth, rel=0.003, abs=0)
    vibrating = dataclasses.replace(
        kin, centre_m=kin.centre_m + 4e-6 * np.sin(2 * np.pi * 569.0 * t)[:, None] * lateral)
    assert vibrating.kinematic_sliding_m(r_head, centre_motion=True) == pytest.approx(
        still, rel=0.003, abs=0)


@pytest.mark.slow
@pytest.mark.parametrize("schedule_keys", [
    {"update_interval_Mc": 0.6, "dynamics_interval_Mc": 0.1},                   # adaptive ΔN
    {"update_interval_Mc": 0.1, "dynamics_interval_Mc": 0.2, "adaptive_interval": False},
    # a creeping liner: the history's penetration split (PenetrationSplit) crosses the
    # checkpoint too
    {"update_interval_Mc": 0.05, "dynamics_interval_Mc": 0.1, "horizon_Mc": 0.2,
     "couple": "mop-uhmwpe", "mode": "dynamic", "mesh_level": 3},
    # re-runs further apart as they change less (hipdyn.wear.rerun): the interval and the
    # rates it is judged by cross the checkpoint
    {"update_interval_Mc": 0.05, "adaptive_interval": False, "dynamics_interval_Mc": 0.05,
     "dynamics_interval_max_Mc": 0.2, "dynamics_rate_tolerance": 0.1},
], ids=["adaptive", "fixed-interval", "creeping-liner", "growing-rerun-interval"])
def test_solved_schedule_resumes_exactly(tmp_path, iso_gait, monkeypatch, schedule_keys):
    """Killed during any update, a solved run has checkpointed the update before (a kill
    loses at most one update), and resumed it ends with every number of the whole run,
    also when the update it resumes at reuses the last dynamics' kinematics; with the
    adaptive ΔN and with the user's fixed one."""
    import pandas as pd

    from hipdyn.runner import run_case
    from hipdyn.wear import schedule

    keys = {"horizon_Mc": 0.6, **schedule_keys}
    couple = keys.pop("couple", "coc-alumina")
    mode = keys.pop("mode", "quasistatic")
    case = Case().replace(friction={"law": "none"}, run={"mode": mode},
                          material={"couple": couple},
                          wear={"pressure": "solved", "mesh_level": 4, "contact_grid_cells": 24,
                                "solve_every_rows": 10, **keys})
    whole = run_case(case, iso_gait, tmp_path / "whole")
    history = pd.read_csv(tmp_path / "whole" / "wear_history.csv")
    assert whole["geometry_updates"] >= 4
    reused = history.index[history["dynamics_rerun"] == 0]
    assert len(reused), "the case must have updates that reuse the kinematics"
    kills = {int(reused[0]) + 2, 3}
    if "dynamics_rate_tolerance" in keys:
        reruns = history.index[history["dynamics_rerun"] == 1]
        assert history["dynamics_interval_Mc"].max() == pytest.approx(0.2, rel=1e-12, abs=0)
        assert np.diff(reruns).max() > np.diff(reruns).min(), "the re-runs spread out"
        kills.add(int(reruns[-1]) + 1)        # killed in the last re-run, the interval grown
    original = schedule.SolvedSchedule.step
    timing = ("wall_time_s", "solver_ms_per_call")
    # kill in the update after one that reused the kinematics, and in the third one
    for kill in sorted(kills):
        calls = {"n": 0}

        def interrupted(self, measured, mc_done, kill=kill, calls=calls):
            calls["n"] += 1
            if calls["n"] == kill:
                raise KeyboardInterrupt
            return original(self, measured, mc_done)

        part = tmp_path / f"part{kill}"
        monkeypatch.setattr(schedule.SolvedSchedule, "step", interrupted)
        with pytest.raises(KeyboardInterrupt):
            run_case(case, iso_gait, part)
        monkeypatch.setattr(schedule.SolvedSchedule, "step", original)
        with np.load(part / "checkpoint.npz") as z:
            assert int(z["update"]) == kill - 1
        resumed = run_case(case, iso_gait, part, resume=True)
        for key, value in whole.items():
            if key not in timing:
                assert resumed[key] == value, (kill, key)
        again = pd.read_csv(part / "wear_history.csv")
        pd.testing.assert_frame_equal(again.drop(columns=list(timing[1:])),
                                      history.drop(columns=list(timing[1:])), check_exact=True)


@pytest.mark.slow
def test_dynamic_solved_run_resumes_exactly_through_a_worn_gap_table(tmp_path, iso_gait,
                                                                     monkeypatch):
    """The dynamic path: after the resume the next re-run of the dynamics calibrates its
    worn-gap force table on the kinematics the checkpoint carried (the quasi-static path
    never builds one); the resumed run ends with every number of the whole one."""
    import pandas as pd

    from hipdyn.runner import run_case
    from hipdyn.wear import schedule

    case = Case().replace(friction={"law": "none"},
                          wear={"pressure": "solved", "mesh_level": 4, "contact_grid_cells": 24,
                                "solve_every_rows": 10, "horizon_Mc": 0.4, "warmup_cycles": 0,
                                "update_interval_Mc": 0.4, "dynamics_interval_Mc": 0.1})
    whole = run_case(case, iso_gait, tmp_path / "whole")
    history = pd.read_csv(tmp_path / "whole" / "wear_history.csv")
    reruns = history.index[history["dynamics_rerun"] == 1]
    assert len(reruns) >= 2, "the case must re-run the dynamics on a worn geometry"
    built = {"n": 0}
    original_table = schedule.SolvedSchedule.contact_table

    def counted(self):
        table = original_table(self)
        built["n"] += table is not None
        return table

    original = schedule.SolvedSchedule.step
    kill = int(reruns[1]) + 1            # killed in the second re-run of the dynamics
    calls = {"n": 0}

    def interrupted(self, measured, mc_done):
        calls["n"] += 1
        if calls["n"] == kill:
            raise KeyboardInterrupt
        return original(self, measured, mc_done)

    monkeypatch.setattr(schedule.SolvedSchedule, "step", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_case(case, iso_gait, tmp_path / "part")
    monkeypatch.setattr(schedule.SolvedSchedule, "step", original)
    monkeypatch.setattr(schedule.SolvedSchedule, "contact_table", counted)
    resumed = run_case(case, iso_gait, tmp_path / "part", resume=True)
    assert built["n"] >= 1, "the resumed run built a worn-gap table from the checkpoint"
    for key, value in whole.items():
        if key != "wall_time_s":
            assert resumed[key] == value, key
