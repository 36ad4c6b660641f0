"""A contact law for the dynamics RHS, calibrated on the solver at the current worn geometry.

The integrator needs the resultant normal force at ~10⁶ RHS evaluations per
cycle; the half-space solver costs milliseconds.  So, once per re-run of the
dynamics, the solver is sampled along the last measured cycle and condensed
into a table the compiled kernel reads in a few hundred flops
(:mod:`hipdyn.contact.table_law`, which states the law and the row layout).
At phase t_j of the cycle (the femur rotation R_j fixes where the head's wear
sits), about the measured contact direction n_j:

* **the touching reach over directions**, ``s(n)``: the head-centre distance
  along n at which the rigid worn gap first closes, on a K × K map of directions
  within ±:data:`MAP_HALF_RANGE` (gnomonic) of n_j.  With ``C(u) = c + h_cup(u) +
  h_head(Rᵀu)`` the radial gap of the concentric pair, the gap of a head centre e
  at u is ``C(u) − e·u`` to within ``|e|² sin²θ / 2R`` (below 0.01 µm), so
  ``s(n) = min_u C(u) / (n·u)``: one evaluation of C on a fine direction grid
  serves the whole map, no solve;
* **the force–approach curve** along n_j: the solver's approach δ_k (past
  touching) at forces F_k spanning the cycle's load range (:data:`FIT_FRACTIONS`
  of the peak), piecewise linear in log δ – log F (Hertz would be one straight
  line of slope 1.5; a conforming dimple bends it);
* **the approach scale over directions**, ``λ(n)``: the solver's approach at
  :data:`SCALE_FRACTION` of the peak force along n, over the one along n_j, on
  every :data:`SCALE_STRIDE`-th map node (5 × 5 solves on the curve's own grid; every node,
  9 × 9, for an elastic-foundation liner),
  interpolated to the map.  Off the
  worn path the pair conforms less: at the same approach the solver's force
  falls to 0.4–0.8 of the path's (measured on the founding cup
  worn 2 Mc with friction), which a direction-blind curve misses.

The dynamics reads the gradient of the potential these define, so the worn
pocket's walls push the head back towards the path, as the solver's
resultant does (tilted 3–13° off e/|e| on that cup).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from hipdyn.contact.gap import (
    ContactGrid,
    closing_rate,
    gap_at_directions,
    gap_minimum,
    gap_on_grid,
    profile_branch,
    tangent_basis,
)
from hipdyn.contact.table_law import CURVE, map_coverage, map_value, row_length, table_contact
from hipdyn.layout import WornTable
from hipdyn.wear.kinematics import MIN_FORCE_N, CycleKinematics
from hipdyn.wear.solve_chains import adopt, solver_copy
from hipdyn.wear.solved import SolvedWear

__all__ = ["FIT_FRACTIONS", "MAP_CELLS", "MAP_HALF_RANGE", "WornContactTable", "build_table",
           "placement_jacobian", "reach_map", "table_arrays", "table_contact", "worn_table"]

#: forces the curve is fitted on, as fractions of the cycle's peak force
FIT_FRACTIONS = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0, 1.3)
#: pressure tolerance of the table's curve solves: the cycle's own (1e-5 until 2026-12-24).
#: On 84 curve solves of the founding cup worn 1.66 Mc, against solves at 1e-6: the approach
#: within 3.6e-5 and the curve's local exponents within 2.8e-4 at 1e-3 (2.4e-7 and 9.5e-7
#: at 1e-5), for 16.6 convolutions a solve instead of 26.0; the default's figures moved by
#: less than 5e-7
TABLE_TOLERANCE = 1e-3
#: map nodes per side (odd: the centre node is n_j)
MAP_CELLS = 9
#: half range of the map in gnomonic coordinates (0.35 ≈ 19°: friction swung the
#: contact direction of a worn founding cup up to ~17° off its frictionless path)
MAP_HALF_RANGE = 0.35
#: the map's node spacing grows as sinh away from n_j (hipdyn.contact.table_law): with
#: κ = 2.5 the nodes next to n_j are 2.1° away, those at the border 12.7° apart
MAP_STRETCH = 2.5
#: λ is solved on every SCALE_STRIDE-th node of the map (5 × 5) and interpolated between
#: (the half-space: a solve costs FFTs); on every node for an elastic-foundation liner,
#: whose solves are direct.  There the approach is tens of µm, as large as the pocket's
#: relief: a reach s kinked where the first touch passes from the pocket's shoulder to its
#: floor, with λ interpolated over the coarse nodes, left the sum s + λδ (the surface the
#: load is carried on) kinked too, and the table's force on a crept mop-xlpe pocket
#: 13-70 % (vector error) off the solver's; with λ on every node 5-22 %, for 0.7 s more
#: CPU per table
SCALE_STRIDE = 2
#: the force (fraction of the peak, one of FIT_FRACTIONS) at which λ compares approaches
SCALE_FRACTION = 0.7
#: cells per side of the direction grid on which C(u) is sampled for the reach map
REACH_CELLS = 112
#: λ's solves run on the curve's grid (the case's contact grid) to this tolerance.  On a
#: coarser grid (24 cells, used until 2026-12-23) the approach ratio did not cancel the
#: grid's error: on a 15 µm pocket reaching over the rim its λ came out 20-50 % off the
#: solver's own ratio, and the table put the head up to 2.1 µm too deep at 3 kN
#: (tests/test_worn_table.py, the pocket at the rim).  λ reads only the approach, which
#: converges far faster than the field the tolerance measures: on 400 λ solves of the
#: founding cup worn 0.58 Mc the approach at 1e-2 is within 5e-4 (median 1e-4) of the
#: one at 1e-4, for 12.1 FFT convolutions a solve instead of 21.9 (the frictionless
#: default's figures moved by at most 0.008 %; benchmarks/bench_run_profile.py).  At 5e-2
#: (2026-12-24), on 200 λ solves of the founding cup worn 1.66 Mc: within 1.7e-3 (median
#: 5e-4) of the approach at 1e-4, 9.6 convolutions a solve instead of 12.5; the default's
#: tables 9.96 -> 7.51 s of CPU, its figures moved by at most 7e-5
SCALE_TOLERANCE = 5e-2
#: λ is kept within [1/LIMIT, LIMIT] (a solve that fails to load a node leaves 1)
SCALE_LIMIT = 5.0


@dataclass
class WornContactTable:
    """Per-phase contact law along a cycle (see the module docstring). Arrays (m, ...).

    ``reach_map_m`` and ``log_scale_map`` are (m, K, K) over the map coordinates
    ``a, b ∈ [−A, A]`` (first index a along ``tangents[:, 0]``).
    """

    phase_s: np.ndarray
    normal: np.ndarray
    tangents: np.ndarray
    log_approach: np.ndarray
    log_force: np.ndarray
    reach_map_m: np.ndarray
    log_scale_map: np.ndarray
    half_range: float
    stretch: float
    period_s: float

    @property
    def reach_m(self) -> np.ndarray:
        """(m,) touching reach along each row's own direction n_j [m]."""
        k = self.reach_map_m.shape[1] // 2
        return self.reach_map_m[:, k, k]

    @property
    def exponent(self) -> np.ndarray:
        """(m,) mean slope d log F / d log δ of each phase's curve (Hertz: 1.5)."""
        return ((self.log_force[:, -1] - self.log_force[:, 0])
                / (self.log_approach[:, -1] - self.log_approach[:, 0]))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """:func:`table_arrays` of this table, laid out once (the table is not changed)."""
        if getattr(self, "_arrays", None) is None:
            self._arrays = table_arrays(self)
        return self._arrays

    def force(self, t: float, e, base_k: float = 0.0, base_reach: float = 0.0) -> np.ndarray:
        """Elastic force [N] on the head at head centre e [m] and time t (the compiled law;
        ``base_k``, ``base_reach``: the law beyond the maps, as :meth:`potential`)."""
        size, _, mx, my, mz = table_contact(float(t), self.period_s, float(e[0]), float(e[1]),
                                            float(e[2]), *self.arrays(),
                                            self.log_force.shape[1], self.reach_map_m.shape[1],
                                            float(base_k), float(base_reach))
        return -size * np.array([mx, my, mz])

    def potential(self, t: float, e, base_k: float = 0.0, base_reach: float = 0.0) -> float:
        """The potential U [J] whose negative gradient :meth:`force` is (values only).

        ``U = Σ_rows w [χ λ Ψ(δ/λ) + (1 − χ) U_b]`` from the map values, the curve's
        integral by quadrature and the base law ``U_b = (2/5) K δ_b^2.5`` beyond the
        maps (:func:`hipdyn.contact.table_law.row_force`); tests differentiate it
        numerically against the compiled gradient.
        """
        phase, rows = self.arrays()
        levels, cells = self.log_force.shape[1], self.reach_map_m.shape[1]
        ph = float(t) % self.period_s
        j = int(np.searchsorted(phase, ph)) % len(phase)
        i = j - 1
        t0 = phase[i] - (self.period_s if i < 0 else 0.0)
        t1 = phase[j] + (self.period_s if j <= i and i >= 0 else 0.0)
        w = min(max((ph - t0) / (t1 - t0), 0.0), 1.0) if t1 > t0 else 0.0
        e = np.asarray(e, dtype=float)
        norm = float(np.linalg.norm(e))
        db = norm - base_reach
        ub = 0.4 * base_k * db ** 2.5 if base_k > 0.0 and db > 0.0 else 0.0
        out = 0.0
        for k, wk in ((i, 1.0 - w), (j, w)):
            row = rows[k]
            dn = float(e @ row[0:3])
            if dn <= 0.0:
                out += wk * ub
                continue
            a, b = float(e @ row[3:6]) / dn, float(e @ row[6:9]) / dn
            chi = map_coverage(a, row[9])[0] * map_coverage(b, row[9])[0]
            smap = CURVE + 3 * levels
            s = map_value(row, smap, cells, row[9], row[10], a, b)[0]
            lam = math.exp(map_value(row, smap + cells * cells, cells, row[9], row[10], a,
                                     b)[0])
            ut = lam * _curve_integral(row, levels, (norm - s) / lam) if norm > s else 0.0
            out += wk * (chi * ut + (1.0 - chi) * ub)
        return out


