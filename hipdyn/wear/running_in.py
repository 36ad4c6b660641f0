"""The solved-pressure wear schedule as the runner drives it (``wear.pressure = "solved"``).

Per geometry update:

1. the dynamics of a measured cycle (after its warm-up) is re-run when the
   geometry has moved on by ``wear.dynamics_interval_Mc`` since the last run,
   else the last measured cycle's kinematics are reused: with the rotations
   prescribed, wear changes the head-centre path by the wear depth only
   (µm against the 50 µm clearance) and leaves the contact direction, the
   normal force and the sliding as they were;
2. the pressure is solved on the current worn gap along that cycle and gives
   the per-cycle wear of both surfaces (:class:`hipdyn.wear.solved.SolvedWear`);
3. the increments are filtered and ΔN chosen from the stability bound and the
   rate's change (:class:`hipdyn.wear.schedule.WearUpdater`).

It also owns the guards: the dynamic sliding against the kinematic sliding,
the peak force against the peak load, and the rim overlap that coal sees.
"""

from __future__ import annotations

import time

import numpy as np

from hipdyn.gait.cycle import GaitCycle
from hipdyn.params import Case
from hipdyn.wear.calibrated import build_table, worn_table
from hipdyn.wear.schedule import WearUpdater
from hipdyn.wear.solved import CycleKinematics, SolvedWear
from hipdyn.wear.surface import WornSurface

#: guard thresholds (issue: summary warnings)
SLIDING_TOLERANCE = 0.05
PEAK_FORCE_FACTOR = 1.2
RIM_OVERLAP_LIMIT_M = 0.5e-6
#: phases of the worn-gap force table built for each re-run of the dynamics
#: (7 solves each; tests/test_worn_table.py checks this count within 2 % of the solver)
TABLE_ROWS = 25


