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

from hipdyn.contact.gap import tangent_basis
from hipdyn.contact.kernel import effective_clearance
from hipdyn.contact.laws import HertzContact
from hipdyn.contact.rim import CupRim
from hipdyn.contact.table_law import pendulum_curvature, table_contact
from hipdyn.dynamics import head_rhs
from hipdyn.layout import N_COLUMNS, TIMESERIES_COLUMNS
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


def _check_against_solver(case, gait, head, cup, kin, solver, picks, built=None):
    # the table as the runner builds it for the dynamics (or the one already ``built``)
    table = worn_table(built if built is not None else build_table(solver, kin,
                                                                    rows=TABLE_ROWS))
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
        errors.append(np.linalg.norm(force - solver_resultant(solver, n, kin.rotation[j], f))
                      / f)
    return np.array(errors)


def solver_resultant(solver, n, rotation, force_N):
    """The solver's contact force vector [N] on the head placed along n under F = force_N.

    ``Σ p dx²/cos θ · (−u)`` over the grid cells: each cell's projected area dx² is
    dx²/cos θ on the sphere, loaded along its direction u (the solver's load
    condition fixes only the component along n).
    """
    grid, sol, _ = solver.solve(n, rotation, force_N)
    u = grid.directions()
    return -(sol.pressure_Pa.reshape(-1) * grid.dx_m**2 / (u @ grid.normal)) @ u


@pytest.fixture(scope="module")
def worn(case, iso_gait):
    """Head and cup run in 0.6 Mc quasi-statically (a conforming pocket: cup > 1 µm)."""
    head, cup = surfaces_for(case)
    quasistatic_running_in(case, iso_gait, 0.6, samples=50, cells=32, surfaces=(head, cup))
    return head, cup


@pytest.mark.slow
def test_rhs_force_matches_the_solver_on_a_worn_geometry(case, iso_gait, worn):
    head, cup = worn
    assert cup.linear_m > 1e-6  # conformed enough for Hertz on c_eff to be wrong
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32)
    loaded = np.flatnonzero(kin.force_N > 200.0)
    picks = loaded[3::19]  # between the table's rows (every 8th of these 200)
    errors = _check_against_solver(case, iso_gait, head, cup, kin, solver, picks)
    print("RHS vs solver, worn:", np.round(errors * 100, 2), "%")
    # measured 0.8–4.3 %: the tilt of the pocket's resultant (up to 5° here) is in it
    assert errors.max() < 0.05, errors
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
    table = build_table(solver, kin, rows=20)
    sim = Simulation(case, iso_gait, head, cup, table=worn_table(table), compile_now=False)
    # on the unworn pair the contact normal is e/|e| (no pocket): turning the placement
    # turns it alike, J = I (the placement step of SolvedWear._track)
    from hipdyn.wear.calibrated import placement_jacobian

    kin.centre_m = kin.normal * (case.geometry.radial_clearance_m + 2e-6)
    jac = placement_jacobian(table, kin)[kin.force_N > 200.0]
    assert np.abs(jac - np.eye(2)).max() < 0.02, np.abs(jac - np.eye(2)).max()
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
        # the unworn sphere's pendulum: stiffness F/|e| (the tangential damping's 1/|e|)
        tb = sim.table
        curvature = pendulum_curvature(float(kin.time_s[j]), tb.period_s, *e, *n, tb.phase_s,
                                       tb.rows, tb.levels, tb.cells)
        assert curvature * np.linalg.norm(e) == pytest.approx(1.0, rel=0.02, abs=0)


def test_a_degenerate_row_is_repaired_to_a_bounded_law():
    """Approaches that do not grow with the load (or are <= 0) would divide by zero in the
    kernel's log-log interpolation or extrapolate without bound: such a level is continued
    at the stiffest exponent allowed, never softer; a healthy row is left alone, and so is
    a steep one (a conforming liner pocket, F ∝ (δ − δ₀), whose exponents reached 13)."""
    from hipdyn.wear.calibrated import MAX_LOCAL_EXPONENT, _increasing_log_approach

    forces = np.array([300.0, 1000.0, 2000.0, 3000.0])
    healthy = (forces / 3000.0) ** (2.0 / 3.0) * 3e-6
    assert np.array_equal(_increasing_log_approach(healthy, forces), np.log(healthy))
    # F = k (δ − δ₀) with δ₀ = 30 µm and 3 kN at 69 µm: local exponents 5.1 down to 1.9
    pocket = 30e-6 + 39e-6 * forces / 3000.0
    assert np.array_equal(_increasing_log_approach(pocket, forces), np.log(pocket))
    bad = np.array([1e-6, 1e-6, -2e-7, 1.0000001e-6])
    ld = _increasing_log_approach(bad, forces)
    slopes = np.diff(np.log(forces)) / np.diff(ld)
    assert np.all(np.diff(ld) > 0) and np.all(slopes <= MAX_LOCAL_EXPONENT * (1 + 1e-12))
    assert slopes[0] == pytest.approx(MAX_LOCAL_EXPONENT, rel=1e-12, abs=0)


