"""``hipdyn gait show``: what a gait input holds, as text and optionally as a plot."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import ANGLE_NAMES, GaitCycle
from hipdyn.gait.options import gait_from_args
from hipdyn.gait.readers import atomic_target

#: evaluation points per cycle for peaks, ranges and the plot
SHOW_SAMPLES = 4000
FRAME_TEXT = {
    "pelvis": "pelvis (x anterior, y superior, z lateral; right hip)",
    "femur": "femur (x anterior, y superior, z lateral; moves with the femur)",
}
ROTATION_TEXT = ("flexion, adduction, internal rotation as intrinsic Z-X'-Y'' "
                 "(R = Rz(flexion) Rx(adduction) Ry(rotation) maps femur to pelvis)")
PLOT_FORMATS = (".png", ".pdf", ".svg")


def add_gait_show_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``gait show`` beyond the gait input ones (``--plot``)."""
    parser.add_argument("--plot", metavar="FILE",
                        help="also draw force components and angles over the cycle "
                             f"({', '.join(PLOT_FORMATS)})")


def gait_show(args: argparse.Namespace) -> int:
    """Print duration, sample rate, force peaks, angle ranges and frames of the gait input.

    Parameters
    ----------
    args : argparse.Namespace
        Gait input options (angles alone allowed) and ``plot``.

    Returns
    -------
    int
        0 on success; bad input raises :class:`GaitError`.
    """
    plot = getattr(args, "plot", None)
    if plot is not None:
        _check_plot_target(plot)
    cycle = gait_from_args(args, allow_angles_only=True)
    has_force = not (getattr(args, "angles", None) and not getattr(args, "forces", None))
    print("\n".join(describe(cycle, has_force)))
    if plot is not None:
        written = plot_cycle(cycle, plot, has_force)
        print(f"plot           {written}")
    return 0


def _sampled(cycle: GaitCycle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, cycle.period_s, SHOW_SAMPLES, endpoint=False)
    ang, _, _, force = cycle.evaluate(t)
    return t, np.rad2deg(ang), force


def describe(cycle: GaitCycle, has_force: bool = True) -> list[str]:
    """The lines :func:`gait_show` prints."""
    t, ang, force = _sampled(cycle)
    step = np.diff(np.r_[cycle.time_s, cycle.period_s])
    rate = 1.0 / float(np.median(step))
    uniform = np.ptp(step) <= 1e-6 * float(np.median(step))
    bw = None if cycle.body_mass_kg is None else cycle.body_weight_N()
    lines = [
        f"gait           {cycle.name}",
        f"source         {cycle.source}",
        f"duration       {cycle.period_s:.4g} s ({1.0 / cycle.period_s:.4g} cycles/s)",
        f"samples        {cycle.time_s.size}, {rate:.4g} Hz"
        + ("" if uniform else f" (irregular: steps {step.min() * 1e3:.4g}–"
                              f"{step.max() * 1e3:.4g} ms)"),
        f"rotations      {ROTATION_TEXT}",
        "body mass      " + ("unknown (give --body-mass KG for %BW)" if bw is None
                              else f"{cycle.body_mass_kg:g} kg (BW {bw:.1f} N)"),
    ]
    if has_force:
        lines.append(f"force frame    {FRAME_TEXT[cycle.force_frame]}; force on the femoral head")
        mag = np.linalg.norm(force, axis=1)
        k = int(np.argmax(mag))
        lines.append(f"force |F|      peak {_force(mag[k], bw)} at {t[k]:.4g} s "
                     f"({100 * t[k] / cycle.period_s:.1f} % of the cycle), min "
                     f"{_force(mag.min(), bw)}")
        for j, axis in enumerate("xyz"):
            lines.append(f"  F{axis}           min {_force(force[:, j].min(), bw)}, max "
                         f"{_force(force[:, j].max(), bw)}")
    else:
        lines.append("force          none (angles only)")
    lines.append(f"angles [deg]   {'min':>8} {'max':>8} {'range':>8}")
    for j, name in enumerate(ANGLE_NAMES):
        lo, hi = ang[:, j].min(), ang[:, j].max()
        lines.append(f"  {name:<12} {lo:8.2f} {hi:8.2f} {hi - lo:8.2f}")
    return lines


def _force(value: float, bw: float | None) -> str:
    return f"{value:.1f} N" + ("" if bw is None else f" ({100 * value / bw:.1f} %BW)")


def _check_plot_target(path: str) -> None:
    target = Path(path)
    if target.suffix.casefold() not in PLOT_FORMATS:
        raise GaitError(f"--plot {path}: unknown image type '{target.suffix}'; use a name "
                        f"ending in {', '.join(PLOT_FORMATS)}")
    if not (target.parent if str(target.parent) else Path(".")).is_dir():
        raise GaitError(f"--plot {path}: folder '{target.parent}' does not exist; create it "
                        "or choose another path")


def plot_cycle(cycle: GaitCycle, path: str | os.PathLike, has_force: bool = True) -> Path:
    """Draw force components and angles over one cycle into ``path``, atomically.

    Parameters
    ----------
    cycle : GaitCycle
    path : str or path-like
        Image file (.png, .pdf or .svg), written via a temporary file and a rename.
    has_force : bool
        Draw the force panel.

    Returns
    -------
    pathlib.Path
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    target = Path(path)
    _check_plot_target(str(target))
    t, ang, force = _sampled(cycle)
    fig = Figure(figsize=(8, 6.5 if has_force else 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if has_force else 1, 1, sharex=True, squeeze=False)[:, 0]
    if has_force:
        ax = axes[0]
        for j, axis in enumerate("xyz"):
            ax.plot(t, force[:, j], label=f"F{axis}")
        ax.plot(t, np.linalg.norm(force, axis=1), "k", lw=1.5, label="|F|")
        ax.set_ylabel(f"force on head, {cycle.force_frame} frame [N]")
        ax.legend(loc="upper right", ncols=4, fontsize="small")
        ax.grid(alpha=0.3)
        if cycle.body_mass_kg is not None:
            bw = cycle.body_weight_N()
            ax.secondary_yaxis("right", functions=(lambda f: 100 * f / bw,
                                                   lambda p: p * bw / 100)).set_ylabel("[%BW]")
    ax = axes[-1]
    for j, name in enumerate(ANGLE_NAMES):
        ax.plot(t, ang[:, j], label=name)
    ax.set_ylabel("angle [deg]")
    ax.set_xlabel("time in cycle [s]")
    ax.legend(loc="upper right", ncols=3, fontsize="small")
    ax.grid(alpha=0.3)
    axes[0].set_title(f"{cycle.name} (Z-X'-Y'' flexion, adduction, internal rotation)",
                      fontsize="medium")
    with atomic_target(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".").casefold(), dpi=120)
    return target