def _curve_integral(row: np.ndarray, levels: int, x: float) -> float:
    """Ψ(x) = ∫₀ˣ f of a row's curve by quadrature (the reference for its closed form)."""
    from hipdyn.contact.table_law import curve

    grid = np.geomspace(x * 1e-9, x, 4001)
    f = np.array([curve(row, levels, float(v))[0] for v in grid])
    # below x·1e-9 the first power-law segment holds: ∫₀^x₀ = x₀ f(x₀) / (m + 1)
    ld, lf = row[CURVE:CURVE + levels], row[CURVE + levels:CURVE + 2 * levels]
    m = (lf[1] - lf[0]) / (ld[1] - ld[0])
    return float(np.trapezoid(f, grid) + grid[0] * f[0] / (m + 1.0))


def _touching_reach(solver: SolvedWear, normal, rotation, grids, guess: float) -> float:
    """Head-centre distance along ``normal`` at which the rigid worn gap closes [m] (exact)."""
    g = solver.case.geometry
    reach = guess
    for _ in range(3):
        grid = ContactGrid.around(normal, solver.half_width, solver.cells, g.cup_radius_m)
        gap = gap_on_grid(grid, reach * grid.normal, rotation, grids[0], grids[1],
                          g.cup_radius_m, g.head_radius_m, True, solver.rim)
        low, cell = gap_minimum(gap, grid.branch(solver.rim))
        reach += low / closing_rate(grid, cell)
    return reach