@pytest.mark.slow
def test_table_follows_the_solver_off_its_calibration_path(case, iso_gait, worn):
    """Issue 23 item 1: the force is right where friction takes the head, not only on the
    measured path: head placed 4–12° off each row's direction under the row's force.

    A direction-blind law (the reach and the curve of the row's own direction, what the
    dynamics read before) is far off there: the pocket's walls are nearer off the path
    and the pair conforms less.  Measured on this 0.6-Mc pocket: the table 1.4–10.4 %
    (median 4.7 %), the direction-blind law 3–59 % (median 14 %); on the founding cup
    worn 2 Mc with friction, 2–14 % against 44–100 % (scratch measurement, the note of
    issue 23).
    """
    from dataclasses import replace

    from hipdyn.contact.gap import tangent_basis
    from hipdyn.wear.calibrated import MAP_HALF_RANGE, build_table
    from hipdyn.wear.solved import MIN_FORCE_N

    head, cup = worn
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32)
    rows = 20
    table = build_table(solver, kin, rows=rows)
    k = table.reach_map_m.shape[1] // 2
    blind = replace(table, reach_map_m=np.broadcast_to(
        table.reach_map_m[:, k:k + 1, k:k + 1], table.reach_map_m.shape).copy(),
        log_scale_map=np.zeros_like(table.log_scale_map))
    loaded = np.flatnonzero(kin.force_N > MIN_FORCE_N)
    pick = loaded[np.linspace(0, len(loaded) - 1, rows).round().astype(int)]
    rng = np.random.default_rng(11)
    ours, theirs = [], []
    for j in pick[kin.force_N[pick] > 1000.0][::2]:
        n0, f, rot = kin.normal[j], float(kin.force_N[j]), kin.rotation[j]
        t1, t2 = tangent_basis(n0)
        for angle in np.radians([4.0, 8.0, 12.0]):
            assert np.tan(angle) < MAP_HALF_RANGE
            az = rng.uniform(0.0, 2.0 * np.pi)
            n = np.cos(angle) * n0 + np.sin(angle) * (np.cos(az) * t1 + np.sin(az) * t2)
            solver._warm = None
            solver._reach = None
            solver.tol = 1e-6
            _, _, e = solver.solve(n, rot, f)
            want = solver_resultant(solver, n, rot, f)
            size = np.linalg.norm(want)
            ours.append(np.linalg.norm(table.force(kin.time_s[j], e) - want) / size)
            theirs.append(np.linalg.norm(blind.force(kin.time_s[j], e) - want) / size)
    ours, theirs = np.array(ours), np.array(theirs)
    print("off path, vector error: table", np.round(ours * 100, 1), "% direction-blind",
          np.round(theirs * 100, 1), "%")
    assert np.median(ours) < 0.06 and ours.max() < 0.15, ours
    assert np.median(theirs) > 2.5 * np.median(ours) and theirs.max() > 0.3


def test_reach_map_is_the_exact_touching_reach(case, iso_gait):
    """``s(n) = min C(u)/(n·u)`` against the exact iterative touching reach, on a dimpled cup."""
    from hipdyn.wear.calibrated import _touching_reach, map_directions, reach_map

    head, cup = surfaces_for(case)
    # a smooth 3 µm dimple on the cup about the peak-load direction (no run needed)
    kin = CycleKinematics.quasistatic(iso_gait, 50, case.geometry.radial_clearance_m)
    j = int(np.argmax(kin.force_N))
    n0 = kin.normal[j]
    cup.add_depth(3e-6 * np.exp(-((1.0 - cup.directions @ n0) / 0.01)))
    solver = SolvedWear(case, head, cup, cells=32)
    grids = (cup.derived()["grid"], head.derived()["grid"])
    s = reach_map(solver, n0, kin.rotation[j], grids)
    dirs = map_directions(n0)
    c = case.geometry.radial_clearance_m
    assert s.max() - s.min() > 1e-6          # the dimple shows in the map
    for i, jj in ((4, 4), (4, 6), (2, 5), (7, 1), (0, 8), (5, 3)):
        exact = _touching_reach(solver, dirs[i, jj], kin.rotation[j], grids, c)
        assert s[i, jj] == pytest.approx(exact, abs=3e-8, rel=0), (i, jj)


def test_curve_integral_is_the_area_under_the_curve():
    """Ψ(δ_k) in closed form on the power-law segments against quadrature, and the compiled
    Ψ between and beyond the levels likewise."""
    from hipdyn.contact.table_law import CURVE, curve
    from hipdyn.wear.calibrated import curve_integrals

    ld = np.log(np.array([0.3e-6, 0.6e-6, 1.1e-6, 2.0e-6, 2.6e-6]))
    lf = np.log(np.array([150.0, 420.0, 1000.0, 2400.0, 3500.0]))
    psi = curve_integrals(ld, lf)
    row = np.zeros(CURVE + 15)
    row[CURVE:CURVE + 5], row[CURVE + 5:CURVE + 10], row[CURVE + 10:CURVE + 15] = ld, lf, psi
    for x in (0.1e-6, 0.3e-6, 0.8e-6, 2.0e-6, 3.5e-6):
        grid = np.geomspace(1e-14, x, 20001)
        f = np.array([curve(row, 5, v)[0] for v in grid])
        assert curve(row, 5, x)[1] == pytest.approx(np.trapezoid(f, grid), rel=1e-5, abs=0), x
    # Hertz F = K δ^1.5 on every segment: Ψ = K δ^2.5 / 2.5
    d = np.array([0.5e-6, 1e-6, 2e-6])
    k = 5e12
    assert curve_integrals(np.log(d), np.log(k * d**1.5)) == pytest.approx(
        k * d**2.5 / 2.5, rel=1e-12, abs=0)


def _peak_row_placement(case, iso_gait):
    """Unworn pair, quasi-static kinematics: (kin, solver, the peak row j, its n, a tangent)."""
    from hipdyn.contact.gap import tangent_basis

    head, cup = surfaces_for(case)
    kin = CycleKinematics.quasistatic(iso_gait, 50, case.geometry.radial_clearance_m)
    solver = SolvedWear(case, head, cup, cells=32)
    j = int(np.argmax(kin.force_N))
    n0 = kin.normal[j].copy()
    return kin, solver, j, n0, tangent_basis(n0)[0]