class SolvedWearRun:
    """State of a solved-pressure wear run across geometry updates.

    Parameters
    ----------
    case, gait : Case, GaitCycle
    head, cup : WornSurface
    history : list of dict
        The run's wear history so far (a resumed run restores the schedule's
        last interval and rate and the contact grid from its last row).
    """

    def __init__(self, case: Case, gait: GaitCycle, head: WornSurface, cup: WornSurface,
                 history: list | None = None):
        w = case.wear
        self.case, self.gait = case, gait
        self.peak_load = gait.peak_force_N()
        self.solver = SolvedWear(case, head, cup, cells=w.contact_grid_cells,
                                 solve_every=w.solve_every_rows, peak_force_N=self.peak_load)
        self.updater = WearUpdater(case, head, cup, w.horizon_Mc, w.update_interval_Mc,
                                   w.adaptive_interval, self.peak_load)
        self.updater.schedule.target_amplification = w.min_amplification
        self.measured = None
        self.kinematics = None
        self.last_dynamics_Mc = None
        self.plan = None
        self.cycle_wear = None
        self.refreshed = False
        #: worn-gap tables built for the dynamics, and the seconds spent on them
        self.tables_built = 0
        self.table_build_s = 0.0
        #: (kind, text) warnings for the summary, collected by the runner
        self.pending: list[tuple[str, str]] = []
        if history:
            last = history[-1]
            self.updater.schedule._last_Mc = float(last.get("interval_Mc", 0.0))
            self.updater.schedule._last_rate = float(last.get("linear_rate_cup_um_per_Mc", 0.0))
            self.solver.half_width = float(last.get("contact_grid_half_width_mm",
                                                    self.solver.half_width * 1e3)) * 1e-3
            self.solver.rim_worn_length_m = float(last.get("rim_worn_length_mm", 0.0)) * 1e-3

    def needs_dynamics(self, mc_done: float) -> bool:
        """True when the next update must re-run the dynamics (first, or geometry moved on)."""
        if self.measured is None or self.last_dynamics_Mc is None:
            return True
        return mc_done - self.last_dynamics_Mc >= self.case.wear.dynamics_interval_Mc - 1e-9

    def contact_table(self):
        """The worn-gap force table for the dynamics about to be re-run, or None.

        Calibrated on the solver at the current geometry along the last measured
        cycle's kinematics (the path the dynamics will retrace within the wear
        depth); None before the first dynamics run (the unworn surfaces: Hertz is
        then the solver's law) and for the quasi-static path, which keeps Hertz.
        """
        if self.kinematics is None or self.case.run.mode == "quasistatic":
            return None
        start = time.perf_counter()
        table = worn_table(build_table(self.solver, self.kinematics[-1], rows=TABLE_ROWS,
                                       gradient=False))
        self.table_build_s += time.perf_counter() - start
        self.tables_built += 1
        return table

    def restore_kinematics(self, rows: np.ndarray) -> None:
        """Kinematics of a resumed run's last simulated cycle (rows from the checkpoint).

        Only the force table of the next dynamics run reads them; that run is
        due anyway (a solved run checkpoints only before one), so the resumed
        run builds the same table as the uninterrupted one.
        """
        self.kinematics = [CycleKinematics.from_rows(rows, self.gait)]

    def set_measured(self, measured: list, mc_done: float) -> None:
        """Kinematics of freshly simulated measured cycles (the mean wear over them is used)."""
        self.measured = measured
        self.kinematics = [CycleKinematics.from_rows(m.rows, self.gait) for m in measured]
        self.last_dynamics_Mc = mc_done
        self.refreshed = True

    def increments(self, mc_done: float) -> tuple[np.ndarray, np.ndarray]:
        """Filtered per-cycle increments of head and cup on the current geometry.

        Also sets :attr:`plan`, the next ΔN.
        """
        dh_head = dh_cup = None
        rim_head = rim_cup = 0.0       # arrays after the first (there is always one) cycle
        slide = 0.0
        for kin in self.kinematics:
            # each update starts cold: a resumed run repeats an uninterrupted one exactly
            self.solver._warm = None
            self.solver._reach = None
            cw = self.solver.cycle(kin)
            dh_head = cw.head_dh_m if dh_head is None else dh_head + cw.head_dh_m
            dh_cup = cw.cup_dh_m if dh_cup is None else dh_cup + cw.cup_dh_m
            rim_head = rim_head + cw.head_dh_m * cw.head_rim_share
            rim_cup = rim_cup + cw.cup_dh_m * cw.cup_rim_share
            slide = max(slide, cw.stats["max_node_sliding_m"])
        n = len(self.kinematics)
        self.cycle_wear = cw
        inc_head, inc_cup = self.updater.filtered(dh_head / n, dh_cup / n)
        # each node's share of its depth worn on rim rows (WornSurface.rim_depth_m): the
        # rim part passes the same (linear, volume-keeping) filter, which spreads it to
        # neighbours the rows themselves never touched
        rim_inc = self.updater.filtered(rim_head / n, rim_cup / n)
        self.rim_share = tuple(
            np.divide(r, inc, out=np.zeros_like(inc), where=inc > 0.0).clip(0.0, 1.0)
            for r, inc in zip(rim_inc, (inc_head, inc_cup), strict=True))
        self.plan = self.updater.plan(mc_done, slide, float(inc_cup.max(initial=0.0)) * 1e12)
        if not self.case.wear.adaptive_interval:
            if self.plan.reason:
                self.pending.append(("update interval", self.plan.reason))
            self.plan.reason = "fixed"
        return inc_head, inc_cup

    def history_fields(self, measured: list) -> dict:
        """Columns of wear_history.csv that only the solved schedule has."""
        cw, plan, k = self.cycle_wear, self.plan, self.case.material.cup_wear_factor_m2_per_N
        rh = self.case.geometry.head_radius_m
        work = float(np.mean([kin.archard_work_Nm(rh) for kin in self.kinematics]))
        out = {
            "interval_Mc": plan.interval_Mc,
            "amplification_factor": plan.amplification,
            "interval_reason": plan.reason,
            "node_sliding_in_contact_mm_per_cycle": plan.sliding_m * 1e3,
            "archard_volume_rate_mm3_per_Mc": k * work * 1e15,
            "solved_peak_pressure_MPa": cw.stats["peak_pressure_Pa"] * 1e-6,
            "rim_peak_pressure_MPa": cw.stats["rim_peak_pressure_Pa"] * 1e-6,
            # the worn rim: its rounding radius and the length along it the wear spreads over
            "rim_edge_radius_mm": cw.stats["rim_edge_radius_m"] * 1e3,
            "rim_worn_length_mm": self.solver.rim_worn_length_m * 1e3,
            "contact_radius_at_peak_load_mm": cw.stats["contact_radius_at_peak_m"] * 1e3,
            "elastic_approach_at_peak_load_um": cw.stats["approach_at_peak_m"] * 1e6,
            "contact_grid_half_width_mm": self.solver.half_width * 1e3,
            "solves_per_cycle": cw.stats["solves"],
            "solver_ms_per_call": cw.stats["solve_ms_per_call"],
            "solver_iterations_mean": cw.stats["mean_iterations"],
            "dynamics_rerun": int(self.refreshed),
        }
        self.refreshed = False
        return out

    def centre_at_peak(self) -> np.ndarray:
        """Head centre [m] that the solver put under the peak load (for the coal check)."""
        return self.cycle_wear.stats["centre_at_peak_m"]


