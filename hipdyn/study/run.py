"""Running a study: its samples through an evaluator, resumable, failures recorded.

:func:`run_study` is the one pipeline: draw the design (:mod:`hipdyn.study.design`), map
it through the inputs' distributions, find the samples an earlier run finished
(``OUT/samples/KEY.json``, keyed by the sample's content), hand the rest to the
evaluator, record each result as it arrives, analyse, and write the tables and the
report.  The evaluator is the only part that differs between a hipdyn study and a
closed-form check:

* :class:`CaseEvaluator` (the default) runs each sample as a hipdyn case on Dask
  through the sweep's machinery (:func:`hipdyn.sweep.run_sweep_case` into
  ``OUT/cases/KEY``, :func:`hipdyn.sweep.finished_row`, :func:`hipdyn.sweep.dask_client`);
* :class:`FunctionEvaluator` calls a Python function of the input values, in this
  process or on a Dask cluster.

An evaluator has one method, ``evaluate(samples, study, writer)`` (``writer`` the study
directory's :class:`~hipdyn.resultdir.ResultDir`, whose manifest every file it writes
must enter), that yields
``(sample, result)`` pairs in any order; a result is a dict with ``status``
("complete" or "failed"), ``error``, ``outputs`` (name -> number) and
``wall_time_s``.  A failure never raises out of an evaluator.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hipdyn.atomic import make_folder, remove_stale_temporaries
from hipdyn.dirlock import DirectoryLock
from hipdyn.errors import HipdynError, ResultsError
from hipdyn.report import is_number
from hipdyn.resultdir import Manifest, ResultDir, check_out_path, refuse_run_folder
from hipdyn.study.spec import BODY_MASS_KEY, Sample, Study
from hipdyn.sweep.run import dask_client, finished_row, run_sweep_case
from hipdyn.sweep.spec import STATUS_COMPLETE, STATUS_FAILED, SweepCase

log = logging.getLogger("hipdyn")

__all__ = ["SAMPLES_DIR", "STUDY_FILES", "CaseEvaluator", "FunctionEvaluator", "StudyResult",
           "evaluate_function", "run_study"]

#: one JSON file per evaluated sample: its record, status, error, outputs
SAMPLES_DIR = "samples"
#: hipdyn case directories of the samples
CASES_DIR = "cases"
#: the scaled gait CSVs of the patient.body_mass_kg input
GAITS_DIR = "gaits"
#: the consolidated results of every evaluated sample, in SAMPLES_DIR
ALL_FILE = "all.json"
#: results are written at most this often while samples arrive [s]
FLUSH_S = 2.0
#: the files at the top of a study directory
STUDY_FILES = ("study.toml", "study.parquet", "study.csv", "indices.csv", "percentiles.csv",
               "study.json", "study.html")


# ---- evaluators ------------------------------------------------------------------------

def _failed(error: str, start: float) -> dict:
    return {"status": STATUS_FAILED, "error": error, "outputs": {},
            "wall_time_s": time.perf_counter() - start}


def evaluate_function(function: Callable[[dict], dict], values: dict) -> dict:
    """``function(values)`` as a result dict; an exception is a failed sample, not raised."""
    start = time.perf_counter()
    try:
        outputs = function(dict(values))
        if not isinstance(outputs, dict):
            raise TypeError(f"the model returned {type(outputs).__name__}, not a dict of "
                            "outputs")
    except Exception as exc:  # any failure of one sample is recorded, never raised
        return _failed(f"{type(exc).__name__}: {exc}", start)
    return {"status": STATUS_COMPLETE, "error": "",
            "outputs": {k: float(v) if is_number(v) else v for k, v in outputs.items()},
            "wall_time_s": time.perf_counter() - start}


class FunctionEvaluator:
    """Evaluate an analytic model ``function(values) -> {output: number}``.

    Parameters
    ----------
    function : callable
        Takes the sample's input values (key -> value); on a cluster it must be
        picklable (a module-level function or an instance of a module-level class).
    client : dask.distributed.Client, optional
        Evaluate on this cluster; None runs in this process, one sample after another.
    """

    def __init__(self, function: Callable[[dict], dict], client=None):
        self.function = function
        self.client = client
        self.evaluations = 0

    def evaluate(self, samples: list[Sample], study: Study, writer: ResultDir
                 ) -> Iterator[tuple[Sample, dict]]:
        if self.client is None:
            for s in samples:
                self.evaluations += 1
                yield s, evaluate_function(self.function, s.values)
            return
        tasks = {s.key: (evaluate_function, self.function, s.values) for s in samples}
        by_key = {s.key: s for s in samples}
        for key, result in _on_dask(self.client, tasks):
            self.evaluations += 1
            yield by_key[key], result


def _on_dask(client, tasks: dict[str, tuple]) -> Iterator[tuple[str, dict]]:
    """Submit ``fn(*args)`` per key; yield (key, result) as they finish (a lost worker or
    an unpicklable result is a failed sample)."""
    from dask.distributed import as_completed

    token = uuid.uuid4().hex[:8]  # keys unique on a shared cluster
    futures = {client.submit(fn, *args, key=f"hipdyn-study-{token}-{key}", pure=False): key
               for key, (fn, *args) in tasks.items()}
    try:
        for future in as_completed(futures):
            key = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the worker died, or the result could not travel
                result = _failed(f"worker failure: {type(exc).__name__}: {exc}",
                                 time.perf_counter())
            yield key, result
    except BaseException:
        client.cancel(list(futures))
        raise


class CaseEvaluator:
    """Run each sample as a hipdyn case on Dask, the way a sweep runs its cases.

    Each sample runs in ``OUT/cases/KEY`` through :func:`hipdyn.sweep.run_sweep_case`
    (which records a failing case in its ``status.json`` and returns it as a row); a
    case directory already complete with the same inputs is read back
    (:func:`hipdyn.sweep.finished_row`) instead of run.

    Parameters
    ----------
    scheduler : str, optional
        Address of a Dask scheduler; default a local cluster on 127.0.0.1.
    workers : int, optional
        Local cluster size (default: CPUs, at most the samples to run).
    client : dask.distributed.Client, optional
        Use this client (not closed here).
    progress : {None, "bar", "lines"}
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None, client=None,
                 progress: str | None = None):
        self.scheduler, self.workers, self.client, self.progress = (scheduler, workers,
                                                                    client, progress)
        self.evaluations = 0

    def evaluate(self, samples: list[Sample], study: Study, writer: ResultDir
                 ) -> Iterator[tuple[Sample, dict]]:
        tasks, by_key = {}, {}
        # the study's own writer: a second Manifest of the same folder would overwrite
        # this one's entries when it saves
        out = writer.path
        for s in samples:
            start = time.perf_counter()
            if s.case is None:
                yield s, _failed(s.error, start)
                continue
            try:
                case = _with_patient(s, study, out, writer)
            except HipdynError as exc:
                yield s, _failed(str(exc), start)
                continue
            case_dir = out / CASES_DIR / s.key
            sc = SweepCase(s.key, s.values, case)
            done = finished_row(case_dir, sc)
            if done is not None:
                yield s, _case_result(done, study, start)
                continue
            case_dir.mkdir(parents=True, exist_ok=True)
            by_key[s.key] = s
            tasks[s.key] = (run_sweep_case, {"name": s.key, "dir": str(case_dir),
                                             "case": case, "record": sc.record()})
        if not tasks:
            return
        if self.client is not None:
            yield from self._run(self.client, tasks, by_key, study)
            return
        n = min(self.workers or 2 ** 31, len(tasks))
        with dask_client(self.scheduler, None if self.scheduler else n) as client:
            yield from self._run(client, tasks, by_key, study)

    def _run(self, client, tasks, by_key, study):
        for key, row in _on_dask(client, tasks):
            self.evaluations += 1
            result = row if "outputs" in row else _case_result(row, study, time.perf_counter(),
                                                               row.get("case_wall_time_s"))
            yield by_key[key], result


