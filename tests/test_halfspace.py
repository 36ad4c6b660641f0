"""Elastic half-space and foundation solvers against closed forms (Love, Hertz, Boussinesq)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hipdyn.contact import halfspace
from hipdyn.contact.gap import ContactGrid, gap_on_grid
from hipdyn.contact.halfspace import HalfSpaceSolver, cold_start, foundation_pressure, love_kernel

E, NU = 380e9, 0.26
ESTAR = 1.0 / (2 * (1 - NU**2) / E)
RH, C = 0.014, 50e-6
RC = RH + C
RSTAR = RH * RC / C
F = 3000.0


def test_love_kernel_closed_forms():
    """Centre of a uniformly loaded square: ∫∫dA/r = 4 dx ln(1+√2); far away: dx²/r."""
    dx = 2e-4
    k = love_kernel(16, dx)
    assert k[0, 0] == pytest.approx(4 * dx * math.log(1 + math.sqrt(2)), rel=1e-12, abs=0)
    assert k[10, 0] == pytest.approx(dx * dx / (10 * dx), rel=2e-3, abs=0)
    assert k[-10, 3] == pytest.approx(dx * dx / math.hypot(10 * dx, 3 * dx), rel=2e-3, abs=0)


def test_unworn_gap_gives_hertz():
    """The exact unworn gap of the founding case (alumina E 380 GPa, ν 0.26, 3 kN) → Hertz."""
    a = (3 * F * RSTAR / (4 * ESTAR)) ** (1 / 3)
    p0 = 3 * F / (2 * math.pi * a * a)
    delta = a * a / RSTAR
    grid = ContactGrid.around([0.0, 1.0, 0.0], 1.6 * a, 64, RC)
    gap = gap_on_grid(grid, np.array([0.0, C, 0.0]), np.eye(3), np.zeros((2, 2)),
                      np.zeros((2, 2)), RC, RH, worn=False)
    # touching at the centre; the nearest cell centres sit dx/√2 off it
    assert 0.0 < gap.min() < grid.dx_m**2 / (2 * RSTAR) * 1.01
    sol = HalfSpaceSolver(64, grid.dx_m, ESTAR).solve(gap - gap.min(), F)
    assert sol.pressure_Pa.sum() * grid.dx_m**2 == pytest.approx(F, rel=1e-9, abs=0)
    assert sol.pressure_Pa.max() == pytest.approx(p0, rel=0.01, abs=0)
    assert sol.approach_m == pytest.approx(delta, rel=0.01, abs=0)
    assert math.sqrt(sol.contact_area_m2 / math.pi) == pytest.approx(a, rel=0.01, abs=0)
    # the pressure follows the ellipsoid p0 √(1 − r²/a²) inside the patch
    x = grid.centres_m()
    r = np.hypot(x[:, None], x[None, :])
    inside = r < 0.8 * a
    expected = p0 * np.sqrt(1 - (r[inside] / a) ** 2)
    assert np.max(np.abs(sol.pressure_Pa[inside] - expected)) < 0.02 * p0


def test_flat_bottomed_region_gives_the_flat_punch():
    """A flat worn region of radius a with steep walls: p = F/(2πa√(a²−r²)), δ = F/(2aE*)."""
    a, n = 3e-3, 96
    dx = 2 * 1.25 * a / n
    x = (np.arange(n) + 0.5) * dx - 1.25 * a
    r = np.hypot(x[:, None], x[None, :])
    gap = np.where(r < a, 0.0, 1e-4)
    sol = HalfSpaceSolver(n, dx, ESTAR).solve(gap, F, tol=1e-7)
    away = r < 0.6 * a
    exact = F / (2 * math.pi * a * np.sqrt(a * a - r[away] ** 2))
    assert np.max(np.abs(sol.pressure_Pa[away] / exact - 1)) < 0.03
    assert sol.approach_m == pytest.approx(F / (2 * a * ESTAR), rel=0.02, abs=0)


def test_sinusoidal_gap_stiffness_is_pi_estar_over_lambda():
    """Full contact with a gap ripple of wavelength λ: pressure ripple E*π/λ per metre of gap.

    This is the feedback stiffness the stability bound of the geometry update uses.
    """
    n, dx = 64, 1e-4
    lam = 16 * dx
    x = (np.arange(n) + 0.5) * dx
    amp = 1e-9
    # a rigid flat punch covering the whole grid carries the load; the ripple rides on it
    ripple = amp * np.cos(2 * math.pi * x / lam)[:, None] * np.ones(n)[None, :]
    solver = HalfSpaceSolver(n, dx, ESTAR)
    flat = solver.solve(np.zeros((n, n)), 1e5, tol=1e-9)
    rip = solver.solve(ripple, 1e5, warm=flat.pressure_Pa, tol=1e-9)
    dp = (rip.pressure_Pa - flat.pressure_Pa)[20:44, 20:44]
    centre = np.cos(2 * math.pi * x[20:44] / lam)
    fit = float(np.sum(dp * centre[:, None]) / np.sum(centre[:, None] ** 2 * np.ones(24)))
    assert -fit / amp == pytest.approx(ESTAR * math.pi / lam, rel=0.05, abs=0)


def test_foundation_on_a_paraboloid():
    """p = K (δ − r²/2R*) carries F = π K R* δ²: δ = √(F/(π K R*))."""
    k_ef, n = 5e13, 96
    delta = math.sqrt(F / (math.pi * k_ef * RSTAR))
    a = math.sqrt(2 * RSTAR * delta)
    dx = 2 * 1.3 * a / n
    x = (np.arange(n) + 0.5) * dx - 1.3 * a
    gap = (x[:, None] ** 2 + x[None, :] ** 2) / (2 * RSTAR)
    sol = foundation_pressure(gap, F, k_ef, dx * dx)
    assert sol.pressure_Pa.sum() * dx * dx == pytest.approx(F, rel=1e-9, abs=0)
    assert sol.approach_m == pytest.approx(delta, rel=0.01, abs=0)
    assert sol.pressure_Pa.max() == pytest.approx(k_ef * delta, rel=0.01, abs=0)


@pytest.mark.parametrize("box", [True, False])
def test_a_warm_start_on_one_cell_grows_to_the_contact(box):
    """A warm field that holds one cell of the contact (a neighbour's field handed on to
    another direction: one of its cells falls in the new contact) must still find the
    whole contact.  With one loaded cell the deformed gap is level over the contact, so
    the conjugate direction is zero, τ = 0, and the overlapping cells entered with
    −τ g = 0: the cell kept the whole load (2.1 kN on 0.16 mm², a 31 µm approach, seen
    on a worn founding cup).  Paraboloid of the founding pair, 3 kN: as a cold solve."""
    n, dx, f = 48, 0.25e-3, 3000.0
    x = (np.arange(n) + 0.5) * dx - 0.5 * n * dx
    r2 = x[:, None] ** 2 + x[None, :] ** 2
    gap = r2 / (2.0 * RSTAR)
    cold = HalfSpaceSolver(n, dx, ESTAR).solve(gap, f, tol=1e-7)
    solver = HalfSpaceSolver(n, dx, ESTAR)
    solver.solve(gap + 2e-6, f)                            # a last solve, for the box's guess
    warm = np.zeros((n, n))
    warm[n // 2 - 6, n // 2 + 5] = 1.0                     # one cell, off the centre
    sol = solver.solve(gap, f, warm=warm, tol=1e-7, box=box)
    assert np.count_nonzero(sol.pressure_Pa) == np.count_nonzero(cold.pressure_Pa)
    assert sol.approach_m == pytest.approx(cold.approach_m, rel=1e-5, abs=0)
    assert sol.pressure_Pa.max() == pytest.approx(cold.pressure_Pa.max(), rel=1e-4, abs=0)


@pytest.mark.parametrize("scale", [0.2, 1.0, 5.0])
def test_a_cold_solve_on_a_guessed_box_is_the_whole_grids(scale):
    """A cold solve's box from an expected approach (the table's λ solves): far too
    small (the box must grow to the contact), about right, or far too large, the
    solution is the whole grid's.  Paraboloid of the founding pair, 3 kN, off centre."""
    n, dx, f = 48, 0.25e-3, 3000.0
    x = (np.arange(n) + 0.5) * dx - 0.5 * n * dx
    gap = ((x[:, None] - 1.2e-3) ** 2 + (x[None, :] + 0.8e-3) ** 2) / (2.0 * RSTAR)
    whole = HalfSpaceSolver(n, dx, ESTAR).solve(gap, f, tol=1e-7)
    solver = HalfSpaceSolver(n, dx, ESTAR)
    sol = solver.solve(gap, f, tol=1e-7, approach_guess_m=scale * whole.approach_m)
    assert np.count_nonzero(sol.pressure_Pa) == np.count_nonzero(whole.pressure_Pa)
    assert sol.approach_m == pytest.approx(whole.approach_m, rel=1e-5, abs=0)
    np.testing.assert_allclose(sol.pressure_Pa, whole.pressure_Pa, rtol=0,
                               atol=1e-4 * whole.pressure_Pa.max())
    # the box was used: the iteration ran on part of the grid (a miss grew it)
    assert (solver.box_misses > 0) == (scale < 0.5)