def add_warnings(warnings: list[str], found: list[tuple[str, str]]) -> None:
    """Append each (kind, text) whose kind is not yet in ``warnings`` (first occurrence only)."""
    for kind, text in found:
        tag = f"[{kind}]"
        if not any(w.startswith(tag) for w in warnings):
            warnings.append(f"{tag} {text}")


def guard_warnings(measured: list, gait: GaitCycle, head_radius_m: float,
                   update: int) -> list[tuple[str, str]]:
    """Speaking guards on one update's measured cycles: sliding and peak force."""
    out = []
    peak_load = gait.peak_force_N()
    for m in measured:
        kin = CycleKinematics.from_rows(m.rows, gait)
        s_kin = kin.kinematic_sliding_m(head_radius_m)
        s_dyn = m.stats["sliding_distance_m"]
        if s_kin > 0 and abs(s_dyn / s_kin - 1.0) > SLIDING_TOLERANCE:
            out.append(("sliding", f"update {update}: the contact point slid "
                       f"{s_dyn * 1e3:.1f} mm in a cycle against {s_kin * 1e3:.1f} mm from the "
                       "prescribed motion "
                       f"(more than {SLIDING_TOLERANCE:.0%} apart): the head centre vibrates "
                       "or the contact point jumps; wear from this cycle is suspect"))
            break
    peak = max(m.stats["peak_contact_force_N"] for m in measured)
    if peak > PEAK_FORCE_FACTOR * peak_load:
        out.append(("peak force", f"update {update}: peak contact force {peak:.0f} N exceeds "
                   f"{PEAK_FORCE_FACTOR}× the peak load {peak_load:.0f} N: impacts or a "
                   "contact law inconsistent with the worn geometry"))
    return out


def rim_overlap_warning(rim_overlap_m: float, update: int) -> list[tuple[str, str]]:
    """Warning when coal finds the worn cup's rim overlapping the head beyond 0.5 µm."""
    if rim_overlap_m > RIM_OVERLAP_LIMIT_M:
        return [("rim overlap", f"update {update}: coal finds the worn cup overlapping the head "
                f"{rim_overlap_m * 1e6:.2f} µm beyond the contact-centre penetration: the "
                "head sits in a dimple narrower than itself (the worn geometry the contact "
                "law assumes is not the one the meshes show)")]
    return []
