"""Closing the seam of a cycle cut out of a recording, without leaving the data's range.

A window cut from a trial (or a mean of strides) ends close to, but not
exactly at, the values it starts with.  Over the last ``w`` seconds of the
cycle every channel is cross-faded from the data ``x(t)`` to a *target*
``z(t)`` that arrives at the cycle's start with the start's value and slope:

    y(t) = (1 − h(s)) · x(t) + h(s) · z(t),   s = (t − (P − w)) / w,
    h(s) = 3 s² − 2 s³   (0 → 1 with zero end slopes).

The target is, in order of preference,

1. **the periodic extension**: the recorded data one period earlier,
   ``z(t) = x(t − P)`` — what the signal did just before the window began, so
   at ``t = P`` it is exactly the start's value and slope;
2. **the start tangent** when the recording holds no data before the window:
   ``z(t) = x(0) + x′(0) · (t − P)``.

Either target is clipped to the data's range ``[lo, hi]`` of the window, so
``y`` is a convex combination of two numbers inside the range and can never
leave it (the old C¹ Hermite correction could: a mismatched window once gave
−115.6° of flexion from data spanning −30.2…48.2°).  ``y`` is C¹ across the
seam unless the clip is active at the very end (a start outside the range,
impossible for recorded data).  The periodic cubic spline that a
:class:`~hipdyn.gait.cycle.GaitCycle` lays through the blended samples may
exceed the sample range between samples by a hair (``SPLINE_TOLERANCE`` of
the channel's range is what the tests allow).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: channel labels of a cycle's value columns (3 angles, 3 force components)
CHANNELS = ("flexion", "adduction", "rotation", "Fx", "Fy", "Fz")
#: share of a channel's range by which a cycle's spline may exceed its samples
SPLINE_TOLERANCE = 0.01
#: a periodic extension shorter than this share of the blend width is not used
MIN_EXTENSION_SHARE = 0.5


@dataclass(frozen=True)
class SeamBlend:
    """What closing the seam did.

    Attributes
    ----------
    method : {"periodic extension", "start tangent"}
        Target of the cross-fade (module docstring).
    width_s : float
        Length of the blend at the end of the cycle [s].
    period_s : float
        Cycle duration [s].
    lo, hi : numpy.ndarray, shape (6,)
        Range of the data in the window, per channel (rad for angles, N for
        forces).
    change : numpy.ndarray, shape (6,)
        Largest change the blend made to a sample, per channel (rad, N).
    mismatch : numpy.ndarray, shape (6,)
        End value minus start value of the data, per channel (rad, N).
    """

    method: str
    width_s: float
    period_s: float
    lo: np.ndarray
    hi: np.ndarray
    change: np.ndarray
    mismatch: np.ndarray

    def change_text(self, channels: str = "all") -> str:
        """``flexion 1.2°, ..., Fz 3.4 N``: the blend's size in report units.

        ``channels``: ``"all"``, ``"angles"`` or ``"force"`` (those that came from
        the blended recording).
        """
        parts = [f"{k} {v:.3g}{u}" for k, v, u in zip(CHANNELS, report_units(self.change),
                                                      _UNIT_MARKS, strict=True)]
        return ", ".join({"all": parts, "angles": parts[:3], "force": parts[3:]}[channels])

    def describe(self, channels: str = "all") -> str:
        """One line for reports (``channels`` as :meth:`change_text`)."""
        share = 100 * self.width_s / self.period_s
        return (f"{self.method}, last {self.width_s:.4g} s ({share:.1f} % of the cycle); "
                f"largest change: {self.change_text(channels)}")


_UNIT_MARKS = ("°", "°", "°", " N", " N", " N")


def report_units(values) -> np.ndarray:
    """Channel values (…, 6) in SI → degrees for the angles, N for forces."""
    out = np.array(values, dtype=float, copy=True)
    out[..., :3] = np.rad2deg(out[..., :3])
    return out


def close_seam(values: np.ndarray, step_s: float, width_s: float, start_slope: np.ndarray,
               extension: np.ndarray | None = None,
               data_range: tuple[np.ndarray, np.ndarray] | None = None,
               end_values: np.ndarray | None = None) -> tuple[np.ndarray, SeamBlend]:
    """Cross-fade the last ``width_s`` of a uniformly sampled cycle into its start.

    Parameters
    ----------
    values : numpy.ndarray, shape (n, 6)
        Samples at ``t_i = i · step_s``, ``i = 0 … n−1``; the period is ``n · step_s``.
    step_s : float
        Sample step [s].
    width_s : float
        Blend length [s], at most the period.
    start_slope : numpy.ndarray, shape (6,)
        d/dt of every channel at the start [unit/s] (the start tangent target).
    extension : numpy.ndarray, shape (m, 6), optional
        The periodic extension ``x(t − P)`` at the last ``m`` samples (``m``
        samples cover ``width_s``); when given it is the target, else the
        start tangent is.
    data_range : (numpy.ndarray, numpy.ndarray), optional
        ``(lo, hi)`` per channel; default the range of ``values``.
    end_values : numpy.ndarray, shape (6,), optional
        Data at ``t = P`` (for the reported mismatch); default the last sample.

    Returns
    -------
    blended : numpy.ndarray, shape (n, 6)
    blend : SeamBlend
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    period = n * step_s
    width = min(float(width_s), period)
    t = step_s * np.arange(n)
    lo, hi = data_range if data_range is not None else (values.min(axis=0), values.max(axis=0))
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    zone = t > period - width
    m = int(np.count_nonzero(zone))
    if extension is not None and np.asarray(extension).shape == (m, values.shape[1]):
        target, method = np.asarray(extension, dtype=float), "periodic extension"
    else:
        target = values[0] + np.asarray(start_slope, dtype=float) * (t[zone] - period)[:, None]
        method = "start tangent"
    target = np.clip(target, lo, hi)
    s = (t[zone] - (period - width)) / width if width > 0 else np.ones(m)
    h = (s * s * (3.0 - 2.0 * s))[:, None]
    out = values.copy()
    out[zone] = (1.0 - h) * values[zone] + h * target
    end = values[-1] if end_values is None else np.asarray(end_values, dtype=float)
    blend = SeamBlend(method, width, period, lo, hi, np.max(np.abs(out - values), axis=0),
                      end - values[0])
    return out, blend