def test_a_cold_start_is_hertz_field_of_the_expected_approach(monkeypatch):
    """``cold_start`` on the paraboloid of the founding pair at Hertz's approach is
    Hertz's ellipsoid p₀√(1 − r²/a²) (up to scale), and a λ-like solve (tolerance
    5e-2) from it needs fewer FFT convolutions than one from the uniform start, with
    its approach as close to the converged one."""
    n, dx, f = 48, 0.25e-3, 3000.0
    a = (3 * f * RSTAR / (4 * ESTAR)) ** (1 / 3)
    delta = a * a / RSTAR
    x = (np.arange(n) + 0.5) * dx - 0.5 * n * dx
    r2 = x[:, None] ** 2 + x[None, :] ** 2
    gap = r2 / (2.0 * RSTAR)
    start = cold_start(gap, delta)
    ellipsoid = np.sqrt(np.maximum(1.0 - r2 / a**2, 0.0))
    np.testing.assert_allclose(start / start.max(), ellipsoid / ellipsoid.max(), rtol=0,
                               atol=1e-12)
    assert cold_start(gap + 1.0, delta) is None          # nothing below δ/2
    # a conforming pocket off centre (a worn cup's), started from the approach expected
    # within ±30 % (a λ node's against its reference direction's)
    gap = ((x[:, None] - 1.2e-3) ** 2 + (x[None, :] + 0.8e-3) ** 2) / (16.0 * RSTAR)
    gap += 2e-7 * np.cos(x[:, None] / 1e-3) ** 2
    gap -= gap.min()
    tight = HalfSpaceSolver(n, dx, ESTAR).solve(gap, f, tol=1e-8)
    counts = {}
    for factor in (None, 0.7, 1.0, 1.4):
        solver = HalfSpaceSolver(n, dx, ESTAR)
        guess = None if factor is None else factor * tight.approach_m
        sol = solver.solve(gap, f, tol=5e-2, approach_guess_m=guess)
        counts[factor] = solver.convolutions
        assert sol.approach_m == pytest.approx(tight.approach_m, rel=3e-3, abs=0)
    # never more than from the uniform start, and fewer from the right approach (with the
    # conjugacy kept through small entries the uniform start takes 10 here, 0.7x 10, 1.0x 8)
    assert max(counts[k] for k in (0.7, 1.0, 1.4)) <= counts[None]
    assert counts[1.0] < counts[None]
    # the solve starts from the field of the approach it was given (not of its box's
    # 0.7 of it): the first iterate is cold_start's, rescaled to the load
    seen = []
    real = halfspace.cold_start

    def spy(g, approach):
        seen.append(approach)
        return real(g, approach)

    monkeypatch.setattr(halfspace, "cold_start", spy)
    HalfSpaceSolver(n, dx, ESTAR).solve(gap, f, tol=5e-2, approach_guess_m=tight.approach_m)
    assert seen == [tight.approach_m]


