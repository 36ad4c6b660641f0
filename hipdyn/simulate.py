"""The runner: case + gait in, per-cycle dynamics results out.

It owns the integration loop over gait cycles; it knows nothing of files
(:mod:`hipdyn.results` writes them) and nothing of contact formulas
(:mod:`hipdyn.dynamics`, :mod:`hipdyn.contact.laws`).

Two equivalent paths (PHYSICS.md §1):

* ``reduced`` (default): three translational ODEs, compiled RHS and compiled
  RKF45 loop (:data:`hipdyn.integrate.integrate_compiled`).
* ``kkt``: the full 6-DOF Pinocchio model with driving constraints and
  Baumgarte stabilisation, solved as a KKT system per RHS evaluation, in
  Python — the reference the reduced path is tested against.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hipdyn import layout
from hipdyn.contact.laws import FrictionLaw, HertzContact, damping_from_case
from hipdyn.dynamics import (
    any_contact,
    gait_channels,
    head_observer,
    head_rhs,
    head_rhs_foundation,
)
from hipdyn.errors import NonPhysicalStateError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.integrate import RKF45, STATUS_OBSERVER, check_status, integrate, integrate_compiled
from hipdyn.model import HipModel
from hipdyn.params import Case
from hipdyn.wear.surface import WornSurface, empty_wear_tuple

#: penetration beyond this fraction of the radial clearance is non-physical
MAX_PENETRATION_FRACTION = 0.5
#: first trial step [s]
INITIAL_STEP_S = 1e-6

_HINT = ("Likely causes: tolerances too tight for the contact stiffness (raise "
         "integrator.atol_position_m / rtol), a load too large for the clearance, or a friction "
         "regularisation velocity so small that the friction force is stiff (raise "
         "friction.regularisation_velocity_m_per_s).")


@dataclass
class CycleResult:
    """What one simulated gait cycle produced.

    Attributes
    ----------
    rows : (n_out, layout.N_COLUMNS) time series at the output times
    stats : dict of per-cycle scalars (SI)
    counters : dict rhs_evaluations, steps_accepted, steps_rejected
    wall_time_s : simulation wall time of this cycle
    head_dh_m, cup_dh_m : wear depth added during the cycle (or None)
    """

    rows: np.ndarray
    stats: dict
    counters: dict
    wall_time_s: float
    head_dh_m: np.ndarray | None = None
    cup_dh_m: np.ndarray | None = None


_COMPILED = {"done": False, "seconds": 0.0}


def compile_kernels() -> float:
    """JIT-compile the hot loop once per process (a 1 µs integration); return seconds.

    Called before timed runs so that ``wall_time_s`` measures simulation only.
    """
    if _COMPILED["done"]:
        return 0.0
    from hipdyn.gait.iso14242 import iso14242_1

    start = time.perf_counter()
    sim = Simulation(Case(), iso14242_1(samples=16), _warm=True)
    rows = np.zeros((1, layout.N_COLUMNS))
    counters = np.zeros(3, dtype=np.int64)
    y = sim.y.copy()
    integrate_compiled(head_rhs, head_observer, sim.context(rows), 0.0, y, np.array([1e-6]),
                       RKF45.a, RKF45.b, RKF45.error_weights, RKF45.c, RKF45.error_exponent,
                       sim.atol, 1e-6, 1e-7, 1e-3, 1e-14, 1000, counters)
    _COMPILED["done"] = True
    _COMPILED["seconds"] = time.perf_counter() - start
    return _COMPILED["seconds"]


def parameter_vector(case: Case, model: HipModel, gait: GaitCycle, worn: bool,
                     wear_on: bool, pressure_mode: int = 0) -> np.ndarray:
    """Fill the compiled kernels' parameter array from the case."""
    hertz = HertzContact.from_case(case)
    friction = FrictionLaw.from_case(case)
    _, dt = gait.spline_table()
    p = np.zeros(layout.P_SIZE)
    p[layout.P_MASS] = model.mass_kg
    p[layout.P_COM:layout.P_COM + 3] = model.com_femur_m
    p[layout.P_GRAV:layout.P_GRAV + 3] = model.gravity_m_per_s2
    p[layout.P_RHEAD] = case.geometry.head_radius_m
    p[layout.P_CLEAR] = case.geometry.radial_clearance_m
    p[layout.P_K] = hertz.stiffness
    p[layout.P_CHI] = damping_from_case(case).chi()
    p[layout.P_VFLOOR] = case.contact.impact_velocity_floor_m_per_s
    p[layout.P_FRIC] = friction.code
    # the friction kernel's arguments occupy consecutive slots, in kernel order
    p[layout.P_MUS:layout.P_TV0 + 1] = friction.kernel_params()
    p[layout.P_PERIOD] = gait.period_s
    p[layout.P_DTGRID] = dt
    p[layout.P_FFRAME] = 1.0 if gait.force_frame == "femur" else 0.0
    p[layout.P_ESTAR] = hertz.effective_modulus_Pa
    p[layout.P_RSTAR] = hertz.effective_radius_m
    p[layout.P_WORN] = 1.0 if worn else 0.0
    p[layout.P_WEAR_ON] = 1.0 if wear_on else 0.0
    p[layout.P_WEAR_K] = case.material.wear_factor_m2_per_N
    p[layout.P_PRESSURE_MODE] = pressure_mode
    p[layout.P_MAX_PEN] = max_penetration_m(case)
    if case.contact.model == "elastic-foundation":
        p[layout.P_MODEL] = layout.MODEL_FOUNDATION
        p[layout.P_KEF] = foundation_modulus(case)
        p[layout.P_PRESSURE_MODE] = layout.PRESSURE_FOUNDATION
    return p


