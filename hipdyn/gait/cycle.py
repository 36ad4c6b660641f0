"""The gait cycle: hip angles and hip contact force over one periodic cycle.

Conventions (hipdyn's, stated once here and in the README)
----------------------------------------------------------
* Pelvis / cup frame: x anterior, y superior, z lateral, for a **right** hip
  (the OpenSim/ISB pelvis frame).  Left hips are mirrored into it by readers.
* Femur frame: origin at the head centre, coincides with the pelvis frame when
  all three angles are zero (shaft along −y).
* Angles, in this order: flexion (+ flexion), adduction (+ adduction),
  rotation (+ internal), applied as the intrinsic sequence Z–X′–Y″:
  ``R = Rz(flexion) · Rx(adduction) · Ry(rotation)`` maps femur coordinates to
  pelvis coordinates.  This is the OpenSim hip CustomJoint order and the ISB
  (Wu et al. 2002) joint coordinate system.
* Force: the hip contact force acting **on the femoral head** (exerted by the
  cup), in N, given either in the pelvis frame or in the femur frame
  (``force_frame``).  This is the quantity OrthoLoad and OpenSim's
  JointReaction ``hip_r_on_femur_r`` report.  The simulation applies its
  negative, the load that presses the head into the cup.

A cycle is stored as a periodic cubic spline on a uniform grid; Python
evaluation (:meth:`GaitCycle.evaluate`) and the compiled hot loop
(:meth:`GaitCycle.spline_table`) use the very same piecewise cubics.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # scipy's interpolate costs ~0.5 s to import: only where it is used
    from scipy.interpolate import CubicSpline
    from scipy.spatial.transform import Rotation

from hipdyn.errors import GaitError
from hipdyn.gait.seam import SeamBlend, close_seam, extension_width, zone_times

ANGLE_NAMES = ("flexion", "adduction", "rotation")
FORCE_FRAMES = ("pelvis", "femur")
#: scipy's name for the intrinsic Z-X'-Y'' sequence used by hipdyn
EULER_SEQUENCE = "ZXY"
#: standard gravity [m/s²] used for body weight (%BW ↔ N); 72.6 kg -> 712.0 N
STANDARD_GRAVITY_M_PER_S2 = 9.80665
#: default share of the cycle over which :meth:`GaitTrial.to_cycle` blends the end mismatch
BLEND_FRACTION = 0.1
#: most uniform samples :meth:`GaitTrial.to_cycle` makes of one window
MAX_CYCLE_SAMPLES = 1_000_000

log = logging.getLogger("hipdyn")


@dataclass
class GaitCycle:
    """One periodic gait cycle.

    Parameters
    ----------
    time_s : numpy.ndarray, shape (n,)
        Strictly increasing sample times within one cycle, starting at 0 and
        ending before ``period_s``.
    angles_rad : numpy.ndarray, shape (n, 3)
        Flexion, adduction, internal rotation [rad].
    force_N : numpy.ndarray, shape (n, 3)
        Hip contact force on the head [N] in ``force_frame``.
    period_s : float
        Cycle duration [s]; the sample at ``period_s`` is the one at 0.
    force_frame : {"pelvis", "femur"}
        Frame of ``force_N``.
    name : str
        Label used in reports.
    source : str
        Where the data came from.
    body_mass_kg : float or None
        Patient body mass, when known (for %BW reporting).
    grid_points : int
        Number of uniform intervals of the stored spline.
    """

    time_s: np.ndarray
    angles_rad: np.ndarray
    force_N: np.ndarray
    period_s: float
    force_frame: str = "pelvis"
    name: str = "gait"
    source: str = ""
    body_mass_kg: float | None = None
    grid_points: int = 1000
    _spline: CubicSpline = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        t = np.asarray(self.time_s, dtype=float)
        ang = np.asarray(self.angles_rad, dtype=float)
        frc = np.asarray(self.force_N, dtype=float)
        if self.force_frame not in FORCE_FRAMES:
            raise GaitError(f"{self.name}: force frame '{self.force_frame}' is not one of "
                            f"{FORCE_FRAMES}")
        if t.ndim != 1 or t.size < 4:
            raise GaitError(f"{self.name}: a gait cycle needs at least 4 samples, got {t.size}")
        if ang.shape != (t.size, 3) or frc.shape != (t.size, 3):
            raise GaitError(f"{self.name}: angles and forces must have shape ({t.size}, 3)")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(ang)) and np.all(np.isfinite(frc))):
            raise GaitError(f"{self.name}: gait samples contain NaN or inf")
        if np.any(np.diff(t) <= 0):
            raise GaitError(f"{self.name}: sample times must be strictly increasing")
        if not (self.period_s > t[-1] - t[0]):
            raise GaitError(f"{self.name}: period {self.period_s} s must exceed the sampled span")
        t = t - t[0]
        values = np.hstack([ang, frc])
        # Periodic spline on the raw samples, then the canonical uniform-grid spline.
        raw = CubicSpline(np.r_[t, self.period_s], np.vstack([values, values[:1]]),
                          bc_type="periodic")
        grid = np.linspace(0.0, self.period_s, self.grid_points + 1)
        on_grid = raw(grid[:-1])
        self._spline = CubicSpline(grid, np.vstack([on_grid, on_grid[:1]]), bc_type="periodic")
        self.time_s, self.angles_rad, self.force_N = t, ang, frc

    # -- evaluation ------------------------------------------------------------------

    def _phase(self, t) -> np.ndarray:
        return np.mod(np.asarray(t, dtype=float), self.period_s)

    def evaluate(self, t):
        """Angles, their first two derivatives, and the force at times ``t``.

        Returns
        -------
        angles, rates, accelerations : numpy.ndarray, shape t.shape + (3,)
            [rad], [rad/s], [rad/s²].
        force : numpy.ndarray, shape t.shape + (3,)
            Contact force on the head [N] in :attr:`force_frame`.
        """
        ph = self._phase(t)
        v0, v1, v2 = self._spline(ph), self._spline(ph, 1), self._spline(ph, 2)
        return v0[..., :3], v1[..., :3], v2[..., :3], v0[..., 3:]

    def rotation(self, t) -> Rotation:
        """Femur orientation in the pelvis frame at times ``t``."""
        from scipy.spatial.transform import Rotation

        ang = self.evaluate(t)[0]
        return Rotation.from_euler(EULER_SEQUENCE, np.asarray(ang).reshape(-1, 3))

    def force_in_pelvis(self, t) -> np.ndarray:
        """Contact force on the head in the pelvis frame [N], shape (..., 3)."""
        t = np.asarray(t, dtype=float)
        force = self.evaluate(t)[3]
        if self.force_frame == "pelvis":
            return force
        return self.rotation(t).apply(force.reshape(-1, 3)).reshape(force.shape)

    def spline_table(self) -> tuple[np.ndarray, float]:
        """Coefficients for compiled evaluation.

        Returns
        -------
        coef : numpy.ndarray, shape (grid_points, 6, 4)
            Per interval and channel (3 angles, 3 force components) the cubic's
            coefficients, highest power first, in the local time since the
            interval start [s].
        dt : float
            Interval length [s].
        """
        coef = np.ascontiguousarray(self._spline.c.transpose(1, 2, 0))
        return coef, self.period_s / self.grid_points

    # -- derived cycles --------------------------------------------------------------

    def resampled(self, n: int) -> GaitCycle:
        """The same cycle sampled at ``n`` uniform times."""
        t = np.linspace(0.0, self.period_s, n, endpoint=False)
        ang, _, _, frc = self.evaluate(t)
        return GaitCycle(t, ang, frc, self.period_s, self.force_frame, self.name, self.source,
                         self.body_mass_kg, self.grid_points)

    def scaled(self, force_factor: float, name: str | None = None) -> GaitCycle:
        """The same motion with the force multiplied by ``force_factor``."""
        return GaitCycle(self.time_s, self.angles_rad, self.force_N * force_factor,
                         self.period_s, self.force_frame, name or self.name, self.source,
                         self.body_mass_kg, self.grid_points)

    def peak_force_N(self, n: int = 4000) -> float:
        """Largest |F| over the cycle, on a fine uniform sampling [N]."""
        t = np.linspace(0.0, self.period_s, n, endpoint=False)
        return float(np.max(np.linalg.norm(self.evaluate(t)[3], axis=-1)))

    # -- frames, body weight, time scale (additions for gait input) -----------------

    def force_in_femur(self, t) -> np.ndarray:
        """Contact force on the head in the femur frame [N], shape t.shape + (3,)."""
        t = np.asarray(t, dtype=float)
        force = self.evaluate(t)[3]
        if self.force_frame == "femur":
            return force
        return self.rotation(t).inv().apply(force.reshape(-1, 3)).reshape(force.shape)

    def body_weight_N(self) -> float:
        """Body weight m·g [N]; raises :class:`GaitError` when the body mass is unknown."""
        if self.body_mass_kg is None:
            raise GaitError(f"{self.name}: body mass unknown, so %BW cannot be computed; "
                            "give it (--body-mass KG or '# body_mass_kg:' in the CSV)")
        return body_weight_N(self.body_mass_kg, self.name)

    def peak_force_bw(self, n: int = 4000) -> float:
        """Largest |F| over the cycle in %BW (needs :attr:`body_mass_kg`)."""
        return 100.0 * self.peak_force_N(n) / self.body_weight_N()

    def with_body_mass(self, body_mass_kg: float | None) -> GaitCycle:
        """The same cycle (same forces in N) labelled with another body mass [kg]."""
        if body_mass_kg is not None:
            body_weight_N(body_mass_kg, self.name)
        return dataclasses.replace(self, body_mass_kg=body_mass_kg)

    def rescaled_to_body_mass(self, body_mass_kg: float) -> GaitCycle:
        """The same %BW load for a patient of ``body_mass_kg`` [kg].

        Forces are multiplied by ``body_mass_kg / self.body_mass_kg``.
        """
        factor = body_weight_N(body_mass_kg, self.name) / self.body_weight_N()
        return dataclasses.replace(self, force_N=self.force_N * factor,
                                   body_mass_kg=body_mass_kg)

    def with_period(self, period_s: float) -> GaitCycle:
        """The same cycle run at another duration [s] (time axis stretched).

        Angles and forces are unchanged at each phase; angular rates scale by
        ``self.period_s / period_s``.
        """
        if not (math.isfinite(period_s) and period_s > 0):
            raise GaitError(f"{self.name}: period {period_s} s must be a positive number")
        factor = period_s / self.period_s
        return dataclasses.replace(self, time_s=self.time_s * factor, period_s=period_s)

    @classmethod
    def from_trial(cls, trial: GaitTrial, t0: float | None = None, t1: float | None = None,
                   blend_fraction: float = BLEND_FRACTION) -> GaitCycle:
        """One periodic cycle cut from ``trial`` between ``t0`` and ``t1`` [s].

        See :meth:`GaitTrial.to_cycle`.
        """
        return trial.to_cycle(t0, t1, blend_fraction)


# -- body weight --------------------------------------------------------------------


def plausible_body_mass(body_mass_kg: float) -> bool:
    """Whether a number [kg] can be a patient's body mass (finite, above 0, below a tonne)."""
    return math.isfinite(body_mass_kg) and 0.0 < body_mass_kg < 1000.0


