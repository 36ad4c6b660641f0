"""A contact law for the dynamics RHS, calibrated on the solver at the current worn geometry.

The integrator needs the resultant normal force at ~10⁶ RHS evaluations per
cycle; the half-space solver costs milliseconds.  So, once per geometry
update, the solver is sampled along the measured cycle and condensed into a
table the compiled kernel can read in a few flops.  At phase t_j of the
cycle (the femur rotation R_j fixes where the head's wear sits):

* ``n_j``: the contact direction of the measured cycle (pelvis frame);
* ``s_j``: the touching reach, the head-centre distance along n_j at which the
  rigid worn gap first closes (exact gap, :mod:`hipdyn.contact.gap`);
* ``∇s_j``: its gradient with respect to the direction (2 tangential
  components, finite differences of the rigid gap: no solve), so that a head
  centre off n_j closes the gap at ``s(n) ≈ s_j + ∇s_j·(n − n_j)``;
* the solver's force–approach curve at forces F_jk spanning the cycle's load
  range (:data:`FIT_FRACTIONS` of the peak): approaches δ_jk, interpolated
  piecewise linearly in log δ – log F (Hertz would be one straight line of
  slope 1.5; a conforming dimple bends it).

The compiled lookup computes, at time t in the cycle (linear interpolation between
table rows in phase), for the state e (the dynamics uses it with ∇s = 0, see
:func:`worn_table`):

    n = e/|e|,  δ = |e| − [s(t) + ∇s(t)·(n − n(t))],  F_N = exp(interp(log δ; log δ_k, log F_k))

(δ > 0; the end segments extrapolate) in place of ``δ = |e| − c_eff(n)`` and
``F = K δ^1.5`` (Hertz's stiffness and
the enlarged clearance), with the hysteresis damping factor applied as now.
:func:`table_arrays` lays the table out as flat float arrays for the kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hipdyn.contact.gap import (
    ContactGrid,
    closing_rate,
    gap_minimum,
    gap_on_grid,
    tangent_basis,
)
from hipdyn.contact.table_law import table_contact
from hipdyn.layout import WornTable
from hipdyn.wear.solved import MIN_FORCE_N, CycleKinematics, SolvedWear

__all__ = ["FIT_FRACTIONS", "WornContactTable", "build_table", "table_arrays", "table_contact",
           "worn_table"]

#: forces the curve is fitted on, as fractions of the cycle's peak force
FIT_FRACTIONS = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0, 1.3)
#: pressure tolerance of the table's solves
TABLE_TOLERANCE = 1e-5
#: direction step of the finite-difference gradient [rad]
GRADIENT_STEP_RAD = 2e-3


@dataclass
class WornContactTable:
    """Per-phase contact law along a cycle (see the module docstring). Arrays (m, ...)."""

    phase_s: np.ndarray
    normal: np.ndarray
    tangents: np.ndarray
    reach_m: np.ndarray
    reach_gradient_m: np.ndarray
    log_approach: np.ndarray
    log_force: np.ndarray
    period_s: float

    @property
    def exponent(self) -> np.ndarray:
        """(m,) mean slope d log F / d log δ of each phase's curve (Hertz: 1.5)."""
        return ((self.log_force[:, -1] - self.log_force[:, 0])
                / (self.log_approach[:, -1] - self.log_approach[:, 0]))

    def force(self, t: float, e: np.ndarray) -> float:
        """F_N [N] the table gives for head centre e [m] at time t (Python reference)."""
        ph = t % self.period_s
        j = int(np.searchsorted(self.phase_s, ph)) % len(self.phase_s)
        i = j - 1
        t0 = self.phase_s[i] - (self.period_s if i < 0 else 0.0)
        w = (ph - t0) / (self.phase_s[j] - t0 + (self.period_s if j <= i else 0.0))
        w = min(max(w, 0.0), 1.0)
        norm = float(np.linalg.norm(e))
        n = np.asarray(e) / norm
        out = 0.0
        for k, wk in ((i, 1.0 - w), (j, w)):
            dn = n - self.normal[k]
            s = self.reach_m[k] + float(self.reach_gradient_m[k] @ (self.tangents[k] @ dn))
            d = norm - s
            if d > 0.0:
                out += wk * _curve(math.log(d), self.log_approach[k], self.log_force[k])
        return out


def _curve(x: float, xs: np.ndarray, ys: np.ndarray) -> float:
    """exp of the piecewise-linear interpolation of ys(xs) at x, end segments extended."""
    i = int(np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 2))
    slope = (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])
    return math.exp(ys[i] + slope * (x - xs[i]))


def _touching_reach(solver: SolvedWear, normal, rotation, grids, guess: float) -> float:
    """Head-centre distance along ``normal`` at which the rigid worn gap closes [m]."""
    g = solver.case.geometry
    reach = guess
    for _ in range(3):
        grid = ContactGrid.around(normal, solver.half_width, solver.cells, g.cup_radius_m)
        gap = gap_on_grid(grid, reach * grid.normal, rotation, grids[0], grids[1],
                          g.cup_radius_m, g.head_radius_m, True, solver.rim)
        low, cell = gap_minimum(gap)
        reach += low / closing_rate(grid, cell)
    return reach


#: the stiffest local law F ∝ δ^m a table row may hold between two levels; a steeper
#: one (a solve whose approach hardly grew with the load) is repaired
MAX_LOCAL_EXPONENT = 4.0


