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

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from hipdyn.errors import GaitError

ANGLE_NAMES = ("flexion", "adduction", "rotation")
FORCE_FRAMES = ("pelvis", "femur")
#: scipy's name for the intrinsic Z-X'-Y'' sequence used by hipdyn
EULER_SEQUENCE = "ZXY"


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
