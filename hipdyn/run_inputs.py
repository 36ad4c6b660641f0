"""What a run checks before it starts: inputs it can finish, and a directory it may resume."""

from __future__ import annotations

import tomllib

import numpy as np

from hipdyn.errors import CaseError, GaitError, ResultsError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.gait.generic import generic_load_warning
from hipdyn.gait.seam import cycle_shape_warnings, period_problem
from hipdyn.params import Case, case_from_dict
from hipdyn.results import (
    CASE_FILE,
    CHECKPOINT_FILE,
    GAIT_CSV_FILE,
    GAIT_NPZ_FILE,
    STATE_COMPLETE,
    read_state,
)
from hipdyn.wear.schedule import fixed_updates

#: time-series rows a run may hold in memory (first and last update's measured cycles)
MAX_TIMESERIES_ROWS = 2_000_000
#: gait cycles one run may simulate in all (updates × (warm-up + measured cycles))
MAX_TOTAL_CYCLES = 100_000
#: the longest prediction [Mc]: patients walk 1–2 Mc a year, so 500 Mc is centuries
MAX_HORIZON_MC = 500.0

__all__ = ["check_resumable", "check_run_inputs", "gait_warnings", "with_saved_gait"]


def gait_warnings(gait: GaitCycle) -> list[str]:
    """Caveats about a legal but physically odd gait (for the summary)."""
    out = []
    if float(np.abs(gait.force_N).max()) < 1.0:
        out.append(f"gait '{gait.name}': the hip load is zero throughout (below 1 N), so the "
                   "head never presses on the cup and no wear can result; check the force "
                   "columns of the gait input")
    generic = generic_load_warning(gait)
    if generic:
        out.append(generic)
    low = low_load_warning(gait)
    if low:
        out.append(low)
    out += cycle_shape_warnings(gait.name, gait.angles_rad, gait.force_N)
    return out


#: a hip load whose peak lies below this share of body weight is no gait a patient walks
#: (level walking peaks at 2–5 × body weight, standing at about one)
LOW_PEAK_BODY_WEIGHTS = 0.8
#: without a body mass: a peak below this [N] is far below any adult's hip load
LOW_PEAK_N = 200.0


def low_load_warning(gait: GaitCycle) -> str | None:
    """A caveat when the hip load's peak is implausibly low: forces in %BW or BW read as
    newtons (a 391 %BW walking peak labelled [N] ran at 391 N without a word)."""
    peak = float(np.linalg.norm(gait.force_N, axis=1).max())
    if peak < 1.0:
        return None                    # the zero-load warning says it
    if gait.body_mass_kg is not None:
        bw = gait.body_weight_N()
        if peak >= LOW_PEAK_BODY_WEIGHTS * bw:
            return None
        size = f"{peak:.4g} N, {100 * peak / bw:.3g} % of the body weight ({bw:.4g} N)"
    elif peak >= LOW_PEAK_N:
        return None
    else:
        size = f"{peak:.4g} N"
    return (f"gait '{gait.name}': the hip load peaks at only {size}; walking loads peak at 2–5 "
            "times body weight: check the force units of the gait input (values in %BW or BW "
            "headed [N]?)")


def case_warnings(case: Case) -> list[str]:
    """Caveats about a legal case whose options are experimental or have no effect (for the
    summary)."""
    out = []
    ms = case.microseparation
    if ms.rim_wear_shape == "conforming":
        if not ms.enabled:
            out.append("microseparation.rim_wear_shape = 'conforming' has no effect without "
                       "microseparation (microseparation.displacement_m = 0)")
        else:
            out.append("microseparation.rim_wear_shape = 'conforming' is experimental: its "
                       "crest never rounds off, and over 5 Mc its rim wear rate rises instead "
                       "of settling (docs/edge_loading.md, section 12)")
    return out


def check_run_inputs(case: Case, gait: GaitCycle) -> None:
    """Refuse a case/gait pair that would take absurd time or memory (one line each).

    Raises
    ------
    GaitError
        Gait period outside :data:`hipdyn.gait.seam.PERIOD_RANGE_S`.
    CaseError
        Too many time-series rows or cycles in all.
    """
    problem = period_problem(gait.name, gait.period_s)
    if problem is not None:
        raise GaitError(problem)
    per_cycle = gait.period_s / case.integrator.output_interval_s
    rows = per_cycle * case.run.cycles * 2
    if rows > MAX_TIMESERIES_ROWS:
        raise CaseError(f"integrator.output_interval_s = {case.integrator.output_interval_s:g} s "
                        f"with run.cycles = {case.run.cycles}: {rows:.3g} time-series rows "
                        f"(limit {MAX_TIMESERIES_ROWS:,}); raise output_interval_s or lower "
                        "run.cycles")
    w = case.wear
    if w.enabled and not w.horizon_Mc <= MAX_HORIZON_MC:
        raise CaseError(f"wear.horizon_Mc = {w.horizon_Mc:g}: longer than any implant's life "
                        f"(patients walk 1–2 Mc a year; hipdyn predicts at most "
                        f"{MAX_HORIZON_MC:g} Mc); give the horizon in millions of cycles, "
                        "e.g. wear.horizon_Mc = 20 for about 10–20 years")
    updates = fixed_updates(case)
    total = updates * (case.run.cycles + (w.warmup_cycles if w.enabled else 0))
    if total > MAX_TOTAL_CYCLES:
        raise CaseError(f"{updates} geometry updates × {case.run.cycles + w.warmup_cycles} "
                        f"cycles = {total:,} simulated cycles (limit {MAX_TOTAL_CYCLES:,}); raise "
                        "wear.update_interval_Mc or lower run.cycles / wear.warmup_cycles")