def _warm_case(name: str):
    z = np.load(Path(__file__).parent / "data" / "pk_warm_solves_20Mc.npz")
    return (z[f"{name}_gap_m"], float(z[f"{name}_force_N"]), z[f"{name}_warm_Pa"],
            float(z[f"{name}_dx_m"]), float(z["estar_Pa"]),
            tuple(z["stall_last"]) if name == "stall" else None)


def _solve(case, entry_fraction, tol=1e-3):
    gap, f, warm, dx, estar, last = case
    solver = HalfSpaceSolver(gap.shape[0], dx, estar, entry_fraction=entry_fraction)
    solver._last = last          # the previous solve's (approach, force): the first box
    return solver.solve(gap, f, warm=warm.copy(), tol=tol)


def test_kept_conjugacy_solves_a_conforming_pocket_in_fewer_iterations():
    """A warm solve on the 20-Mc pocket: the contact's border moves by a few cells a step,
    and Polonsky & Keer's reset at every entry restarts the direction at 21 of its 23
    iterations.  Kept through entries of at most 5 % of the loaded cells, it takes 16, and
    lands as close to the converged field.  ``SolvedWear``'s sphere solvers use the
    relaxed rule, the rim band's the strict one."""
    case = _warm_case("late")
    tight = _solve(case, 0.0, tol=1e-9)
    strict, kept = _solve(case, 0.0), _solve(case, 0.05)
    assert kept.iterations <= 0.75 * strict.iterations          # 16 against 23
    for sol in (strict, kept):
        err = np.abs(sol.pressure_Pa - tight.pressure_Pa).sum() / tight.pressure_Pa.sum()
        assert err < 3e-3                                          # 2.8e-3 and 1.1e-3
        assert sol.approach_m == pytest.approx(tight.approach_m, rel=1e-4, abs=0)
    # the solver's default is Polonsky & Keer's rule (the rim band's warm solves iterate
    # more with the relaxed one: 1379 against 1003 over a relocation's 60 states)
    gap, f, warm, dx, estar, _ = case
    default = HalfSpaceSolver(gap.shape[0], dx, estar).solve(gap, f, warm=warm.copy(), tol=1e-3)
    assert default.iterations == strict.iterations == 23
    np.testing.assert_array_equal(default.pressure_Pa, strict.pressure_Pa)
    # the cycle's and the tables' sphere solvers use the relaxed rule (the rim band's the
    # strict one: tests/test_rim_solver.py)
    from hipdyn.params import Case
    from hipdyn.wear.solved import CONJUGACY_ENTRY_FRACTION, SolvedWear
    from hipdyn.wear.surface import surfaces_for

    case_ = Case()
    head, cup = surfaces_for(case_)
    sphere = SolvedWear(case_, head, cup, cells=16)
    sphere._make_solver()
    assert sphere._solver.entry_fraction == CONJUGACY_ENTRY_FRACTION > 0.0
    with pytest.raises(ValueError, match="entry_fraction"):
        HalfSpaceSolver(8, dx, estar, entry_fraction=-0.1)


