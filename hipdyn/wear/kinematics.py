"""One measured cycle as the solved wear reads it, and the solved contact written back.

:class:`CycleKinematics` holds, per output row of a simulated cycle (columns
:data:`hipdyn.layout.TIMESERIES_COLUMNS`), what the pressure solve needs: the
force, the head centre and the placement direction the solver puts the head on,
the measured contact normal (the load the head carried), velocities, the femur's
rotation and angular velocity, and the state of the placement's Newton step
(:meth:`hipdyn.wear.solved.SolvedWear._track`).  :func:`write_solved_contact`
puts the solved peak pressure and contact radius back into the rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from hipdyn.gait.cycle import EULER_SEQUENCE, GaitCycle
from hipdyn.layout import TIMESERIES_COLUMNS
from hipdyn.units import M_TO_MM, PA_TO_MPA

__all__ = ["LOAD_SMOOTHING_S", "MIN_FORCE_N", "CycleKinematics", "angular_velocity",
           "mean_normal_force", "write_solved_contact"]

#: rows with a smaller normal force carry no wear (separated or touching)
MIN_FORCE_N = 1.0

_COL = {name: i for i, name in enumerate(TIMESERIES_COLUMNS)}


@dataclass
class CycleKinematics:
    """What the wear computation needs of one cycle, per output row (SI, pelvis frame).

    Attributes
    ----------
    time_s : (m,)
    dt_s : (m,) time each row stands for
    force_N : (m,) normal contact force
    normal : (m, 3) direction n of the head centre, e/|e| (pelvis frame): the solver
        places the head along it
    centre_m : (m, 3) head centre e
    velocity_m_per_s : (m, 3) ė
    rotation : (m, 3, 3) femur rotation R (femur → pelvis)
    omega_rad_per_s : (m, 3) femur angular velocity ω
    """

    time_s: np.ndarray
    dt_s: np.ndarray
    force_N: np.ndarray
    normal: np.ndarray
    centre_m: np.ndarray
    velocity_m_per_s: np.ndarray
    rotation: np.ndarray
    omega_rad_per_s: np.ndarray
    #: (m, 3) the direction the solver's resultant must keep (the measured contact
    #: normal: the load the head carried); None leaves the placement ``normal`` fixed
    load_direction: np.ndarray | None = None
    #: (m, 2, 2) d(resultant direction)/d(placement) in the tangent basis of ``normal``
    #: (from the force table the dynamics ran on); None: the identity (unworn Hertz)
    jacobian: np.ndarray | None = None
    #: (m,) each placement's step scale in (0, 1] and (m, 2) its last step (tangent
    #: basis): a step that overshot (the residual turned back against it) halves the scale
    step_scale: np.ndarray | None = None
    last_step: np.ndarray | None = None

    @classmethod
    def from_rows(cls, rows: np.ndarray, gait: GaitCycle) -> CycleKinematics:
        """From the time-series rows of one measured cycle (units as in the column names)."""
        rows = np.asarray(rows, dtype=float)
        t = rows[:, _COL["time_s"]]
        cols = lambda prefix, unit="": [_COL[f"{prefix}_{a}{unit}"] for a in "xyz"]  # noqa: E731
        quat = rows[:, [_COL[f"femur_quat_{a}"] for a in "wxyz"]]
        rot = Rotation.from_quat(quat[:, [1, 2, 3, 0]]).as_matrix()
        centre = rows[:, cols("head_centre", "_um")] * 1e-6
        # the solver places the head along n: the head centre's direction, which the
        # worn-gap table's contact normal (contact_dir_cup) leaves by the pocket's tilt
        n = np.where(np.linalg.norm(centre, axis=1, keepdims=True) > 0.0, centre,
                     rows[:, cols("contact_dir_cup")])
        force = rows[:, _COL["contact_force_N"]]
        load = mean_normal_force(rows[:, cols("contact_dir_cup")] * force[:, None], t)
        return cls(t, _row_dt(t, gait.period_s), rows[:, _COL["contact_force_N"]].copy(),
                   n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300),
                   centre,
                   rows[:, cols("head_velocity", "_mm_s")] * 1e-3,
                   rot, angular_velocity(gait, t),
                   load / np.maximum(np.linalg.norm(load, axis=1, keepdims=True), 1e-300))

    @classmethod
    def quasistatic(cls, gait: GaitCycle, samples: int, clearance_m: float) -> CycleKinematics:
        """Inertia-free kinematics straight from the gait: n along the load, F_N = |load|, ė = 0."""
        t = gait.period_s * np.arange(1, samples + 1) / samples
        f = -gait.force_in_pelvis(t)
        mag = np.linalg.norm(f, axis=1)
        n = f / np.maximum(mag[:, None], 1e-300)
        rot = gait.rotation(t).as_matrix()
        return cls(t, np.full(samples, gait.period_s / samples), mag, n, n * clearance_m,
                   np.zeros((samples, 3)), rot, angular_velocity(gait, t))

    def kinematic_sliding_m(self, head_radius_m: float, centre_motion: bool = False,
                            normal: np.ndarray | None = None) -> float:
        """Sliding of the contact centre over the loaded rows: ``Σ |ω × R n + ē|_T Δt``.

        ``ē = 0`` (the prescribed rotation about a still centre), or with ``centre_motion``
        the head centre's quasi-steady velocity: its displacement over
        :data:`LOAD_SMOOTHING_S` (the cycle wraps round), which keeps the slow relocation
        of a microseparation cycle and leaves out a vibration faster than the window.
        ``normal`` (m, 3) replaces :attr:`normal` (the head centre's direction) by the
        contact's own, which on the rim edge points at the edge.
        """
        n = self.normal if normal is None else normal
        v = np.cross(self.omega_rad_per_s, head_radius_m * n)
        if centre_motion:
            v += window_velocity(self.centre_m, self.time_s)
        v -= np.sum(v * n, axis=1, keepdims=True) * n
        on = self.force_N > MIN_FORCE_N
        return float(np.sum(np.linalg.norm(v, axis=1)[on] * self.dt_s[on]))

    def archard_work_Nm(self, head_radius_m: float) -> float:
        """``∫ F_N |v_T| dt`` at the contact centre with the rows' ė [N·m]."""
        v = self.velocity_m_per_s + np.cross(self.omega_rad_per_s, head_radius_m * self.normal)
        v -= np.sum(v * self.normal, axis=1, keepdims=True) * self.normal
        on = self.force_N > MIN_FORCE_N
        return float(np.sum((self.force_N * np.linalg.norm(v, axis=1) * self.dt_s)[on]))


#: the window over which the load direction a placement steers to is averaged [s]: longer
#: than the friction-driven vibration's period (~2.5 ms at the 400 Hz of the founding case),
#: shorter than the gait's changes (the track of hipdyn.metrics is smoothed alike)
LOAD_SMOOTHING_S = 10e-3


def _window_half(time_s: np.ndarray, m: int) -> tuple[int, float]:
    """Rows on each side of a centred :data:`LOAD_SMOOTHING_S` window, and the row step [s]."""
    dt = float(np.median(np.diff(time_s))) if m > 1 else 0.0
    half = round(0.5 * LOAD_SMOOTHING_S / dt) if dt > 0.0 else 0
    return min(half, (m - 1) // 2), dt


def window_velocity(centre_m: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """(m, 3) head-centre velocity [m/s] over a centred :data:`LOAD_SMOOTHING_S` window:
    the displacement across it over its length (the cycle's rows wrap round)."""
    e = np.asarray(centre_m, dtype=float)
    half, dt = _window_half(time_s, len(e))
    if half <= 0:
        return np.zeros_like(e)
    return (np.roll(e, -half, axis=0) - np.roll(e, half, axis=0)) / (2 * half * dt)


def mean_normal_force(force_N: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """(m, 3) unit direction of the normal force averaged over :data:`LOAD_SMOOTHING_S`.

    The solver's placements steer each row's resultant to the normal force the head
    carried (:meth:`hipdyn.wear.solved.SolvedWear._track`).  With friction the
    dynamics' contact normal swings with the head's stick-slip vibration, up to 20°
    off its 11-ms mean (95 % of rows within 7°; frictionless within 0.2°), and the
    solves, one every 8 ms, sample that vibration at another phase after each re-run
    of the dynamics: the placements then steered to other targets at every re-run,
    and the rates jumped with them.  The quasi-static pressure should carry the mean
    load of the vibration: the force vectors ``force_N`` (m, 3) [N] are averaged over
    a centred window (the cycle wraps round: its rows are one period), then
    normalised; a row with no force in its window keeps its own direction.
    """
    f = np.asarray(force_N, dtype=float)
    m = len(f)
    half, _ = _window_half(time_s, m)
    if half > 0:
        pad = np.concatenate([f[-half:], f, f[:half]])
        csum = np.concatenate([np.zeros((1, 3)), np.cumsum(pad, axis=0)])
        mean = csum[2 * half + 1:] - csum[:m]
    else:
        mean = f.copy()
    size = np.linalg.norm(mean, axis=1, keepdims=True)
    own = np.linalg.norm(f, axis=1, keepdims=True)
    return np.where(size > 0.0, mean / np.maximum(size, 1e-300),
                    f / np.maximum(own, 1e-300))


def write_solved_contact(rows: np.ndarray, series: dict) -> None:
    """Put the solved contact into a measured cycle's time-series rows (in place).

    ``contact_pressure_MPa`` becomes the solved peak pressure of each loaded row (the
    rim band's on the edge) and ``contact_radius_mm`` the solved contact's
    equivalent radius √(A/π) (carried over the rows that reuse a solve); the kernel
    wrote the unworn Hertz patch there, which a conforming pair leaves far behind.
    """
    peak = series["peak_pressure_Pa"]
    radius = series["contact_radius_m"].copy()
    sphere = (series["force_N"] > MIN_FORCE_N) & (series["rim_peak_pressure_Pa"] <= 0.0)
    last = 0.0
    for j in np.flatnonzero(sphere):
        last = radius[j] = radius[j] if radius[j] > 0.0 else last
    rows[:, _COL["contact_pressure_MPa"]] = np.where(series["force_N"] > MIN_FORCE_N,
                                                      peak * PA_TO_MPA, 0.0)
    rows[sphere, _COL["contact_radius_mm"]] = radius[sphere] * M_TO_MM
    rows[series["force_N"] <= MIN_FORCE_N, _COL["contact_radius_mm"]] = 0.0


def contact_normals(rows: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """(m, 3) the rows' contact normals in the pelvis frame: ``R`` times their femur-frame
    ``contact_dir_head`` (on the rim edge the direction to the edge, not e/|e|)."""
    head = np.asarray(rows, dtype=float)[:, [_COL[f"contact_dir_head_{a}"] for a in "xyz"]]
    return np.einsum("mij,mj->mi", rotation, head)


def _row_dt(t: np.ndarray, period: float) -> np.ndarray:
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if t.size > 1 else period))
    return np.maximum(dt, 0.0)


def angular_velocity(gait: GaitCycle, t) -> np.ndarray:
    """Femur angular velocity ω [rad/s] (pelvis frame) at times t, from the gait spline.

    For ``R = Rz(a₁) Rx(a₂) Ry(a₃)``: ``ω = ȧ₁ z + ȧ₂ Rz(a₁) x + ȧ₃ R y``.
    """
    ang, rate = gait.evaluate(np.asarray(t, dtype=float))[:2]
    ang = np.asarray(ang).reshape(-1, 3)
    rate = np.asarray(rate).reshape(-1, 3)
    r = Rotation.from_euler(EULER_SEQUENCE, ang).as_matrix()
    c1, s1 = np.cos(ang[:, 0]), np.sin(ang[:, 0])
    u2 = np.column_stack([c1, s1, np.zeros_like(c1)])
    u3 = r[:, :, 1]
    om = rate[:, 1:2] * u2 + rate[:, 2:3] * u3
    om[:, 2] += rate[:, 0]
    return om
