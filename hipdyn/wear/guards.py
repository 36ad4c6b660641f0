"""Guards on each geometry update: does the dynamics agree with the prescribed motion, the
load and the worn geometry?  Each returns (kind, text) warnings for the summary, and
:func:`geometry_check` compares coal's view of the worn cup with the contact's.
"""

from __future__ import annotations

import math

import numpy as np

from hipdyn.gait.cycle import GaitCycle
from hipdyn.units import M_TO_UM
from hipdyn.wear.kinematics import CycleKinematics, contact_normals

#: the dynamic sliding may differ from the prescribed motion's by this fraction
SLIDING_TOLERANCE = 0.05
#: the peak contact force may exceed the peak load by this factor
PEAK_FORCE_FACTOR = 1.2
#: ... for less than this time in a cycle: a short impact the model predicts, not an
#: overload [s].  A microseparation cycle's relocation sweeps the head centre round the
#: clearance at up to 0.5 m/s; pressed on the cup by that sweep (m v²/c) it strikes the
#: wall, and in the re-runs of the 5-Mc sensitivity runs the force exceeded 1.2× the load
#: for 29–46 µs; its peak is not converged in the integrator's tolerance (1.0–1.7× the
#: load from one rtol to the next: docs/edge_loading.md §9).  The blown-up friction
#: dynamics of a worn cup stayed above it for whole stance phases.
OVERLOAD_TIME_LIMIT_S = 1e-3
#: coal's rim overlap beyond the contact-centre penetration that is worth a warning [m]
RIM_OVERLAP_LIMIT_M = 0.5e-6
#: a re-run of the dynamics taking this many times the previous one's RHS evaluations has
#: left the regime it was in (the friction-driven vibration of a worn cup blowing up)
RHS_GROWTH_LIMIT = 5.0
#: stance: the hip load above this fraction of its peak; the head must stay in contact there
STANCE_LOAD_FRACTION = 0.5


def add_warnings(warnings: list[str], found: list[tuple[str, str]]) -> None:
    """Append each (kind, text) whose kind is not yet in ``warnings`` (first occurrence only)."""
    for kind, text in found:
        tag = f"[{kind}]"
        if not any(w.startswith(tag) for w in warnings):
            warnings.append(f"{tag} {text}")


def peak_force_excess(measured: list, gait: GaitCycle) -> tuple[float, float, float] | None:
    """(peak contact force [N], peak load [N], the longest time above
    :data:`PEAK_FORCE_FACTOR` × the load in one cycle [s]) when the force exceeds it, else
    None.  A cycle that did not time it (no ``overload_time_s``) counts as overloaded
    throughout."""
    peak_load = gait.peak_force_N()
    peak = max(m.stats["peak_contact_force_N"] for m in measured)
    if peak <= PEAK_FORCE_FACTOR * peak_load:
        return None
    over = max(m.stats.get("overload_time_s", math.inf) for m in measured)
    return peak, peak_load, over


def _duration(seconds: float) -> str:
    """A cycle's overload time for a message ("a whole cycle" when it was not timed)."""
    return "a cycle (not timed)" if not math.isfinite(seconds) else f"{seconds * 1e3:.2f} ms"


def overload(measured: list, gait: GaitCycle) -> tuple[float, float, float] | None:
    """:func:`peak_force_excess` unless it is a short impact (above the level for less than
    :data:`OVERLOAD_TIME_LIMIT_S` in every cycle): what both guards act on."""
    excess = peak_force_excess(measured, gait)
    return excess if excess and excess[2] >= OVERLOAD_TIME_LIMIT_S else None


def guard_warnings(measured: list, gait: GaitCycle, head_radius_m: float,
                   update: int) -> list[tuple[str, str]]:
    """Speaking guards on one update's measured cycles: sliding and peak force.

    The sliding guard compares the dynamics' sliding with the prescribed rotation's plus
    the head centre's quasi-steady motion (:meth:`CycleKinematics.kinematic_sliding_m`):
    a microseparation cycle's relocation along the rim is motion the case asks for, a
    vibration of the head centre faster than the 10-ms window is not.  The contact point
    is the rows' own (on the rim edge it is on the edge, not along e/|e|).
    """
    out = []
    for m in measured:
        kin = CycleKinematics.from_rows(m.rows, gait)
        s_kin = kin.kinematic_sliding_m(head_radius_m, centre_motion=True,
                                        normal=contact_normals(m.rows, kin.rotation))
        s_dyn = m.stats["sliding_distance_m"]
        if s_kin > 0 and abs(s_dyn / s_kin - 1.0) > SLIDING_TOLERANCE:
            out.append(("sliding", f"update {update}: the contact point slid "
                       f"{s_dyn * 1e3:.1f} mm in a cycle against {s_kin * 1e3:.1f} mm from the "
                       "prescribed motion and the head centre's quasi-steady path "
                       f"(more than {SLIDING_TOLERANCE:.0%} apart): the head centre vibrates "
                       "or the contact point jumps; wear from this cycle is suspect"))
            break
    excess = overload(measured, gait)
    if excess:
        peak, peak_load, _ = excess
        out.append(("peak force", f"update {update}: peak contact force {peak:.0f} N exceeds "
                   f"{PEAK_FORCE_FACTOR}× the peak load {peak_load:.0f} N for more than "
                   f"{OVERLOAD_TIME_LIMIT_S * 1e3:g} ms of a cycle: a contact law "
                   "inconsistent with the worn geometry, or a vibration"))
    return out


