"""Which solved field each loaded row of a measured cycle reads (wear.solve_chains.solve_groups)."""

from __future__ import annotations

import numpy as np

from hipdyn.wear.solve_chains import solve_groups


def _rows(n: int, unloaded=(), edge=()):
    loaded = np.ones(n, dtype=bool)
    loaded[list(unloaded)] = False
    on_edge = np.zeros(n, dtype=bool)
    on_edge[list(edge)] = True
    return loaded, on_edge


def test_groups_read_their_middle_row():
    """Groups of `every` consecutive sphere rows, each reading its middle row's field (the
    earlier of two middles), the last group shorter; every row of one group the same owner."""
    owner = solve_groups(*_rows(20), 8)
    assert owner == {**{j: 3 for j in range(8)}, **{j: 11 for j in range(8, 16)},
                     **{j: 17 for j in range(16, 20)}}
    assert solve_groups(*_rows(5), 1) == {j: j for j in range(5)}
    assert solve_groups(*_rows(3), 16) == {0: 1, 1: 1, 2: 1}


def test_an_unloaded_row_or_a_rim_episode_ends_a_group():
    """Rows without load belong to no group and end one, as a rim episode does: the rows on
    either side never share a field (the head bears elsewhere, or in another phase of the
    cycle, in between); rim rows themselves read the band solver, not a sphere field."""
    owner = solve_groups(*_rows(12, unloaded=(2, 3)), 4)
    assert 2 not in owner and 3 not in owner
    assert owner == {0: 0, 1: 0, 4: 5, 5: 5, 6: 5, 7: 5, 8: 9, 9: 9, 10: 9, 11: 9}
    owner = solve_groups(*_rows(10, edge=(4, 5)), 8)
    assert 4 not in owner and 5 not in owner
    assert {owner[j] for j in range(4)} == {1} and {owner[j] for j in range(6, 10)} == {7}


def test_a_group_reads_its_middle_rows_field_at_that_rows_force(iso_gait):
    """The field a group reads is the one solved at its middle row, per newton of the middle
    row's force: at the middle row the cycle's peak pressure is what a solve at that very row
    gives (to the solver's tolerance), on the ISO cycle's ramps too, where the first row of a
    group carries 20 % less or more force than the middle one (the field divided by the first
    row's force read 94 MPa at a row whose own solve gave 79)."""
    import copy

    from hipdyn.params import Case
    from hipdyn.wear.kinematics import CycleKinematics
    from hipdyn.wear.solved import SolvedWear
    from hipdyn.wear.surface import surfaces_for

    case = Case()
    kin = CycleKinematics.quasistatic(iso_gait, 200, case.geometry.radial_clearance_m)

    def peaks(every: int) -> np.ndarray:
        head, cup = surfaces_for(case)
        solver = SolvedWear(case, head, cup, cells=32, solve_every=every)
        return solver.cycle(copy.deepcopy(kin)).series["peak_pressure_Pa"]

    every_row, grouped = peaks(1), peaks(6)
    owner = solve_groups(kin.force_N > 1.0, np.zeros(len(kin.force_N), dtype=bool), 6)
    middles = sorted(set(owner.values()))
    first = {m: min(j for j, o in owner.items() if o == m) for m in middles}
    ramp = [m for m in middles if abs(kin.force_N[first[m]] / kin.force_N[m] - 1) > 0.05]
    assert len(ramp) >= 4                       # the test reaches the rows that matter
    ratio = grouped[middles] / every_row[middles]
    assert np.all(np.abs(ratio - 1.0) < 0.01), ratio
