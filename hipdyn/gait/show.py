"""``hipdyn gait show``: what a gait input holds, as text and optionally as a plot."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.csv_writer import atomic_target
from hipdyn.gait.cycle import ANGLE_NAMES, GaitCycle
from hipdyn.gait.options import PreparedGait, prepare_gait
from hipdyn.gait.seam import report_units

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
    prepared = prepare_gait(args, allow_angles_only=True)
    print("\n".join(describe(prepared.cycle, prepared.has_force, prepared)))
    from hipdyn.gait.seam import cycle_shape_warnings, period_problem

    cycle = prepared.cycle
    problem = period_problem(cycle.name, cycle.period_s)
    if problem is not None:     # shown, so the user sees what is wrong, but not runnable
        print(f"warning        {problem}; 'hipdyn run' refuses this cycle")
    for line in cycle_shape_warnings(cycle.name, cycle.angles_rad, cycle.force_N):
        print(f"warning        {line}")
    # the neck against the default cup's rim over this motion (founding-case cup)
    from hipdyn.impingement import impingement_lines

    print("\n".join(impingement_lines(prepared.cycle)))
    if plot is not None:
        from hipdyn.named_output import check_target, record

        written = plot_cycle(prepared.cycle, check_target(plot, "--plot", GaitError),
                             prepared.has_force, prepared)
        record(written)
        print(f"plot           {written}")
    return 0


def _sampled(cycle: GaitCycle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, cycle.period_s, SHOW_SAMPLES, endpoint=False)
    ang, _, _, force = cycle.evaluate(t)
    return t, np.rad2deg(ang), force


def describe(cycle: GaitCycle, has_force: bool = True,
             prepared: PreparedGait | None = None) -> list[str]:
    """The lines :func:`gait_show` prints.

    With ``prepared`` (a cycle cut from a trial) the strides, the seam blend and
    the data's own ranges are reported next to the cycle's.
    """
    t, ang, force = _sampled(cycle)
    step = np.diff(np.r_[cycle.time_s, cycle.period_s])
    rate = 1.0 / float(np.median(step))
    uniform = np.ptp(step) <= 1e-6 * float(np.median(step))
    bw = None if cycle.body_mass_kg is None else cycle.body_weight_N()
    blend = prepared.blend if prepared is not None else None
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
    if prepared is not None and prepared.strides is not None:
        lines += _stride_lines(prepared)
    blended = prepared.blended if prepared is not None else "all"
    if blend is not None and blended == "all" and not has_force:
        blended = "angles"
    if blend is not None:
        whose = {"all": "", "angles": " (of the angle recording)",
                 "force": " (of the load recording)"}[prepared.blended]
        lines.append(f"seam blend     {blend.describe(blended)}{whose}")
    lo = hi = change = None
    if blend is not None:
        lo, hi, change = report_units(blend.lo), report_units(blend.hi), report_units(blend.change)
    if has_force:
        lines.append(f"force frame    {FRAME_TEXT[cycle.force_frame]}; force on the femoral head")
        mag = np.linalg.norm(force, axis=1)
        k = int(np.argmax(mag))
        lines.append(f"force |F|      peak {_force(mag[k], bw)} at {t[k]:.4g} s "
                     f"({100 * t[k] / cycle.period_s:.1f} % of the cycle), min "
                     f"{_force(mag.min(), bw)}")
        for j, axis in enumerate("xyz"):
            line = (f"  F{axis}           min {_force(force[:, j].min(), bw)}, max "
                    f"{_force(force[:, j].max(), bw)}")
            if blend is not None and blended != "angles":
                line += (f"; data {lo[3 + j]:.1f}…{hi[3 + j]:.1f} N, blend changed it by at "
                         f"most {change[3 + j]:.1f} N")
            lines.append(line)
    else:
        lines.append("force          none (angles only)")
    if blend is None or blended == "force":
        lines.append(f"angles [deg]   {'min':>8} {'max':>8} {'range':>8}")
        for j, name in enumerate(ANGLE_NAMES):
            a, b = ang[:, j].min(), ang[:, j].max()
            lines.append(f"  {name:<12} {a:8.2f} {b:8.2f} {b - a:8.2f}")
        return lines
    what = "mean" if prepared.strides is not None and prepared.stride is None else "data"
    lines.append(f"angles [deg]   {what + ' min':>9} {what + ' max':>9} {'range':>8} "
                 f"{'cycle min':>9} {'cycle max':>9} {'blend Δ':>8}")
    for j, name in enumerate(ANGLE_NAMES):
        lines.append(f"  {name:<12} {lo[j]:9.2f} {hi[j]:9.2f} {hi[j] - lo[j]:8.2f} "
                     f"{ang[:, j].min():9.2f} {ang[:, j].max():9.2f} {change[j]:8.3f}")
    return lines


def _stride_lines(prepared: PreparedGait) -> list[str]:
    st = prepared.strides
    d = st.durations_s
    shown = ", ".join(f"{x:.3f}" for x in d[:20]) + (", ..." if d.size > 20 else "")
    spread = f" ± {np.std(d, ddof=1):.3f}" if d.size > 1 else ""
    lines = [f"strides        {len(st)} strides ({st.detected_by})",
             f"  durations    {shown} s (mean {np.mean(d):.4g}{spread} s)"]
    if prepared.stride is not None:
        t0, t1 = st.windows[prepared.stride - 1]
        lines.append(f"  used         stride {prepared.stride}: {t0:.4g}–{t1:.4g} s")
    else:
        lines.append(f"  used         the mean of all {len(st)} (time-normalised, "
                     "ensemble-averaged)")
    return lines


def _force(value: float, bw: float | None) -> str:
    return f"{value:.1f} N" + ("" if bw is None else f" ({100 * value / bw:.1f} %BW)")


def _check_plot_target(path: str) -> None:
    target = Path(path)
    if target.suffix.casefold() not in PLOT_FORMATS:
        raise GaitError(f"--plot {path}: unknown image type '{target.suffix}'; use a name "
                        f"ending in {', '.join(PLOT_FORMATS)}")
    from hipdyn.named_output import check_target

    check_target(path, "--plot", GaitError)


def plot_cycle(cycle: GaitCycle, path: str | os.PathLike, has_force: bool = True,
               prepared: PreparedGait | None = None) -> Path:
    """Draw force components and angles over one cycle into ``path``, atomically.

    Parameters
    ----------
    cycle : GaitCycle
    path : str or path-like
        Image file (.png, .pdf or .svg), written via a temporary file and a rename.
    has_force : bool
        Draw the force panel.
    prepared : PreparedGait, optional
        With a stride-to-stride SD (a mean cycle): drawn as a ±1 SD band.

    Returns
    -------
    pathlib.Path
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    target = Path(path)
    _check_plot_target(str(target))
    t, ang, force = _sampled(cycle)
    sd = prepared.sd if prepared is not None else None
    band_t = np.r_[cycle.time_s, cycle.period_s]
    if sd is not None:
        # the SD is sampled on the mean's phase grid, which need not be the cycle's
        ph = np.arange(sd.shape[0] + 1) / sd.shape[0]
        closed = np.vstack([sd, sd[:1]])
        sd = report_units(np.column_stack([np.interp(band_t / cycle.period_s, ph, closed[:, k])
                                           for k in range(closed.shape[1])]))
        mean = report_units(np.hstack([*cycle.evaluate(band_t)[::3]]))
    fig = Figure(figsize=(8, 6.5 if has_force else 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if has_force else 1, 1, sharex=True, squeeze=False)[:, 0]
    if has_force:
        ax = axes[0]
        for j, axis in enumerate("xyz"):
            line, = ax.plot(t, force[:, j], label=f"F{axis}")
            if sd is not None:
                ax.fill_between(band_t, mean[:, 3 + j] - sd[:, 3 + j],
                                mean[:, 3 + j] + sd[:, 3 + j], color=line.get_color(),
                                alpha=0.2, lw=0)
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
        line, = ax.plot(t, ang[:, j], label=name)
        if sd is not None:
            ax.fill_between(band_t, mean[:, j] - sd[:, j], mean[:, j] + sd[:, j],
                            color=line.get_color(), alpha=0.2, lw=0)
    ax.set_ylabel("angle [deg]")
    ax.set_xlabel("time in cycle [s]")
    ax.legend(loc="upper right", ncols=3, fontsize="small")
    ax.grid(alpha=0.3)
    title = f"{cycle.name} (Z-X'-Y'' flexion, adduction, internal rotation)"
    if sd is not None:
        title += "\nmean over strides, band ±1 SD stride to stride"
    axes[0].set_title(title, fontsize="medium")
    with atomic_target(target) as tmp:
        fig.savefig(tmp, format=target.suffix.lstrip(".").casefold(), dpi=120)
    return target
