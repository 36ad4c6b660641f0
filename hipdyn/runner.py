"""Run a case end to end: wear schedule, checkpoints, result directory.

The schedule (docs/model.md, docs/worn_contact.md): for each geometry update, a fresh simulation on
the current worn surfaces runs ``wear.warmup_cycles`` cycles (settling, no wear
recorded) and ``run.cycles`` measured cycles with Archard accumulation; their
mean per-cycle depth, times the update interval ΔN, is added to both surfaces;
repeat until ``wear.horizon_Mc``.  After every update the run checkpoints into
its directory, so ``resume`` continues a killed run and ends with exactly the
numbers an uninterrupted run gives (each update starts from the same initial
state, so nothing but the depths and the history must be carried over).
"""

from __future__ import annotations

import logging
import math
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hipdyn.couples import COUPLES, gravimetric_wear, liner_warnings
from hipdyn.errors import CaseError, GaitError, HipdynError, ResultsError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.impingement import impingement_summary
from hipdyn.layout import TIMESERIES_COLUMNS
from hipdyn.lubrication import add_film_columns, lubrication_summary
from hipdyn.mesh import cup_axis
from hipdyn.microseparation import edge_loading_summary
from hipdyn.params import Case, case_from_dict
from hipdyn.results import (
    STATE_COMPLETE,
    STATE_FAILED,
    STATE_RUNNING,
    DirectoryLock,
    check_out_path,
    clean_vtk_folder,
    load_saved_gait,
    prepare_run_directory,
    read_checkpoint,
    read_state,
    remove_stale_temporaries,
    save_gait,
    set_state,
    write_checkpoint,
    write_gait_csv,
    write_json_atomic,
    write_parquet_atomic,
    write_text_atomic,
    write_wear_field,
)
from hipdyn.simulate import CycleResult, Simulation
from hipdyn.tribology import tribology_summary
from hipdyn.units import CYCLES_PER_MC, M3_TO_MM3, M_TO_UM
from hipdyn.vibration import vibration_summary
from hipdyn.wear.archard import PRESSURE_MODES
from hipdyn.wear.laws import transition_warnings
from hipdyn.wear.surface import WornSurface, surfaces_for

log = logging.getLogger("hipdyn")

#: gait samples of the neck–rim impingement check (0.5 % of the cycle apart)
IMPINGEMENT_SAMPLES = 200
#: averaging window of the contact-track length [s]
TRACK_SMOOTHING_S = 10e-3
#: gait cycle durations accepted by a run [s]: walking is ~1 s, simulators run 0.5–2 s
PERIOD_RANGE_S = (0.1, 60.0)
#: time-series rows a run may hold in memory (first and last update's measured cycles)
MAX_TIMESERIES_ROWS = 2_000_000
#: gait cycles one run may simulate in all (updates × (warm-up + measured cycles))
MAX_TOTAL_CYCLES = 100_000
#: ParaView snapshots (vtk/*.vtp) per run at most: long runs keep every k-th update
VTK_MAX_SNAPSHOTS = 100
#: saved copy of a gait that came from files or from Python (case.toml's gait.file then)
GAIT_CSV = "gait.csv"

__all__ = ["CaseRunner", "RunState", "case_warnings", "check_run_inputs", "gait_warnings",
           "load_saved_gait", "run_case", "save_gait", "surfaces_for"]


@dataclass
class RunState:
    """What a wear run carries from one geometry update to the next."""

    update: int = 0
    mc_done: float = 0.0
    history: list = field(default_factory=list)
    first_rows: np.ndarray | None = None
    #: solved pressure: the last simulated measured cycle's rows (its kinematics calibrate the
    #: force table of the next dynamics run, also after a resume)
    last_rows: np.ndarray | None = None
    totals: dict = field(default_factory=lambda: {
        "rhs_evaluations": 0, "steps_accepted": 0, "steps_rejected": 0, "wall_time_s": 0.0,
        "cycles_simulated": 0, "simulated_time_s": 0.0})