def _case_result(row: dict, study: Study, start: float, wall: float | None = None) -> dict:
    """A sweep row (a case's summary) as a sample result with the study's outputs."""
    wall = time.perf_counter() - start if wall is None else wall
    if row.get("status") != STATUS_COMPLETE:
        return {**_failed(row.get("error", "failed"), start), "wall_time_s": wall}
    missing = [o for o in study.outputs if not (is_number(row.get(o))
                                                and math.isfinite(row[o]))]
    if missing:
        return {**_failed(f"the run's summary has no finite {', '.join(missing)}", start),
                "wall_time_s": wall}
    return {"status": STATUS_COMPLETE, "error": "",
            "outputs": {o: float(row[o]) for o in study.outputs}, "wall_time_s": wall}


def _with_patient(sample: Sample, study: Study, out: Path, writer: ResultDir):
    """The sample's case; with a body-mass input, on the gait scaled to that mass.

    The scaled gait is saved as ``OUT/gaits/KEY.csv`` (exact floats) and the case names
    it, so the case directory records exactly what ran.
    """
    case = sample.case
    if BODY_MASS_KEY not in sample.values:
        return case
    from hipdyn.gait.csv_writer import gait_csv_text
    from hipdyn.gait.options import gait_for_case

    mass = float(sample.values[BODY_MASS_KEY])
    gait = gait_for_case(case).with_body_mass(study.reference_body_mass_kg)
    scaled = gait.rescaled_to_body_mass(mass)
    rel = f"{GAITS_DIR}/{sample.key}.csv"
    path = out / rel
    # the same content on every re-run: rewriting it keeps the manifest's proof current
    writer.write_text(rel, gait_csv_text(
        scaled, angle_unit="rad", exact=True, where=str(path),
        comment=f"{gait.name} scaled to a {mass:.6g} kg patient (reference "
                f"{study.reference_body_mass_kg:g} kg) by hipdyn study"))
    # the sample's own mass (a base case's gait.body_mass_kg would relabel the scaled load)
    return case.replace(gait={"name": f"{gait.name}@{mass:.4g}kg", "file": str(path),
                              "body_mass_kg": mass})