def body_weight_N(body_mass_kg: float, where: str = "gait") -> float:
    """Body weight m·g [N] of a body mass [kg], with standard gravity.

    Raises :class:`GaitError` (naming ``where``) unless the mass is a positive
    finite number.
    """
    mass = float(body_mass_kg)
    if not plausible_body_mass(mass):
        raise GaitError(f"{where}: body mass {body_mass_kg!r} kg is not a plausible mass; "
                        "give the patient's mass in kg (e.g. 72.6)")
    return mass * STANDARD_GRAVITY_M_PER_S2


def percent_bw_to_newton(values, body_mass_kg: float) -> np.ndarray:
    """Forces in %BW → N for a patient of ``body_mass_kg`` [kg] (any shape)."""
    return np.asarray(values, dtype=float) * (body_weight_N(body_mass_kg) / 100.0)


def newton_to_percent_bw(values, body_mass_kg: float) -> np.ndarray:
    """Forces in N → %BW for a patient of ``body_mass_kg`` [kg] (any shape)."""
    return np.asarray(values, dtype=float) * (100.0 / body_weight_N(body_mass_kg))


# -- frames -------------------------------------------------------------------------


def femur_to_pelvis(angles_rad, vectors) -> np.ndarray:
    """Express femur-frame vectors in the pelvis frame.

    Parameters
    ----------
    angles_rad : array_like, shape (3,) or (n, 3)
        Flexion, adduction, internal rotation [rad] (hipdyn's Z–X′–Y″).
    vectors : array_like, shape (3,) or (n, 3)
        Vectors in femur coordinates.

    Returns
    -------
    numpy.ndarray, shape of ``vectors`` (broadcast against ``angles_rad``)
        ``R(angles) · v``.
    """
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler(EULER_SEQUENCE, angles_rad).apply(vectors)


