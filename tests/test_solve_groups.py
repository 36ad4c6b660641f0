"""Which solved field each loaded row of a measured cycle reads (wear.solved.solve_groups)."""

from __future__ import annotations

import numpy as np

from hipdyn.wear.solved import solve_groups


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


def test_unloaded_rows_are_skipped_and_a_rim_episode_ends_a_group():
    """Rows without load belong to no group and do not cut one; the rows on either side of
    a rim episode never share a field (the head bears elsewhere in between); rim rows
    themselves read the band solver, not a sphere field."""
    owner = solve_groups(*_rows(12, unloaded=(2, 3)), 4)
    assert 2 not in owner and 3 not in owner
    assert owner == {0: 1, 1: 1, 4: 1, 5: 1, 6: 7, 7: 7, 8: 7, 9: 7, 10: 10, 11: 10}
    owner = solve_groups(*_rows(10, edge=(4, 5)), 8)
    assert 4 not in owner and 5 not in owner
    assert {owner[j] for j in range(4)} == {1} and {owner[j] for j in range(6, 10)} == {7}
