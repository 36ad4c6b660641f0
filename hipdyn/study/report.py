"""A study's tables (``study.parquet``/``.csv``, ``indices.csv``, ``percentiles.csv``),
its ``study.json`` and its self-contained HTML report (``study.html``)."""

from __future__ import annotations

import base64
import html
import math

import numpy as np

from hipdyn.study.design import PERCENTILES, analyse, percentiles
from hipdyn.sweep.spec import STATUS_COMPLETE

__all__ = ["DRIVER_SHARE", "LEAD_COLUMNS", "drivers", "drivers_text", "indices_figure",
           "outputs_figure", "study_table", "write_study_outputs"]

#: columns of study.csv before the inputs
LEAD_COLUMNS = ("row", "sample", "status", "error", "reused")
#: what each design's index columns mean, for the report
_MEANING = {
    "sobol": "S1 (first-order) and ST (total) Sobol indices; _conf is the half-width of the "
             "bootstrap confidence interval",
    "morris": "Morris µ* (mean absolute elementary effect), its bootstrap confidence half-width "
              "µ*_conf, µ (signed mean) and σ (spread: interactions or non-linearity); effects "
              "are in the output's unit per unit of the input's probability scale (0 to 1)",
    "lhs": "Spearman rank correlation of each output with each input",
}
_BLOCK = {"sobol": "Saltelli blocks", "morris": "trajectories", "lhs": "samples"}
#: the index that ranks the inputs, its confidence half-width column and its label
_RANK = {"sobol": ("ST", "ST_conf", "ST"), "morris": ("mu_star", "mu_star_conf", "µ*"),
         "lhs": ("spearman_rho", None, "Spearman ρ")}
#: an input drives an output when its ranking index is at least this share of the
#: largest one and its confidence interval excludes 0 (|ρ| at least this for LHS)
DRIVER_SHARE = 0.25


def drivers(study, indices) -> dict[str, list[dict]]:
    """The inputs that drive each output, largest first: ranking index (ST, µ* or |ρ|)
    at least :data:`DRIVER_SHARE` of the output's largest, and, where the design gives a
    bootstrap interval, the index above its half-width.  ``{output: [{input, index, conf,
    sign}]}`` (sign of µ or ρ where the design has one, else 0)."""
    col, conf, _ = _RANK[study.design]
    out = {}
    for name in study.outputs:
        part = indices[indices["output"] == name]
        value = part[col].to_numpy(dtype=float)
        size = np.abs(value)
        if not np.isfinite(size).any() or np.nanmax(size) <= 0.0:
            out[name] = []
            continue
        half = part[conf].to_numpy(dtype=float) if conf else np.zeros(len(part))
        keep = (size >= DRIVER_SHARE * np.nanmax(size)) & (size > np.nan_to_num(half))
        if study.design == "lhs":
            keep &= size >= DRIVER_SHARE
        signed = (part["mu"].to_numpy(dtype=float) if study.design == "morris"
                  else value if study.design == "lhs" else np.zeros(len(part)))
        order = np.argsort(-np.nan_to_num(size))
        out[name] = [{"input": str(part["input"].iloc[k]), "index": float(value[k]),
                      "conf": float(half[k]), "sign": float(np.sign(signed[k]))}
                     for k in order if keep[k]]
    return out


def drivers_text(study, found: dict[str, list[dict]]) -> list[str]:
    """One line per output naming its drivers (``output: input (µ* 6.4 ± 0.5, +), ...``)."""
    _, conf, label = _RANK[study.design]
    lines = []
    for name, rows in found.items():
        named = ", ".join(
            f"{r['input']} ({label} {r['index']:.3g}"
            + (f" ± {r['conf']:.2g}" if conf else "")
            + {1.0: ", +", -1.0: ", −"}.get(r["sign"], "") + ")" for r in rows)
        lines.append(f"{name}: {named or 'no input stands out'}")
    return lines


def study_table(study, samples, results: dict, reused: set):
    """One row per design row: its sample key, status, error, reuse, inputs and outputs.

    Input columns are the input keys as written (units in the names); output columns
    the summary keys (units in the names); ``wall_time_s`` is the sample's time.
    """
    import pandas as pd

    records = []
    for s in samples:
        r = results.get(s.key, {"status": "pending", "error": "", "outputs": {}})
        rec = {"row": s.index, "sample": s.key, "status": r["status"],
               "error": r.get("error", ""), "reused": s.key in reused}
        rec.update(s.values)
        outputs = r.get("outputs", {}) if r["status"] == STATUS_COMPLETE else {}
        rec.update({o: float(outputs[o]) if o in outputs else math.nan for o in study.outputs})
        rec["wall_time_s"] = float(r.get("wall_time_s") or math.nan)
        records.append(rec)
    return pd.DataFrame.from_records(records)