def case_warnings(case: Case) -> list[str]:
    """Modelling caveats that belong in the output."""
    out = []
    if case.run.mode == "quasistatic" and case.friction.law != "none":
        out.append(f"run.mode = 'quasistatic': friction is ignored (equilibrium has no sliding "
                   f"dynamics), so friction.law = '{case.friction.law}' has no effect; use "
                   "run.mode = 'dynamic' for friction")
    couple = COUPLES.get(case.material.couple)
    if couple is not None and not couple.hertz_adequate and case.contact.model == "hertz":
        out.append(f"couple '{case.material.couple}': Hertz theory overestimates the contact "
                   "pressure and underestimates the patch for a soft polyethylene liner; treat "
                   "pressures as indicative (volumetric wear from Archard depends on k·F·s and "
                   "is less affected); contact.model = \"elastic-foundation\" is the better law")
    return out


def gait_warnings(gait: GaitCycle) -> list[str]:
    """Caveats about a legal but physically odd gait (for the summary)."""
    out = []
    if float(np.abs(gait.force_N).max()) < 1.0:
        out.append(f"gait '{gait.name}': the hip load is zero throughout (below 1 N), so the "
                   "head never presses on the cup and no wear can result; check the force "
                   "columns of the gait input")
    return out


def check_run_inputs(case: Case, gait: GaitCycle) -> None:
    """Refuse a case/gait pair that would take absurd time or memory (one line each).

    Raises
    ------
    GaitError
        Gait period outside :data:`PERIOD_RANGE_S`.
    CaseError
        Too many time-series rows or cycles in all.
    """
    lo, hi = PERIOD_RANGE_S
    if not lo <= gait.period_s <= hi:
        raise GaitError(f"gait '{gait.name}': a cycle of {gait.period_s:g} s; gait cycles last "
                        f"{lo:g}–{hi:g} s (walking ~1 s): check the unit of the time column "
                        "(ms read as s?) or the period given")
    per_cycle = gait.period_s / case.integrator.output_interval_s
    rows = per_cycle * case.run.cycles * 2
    if rows > MAX_TIMESERIES_ROWS:
        raise CaseError(f"integrator.output_interval_s = {case.integrator.output_interval_s:g} s "
                        f"with run.cycles = {case.run.cycles}: {rows:.3g} time-series rows "
                        f"(limit {MAX_TIMESERIES_ROWS:,}); raise output_interval_s or lower "
                        "run.cycles")
    w = case.wear
    updates = max(1, math.ceil(w.horizon_Mc / w.update_interval_Mc - 1e-9)) if w.enabled else 1
    total = updates * (case.run.cycles + (w.warmup_cycles if w.enabled else 0))
    if total > MAX_TOTAL_CYCLES:
        raise CaseError(f"{updates} geometry updates × {case.run.cycles + w.warmup_cycles} "
                        f"cycles = {total:,} simulated cycles (limit {MAX_TOTAL_CYCLES:,}); raise "
                        "wear.update_interval_Mc or lower run.cycles / wear.warmup_cycles")


def _gait_reproducible(case: Case, gait: GaitCycle) -> bool:
    """True when case.gait alone loads exactly ``gait`` (no copy needed in case.toml)."""
    from hipdyn.gait import BUILTIN

    if case.gait.file:
        return True  # read from that file by the caller
    if case.gait.name not in BUILTIN:
        return False
    ref = BUILTIN[case.gait.name](case.gait.period_s)
    return (ref.period_s == gait.period_s and ref.body_mass_kg == gait.body_mass_kg
            and ref.grid_points == gait.grid_points and ref.force_frame == gait.force_frame
            and all(np.array_equal(getattr(ref, k), getattr(gait, k))
                    for k in ("time_s", "angles_rad", "force_N")))


def _first_difference(a: Case, b: Case) -> str:
    da, db = a.to_dict(), b.to_dict()
    for section, values in da.items():
        for key, value in values.items():
            if db[section].get(key) != value:
                return f"{section}.{key} = {value!r} against {db[section].get(key)!r}"
    return "no difference"