def zone_times(n: int, step_s: float, width_s: float) -> np.ndarray:
    """Times [s] of the samples :func:`close_seam` blends (those after ``P − width``)."""
    t = step_s * np.arange(n)
    return t[t > n * step_s - min(float(width_s), n * step_s)]


def extension_width(available_s: float, width_s: float) -> float | None:
    """Blend width when only ``available_s`` of data precede the window, or None.

    The full ``width_s`` when that much data is there; the available length
    when it is at least :data:`MIN_EXTENSION_SHARE` of it; else None (use the
    start tangent over ``width_s``).
    """
    if not math.isfinite(available_s) or available_s <= 0:
        return None
    if available_s >= width_s:
        return width_s
    return available_s if available_s >= MIN_EXTENSION_SHARE * width_s else None


#: a cycle's seam is open when a channel jumps from its last sample to its first by more
#: than this many times its largest step between samples, and by more than
#: :data:`OPEN_SEAM_SHARE` of its range
OPEN_SEAM_STEPS = 3.0
OPEN_SEAM_SHARE = 0.1
#: ... and by more than this (angles [rad]; forces: this share of the peak load)
OPEN_SEAM_MIN_ANGLE_RAD = 0.01
OPEN_SEAM_MIN_FORCE_SHARE = 0.02
#: a cycle holds m copies of one when every varying channel, shifted by 1/m of the cycle,
#: differs from itself by less than this share of its RMS about the mean
REPEAT_SHARE = 0.15


