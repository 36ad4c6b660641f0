"""Running a sweep: one case per Dask task, reruns that skip finished cases."""


from __future__ import annotations

import json
import logging
import os
import sys
import time
import traceback
import uuid
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hipdyn.atomic import write_text_atomic
from hipdyn.errors import ClusterError, HipdynError, ResultsError
from hipdyn.params import (
    Case,
)
from hipdyn.resultdir import ResultDir
from hipdyn.results import (
    CHECKPOINT_FILE,
    STATE_COMPLETE,
    STATE_FAILED,
    read_state,
    read_summary,
)
from hipdyn.sweep.spec import (
    CASES_DIR,
    STATUS_COMPLETE,
    STATUS_FAILED,
    SWEEP_CASE_FILE,
    Sweep,
    SweepCase,
)
from hipdyn.sweep.table import sweep_table, write_sweep_outputs, write_table
from hipdyn.threads import THREADS_ENV, available_cpus

#: how long to try reaching a --scheduler before giving up [s]
SCHEDULER_TIMEOUT_S = 10

log = logging.getLogger("hipdyn")


# ---- running ---------------------------------------------------------------------------

def _load_case_gait(case: Case):
    """The gait a case asks for, and the case with the gait's period (as ``hipdyn run``)."""
    from hipdyn.gait.options import gait_for_case

    gait = gait_for_case(case)
    return gait, case.replace(gait={"period_s": gait.period_s})


def run_sweep_case(task: dict) -> dict:
    """Run one sweep case into its directory (executed on a Dask worker).

    Never raises for a failing case: the error is written to the case's
    ``status.json`` (state ``failed``) and returned in the row, so one bad
    case cannot stop the sweep.

    Parameters
    ----------
    task : dict
        ``name``, ``dir`` (absolute path), ``case`` (:class:`Case`) and
        ``record`` (:meth:`SweepCase.record`).

    Returns
    -------
    dict
        ``case``, ``status`` ("complete" or "failed"), ``error``, the summary
        entries and ``case_wall_time_s`` (time on the worker, incl. loading).
    """
    from hipdyn.runner import run_case

    out = Path(task["dir"])
    start = time.perf_counter()
    try:
        gait, case = _load_case_gait(task["case"])
        summary = None
        if (out / CHECKPOINT_FILE).is_file():
            try:
                summary = run_case(case, gait, out, resume=True)
            except ResultsError as exc:
                log.info("%s: cannot resume (%s); starting again", out, exc)
        if summary is None:
            # the case directory is the sweep's own: an earlier attempt in it is replaced
            summary = run_case(case, gait, out, force=True)
        # after the run: --force clears the directory of hipdyn's files, this one included
        ResultDir(out).write_json(SWEEP_CASE_FILE, task["record"])
    except Exception as exc:
        # any failure of one case (a bug included) is recorded, never raised into the sweep
        message = str(exc) if isinstance(exc, HipdynError) else f"{type(exc).__name__}: {exc}"
        try:
            info = {k: v for k, v in read_state(out).items() if k != "state"}
        except ResultsError:
            info = {}
        info["error"] = message
        if not isinstance(exc, HipdynError):
            info["traceback"] = traceback.format_exc()
            log.error("%s failed:\n%s", task["name"], info["traceback"])
        case_dir = ResultDir(out)
        case_dir.write_json(SWEEP_CASE_FILE, task["record"])
        case_dir.set_state(STATE_FAILED, **info)
        return {"case": task["name"], "status": STATUS_FAILED, "error": message,
                "case_wall_time_s": time.perf_counter() - start}
    return {"case": task["name"], "status": STATUS_COMPLETE, "error": "", **summary,
            "case_wall_time_s": time.perf_counter() - start}


