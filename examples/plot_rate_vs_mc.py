"""Wear rate against cycles for finished runs: the long-horizon plot of docs/worn_contact.md.

Reads ``wear_history.csv`` of each result directory given and draws, against the
cycles completed (Mc, logarithmic), the cup's and the head's linear wear rate
[µm/Mc] and the total volumetric rate [mm³/Mc] of every geometry update; the
updates that re-ran the dynamics on the worn geometry are marked.  The figure in
the docs compares the founding case over 20 Mc frictionless and with friction::

    hipdyn run --mc 20 --out runs/friction
    hipdyn run --mc 20 --friction none --out runs/frictionless
    python examples/plot_rate_vs_mc.py runs/frictionless runs/friction \\
        --labels frictionless "friction 0.1/0.065" --out docs/img/rate_vs_mc.png

A directory that holds no ``wear_history.csv`` (a run still going, or a
``--no-wear`` run) is named on one line and the script exits with 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from hipdyn.atomic import atomic_target

#: (column of wear_history.csv, axis label)
PANELS = (
    ("linear_rate_cup_um_per_Mc", "cup linear rate [µm/Mc]"),
    ("linear_rate_head_um_per_Mc", "head linear rate [µm/Mc]"),
    ("volumetric_rate_total_mm3_per_Mc", "total volumetric rate [mm³/Mc]"),
)


def read_history(folder: Path) -> pd.DataFrame:
    """The run's per-update history, with the total volumetric rate added."""
    path = folder / "wear_history.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no wear history (is the run finished, with wear?)")
    h = pd.read_csv(path)
    h["volumetric_rate_total_mm3_per_Mc"] = (h["volumetric_rate_cup_mm3_per_Mc"]
                                              + h["volumetric_rate_head_mm3_per_Mc"])
    return h


def plot(histories: list[tuple[str, pd.DataFrame]], out: Path) -> Path:
    """Three stacked panels of rate against the update's end (Mc); re-runs marked."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 8.0), layout="constrained")
    axes = fig.subplots(len(PANELS), 1, sharex=True)
    for label, h in histories:
        # a rate holds over its update: draw it as a step from the update's start to its end
        start = h["Mc"] - h["interval_Mc"]
        rerun = h["dynamics_rerun"].astype(bool)
        for ax, (column, _) in zip(axes, PANELS, strict=True):
            line, = ax.step(start, h[column], where="post", label=label)
            ax.plot(start[rerun], h[column][rerun], "o", ms=3, color=line.get_color())
    for ax, (_, name) in zip(axes, PANELS, strict=True):
        ax.set_xscale("log")
        ax.set_ylabel(name)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(title="dots: dynamics re-run on the worn geometry")
    axes[-1].set_xlabel("cycles completed at the update's start [Mc]")
    with atomic_target(out) as tmp:
        fig.savefig(tmp, dpi=110)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="result directories")
    ap.add_argument("--labels", nargs="+", help="one legend label per run (default: names)")
    ap.add_argument("--out", type=Path, default=Path("rate_vs_mc.png"), help="PNG to write")
    args = ap.parse_args(argv)
    labels = args.labels or [p.name for p in args.runs]
    if len(labels) != len(args.runs):
        print(f"plot_rate_vs_mc: error: {len(labels)} labels for {len(args.runs)} runs",
              file=sys.stderr)
        return 2
    try:
        histories = [(lab, read_history(p)) for lab, p in zip(labels, args.runs, strict=True)]
    except (FileNotFoundError, KeyError, pd.errors.ParserError) as exc:
        print(f"plot_rate_vs_mc: error: {exc}", file=sys.stderr)
        return 2
    print(plot(histories, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