def _png(fig, alt: str) -> str:
    from hipdyn.report_figures import figure_png

    data = base64.b64encode(figure_png(fig)).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def indices_figure(study, indices):
    """Tornado charts: per output, the inputs' indices as horizontal bars, largest on top.

    Sobol: S1 and ST with their intervals; Morris: µ* with its interval and σ; LHS:
    Spearman ρ.  Returns a matplotlib Figure (None when no index could be computed).
    """
    from matplotlib.figure import Figure

    from hipdyn.report_figures import colour

    outputs = [o for o in study.outputs if indices[indices["output"] == o].iloc[:, 4:]
               .notna().any().any()]
    if not outputs:
        return None
    d = len(study.inputs)
    height = 0.9 + 0.32 * d
    fig = Figure(figsize=(7.5, height * len(outputs)), dpi=100)
    fig.subplots_adjust(left=0.38, right=0.97, top=1 - 0.45 / (height * len(outputs)),
                        bottom=0.55 / (height * len(outputs)), hspace=0.9 / height)
    axes = fig.subplots(len(outputs), 1, squeeze=False)[:, 0]
    pairs = {"sobol": (("S1", "S1_conf", "S1"), ("ST", "ST_conf", "ST")),
             "morris": (("mu_star", "mu_star_conf", "µ*"), ("sigma", None, "σ")),
             "lhs": (("spearman_rho", None, "Spearman ρ"),)}[study.design]
    for ax, name in zip(axes, outputs, strict=True):
        part = indices[indices["output"] == name].copy()
        part = part.sort_values(pairs[-1][0] if study.design != "lhs" else pairs[0][0],
                                key=lambda c: c.abs(), na_position="first")
        y = np.arange(len(part))
        width = 0.8 / len(pairs)
        for k, (col, conf, label) in enumerate(pairs):
            err = part[conf].to_numpy(dtype=float) if conf else None
            ax.barh(y + (k - (len(pairs) - 1) / 2) * width, part[col].to_numpy(dtype=float),
                    height=width, xerr=err, color=colour(k), label=label, capsize=2)
        ax.set_yticks(y, part["input"].tolist(), fontsize="small")
        ax.axvline(0.0, color="0.3", lw=0.8)
        rows = part["blocks_used"].iloc[0]
        ax.set_title(f"{name} ({rows} {_BLOCK[study.design]})", fontsize="medium")
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize="x-small", loc="lower right")
    return fig


def outputs_figure(study, table):
    """Histograms of every output over the complete samples (a Figure, or None)."""
    from matplotlib.figure import Figure

    done = table[table["status"] == STATUS_COMPLETE]
    if done.empty:
        return None
    n = len(study.outputs)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.6 * cols, 3.3 * rows), dpi=100)
    fig.subplots_adjust(left=0.12 / cols * 1.5, right=0.97, bottom=0.5 / (3.3 * rows) + 0.05,
                        top=0.95, wspace=0.3, hspace=0.55)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, name in zip(axes, study.outputs, strict=False):
        v = done[name].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        ax.hist(v, bins=max(5, min(30, int(np.sqrt(len(v))) + 1)), color="#4477aa",
                edgecolor="white")
        for q in (5, 50, 95):
            ax.axvline(np.percentile(v, q), color="0.2", lw=0.8, ls="--" if q != 50 else "-")
        ax.set_xlabel(name, fontsize="small")
        ax.set_ylabel("samples")
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig


def write_study_outputs(study, samples, X, results: dict, reused: set, writer, *,
                        plots: bool = True, wall_time_s: float = math.nan):
    """Analyse and write every result file through ``writer`` (a ResultDir: atomic writes
    entered in the study's manifest).

    Returns
    -------
    files : dict of str -> Path
    table, indices, percentiles : pandas.DataFrame
    """
    import pandas as pd

    table = study_table(study, samples, results, reused)
    Y = {o: table[o].to_numpy(dtype=float) for o in study.outputs}
    indices = pd.DataFrame(analyse(study, X, Y))
    pct = pd.DataFrame(percentiles(Y))
    files = {
        "parquet": writer.write_parquet("study.parquet", _parquet_ready(table)),
        "csv": writer.write_text("study.csv", table.to_csv(index=False, float_format="%.10g")),
        "indices": writer.write_text("indices.csv",
                                     indices.to_csv(index=False, float_format="%.6g")),
        "percentiles": writer.write_text("percentiles.csv",
                                         pct.to_csv(index=False, float_format="%.6g")),
    }
    failed = table[table["status"] != STATUS_COMPLETE]
    distinct_failed = failed.drop_duplicates("sample")
    summary = {
        "name": study.name, "design": study.design, "samples": study.samples,
        "inputs": {i.key: i.distribution.describe() for i in study.inputs},
        "outputs": list(study.outputs), "seed": study.seed, "rows": len(table),
        "distinct_samples": int(table["sample"].nunique()),
        "reused_samples": len(reused), "failed_rows": len(failed),
        "failed_samples": [{"sample": r["sample"], "error": r["error"]}
                           for _, r in distinct_failed.iterrows()],
        "failure_rule": f"{_BLOCK[study.design]} holding a failed sample are dropped whole",
        "wall_time_s": wall_time_s,
        "sample_time_total_s": float(np.nansum(table.drop_duplicates("sample")["wall_time_s"])),
        "indices": indices.to_dict(orient="records"),
        "drivers": drivers(study, indices),
        "percentiles": pct.to_dict(orient="records"),
    }
    files["json"] = writer.write_json("study.json", summary)
    files["html"] = writer.write_text("study.html", _html(study, table, indices, pct, summary,
                                                          plots))
    return files, table, indices, pct


def _parquet_ready(table):
    """Parquet wants one type per column: a choice input mixing text and numbers is text."""
    frame = table.copy()
    for col in frame.columns:
        kinds = {type(v) for v in frame[col]}
        if len(kinds - {int, float}) and len(kinds) > 1:
            frame[col] = frame[col].map(str)
    return frame


def _html(study, table, indices, pct, summary: dict, plots: bool) -> str:
    from hipdyn.report import html_page, html_table

    n_rows, n_failed = len(table), summary["failed_rows"]
    block = _BLOCK[study.design]
    parts = []
    if study.description:
        parts.append(f"<p>{html.escape(study.description)}</p>")
    parts.append(
        f"<p>Design <b>{html.escape(study.design)}</b>, {study.samples} "
        f"{html.escape(block if study.design != 'sobol' else 'base samples')}: {n_rows} rows, "
        f"{summary['distinct_samples']} distinct samples ({summary['reused_samples']} reused "
        f"from an earlier run), <b>{n_failed} rows failed</b>. Rule for failures: "
        f"{html.escape(summary['failure_rule'])}; each index says on how many {block} it "
        "rests. Per-sample table: <a href=\"study.csv\">study.csv</a>, "
        "<a href=\"study.parquet\">study.parquet</a>; indices: "
        "<a href=\"indices.csv\">indices.csv</a>.</p>")
    inputs = "".join(f"<li><code>{html.escape(k)}</code>: {html.escape(v)}</li>"
                     for k, v in summary["inputs"].items())
    lines = "".join(f"<li>{html.escape(t)}</li>"
                    for t in drivers_text(study, summary["drivers"]))
    parts += ["<h2>Inputs</h2>", f"<ul>{inputs}</ul>", "<h2>What drives each output</h2>",
              "<p class=\"note\">Inputs whose ranking index is at least "
              f"{DRIVER_SHARE:.0%} of the output's largest and above its bootstrap "
              "half-width, largest first (sign: the output grows (+) or falls (−) with the "
              "input).</p>", f"<ul>{lines}</ul>", "<h2>Sensitivity indices</h2>",
              f"<p class=\"note\">{html.escape(_MEANING[study.design])}.</p>"]
    if plots:
        fig = indices_figure(study, indices)
        parts.append(_png(fig, "sensitivity indices") if fig is not None
                     else "<p>No index could be computed (too few complete blocks, or "
                          "constant outputs).</p>")
    parts.append(html_table(indices.set_index(["output", "input"]), 3))
    parts += ["<h2>Output distributions</h2>",
              "<p class=\"note\">Over the complete rows; percentiles "
              f"{', '.join(map(str, PERCENTILES))}. A Morris design's points lie on its grid "
              "and a Saltelli design's rows mix two base samples, so only a Latin hypercube "
              "gives an unbiased distribution.</p>", html_table(pct.set_index("output"), 4)]
    if plots:
        fig = outputs_figure(study, table)
        if fig is not None:
            parts.append(_png(fig, "output histograms"))
    if n_failed:
        failed = table[table["status"] != STATUS_COMPLETE].drop_duplicates("sample")
        parts += ["<h2>Failed samples</h2>",
                  html_table(failed[["sample", "error", *study.keys]].set_index("sample"))]
    if study.source:
        parts += ["<h2>Study file</h2>", f"<pre>{html.escape(study.source)}</pre>"]
    return html_page(f"hipdyn study: {study.name}", "\n".join(parts))