def finished_row(out: Path, sc: SweepCase) -> dict | None:
    """The row of a case whose directory already holds a complete run of the same inputs.

    Returns None (run it) unless ``status.json`` says complete and
    ``sweep_case.json`` matches ``sc`` exactly.
    """
    try:
        if read_state(out).get("state") != STATE_COMPLETE:
            return None
    except ResultsError:
        return None  # a damaged status.json: run the case again
    try:
        stored = json.loads((out / SWEEP_CASE_FILE).read_text(encoding="utf-8"))
        summary = read_summary(out)
    except (OSError, ValueError, ResultsError):
        return None
    if stored != sc.record():
        log.info("%s: inputs changed since the last run; running it again", out)
        return None
    return {"case": sc.name, "status": STATUS_COMPLETE, "error": "", **summary}


def warm_up_worker() -> float:
    """Run a tiny case in a temporary directory so this process compiles the kernels.

    numba compiles the simulation kernels once per process (several
    seconds); run this on every worker (``client.run(warm_up_worker)``)
    before timing a sweep.

    Returns
    -------
    float
        Seconds it took.
    """
    import tempfile

    from hipdyn.gait import load_gait
    from hipdyn.runner import run_case

    start = time.perf_counter()
    case = Case().replace(friction={"law": "none"}, run={"cycles": 1},
                          wear={"mesh_level": 3, "horizon_Mc": 0.25, "update_interval_Mc": 0.25,
                                "warmup_cycles": 0})
    with tempfile.TemporaryDirectory(prefix="hipdyn-warm-") as tmp:
        run_case(case, load_gait("iso14242-1"), Path(tmp) / "warm")
    return time.perf_counter() - start


