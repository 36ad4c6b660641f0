"""Run a case end to end: the loop over geometry updates.

For each update the wear schedule (:mod:`hipdyn.wear.schedule`) says whether the
dynamics is re-run; if so, a fresh :class:`~hipdyn.simulate.Simulation` on the current
worn surfaces runs the schedule's warm-up and measured cycles.  The schedule turns the
measured cycles into per-cycle depth increments and an interval ΔN; their product is
added to both surfaces.  After every update the run writes its history row, progress
line, ``status.json``, a ParaView snapshot and a checkpoint, so a killed run loses at most
one update and ``resume`` continues it to exactly the numbers an uninterrupted run gives.
The summary is built by :mod:`hipdyn.metrics`; every file goes through
:class:`hipdyn.resultdir.ResultDir`.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from hipdyn.checkpoint import RunState, checkpoint_arrays, read_checkpoint
from hipdyn.couples import gravimetric_wear
from hipdyn.errors import HipdynError, IntegrationError, ResultsError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.guards import NO_GEOMETRY_CHECK, add_warnings, geometry_check, guard_warnings
from hipdyn.metrics import RunOutcome, build_summary, stack_rows, timeseries_frame
from hipdyn.params import Case
from hipdyn.progress import Progress
from hipdyn.resultdir import ResultDir
from hipdyn.results import (
    CASE_FILE,
    CHECKPOINT_FILE,
    GAIT_CSV_FILE,
    HISTORY_FILE,
    STATE_COMPLETE,
    STATE_RUNNING,
    SUMMARY_FILE,
    TIMESERIES_FILE,
)
from hipdyn.run_inputs import check_resumable, check_run_inputs, gait_warnings, with_saved_gait
from hipdyn.simulate import CycleResult, Simulation
from hipdyn.units import CYCLES_PER_MC, M3_TO_MM3, M_TO_UM
from hipdyn.wear.schedule import fixed_updates, schedule_for
from hipdyn.wear.surface import WornSurface, surfaces_for

log = logging.getLogger("hipdyn")

#: geometry updates one run may make (the adaptive ΔN of a 20-Mc run needs about 100)
MAX_UPDATES = 20_000
#: ParaView snapshots (vtk/*.vtp) per run at most: long runs keep every k-th update
VTK_MAX_SNAPSHOTS = 100

__all__ = ["CaseRunner", "run_case"]


class CaseRunner:
    """Runs one case into one result directory.

    Parameters
    ----------
    case : Case
    gait : GaitCycle
    out_dir : path
    progress : bool or {"bar", "lines"}
        See :class:`hipdyn.progress.Progress`.
    force : bool
        Replace a run already in ``out_dir`` (only files hipdyn can prove it wrote).
    surfaces : (WornSurface, WornSurface), optional
        Head and cup to wear (e.g. an activity protocol's shared surfaces); by
        default the case's unworn ones.
    """

    def __init__(self, case: Case, gait: GaitCycle, out_dir: str | Path,
                 progress: bool | str = False, force: bool = False,
                 surfaces: tuple[WornSurface, WornSurface] | None = None):
        check_run_inputs(case, gait)
        self.case, self.gait = with_saved_gait(case, gait), gait
        self.dir = ResultDir(out_dir)
        self.out = self.dir.path
        self.force = force
        self.head, self.cup = surfaces if surfaces is not None else surfaces_for(self.case)
        self.schedule = schedule_for(self.case, gait, self.head, self.cup)
        s = self.schedule
        self.progress = Progress(progress, self.out, self.case.wear, s.n_updates,
                                 s.warmup_cycles + s.measured_cycles)
        self._snapshot_stride = math.ceil(fixed_updates(self.case) / VTK_MAX_SNAPSHOTS)
        self._last_state = np.zeros(6)

    def run(self, resume: bool = False) -> dict:
        """Run (or resume) the case; write every result file; return the summary.

        Raises
        ------
        ResultsError
            ``out_dir`` holds a run (and not ``force``) or a file hipdyn did not write
            where it would write one, another process writes it, or (``resume``) the
            directory cannot be resumed with this case.
        """
        if resume:
            self.dir.open_resume()
        else:
            self.dir.open_new(force=self.force)
        st = RunState()
        try:
            st = self._start(resume)
            self.progress.open(st.update)
            while not self.schedule.done(st.mc_done, st.update):
                self._update(st)
                if not self.schedule.done(st.mc_done, st.update):
                    self._checkpoint(st)
            if not st.measured:
                raise ResultsError(f"{self.out}: the checkpoint says the run already finished; "
                                   "nothing to resume")
            return self._finish(st)
        except BaseException as exc:
            reason = (str(exc) if isinstance(exc, HipdynError) else
                      f"internal error: {type(exc).__name__}: {exc}" if isinstance(exc, Exception)
                      else f"interrupted: {type(exc).__name__}")
            self.dir.mark_failed(reason, t_s=getattr(exc, "t", None), **self._status(st))
            raise
        finally:
            self.progress.close()
            self.dir.release()

    # -- one update --------------------------------------------------------------------

    def _update(self, st: RunState) -> None:
        sched, case = self.schedule, self.case
        measured = self._simulate(st) if sched.needs_dynamics(st.mc_done) else None
        step = sched.step(measured, st.mc_done)
        if case.wear.enabled and not (step.interval_Mc > 0 and st.update < MAX_UPDATES):
            # a schedule that stops advancing would loop for ever with no output
            raise IntegrationError(
                f"the wear schedule stalled at {st.mc_done:.6g} of {case.wear.horizon_Mc:g} "
                f"Mc after {st.update} updates (next interval {step.interval_Mc:.3g} Mc); "
                "raise wear.update_interval_Mc or shorten wear.horizon_Mc")
        if measured is not None:
            st.measured, st.schedule["measured_update"] = measured, st.update + 1
        if st.first_rows is None:
            st.first_rows = stack_rows(st.measured, st.update + 1)
        if case.wear.enabled:
            self.head.add_depth(step.inc_head_m * step.interval_Mc * CYCLES_PER_MC,
                                step.rim_share[0])
            self.cup.add_depth(step.inc_cup_m * step.interval_Mc * CYCLES_PER_MC,
                               step.rim_share[1])
        st.mc_done += step.interval_Mc
        st.update += 1
        more = not sched.done(st.mc_done, st.update)
        check = sched.checks_geometry(more)
        row = self._history_row(st, step)
        if check:
            centre = sched.centre_at_peak()
            if centre is None or not np.any(centre):
                centre = self._last_state[:3]
            row.update(geometry_check(case, self.cup, centre, st.update, st.warnings))
        else:
            row.update(NO_GEOMETRY_CHECK)
        st.history.append(row)

    def _simulate(self, st: RunState) -> list[CycleResult]:
        """The schedule's warm-up and measured cycles on the current geometry."""
        sched, case = self.schedule, self.case
        sim = Simulation(case, self.gait, self.head, self.cup,
                         accumulate_wear=sched.kernel_wear, table=sched.contact_table())
        run_cycle = (sim.run_cycle_quasistatic if case.run.mode == "quasistatic" else
                     sim.run_cycle_kkt if case.run.path == "kkt" else sim.run_cycle)
        measured = []
        for k in range(sched.warmup_cycles + sched.measured_cycles):
            sim.record_wear(k >= sched.warmup_cycles)
            res = run_cycle()
            for key in ("rhs_evaluations", "steps_accepted", "steps_rejected"):
                st.totals[key] += res.counters[key]
            st.totals["wall_time_s"] += res.wall_time_s
            st.totals["cycles_simulated"] += 1
            st.totals["simulated_time_s"] += self.gait.period_s
            if k >= sched.warmup_cycles:
                measured.append(res)
            self.progress.cycle_done()
        self._last_state = sim.y.copy()
        return measured

    def _history_row(self, st: RunState, step) -> dict:
        h, c, measured = self.head, self.cup, st.measured
        inc_head, inc_cup = step.inc_head_m, step.inc_cup_m
        row = {
            "update": st.update, "Mc": st.mc_done,
            "volumetric_wear_head_mm3": h.volume_m3 * M3_TO_MM3,
            "volumetric_wear_cup_mm3": c.volume_m3 * M3_TO_MM3,
            "volumetric_wear_total_mm3": (h.volume_m3 + c.volume_m3) * M3_TO_MM3,
            "linear_wear_head_um": h.linear_m * M_TO_UM,
            "linear_wear_cup_um": c.linear_m * M_TO_UM,
            "volumetric_rate_head_mm3_per_Mc":
                float(inc_head @ h.areas_m2) * CYCLES_PER_MC * M3_TO_MM3,
            "volumetric_rate_cup_mm3_per_Mc":
                float(inc_cup @ c.areas_m2) * CYCLES_PER_MC * M3_TO_MM3,
            "linear_rate_head_um_per_Mc": float(inc_head.max(initial=0)) * CYCLES_PER_MC
            * M_TO_UM,
            "linear_rate_cup_um_per_Mc": float(inc_cup.max(initial=0)) * CYCLES_PER_MC * M_TO_UM,
            "sliding_distance_mm_per_cycle":
                float(np.mean([m.stats["sliding_distance_m"] for m in measured])) * 1e3,
            "peak_contact_force_N": float(max(m.stats["peak_contact_force_N"] for m in measured)),
            **gravimetric_wear(self.case.material, h.volume_m3, c.volume_m3, "_mg"),
        }
        # one warning per kind, from the first update it appears in
        add_warnings(st.warnings, guard_warnings(measured, self.gait,
                                                 self.case.geometry.head_radius_m, st.update))
        row.update(self.schedule.history_fields())
        add_warnings(st.warnings, self.schedule.pending)
        return row

    # -- files ---------------------------------------------------------------------------

    def _status(self, st: RunState) -> dict:
        w = self.case.wear
        return {"update": st.update, "updates": self.schedule.n_updates,
                "mc_done": st.mc_done, "horizon_Mc": w.horizon_Mc if w.enabled else 0.0}

    def _checkpoint(self, st: RunState) -> None:
        """After every update: snapshot, checkpoint, status and the progress line."""
        if self.case.wear.enabled and st.mc_done > 0 and st.update % self._snapshot_stride == 0:
            for surf in (self.head, self.cup):
                self.dir.write_wear_field(surf, st.mc_done, update=st.update)
        st.schedule.update(self.schedule.state())
        self.dir.write_checkpoint(checkpoint_arrays(st, self.head, self.cup,
                                                    self.case.to_toml()))
        self.dir.set_state(STATE_RUNNING, **self._status(st))
        self.progress.update_done(st)

    def _start(self, resume: bool) -> RunState:
        """The state to start from (a new run writes its inputs, a resumed one is checked)."""
        st = RunState(warnings=gait_warnings(self.gait))
        if resume:
            ckpt = self.out / CHECKPOINT_FILE
            z = (read_checkpoint(ckpt, len(self.head.depth_m), len(self.cup.depth_m))
                 if ckpt.is_file() else None)
            check_resumable(self.out, self.case, z)
            if z is not None:
                st = self._restore(z)
                self.dir.clean_snapshots(after_update=st.update)
                log.info("%s: resuming after update %d", self.out, st.update)
            else:
                # killed before the first checkpoint: the inputs are saved, start from the top
                log.info("%s: no checkpoint yet; running the case from its first update",
                         self.out)
                self.dir.clean_snapshots()
        else:
            self.dir.write_text(CASE_FILE, self.case.to_toml())
            self.dir.save_gait(self.gait)
            if self.case.gait.file == GAIT_CSV_FILE:
                self.dir.write_gait_csv(self.gait)
        self.dir.set_state(STATE_RUNNING, **self._status(st))
        return st

    def _restore(self, z: dict) -> RunState:
        st = RunState(update=z["update"], mc_done=z["mc_done"], history=z["history"],
                      totals=z["totals"], first_rows=z["first_rows"], measured=z["measured"],
                      warnings=z["warnings"] or gait_warnings(self.gait),
                      schedule=z["schedule"])
        if st.update <= 0 or self.schedule.done(st.mc_done, st.update) or not st.measured:
            raise ResultsError(f"{self.out / CHECKPOINT_FILE}: the checkpoint is at update "
                               f"{st.update} ({st.mc_done:g} Mc); it does not belong to this "
                               "case: start again with --force")
        for surf, name in ((self.head, "head"), (self.cup, "cup")):
            surf.depth_m = z[f"{name}_depth_m"]
            surf.rim_depth_m = z[f"{name}_rim_depth_m"]
        self.schedule.restore(st.schedule, st.measured)
        return st

    def _finish(self, st: RunState) -> dict:
        from hipdyn import __version__

        case, last = self.case, st.measured
        tag = st.schedule.get("measured_update", st.update)
        rows = stack_rows(last, tag)
        if st.first_rows is not None and tag > 1:
            rows = np.vstack([st.first_rows, rows])
        frame = timeseries_frame(rows, case, self.gait)
        self.dir.write_parquet(TIMESERIES_FILE, frame)
        outcome = RunOutcome(case, self.gait, self.head, self.cup, st.history, st.totals,
                             last, frame[frame["update"] == tag], st.mc_done, st.update,
                             version=__version__)
        summary = build_summary(outcome, st.warnings)
        if case.wear.enabled:
            for surf in (self.head, self.cup):
                self.dir.write_wear_field(surf, st.mc_done, update=st.update)  # .pvd's last
                self.dir.write_wear_field(surf, st.mc_done)
            import pandas as pd

            self.dir.write_text(HISTORY_FILE, pd.DataFrame(st.history).to_csv(index=False))
        self.dir.write_json(SUMMARY_FILE, summary)
        self.dir.set_state(STATE_COMPLETE, update=st.update, updates=st.update,
                           mc_done=st.mc_done)
        self.dir.remove_checkpoint()
        self.progress.update_done(st, final=True)
        return summary


def run_case(case: Case, gait: GaitCycle, out_dir: str | Path, *, progress: bool | str = False,
             resume: bool = False, force: bool = False) -> dict:
    """Run ``case`` driven by ``gait`` into ``out_dir``; return the summary dict.

    ``force`` replaces a run already in ``out_dir``; ``resume`` continues the
    unfinished run there (see :class:`CaseRunner`).
    """
    return CaseRunner(case, gait, out_dir, progress=progress, force=force).run(resume=resume)
