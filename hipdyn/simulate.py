"""One simulated gait cycle at a time: case + gait + surfaces in, per-cycle results out.

:class:`Simulation` builds the compiled layer's inputs (:mod:`hipdyn.layout`)
from a case and runs cycles on one of three paths; it knows nothing of files
(:mod:`hipdyn.results` writes them), of the wear schedule (:mod:`hipdyn.runner`)
or of contact formulas (:mod:`hipdyn.contact`).

* ``run_cycle``: the reduced path, three translational ODEs, compiled RHS in
  the compiled, disk-cached RKF45 loop (:mod:`hipdyn.dynamics.stepper`).
* ``run_cycle_kkt``: the full 6-DOF Pinocchio model with driving constraints
  and Baumgarte stabilisation, solved as a KKT system per RHS evaluation, in
  Python — the reference the reduced path is tested against.
* ``run_cycle_quasistatic``: the inertia-free, frictionless equilibrium.

A :class:`Simulation` reads the surfaces' wear depth when it is built: build a
new one after each geometry update (the runner does).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
from dataclasses import dataclass

import numba
import numpy as np

from hipdyn import layout
from hipdyn.contact.kernel import effective_clearance
from hipdyn.contact.laws import (
    NORMAL_CONTACT,
    FrictionLaw,
    HertzContact,
    damping_from_case,
    foundation_modulus,
    stick_from_case,
)
from hipdyn.contact.rim import CupRim
from hipdyn.contact.rim_law import edge_law_table, write_edge_law
from hipdyn.contact.rim_solver import rim_law as solved_rim_law
from hipdyn.contact.rim_standin import band_semi_axes_m, rim_patch_radius_m
from hipdyn.contact.table_law import table_contact
from hipdyn.couples import COUPLES
from hipdyn.dynamics.kkt import integrate_kkt
from hipdyn.dynamics.quasistatic import quasistatic_cycle
from hipdyn.dynamics.stepper import integrate_head
from hipdyn.errors import DislocationError, NonPhysicalStateError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.integrate import RKF45, STATUS_OBSERVER, check_status
from hipdyn.layout import DepthGrids, GaitTable, HeadContext, WearSurfaces, WornTable
from hipdyn.microseparation import write_params as write_microseparation
from hipdyn.model import HipModel
from hipdyn.params import Case
from hipdyn.wear.archard import WEAR_PRESSURE
from hipdyn.wear.guards import PEAK_FORCE_FACTOR
from hipdyn.wear.laws import kernel_factors
from hipdyn.wear.surface import WornSurface, surfaces_for

__all__ = ["CycleResult", "Simulation", "compile_kernels", "foundation_modulus", "gait_table",
           "kernel_params", "max_penetration_m", "timeseries_frame"]

#: penetration beyond this fraction of the radial clearance is non-physical
MAX_PENETRATION_FRACTION = 0.5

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


log = logging.getLogger("hipdyn")
#: a kernel compile (or cache load) taking longer than this is announced [s]
COMPILE_NOTICE_S = 3.0

# context types whose hot loop this process has compiled or loaded, and the time spent
_COMPILED: dict = {"types": set(), "seconds": 0.0}


def compile_kernels(sim: Simulation | None = None) -> float:
    """Compile (or load from numba's disk cache) the hot loop for ``sim``'s context type.

    Default: the founding case's.  Runs a 1 µs integration on copies of the
    simulation's memory; returns the seconds spent (0 when this process already
    has that variant).  Simulation calls it when built, so that ``wall_time_s``
    measures simulation only.
    """
    start = time.perf_counter()
    if sim is None:
        from hipdyn.gait.iso14242 import iso14242_1

        sim = Simulation(Case(), iso14242_1(samples=16), compile_now=False)
    params = sim.params.copy()
    params["wear_on"] = False
    ctx = sim.context(np.zeros((1, layout.N_COLUMNS)))._replace(
        params=params, memory=sim.memory.copy(), accumulators=sim.accumulators.copy(),
        scratch=layout.new_scratch())
    key = numba.typeof(ctx)
    if key in _COMPILED["types"]:
        return 0.0
    counters = np.zeros(3, dtype=np.int64)
    # numba compiles a variant on its first use on a machine (a minute or two) and loads it
    # from its disk cache afterwards (a second): say so when it takes long, not before
    notice = threading.Timer(COMPILE_NOTICE_S, log.warning, args=(
        "compiling the simulation kernels for this model variant (once per machine, about "
        "1–2 minutes; later runs load them in about a second) ...",))
    notice.daemon = True
    notice.start()
    try:
        integrate_head(ctx, 0.0, sim.y.copy(), np.array([1e-6]), RKF45.a, RKF45.b,
                   RKF45.error_weights, RKF45.c, RKF45.error_exponent, sim.atol, 1e-6, 1e-7,
                   1e-3, 1e-14, 1000, counters)
    finally:
        notice.cancel()
    _COMPILED["types"].add(key)
    seconds = time.perf_counter() - start
    _COMPILED["seconds"] += seconds
    return seconds


def kernel_params(case: Case, model: HipModel, worn: bool, wear_on: bool,
                  pressure_code: int | None = None) -> np.ndarray:
    """The compiled kernels' parameter record (shape (1,), :data:`layout.PARAMS`) of a case."""
    p = layout.new_params()
    p["mass_kg"] = model.mass_kg
    p["com_x_m"], p["com_y_m"], p["com_z_m"] = model.com_femur_m
    (p["gravity_x_m_per_s2"], p["gravity_y_m_per_s2"],
     p["gravity_z_m_per_s2"]) = model.gravity_m_per_s2
    p["head_radius_m"] = case.geometry.head_radius_m
    p["radial_clearance_m"] = case.geometry.radial_clearance_m
    HertzContact.from_case(case).write_params(p)
    damping_from_case(case).write_params(p)
    FrictionLaw.from_case(case).write_params(p)
    stick_from_case(case).write_params(p)
    p["impact_velocity_floor_m_per_s"] = case.contact.impact_velocity_floor_m_per_s
    p["worn"] = worn
    p["wear_on"] = wear_on
    p["head_wear_factor_m2_per_N"], p["cup_wear_factor_m2_per_N"] = kernel_factors(case)
    p["pressure_code"] = (WEAR_PRESSURE[case.wear_pressure].code if pressure_code is None
                          else pressure_code)
    p["max_penetration_m"] = max_penetration_m(case)
    write_rim_params(case, p)
    return p