def pelvis_to_femur(angles_rad, vectors) -> np.ndarray:
    """Inverse of :func:`femur_to_pelvis`: ``R(angles)ᵀ · v``; same shapes."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler(EULER_SEQUENCE, angles_rad).inv().apply(vectors)


def mirror_left_to_right(vectors) -> np.ndarray:
    """Mirror left-hip vectors into hipdyn's right-hip frame: (x, y, z) → (x, y, −z).

    The sagittal-plane reflection ``S = diag(1, 1, −1)`` of a frame whose z
    points to the subject's right (OpenSim pelvis/femur frames).  It is its own
    inverse.  Rotations mirror as ``S R S``; for the OpenSim left hip, whose
    adduction and rotation axes are already negated, ``S R_left S`` equals
    hipdyn's ``R`` of the *same* coordinate values, so angles pass unchanged.
    """
    out = np.array(vectors, dtype=float, copy=True)
    out[..., 2] *= -1.0
    return out


# -- trials: non-periodic recordings, and cutting one cycle out of them -------------------


@dataclass
class GaitTrial:
    """A recorded, non-periodic stretch of gait (e.g. an OpenSim trial).

    Parameters
    ----------
    time_s : numpy.ndarray, shape (n,)
        Strictly increasing sample times [s] (any origin, steps may be irregular).
    angles_rad : numpy.ndarray, shape (n, 3)
        Flexion, adduction, internal rotation [rad].
    force_N : numpy.ndarray, shape (n, 3)
        Contact force on the head [N] in ``force_frame``.
    force_frame : {"pelvis", "femur"}
        Frame of ``force_N``.
    name : str
        Label (readers use the file names) that prefixes error messages.
    source : str
        Where the data came from.
    body_mass_kg : float or None
        Patient body mass [kg], when known.
    """

    time_s: np.ndarray
    angles_rad: np.ndarray
    force_N: np.ndarray
    force_frame: str = "pelvis"
    name: str = "trial"
    source: str = ""
    body_mass_kg: float | None = None

    def __post_init__(self) -> None:
        self.time_s = np.asarray(self.time_s, dtype=float)
        self.angles_rad = np.asarray(self.angles_rad, dtype=float)
        self.force_N = np.asarray(self.force_N, dtype=float)
        n = self.time_s.size
        if self.force_frame not in FORCE_FRAMES:
            raise GaitError(f"{self.name}: force frame '{self.force_frame}' is not one of "
                            f"{FORCE_FRAMES}")
        if self.time_s.ndim != 1 or n < 2:
            raise GaitError(f"{self.name}: a trial needs at least 2 samples, got {n}")
        if self.angles_rad.shape != (n, 3) or self.force_N.shape != (n, 3):
            raise GaitError(f"{self.name}: angles and forces must have shape ({n}, 3)")
        for label, arr in (("time", self.time_s), ("angles", self.angles_rad),
                           ("forces", self.force_N)):
            if not np.all(np.isfinite(arr)):
                raise GaitError(f"{self.name}: {label} contain NaN or inf")
        if np.any(np.diff(self.time_s) <= 0):
            raise GaitError(f"{self.name}: sample times must be strictly increasing")

    @property
    def span_s(self) -> tuple[float, float]:
        """First and last sample time [s]."""
        return float(self.time_s[0]), float(self.time_s[-1])

    def _values(self) -> np.ndarray:
        return np.hstack([self.angles_rad, self.force_N])

    def _check_window(self, t0: float, t1: float) -> None:
        a, b = self.span_s
        # A window end may fall a hair outside the samples (rounded event times).
        slack = 1e-9 * max(1.0, abs(a), abs(b))
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise GaitError(f"{self.name}: window {t0}:{t1} s is empty; give T0:T1 with T0 < T1")
        if t0 < a - slack or t1 > b + slack:
            raise GaitError(f"{self.name}: window {t0:g}:{t1:g} s lies outside the data "
                            f"({a:g}–{b:g} s); choose a window inside that span")

    def cut(self, t0: float, t1: float) -> GaitTrial:
        """The samples between ``t0`` and ``t1`` [s], with interpolated end samples.

        The result has samples exactly at ``t0`` and ``t1`` (cubic
        interpolation between the recorded samples) plus every recorded sample
        strictly between them.
        """
        from scipy.interpolate import CubicSpline

        self._check_window(t0, t1)
        a, b = self.span_s
        t0, t1 = max(t0, a), min(t1, b)
        spline = CubicSpline(self.time_s, self._values())
        step = np.median(np.diff(self.time_s))
        # Drop recorded samples within a small fraction of a step of the ends, so
        # no near-duplicate times make the spline ill-conditioned.
        inner = self.time_s[(self.time_s > t0 + 1e-3 * step) & (self.time_s < t1 - 1e-3 * step)]
        t = np.r_[t0, inner, t1]
        values = spline(t)
        return dataclasses.replace(self, time_s=t, angles_rad=values[:, :3],
                                   force_N=values[:, 3:])

    def to_cycle(self, t0: float | None = None, t1: float | None = None,
                 blend_fraction: float = BLEND_FRACTION) -> GaitCycle:
        """Make the window ``t0``–``t1`` [s] (default: the whole trial) periodic.

        See :meth:`to_cycle_with_blend`, which also says what the blend did.
        """
        return self.to_cycle_with_blend(t0, t1, blend_fraction)[0]

    def to_cycle_with_blend(self, t0: float | None = None, t1: float | None = None,
                            blend_fraction: float = BLEND_FRACTION
                            ) -> tuple[GaitCycle, SeamBlend]:
        """Make the window ``t0``–``t1`` [s] periodic and report the seam blend.

        A heel-strike-to-heel-strike window nearly repeats itself, but not
        exactly.  The window is resampled uniformly at the trial's median step,
        then its last ``blend_fraction`` is cross-faded into the data recorded
        one period earlier (the periodic extension) or, when the trial has no
        data before ``t0``, into the start's tangent; both targets are clipped
        to the window's data range, so the cycle never leaves it
        (:mod:`hipdyn.gait.seam`).  Before the blend the data are untouched.

        Parameters
        ----------
        t0, t1 : float, optional
            Window [s]; ``t1 - t0`` becomes the period.
        blend_fraction : float
            Share of the cycle, in (0, 1], over which the seam is blended.

        Returns
        -------
        cycle : GaitCycle
            With ``period_s = t1 - t0`` and time measured from ``t0``.
        blend : SeamBlend
            Method, width, the window's data range and the blend's largest
            change per channel.
        """
        from scipy.interpolate import CubicSpline

        a, b = self.span_s
        t0 = a if t0 is None else float(t0)
        t1 = b if t1 is None else float(t1)
        self._check_window(t0, t1)
        if not 0.0 < blend_fraction <= 1.0:
            raise GaitError(f"{self.name}: blend fraction {blend_fraction} must lie in (0, 1]")
        t0, t1 = max(t0, a), min(t1, b)
        period = t1 - t0
        inside = (self.time_s >= t0) & (self.time_s <= t1)
        step = (np.median(np.diff(self.time_s[inside])) if np.count_nonzero(inside) >= 2
                else np.median(np.diff(self.time_s)))
        n = max(4, round(period / step))
        if n > MAX_CYCLE_SAMPLES:
            raise GaitError(f"{self.name}: the window {t0:g}:{t1:g} s holds {n} samples at the "
                            f"trial's {step:g} s step, more than {MAX_CYCLE_SAMPLES}; cut one "
                            "gait cycle (heel strike to heel strike) or downsample the files")
        dt = period / n
        spline = CubicSpline(self.time_s, self._values())
        values = spline(t0 + dt * np.arange(n))
        # the data range: recorded samples of the window and its two (interpolated) ends
        data = np.vstack([self._values()[inside], spline([t0, t1])])
        lo, hi = data.min(axis=0), data.max(axis=0)
        self._report_mismatch(values, spline(t1) - spline(t0), t0, t1)
        width = blend_fraction * period
        ext_width = extension_width(t0 - a, width)
        extension = None
        if ext_width is not None:
            width = ext_width
            extension = spline(t0 + zone_times(n, dt, width) - period)
        values, blend = close_seam(values, dt, width, spline(t0, 1), extension, (lo, hi),
                                   spline(t1))
        log.info("%s: seam blend: %s", self.name, blend.describe())
        cycle = GaitCycle(dt * np.arange(n), values[:, :3], values[:, 3:], period,
                          self.force_frame, self.name, self.source, self.body_mass_kg,
                          grid_points=int(min(max(1000, n), 20000)))
        return cycle, blend

    def _report_mismatch(self, values: np.ndarray, mismatch: np.ndarray, t0: float,
                         t1: float) -> None:
        """Log the end mismatch; warn when it is large (window not one cycle)."""
        span = np.ptp(values, axis=0)
        labels = (*ANGLE_NAMES, "Fx", "Fy", "Fz")
        scale = np.where(span > 0, span, 1.0)
        ratio = np.abs(mismatch) / scale
        log.info("%s: cycle %.4g–%.4g s, end mismatch blended: %s", self.name, t0, t1,
                 ", ".join(f"{k} {r:.1%}" for k, r in zip(labels, ratio, strict=True)))
        worst = int(np.argmax(ratio))
        if ratio[worst] > 0.3:
            log.warning("%s: the window %.4g–%.4g s does not look like one gait cycle: %s at "
                        "the end differs from its start by %.0f %% of its range; choose a "
                        "heel-strike-to-heel-strike window (--window T0:T1)",
                        self.name, t0, t1, labels[worst], 100 * ratio[worst])


def heel_strikes(time_s, vertical_force_N, threshold_N: float = 20.0) -> np.ndarray:
    """Times [s] at which a vertical ground reaction force rises through ``threshold_N``.

    Parameters
    ----------
    time_s : array_like, shape (n,)
        Sample times [s], increasing.
    vertical_force_N : array_like, shape (n,)
        Vertical ground reaction force of one foot [N].
    threshold_N : float
        Contact threshold [N].

    Returns
    -------
    numpy.ndarray, shape (k,)
        Upward crossing times, linearly interpolated between samples.
    """
    t = np.asarray(time_s, dtype=float)
    f = np.asarray(vertical_force_N, dtype=float) - threshold_N
    i = np.flatnonzero((f[:-1] < 0.0) & (f[1:] >= 0.0))
    return t[i] + (t[i + 1] - t[i]) * (-f[i]) / (f[i + 1] - f[i])