def empty_foundation_tuple(grids: tuple | None = None) -> tuple:
    """The foundation tuple of a Hertz contact: empty node arrays the kernels never read."""
    if grids is None:
        grids = (np.zeros((2, 2)), np.zeros((2, 2)))
    w = empty_wear_tuple()
    return (w[0], w[2], w[1], w[3], w[4], w[5], w[6], w[7], w[1], *grids)


def foundation_modulus(case: Case) -> float:
    """``K_ef = (1−ν)E / ((1+ν)(1−2ν) t)`` of the cup liner [Pa/m] (rigid backing and head)."""
    m, t = case.material, case.contact.liner_thickness_m
    e, nu = m.cup_youngs_modulus_Pa, m.cup_poisson_ratio
    return (1 - nu) * e / ((1 + nu) * (1 - 2 * nu) * t)


def max_penetration_m(case: Case) -> float:
    """Penetration beyond which the state is declared non-physical.

    Half the radial clearance for hard-on-hard couples (Hertz δ is a few µm).
    A polyethylene liner under Hertz theory sinks by the order of the clearance
    itself: that is the known failure of Hertz for soft liners (reported as a
    warning), not a diverging integration, so there the bound is geometric
    (a fifth of the head radius).
    """
    from hipdyn.couples import COUPLES

    couple = COUPLES.get(case.material.couple)
    if couple is not None and not couple.hertz_adequate:
        return 0.2 * case.geometry.head_radius_m
    return MAX_PENETRATION_FRACTION * case.geometry.radial_clearance_m