def rim_overlap_warning(rim_overlap_m: float, update: int) -> list[tuple[str, str]]:
    """Warning when coal finds the worn cup's rim overlapping the head beyond 0.5 µm."""
    if rim_overlap_m > RIM_OVERLAP_LIMIT_M:
        return [("rim overlap", f"update {update}: coal finds the worn cup overlapping the head "
                f"{rim_overlap_m * 1e6:.2f} µm beyond the contact-centre penetration: the "
                "head sits in a dimple narrower than itself (the worn geometry the contact "
                "law assumes is not the one the meshes show)")]
    return []


def geometry_check(case, cup, centre_m: np.ndarray, update: int, warnings: list[str]) -> dict:
    """coal on the worn cup mesh against the analytic worn-cup depth at head centre ``e``.

    An independent check of the geometry the contact uses.  Unworn, coal's deepest
    overlap of the head sphere with the cup mesh equals the point-wise depth
    ``|e| − c − h_cup(n)`` within the mesh's chord sag (reported alongside).  Worn, any
    excess beyond that and the sag is the cup's rim overlapping the head: a dimple
    narrower than the head.  An excess above :data:`RIM_OVERLAP_LIMIT_M` is a warning.
    """
    from hipdyn.contact.lookup import depth_lookup
    from hipdyn.contact.proximity import CupProximity

    e = centre_m
    n = e / np.linalg.norm(e)
    h_cup = depth_lookup(cup.derived()["grid"], *n)
    analytic = np.linalg.norm(e) - case.geometry.radial_clearance_m - h_cup
    prox = CupProximity(cup, case.geometry.head_radius_m)
    depth, _ = prox.penetration(e)
    sag = prox.max_sag()
    rim = max(depth - max(analytic, 0.0) - sag, 0.0)
    add_warnings(warnings, rim_overlap_warning(rim, update))
    return {"coal_max_overlap_um": depth * M_TO_UM,
            "analytic_cup_penetration_um": analytic * M_TO_UM,
            "cup_mesh_sag_um": sag * M_TO_UM,
            "rim_overlap_um": rim * M_TO_UM}


#: the columns of :func:`geometry_check` when coal is skipped on an update
NO_GEOMETRY_CHECK = {"coal_max_overlap_um": np.nan, "analytic_cup_penetration_um": np.nan,
                     "cup_mesh_sag_um": np.nan, "rim_overlap_um": np.nan}


def broken_dynamics(measured: list, gait: GaitCycle, previous_rhs: int | None) -> str:
    """Why an update's simulated cycles cannot be trusted for wear, or "" when they can.

    Three physical guards, any one failing:

    * a contact force above :data:`PEAK_FORCE_FACTOR` × the peak load for
      :data:`OVERLOAD_TIME_LIMIT_S` or more of a cycle (a contact law inconsistent with
      the worn geometry: the blown-up friction dynamics of a worn cup reached 5–23 kN
      under a 3 kN load; a shorter excess is an impact, a relocation's say);
    * loss of contact during stance (after the head first touches the cup in the cycle, a
      time-series row with the load above :data:`STANCE_LOAD_FRACTION` of its peak and no
      contact force);
    * more than :data:`RHS_GROWTH_LIMIT` × the RHS evaluations of the previous re-run.
    """
    from hipdyn.layout import TIMESERIES_COLUMNS

    col = {name: i for i, name in enumerate(TIMESERIES_COLUMNS)}
    excess = overload(measured, gait)
    if excess:
        return (f"peak contact force {excess[0]:.0f} N, more than {PEAK_FORCE_FACTOR}× the "
                f"peak load {excess[1]:.0f} N for {_duration(excess[2])}")
    peak_load = gait.peak_force_N()
    for m in measured:
        load = np.linalg.norm(m.rows[:, [col["load_x_N"], col["load_y_N"], col["load_z_N"]]],
                              axis=1)
        force = m.rows[:, col["contact_force_N"]]
        touched = np.maximum.accumulate(force > 0.0)  # a cycle may start short of the wall
        lost = touched & (load > STANCE_LOAD_FRACTION * peak_load) & (force <= 0.0)
        if np.any(lost):
            t = float(m.rows[np.argmax(lost), col["time_s"]])
            return (f"the head lost contact during stance (t = {t:.3f} s, load "
                    f"{load[np.argmax(lost)]:.0f} N)")
    rhs = sum(m.counters["rhs_evaluations"] for m in measured)
    if previous_rhs and rhs > RHS_GROWTH_LIMIT * previous_rhs:
        return (f"{rhs:,} right-hand-side evaluations, {rhs / previous_rhs:.1f}× the previous "
                "re-run of the dynamics")
    return ""
