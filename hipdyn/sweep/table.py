"""The sweep table, its plots and index.html."""


from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

from hipdyn.atomic import write_bytes_atomic, write_text_atomic
from hipdyn.params import (
    Case,
)
from hipdyn.report import is_number, metric_names
from hipdyn.resultdir import write_parquet_atomic
from hipdyn.sweep.spec import (
    CASES_DIR,
    GAIT_KEY,
    LEAD_COLUMNS,
    STATUS_COMPLETE,
    STATUS_FAILED,
    Sweep,
    _same,
    _value_text,
    resolve_parameter,
)

log = logging.getLogger("hipdyn")


# ---- the table -------------------------------------------------------------------------

def sweep_table(sweep: Sweep, rows: dict[str, dict]):
    """One row per case: name, status, error, reused, swept parameters, metrics.

    Parameters
    ----------
    sweep : Sweep
    rows : dict
        Case name -> row dict (summary entries of complete cases).

    Returns
    -------
    pandas.DataFrame
        Columns ``case``, ``status`` ("complete", "failed" or "pending"),
        ``error``, ``reused`` (complete from an earlier run), the swept
        parameters as written in SWEEP.toml (units in their names), every
        numeric summary metric (units in the names: ``_um_per_Mc``,
        ``_mm3_per_Mc``, ``_N``, ...), ``case_wall_time_s`` and ``result_dir``
        (relative to the sweep directory).  Rows follow the sweep order.
    """
    import pandas as pd

    present = [rows[c.name] for c in sweep.cases if c.name in rows]
    metrics = [m for m in metric_names(present) if m != "case_wall_time_s"]
    records = []
    for sc in sweep.cases:
        row = rows.get(sc.name, {"status": "pending"})
        rec = {"case": sc.name, "status": row.get("status", "pending"),
               "error": row.get("error", ""), "reused": bool(row.get("reused", False))}
        rec.update({k: sc.params[k] if k in sc.params else value_in_case(sc.case, k)
                    for k in sweep.keys})
        rec.update({m: row.get(m) if is_number(row.get(m)) else math.nan for m in metrics})
        rec["case_wall_time_s"] = row.get("case_wall_time_s", math.nan)
        rec["result_dir"] = f"{CASES_DIR}/{sc.name}"
        records.append(rec)
    table = pd.DataFrame.from_records(records)
    for key in sweep.keys:
        table[key] = _uniform_column(table[key])
    return table


def value_in_case(case: Case | None, key: str) -> Any:
    """The value of a sweep parameter in ``case``, in the unit its key names.

    Used for the table cells of parameters a ``[[cases]]`` entry does not set
    (they hold the base value).  None when ``case`` is None.
    """
    if case is None:
        return None
    param = resolve_parameter(key, "sweep table")
    if param.section == GAIT_KEY:
        return case.gait.file or case.gait.name
    value = getattr(getattr(case, param.section), param.field)
    if isinstance(value, float) and param.factor != 1.0:
        # 12 significant digits undo the round trip through SI (5e-05 / 1e-06 = 50.000...01)
        return float(f"{value / param.factor:.12g}")
    return list(value) if isinstance(value, tuple) else value


