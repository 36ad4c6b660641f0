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

import contextlib
import logging
import math
from pathlib import Path

import numpy as np

from hipdyn.checkpoint import (
    RunState,
    check_mesh_sizes,
    checkpoint_arrays,
    read_checkpoint,
    restore_state,
)
from hipdyn.errors import DislocationError, HipdynError, IntegrationError, ResultsError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.layout import TIMESERIES_COLUMNS
from hipdyn.metrics import (
    RunOutcome,
    build_summary,
    history_row,
    run_timeseries,
    stack_rows,
)
from hipdyn.params import Case
from hipdyn.progress import Progress
from hipdyn.resultdir import ResultDir
from hipdyn.results import (
    CHECKPOINT_FILE,
    STATE_COMPLETE,
    STATE_RUNNING,
    SUMMARY_FILE,
    TIMESERIES_FILE,
)
from hipdyn.run_inputs import (
    case_warnings,
    check_resumable,
    check_run_inputs,
    gait_warnings,
    low_load_warning,
    with_saved_gait,
)
from hipdyn.simulate import CycleResult, Simulation
from hipdyn.units import CYCLES_PER_MC
from hipdyn.wear.guards import NO_GEOMETRY_CHECK, add_warnings, geometry_check, guard_warnings
from hipdyn.wear.schedule import schedule_for
from hipdyn.wear.surface import WornSurface, surfaces_for

log = logging.getLogger("hipdyn")

#: the head-centre columns [µm] of a cycle's rows
_CENTRE_COLUMNS = [TIMESERIES_COLUMNS.index(f"head_centre_{a}_um") for a in "xyz"]