def gait_reproducible(case: Case, gait: GaitCycle) -> bool:
    """True when case.gait alone loads exactly ``gait`` (no copy needed in case.toml): a
    built-in cycle at its own samples.

    A gait from a file never is: the result directory keeps its own copy (``gait.csv``),
    so DIR/case.toml reruns the cycle wherever the file has gone since.  Named by its path,
    a later change of that file (another run replacing the directory it lies in, a user's
    edit) silently changed what DIR/case.toml reran, and ``--gait DIR/gait.csv --out DIR
    --force`` deleted the very file DIR/case.toml named.
    """
    from hipdyn.gait import BUILTIN

    if case.gait.file:
        return False
    if case.gait.name not in BUILTIN:
        return False
    ref = BUILTIN[case.gait.name](case.gait.period_s)
    return (ref.period_s == gait.period_s and ref.body_mass_kg == gait.body_mass_kg
            and ref.grid_points == gait.grid_points and ref.force_frame == gait.force_frame
            and all(np.array_equal(getattr(ref, k), getattr(gait, k))
                    for k in ("time_s", "angles_rad", "force_N")))


def first_difference(a: Case, b: Case) -> str:
    da, db = a.to_dict(), b.to_dict()
    for section, values in da.items():
        for key, value in values.items():
            if db[section].get(key) != value:
                return f"{section}.{key} = {value!r} against {db[section].get(key)!r}"
    return "no difference"


def with_saved_gait(case: Case, gait: GaitCycle) -> Case:
    """``case`` pointing at the gait copy saved in the result directory, unless its own
    gait section already loads exactly ``gait`` (so DIR/case.toml reruns this cycle)."""
    if gait_reproducible(case, gait):
        return case
    return case.replace(gait={"name": gait.name or "gait", "file": GAIT_CSV_FILE,
                              "period_s": gait.period_s, "angles": "", "forces": "",
                              "side": "", "window": "", "grf": "", "grf_column": "",
                              "stride": 0})


def check_resumable(out, case: Case, checkpoint: dict | None, manifest=None) -> None:
    """The directory's run is unfinished and DIR/case.toml, the checkpoint (as read by
    :func:`hipdyn.checkpoint.read_checkpoint`, None when there is none) and ``case`` all
    agree.  Without a checkpoint DIR/case.toml must be the one the run wrote (the
    directory's :class:`hipdyn.resultdir.Manifest` proves it): an edited one would
    otherwise run as if it were the run's own.

    Raises
    ------
    ResultsError
        One line saying which does not agree and what to do.
    """
    from hipdyn.params import load_case

    state = read_state(out).get("state")
    if state == STATE_COMPLETE:
        raise ResultsError(f"{out}: this run is complete; nothing to resume")
    case_file = out / CASE_FILE
    if not case_file.is_file() or not (out / GAIT_NPZ_FILE).is_file():
        raise ResultsError(f"{out}: no case.toml and gait.npz; this is not a hipdyn "
                           "result directory that can be resumed")
    stored = load_case(case_file)
    if stored != case:
        raise ResultsError(f"{out}: the case given differs from DIR/case.toml "
                           f"({first_difference(case, stored)}); resume with "
                           "'hipdyn run --resume DIR' alone, which reads DIR/case.toml")
    if checkpoint is None:
        if manifest is not None and CASE_FILE in manifest.files and \
                not manifest.proves(CASE_FILE):
            raise ResultsError(f"{case_file} was changed after the run started, which stopped "
                               "before its first checkpoint: there is nothing to resume; "
                               f"run the edited case afresh ('hipdyn run {case_file} --out "
                               "NEW') or restore the file")
        return
    ckpt = out / CHECKPOINT_FILE
    text = checkpoint["case_toml"]
    if not text:
        raise ResultsError(f"{ckpt}: a checkpoint without its case (an older hipdyn); start "
                           "the run again with --force")
    try:
        started = case_from_dict(tomllib.loads(text), f"{ckpt} (case)")
    except (tomllib.TOMLDecodeError, CaseError) as exc:
        raise ResultsError(f"{ckpt}: the case stored in the checkpoint is damaged "
                           f"({exc}); start again with --force") from None
    if started != stored:
        raise ResultsError(f"{case_file} was changed after the run started "
                           f"({first_difference(stored, started)} in the checkpoint); "
                           "restore it to resume, or start a new run with --force")