class CaseRunner:
    """Runs one case into one result directory.

    Parameters
    ----------
    case : Case
    gait : GaitCycle
    out_dir : path
    progress : bool or {"bar", "lines"}
        ``"bar"`` (or True): a progress bar on stderr; ``"lines"``: one line
        per geometry update on stderr (for logs, where a bar is noise).
    force : bool
        Replace a run already in ``out_dir`` (hipdyn's own files are deleted first).
    surfaces : (WornSurface, WornSurface), optional
        Head and cup to wear (e.g. an activity protocol's shared surfaces); by
        default the case's unworn ones.
    """

    def __init__(self, case: Case, gait: GaitCycle, out_dir: str | Path,
                 progress: bool | str = False, force: bool = False,
                 surfaces: tuple[WornSurface, WornSurface] | None = None):
        check_run_inputs(case, gait)
        if not _gait_reproducible(case, gait):
            # case.toml must rerun this exact cycle: point it at the copy saved in DIR
            case = case.replace(gait={"name": gait.name or "gait", "file": GAIT_CSV,
                                      "period_s": gait.period_s, "angles": "", "forces": "",
                                      "side": "", "window": "", "grf": "", "grf_column": "",
                                      "stride": 0})
        self.case, self.gait = case, gait
        self.out = check_out_path(out_dir)
        self.progress = "bar" if progress is True else (progress or None)
        self.force = force
        self._start_time = time.perf_counter()
        self.head, self.cup = surfaces if surfaces is not None else surfaces_for(case)
        w = case.wear
        self.n_updates = max(1, math.ceil(w.horizon_Mc / w.update_interval_Mc - 1e-9))
        #: ΔN chosen per update (solved pressure): the count of updates is not known ahead
        self._adaptive = w.enabled and case.wear_pressure == "solved" and w.adaptive_interval
        self.quasistatic = case.run.mode == "quasistatic"
        self.warnings: list[str] = gait_warnings(gait)
        self._last_state = np.zeros(6)
        #: the solved-pressure wear schedule (built on the first update that needs it)
        self._solved = None
        # equilibrium has no transient to settle: no warm-up cycles in quasi-static mode
        self.warmup = w.warmup_cycles if (w.enabled and not self.quasistatic) else 0
        self.cycles_per_update = self.warmup + case.run.cycles

    # -- checkpoint --------------------------------------------------------------------

    def _checkpoint(self, st: RunState) -> None:
        stride = math.ceil(self.n_updates / VTK_MAX_SNAPSHOTS)
        if self.case.wear.enabled and st.mc_done > 0 and st.update % stride == 0:
            for surf in (self.head, self.cup):
                write_wear_field(self.out, surf, st.mc_done, update=st.update)
        write_checkpoint(self.out, st, self.head.depth_m, self.cup.depth_m, self.case.to_toml(),
                         self.head.rim_depth_m, self.cup.rim_depth_m)
        self._set_running(st)
        self._report(st)

    def _restore(self) -> RunState:
        path = self.out / "checkpoint.npz"
        z = read_checkpoint(path, len(self.head.depth_m), len(self.cup.depth_m))
        st = RunState(update=z["update"], mc_done=z["mc_done"], history=z["history"],
                      totals=z["totals"], first_rows=z["first_rows"],
                      last_rows=z.get("last_rows"))
        w = self.case.wear
        done = (st.mc_done >= w.horizon_Mc - 1e-9 if self._adaptive
                else st.update >= self.n_updates)
        if st.update <= 0 or done:
            raise ResultsError(f"{path}: the checkpoint is at update {st.update} of "
                               f"{self.n_updates}; it does not belong to this case")
        self.head.depth_m = z["head_depth_m"]
        self.cup.depth_m = z["cup_depth_m"]
        self.head.rim_depth_m = z["head_rim_depth_m"]
        self.cup.rim_depth_m = z["cup_rim_depth_m"]
        return st

    def _set_running(self, st: RunState) -> None:
        w = self.case.wear
        set_state(self.out, STATE_RUNNING, update=st.update,
                  updates=(None if self._adaptive else self.n_updates) if w.enabled else 1,
                  mc_done=st.mc_done,
                  horizon_Mc=w.horizon_Mc if w.enabled else 0.0)

    def _report(self, st: RunState, final: bool = False) -> None:
        """One progress line per geometry update on stderr (``progress="lines"``)."""
        if self.progress != "lines":
            return
        elapsed = time.perf_counter() - self._start_time
        w = self.case.wear
        if not w.enabled:
            line = f"dynamics done: {st.totals['cycles_simulated']} cycle(s)"
        else:
            row = st.history[-1] if st.history else {}
            of = "" if self._adaptive else f"/{self.n_updates}"
            line = (f"update {st.update}{of}: {st.mc_done:.4g} of "
                    f"{w.horizon_Mc:.4g} Mc, linear wear rate cup "
                    f"{row.get('linear_rate_cup_um_per_Mc', math.nan):.4g} / head "
                    f"{row.get('linear_rate_head_um_per_Mc', math.nan):.4g} µm/Mc")
        print(f"hipdyn: {self.out}: {line}, {elapsed:.1f} s elapsed"
              + (" (complete)" if final else ""), file=sys.stderr, flush=True)

    # -- one update --------------------------------------------------------------------

    def _cycle(self, sim: Simulation) -> CycleResult:
        if self.quasistatic:
            return sim.run_cycle_quasistatic()
        if self.case.run.path == "kkt":
            return sim.run_cycle_kkt()
        return sim.run_cycle()

    def _update(self, st: RunState, bar) -> tuple[list[CycleResult], np.ndarray, np.ndarray]:
        case = self.case
        solved = case.wear.enabled and case.wear_pressure == "solved"
        if solved and self._solved is None:
            from hipdyn.wear.running_in import SolvedWearRun

            self._solved = SolvedWearRun(case, self.gait, self.head, self.cup, st.history)
            if st.last_rows is not None:
                self._solved.restore_kinematics(st.last_rows)
        if solved and not self._solved.needs_dynamics(st.mc_done):
            # kinematics of the last simulated cycle, pressure on the current geometry
            inc_head, inc_cup = self._solved.increments(st.mc_done)
            return self._solved.measured, inc_head, inc_cup
        table = self._solved.contact_table() if solved else None
        sim = Simulation(case, self.gait, self.head, self.cup,
                         accumulate_wear=case.wear.enabled and not solved,
                         pressure_mode=PRESSURE_MODES.get(case.wear_pressure, 0), table=table)
        measured = []
        dh_head = np.zeros(len(self.head.depth_m))
        dh_cup = np.zeros(len(self.cup.depth_m))
        warm = self.warmup
        for k in range(warm + case.run.cycles):
            sim.record_wear(k >= warm)
            res = self._cycle(sim)
            for key in ("rhs_evaluations", "steps_accepted", "steps_rejected"):
                st.totals[key] += res.counters[key]
            st.totals["wall_time_s"] += res.wall_time_s
            st.totals["cycles_simulated"] += 1
            st.totals["simulated_time_s"] += self.gait.period_s
            if k >= warm:
                measured.append(res)
                if res.head_dh_m is not None:
                    dh_head += res.head_dh_m
                    dh_cup += res.cup_dh_m
            if bar is not None:
                bar.update(1)
        n = len(measured)
        self._last_state = sim.y.copy()
        if solved:
            self._solved.set_measured(measured, st.mc_done)
            st.last_rows = measured[-1].rows
            inc_head, inc_cup = self._solved.increments(st.mc_done)
            return measured, inc_head, inc_cup
        return measured, dh_head / n, dh_cup / n

    def _coal_check(self, update: int = 0, check: bool = True) -> dict:
        """coal on the worn cup mesh against the analytic worn-cup depth.

        An independent check of the geometry the contact uses.  Unworn, coal's
        deepest overlap of the head sphere with the cup mesh equals the point-wise
        depth ``|e| − c − h_cup(n)`` within the mesh's chord sag (reported
        alongside).  Worn, any excess beyond that and the sag is the cup's rim
        overlapping the head: a dimple narrower than the head (the enlarged-
        clearance reading of the worn gap produces it; the solved gap should not).
        The head centre is the last dynamic state, or with ``wear.pressure =
        "solved"`` the one the solver found under the peak load on the geometry
        just updated.  An excess above 0.5 µm is a summary warning.  ``check``
        False skips coal (~0.4 s: BVH rebuild and an all-triangle query) and
        fills NaN: the solved schedule checks where the dynamics is re-run and
        at the last update.
        """
        from hipdyn.contact.lookup import depth_lookup
        from hipdyn.contact.proximity import CupProximity
        from hipdyn.wear.running_in import add_warnings, rim_overlap_warning

        if not check:
            return {"coal_max_overlap_um": np.nan, "analytic_cup_penetration_um": np.nan,
                    "cup_mesh_sag_um": np.nan, "rim_overlap_um": np.nan}
        solved = self._solved
        e = solved.centre_at_peak() if solved is not None else self._last_state[:3]
        if not np.any(e):
            e = self._last_state[:3]
        n = e / np.linalg.norm(e)
        h_cup = depth_lookup(self.cup.derived()["grid"], *n)
        analytic = np.linalg.norm(e) - self.case.geometry.radial_clearance_m - h_cup
        prox = CupProximity(self.cup, self.case.geometry.head_radius_m)
        depth, _ = prox.penetration(e)
        sag = prox.max_sag()
        rim = max(depth - max(analytic, 0.0) - sag, 0.0)
        add_warnings(self.warnings, rim_overlap_warning(rim, update))
        return {"coal_max_overlap_um": depth * M_TO_UM,
                "analytic_cup_penetration_um": analytic * M_TO_UM,
                "cup_mesh_sag_um": sag * M_TO_UM,
                "rim_overlap_um": rim * M_TO_UM}

    # -- the run -----------------------------------------------------------------------

    def run(self, resume: bool = False) -> dict:
        """Run (or resume) the case; write every result file; return the summary.

        Raises
        ------
        ResultsError
            ``out_dir`` holds a run (and not ``force``), another process writes
            it, or (``resume``) the directory cannot be resumed with this case.
        """
        self._lock = self._open(resume)
        try:
            st = self._start(resume)
        except BaseException:
            self._lock.release()
            raise
        bar = self._bar(st)
        w = self.case.wear
        try:
            last: list[CycleResult] = []
            solved = w.enabled and self.case.wear_pressure == "solved"
            # the wear schedule: fixed ΔN = wear.update_interval_Mc, or with the solved
            # pressure ΔN from the stability bound and the rate (hipdyn.wear.schedule)
            while (st.mc_done < w.horizon_Mc - 1e-9) if w.enabled else (st.update < 1):
                u = st.update
                measured, inc_head, inc_cup = self._update(st, bar)
                if st.first_rows is None:
                    st.first_rows = _stack_rows(measured, u)
                last = measured
                if solved:
                    d_mc = self._solved.plan.interval_Mc
                else:
                    d_mc = min(w.update_interval_Mc, w.horizon_Mc - st.mc_done) if w.enabled \
                        else 0
                if w.enabled:
                    share = self._solved.rim_share if solved else (None, None)
                    self.head.add_depth(inc_head * d_mc * CYCLES_PER_MC, share[0])
                    self.cup.add_depth(inc_cup * d_mc * CYCLES_PER_MC, share[1])
                st.mc_done += d_mc
                st.update = u + 1
                more = w.enabled and st.mc_done < w.horizon_Mc - 1e-9
                check = not solved or self._solved.refreshed or not more
                st.history.append({**self._history_row(st, measured, inc_head, inc_cup),
                                   **self._coal_check(st.update, check)})
                # solved: checkpoint only where the next update re-runs the dynamics, so
                # a resumed run repeats exactly what an uninterrupted one does
                if more and (not solved or self._solved.needs_dynamics(st.mc_done)):
                    self._checkpoint(st)
            if not last:
                raise ResultsError(f"{self.out}: the checkpoint says the run already finished; "
                                   "nothing to resume")
            summary = self._finish(st, last)
        except HipdynError as exc:
            self._mark_failed(st, str(exc), t_s=getattr(exc, "t", None))
            raise
        except Exception as exc:
            self._mark_failed(st, f"internal error: {type(exc).__name__}: {exc}")
            raise
        except BaseException as exc:
            self._mark_failed(st, f"interrupted: {type(exc).__name__}")
            raise
        finally:
            if bar is not None:
                bar.close()
            self._lock.release()
        return summary

    def _mark_failed(self, st: RunState, error: str, **info) -> None:
        # a failure to record the failure (disk full) must not hide the failure itself
        try:
            set_state(self.out, STATE_FAILED, error=error, update=st.update,
                      updates=self.n_updates, mc_done=st.mc_done, **info)
        except HipdynError as exc:
            log.warning("%s: could not record the failure (%s)", self.out, exc)

    def _open(self, resume: bool) -> DirectoryLock:
        """Lock the directory (and for a new run refuse or clear an old one)."""
        if not resume:
            return prepare_run_directory(self.out, force=self.force)
        if not self.out.is_dir():
            raise ResultsError(f"{self.out}: no such result directory to resume")
        lock = DirectoryLock(self.out).acquire()
        try:
            remove_stale_temporaries(self.out)
            self._check_resumable()
        except BaseException:
            lock.release()
            raise
        return lock

    def _start(self, resume: bool) -> RunState:
        """The state to start from; write the inputs of a new run."""
        if resume and (self.out / "checkpoint.npz").is_file():
            st = self._restore()
            self._set_running(st)
            log.info("%s: resuming after update %d of %d", self.out, st.update, self.n_updates)
            return st
        if resume:
            # killed before the first checkpoint: the inputs are saved, start from the top
            log.info("%s: no checkpoint yet; running the case from its first update", self.out)
            clean_vtk_folder(self.out)
        st = RunState()
        self._set_running(st)
        if not resume:
            write_text_atomic(self.out / "case.toml", self.case.to_toml())
            save_gait(self.gait, self.out / "gait.npz")
            if self.case.gait.file == GAIT_CSV:
                write_gait_csv(self.gait, self.out / GAIT_CSV)
        return st

    def _check_resumable(self) -> None:
        """The directory's run is unfinished and DIR/case.toml, the checkpoint and this
        case all agree."""
        state = read_state(self.out).get("state")
        if state == STATE_COMPLETE:
            raise ResultsError(f"{self.out}: this run is complete; nothing to resume")
        case_file = self.out / "case.toml"
        if not case_file.is_file() or not (self.out / "gait.npz").is_file():
            raise ResultsError(f"{self.out}: no case.toml and gait.npz; this is not a hipdyn "
                               "result directory that can be resumed")
        from hipdyn.params import load_case

        stored = load_case(case_file)
        if stored != self.case:
            raise ResultsError(f"{self.out}: the case given differs from DIR/case.toml "
                               f"({_first_difference(self.case, stored)}); resume with "
                               "'hipdyn run --resume DIR' alone, which reads DIR/case.toml")
        ckpt = self.out / "checkpoint.npz"
        if not ckpt.is_file():
            return
        text = read_checkpoint(ckpt, len(self.head.depth_m), len(self.cup.depth_m))["case_toml"]
        if not text:
            log.warning("%s: checkpoint of an older hipdyn without its case; trusting "
                        "case.toml", ckpt)
            return
        try:
            started = case_from_dict(tomllib.loads(text), f"{ckpt} (case)")
        except (tomllib.TOMLDecodeError, CaseError) as exc:
            raise ResultsError(f"{ckpt}: the case stored in the checkpoint is damaged "
                               f"({exc}); start again with --force") from None
        if started != stored:
            raise ResultsError(f"{case_file} was changed after the run started "
                               f"({_first_difference(stored, started)} in the checkpoint); "
                               "restore it to resume, or start a new run with --force")

    def _bar(self, st: RunState):
        if self.progress != "bar":
            return None
        from tqdm import tqdm

        # an adaptive schedule does not know its number of updates in advance
        total = None if self._adaptive else \
            self.cycles_per_update * (self.n_updates if self.case.wear.enabled else 1)
        return tqdm(total=total, initial=st.update * self.cycles_per_update, unit="cycle",
                    desc="hipdyn", leave=True, dynamic_ncols=True)

    def _history_row(self, st: RunState, measured, inc_head, inc_cup) -> dict:
        h, c = self.head, self.cup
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
        from hipdyn.wear.running_in import add_warnings, guard_warnings

        # one warning per kind, from the first update it appears in
        add_warnings(self.warnings, guard_warnings(measured, self.gait,
                                                   self.case.geometry.head_radius_m, st.update))
        if self._solved is not None:
            row.update(self._solved.history_fields(measured))
            add_warnings(self.warnings, self._solved.pending)
        return row

    def _finish(self, st: RunState, last: list[CycleResult]) -> dict:
        import pandas as pd

        case, out = self.case, self.out
        rows = _stack_rows(last, st.update - 1)
        if st.first_rows is not None and st.update > 1:
            rows = np.vstack([st.first_rows, rows])
        frame = pd.DataFrame(rows[:, 2:], columns=list(TIMESERIES_COLUMNS))
        frame.insert(0, "cycle", rows[:, 1].astype(np.int64))
        frame.insert(0, "update", rows[:, 0].astype(np.int64))
        frame = add_film_columns(frame, case, self.gait)
        write_parquet_atomic(out / "timeseries.parquet", frame)
        stats = [m.stats for m in last]
        peak_f = max(s["peak_contact_force_N"] for s in stats)
        summary = {
            "hipdyn_version": _version(),
            "mode": case.run.mode,
            "path": case.run.path,
            "gait": self.gait.name,
            "friction_law": case.friction.law,
            "couple": case.material.couple,
            **{k: st.totals[k] for k in ("rhs_evaluations", "steps_accepted", "steps_rejected")},
            "wall_time_s": st.totals["wall_time_s"],
            "simulated_time_s": st.totals["simulated_time_s"],
            "cycles_simulated": st.totals["cycles_simulated"],
            "peak_contact_force_N": peak_f,
            "peak_contact_pressure_MPa": max(s["peak_contact_pressure_Pa"] for s in stats) * 1e-6,
            "max_penetration_um": max(s["max_penetration_m"] for s in stats) * M_TO_UM,
            "sliding_distance_mm_per_cycle":
                float(np.mean([s["sliding_distance_m"] for s in stats])) * 1e3,
            "peak_friction_force_N": max(s["peak_friction_force_N"] for s in stats),
            "max_slip_speed_mm_s": max(s["max_slip_speed_m_per_s"] for s in stats) * 1e3,
            "contact_events_last_cycle": stats[-1]["contact_events"],
            "peak_load_N": self.gait.peak_force_N(),
        }
        if case.wear.enabled and case.wear_pressure == "solved":
            # the pressure solved on the worn gap (largest over the updates), not the
            # Hertz patch of the force that the kernel's per-cycle statistic gives
            solved_p = [r.get("solved_peak_pressure_MPa", math.nan) for r in st.history]
            if solved_p and not all(math.isnan(p) for p in solved_p):
                summary["peak_contact_pressure_MPa"] = float(np.nanmax(solved_p))
        summary.update(edge_loading_summary(stats, st.history if case.wear.enabled else []))
        last_frame = frame[frame["update"] == st.update - 1]
        summary.update(_track_metrics(last_frame, case))
        # edge loading: the head centre on the rim edge, or the sphere's patch over the rim
        summary["edge_loading_time_fraction"] = (summary["rim_contact_time_fraction"]
                                                 + summary.pop("patch_over_rim_fraction", 0.0))
        summary.update(lubrication_summary(last_frame, case, self.gait))
        summary.update(vibration_summary(last_frame))
        impingement, impingement_warnings = impingement_summary(
            self.gait, case, samples=IMPINGEMENT_SAMPLES)
        summary.update(impingement)
        self.warnings.extend(impingement_warnings)
        if summary.get("rim_margin_min_deg", 1.0) < 0:
            self.warnings.append(
                f"edge loading: the contact patch crosses the cup rim by "
                f"{-summary['rim_margin_min_deg']:.1f}° (cup inclination "
                f"{case.geometry.cup_inclination_deg}°) for "
                f"{summary['edge_loading_time_fraction']:.0%} of the cycle: the contact "
                "passes from the bearing sphere to the rim edge there")
        if case.wear.enabled:
            mc = st.mc_done
            h, c = self.head, self.cup
            summary.update({
                "mc_predicted": mc,
                "update_interval_Mc": case.wear.update_interval_Mc,
                "geometry_updates": st.update,
                "linear_wear_cup_um_per_Mc": c.linear_m * M_TO_UM / mc,
                "linear_wear_head_um_per_Mc": h.linear_m * M_TO_UM / mc,
                "volumetric_wear_cup_mm3_per_Mc": c.volume_m3 * M3_TO_MM3 / mc,
                "volumetric_wear_head_mm3_per_Mc": h.volume_m3 * M3_TO_MM3 / mc,
                "volumetric_wear_total_mm3_per_Mc": (h.volume_m3 + c.volume_m3) * M3_TO_MM3 / mc,
                "linear_wear_cup_um": c.linear_m * M_TO_UM,
                "linear_wear_head_um": h.linear_m * M_TO_UM,
                "volumetric_wear_total_mm3": (h.volume_m3 + c.volume_m3) * M3_TO_MM3,
                **gravimetric_wear(case.material, h.volume_m3 / mc, c.volume_m3 / mc,
                                   "_mg_per_Mc"),
            })
            self.warnings.extend(liner_warnings(case, c.linear_m, mc))
            for surf in (h, c):
                write_wear_field(out, surf, mc, update=st.update)  # the .pvd's last step
                write_wear_field(out, surf, mc)
            history = pd.DataFrame(st.history).to_csv(index=False)
            write_text_atomic(out / "wear_history.csv", history)
            depth = (h.linear_m + c.linear_m) * M_TO_UM
            clearance = case.geometry.radial_clearance_m * M_TO_UM
            # the solved pressure works on the exact gap; only the Hertz patch on the
            # enlarged clearance assumes wear small against the clearance
            if depth > clearance and case.wear_pressure != "solved":
                self.warnings.append(
                    f"the predicted linear wear ({depth:.4g} µm, head + cup, after {mc:g} Mc) "
                    f"exceeds the radial clearance ({clearance:.4g} µm): the surfaces have "
                    "moved further than the contact model's small-wear assumption allows; "
                    "shorten wear.horizon_Mc or treat the later numbers as indicative")
        summary.update(tribology_summary(
            last_frame, case, summary.get("volumetric_wear_total_mm3_per_Mc")))
        if case.wear.enabled:  # a kernel mode ran the transition law as its mild Archard
            self.warnings.extend(transition_warnings(case.material, case.wear_pressure, 1e6 * max(
                summary["peak_contact_pressure_MPa"], summary.get("rim_peak_pressure_MPa", 0.0))))
        summary["warnings"] = case_warnings(case) + self.warnings
        write_json_atomic(out / "summary.json", summary)
        set_state(out, STATE_COMPLETE, update=st.update, updates=st.update,
                  mc_done=st.mc_done)
        ckpt = out / "checkpoint.npz"
        if ckpt.exists():
            ckpt.unlink()
        self._report(st, final=True)
        return summary