def cycle_shape_warnings(name: str, angles_rad: np.ndarray, force_N: np.ndarray) -> list[str]:
    """Caveats about a cycle that does not look like one periodic gait cycle.

    * **An open seam**: a channel jumps from the last sample to the first by more than
      :data:`OPEN_SEAM_STEPS` times its largest step and :data:`OPEN_SEAM_SHARE` of its
      range (part of a cycle, or a trial cut off anywhere); the simulation wraps the
      samples round as one period, so the jump is a jerk every cycle.
    * **Several cycles in one**: every varying channel repeats itself after 1/2, 1/3 or
      1/4 of the period (two strides given as one cycle): each simulated cycle then
      counts two strides of sliding, and the per-cycle wear doubles.

    Parameters
    ----------
    name : str
        The gait's name, for the messages.
    angles_rad, force_N : numpy.ndarray, shape (n, 3)
        The cycle's samples, evenly spaced over one period.
    """
    values = np.hstack([np.asarray(angles_rad, dtype=float), np.asarray(force_N, dtype=float)])
    n = values.shape[0]
    out: list[str] = []
    if n < 4:
        return out
    span = np.ptp(values, axis=0)
    step = np.abs(np.diff(values, axis=0)).max(axis=0)
    wrap = np.abs(values[0] - values[-1])
    # a channel that barely moves (a force component drifting by millinewtons, an angle
    # by hundredths of a degree) has no seam worth a word, whatever its own range
    floor = np.array([OPEN_SEAM_MIN_ANGLE_RAD] * 3 + [OPEN_SEAM_MIN_FORCE_SHARE * max(
        float(np.linalg.norm(values[:, 3:], axis=1).max()), 1.0)] * 3)
    open_ = [k for k in range(values.shape[1])
             if span[k] > 0 and wrap[k] > max(OPEN_SEAM_STEPS * step[k],
                                              OPEN_SEAM_SHARE * span[k], floor[k])]
    if open_:
        k = max(open_, key=lambda j: wrap[j] / span[j])
        out.append(f"gait '{name}': the cycle does not close: {CHANNELS[k]} jumps by "
                   f"{100 * wrap[k] / span[k]:.0f} % of its range from the last sample to the "
                   f"first ({wrap[k] / step[k]:.0f} times its largest step between samples); "
                   "a gait input holds one whole cycle, heel strike to heel strike (or give "
                   "the trial with --window T0:T1 to cut and close one)")
    rms = np.sqrt(((values - values.mean(axis=0)) ** 2).mean(axis=0))
    varying = rms > 1e-9 * np.maximum(np.abs(values).max(axis=0), 1e-300)
    if varying.any():
        for m in (2, 3, 4):
            if n < 8 * m or n % m:
                continue
            shifted = np.roll(values, -n // m, axis=0)
            diff = np.sqrt(((values - shifted) ** 2).mean(axis=0))
            if np.all(diff[varying] < REPEAT_SHARE * rms[varying]):
                out.append(f"gait '{name}': the cycle repeats itself {m} times (every channel "
                           f"after 1/{m} of its {n} samples): it looks like {m} strides given "
                           f"as one cycle, which counts {m} strides of sliding and wear per "
                           "simulated cycle; give one stride (or --stride N of a trial)")
                break
    return out


#: the gait periods hipdyn runs [s]: slow walking and stair climbing take ~1.0–1.6 s, a
#: deep squat 2–6 s; a cycle outside this is a unit slip (milliseconds read as seconds,
#: or a period header off by a factor)
PERIOD_RANGE_S = (0.1, 60.0)


def period_problem(name: str, period_s: float) -> str | None:
    """Why a cycle of ``period_s`` seconds is not a gait cycle hipdyn runs, or None."""
    lo, hi = PERIOD_RANGE_S
    if lo <= period_s <= hi:
        return None
    return (f"gait '{name}': a cycle of {period_s:g} s; gait cycles last {lo:g}–{hi:g} s "
            "(walking ~1 s): check the unit of the time column (ms read as s?) or the period "
            "given")