def test_a_placement_steps_towards_the_load_direction(case, iso_gait):
    """On the unworn pair the resultant lies along the placement n (r = n, J = I), so one
    step moves n by TRACK_GAIN of its angle to the load, about the right axis."""
    from hipdyn.wear.solved import TRACK_GAIN

    kin, solver, j, n0, t1 = _peak_row_placement(case, iso_gait)
    angle = 0.008                   # below the step cap
    load = np.cos(angle) * n0 + np.sin(angle) * t1
    kin.load_direction = np.tile(load, (len(kin.time_s), 1))
    grid, sol, _ = solver.solve(n0, kin.rotation[j], float(kin.force_N[j]))
    solver._track(kin, j, grid, sol)
    moved = kin.normal[j]
    assert np.arccos(min(1.0, moved @ n0)) == pytest.approx(TRACK_GAIN * angle, rel=0.03,
                                                            abs=0)
    assert np.cross(n0, moved) @ np.cross(n0, load) > 0.0


def test_an_overshooting_placement_is_damped(case, iso_gait):
    """A step whose residual turned back against the last one halves the row's scale (the
    period-2 flip of placements seen late in 20-Mc runs); one that did not grows it back."""
    from hipdyn.wear.solved import TRACK_GAIN

    kin, solver, j, n0, t1 = _peak_row_placement(case, iso_gait)
    angle = 0.004
    kin.load_direction = np.tile(np.cos(angle) * n0 + np.sin(angle) * t1, (len(kin.time_s), 1))
    kin.step_scale = np.full(len(kin.time_s), 0.5)
    kin.last_step = np.zeros((len(kin.time_s), 2))
    kin.last_step[j] = [-1e-3, 0.0]            # the last step went the other way: overshoot
    grid, sol, _ = solver.solve(n0, kin.rotation[j], float(kin.force_N[j]))
    solver._track(kin, j, grid, sol)
    assert kin.step_scale[j] == pytest.approx(0.25, rel=1e-12, abs=0)
    moved = np.arccos(min(1.0, kin.normal[j] @ n0))
    assert moved == pytest.approx(TRACK_GAIN * 0.25 * angle, rel=0.05, abs=0)
    # the same residual once more, now along the last step: the scale grows by 1.25
    kin.normal[j] = n0
    solver._track(kin, j, grid, sol)
    assert kin.step_scale[j] == pytest.approx(0.3125, rel=1e-12, abs=0)


@pytest.fixture(scope="module")
def rim_pocket(case, iso_gait):
    """Head unworn, cup with a 15 µm pocket about the peak-load direction that runs over
    the rim: as late in a 20-Mc founding run, where the worn pocket's own rim reaches the
    cup's (the load lies 47° from the cup axis, the rim at 84°, the pocket 45° wide).

    Returns (head, cup, quasi-static kinematics, the pocket's centre direction, the unit
    tangent at it pointing to the nearest rim).
    """
    head, cup = surfaces_for(case)
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    p = kin.normal[int(np.argmax(kin.force_N))].copy()
    width, depth = np.radians(45.0), 15e-6
    phi = np.arccos(np.clip(cup.directions @ p, -1.0, 1.0))
    cup.add_depth(np.where(phi < width, depth * (1.0 - (phi / width) ** 2) ** 2, 0.0))
    kin.centre_m = kin.normal * (case.geometry.radial_clearance_m + depth)
    axis = SolvedWear(case, head, cup).rim.axis
    to_rim = -(axis - (axis @ p) * p)
    return head, cup, kin, p, to_rim / np.linalg.norm(to_rim)


@pytest.fixture(scope="module")
def rim_table(case, rim_pocket):
    """(solver, table, rows): the force table on the rim pocket, 8 rows, 32-cell grid."""
    head, cup, kin, _, _ = rim_pocket
    solver = SolvedWear(case, head, cup, cells=32)
    rows = 8
    return solver, build_table(solver, kin, rows=rows), rows


def test_a_run_on_a_table_starts_where_its_contact_begins(case, iso_gait, rim_pocket,
                                                          rim_table):
    """The head starts at rest ``initial_gap_m`` short of the wall along the first load.
    With a table the wall is the table's touching reach: ``c_eff`` (the depths along the
    load added) lies past it wherever the pair first touches off that line (the pocket's
    flank here, 0.3 µm; on the 10.7-Mc founding cup 2.8 µm, 2.2 kN at t = 0, and once a
    re-run thrown out of the pocket and back through it)."""
    head, cup, _, _, _ = rim_pocket
    _, table, _ = rim_table
    sim = Simulation(case, iso_gait, head, cup, table=worn_table(table), compile_now=False)
    e = sim.y[:3]
    size, delta, _, _, _ = table_contact(0.0, table.period_s, *e, *table.arrays(),
                                         table.log_force.shape[1], table.reach_map_m.shape[1],
                                         0.0, 0.0)
    assert size == 0.0
    assert delta == pytest.approx(-case.contact.initial_gap_m, abs=1e-12, rel=0)
    # c_eff along the load is past the reach here: what the start was before
    u = e / np.linalg.norm(e)
    c = effective_clearance(case.geometry.radial_clearance_m, True, sim.depths.cup_m,
                            sim.depths.head_m,
                            np.ascontiguousarray(iso_gait.rotation(0.0).as_matrix()[0]), *u)
    assert c - np.linalg.norm(e) > 0.2e-6 + case.contact.initial_gap_m