#: geometry updates one run may make (the adaptive ΔN of a 20-Mc run needs about 100)
MAX_UPDATES = 20_000
#: ParaView snapshots (vtk/*.vtp) per run at most: one per horizon/VTK_MAX_SNAPSHOTS of cycles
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
        self.schedule = s = schedule_for(self.case, gait, self.head, self.cup)
        self.progress = Progress(progress, self.out, self.case.wear, s.n_updates,
                                 s.warmup_cycles + s.measured_cycles)
        # the series' frames lie at least horizon / VTK_MAX_SNAPSHOTS apart in cycles (the
        # adaptive ΔN of a 20-Mc run takes 164 updates, a third of them in its first Mc:
        # a frame per update cost 10 s of its 143 s and 140 MB)
        w = self.case.wear
        self._frame_Mc = w.horizon_Mc / VTK_MAX_SNAPSHOTS if w.enabled else 0.0
        self._frame = -1
        self._last_state = np.zeros(6)
        #: the last update's step (its per-cycle increments: the rates a projection extends)
        self.last_step = None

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
        started = False
        try:
            st = self._start(resume)
            started = True
            self.progress.open(st.update)
            while not self.schedule.done(st.mc_done, st.update):
                self._update(st)
                if not self.schedule.done(st.mc_done, st.update):
                    self._checkpoint(st)
            if not st.measured:
                raise ResultsError(f"{self.out}: the checkpoint says the run already finished; "
                                   "nothing to resume")
            return self._finish(st)
        except Exception as exc:
            if resume and not started:
                # a resume refused by its checks (a complete run, an edited case.toml, another
                # mesh) leaves the run's status as it was: a complete run stays complete
                raise
            hint = low_load_warning(self.gait) if isinstance(exc, DislocationError) else None
            if hint:
                # a load too small to hold the head (forces in %BW read as newtons): say so
                # in the one line the user sees, not only what the dynamics did
                exc.args = (f"{str(exc).rstrip('.')}; {hint}", *exc.args[1:])
            self.dir.mark_failed(failure_reason(exc), t_s=getattr(exc, "t", None),
                                 **self._status(st))
            raise
        except BaseException as exc:
            # Ctrl-C (KeyboardInterrupt): not a failure. The state stays "running" (the lock
            # goes with the process), so view and compare say "interrupted: resume it",
            # which is what works; "failed" told the user to fix the input. (A SIGTERM or a
            # kill never reaches here: its status stays "running" from the last update.)
            with contextlib.suppress(Exception):
                self.dir.set_state(STATE_RUNNING, interrupted=failure_reason(exc),
                                   **self._status(st))
            raise
        finally:
            self.progress.close()
            self.dir.release()

    # -- one update --------------------------------------------------------------------

    def _update(self, st: RunState) -> None:
        sched, case = self.schedule, self.case
        measured = None
        if sched.needs_dynamics(st.mc_done):
            try:
                measured = self._simulate(st)
            except IntegrationError as exc:
                # a re-run on worn surfaces that fails numerically is one more broken guard:
                # a schedule holding trusted kinematics goes on with them, and says so.  A
                # dislocation is a result, not a failure: it ends the run.
                if isinstance(exc, DislocationError) or not sched.discard_rerun(str(exc),
                                                                                st.mc_done):
                    raise
        step = sched.step(measured, st.mc_done)
        self.last_step = step
        if case.wear.enabled and not (step.interval_Mc > 0 and st.update < MAX_UPDATES):
            # a schedule that stops advancing would loop for ever with no output
            raise IntegrationError(
                f"the wear schedule stalled at {st.mc_done:.6g} of {case.wear.horizon_Mc:g} "
                f"Mc after {st.update} updates (next interval {step.interval_Mc:.3g} Mc); "
                "raise wear.update_interval_Mc or shorten wear.horizon_Mc")
        if measured is not None and sched.measured is measured:
            # the cycles the wear came from (a schedule may discard a blown-up re-run)
            st.measured, st.schedule["measured_update"] = measured, st.update + 1
        if st.first_rows is None:
            st.first_rows = stack_rows(st.measured, st.update + 1)
        if case.wear.enabled:
            self.head.add_depth(step.inc_head_m * step.interval_Mc * CYCLES_PER_MC,
                                step.rim_share[0], step.severe_share[0])
            self.cup.add_depth(step.inc_cup_m * step.interval_Mc * CYCLES_PER_MC,
                               step.rim_share[1], step.severe_share[1])
            if step.creep_cup_m is not None:
                self.cup.add_creep(step.creep_cup_m)
            for surf, moments in zip((self.head, self.cup), step.stripe_moments, strict=True):
                if moments is not None:
                    surf.add_stripe(moments * step.interval_Mc * CYCLES_PER_MC)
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
        table = sched.contact_table()
        start = None
        if table is not None and case.microseparation.enabled and st.measured:
            # With microseparation the head rides the rim edge when the cycle begins (the
            # relocation at heel strike is still to come), off the path along which the
            # table is calibrated: started on the load line at the table's reach, every
            # worn re-run of the founding 0.5-mm case was thrown 108 µm out within 0.5 ms
            # and failed.  It starts where the last trusted cycle had it at that phase.
            centre = st.measured[-1].rows[-1, _CENTRE_COLUMNS]
            start = centre * 1e-6
        sim = Simulation(case, self.gait, self.head, self.cup,
                         accumulate_wear=sched.kernel_wear, table=table, start_m=start)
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
        row = history_row(self.case.material, self.head, self.cup, step, st)
        # one warning per kind; reused cycles were checked in the update that simulated them
        if st.schedule.get("measured_update", st.update) == st.update:
            add_warnings(st.warnings, guard_warnings(
                st.measured, self.gait, self.case.geometry.head_radius_m, st.update))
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
        frame = self._frame_of(st.mc_done)
        if self.case.wear.enabled and st.mc_done > 0 and frame != self._frame:
            self._frame = frame
            for surf in (self.head, self.cup):
                self.dir.write_wear_field(surf, st.mc_done, update=st.update)
        st.schedule.update(self.schedule.state())
        self.dir.write_checkpoint(checkpoint_arrays(st, self.head, self.cup,
                                                    self.case.to_toml()))
        self.dir.set_state(STATE_RUNNING, **self._status(st))
        self.progress.update_done(st)

    def _frame_of(self, mc_done: float) -> int:
        """The series frame an update ending at ``mc_done`` falls in (one file per frame:
        the first update of each; the horizon, a whole frame, always starts one)."""
        return math.floor(mc_done / self._frame_Mc + 1e-9) if self._frame_Mc > 0 else 0

    def _start(self, resume: bool) -> RunState:
        """The state to start from (a new run writes its inputs, a resumed one is checked)."""
        st = RunState(warnings=gait_warnings(self.gait) + case_warnings(self.case))
        if resume:
            ckpt = self.out / CHECKPOINT_FILE
            # the case first: an edited cup geometry changes the mesh too, and is the reason
            z = read_checkpoint(ckpt, None, None) if ckpt.is_file() else None
            check_resumable(self.out, self.case, z, self.dir.manifest)
            if z is not None:
                check_mesh_sizes(ckpt, z, len(self.head.depth_m), len(self.cup.depth_m))
            # killed before the first checkpoint: the inputs are saved, start from the top
            st = self._restore(z) if z is not None else st
            self._frame = self._frame_of(st.mc_done) if st.mc_done > 0 else -1
            self.dir.clean_snapshots(after_update=st.update)
            log.info("%s: resuming after update %d", self.out, st.update)
        else:
            self.dir.write_inputs(self.case, self.gait)
        self.dir.set_state(STATE_RUNNING, **self._status(st))
        return st

    def _restore(self, z: dict) -> RunState:
        st = restore_state(z, self.head, self.cup,
                           gait_warnings(self.gait) + case_warnings(self.case))
        if st.update <= 0 or self.schedule.done(st.mc_done, st.update) or not st.measured:
            raise ResultsError(f"{self.out / CHECKPOINT_FILE}: the checkpoint is at update "
                               f"{st.update} ({st.mc_done:g} Mc); it does not belong to this "
                               "case: start again with --force")
        self.schedule.restore(st.schedule, st.measured)
        return st

    def _finish(self, st: RunState) -> dict:
        from hipdyn import __version__

        # the first update's measured cycles and the last simulated ones (tagged with the
        # update they were simulated in: a solved schedule may have reused them since)
        tag = st.schedule.get("measured_update", st.update)
        frame = run_timeseries(st.first_rows, st.measured, tag, self.case, self.gait)
        self.dir.write_parquet(TIMESERIES_FILE, frame)
        outcome = RunOutcome(self.case, self.gait, self.head, self.cup, st.history, st.totals,
                             st.measured, frame[frame["update"] == tag], st.mc_done, st.update,
                             version=__version__)
        summary = build_summary(outcome, st.warnings)
        if self.case.wear.enabled:
            self.dir.write_wear_results((self.head, self.cup), st.mc_done, st.update,
                                        st.history)
        self.dir.write_json(SUMMARY_FILE, summary)
        self.dir.set_state(STATE_COMPLETE, update=st.update, updates=st.update,
                           mc_done=st.mc_done)
        self.dir.remove_checkpoint()
        self.progress.update_done(st, final=True)
        return summary


def failure_reason(exc: BaseException) -> str:
    """What status.json says of a run that stopped on ``exc``."""
    if isinstance(exc, HipdynError):
        return str(exc)
    if isinstance(exc, Exception):
        return f"internal error: {type(exc).__name__}: {exc}"
    return f"interrupted: {type(exc).__name__}"


def run_case(case: Case, gait: GaitCycle, out_dir: str | Path, *, progress: bool | str = False,
             resume: bool = False, force: bool = False) -> dict:
    """Run ``case`` driven by ``gait`` into ``out_dir``; return the summary dict.

    ``force`` replaces a run already in ``out_dir``; ``resume`` continues the
    unfinished run there (see :class:`CaseRunner`).
    """
    return CaseRunner(case, gait, out_dir, progress=progress, force=force).run(resume=resume)