@contextmanager
def _quiet_distributed():
    """Keep Dask's INFO chatter (nanny start, worker registration) off the terminal."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


#: address schemes a --scheduler may use (ucx, inproc, ws need setups hipdyn does not make)
SCHEDULER_SCHEMES = ("tcp", "tls")
#: a scheduler's first message (its handshake) is a few hundred bytes; more is no scheduler
MAX_HANDSHAKE_BYTES = 1 << 20


#: most local worker processes a sweep or a study may start
MAX_WORKERS = 256


def check_cluster_options(workers: int | None, scheduler: str | None) -> None:
    """Refuse a ``--workers`` count out of range, or ``--workers`` with ``--scheduler``."""
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise HipdynError(f"--workers {workers}: give 1–{MAX_WORKERS} worker processes "
                          "(one per CPU is usually best)")
    if scheduler is not None and workers is not None:
        raise HipdynError("--workers sets the size of the local cluster; with --scheduler the "
                          "existing cluster's workers are used, so give only one of them")


def check_scheduler_address(address: str) -> str:
    """Check a --scheduler address and that a Dask scheduler (not junk) answers there.

    A plain ``tcp://`` peer is probed before Dask connects: a scheduler sends
    its handshake first, an 8-byte length and a small message.  Anything else
    (silence, a longer length, which Dask would try to allocate) is refused.

    Returns
    -------
    str
        The address (``tcp://`` added to a bare ``HOST:PORT``).

    Raises
    ------
    ClusterError
        Empty, malformed or unsupported address, or no scheduler answering.
    """
    import socket
    import struct

    text = address.strip()
    if not text:
        raise ClusterError("--scheduler '': empty address; give the scheduler's address, e.g. "
                           "tcp://127.0.0.1:8786, or omit --scheduler to use a local cluster")
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest, text = "tcp", text, f"tcp://{text}"
    if scheme not in SCHEDULER_SCHEMES:
        raise ClusterError(f"--scheduler {address}: the '{scheme}://' protocol is not supported; "
                           "use tcp://HOST:PORT (or tls://)")
    host, colon, port = rest.rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ClusterError(f"--scheduler {address}: expected {scheme}://HOST:PORT with a port in "
                           "1–65535, e.g. tcp://127.0.0.1:8786")
    if scheme != "tcp":
        return text
    try:
        with socket.create_connection((host, int(port)), timeout=SCHEDULER_TIMEOUT_S) as sock:
            sock.settimeout(SCHEDULER_TIMEOUT_S)
            head = b""
            while len(head) < 8:
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    break
                head += chunk
    except OSError as exc:
        raise ClusterError(f"--scheduler {address}: cannot connect ({exc.strerror or exc}); check "
                           "the address or omit --scheduler to use a local cluster") from None
    size = struct.unpack("Q", head)[0] if len(head) == 8 else 0
    if not 0 < size <= MAX_HANDSHAKE_BYTES:
        raise ClusterError(f"--scheduler {address}: the peer there is not a Dask scheduler (its "
                           "first message is not a Dask handshake); check the address")
    return text


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: on the cluster at ``scheduler``, or on a new local cluster.

    The local cluster has ``workers`` single-threaded worker processes
    (default: the number of CPUs), each allowed its share of the CPUs for the force
    tables' threads (``HIPDYN_THREADS``, unless set already); the scheduler, the workers and the
    scheduler's HTTP endpoint listen on 127.0.0.1 only (the HTTP endpoint on
    a free port, so concurrent sweeps do not collide), workers have no
    dashboard; the cluster is closed on exit.

    Raises
    ------
    HipdynError
        If the scheduler cannot be reached.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    with _quiet_distributed(), ExitStack() as stack:
        if scheduler is not None:
            address = check_scheduler_address(scheduler)
            try:
                client = Client(address, timeout=f"{SCHEDULER_TIMEOUT_S}s")
            except Exception as exc:  # distributed raises many types for a bad peer
                raise ClusterError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                                   f"({type(exc).__name__}: {' '.join(str(exc).split())}); check "
                                   "the address (e.g. tcp://127.0.0.1:8786) or omit --scheduler "
                                   "to use a local cluster") from None
        else:
            n = workers or os.cpu_count() or 1
            start = time.perf_counter()
            # each worker's table builds get their share of the cores, not all of them
            # (n workers × all the cores' threads would only contend)
            share = os.environ.get(THREADS_ENV) or str(max(1, available_cpus() // n))
            # saturation 1: a worker gets its next case only when it is free, so long cases
            # are never queued behind each other while another worker idles
            with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
                cluster = stack.enter_context(LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address="127.0.0.1:0", worker_dashboard_address=None,
                    silence_logs=logging.CRITICAL, env={THREADS_ENV: share}))
            client = Client(cluster)
            log.info("local Dask cluster of %d workers on 127.0.0.1 up in %.1f s", n,
                     time.perf_counter() - start)
        # exits in reverse order: the client closes before the cluster
        yield stack.enter_context(client)


@dataclass
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per case (see :func:`sweep_table`).
    out_dir : Path
    files : dict of str -> Path
        ``csv``, ``parquet``, ``index`` (and ``plots``, a directory).
    n_run, n_reused, n_failed : int
        Cases simulated now, found complete from an earlier run, failed.
    wall_time_s : float
    """

    table: Any
    out_dir: Path
    files: dict
    n_run: int
    n_reused: int
    n_failed: int
    wall_time_s: float


def run_sweep(sweep: Sweep, out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client=None, progress: bool | str = False,
              plots: bool = True) -> SweepResult:
    """Run every case of ``sweep`` in parallel and write the sweep table and plots.

    Parameters
    ----------
    sweep : Sweep
    out_dir : path
        Output directory; case ``NAME`` runs in ``out_dir/cases/NAME``.
    workers : int, optional
        Worker processes of the local cluster (default: CPUs, at most the
        number of cases to run).
    scheduler : str, optional
        Address of an existing Dask scheduler (its workers must import hipdyn
        and see ``out_dir`` at the same path).
    client : dask.distributed.Client, optional
        Use this client (it is not closed); overrides ``scheduler``/``workers``.
    progress : bool or {"bar", "lines"}
        Progress over finished cases on stderr: a bar (True or "bar"), or one line per
        finished case ("lines", for logs and other non-terminals).
    plots : bool
        Draw the metric plots and the HTML index.

    Returns
    -------
    SweepResult

    Raises
    ------
    HipdynError
        Scheduler unreachable; ``ValueError`` for ``workers < 1``.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers}: need at least 1")
    start = time.perf_counter()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    if sweep.source:
        write_text_atomic(out / "sweep.toml", sweep.source)
    rows: dict[str, dict] = {}
    tasks = []
    for sc in sweep.cases:
        case_dir = out / CASES_DIR / sc.name
        if sc.case is None:
            case_dir.mkdir(parents=True, exist_ok=True)
            ResultDir(case_dir).write_json(SWEEP_CASE_FILE, sc.record())
            ResultDir(case_dir).set_state(STATE_FAILED, error=sc.error)
            rows[sc.name] = {"case": sc.name, "status": STATUS_FAILED, "error": sc.error}
            continue
        done = finished_row(case_dir, sc)
        if done is not None:
            rows[sc.name] = {**done, "reused": True}
            continue
        case_dir.mkdir(parents=True, exist_ok=True)
        tasks.append({"name": sc.name, "dir": str(case_dir), "case": sc.case,
                      "record": sc.record()})
    n_reused = len(rows) - sum(r["status"] == STATUS_FAILED for r in rows.values())
    log.info("sweep %s: %d cases, %d to run, %d already complete", sweep.name,
             len(sweep.cases), len(tasks), n_reused)
    if tasks:
        if client is not None:
            _run_tasks(client, tasks, rows, sweep, out, progress)
        else:
            n = min(workers or os.cpu_count() or 1, len(tasks))
            with dask_client(scheduler, n) as own:
                _run_tasks(own, tasks, rows, sweep, out, progress)
        log.info("%d cases run; %.1f s since the start", len(tasks), time.perf_counter() - start)
    table = sweep_table(sweep, rows)
    files = write_sweep_outputs(sweep, table, out, plots=plots)
    log.info("table and plots written; %.1f s since the start", time.perf_counter() - start)
    n_failed = int((table["status"] == STATUS_FAILED).sum())
    return SweepResult(table, out, files, len(tasks), n_reused, n_failed,
                       time.perf_counter() - start)


def _run_tasks(client, tasks: list[dict], rows: dict, sweep: Sweep, out: Path,
               progress: bool | str) -> None:
    from dask.distributed import as_completed
    from tqdm import tqdm

    token = uuid.uuid4().hex[:8]  # task keys unique even on a shared cluster
    futures = {client.submit(run_sweep_case, t, key=f"hipdyn-{token}-{t['name']}", pure=False):
               t["name"] for t in tasks}
    bar = tqdm(total=len(futures), desc=f"sweep {sweep.name}", unit="case",
               disable=progress not in (True, "bar"), dynamic_ncols=True)
    failed = 0
    try:
        for future in as_completed(futures):
            name = futures[future]
            try:
                row = future.result()
            except Exception as exc:
                # the worker process died (KilledWorker) or the result could not travel
                row = {"case": name, "status": STATUS_FAILED,
                       "error": f"worker failure: {type(exc).__name__}: {exc}"}
                ResultDir(out / CASES_DIR / name).set_state(STATE_FAILED, error=row["error"])
            rows[name] = {**row, "reused": False}
            failed += row["status"] == STATUS_FAILED
            bar.update(1)
            bar.set_postfix(failed=failed)
            if progress == "lines":
                print(f"hipdyn: sweep {sweep.name}: {len(rows)} of {len(sweep.cases)} cases "
                      f"done ({failed} failed; last: {name}, {row['status']})",
                      file=sys.stderr, flush=True)
            # the table on disk follows progress, so a killed sweep still leaves it current
            write_table(sweep_table(sweep, rows), out)
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        bar.close()


