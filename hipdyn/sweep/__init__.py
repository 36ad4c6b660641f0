"""Parameter sweeps: the SWEEP.toml format, its expansion into cases, and parallel runs.

A sweep file names a base case and the parameters to vary::

    gait = "iso14242-1"                 # optional: gait of every case (name or CSV)

    [base]                              # optional: the case every run starts from
    file = "case.toml"                  # optional CASE.toml it extends (relative to here)
    wear.horizon_Mc = 1.0               # any CASE.toml keys, as dotted keys or sub-tables

    [grid]                              # full factorial over these lists
    "geometry.radial_clearance_um" = [20, 50, 100]
    "friction.law" = ["none", "stribeck"]

    [[cases]]                           # optional explicit variants (crossed with [grid])
    label = "mom"
    "material.couple" = "mom-cocrmo"

Parameters are ``section.key`` as in CASE.toml (unit-suffix aliases such as
``radial_clearance_um`` allowed) or ``gait`` (a built-in cycle name or a
hipdyn gait CSV, relative to the sweep file).  Layers apply in the order base
file, ``[base]``, top-level ``gait``, the ``[[cases]]`` entry, the grid point;
a later layer wins, and setting ``material.couple`` replaces the material
parameters of the layers before it (as ``hipdyn run --couple`` does).

:func:`load_sweep` validates the file: an unknown key, a value of the wrong
type, an unknown name (friction law, couple, gait, ...) or a repeated value is
a :class:`~hipdyn.errors.CaseError` naming the key (and the closest known
one).  A combination that is physically impossible (it fails
:func:`hipdyn.validation.validate`) does not stop the sweep: that case is
recorded as failed with the reason, like a case that fails while running.

:func:`run_sweep` runs the cases on a Dask cluster, one result directory per
case under ``OUT/cases/``, and writes the sweep table (``sweep.parquet``,
``sweep.csv``), one plot per metric against each swept parameter
(``plots/*.png``) and ``index.html``.  A case whose directory is complete
with the same inputs is not run again.

The package: :mod:`hipdyn.sweep.spec` (the file format and its expansion),
:mod:`hipdyn.sweep.run` (running on Dask), :mod:`hipdyn.sweep.table` (table,
plots, index.html); everything public is importable from ``hipdyn.sweep``.
"""

from __future__ import annotations

from hipdyn.sweep.run import (
    SCHEDULER_TIMEOUT_S,
    SweepResult,
    dask_client,
    finished_row,
    run_sweep,
    run_sweep_case,
    warm_up_worker,
)
from hipdyn.sweep.spec import (
    CASES_DIR,
    GAIT_KEY,
    LEAD_COLUMNS,
    STATUS_COMPLETE,
    STATUS_FAILED,
    SWEEP_CASE_FILE,
    TOP_LEVEL_KEYS,
    Parameter,
    Sweep,
    SweepCase,
    case_name,
    check_value,
    gait_spec,
    load_sweep,
    parameter_keys,
    resolve_parameter,
    sweep_from_dict,
)
from hipdyn.sweep.table import (
    KEY_METRICS,
    UNPLOTTED,
    plot_metric,
    plotted_metrics,
    summary_columns,
    sweep_table,
    value_in_case,
    write_sweep_outputs,
    write_table,
)

__all__ = [
    "CASES_DIR",
    "GAIT_KEY",
    "KEY_METRICS",
    "LEAD_COLUMNS",
    "SCHEDULER_TIMEOUT_S",
    "STATUS_COMPLETE",
    "STATUS_FAILED",
    "SWEEP_CASE_FILE",
    "TOP_LEVEL_KEYS",
    "UNPLOTTED",
    "Parameter",
    "Sweep",
    "SweepCase",
    "SweepResult",
    "case_name",
    "check_value",
    "dask_client",
    "finished_row",
    "gait_spec",
    "load_sweep",
    "parameter_keys",
    "plot_metric",
    "plotted_metrics",
    "resolve_parameter",
    "run_sweep",
    "run_sweep_case",
    "summary_columns",
    "sweep_from_dict",
    "sweep_table",
    "value_in_case",
    "warm_up_worker",
    "write_sweep_outputs",
    "write_table",
]