def write_rim_params(case: Case, p: np.ndarray) -> None:
    """The rim's geometry and force law in the parameter record.

    The law is the rim band solver's fit (:func:`hipdyn.contact.rim_solver.rim_law`:
    five band solves, ~0.1 s, cached per geometry and material), at the set
    separation with microseparation and at the solver's representative 0.5 mm
    otherwise (a steep cup's head reaching the edge).  The band's size and peak
    pressure in the time series stay the closed-form estimate of
    :mod:`hipdyn.contact.rim_standin` (the solved-pressure path reports the
    band solver's peak).
    """
    rim = CupRim.of(case.geometry)
    (p["rim_axis_x"], p["rim_axis_y"], p["rim_axis_z"], p["cup_radius_m"],
     p["rim_cos_half_angle"], p["rim_sin_half_angle"], p["rim_edge_radius_m"]) = rim.as_tuple()
    ms = case.microseparation
    separation = (case.geometry.radial_clearance_m + ms.displacement_m) if ms.enabled else None
    law = solved_rim_law(case, separation)
    p["rim_stiffness_N_per_m_pow"] = law.stiffness_N_per_m_pow
    p["rim_exponent"] = law.exponent
    if separation is not None:
        # the head slides over the edge from where it rides to the tangent point: the law
        # along the edge (hipdyn.contact.rim_law; eight stored fits)
        write_edge_law(p, *edge_law_table(case, separation))
    width = rim_blend_width_rad(case)
    p["rim_blend_width_rad"] = width
    p["rim_blend_cos"] = math.cos(rim.half_angle_rad - width)
    p["rim_patch_radius_m"] = rim_patch_radius_m(case)
    # the band's semi-axes grow as F^(1/3): p0 = 3F/(2π a b) and √(ab), per F^(1/3) at 1 N
    across, along = band_semi_axes_m(case, 1.0)
    p["rim_pressure_Pa_per_N_cbrt"] = 3.0 / (2.0 * math.pi * across * along)
    p["rim_band_radius_m_per_N_cbrt"] = math.sqrt(across * along)
    write_microseparation(case.microseparation, case.gait.period_s, float(p["mass_kg"][0]), p)