def test_kept_conjugacy_restarts_instead_of_stalling():
    """The 20-Mc pocket in swing, whose box grows once: the iteration goes on from the
    box's field with one cell entering (2 % of 52).  Kept there without a restart, the
    direction stopped descending (τ < 0) and the iteration stalled at β ≈ 1 to the
    400-iteration limit; the restarts (τ ≤ 0, Powell's test) keep it to 15, Polonsky &
    Keer's own rule 14, both on the converged field.  At 1e-6 the τ guard alone stalls
    too: Powell's test is what holds there (the strict rule 26 iterations)."""
    case = _warm_case("stall")
    tight = _solve(case, 0.0, tol=1e-9)
    for tol, most, close in ((1e-3, 25, 3e-3), (1e-6, 60, 1e-5)):
        for fraction in (0.0, 0.02, 0.05):
            sol = _solve(case, fraction, tol=tol)
            assert sol.iterations < most
            err = np.abs(sol.pressure_Pa - tight.pressure_Pa).sum() / tight.pressure_Pa.sum()
            assert err < close


def test_a_step_that_does_not_descend_restarts_the_direction():
    """``_step`` keeps the conjugate direction (state[1] = 1) after a descent step that no
    cell entered, and restarts it (0) after one along a direction that climbs (τ < 0, seen
    on the 20-Mc pocket's stall) or that too many cells entered, whatever the fraction."""
    from hipdyn.contact.halfspace import _step

    n = 4
    kernel_00 = 1e-12

    def run(p, t, r, gap, fraction):
        state = np.array([1.0, 1.0])
        old = np.empty_like(p)
        cells = np.empty((p.size, 2), dtype=np.int64)
        corr = np.empty(p.size)
        _, tau, _, _ = _step(p.copy(), t, r, gap, state, 1e6, old, cells, corr, kernel_00,
                             fraction)
        return tau, state[1]

    p = np.zeros((n, n))
    p[1:3, 1:3] = 1e6
    gap = np.zeros((n, n))
    gap[1:3, 1:3] = [[1e-9, -1e-9], [2e-9, -2e-9]]   # level in the mean, overlaps nowhere
    gap[p == 0] = 1e-6
    t = np.where(p > 0, gap, 0.0)
    # a descent direction: r = K t positively correlated with t; no cell enters
    tau, keep = run(p, t, 1e3 * t, gap, 0.05)
    assert tau > 0.0 and keep == 1.0
    # the same direction with r of the other sign: τ < 0, a climb: restart
    tau, keep = run(p, t, -1e3 * t, gap, 0.05)
    assert tau < 0.0 and keep == 0.0
    # a cell outside that overlaps enters: restart at the strict rule, kept at a fraction
    # of 1 (one of five loaded cells entered)
    gap_in = gap.copy()
    gap_in[0, 0] = -1e-9
    assert run(p, t, 1e3 * t, gap_in, 0.0)[1] == 0.0
    assert run(p, t, 1e3 * t, gap_in, 1.0)[1] == 1.0