def map_coordinates(half_range: float = MAP_HALF_RANGE, cells: int = MAP_CELLS,
                    stretch: float = MAP_STRETCH) -> np.ndarray:
    """(K,) gnomonic coordinates of the map nodes along one axis (dense at 0)."""
    xi = np.linspace(-1.0, 1.0, cells)
    return half_range * np.sinh(stretch * xi) / math.sinh(stretch)


def map_directions(normal, half_range: float = MAP_HALF_RANGE, cells: int = MAP_CELLS
                   ) -> np.ndarray:
    """(K, K, 3) unit directions of the map nodes about ``normal`` (gnomonic a, b)."""
    n = np.asarray(normal, dtype=float)
    t1, t2 = tangent_basis(n)
    ab = map_coordinates(half_range, cells)
    d = n + ab[:, None, None] * t1 + ab[None, :, None] * t2
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def reach_map(solver: SolvedWear, normal, rotation, grids, half_range: float = MAP_HALF_RANGE,
              cells: int = MAP_CELLS) -> np.ndarray:
    """(K, K) touching reach s [m] at the map's directions about ``normal``.

    ``s(n) = min_u C(u)/(n·u)`` over a :data:`REACH_CELLS`² grid of cup directions
    u covering the map and the contact around it, ``C(u)`` the exact gap of the
    concentric pair (the module docstring), refined below the grid by
    :func:`~hipdyn.contact.gap.gap_minimum`.
    """
    g = solver.case.geometry
    # the map's corners lie atan(A√2) off n; the closest point of a worn dimple up to
    # ~0.3 rad further (hipdyn.contact.gap.closing_rate)
    reach_angle = min(math.atan(half_range * math.sqrt(2.0)) + 0.45, 1.3)
    grid = ContactGrid.around(normal, g.cup_radius_m * math.sin(reach_angle), REACH_CELLS,
                              g.cup_radius_m)
    u = grid.directions()
    radial = gap_at_directions(u, np.zeros(3), np.ascontiguousarray(rotation, dtype=float),
                               grids[0], grids[1], g.cup_radius_m, g.head_radius_m, True,
                               solver.rim)
    dirs = map_directions(normal, half_range, cells).reshape(-1, 3)
    branch = profile_branch(u, g.cup_radius_m, solver.rim)
    return _ratio_minima(dirs, u, radial, branch, REACH_CELLS).reshape(cells, cells)