# ---- the study directory ---------------------------------------------------------------

class _StudyDir:
    """The study's folder: locked, its manifest, foreign files refused, ``force`` clearing."""

    def __init__(self, out: Path):
        self.out = out
        self.writer = ResultDir(out)
        self.lock: DirectoryLock | None = None

    def open(self, force: bool) -> None:
        make_folder(self.out, ResultsError, "study directory")
        self.lock = DirectoryLock(self.out).acquire()
        try:
            manifest = Manifest(self.out)
            if force:
                self._clear(manifest)
            names = [*STUDY_FILES, *(f"{d}/{p.name}" for d in (SAMPLES_DIR, GAITS_DIR)
                                     for p in sorted((self.out / d).glob("*"))
                                     if (self.out / d).is_dir())]
            manifest.refuse_unproven(names, "this study writes its own")
            refuse_run_folder(self.out, "a study")
            remove_stale_temporaries(self.out)
            self.writer.manifest = manifest
        except BaseException:
            self.close()
            raise

    def _clear(self, manifest: Manifest) -> None:
        """--force: delete every file this study (and its cases) provably wrote."""
        cases = self.out / CASES_DIR
        if cases.is_dir():
            for case_dir in sorted(cases.iterdir()):
                if case_dir.is_dir():
                    Manifest(case_dir).delete_own()
                    with contextlib.suppress(OSError):
                        (case_dir / ".hipdyn-manifest.json").unlink()
                        case_dir.rmdir()
        manifest.delete_own()
        for d in (CASES_DIR, SAMPLES_DIR, GAITS_DIR):
            with contextlib.suppress(OSError):
                (self.out / d).rmdir()  # only when nothing else is in it

    def close(self) -> None:
        if self.lock is not None:
            self.lock.release()
            self.lock = None


class _SampleStore:
    """The finished samples' results: ``OUT/samples/*.json``, written in batches.

    Results arrive one by one; writing each to its own file (and entering it in the
    manifest) would cost two synced writes per sample, minutes for a fast analytic
    model.  So they are kept and written together at most every :data:`FLUSH_S`
    seconds as one ``part-NNNNNN.json``, and at the end of a run every result goes into
    ``all.json`` and the parts are deleted.  A killed run loses at most the last
    FLUSH_S seconds of results, and for hipdyn cases not even those: their complete
    case directories are read back.
    """

    def __init__(self, out: Path, writer: ResultDir):
        self.out, self.writer = out, writer
        self.records: dict[str, dict] = {}
        self.buffer: list[dict] = []
        self.last_flush = time.monotonic()

    def load(self) -> None:
        folder = self.out / SAMPLES_DIR
        names = sorted(p.name for p in folder.glob("*.json")) if folder.is_dir() else []
        # all.json first, the parts of a later (killed) run over it, in the order written
        for name in sorted(names, key=lambda n: (n != ALL_FILE, n)):
            try:
                data = json.loads((folder / name).read_text(encoding="utf-8"))
            except (OSError, ValueError):
                log.warning("%s: unreadable; its samples run again", folder / name)
                continue
            for record in data.get("samples", []) if isinstance(data, dict) else []:
                if isinstance(record, dict) and isinstance(record.get("key"), str):
                    self.records[record["key"]] = record

    def finished(self, sample: Sample) -> dict | None:
        """The result of ``sample`` from an earlier run when it completed, else None."""
        record = self.records.get(sample.key)
        if record is None or record.get("record") != sample.record() \
                or record.get("status") != STATUS_COMPLETE:
            return None  # other content under the key (a collision) or a failure to retry
        return record

    def add(self, record: dict) -> None:
        self.records[record["key"]] = record
        self.buffer.append(record)
        if time.monotonic() - self.last_flush >= FLUSH_S:
            self.flush()

    def flush(self) -> None:
        if self.buffer:
            folder = self.out / SAMPLES_DIR
            parts = [p.name for p in folder.glob("part-*.json")] if folder.is_dir() else []
            number = 1 + max((int(n[5:11]) for n in parts if n[5:11].isdigit()), default=0)
            self.writer.write_json(f"{SAMPLES_DIR}/part-{number:06d}.json",
                                   {"samples": self.buffer})
            self.buffer = []
        self.last_flush = time.monotonic()

    def consolidate(self) -> None:
        """Every result into all.json; then the parts (proven hipdyn's) are deleted."""
        self.flush()
        self.writer.write_json(f"{SAMPLES_DIR}/{ALL_FILE}",
                               {"samples": list(self.records.values())})
        manifest = self.writer.manifest
        for path in sorted((self.out / SAMPLES_DIR).glob("part-*.json")):
            rel = f"{SAMPLES_DIR}/{path.name}"
            if manifest.proves(rel):
                path.unlink()
                manifest.forget(rel)
        manifest.record()