#: the load at which the sphere-to-edge blend band is sized [N] (the ISO 14242-1 peak)
RIM_BLEND_LOAD_N = 3000.0


def rim_blend_width_rad(case: Case) -> float:
    """α [rad]: the band inside the bearing cone over which the contact passes to the edge.

    A conformal patch whose centre is within its own half-angle ``a/R_h`` of the
    rim overhangs the edge: its support passes from the sphere's law to the
    edge's.  The kernel blends the two elastic forces with a smoothstep over
    ``θ_b − α ≤ θ ≤ θ_b`` (so the force is continuous where the law changes,
    which an adaptive integrator needs when a loaded head sits at the rim); α is
    the unworn Hertz patch half-angle at :data:`RIM_BLEND_LOAD_N`, within 1–20°
    (a polyethylene liner under Hertz would give ~50°, far past the range where
    Hertz holds: its patch is no guide to the overhang).
    """
    hertz = HertzContact.from_case(case)
    a = float(hertz.contact_radius(RIM_BLEND_LOAD_N))
    return min(max(a / case.geometry.head_radius_m, math.radians(1.0)), math.radians(20.0))


def table_reach(table: WornTable, t: float, u: np.ndarray, clearance_m: float) -> float:
    """Head-centre distance [m] along the unit u at which the table's contact begins at t.

    ``c_eff(u)`` adds the depths of head and cup along u, which touch there only if
    their pockets line up; where they do not, the worn pair touches earlier, off u,
    and the table (whose touching reach knows it) carries force from there.  A run
    started at ``c_eff`` began up to 2.8 µm inside the table's contact (2.2 kN at
    t = 0 on the 10.7-Mc founding cup with friction), and once was thrown out of
    the pocket and back through it (penetration past 25 µm within 1 ms).  Wear only
    opens the gap, so the reach is at least the clearance c; short of the reach the
    table's approach is minus the distance to it, read here at c/2.
    """
    probe = 0.5 * clearance_m
    _, delta, _, _, _ = table_contact(float(t), table.period_s, probe * u[0], probe * u[1],
                                      probe * u[2], table.phase_s, table.rows, table.levels,
                                      table.cells, 0.0, 0.0)
    return probe - delta


def gait_table(gait: GaitCycle) -> GaitTable:
    """The gait's spline table and timing for the compiled kinematics."""
    coef, dt = gait.spline_table()
    return GaitTable(coef, float(gait.period_s), float(dt), gait.force_frame == "femur")