@numba.njit(cache=True, nogil=True)
def _ratio_minima(dirs, u, radial, branch, side):
    """``min_u C(u)/(n·u)`` for each direction n of ``dirs`` over the (side × side) grid u,
    refined below the grid by a parabola through the smallest cell and its neighbours
    along each axis, where all three lie on one smooth piece of the cup's profile
    (``branch``; as :func:`~hipdyn.contact.gap.gap_minimum`, which says why)."""
    out = np.empty(dirs.shape[0])
    ratio = np.empty(u.shape[0])
    for k in range(dirs.shape[0]):
        nx, ny, nz = dirs[k, 0], dirs[k, 1], dirs[k, 2]
        best = 0
        for i in range(u.shape[0]):
            c = nx * u[i, 0] + ny * u[i, 1] + nz * u[i, 2]
            ratio[i] = radial[i] / c if c > 0.2 else np.inf
            if ratio[i] < ratio[best]:
                best = i
        low = ratio[best]
        bi, bj = best // side, best % side
        for di, dj in ((1, 0), (0, 1)):
            if bi - di >= 0 and bi + di < side and bj - dj >= 0 and bj + dj < side:
                ia, ib = (bi - di) * side + bj - dj, (bi + di) * side + bj + dj
                if not (branch[ia] == branch[best] == branch[ib]):
                    continue
                a = ratio[ia]
                b = ratio[ib]
                curv = a - 2.0 * ratio[best] + b
                if curv > 0.0 and np.isfinite(curv):
                    low -= (a - b) ** 2 / (8.0 * curv)
        out[k] = low
    return out


#: the stiffest local law F ∝ δ^m a table row may hold between two levels; a steeper
#: one (a solve whose approach hardly grew with the load, or came out ≤ 0) is continued
#: at this exponent.  A conforming liner pocket is that stiff: where its shoulder
#: touches first and the bulk of the pocket a few tens of µm later, the elastic
#: foundation's law measured from the touching reach is close to F ∝ (δ − δ₀), whose
#: local exponent δ/(δ − δ₀) reached 13 on a crept cross-linked liner (mop-xlpe, 2 Mc)
MAX_LOCAL_EXPONENT = 30.0


