"""Built-in ISO 14242-1 walking cycle (hip wear simulator standard).

What the standard fixes and this module honours exactly:
1 Hz cycle; twin-peak (Paul-type) load of 3.0 kN maximum at 12 % and 50 % of the
cycle, 0.3 kN minimum through swing (62–100 %); flexion +25° / extension −18°;
abduction 7° / adduction 4°; inward rotation 2° / outward rotation 10°
(**2002 edition**; the 2014/2018 edition lists outward 11°: ``edition=2014``).

What it does not fix and hipdyn chooses [choice]: no tabulated points are
openly available, so each curve is a C²-smooth periodic interpolation between
its extremes with quintic smoothstep transitions (zero slope and curvature at
every key point, so extremes are exact and never overshot).  The mid-stance
load valley is 1.5 kN.  Key-point timings: flexion peak at 0 %, extension peak
at 52 %; adduction peak at 25 %, abduction peak at 70 %; inward-rotation peak at
12 %, outward-rotation peak at 62 %.

Frames: the load is fixed relative to the cup, along −y of the pelvis frame
(the cup pushes the head inferiorly, as with a vertical simulator load); the
angles follow hipdyn's Z–X′–Y″ sequence (flexion, adduction, internal
rotation), so the ISO abduction curve enters with a minus sign.
"""

from __future__ import annotations

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import GaitCycle

LOAD_PEAK_N = 3000.0
LOAD_SWING_N = 300.0
LOAD_VALLEY_N = 1500.0

_LOAD_KEYS = ((0.0, LOAD_SWING_N), (0.12, LOAD_PEAK_N), (0.31, LOAD_VALLEY_N),
              (0.50, LOAD_PEAK_N), (0.62, LOAD_SWING_N))
_FLEX_KEYS = ((0.0, 25.0), (0.52, -18.0))
_ABD_KEYS = ((0.25, -4.0), (0.70, 7.0))            # ISO: + abduction


def _rotation_keys(edition: int):
    outward = {2002: -10.0, 2014: -11.0, 2018: -11.0}.get(edition)
    if outward is None:
        raise GaitError(f"ISO 14242-1 edition {edition} unknown; use 2002 or 2014")
    return ((0.12, 2.0), (0.62, outward))           # + inward


def smooth_periodic(keys, phase: np.ndarray) -> np.ndarray:
    """C²-smooth periodic curve through key points with flat extremes.

    Parameters
    ----------
    keys : sequence of (phase, value)
        Increasing phases in [0, 1).
    phase : numpy.ndarray
        Phases at which to evaluate (any real; taken modulo 1).
    """
    p = np.array([k[0] for k in keys] + [keys[0][0] + 1.0])
    v = np.array([k[1] for k in keys] + [keys[0][1]])
    x = np.mod(phase - p[0], 1.0) + p[0]
    i = np.clip(np.searchsorted(p, x, side="right") - 1, 0, len(keys) - 1)
    s = (x - p[i]) / (p[i + 1] - p[i])
    step = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    return v[i] + (v[i + 1] - v[i]) * step


def load_waveform(phase) -> np.ndarray:
    """The ISO 14242-1 load magnitude [N] at ``phase`` (0 = heel strike, taken modulo 1).

    Parameters
    ----------
    phase : array_like, shape (n,)
        Share of the cycle.

    Returns
    -------
    numpy.ndarray, shape (n,)
        0.3 kN in swing, twin peaks of :data:`LOAD_PEAK_N` at 12 % and 50 %.
    """
    return smooth_periodic(_LOAD_KEYS, np.asarray(phase, dtype=float))


def iso14242_1(edition: int = 2002, period_s: float = 1.0, samples: int = 1000) -> GaitCycle:
    """The ISO 14242-1 walking cycle as a :class:`GaitCycle`.

    Parameters
    ----------
    edition : {2002, 2014}
        Standard edition (sets the outward-rotation extreme).
    period_s : float
        Cycle duration [s] (the standard runs at 1 Hz).
    samples : int
        Uniform samples per cycle.
    """
    phase = np.arange(samples) / samples
    flexion = smooth_periodic(_FLEX_KEYS, phase)
    adduction = -smooth_periodic(_ABD_KEYS, phase)
    rotation = smooth_periodic(_rotation_keys(edition), phase)
    load = load_waveform(phase)
    force = np.zeros((samples, 3))
    force[:, 1] = -load
    return GaitCycle(
        time_s=phase * period_s,
        angles_rad=np.deg2rad(np.column_stack([flexion, adduction, rotation])),
        force_N=force,
        period_s=period_s,
        force_frame="pelvis",
        name=f"ISO 14242-1:{edition} walking",
        source=f"hipdyn reconstruction of ISO 14242-1:{edition} (extremes and timings only)",
        grid_points=samples,
    )


BUILTIN = {
    "iso14242-1": lambda period_s=1.0: iso14242_1(2002, period_s),
    "iso14242-1:2002": lambda period_s=1.0: iso14242_1(2002, period_s),
    "iso14242-1:2014": lambda period_s=1.0: iso14242_1(2014, period_s),
}