def _uniform_column(column):
    """Parquet needs one type per column: mixed values (e.g. numbers and text) become text."""
    values = [v for v in column if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if all(is_number(v) for v in values) or all(isinstance(v, str) for v in values) or all(
            isinstance(v, bool) for v in values):
        return column
    return column.map(lambda v: "" if v is None else (
        ", ".join(map(str, v)) if isinstance(v, list) else str(v)))


def write_table(table, out: Path) -> dict[str, Path]:
    """Write ``sweep.parquet`` and ``sweep.csv`` atomically; return their paths."""
    files = {"parquet": out / "sweep.parquet", "csv": out / "sweep.csv"}
    frame = table.copy()
    for col in frame.columns:
        if frame[col].map(lambda v: isinstance(v, list)).any():
            frame[col] = frame[col].map(lambda v: ", ".join(map(str, v))
                                        if isinstance(v, list) else v)
    write_parquet_atomic(files["parquet"], frame)
    write_text_atomic(files["csv"], frame.to_csv(index=False, float_format="%.10g"))
    return files


# ---- plots and index -------------------------------------------------------------------

#: table columns without a plot: solver bookkeeping (rhs_evaluations and wall_time_s,
#: the cost of a case, are plotted)
UNPLOTTED = ("steps_accepted", "steps_rejected", "case_wall_time_s")


def plotted_metrics(sweep: Sweep, table) -> tuple[list[str], dict[str, float]]:
    """Metrics worth a plot (varying over the complete cases) and the constant ones.

    Returns
    -------
    varying : list of str
    constant : dict
        Metric -> its single value.
    """
    done = table[table["status"] == STATUS_COMPLETE]
    skip = {*LEAD_COLUMNS, *sweep.keys, *UNPLOTTED, "result_dir"}
    varying, constant = [], {}
    for col in table.columns:
        if col in skip:
            continue
        values = done[col].dropna().to_numpy(dtype=float)
        if len(values) == 0:
            continue
        if len(values) > 1 and not all(_same(float(v), float(values[0])) for v in values):
            varying.append(col)
        else:
            constant[col] = float(values[0])
    return varying, constant


def plot_metric(table, metric: str, keys: tuple[str, ...]):
    """One metric against each swept parameter, one line per combination of the others.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep table (complete cases are plotted).
    metric : str
    keys : tuple of str
        Swept parameters (one panel each).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from hipdyn.report_figures import colour

    done = table[table["status"] == STATUS_COMPLETE]
    width = 4.6 * len(keys)
    # fixed margins: a layout engine would double the drawing time of each plot
    fig = Figure(figsize=(width, 3.8), dpi=100)
    fig.subplots_adjust(left=0.85 / width, right=1 - 0.15 / width, bottom=0.15, top=0.95,
                        wspace=0.85 / 4.6 * 1.2)
    axes = fig.subplots(1, len(keys), squeeze=False)[0]
    for ax, key in zip(axes, keys, strict=True):
        others = [k for k in keys if k != key]
        order = list(dict.fromkeys(v for v in table[key] if _present(v)))
        numeric = all(is_number(v) for v in order)
        groups = done.groupby(others, dropna=False, sort=False) if others else [((), done)]
        for k, (group_key, group) in enumerate(groups):
            group = group[group[key].map(_present)]
            if numeric:
                group = group.sort_values(key)
                x = group[key].to_numpy(dtype=float)
            else:
                x = [order.index(v) for v in group[key]]
            label = ", ".join(f"{o} = {_value_text(v)}" for o, v in
                              zip(others, group_key if isinstance(group_key, tuple)
                                  else (group_key,), strict=False))
            ax.plot(x, group[metric].to_numpy(dtype=float), "-o", ms=4, color=colour(k),
                    label=label or None)
        if not numeric:
            ax.set_xticks(range(len(order)), [_value_text(v) for v in order],
                          rotation=20 if len(order) > 3 else 0)
            ax.set_xlim(-0.5, len(order) - 0.5)  # room for the outer tick labels
        ax.set_xlabel(key)
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
        if others and len(ax.get_lines()) > 1:
            ax.legend(fontsize="x-small", loc="best")
    return fig


def _present(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def write_sweep_outputs(sweep: Sweep, table, out: Path, *, plots: bool = True) -> dict:
    """Write the table, the plots (``plots/METRIC.png``) and ``index.html``.

    Returns
    -------
    dict
        ``csv``, ``parquet``, ``index`` and ``plots`` paths.
    """
    from hipdyn.report_figures import figure_png

    files = write_table(table, out)
    figures: list[tuple[str, str]] = []
    varying, constant = plotted_metrics(sweep, table)
    if plots and sweep.keys:
        for metric in varying:
            name = f"plots/{metric}.png"
            write_bytes_atomic(out / name, figure_png(plot_metric(table, metric, sweep.keys)))
            figures.append((metric, name))
    # plots of an earlier run whose metric no longer varies would contradict the index
    current = {out / name for _, name in figures}
    for old in (out / "plots").glob("*.png"):
        if old not in current:
            old.unlink()
    files["plots"] = out / "plots"
    files["index"] = out / "index.html"
    write_text_atomic(files["index"], _index_html(sweep, table, figures, constant))
    return files


#: metrics shown in the index table and the command-line summary
KEY_METRICS = ("volumetric_wear_total_mm3_per_Mc", "linear_wear_cup_um_per_Mc",
               "linear_wear_head_um_per_Mc", "peak_contact_pressure_MPa", "max_penetration_um",
               "sliding_distance_mm_per_cycle", "wall_time_s")


def summary_columns(sweep: Sweep, table) -> list[str]:
    """Columns of the short sweep summary: case, status, swept parameters, key metrics."""
    cols = ["case", "status", *sweep.keys, *(m for m in KEY_METRICS if m in table.columns)]
    return cols


def _index_html(sweep: Sweep, table, figures: list[tuple[str, str]],
                constant: dict[str, float]) -> str:
    import html

    from hipdyn.report import html_page, html_table

    n_failed = int((table["status"] == STATUS_FAILED).sum())
    parts = [f"<p>{len(table)} cases, {int((table['status'] == STATUS_COMPLETE).sum())} "
             f"complete, {n_failed} failed. Full table (all metrics, units in the column "
             "names; Mc = 10⁶ gait cycles): <a href=\"sweep.csv\">sweep.csv</a>, "
             "<a href=\"sweep.parquet\">sweep.parquet</a>; result directories under "
             f"<code>{CASES_DIR}/</code>.</p>"]
    if sweep.description:
        parts.insert(0, f"<p>{html.escape(sweep.description)}</p>")
    short = table[summary_columns(sweep, table)].set_index("case")
    parts += ["<h2>Cases</h2>", html_table(short)]
    failed = table[table["status"] == STATUS_FAILED]
    if len(failed):
        parts += ["<h2>Failed cases</h2>",
                  html_table(failed[["case", "error"]].set_index("case"))]
    if figures:
        parts.append("<h2>Metrics against the swept parameters</h2>")
        parts += [f'<h3>{html.escape(m)}</h3><img alt="{html.escape(m)}" src="{html.escape(f)}">'
                  for m, f in figures]
    if constant:
        items = "".join(f"<li>{html.escape(k)} = {v:.6g}</li>" for k, v in constant.items())
        parts += ["<h2>Metrics equal in every complete case</h2>", f"<ul>{items}</ul>"]
    if sweep.source:
        parts += ["<h2>Sweep file</h2>", f"<pre>{html.escape(sweep.source)}</pre>"]
    return html_page(f"hipdyn sweep: {sweep.name}", "\n".join(parts))