def _fine_reach(case, solver, grids, rotation, directions, centre):
    """Brute-force ``min_u C(u)/(n·u)`` [m] on a 600² grid of cup directions (cells of
    0.045 mm), and for each n whether that minimum lies on the rim (within 1° of θ_b)."""
    import math

    from hipdyn.contact.gap import ContactGrid, gap_at_directions

    g = case.geometry
    grid = ContactGrid.around(centre, g.cup_radius_m * math.sin(1.3), 600, g.cup_radius_m)
    u = grid.directions()
    c_u = gap_at_directions(u, np.zeros(3), np.ascontiguousarray(rotation), grids[0],
                            grids[1], g.cup_radius_m, g.head_radius_m, True, solver.rim)
    theta_u = np.degrees(np.arccos(np.clip(u @ solver.rim.axis, -1.0, 1.0)))
    reach, at_rim = [], []
    for n in directions:
        cos = u @ n
        ok = cos > 0.2
        ratio = c_u[ok] / cos[ok]
        k = int(np.argmin(ratio))
        reach.append(ratio[k])
        at_rim.append(abs(theta_u[ok][k] - np.degrees(solver.rim.half_angle_rad)) < 1.0)
    return np.array(reach), np.array(at_rim)


def test_the_touching_reach_is_exact_at_the_rim(case, rim_pocket):
    """Where the head presses on the rim of a pocket that runs over the cup's rim, the reach
    map and the iterative touching reach are the true minimum of the gap: refined across
    the sphere-to-edge kink they were up to 3 µm (map) and 3.6 µm (iterative) short here,
    10 µm on the 20-Mc founding cup, which made the table soft and sank the head 13 µm at
    3 kN.  Measured with the fix: the map within 0.14 µm of a 600² brute force (whose own
    cells give ~0.03 µm), the iterative reach 0.01 µm below to 0.21 µm above it."""
    import math

    from hipdyn.wear.calibrated import _touching_reach, map_directions, reach_map

    head, cup, kin, p, to_rim = rim_pocket
    solver = SolvedWear(case, head, cup, cells=32)
    grids = (cup.derived()["grid"], head.derived()["grid"])
    rot = kin.rotation[int(np.argmax(kin.force_N))]
    errors, rim_minima = [], 0
    for tilt in np.radians([0.0, 5.0, 10.0]):
        n0 = math.cos(tilt) * p + math.sin(tilt) * to_rim
        dirs = map_directions(n0)
        s = reach_map(solver, n0, rot, grids)
        fine, at_rim = _fine_reach(case, solver, grids, rot, dirs.reshape(-1, 3), n0)
        errors.append(s.reshape(-1) - fine)
        rim_minima += int(at_rim.sum())
        for i, j in ((4, 4), (4, 8), (8, 4), (0, 4), (4, 0), (8, 8), (0, 0)):
            # on the solver's own grid (32 cells of 0.3 mm here) a minimum at the kink keeps
            # its bare sample, above the true one by up to the gap's fall over the cell
            # towards the rim (measured up to 0.21 µm); never below it (the bug)
            over = _touching_reach(solver, dirs[i, j], rot, grids, s[i, j]) - fine[i * 9 + j]
            assert -5e-8 < over < 3e-7, (tilt, i, j, over)
    errors = np.concatenate(errors)
    # the probe reaches the kink: many map directions touch first on the rim
    assert rim_minima >= 20, rim_minima
    # 0.2 µm: a fifth of the elastic approach at 3 kN on such a pocket (1.2 µm)
    assert np.abs(errors).max() < 2e-7, np.abs(errors).max()


def test_table_follows_the_solver_at_the_rim(case, rim_pocket, rim_table):
    """Issue 23, the late force spikes: 0–12° from the pocket towards the rim (the patch
    crossing it), under each loaded row's force, the table puts the head where the
    solver does.  The error that matters is the placement: how much deeper or shallower
    than the solver's the table carries the same force along the same direction (the
    elastic approach is 1.2–3.3 µm here).

    Measured: placement median 0.12 µm, max 0.33 µm; vector error median 8 %, max 32 %
    (where the rim cuts the patch).  Before 2026-12-23 (refinement across the kink, λ on
    a 24-cell grid): median 0.42 µm, max 2.1 µm, too deep towards the rim (the head sank
    into the soft law); λ on the coarse grid alone: max 2.1 µm.
    """
    import math

    from scipy.optimize import brentq

    from hipdyn.wear.solved import MIN_FORCE_N

    _, _, kin, p, to_rim = rim_pocket
    solver, table, rows = rim_table
    side = np.cross(p, to_rim)
    loaded = np.flatnonzero(kin.force_N > MIN_FORCE_N)
    pick = loaded[np.linspace(0, len(loaded) - 1, rows).round().astype(int)]
    placement, vector = [], []
    for j in pick[kin.force_N[pick] > 1000.0]:
        f, rot, t = float(kin.force_N[j]), kin.rotation[j], kin.time_s[j]
        for angle in np.radians([0.0, 4.0, 8.0, 12.0]):
            for az in np.radians([-30.0, 0.0, 30.0]):
                d = math.cos(az) * to_rim + math.sin(az) * side
                n = math.cos(angle) * p + math.sin(angle) * d
                solver._warm = None
                solver._reach = None
                solver.tol = 1e-6
                _, _, e = solver.solve(n, rot, f)
                want = solver_resultant(solver, n, rot, f)
                vector.append(np.linalg.norm(table.force(t, e) - want) / np.linalg.norm(want))
                r = float(np.linalg.norm(e))
                # the table's distance along e/|e| at which it carries the solver's force
                at = brentq(lambda x: np.linalg.norm(table.force(t, x * e / r)) - f,  # noqa: B023
                            r - 8e-6, r + 8e-6, xtol=1e-12)
                placement.append(at - r)
    placement, vector = np.abs(placement), np.array(vector)
    print("at the rim: placement error [µm]", np.round(placement * 1e6, 2),
          "vector error [%]", np.round(vector * 100, 1))
    assert np.median(placement) < 0.2e-6 and placement.max() < 0.6e-6, placement.max()
    assert np.median(vector) < 0.12, np.median(vector)