class Simulation:
    """Dynamics of the head in the cup over successive gait cycles.

    Parameters
    ----------
    case : Case
    gait : GaitCycle
    head, cup : WornSurface, optional
        Surfaces whose wear depth enters the contact and, with
        ``accumulate_wear``, receives the Archard increments.
    accumulate_wear : bool
        Collect per-node Archard depth during each cycle.
    pressure_mode : int
        0 Hertz ellipsoid, 1 mean, 2 peak pressure (wear only).
    cell_level : int
        Icosphere level of the node cells used to find the patch.
    """

    def __init__(self, case: Case, gait: GaitCycle, head: WornSurface | None = None,
                 cup: WornSurface | None = None, accumulate_wear: bool = False,
                 pressure_mode: int = 0, cell_level: int = 3, _warm: bool = False):
        self.case = case
        self.gait = gait
        self.model = HipModel(mass_kg=case.body.mass_kg,
                              gravity_m_per_s2=case.body.gravity_m_per_s2)
        self.head, self.cup = head, cup
        worn = bool(head is not None and (np.any(head.depth_m) or np.any(cup.depth_m)))
        self.wear_on = bool(accumulate_wear and head is not None)
        self.P = parameter_vector(case, self.model, gait, worn, self.wear_on, pressure_mode)
        self.coef, _ = gait.spline_table()
        if head is not None:
            grid_cup, grid_head = cup.derived()["grid"], head.derived()["grid"]
        else:
            grid_cup = grid_head = np.zeros((2, 2))
        if self.wear_on:
            self.wear = head.kernel_arrays(cell_level) + cup.kernel_arrays(cell_level)
        else:
            self.wear = empty_wear_tuple()
        self.mem = np.zeros(layout.M_SIZE)
        self.acc = np.zeros(layout.A_SIZE)
        self.scratch = layout.new_scratch()
        self.grids = (grid_cup, grid_head)
        self.ef = self._foundation_tuple(cell_level)
        self.t = 0.0
        self.y = self.initial_state()
        self.h = INITIAL_STEP_S
        i = case.integrator
        self.atol = np.array([i.atol_position_m] * 3 + [i.atol_velocity_m_per_s] * 3)
        self.cycles_done = 0
        if not _warm:
            compile_kernels()

    def _foundation_tuple(self, cell_level: int) -> tuple:
        """Cup nodes, areas, current depths and cells, head depths, lookup grids.

        Empty arrays for Hertz contact (the kernels then never read them).
        """
        if self.case.contact.model != "elastic-foundation":
            return empty_foundation_tuple(self.grids)
        if self.head is None:
            from hipdyn.runner import surfaces_for

            self.head, self.cup = surfaces_for(self.case)
        cup = self.cup.kernel_arrays(cell_level)
        return (cup[0], cup[2], np.ascontiguousarray(self.cup.depth_m), *cup[3:],
                np.ascontiguousarray(self.head.depth_m), *self.grids)

    def record_wear(self, on: bool) -> None:
        """Switch Archard accumulation on or off (e.g. off during warm-up cycles)."""
        self.P[layout.P_WEAR_ON] = 1.0 if (on and self.wear_on) else 0.0

    def initial_state(self) -> np.ndarray:
        """At rest, ``initial_gap_m`` short of the wall along the initial load.

        The gentle first impact sets the impact velocity of the contact event
        that the hysteresis damping refers to (PHYSICS.md §3).
        """
        f0 = self.gait.force_in_pelvis(0.0)
        y = np.zeros(6)
        norm = float(np.linalg.norm(f0))
        if norm > 0:
            reach = self.case.geometry.radial_clearance_m - self.case.contact.initial_gap_m
            y[:3] = -f0 / norm * reach
        return y

    def context(self, rows: np.ndarray) -> tuple:
        return (self.P, self.coef, self.grids[0], self.grids[1], self.mem, self.acc, rows,
                self.wear, self.scratch, self.ef)

    def output_times(self, duration_s: float | None = None) -> np.ndarray:
        """Output times over the next ``duration_s`` (default one gait period)."""
        span = self.gait.period_s if duration_s is None else duration_s
        n = max(1, round(span / self.case.integrator.output_interval_s))
        return self.t + span * np.arange(1, n + 1) / n

    def run_cycle(self, duration_s: float | None = None) -> CycleResult:
        """Integrate one gait period (or ``duration_s``) from the current state."""
        t_out = self.output_times(duration_s)
        rows = np.zeros((t_out.size, layout.N_COLUMNS))
        self.acc[:] = 0.0
        for k in (1, 9):
            self.wear[k][:] = 0.0
        counters = np.zeros(3, dtype=np.int64)
        ctx = self.context(rows)
        i = self.case.integrator
        start = time.perf_counter()
        rhs = head_rhs_foundation if self.case.contact.model == "elastic-foundation" else head_rhs
        status, t, h = integrate_compiled(
            rhs, head_observer, ctx, self.t, self.y, t_out, RKF45.a, RKF45.b,
            RKF45.error_weights, RKF45.c, RKF45.error_exponent, self.atol, i.rtol, self.h,
            i.max_step_s, 1e-14, i.max_steps_per_cycle, counters)
        wall = time.perf_counter() - start
        self._check(status, t, h)
        self.t, self.h = t, h
        self.cycles_done += 1
        return self._result(rows, counters, wall)

    def run_cycle_quasistatic(self, steps_per_cycle: int = 20_000) -> CycleResult:
        """One cycle of the inertia-free, frictionless equilibrium (see wear.quasistatic)."""
        from hipdyn.wear.quasistatic import quasistatic_cycle

        t_out = self.output_times()
        n_out = t_out.size
        steps = max(steps_per_cycle // n_out, 1) * n_out
        rows = np.zeros((n_out, layout.N_COLUMNS))
        self.acc[:] = 0.0
        for k in (1, 9):
            self.wear[k][:] = 0.0
        saved = self.P.copy()
        # equilibrium: no damping, no friction
        self.P[layout.P_CHI] = 0.0
        self.P[layout.P_FRIC] = 0.0
        start = time.perf_counter()
        status = quasistatic_cycle(self.context(rows), self.t, self.gait.period_s, steps, t_out)
        wall = time.perf_counter() - start
        self.P[:] = saved
        self.t += self.gait.period_s
        self._check(STATUS_OBSERVER + status if status else 0, self.t, 0.0)
        self.cycles_done += 1
        return self._result(rows, np.array([0, steps, 0]), wall)

    def _check(self, status: int, t: float, h: float) -> None:
        phase = (t % self.gait.period_s) / self.gait.period_s * 100
        if status == STATUS_OBSERVER + layout.OBS_PENETRATION:
            raise NonPhysicalStateError(
                f"penetration exceeded {max_penetration_m(self.case) * 1e6:.1f} µm "
                f"at t = {t:.6f} s ({phase:.1f} % of the cycle); head centre = "
                f"{np.array2string(self.y[:3] * 1e6, precision=3)} µm. The load is too large "
                "for this clearance and stiffness: check the load units (N vs %BW) and the "
                "material moduli.", t=t, state=self.y.copy())
        check_status(status, t, self.y, h, hint=f"({phase:.1f} % of the gait cycle) " + _HINT)

    def _result(self, rows, counters, wall) -> CycleResult:
        a = self.acc
        stats = {
            "sliding_distance_m": a[layout.A_SLIDE],
            "peak_contact_force_N": a[layout.A_PEAK_FN],
            "max_penetration_m": a[layout.A_MAX_PEN],
            "contact_events": int(a[layout.A_EVENTS]),
            "contact_impulse_Ns": a[layout.A_IMPULSE],
            "max_slip_speed_m_per_s": a[layout.A_MAX_SLIP],
            "peak_friction_force_N": a[layout.A_PEAK_FT],
        }
        if self.case.contact.model == "elastic-foundation":
            # the largest node pressure: K_ef times the largest overlap
            stats["peak_contact_pressure_Pa"] = self.P[layout.P_KEF] * max(
                a[layout.A_MAX_PEN], 0.0)
        else:
            hertz = HertzContact.from_case(self.case)
            stats["peak_contact_pressure_Pa"] = float(hertz.peak_pressure(a[layout.A_PEAK_FN]))
        return CycleResult(
            rows=rows, stats=stats,
            counters={"rhs_evaluations": int(counters[0]), "steps_accepted": int(counters[1]),
                      "steps_rejected": int(counters[2])},
            wall_time_s=wall,
            head_dh_m=self.wear[1].copy() if self.wear_on else None,
            cup_dh_m=self.wear[9].copy() if self.wear_on else None,
        )

    # -- the KKT reference path ---------------------------------------------------------

    def run_cycle_kkt(self, duration_s: float | None = None,
                      baumgarte=(5.0, 5.0)) -> CycleResult:
        """One gait period (or ``duration_s``) on the full Pinocchio model (Python; reference).

        State ``[q (6), v (6)]`` with the rotations driven by Φ = q_rot − θ(t).
        Returns the same :class:`CycleResult` as :meth:`run_cycle`; the last
        constraint moments λ are in ``stats["constraint_moment_Nm"]``.
        """
        import pinocchio as pin

        model = self.model
        val, d1, d2 = np.zeros(6), np.zeros(6), np.zeros(6)
        y6 = np.zeros(6)
        P, scratch, mem = self.P, self.scratch, self.mem
        grid_cup, grid_head = self.grids
        last_lambda = np.zeros(3)

        def rhs(t, y, ctx, out):
            q, v = y[:6], y[6:]
            gait_channels(t, P[layout.P_PERIOD], P[layout.P_DTGRID], self.coef, val, d1, d2)
            pin.forwardKinematics(model.model, model.data, q, v)
            r = model.data.oMi[model.femur_joint].rotation
            scratch[0][:] = r
            scratch[1][:] = pin.getFrameVelocity(model.model, model.data, model.head_frame,
                                                 pin.LOCAL_WORLD_ALIGNED).angular
            y6[:3], y6[3:] = q[:3], v[:3]
            any_contact(y6, P, grid_cup, grid_head, mem, scratch, self.ef)
            f_hip = r @ val[3:6] if P[layout.P_FFRAME] > 0.5 else val[3:6]
            fn = scratch[7][2]
            force = -fn * scratch[4] + scratch[6] - f_hip
            a, lam = model.kkt_accelerations(q, v, force, d2[:3], q[3:] - val[:3],
                                             v[3:] - d1[:3], *baumgarte)
            last_lambda[:] = lam
            out[:6] = v
            out[6:] = a

        def observer(t_old, y_old, t_new, y_new, h, j, ctx):
            return head_observer(t_old, np.r_[y_old[:3], y_old[6:9]], t_new,
                                 np.r_[y_new[:3], y_new[6:9]], h, j, ctx)

        gait_channels(self.t, P[layout.P_PERIOD], P[layout.P_DTGRID], self.coef, val, d1, d2)
        y = np.concatenate([self.y[:3], val[:3], self.y[3:], d1[:3]])
        t_out = self.output_times(duration_s)
        rows = np.zeros((t_out.size, layout.N_COLUMNS))
        self.acc[:] = 0.0
        counters = np.zeros(3, dtype=np.int64)
        i = self.case.integrator
        atol = np.concatenate([self.atol[:3], [1e-10] * 3, self.atol[3:], [1e-8] * 3])
        start = time.perf_counter()
        status, t, h = integrate(
            rhs, observer, self.context(rows), self.t, y, t_out, RKF45.a, RKF45.b,
            RKF45.error_weights, RKF45.c, RKF45.error_exponent, atol, i.rtol, self.h,
            i.max_step_s, 1e-14, i.max_steps_per_cycle, counters)
        wall = time.perf_counter() - start
        self.y = np.concatenate([y[:3], y[6:9]])
        self._check(status, t, h)
        self.t, self.h = t, h
        self.cycles_done += 1
        result = self._result(rows, counters, wall)
        result.stats["constraint_moment_Nm"] = last_lambda.copy()
        return result


def timeseries_frame(rows: np.ndarray):
    """The time series rows as a pandas DataFrame with unit-named columns."""
    import pandas as pd

    return pd.DataFrame(rows, columns=list(layout.TIMESERIES_COLUMNS))