def _increasing_log_approach(approach: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """log δ of one table row, strictly increasing with the load.

    A solve whose approach hardly grew with the load (or came out ≤ 0, seen on a
    worn polyethylene cup with the rim) would give the kernel's log-log
    interpolation a vanishing step and, beyond the last level, an extrapolation
    slope without bound (a division by zero, or peak forces of 10⁵–10⁶ N).  A
    level steeper than F ∝ δ^:data:`MAX_LOCAL_EXPONENT` is continued from the
    previous one at that exponent: never softer than the solver (until
    2026-12-24 such a level was continued with Hertz's F ∝ δ^1.5 from a cap of 4,
    which on the crept liners made the table's approach at the peak load 3–4× the
    solver's and sank the head up to 280 µm past the solver's placement).
    """
    ld = np.log(np.maximum(approach, 1e-12))
    lf = np.log(forces)
    for k in range(1, len(ld)):
        step = (lf[k] - lf[k - 1]) / MAX_LOCAL_EXPONENT
        if approach[k] <= 0.0 or ld[k] - ld[k - 1] < step:
            ld[k] = ld[k - 1] + step
    return ld


def curve_integrals(log_approach: np.ndarray, log_force: np.ndarray) -> np.ndarray:
    """Ψ(δ_k) = ∫₀^δ_k f [J] at a curve's levels, closed form on its power-law segments."""
    d, f = np.exp(log_approach), np.exp(log_force)
    m = np.diff(log_force) / np.diff(log_approach)
    out = np.empty_like(d)
    out[0] = d[0] * f[0] / (m[0] + 1.0)
    out[1:] = out[0] + np.cumsum((d[1:] * f[1:] - d[:-1] * f[:-1]) / (m + 1.0))
    return out


def _refine(coarse: np.ndarray, stride: int) -> np.ndarray:
    """Catmull–Rom resampling of a (k, k) node array onto the (stride (k−1) + 1)² map."""
    def along(x: np.ndarray) -> np.ndarray:
        k = x.shape[0]
        fine = np.empty((stride * (k - 1) + 1, *x.shape[1:]))
        pad = np.concatenate([x[:1], x, x[-1:]])
        for i in range(k - 1):
            p0, p1, p2, p3 = pad[i], pad[i + 1], pad[i + 2], pad[i + 3]
            for r in range(stride):
                t = r / stride
                fine[stride * i + r] = 0.5 * ((2.0 * p1) + (-p0 + p2) * t
                                              + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t * t
                                              + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t ** 3)
        fine[-1] = x[-1]
        return fine

    return along(along(coarse).T).T


def _scale_map(solver: SolvedWear, normal, rotation, grids, reach: np.ndarray,
               force_ref: float, approach_ref: float) -> np.ndarray:
    """(K, K) log λ: the solver's approach at ``force_ref`` over each node, over n_j's.

    A ratio of two approaches on one grid, the curve's (:data:`SCALE_TOLERANCE`).
    ``approach_ref``: the curve's approach along n_j at ``force_ref``, each node's box
    and starting field (:meth:`hipdyn.contact.halfspace.HalfSpaceSolver.solve`; a node
    whose contact reaches past the box grows it).
    """
    dirs = map_directions(normal)
    stride = 1 if solver.foundation else SCALE_STRIDE
    nodes = range(0, MAP_CELLS, stride)
    k = MAP_CELLS // 2
    approach = np.zeros((len(nodes), len(nodes)))
    order = sorted(((p, q) for p in range(len(nodes)) for q in range(len(nodes))),
                   key=lambda pq: (nodes[pq[0]] - k) ** 2 + (nodes[pq[1]] - k) ** 2)
    for p, q in order:
        i, j = nodes[p], nodes[q]
        # each node solved cold: started from its neighbour's field (another direction, another
        # contact), the solves of an 8-Mc founding cup came out up to 4x too deep, λ stuck at its
        # limit of 5 where cold solves give 1.3-1.7, and the head sank 8 µm into that soft
        # spot at the load peak (1.08x the load); cold costs more iterations than warm
        solver._warm = None
        solver._reach = float(reach[i, j])
        _, sol, e = solver.solve(dirs[i, j], rotation, force_ref, grids,
                                 approach_guess_m=approach_ref)
        if sol.contact_area_m2 > 0.0:
            approach[p, q] = float(np.linalg.norm(e)) - float(reach[i, j])
    ref = approach[k // stride, k // stride]
    coarse = np.zeros_like(approach)
    if ref > 0.0:
        ok = approach > 0.0
        coarse[ok] = np.log(np.clip(approach[ok] / ref, 1.0 / SCALE_LIMIT, SCALE_LIMIT))
    return _refine(coarse, stride)


def build_table(solver: SolvedWear, kin: CycleKinematics, rows: int = 50) -> WornContactTable:
    """Calibrate the table on the solver at the current geometry along the cycle ``kin``.

    ``rows`` phases evenly spread over the loaded rows of the cycle.  Cost per
    row: one reach map (one evaluation of C on the :data:`REACH_CELLS`² grid, no
    solve), ``len(FIT_FRACTIONS)`` solves for the curve and 25 for λ (looser tolerance).

    Each row starts from the solver's grid as it stands at the call, on its own copies
    of the solvers, so the rows are independent of each other and of their order: they
    run on :func:`hipdyn.threads.solve_threads` threads (the solves' compiled kernels
    release the GIL) and give the same table on any number.  A row whose contact
    reached its grid's border and grew it leaves the solver the widest grid of all.
    """
    from concurrent.futures import ThreadPoolExecutor

    from hipdyn.threads import solve_threads

    loaded = np.flatnonzero(kin.force_N > MIN_FORCE_N)
    pick = loaded[np.linspace(0, len(loaded) - 1, rows).round().astype(int)]
    peak = float(kin.force_N.max())
    grids = (solver.cup.derived()["grid"], solver.head.derived()["grid"])
    # at most the cycle's tolerance (TABLE_TOLERANCE: the curve's slope reads these solves)
    tol = min(solver.tol, TABLE_TOLERANCE)
    args = (kin, grids, np.array(FIT_FRACTIONS) * peak, peak, tol)
    workers = solve_threads(len(pick))
    if workers == 1:
        done = [_table_row(solver, j, *args) for j in pick]
    else:
        with ThreadPoolExecutor(workers, thread_name_prefix="hipdyn-table") as pool:
            done = list(pool.map(lambda j: _table_row(solver, j, *args), pick))
    adopt(solver, [used for _, _, used in done])
    out = {key: [d[1][key] for d in done] for key in done[0][1]}
    period = float(np.sum(kin.dt_s))
    phase = np.mod(np.array(out["phase"]), period)
    order = np.argsort(phase, kind="stable")
    take = lambda key: np.asarray(out[key])[order]  # noqa: E731
    return WornContactTable(phase[order], take("n"), take("tan"), take("ld"), take("lf"),
                            take("s"), take("l"), MAP_HALF_RANGE, MAP_STRETCH, period)


def _table_row(solver: SolvedWear, j: int, kin: CycleKinematics, grids, forces: np.ndarray,
               peak: float, tol: float) -> tuple[int, dict, SolvedWear]:
    """One table row at row ``j`` of ``kin``: (j, its arrays, the curve's solver copy)."""
    curve = solver_copy(solver, tol)
    # λ's own solver (its warm starts are its own), on the curve's grid
    scaler = solver_copy(solver, SCALE_TOLERANCE)
    ref = FIT_FRACTIONS.index(SCALE_FRACTION)
    k = MAP_CELLS // 2
    n = kin.normal[j] / np.linalg.norm(kin.normal[j])
    rot = kin.rotation[j]
    reach = reach_map(curve, n, rot, grids)
    s = float(reach[k, k])
    approach = []
    for f in forces:
        curve._reach = s
        _, _, e = curve.solve(n, rot, float(f), grids)
        approach.append(float(np.linalg.norm(e)) - s)
    ld = _increasing_log_approach(np.asarray(approach), forces)
    scaler.half_width = curve.half_width
    lam = _scale_map(scaler, n, rot, grids, reach, float(forces[ref]), approach[ref])
    adopt(curve, [scaler])
    row = {"phase": kin.time_s[j], "n": n, "tan": np.array(tangent_basis(n)), "ld": ld,
           "lf": np.log(forces), "s": reach, "l": lam}
    return j, row, curve


def table_arrays(table: WornContactTable) -> tuple[np.ndarray, np.ndarray]:
    """Flat arrays for the compiled law (layout: :mod:`hipdyn.contact.table_law`).

    Returns
    -------
    phase_s : (m,)
    rows : (m, row_length(L, K)) per phase
    """
    m, levels = table.log_force.shape
    cells = table.reach_map_m.shape[1]
    rows = np.column_stack([
        table.normal, table.tangents[:, 0], table.tangents[:, 1],
        np.full(m, table.half_range), np.full(m, table.stretch), table.log_approach,
        table.log_force,
        np.array([curve_integrals(ld, lf) for ld, lf in zip(table.log_approach,
                                                             table.log_force, strict=True)]),
        table.reach_map_m.reshape(m, -1), table.log_scale_map.reshape(m, -1)])
    assert rows.shape[1] == row_length(levels, cells)
    return np.ascontiguousarray(table.phase_s), np.ascontiguousarray(rows)


def worn_table(table: WornContactTable) -> WornTable:
    """The table as the compiled contact kernel reads it (:class:`hipdyn.layout.WornTable`)."""
    phase, rows = table_arrays(table)
    return WornTable(phase, rows, int(table.log_force.shape[1]),
                     int(table.reach_map_m.shape[1]), float(table.period_s))


#: direction step of the Jacobian's central differences [rad]
JACOBIAN_STEP_RAD = 2e-3


def placement_jacobian(table: WornContactTable, kin: CycleKinematics) -> np.ndarray:
    """(m, 2, 2) how the table's force direction turns as each row's placement turns.

    ``J[j] = ∂r/∂n`` at the head centre of row j (|e| kept), in the tangent basis
    of its direction (:func:`~hipdyn.contact.gap.tangent_basis`): the Jacobian of
    the solver's placement Newton step (:meth:`hipdyn.wear.solved.SolvedWear._track`).
    The identity (the radial law of an unworn pair) where the table carries no
    force or the step would not be a descent (det J ≤ 0.1).
    """
    phase, rows = table.arrays()
    return _jacobians(np.ascontiguousarray(kin.time_s, dtype=float),
                      np.ascontiguousarray(kin.centre_m, dtype=float),
                      np.ascontiguousarray(kin.force_N, dtype=float), MIN_FORCE_N,
                      float(table.period_s), phase, rows, int(table.log_force.shape[1]),
                      int(table.reach_map_m.shape[1]), JACOBIAN_STEP_RAD)


@numba.njit(cache=True)
def _jacobians(time_s, centre, force, min_force, period, phase, rows, levels, cells, h):
    out = np.zeros((time_s.shape[0], 2, 2))
    for j in range(time_s.shape[0]):
        out[j, 0, 0] = out[j, 1, 1] = 1.0
        rho = math.sqrt(centre[j, 0] ** 2 + centre[j, 1] ** 2 + centre[j, 2] ** 2)
        if force[j] <= min_force or rho <= 0.0:
            continue
        n = centre[j] / rho
        # tangent_basis(n), as the solver's contact grid has it
        helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        t1 = np.cross(helper, n)
        t1 /= math.sqrt(t1 @ t1)
        t2 = np.cross(n, t1)
        jac = np.zeros((2, 2))
        ok = True
        for k in range(2):
            d = t1 if k == 0 else t2
            r = np.zeros((2, 3))
            for s in range(2):
                m = n + (h if s == 0 else -h) * d
                m *= rho / math.sqrt(m @ m)
                size, _, mx, my, mz = table_contact(time_s[j], period, m[0], m[1], m[2],
                                                    phase, rows, levels, cells, 0.0, 0.0)
                if size <= 0.0:
                    ok = False
                r[s, 0], r[s, 1], r[s, 2] = mx, my, mz
            # m, the outward contact normal, is the direction the solver's resultant
            # Σ p A u is compared along (SolvedWear._track)
            col = (r[0] - r[1]) / (2.0 * h)
            jac[0, k] = col @ t1
            jac[1, k] = col @ t2
        det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        if ok and np.all(np.isfinite(jac)) and det > 0.1:
            out[j] = jac
    return out