def test_the_load_a_placement_steers_to_is_the_vibration_mean():
    """With friction the dynamics' contact normal swings with the stick-slip vibration (up
    to 20° off its 11-ms mean on the 20-Mc founding run); the solver's placements steer to
    the normal force averaged over the vibration, so a re-run that samples another phase
    of it does not move them.  A slow turn (the gait's, 20° per second) passes through."""
    from hipdyn.wear.kinematics import LOAD_SMOOTHING_S, mean_normal_force

    t = np.arange(1, 1001) * 1e-3                       # one 1-s cycle at 1-ms rows
    slow = np.radians(20.0) * np.sin(2.0 * np.pi * t)   # the quasi-steady direction
    # a 400 Hz swing of ±10° (2.5 rows per period: aliased by the 1-ms rows, as in a run)
    swing = np.radians(10.0) * np.sin(2.0 * np.pi * 400.0 * t + 0.3)
    angle = slow + swing
    force = 3000.0 * np.column_stack([np.sin(angle), np.cos(angle), np.zeros_like(t)])
    mean = mean_normal_force(force, t)
    got = np.arctan2(mean[:, 0], mean[:, 1])
    # the swing's average over the window is a few per cent of its amplitude (0.5° of
    # 10° measured); the slow turn's curvature over 11 ms is 1e-3 of 20° (below 0.02°)
    assert np.degrees(np.abs(got - slow)).max() < 1.0
    assert np.degrees(np.abs(angle - slow)).max() > 9.0        # what the rows carried
    smooth = 3000.0 * np.column_stack([np.sin(slow), np.cos(slow), np.zeros_like(t)])
    assert np.degrees(np.abs(np.arctan2(*mean_normal_force(smooth, t)[:, :2].T) - slow)
                      ).max() < 0.02
    assert LOAD_SMOOTHING_S * 400.0 > 3.0                     # several vibration periods


def _table_cycle(case, gait, head, cup, table, zeta_t=None, friction="stribeck",
                 stick="elastic"):
    """One warm-up and one measured cycle on the worn table: (peak force / peak load, RHS)."""
    contact = {} if zeta_t is None else {"tangential_damping_ratio": zeta_t}
    run = case.replace(friction={"law": friction, "stick": stick}, contact=contact)
    sim = Simulation(run, gait, head, cup, table=table)
    sim.run_cycle()
    r = sim.run_cycle()
    force = r.rows[:, TIMESERIES_COLUMNS.index("contact_force_N")]
    return (float(force.max()) / gait.peak_force_N(),
            r.counters["rhs_evaluations"])


@pytest.mark.slow
def test_a_friction_cycle_on_a_worn_cup_stays_at_the_load(case, iso_gait, worn):
    """With friction (Stribeck 0.1/0.065) on the worn pocket, the default tangential damping
    keeps the peak contact force at the load and the step count at the frictionless
    cycle's: the head's stick-slip vibration, which the simulator evidence does not show
    for a lubricated ceramic bearing (docs/model.md, "Tangential damping"), is damped out.
    With the old ζ_t = 0.01 the same cycle vibrates: it costs several times the steps."""
    head, cup = worn
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)
    table = worn_table(build_table(SolvedWear(case, head, cup, cells=32), kin, rows=TABLE_ROWS))
    peak, rhs = _table_cycle(case, iso_gait, head, cup, table)
    peak0, rhs0 = _table_cycle(case, iso_gait, head, cup, table, friction="none")
    print(f"friction: peak {peak:.4f} x load, RHS {rhs}; frictionless {peak0:.4f}, {rhs0}")
    assert peak <= 1.02 and peak0 <= 1.02
    assert rhs <= 1.5 * rhs0
    _, rhs_light = _table_cycle(case, iso_gait, head, cup, table, zeta_t=0.01)
    print(f"zeta_t 0.01: RHS {rhs_light}")
    assert rhs_light > 2.0 * rhs0       # the vibration the default damps (the test's reach)


def _xlpe_pocket():
    """The mop-xlpe case and its liner as a 5.5-Mc frictionless run left it (wear 81 µm,
    creep 119 µm), with that run's last measured head-centre directions and forces every
    10 ms.

    ``tests/data/xlpe_pocket_5p5Mc.npz`` was written by hipdyn itself (``hipdyn run
    --couple mop-xlpe --friction none --mc 10`` with the table's fixes of 2026-12-24: the
    geometry before its 5.49-Mc re-run of the dynamics; cup depths as float32).
    """
    from pathlib import Path

    data = np.load(Path(__file__).parent / "data" / "xlpe_pocket_5p5Mc.npz")
    case = Case().replace(material={"couple": "mop-xlpe"}, friction={"law": "none"})
    head, cup = surfaces_for(case)
    assert len(cup.depth_m) == len(data["cup_depth_m"])
    cup.depth_m = data["cup_depth_m"].astype(float)
    cup.creep_depth_m = data["cup_creep_depth_m"].astype(float)
    m = len(data["time_s"])
    kin = CycleKinematics(
        time_s=data["time_s"], dt_s=np.full(m, 1.0 / m), force_N=data["force_N"],
        normal=data["normal"], centre_m=data["centre_m"], velocity_m_per_s=np.zeros((m, 3)),
        rotation=data["rotation"], omega_rad_per_s=np.zeros((m, 3)))
    return case, head, cup, kin


