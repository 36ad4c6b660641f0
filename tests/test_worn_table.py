"""The worn-gap force table in the dynamics RHS (issue 11 item 3).

The compiled right-hand side, with the table calibrated on the solver at the
current geometry, must give the solver's resultant: for a head centre the
solver places under a force F along a loaded direction, ``head_rhs`` must see
F (within 2 %) along the same direction.  Unworn, the table must reproduce
Hertz.  Both are independent of the table's own Python reference.
"""

from __future__ import annotations

import numpy as np
import pytest
from quasistatic_oracle import quasistatic_running_in

from hipdyn.contact.laws import HertzContact
from hipdyn.dynamics import head_rhs
from hipdyn.layout import N_COLUMNS
from hipdyn.params import Case
from hipdyn.simulate import Simulation
from hipdyn.wear.calibrated import build_table, worn_table
from hipdyn.wear.schedule import TABLE_ROWS
from hipdyn.wear.solved import CycleKinematics, SolvedWear
from hipdyn.wear.surface import surfaces_for


@pytest.fixture(scope="module")
def case():
    return Case().replace(friction={"law": "none"}, wear={"mesh_level": 5})


def _rhs_force(sim, t, e):
    """Contact force vector [N] on the head that the compiled RHS sees at (t, e, ė = 0)."""
    ctx = sim.context(np.zeros((1, N_COLUMNS)))
    y = np.concatenate([e, np.zeros(3)])
    head_rhs(t, y, ctx, np.zeros(6))
    st = sim.scratch.state[0]
    return -st["normal_force_N"] * sim.scratch.normal.copy()


def _check_against_solver(case, gait, head, cup, kin, solver, picks):
    # the table as the runner builds it for the dynamics
    table = worn_table(build_table(solver, kin, rows=TABLE_ROWS, gradient=False))
    sim = Simulation(case, gait, head, cup, table=table, compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    errors = []
    for j in picks:
        n, f = kin.normal[j], float(kin.force_N[j])
        solver._warm = None
        solver._reach = None
        solver.tol = 1e-6
        for _ in range(2):
            _, _, e = solver.solve(n, kin.rotation[j], f)
        force = _rhs_force(sim, float(kin.time_s[j]), e)
        # the solver's resultant on the head is −F n
        errors.append(np.linalg.norm(force + f * n) / f)
    return np.array(errors)


@pytest.mark.slow
def test_rhs_force_matches_the_solver_on_a_worn_geometry(case, iso_gait):
    head, cup = surfaces_for(case)
    quasistatic_running_in(case, iso_gait, 0.6, samples=50, cells=32, surfaces=(head, cup))
    assert cup.linear_m > 1e-6  # conformed enough for Hertz on c_eff to be wrong
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32)
    loaded = np.flatnonzero(kin.force_N > 200.0)
    picks = loaded[3::19]  # between the table's rows (every 8th of these 200)
    errors = _check_against_solver(case, iso_gait, head, cup, kin, solver, picks)
    print("RHS vs solver, worn:", np.round(errors * 100, 2), "%")
    assert errors.max() < 0.02, errors
    # the old law (Hertz on the point-wise enlarged clearance) is far off there
    sim = Simulation(case, iso_gait, head, cup, compile_now=False)
    j = picks[len(picks) // 2]
    f = float(kin.force_N[j])
    _, _, e = solver.solve(kin.normal[j], kin.rotation[j], f)
    old = np.linalg.norm(_rhs_force(sim, float(kin.time_s[j]), e))
    assert abs(old / f - 1.0) > 0.1


@pytest.mark.slow
def test_unworn_table_reproduces_hertz(case, iso_gait):
    head, cup = surfaces_for(case)
    kin = CycleKinematics.quasistatic(iso_gait, 100, case.geometry.radial_clearance_m)
    # the default contact grid: Hertz's δ within 0.3 % (tests/test_halfspace.py)
    solver = SolvedWear(case, head, cup, cells=case.wear.contact_grid_cells)
    sim = Simulation(case, iso_gait, head, cup, table=worn_table(build_table(solver, kin,
                                                                             rows=20)),
                     compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    hertz = HertzContact.from_case(case)
    c = case.geometry.radial_clearance_m
    for j in np.flatnonzero(kin.force_N > 200.0)[::9]:
        n, f = kin.normal[j], float(kin.force_N[j])
        e = n * (c + float(hertz.penetration(f)))
        force = _rhs_force(sim, float(kin.time_s[j]), e)
        # the solver's unworn approach on the exact sphere-in-sphere gap is up to 2 %
        # above Hertz's paraboloid δ = a²/R* at 3 kN (the same at 96 cells: not the
        # grid), so at Hertz's δ the table's force is up to 2.8 % below K δ^1.5
        assert np.linalg.norm(force) == pytest.approx(f, rel=0.03, abs=0)
        assert force @ n / np.linalg.norm(force) == pytest.approx(-1.0, abs=1e-9)


def test_a_degenerate_row_is_repaired_to_a_bounded_law():
    """Approaches that do not grow with the load (or are <= 0) would divide by zero in the
    kernel's log-log interpolation or extrapolate without bound: the row is continued with
    F ∝ δ^1.5, and a healthy row is left alone."""
    from hipdyn.wear.calibrated import MAX_LOCAL_EXPONENT, _increasing_log_approach

    forces = np.array([300.0, 1000.0, 2000.0, 3000.0])
    healthy = (forces / 3000.0) ** (2.0 / 3.0) * 3e-6
    assert np.array_equal(_increasing_log_approach(healthy, forces), np.log(healthy))
    bad = np.array([1e-6, 1e-6, -2e-7, 1.0000001e-6])
    ld = _increasing_log_approach(bad, forces)
    slopes = np.diff(np.log(forces)) / np.diff(ld)
    assert np.all(np.diff(ld) > 0) and np.all(slopes <= MAX_LOCAL_EXPONENT + 1e-12)
    assert slopes[0] == pytest.approx(1.5, rel=1e-12, abs=0)


def test_table_row_with_equal_levels_does_not_divide_by_zero():
    from hipdyn.contact.table_law import _row_force

    levels = 3
    row = np.zeros(12 + 2 * levels)
    row[0:3] = [0.0, 1.0, 0.0]
    row[12:15] = np.log([1e-6, 1e-6, 1e-6])     # three levels at one approach
    row[15:18] = np.log([100.0, 200.0, 300.0])
    force, d = _row_force(row, levels, 2e-6, 0.0, 1.0, 0.0)
    assert d == pytest.approx(2e-6, rel=1e-12, abs=0)
    assert force == pytest.approx(300.0, rel=1e-12, abs=0)