def _increasing_log_approach(approach: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """log δ of one table row, strictly increasing with the load.

    A solve whose approach hardly grew with the load (or came out ≤ 0, seen on a
    worn polyethylene cup with the rim) would give the kernel's log-log
    interpolation a vanishing step and, beyond the last level, an extrapolation
    slope without bound (a division by zero, or peak forces of 10⁵–10⁶ N).  A
    level steeper than F ∝ δ^4 is continued from the previous one with Hertz's
    F ∝ δ^1.5 (Δlog δ = Δlog F / 1.5).
    """
    ld = np.log(np.maximum(approach, 1e-12))
    lf = np.log(forces)
    for k in range(1, len(ld)):
        if approach[k] <= 0.0 or ld[k] - ld[k - 1] < (lf[k] - lf[k - 1]) / MAX_LOCAL_EXPONENT:
            ld[k] = ld[k - 1] + (lf[k] - lf[k - 1]) / 1.5
    return ld


def build_table(solver: SolvedWear, kin: CycleKinematics, rows: int = 50,
                gradient: bool = True) -> WornContactTable:
    """Calibrate the table on the solver at the current geometry along the cycle ``kin``.

    ``rows`` phases evenly spread over the loaded rows of the cycle.  Cost:
    ``rows × (len(FIT_FRACTIONS) solves + 7 rigid gaps)``, once per update;
    ``gradient`` False skips the 4 rigid gaps of ∇s (left zero: the dynamics
    does not use it, see :func:`worn_table`).
    """
    grids = (solver.cup.derived()["grid"], solver.head.derived()["grid"])
    loaded = np.flatnonzero(kin.force_N > MIN_FORCE_N)
    pick = loaded[np.linspace(0, len(loaded) - 1, rows).round().astype(int)]
    peak = float(kin.force_N.max())
    c = solver.case.geometry.radial_clearance_m
    out = {k: [] for k in ("phase", "n", "tan", "s", "grad", "ld", "lf")}
    # once per update: solve tighter than along the cycle (the curve's slope needs it)
    saved_tol, solver.tol = solver.tol, min(solver.tol, TABLE_TOLERANCE)
    for j in pick:
        n = kin.normal[j]
        rot = kin.rotation[j]
        t1, t2 = tangent_basis(n)
        s = _touching_reach(solver, n, rot, grids, c)
        grad = []
        for t in (t1, t2) if gradient else ():
            h = GRADIENT_STEP_RAD
            sp = _touching_reach(solver, n + h * t, rot, grids, s)
            sm = _touching_reach(solver, n - h * t, rot, grids, s)
            grad.append((sp - sm) / (2 * h))
        forces = np.array(FIT_FRACTIONS) * peak
        approach = []
        solver._warm = None
        solver._reach = s
        for f in forces:
            _, _, e = solver.solve(n, rot, float(f), grids)
            approach.append(float(np.linalg.norm(e)) - s)
        out["phase"].append(kin.time_s[j])
        out["n"].append(n)
        out["tan"].append(np.array([t1, t2]))
        out["s"].append(s)
        out["grad"].append(np.array(grad) if gradient else np.zeros(2))
        out["ld"].append(_increasing_log_approach(np.asarray(approach), forces))
        out["lf"].append(np.log(forces))
    solver.tol = saved_tol
    period = float(np.sum(kin.dt_s))
    phase = np.mod(np.array(out["phase"]), period)
    order = np.argsort(phase)
    take = lambda key: np.asarray(out[key])[order]  # noqa: E731
    return WornContactTable(phase[order], take("n"), take("tan"), take("s"), take("grad"),
                            take("ld"), take("lf"), period)


def table_arrays(table: WornContactTable) -> tuple[np.ndarray, np.ndarray]:
    """Flat arrays for a compiled kernel.

    Returns
    -------
    phase_s : (m,)
    rows : (m, 12 + 2L) per phase: n (3), t₁ (3), t₂ (3), s, ∂s/∂t₁, ∂s/∂t₂, then the
        L values log δ_k and the L values log F_k of its force–approach curve
    """
    rows = np.column_stack([table.normal, table.tangents[:, 0], table.tangents[:, 1],
                            table.reach_m, table.reach_gradient_m, table.log_approach,
                            table.log_force])
    return np.ascontiguousarray(table.phase_s), np.ascontiguousarray(rows)


def worn_table(table: WornContactTable) -> WornTable:
    """The table as the compiled contact kernel reads it (:class:`hipdyn.layout.WornTable`).

    The dynamics gets the *radial* form of the law: the reach ``s(t)`` of the
    measured path, without its direction gradient (the ∂s columns are zero).  A
    force along ``n = e/|e|`` whose size depends on the direction through
    ``s(n)`` is not the gradient of a potential and pumps energy into the head's
    vibration: on a cup worn 1.4 Mc with friction the RHS evaluations per cycle grew
    0.56 M → 2.7 M → 7.3 M over three cycles (the gradient reaches 10 µm/rad,
    0.2 of |e|).  The conservative form, ``−F ∇δ``, tilts the force off n by
    ∇s/|e|, which the solver's resultant (along n) does not have.  At fixed t the
    radial law is ``−∇U(|e|)``: no energy is created, and the RKF45 step count
    stays that of Hertz.  The head stays within a few mrad of the measured path
    (the gradient's ~1 % per mrad is the price).
    """
    phase, rows = table_arrays(table)
    rows[:, 10:12] = 0.0
    return WornTable(phase, rows, int(table.log_force.shape[1]), float(table.period_s))