@pytest.fixture(scope="module")
def crept_pocket():
    """The 5.5-Mc mop-xlpe pocket, its solver and the table built on it."""
    case, head, cup, kin = _xlpe_pocket()
    solver = SolvedWear(case, head, cup, cells=48)
    return case, head, cup, kin, solver, build_table(solver, kin, rows=TABLE_ROWS)


@pytest.mark.slow
@pytest.mark.xdist_group("crept_pocket")  # one worker builds the pocket's table for both
def test_table_follows_the_solver_on_a_crept_liner_pocket(iso_gait, crept_pocket):
    """On a crept, worn cross-linked liner the first touch is the pocket's shoulder and the
    bulk of the pocket comes into contact tens of µm later: the solver's force–approach
    law, measured from the touching reach, is as steep as F ∝ δ^13 there.

    Until 2026-12-24 (a) a level steeper than δ^4 was continued with Hertz's δ^1.5: the
    table's approach at the peak load came out 3–4× the solver's, the dynamics carried the
    load 280 µm deeper than the solver places the head, and the head snapped between
    pockets (peak forces 1.1–1.17× the load); (b) λ was solved on every second map node
    only, and the table's force at the solver's placement was 13–70 % (vector error) off
    the solver's resultant on this pocket.  Measured now: 5–22 % (the pocket's walls tilt
    the resultant 20–27° off the head-centre direction here).
    """
    from hipdyn.wear.calibrated import MAP_CELLS, MAX_LOCAL_EXPONENT

    case, head, cup, kin, solver, table = crept_pocket
    exponents = np.diff(table.log_force, axis=1) / np.diff(table.log_approach, axis=1)
    # the pocket is steep (what the old cap of 4 mangled) yet within the cap
    assert exponents.max() > 4.5 and exponents.max() < MAX_LOCAL_EXPONENT, exponents.max()
    # the curve's top level is the solver's own approach (it was 3-4x that, repaired)
    k = int(np.argmax(exponents.max(axis=1)))
    j = int(np.argmin(np.abs(np.mod(kin.time_s, table.period_s) - table.phase_s[k])))
    solver._warm = None
    solver._reach = s = float(table.reach_map_m[k][MAP_CELLS // 2, MAP_CELLS // 2])
    _, _, e = solver.solve(table.normal[k], kin.rotation[j], float(np.exp(table.log_force[k][-1])))
    assert np.exp(table.log_approach[k][-1]) == pytest.approx(np.linalg.norm(e) - s, rel=0.02,
                                                               abs=0)
    loaded = np.flatnonzero(kin.force_N > 1000.0)
    errors = _check_against_solver(case, iso_gait, head, cup, kin, solver, loaded[1::6],
                                   built=table)
    print("RHS vs solver, crept xlpe pocket:", np.round(errors * 100, 2), "%")
    assert np.median(errors) < 0.15 and errors.max() < 0.25, errors
    _check_pendulum(kin, worn_table(table), loaded[1::6], solver)


def _check_pendulum(kin, tb, picks, solver):
    """The table's pendulum stiffness (what the tangential damping is critical for) is its
    own force's tangential derivative, and a conforming pocket's is several times the
    sphere's ``F/|e|``: measured on the 5.5-Mc pocket 15–110 µm of pendulum length
    against |e| = 310–335 µm (the solver's, from tangentially turned placements: 35–100 µm)."""
    lengths = []
    for j in picks:
        t, f = float(kin.time_s[j]), float(kin.force_N[j])
        solver._warm = None
        solver._reach = None
        _, _, e = solver.solve(kin.normal[j], kin.rotation[j], f)
        size, _, *m = table_contact(t, tb.period_s, *e, tb.phase_s, tb.rows, tb.levels, tb.cells,
                                    0.0, 0.0)
        m = np.array(m)
        curvature = pendulum_curvature(t, tb.period_s, *e, *m, tb.phase_s, tb.rows, tb.levels,
                                       tb.cells)
        # an independent central difference of the table's force along two tangents of m
        tangents = tangent_basis(m)
        columns = []
        for u in tangents:
            plus = table_contact(t, tb.period_s, *(e + 3e-7 * u), tb.phase_s, tb.rows,
                                 tb.levels, tb.cells, 0.0, 0.0)
            minus = table_contact(t, tb.period_s, *(e - 3e-7 * u), tb.phase_s, tb.rows,
                                  tb.levels, tb.cells, 0.0, 0.0)
            columns.append((plus[0] * np.array(plus[2:]) - minus[0] * np.array(minus[2:]))
                           / 6e-7 / size)
        block = np.array([[w @ c for c in columns] for w in tangents])
        top = np.linalg.eigvalsh(0.5 * (block + block.T)).max()
        if top <= 0.0:
            assert curvature == 0.0
            continue
        # (one-sided probes of 0.01 µm against a central block of 0.3 µm: 6 % apart)
        assert curvature == pytest.approx(top, rel=0.1, abs=0)
        lengths.append(1.0 / curvature / np.linalg.norm(e))
    print("pendulum length / |e| on the crept pocket:", np.round(lengths, 3))
    assert max(lengths) < 0.5, lengths


@pytest.mark.slow
@pytest.mark.xdist_group("crept_pocket")
def test_a_friction_cycle_on_the_crept_pocket_costs_the_frictionless_steps(iso_gait,
                                                                           crept_pocket):
    """On the crept liner the head sticks at the motion reversals and rolls with the cup.

    With the regularised stick (the default until 2026-12-24) its viscous slope µF/v_ε held
    the steps to a few µs there, and the pocket's own pendulum mode (4 kHz; the tangential
    damping was set for the sphere's, ζ ≈ 0.16 on it) was excited by the friction: the
    10-Mc friction run cost 1.98× the frictionless RHS evaluations.  The elastic stick
    with the table's pendulum in the damping costs what the frictionless cycle costs, and
    keeps the peak force at the load."""
    case, head, cup, _, _, built = crept_pocket
    table = worn_table(built)
    peak, rhs = _table_cycle(case, iso_gait, head, cup, table)
    peak0, rhs0 = _table_cycle(case, iso_gait, head, cup, table, friction="none")
    _, rhs_regularised = _table_cycle(case, iso_gait, head, cup, table, stick="regularised")
    print(f"crept pocket: friction peak {peak:.4f} x load, RHS {rhs}; frictionless {peak0:.4f}, "
          f"{rhs0}; regularised stick RHS {rhs_regularised}")
    assert peak <= 1.02 and peak0 <= 1.02
    assert rhs <= 1.2 * rhs0
    assert rhs_regularised > 1.3 * rhs       # the stick the elastic spring replaces


def test_a_table_is_the_same_on_one_thread_and_on_three(case, rim_pocket, monkeypatch):
    """The rows are independent: one thread and three (more than this machine's two
    cores, so rows finish out of order) give the same table to the last bit, the same
    solve count, and the solver keeps the widest grid any row grew to."""
    head, cup, kin, _, _ = rim_pocket
    built = {}
    for threads in ("1", "3"):
        monkeypatch.setenv("HIPDYN_THREADS", threads)
        solver = SolvedWear(case, head, cup, cells=32)
        # a grid too narrow for the rows' contacts: each row grows it
        solver.half_width *= 0.4
        narrow = solver.half_width
        table = build_table(solver, kin, rows=7)
        built[threads] = (table, solver.solves, solver.half_width)
    (one, n1, w1), (three, n3, w3) = built["1"], built["3"]
    for name in ("phase_s", "normal", "log_approach", "log_force", "reach_map_m",
                 "log_scale_map"):
        np.testing.assert_array_equal(getattr(one, name), getattr(three, name), err_msg=name)
    assert n1 == n3 > 7 * 32
    assert w1 == w3 > narrow


def _hertz_table(normals, stiffness, reach_m, period=1.0):
    """A synthetic table of Hertz rows ``F = K δ^1.5`` with a constant reach (one, or one
    per row) and λ = 1, one row per unit direction in ``normals`` at phases spread over
    the period."""
    from hipdyn.wear.calibrated import MAP_CELLS, MAP_HALF_RANGE, MAP_STRETCH, WornContactTable

    m = len(normals)
    d = np.geomspace(0.2e-6, 5e-6, 7)
    normals = np.array([np.asarray(n, float) / np.linalg.norm(n) for n in normals])
    return WornContactTable(
        np.arange(m) * period / m, normals, np.array([tangent_basis(n) for n in normals]),
        np.tile(np.log(d), (m, 1)), np.tile(np.log(stiffness * d**1.5), (m, 1)),
        np.broadcast_to(np.reshape(reach_m, (-1, 1, 1)), (m, MAP_CELLS, MAP_CELLS)).copy(),
        np.zeros((m, MAP_CELLS, MAP_CELLS)),
        MAP_HALF_RANGE, MAP_STRETCH, period)


def _turned(n, degrees):
    """The unit direction ``degrees`` off n, turned about n's first tangent's normal."""
    t1 = tangent_basis(n)[0]
    a = np.radians(degrees)
    return np.cos(a) * np.asarray(n) + np.sin(a) * t1


def test_beyond_its_map_a_row_passes_to_the_base_law():
    """Inside its map a row is the table alone, whatever the base law; beyond twice the
    map's half range it is the base law, Hertz on the worn clearance along e/|e|; between,
    the force is continuous and still the gradient of the blended potential."""
    k, reach, base_reach = 5e11, 50e-6, 49e-6
    n0 = np.array([0.0, 1.0, 0.0])
    tb = _hertz_table([n0, -n0], k, reach, period=2.0)
    half = float(tb.half_range)

    def at(degrees, radius=reach + 3e-6, base=True):
        e = radius * _turned(n0, degrees)
        return e, tb.force(0.0, e, k if base else 0.0, base_reach)

    # inside the map (its border at atan(A) = 19.3°): the base does not enter
    for deg in (0.0, 10.0, np.degrees(np.arctan(half)) - 0.1):
        e, f = at(deg)
        np.testing.assert_array_equal(f, at(deg, base=False)[1])
        assert np.linalg.norm(f) == pytest.approx(k * 3e-6**1.5, rel=1e-9, abs=0)
    # beyond 2A (35°) and on the far side: the base law exactly
    for deg in (np.degrees(np.arctan(2 * half)) + 0.1, 50.0, 75.0, 120.0):
        e, f = at(deg)
        db = np.linalg.norm(e) - base_reach
        np.testing.assert_allclose(f, -k * db**1.5 * e / np.linalg.norm(e), rtol=1e-12,
                                   atol=0)
        assert np.linalg.norm(at(deg, base=False)[1]) == 0.0
    # continuous across both borders of the fade band, and conservative inside it
    for deg in (np.degrees(np.arctan(half)), np.degrees(np.arctan(2 * half))):
        lo, hi = at(deg - 1e-6)[1], at(deg + 1e-6)[1]
        assert np.linalg.norm(hi - lo) < 1e-5 * np.linalg.norm(lo), deg
    t2 = tangent_basis(n0)[1]
    for deg, axis in ((22.0, None), (27.0, None), (32.0, None), (-27.0, None), (27.0, t2),
                      (-22.0, t2)):
        if axis is None:
            e, f = at(deg)
        else:
            a = np.radians(deg)
            e = (reach + 3e-6) * (np.cos(a) * n0 + np.sin(a) * axis)
            f = tb.force(0.0, e, k, base_reach)
        h = 1e-10
        grad = np.array([(tb.potential(0.0, e + h * u, k, base_reach)
                          - tb.potential(0.0, e - h * u, k, base_reach)) / (2 * h)
                         for u in np.eye(3)])
        assert np.linalg.norm(f + grad) < 2e-4 * np.linalg.norm(f), deg


def test_in_the_fade_band_the_kernel_carries_the_blend_where_only_one_part_touches(iso_gait):
    """Between A and 2A off its rows, a head that the base law touches but the rows' reach
    (8 µm further out) does not: the blend's approach counted only where positive, so the
    compiled RHS gives the table's blended force, on both sides of the map and along
    both of its axes (a negative blend of the two approaches gated the force off: 0 N
    from 20° to 29°, then 2 kN at 30°), and continuously across the band."""
    case = Case().replace(friction={"law": "none"})
    k = HertzContact.from_case(case).stiffness
    c = case.geometry.radial_clearance_m
    # about the cup's pole, so that 36° off it the head stays clear of the rim's blend band
    n0 = CupRim.of(case.geometry).axis
    tb = _hertz_table([n0, n0], k, c + 8e-6)
    half = float(tb.half_range)
    sim = Simulation(case, iso_gait, table=worn_table(tb), compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    t1, t2 = tangent_basis(n0)
    lo, hi = np.degrees(np.arctan(half)), np.degrees(np.arctan(2 * half))
    for axis in (t1, -t1, t2, -t2):
        forces = []
        for deg in np.linspace(lo + 0.05, hi + 0.5, 23):
            a = np.radians(deg)
            e = (c + 3e-6) * (np.cos(a) * n0 + np.sin(a) * axis)
            expected = tb.force(0.3, e, k, c)
            got = _rhs_force(sim, 0.3, e)
            assert np.linalg.norm(expected) > 0.0
            np.testing.assert_allclose(got, expected, rtol=1e-9,
                                       atol=1e-9 * np.linalg.norm(expected))
            forces.append(np.linalg.norm(got))
        # no jump between neighbours 0.1° apart that the base law's own change would not make
        steps = np.abs(np.diff(forces)) / max(forces)
        assert steps.max() < 0.2, (axis, steps.max())


def test_the_blend_of_a_touching_and_a_free_row_damps_with_its_own_stiffness(iso_gait):
    """Half-way between a row that touches and one that does not, the blend carries half
    the row's force and half its stiffness (the ratio of blended force to blended approach
    is the full row's: the weight cancels).  The kernel's viscous damping reads it."""
    from hipdyn.contact.table_law import table_stiffness
    from hipdyn.wear.calibrated import MAP_CELLS

    case = Case().replace(friction={"law": "none"})
    k = HertzContact.from_case(case).stiffness
    c = case.geometry.radial_clearance_m
    n0 = np.array([0.0, 1.0, 0.0])
    # the second row along the same direction, its reach 5 µm further: it does not touch
    tb = _hertz_table([n0, n0], k, [c, c + 5e-6], period=2.0)
    delta = 2e-6
    e = (c + delta) * n0
    size, approach, *_, stiff = table_stiffness(0.5, 2.0, *e, *tb.arrays(), 7, MAP_CELLS,
                                                 0.0, 0.0)
    f_row = k * delta**1.5
    assert size == pytest.approx(0.5 * f_row, rel=1e-9, abs=0)
    assert approach == pytest.approx(0.5 * delta, rel=1e-9, abs=0)
    assert stiff == pytest.approx(0.5 * 1.5 * f_row / delta, rel=1e-9, abs=0)
    # the kernel: F_N = F_el + 2ζ√m √k_lin δ̇ with the blend's stiffness
    sim = Simulation(case, iso_gait, table=worn_table(tb), compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    ctx = sim.context(np.zeros((1, N_COLUMNS)))
    rate = 0.01
    head_rhs(0.5, np.concatenate([e, rate * n0]), ctx, np.zeros(6))
    zn, chi = sim.params[0]["normal_damping_scale_sqrt_kg"], sim.params[0]["damping_chi"]
    assert zn > 0.0
    expected = 0.5 * f_row * (1.0 + chi * rate) + zn * np.sqrt(stiff) * rate
    assert sim.scratch.state[0]["normal_force_N"] == pytest.approx(expected, rel=1e-9, abs=0)


def test_the_kernel_reads_hertz_on_the_worn_clearance_beyond_the_table(iso_gait):
    """A head centre 60° off every row: the compiled RHS sees Hertz on c_eff(n) (the cup's
    wear along n included), not the no-force the rows alone would give."""
    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 4})
    head, cup = surfaces_for(case)
    n0 = np.array([0.0, 1.0, 0.0])
    k = HertzContact.from_case(case).stiffness
    c = case.geometry.radial_clearance_m
    tb = _hertz_table([n0, n0], k, c)
    n = _turned(n0, 60.0)
    # wear the cup by 1 µm about n, so that c_eff there is c + 1 µm
    cup.add_depth(1e-6 * (cup.directions @ n > 0.8))
    sim = Simulation(case, iso_gait, head, cup, table=worn_table(tb), compile_now=False)
    sim.memory["in_contact"] = True
    sim.memory["impact_velocity_m_per_s"] = 1.0
    r = sim.scratch.rotation
    ceff = effective_clearance(c, True, sim.depths.cup_m, sim.depths.head_m, r, *n)
    assert ceff == pytest.approx(c + 1e-6, rel=1e-3, abs=0)
    e = (ceff + 2e-6) * n
    force = _rhs_force(sim, 0.3, e)
    np.testing.assert_allclose(force, -k * (2e-6) ** 1.5 * n, rtol=1e-6, atol=0)