def max_penetration_m(case: Case) -> float:
    """Penetration beyond which the state is declared non-physical.

    Half the radial clearance for hard-on-hard couples (Hertz δ is a few µm).
    A polyethylene liner under Hertz theory sinks by the order of the clearance
    itself: that is the known failure of Hertz for soft liners (reported as a
    warning), not a diverging integration, so there the bound is geometric
    (a fifth of the head radius).
    """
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
    compile_now : bool
        Compile (or load) the hot loop for this variant now, so that the cycles'
        ``wall_time_s`` measure simulation only; False for :func:`compile_kernels`'
        own probe and for callers that only evaluate the right-hand side.
    table : WornTable, optional
        The worn-gap force table calibrated on the solver at these surfaces'
        geometry (:func:`hipdyn.wear.calibrated.worn_table`): the contact
        kernel takes the normal force from it instead of Hertz on the enlarged
        clearance (or the foundation).  None: the case's contact model alone.

    Attributes
    ----------
    params, memory, accumulators : the kernel records (see :mod:`hipdyn.layout`)
    gait_table, depths, scratch : GaitTable, DepthGrids, Scratch
    wear_nodes : WearSurfaces or None (wear not collected)
    foundation : Foundation or None (Hertz contact)
    table : WornTable or None
    """

    def __init__(self, case: Case, gait: GaitCycle, head: WornSurface | None = None,
                 cup: WornSurface | None = None, accumulate_wear: bool = False,
                 table: WornTable | None = None, compile_now: bool = True,
                 start_m: np.ndarray | None = None):
        self.case = case
        self._start_m = None if start_m is None else np.asarray(start_m, dtype=float)
        self.gait = gait
        self.model = HipModel(mass_kg=case.body.mass_kg,
                              gravity_m_per_s2=case.body.gravity_m_per_s2)
        self.head, self.cup = head, cup
        level = case.wear.cell_level
        worn = bool(head is not None and (head.worn or cup.worn))
        self.wear_on = bool(accumulate_wear and head is not None)
        self.params = kernel_params(case, self.model, worn, self.wear_on)
        # the observer times the force beyond the peak-force guard (hipdyn.wear.guards)
        self.params["overload_force_N"] = PEAK_FORCE_FACTOR * gait.peak_force_N()
        self.gait_table = gait_table(gait)
        if head is not None:
            self.depths = DepthGrids(cup.derived()["grid"], head.derived()["grid"])
        else:
            self.depths = DepthGrids(np.zeros((2, 2)), np.zeros((2, 2)))
        self.wear_nodes = (WearSurfaces(head.kernel_nodes(level), cup.kernel_nodes(level))
                           if self.wear_on else None)
        self.memory = layout.new_memory()
        self.accumulators = layout.new_accumulators()
        self.scratch = layout.new_scratch()
        contact_model = NORMAL_CONTACT[case.contact.model]
        if contact_model.needs_surfaces and self.head is None:
            self.head, self.cup = surfaces_for(case)
        self.foundation = contact_model.kernel_data(case, self.head, self.cup, level)
        self.table = table
        self.t = 0.0
        self.y = self.initial_state()
        i = case.integrator
        self.h = i.initial_step_s
        self.atol = np.array([i.atol_position_m] * 3 + [i.atol_velocity_m_per_s] * 3)
        self.cycles_done = 0
        self._span_s = 0.0
        if compile_now:
            compile_kernels(self)

    def record_wear(self, on: bool) -> None:
        """Switch Archard accumulation on or off (e.g. off during warm-up cycles)."""
        self.params["wear_on"] = bool(on and self.wear_on)

    def initial_state(self) -> np.ndarray:
        """At rest, ``initial_gap_m`` short of the wall along the initial load.

        The gentle first impact sets the impact velocity of the contact event
        that the hysteresis damping refers to.  With ``start_m`` (a re-run given
        where the head was at the cycle's start in the last trusted cycle) the head
        starts at rest ``initial_gap_m`` inside that place instead.
        """
        y = np.zeros(6)
        if self._start_m is not None and np.linalg.norm(self._start_m) > 0:
            r = float(np.linalg.norm(self._start_m))
            y[:3] = self._start_m * max(r - self.case.contact.initial_gap_m, 0.0) / r
            return y
        f0 = self.gait.force_in_pelvis(0.0)
        norm = float(np.linalg.norm(f0))
        if norm > 0:
            u = -f0 / norm
            clear = self.case.geometry.radial_clearance_m
            if self.params["worn"]:
                # the worn wall: from the unworn clearance a worn cup's head would fall
                # tens of µm onto it, an impact the run never has (and, at long horizons,
                # through it)
                r = np.ascontiguousarray(self.gait.rotation(0.0).as_matrix()[0])
                clear = effective_clearance(clear, True, self.depths.cup_m, self.depths.head_m,
                                            r, u[0], u[1], u[2])
            if self.table is not None:
                clear = table_reach(self.table, self.t, u,
                                    self.case.geometry.radial_clearance_m)
            y[:3] = u * (clear - self.case.contact.initial_gap_m)
        return y

    def context(self, rows: np.ndarray) -> HeadContext:
        """Everything the compiled kernels read and write, with ``rows`` for the time series."""
        return HeadContext(self.params, self.gait_table, self.depths, self.memory,
                           self.accumulators, rows, self.wear_nodes, self.scratch,
                           self.foundation, self.table)

    def output_times(self, duration_s: float | None = None) -> np.ndarray:
        """Output times over the next ``duration_s`` (default one gait period)."""
        span = self.gait.period_s if duration_s is None else duration_s
        self._span_s = float(span)
        n = max(1, round(span / self.case.integrator.output_interval_s))
        return self.t + span * np.arange(1, n + 1) / n

    def _start_cycle(self, n_out: int) -> np.ndarray:
        """Zero the accumulators and wear increments; the cycle's empty time series."""
        self.accumulators[...] = layout.new_accumulators()
        if self.wear_nodes is not None:
            for surface in self.wear_nodes:
                surface.depth_increment_m[:] = 0.0
        return np.zeros((n_out, layout.N_COLUMNS))

    def run_cycle(self, duration_s: float | None = None) -> CycleResult:
        """Integrate one gait period (or ``duration_s``) from the current state."""
        t_out = self.output_times(duration_s)
        rows = self._start_cycle(t_out.size)
        counters = np.zeros(3, dtype=np.int64)
        ctx = self.context(rows)
        i = self.case.integrator
        start = time.perf_counter()
        status, t, h = integrate_head(
            ctx, self.t, self.y, t_out, RKF45.a, RKF45.b, RKF45.error_weights, RKF45.c,
            RKF45.error_exponent, self.atol, i.rtol, self.h, i.max_step_s, i.min_step_s,
            i.max_steps_per_cycle, counters)
        wall = time.perf_counter() - start
        self._check(status, t, h)
        self.t, self.h = t, h
        self.cycles_done += 1
        return self._result(rows, counters, wall)

    def run_cycle_quasistatic(self, steps_per_cycle: int = 20_000) -> CycleResult:
        """One cycle of the inertia-free, frictionless equilibrium (see dynamics.quasistatic)."""
        t_out = self.output_times()
        n_out = t_out.size
        steps = max(steps_per_cycle // n_out, 1) * n_out
        rows = self._start_cycle(n_out)
        saved = self.params.copy()
        # equilibrium: no damping, no friction
        self.params["damping_chi"] = 0.0
        self.params["normal_damping_scale_sqrt_kg"] = 0.0
        self.params["tangential_damping_scale_sqrt_kg"] = 0.0
        self.params["friction_code"] = FrictionLaw.code
        start = time.perf_counter()
        status = quasistatic_cycle(self.context(rows), self.t, self.gait.period_s, steps, t_out)
        wall = time.perf_counter() - start
        self.params[...] = saved
        self.t += self.gait.period_s
        self._check(STATUS_OBSERVER + status if status else 0, self.t, 0.0)
        self.cycles_done += 1
        return self._result(rows, np.array([0, steps, 0]), wall)

    def run_cycle_kkt(self, duration_s: float | None = None,
                      baumgarte: tuple[float, float] | None = None) -> CycleResult:
        """One gait period (or ``duration_s``) on the full Pinocchio model (Python; reference).

        State ``[q (6), v (6)]`` with the rotations driven by Φ = q_rot − θ(t)
        (see :mod:`hipdyn.dynamics.kkt`); ``baumgarte`` (α, β) [1/s] overrides the
        case's ``integrator.baumgarte_*_per_s``.  Returns the same
        :class:`CycleResult` as :meth:`run_cycle`; the last constraint moments λ
        are in ``stats["constraint_moment_Nm"]``.
        """
        i = self.case.integrator
        if baumgarte is not None:
            i = dataclasses.replace(i, baumgarte_alpha_per_s=baumgarte[0],
                                    baumgarte_beta_per_s=baumgarte[1])
        t_out = self.output_times(duration_s)
        rows = np.zeros((t_out.size, layout.N_COLUMNS))
        self.accumulators[...] = layout.new_accumulators()
        counters = np.zeros(3, dtype=np.int64)
        start = time.perf_counter()
        status, t, h, moment = integrate_kkt(self.model, self.context(rows), self.t, self.y,
                                             t_out, self.h, self.atol, i, counters)
        wall = time.perf_counter() - start
        self._check(status, t, h)
        self.t, self.h = t, h
        self.cycles_done += 1
        result = self._result(rows, counters, wall)
        result.stats["constraint_moment_Nm"] = moment.copy()
        return result

    def _check(self, status: int, t: float, h: float) -> None:
        phase = (t % self.gait.period_s) / self.gait.period_s * 100
        if status == STATUS_OBSERVER + layout.OBS_DISLOCATION:
            raise DislocationError(
                f"the head left the cup over the rim at t = {t:.6f} s ({phase:.1f} % of the "
                f"cycle): the head centre is "
                f"{np.linalg.norm(self.y[:3]) * 1e3:.2f} mm from the cup centre, past the end "
                "of the rim edge: the hip load does not hold it in the cup. Check the load "
                "(zero, or pointing out of the cup opening), microseparation.displacement_m and "
                "spring_mismatch_m, and the cup angles and bearing_arc_deg.",
                t=t, state=self.y.copy())
        if status == STATUS_OBSERVER + layout.OBS_PENETRATION:
            raise NonPhysicalStateError(
                f"penetration exceeded {max_penetration_m(self.case) * 1e6:.1f} µm "
                f"at t = {t:.6f} s ({phase:.1f} % of the cycle); head centre = "
                f"{np.array2string(self.y[:3] * 1e6, precision=3)} µm. The load is too large "
                "for this clearance and stiffness: check the load units (N vs %BW) and the "
                "material moduli.", t=t, state=self.y.copy())
        check_status(status, t, self.y, h, hint=f"({phase:.1f} % of the gait cycle) " + _HINT)

    def _result(self, rows, counters, wall) -> CycleResult:
        a = self.accumulators[0]
        stats = {
            "sliding_distance_m": a["sliding_distance_m"],
            "peak_contact_force_N": a["peak_normal_force_N"],
            "max_penetration_m": a["max_penetration_m"],
            "contact_events": int(a["contact_events"]),
            "contact_impulse_Ns": a["contact_impulse_Ns"],
            "max_slip_speed_m_per_s": a["max_slip_speed_m_per_s"],
            "peak_friction_force_N": a["peak_friction_force_N"],
            "rim_contact_time_s": a["rim_contact_time_s"],
            "peak_rim_force_N": a["peak_rim_force_N"],
            "max_separation_m": max(a["max_separation_m"], 0.0),
            "rim_contact_events": int(a["rim_contact_events"]),
            "overload_time_s": a["overload_time_s"],
            "simulated_time_s": self._span_s,
        }
        stats["peak_contact_pressure_Pa"] = NORMAL_CONTACT[self.case.contact.model] \
            .peak_pressure_Pa(self.case, a["peak_normal_force_N"], a["max_penetration_m"])
        wear = self.wear_nodes
        return CycleResult(
            rows=rows, stats=stats,
            counters={"rhs_evaluations": int(counters[0]), "steps_accepted": int(counters[1]),
                      "steps_rejected": int(counters[2])},
            wall_time_s=wall,
            head_dh_m=wear.head.depth_increment_m.copy() if wear is not None else None,
            cup_dh_m=wear.cup.depth_increment_m.copy() if wear is not None else None,
        )


def timeseries_frame(rows: np.ndarray):
    """The time series rows as a pandas DataFrame with unit-named columns."""
    import pandas as pd

    return pd.DataFrame(rows, columns=list(layout.TIMESERIES_COLUMNS))