def _collect(results_in, store: _SampleStore, results: dict, study: Study,
             progress: str | None, n_distinct: int) -> None:
    """Record each (sample, result) as the evaluator yields it."""
    failed = 0
    for s, result in results_in:
        record = {"key": s.key, "record": s.record(), **result}
        if result["status"] == STATUS_FAILED:
            failed += 1
            log.warning("study %s: sample %s failed: %s", study.name, s.key, result["error"])
        store.add(record)
        results[s.key] = record
        if progress == "lines":
            print(f"hipdyn: study {study.name}: {len(results)} of {n_distinct} samples done "
                  f"({failed} failed in this run; last: {s.key}, {result['status']})",
                  file=sys.stderr, flush=True)


# ---- the pipeline ----------------------------------------------------------------------

@dataclass
class StudyResult:
    """What :func:`run_study` did.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per design row (``study.csv``).
    indices, percentiles : pandas.DataFrame
    out_dir : Path
    files : dict of str -> Path
    n_samples, n_unique, n_run, n_reused, n_failed : int
        Design rows, distinct sample contents, samples evaluated now, samples found
        finished from an earlier run, design rows whose sample failed.
    wall_time_s : float
    """

    table: Any
    indices: Any
    percentiles: Any
    out_dir: Path
    files: dict
    n_samples: int
    n_unique: int
    n_run: int
    n_reused: int
    n_failed: int
    wall_time_s: float


def run_study(study: Study, out_dir: str | Path, *, evaluator=None, force: bool = False,
              progress: str | None = None, plots: bool = True) -> StudyResult:
    """Run every sample of ``study`` (those not finished before) and write the results.

    Parameters
    ----------
    study : Study
    out_dir : path
    evaluator : CaseEvaluator or FunctionEvaluator, optional
        Default :class:`CaseEvaluator` (hipdyn cases on a local Dask cluster).
    force : bool
        Delete what an earlier run of a study wrote here (its proven files) and start
        again; without it a re-run reuses every finished sample of the same content.
    progress : {None, "lines"}
        One line on stderr per finished sample.
    plots : bool
        Draw the figures of the HTML report.

    Returns
    -------
    StudyResult

    Raises
    ------
    HipdynError
        An unusable output directory or scheduler; failing samples never raise.
    """
    from hipdyn.study.design import design_points
    from hipdyn.study.report import write_study_outputs

    start = time.perf_counter()
    out = check_out_path(out_dir).resolve()
    if evaluator is None:
        if study.model != "hipdyn":
            raise HipdynError(f"{study.name}: an analytic study needs a FunctionEvaluator")
        evaluator = CaseEvaluator(progress=progress)
    folder = _StudyDir(out)
    folder.open(force)
    try:
        writer = folder.writer
        if study.source:
            writer.write_text("study.toml", study.source)
        X, U = design_points(study)
        samples = study.make_samples(U)
        store = _SampleStore(out, writer)
        store.load()
        results: dict[str, dict] = {}
        reused: set[str] = set()
        pending: dict[str, Sample] = {}
        for s in samples:
            if s.key in results or s.key in pending:
                continue  # the same content twice in one design is evaluated once
            stored = store.finished(s)
            if stored is not None:
                results[s.key] = stored
                reused.add(s.key)
            else:
                pending[s.key] = s
        log.info("study %s: %d samples (%d distinct), %d to run, %d finished before",
                 study.name, len(samples), len(results) + len(pending), len(pending),
                 len(reused))
        n_distinct = len(results) + len(pending)
        try:
            _collect(evaluator.evaluate(list(pending.values()), study, writer), store, results,
                     study, progress, n_distinct)
        finally:
            # an interrupted study keeps every result it got (the next run reuses them)
            store.flush()
        store.consolidate()
        files, table, indices, pct = write_study_outputs(study, samples, X, results, reused,
                                                         writer, plots=plots,
                                                         wall_time_s=time.perf_counter() - start)
    finally:
        folder.close()
    n_failed = int((table["status"] != STATUS_COMPLETE).sum())
    return StudyResult(table, indices, pct, out, files, len(samples), len(results),
                       len(results) - len(reused), len(reused), n_failed,
                       time.perf_counter() - start)
