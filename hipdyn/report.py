"""Compare result directories: metric tables, plots and a self-contained HTML report.

The functions here take :class:`~hipdyn.results.Results` (or result directory
paths, which are loaded with :func:`hipdyn.load_results`) and build

* :func:`summary_table` – the numeric summary metrics of several cases side by
  side (one row per metric, units in the row names, one column per case);
* :func:`compare_table` – the same plus, for every case after the first, its
  difference to and ratio with the first case (the reference);
* :func:`parameter_table` – the case parameters (``section.key``, SI units in
  the names) in which the cases differ;
* figures (:func:`plot_cycle`, :func:`plot_tracks`, :func:`plot_wear_history`,
  :func:`plot_wear_maps`) and :func:`write_html_report`, which embeds them as
  base64 PNG in one HTML file that needs nothing else to display.

Figures are built on :class:`matplotlib.figure.Figure` directly, without
pyplot, so nothing here touches a GUI backend or global figure state (safe in
a headless process or a Dask worker).
"""

from __future__ import annotations

import base64
import html
import logging
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hipdyn.atomic import write_text_atomic
from hipdyn.errors import ResultsError
from hipdyn.report_figures import (
    figure_png,
    plot_cycle,
    plot_tracks,
    plot_wear_history,
    plot_wear_maps,
)
from hipdyn.results import Results, load_results

log = logging.getLogger("hipdyn")

#: metrics shown first, in this order; any other numeric summary entry follows
PREFERRED_METRICS = (
    "volumetric_wear_total_mm3_per_Mc",
    "volumetric_wear_cup_mm3_per_Mc",
    "volumetric_wear_head_mm3_per_Mc",
    "linear_wear_cup_um_per_Mc",
    "linear_wear_head_um_per_Mc",
    "peak_contact_force_N",
    "peak_contact_pressure_MPa",
    "max_penetration_um",
    "sliding_distance_mm_per_cycle",
    "peak_friction_force_N",
    "max_slip_speed_mm_s",
    "track_length_head_mm",
    "track_length_cup_mm",
    "track_extent_head_deg",
    "track_extent_cup_deg",
    "mc_predicted",
    "cycles_simulated",
    "wall_time_s",
    "rhs_evaluations",
)

#: summary entries that describe the case and are not already in case.toml (friction_law,
#: couple, mode and path are): shown with the parameters
TEXT_FIELDS = ("gait", "hipdyn_version")

#: tolerance when deciding whether two float parameters are equal
_REL_TOL = 1e-12


# ---- loading ---------------------------------------------------------------------------

def as_results(items: Sequence[Results | str | Path]) -> list[Results]:
    """Load every item that is a path; keep the ones that are already :class:`Results`.

    Raises
    ------
    ResultsError
        If a directory is missing or has no summary (message names it).
    """
    return [item if isinstance(item, Results) else load_results(item) for item in items]


def case_labels(results: Sequence[Results]) -> list[str]:
    """Short, unique column labels: the directory names, or the full paths if those clash."""
    names = [r.path.name or str(r.path) for r in results]
    if len(set(names)) == len(names):
        return names
    paths = [str(r.path) for r in results]
    if len(set(paths)) == len(paths):
        return paths
    # the same directory given twice: number the repeats so the columns stay distinct
    return [f"{p} ({k + 1})" for k, p in enumerate(paths)]


def _check_labels(labels: Sequence[str] | None, results: Sequence[Results]) -> list[str]:
    if labels is None:
        return case_labels(results)
    labels = [str(x) for x in labels]
    if len(labels) != len(results):
        raise ResultsError(f"{len(labels)} labels for {len(results)} result directories; "
                           "give one label per directory")
    if len(set(labels)) != len(labels):
        raise ResultsError(f"labels must be unique, got {', '.join(labels)}")
    return labels


# ---- tables ----------------------------------------------------------------------------