def _version() -> str:
    from hipdyn import __version__

    return __version__


def _stack_rows(results: list[CycleResult], update: int) -> np.ndarray:
    blocks = []
    for k, r in enumerate(results):
        tag = np.column_stack([np.full(len(r.rows), update), np.full(len(r.rows), k)])
        blocks.append(np.hstack([tag, r.rows]))
    return np.vstack(blocks)


def _track_metrics(frame, case: Case) -> dict:
    """Length and angular extent of the contact tracks over the measured cycle(s)."""
    out = {}
    g = case.geometry
    for name, radius in (("head", g.head_radius_m), ("cup", g.cup_radius_m)):
        u = frame[[f"contact_dir_{name}_{a}" for a in "xyz"]].to_numpy()
        if len(u) < 2:
            continue
        # The length is that of the quasi-steady track: averaged over 10 ms, so the
        # kHz micro-vibration of the friction case (sampled, aliased, at the output
        # rate) does not count as track.  The extent below uses every sample.
        dt = float(np.median(np.diff(frame["time_s"].to_numpy())))
        width = max(1, round(TRACK_SMOOTHING_S / dt))
        kernel = np.ones(width) / width
        smooth = np.column_stack([np.convolve(u[:, i], kernel, mode="valid") for i in range(3)])
        length = np.sum(np.linalg.norm(np.diff(smooth, axis=0), axis=1)) * radius
        mean = u.mean(axis=0)
        mean /= np.linalg.norm(mean)
        spread = np.degrees(np.arccos(np.clip(u @ mean, -1, 1))).max()
        out[f"track_length_{name}_mm"] = float(length * 1e3) / max(frame["cycle"].nunique(), 1)
        out[f"track_extent_{name}_deg"] = float(spread)
    # distance of the patch edge from the cup rim: half angle − angle(n, axis) − a/R
    # on the bearing sphere only: rows on the rim edge are edge loading, reported apart
    sphere = frame[frame["rim_contact"] == 0] if "rim_contact" in frame else frame
    n = sphere[[f"contact_dir_cup_{a}" for a in "xyz"]].to_numpy()
    if len(n):
        axis = cup_axis(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
        from_axis = np.degrees(np.arccos(np.clip(n @ axis, -1, 1)))
        patch = np.degrees(sphere["contact_radius_mm"].to_numpy() * 1e-3 / g.head_radius_m)
        margin = g.cup_half_angle_deg - from_axis - patch
        out["rim_margin_min_deg"] = float(np.min(margin))
        out["patch_over_rim_fraction"] = float(np.count_nonzero(margin < 0) / len(frame))
    return out


def run_case(case: Case, gait: GaitCycle, out_dir: str | Path, *, progress: bool | str = False,
             resume: bool = False, force: bool = False) -> dict:
    """Run ``case`` driven by ``gait`` into ``out_dir``; return the summary dict.

    ``force`` replaces a run already in ``out_dir``; ``resume`` continues the
    unfinished run there (see :class:`CaseRunner`).
    """
    start = time.perf_counter()
    summary = CaseRunner(case, gait, out_dir, progress=progress, force=force).run(resume=resume)
    log.info("case finished in %.1f s", time.perf_counter() - start)
    return summary