def is_number(value) -> bool:
    """True for int and float values (and their numpy kinds), False for bool and the rest."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_))


def metric_names(summaries: Sequence[dict]) -> list[str]:
    """Numeric summary keys of all ``summaries``: :data:`PREFERRED_METRICS` first.

    Parameters
    ----------
    summaries : sequence of mapping
        Summary dictionaries (``summary.json`` content) or pandas Series.

    Returns
    -------
    list of str
        Keys whose value is a number in at least one summary; units are in the
        names (``_N``, ``_um_per_Mc``, ...).
    """
    seen: dict[str, None] = {}
    for summary in summaries:
        for key, value in summary.items():
            if is_number(value):
                seen.setdefault(key, None)
    first = [k for k in PREFERRED_METRICS if k in seen]
    return first + [k for k in seen if k not in PREFERRED_METRICS]


def summary_table(results: Sequence[Results | str | Path],
                  labels: Sequence[str] | None = None):
    """Numeric summary metrics of several cases side by side.

    Parameters
    ----------
    results : sequence of Results or path
        Result directories (loaded if given as paths).
    labels : sequence of str, optional
        Column labels; default :func:`case_labels`.

    Returns
    -------
    pandas.DataFrame
        Index ``metric`` (the summary keys, units in the names), one float
        column per case; NaN where a case lacks the metric (e.g. no wear).
    """
    import pandas as pd

    results = as_results(results)
    labels = _check_labels(labels, results)
    summaries = [r.summary for r in results]
    metrics = metric_names(summaries)
    data = {label: [_float(s.get(m)) for m in metrics] for label, s in zip(labels, summaries,
                                                                           strict=True)}
    table = pd.DataFrame(data, index=pd.Index(metrics, name="metric"))
    return table


def _float(value) -> float:
    return float(value) if is_number(value) else math.nan


def compare_table(results: Sequence[Results | str | Path],
                  labels: Sequence[str] | None = None):
    """Summary metrics side by side with differences and ratios to the first case.

    Parameters
    ----------
    results : sequence of Results or path
        One or more result directories; the first is the reference.
    labels : sequence of str, optional
        Column labels; default :func:`case_labels`.

    Returns
    -------
    pandas.DataFrame
        Index ``metric`` (units in the names).  Columns: one per case with its
        value, then for every later case ``"<label> - <ref>"`` (difference, in
        the metric's unit) and ``"<label> / <ref>"`` (ratio, dimensionless;
        NaN where the reference value is 0 or missing).
    """
    table = summary_table(results, labels)
    ref = table.columns[0]
    ref_values = table[ref]
    nonzero = ref_values.where(ref_values != 0)
    for label in table.columns[1:len(results)]:
        table[f"{label} - {ref}"] = table[label] - ref_values
    for label in table.columns[1:len(results)]:
        table[f"{label} / {ref}"] = table[label] / nonzero
    return table


def parameter_table(results: Sequence[Results | str | Path],
                    labels: Sequence[str] | None = None, *, only_differing: bool = True):
    """Case parameters of several cases side by side.

    Parameters
    ----------
    results : sequence of Results or path
    labels : sequence of str, optional
    only_differing : bool
        Keep only the parameters whose values are not all equal.

    Returns
    -------
    pandas.DataFrame
        Index ``parameter``: ``section.key`` from ``case.toml`` (SI units in
        the names) and the descriptive summary fields (:data:`TEXT_FIELDS`);
        one object column per case.
    """
    import pandas as pd

    results = as_results(results)
    labels = _check_labels(labels, results)
    flat = []
    for r in results:
        row = {f"{sec}.{key}": value for sec, values in r.case.items()
               if isinstance(values, dict) for key, value in values.items()}
        row.update({k: r.summary[k] for k in TEXT_FIELDS if k in r.summary})
        flat.append(row)
    keys = list(dict.fromkeys(k for row in flat for k in row))
    rows = {}
    for key in keys:
        values = [row.get(key) for row in flat]
        if only_differing and _all_equal(values):
            continue
        rows[key] = [_display(v) for v in values]
    return pd.DataFrame.from_dict(rows, orient="index", columns=labels).rename_axis("parameter")


def _display(value):
    if isinstance(value, list):
        return ", ".join(str(v) for v in value)
    return "" if value is None else value


def _all_equal(values: list) -> bool:
    first = values[0]
    for v in values[1:]:
        if is_number(first) and is_number(v):
            if not math.isclose(first, v, rel_tol=_REL_TOL, abs_tol=0.0):
                return False
        elif v != first:
            return False
    return True


def format_table(table, digits: int = 5) -> str:
    """Fixed-width text of a table for the terminal (``digits`` significant digits)."""
    return table.to_string(float_format=lambda x: f"{x:.{digits}g}", na_rep="-")


def write_table_csv(table, path: str | Path, index_label: str = "metric") -> Path:
    """Write a table as UTF-8 CSV, atomically; the header row carries the units.

    Parameters
    ----------
    table : pandas.DataFrame
    path : path
    index_label : str
        Header of the index column.

    Returns
    -------
    Path
    """
    path = Path(path)
    write_text_atomic(path, table.to_csv(index_label=index_label, float_format="%.10g"))
    return path


# ---- HTML ------------------------------------------------------------------------------

_CSS = """
body { font-family: sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; font-size: 0.85em; margin-bottom: 1.5em; }
th, td { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }
th { background: #f0f0f0; }
td:first-child, th:first-child { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; margin-bottom: 1em; }
.note { color: #555; font-size: 0.9em; }
"""


def html_page(title: str, body: str) -> str:
    """A complete HTML5 document with hipdyn's inline style sheet (no external files)."""
    return (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            f"<h1>{html.escape(title)}</h1>\n{body}\n</body>\n</html>\n")


def html_table(table, digits: int = 5) -> str:
    """HTML of a DataFrame with ``digits`` significant digits for floats."""
    return table.to_html(float_format=lambda x: f"{x:.{digits}g}", na_rep="–", border=0)


def _png_tag(fig, alt: str) -> str:
    data = base64.b64encode(figure_png(fig)).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def write_html_report(results: Sequence[Results | str | Path], path: str | Path,
                      labels: Sequence[str] | None = None, title: str = "hipdyn comparison"
                      ) -> Path:
    """Write a self-contained HTML comparison of several cases.

    The page holds the parameters in which the cases differ, the metric table
    of :func:`compare_table`, and the figures (contact force and slip speed,
    contact tracks, cumulative wear, wear maps) embedded as base64 PNG; it
    references no other file and no network resource.

    Parameters
    ----------
    results : sequence of Results or path
        The first case is the reference for differences and ratios.
    path : path
        Output file (written atomically).
    labels : sequence of str, optional
    title : str

    Returns
    -------
    Path
    """
    results = as_results(results)
    labels = _check_labels(labels, results)
    params = parameter_table(results, labels)
    table = compare_table(results, labels)
    sources = "".join(f"<li><b>{html.escape(label)}</b>: {html.escape(str(r.path))}</li>"
                      for label, r in zip(labels, results, strict=True))
    parts = [f"<p class=\"note\">Reference case: <b>{html.escape(labels[0])}</b>. Differences "
             "are in the metric's unit (named in the row), ratios are dimensionless; "
             "Mc = 10⁶ gait cycles.</p>", f"<ul>{sources}</ul>",
             "<h2>Parameters that differ</h2>",
             html_table(params) if len(params) else "<p>None: the cases have the same inputs.</p>",
             "<h2>Metrics</h2>", html_table(table)]
    figures = (
        ("Contact force and slip speed over the gait cycle", plot_cycle),
        ("Contact tracks", plot_tracks),
        ("Wear against cycles (wear_history.csv)", plot_wear_history),
        ("Wear maps", plot_wear_maps),
    )
    for heading, make in figures:
        fig = make(results, labels)
        if fig is None:
            parts.append(f"<h2>{html.escape(heading)}</h2><p>No wear was computed.</p>")
            continue
        parts.append(f"<h2>{html.escape(heading)}</h2>{_png_tag(fig, heading)}")
    path = Path(path)
    write_text_atomic(path, html_page(title, "\n".join(parts)))
    log.info("comparison report written to %s", path)
    return path
