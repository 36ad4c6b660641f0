"""Microseparation: a lateral spring that pulls the head towards the cup rim in swing.

The principle of the edge-loading test of ISO 14242-4 and of the Leeds
microseparation method it grew from (docs/edge_loading.md): while the joint
load is at its swing-phase minimum, a spring displaces the cup relative to the
head medio-laterally; the head leaves the bearing surface and rides the
superior rim; at heel strike the rising load drives it back over the rim into
the cup (the relocation).

The model (SI, pelvis frame; z is lateral for a right hip, left hips are
mirrored into that frame by the readers).  The force on the head is
``F_s(t, s) ẑ`` with

    F_s = w(φ) · k (m − s)                        for s ≤ d,
    F_s = w(φ) · k (m − d) − (k_stop x + c_stop ṡ)₊     for s > d, x = s − d,

where ``s = |e| − c`` is the separation (the head centre's distance from the
cup centre beyond the concentric radial clearance c; negative while the head is
inside the clearance), ``d`` the set displacement (``displacement_m``), ``k``
the spring stiffness, ``m`` the mismatch (the separation at which the spring
would be relaxed; > d so that it still pushes at the set displacement) and
``k_stop`` the stiffness of the stop that ends the relative travel at d (the
rig's carriage on its stop: beyond d + k(m − d)/k_stop, a few µm, it pulls the
head back, critically damped, c_stop = 2√(m_head k_stop), faded in over the
first µm; it acts at every phase).  F_s is continuous in s and t, so the
adaptive integrator sees no jump.
``w(φ)`` is the phase window: 0 outside ``[phase_start, phase_end)`` (cycle
fractions, wrapping past 1), 1 inside, with C¹ smoothstep ramps of
``ramp_fraction`` at both ends.

:func:`max_separation_m` is the largest set displacement the cup can hold
against a lateral push (from the rim geometry); a larger one is rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hipdyn.errors import CaseError


@dataclass(frozen=True)
class Microseparation:
    """``[microseparation]``: the swing-phase lateral spring (ISO 14242-4 principle).

    Attributes
    ----------
    displacement_m : float
        Set separation d [m]; 0 switches microseparation off (the default).  The
        literature's range is 0.4–2 mm (``displacement_mm = 0.5``).
    spring_stiffness_N_per_m : float
        k [N/m]; 100 N/mm, the Leeds simulators' medio-lateral spring.
    spring_mismatch_m : float
        m [m]: the separation at which the spring would be relaxed (the
        medio-lateral offset of the cup's centre that compresses it); 4 mm, the
        most severe Leeds mismatch (k m = 400 N, above the 300 N swing load).
    stop_stiffness_N_per_m : float
        k_stop [N/m] of the stop that ends the spring's travel at d.
    phase_start, phase_end : float
        The spring's window in cycle fractions [0, 1]; it wraps past 1 when
        ``phase_start > phase_end``.  Default 0.62 (toe-off: the ISO 14242-1 load
        has dropped to its swing minimum) to 0.10 (the heel-strike load rise
        has relocated the head).
    ramp_fraction : float
        Length of each smooth ramp at the window's ends [cycle fraction].
    rim_wear_shape : str
        How the rim's worn section shapes the edge the rim contact reads (its area is
        the cup's rim wear either way): ``"rounding"``, a larger rounding radius tangent
        to sphere and face (:func:`hipdyn.contact.rim.round_off`), or ``"conforming"``,
        the head's own circle sunk into the edge from where the head rests on it in
        swing, leaving a crest where it meets the bearing sphere
        (:func:`hipdyn.contact.rim.conform_off`).
    """

    displacement_m: float = 0.0
    spring_stiffness_N_per_m: float = 1.0e5
    spring_mismatch_m: float = 4.0e-3
    stop_stiffness_N_per_m: float = 1.0e8
    phase_start: float = 0.62
    phase_end: float = 0.10
    ramp_fraction: float = 0.03
    rim_wear_shape: str = "rounding"

    @property
    def enabled(self) -> bool:
        return self.displacement_m > 0.0

    @property
    def window_length(self) -> float:
        """The window's length [cycle fraction] (it may wrap past 1)."""
        return (self.phase_end - self.phase_start) % 1.0


#: the worn rim's shapes (Microseparation.rim_wear_shape)
RIM_WEAR_SHAPES = ("rounding", "conforming")

#: damping ratio of the stop (critical: the head comes to rest on it instead of rattling)
STOP_DAMPING_RATIO = 1.0
def write_params(ms: Microseparation, period_s: float, mass_kg: float, p: np.ndarray) -> None:
    """Fill the ``microseparation_*`` fields of a PARAMS record (all zero when off)."""
    p["microseparation_on"] = ms.enabled
    p["microseparation_displacement_m"] = ms.displacement_m
    p["microseparation_stiffness_N_per_m"] = ms.spring_stiffness_N_per_m
    p["microseparation_mismatch_m"] = ms.spring_mismatch_m
    p["microseparation_stop_stiffness_N_per_m"] = ms.stop_stiffness_N_per_m
    p["microseparation_phase_start"] = ms.phase_start
    p["microseparation_window_length"] = ms.window_length
    p["microseparation_ramp_fraction"] = ms.ramp_fraction
    p["period_s"] = period_s
    p["microseparation_stop_damping_N_s_per_m"] = (
        2.0 * STOP_DAMPING_RATIO * math.sqrt(mass_kg * ms.stop_stiffness_N_per_m))


def max_separation_m(geometry) -> float:
    """The largest separation [m] the cup holds against a lateral push (rim geometry).

    The head, pushed along the lateral direction ẑ, rides the rim's rounded
    edge in the meridional plane of ẑ; at the edge parameter γ its centre is
    ``e(γ) = q + (R_h + r_e) m(γ)`` (:mod:`hipdyn.contact.rim`: q the tube
    centre, m the edge's free-side normal).  The edge's reaction, along m,
    resists the push while ``m·ẑ < 0``; where ``m·ẑ = 0``, at
    ``γ* = θ_b + 90° − ∠(ẑ, a)``, the head passes over the rim whatever the
    spring's force.  Returns ``|e(γ*)| − c`` (0 when γ* <= 0: a lateral push
    would lever the head out at once).
    """
    from hipdyn.contact.rim import CupRim

    rim = CupRim.of(geometry)
    a = np.asarray(rim.axis, dtype=float)
    lateral = np.array([0.0, 0.0, 1.0])
    phi = math.acos(float(np.clip(lateral @ a, -1.0, 1.0)))
    gamma = min(rim.half_angle_rad + 0.5 * math.pi - phi, rim.half_angle_rad)
    if gamma <= 0.0:
        return 0.0
    w = lateral - (lateral @ a) * a
    w /= np.linalg.norm(w)
    beta = rim.half_angle_rad - gamma
    m = -math.sin(beta) * w - math.cos(beta) * a
    q = rim.tube_height_m * a + rim.tube_radius_m * w
    e = q + (geometry.head_radius_m + rim.edge_radius_m) * m
    return float(np.linalg.norm(e)) - geometry.radial_clearance_m


def validate_microseparation(ms: Microseparation, geometry, run_mode: str,
                             run_path: str) -> None:
    """Check ``[microseparation]``; raise CaseError naming the key."""
    def need(cond: bool, msg: str) -> None:
        if not cond:
            raise CaseError(msg)

    need(ms.displacement_m >= 0.0,
         f"microseparation.displacement_m = {ms.displacement_m}: must be >= 0 (0 switches "
         "microseparation off; the literature uses 0.4–2 mm: displacement_mm = 0.5)")
    need(ms.spring_stiffness_N_per_m > 0.0,
         f"microseparation.spring_stiffness_N_per_m = {ms.spring_stiffness_N_per_m}: must be "
         "> 0 (the Leeds simulators use 100 N/mm: spring_stiffness_N_per_mm = 100)")
    need(ms.stop_stiffness_N_per_m > 0.0,
         f"microseparation.stop_stiffness_N_per_m = {ms.stop_stiffness_N_per_m}: must be > 0")
    for key in ("phase_start", "phase_end"):
        value = getattr(ms, key)
        need(0.0 <= value <= 1.0,
             f"microseparation.{key} = {value}: must be in [0, 1] (a fraction of the gait "
             "cycle; the window wraps past 1 when phase_start > phase_end)")
    need(ms.window_length > 0.0,
         f"microseparation: phase_start = phase_end = {ms.phase_start} leaves no window; "
         "give the swing phase, e.g. phase_start = 0.62, phase_end = 0.10")
    need(ms.ramp_fraction > 0.0 and 2.0 * ms.ramp_fraction <= ms.window_length,
         f"microseparation.ramp_fraction = {ms.ramp_fraction}: must be > 0 and at most half "
         f"the window ({ms.window_length:g} of the cycle)")
    need(ms.rim_wear_shape in RIM_WEAR_SHAPES,
         f"microseparation.rim_wear_shape = {ms.rim_wear_shape!r}: expected one of "
         f"{', '.join(repr(k) for k in RIM_WEAR_SHAPES)}")
    if not ms.enabled:
        return
    limit = max_separation_m(geometry)
    need(ms.displacement_m < limit,
         f"microseparation.displacement_m = {ms.displacement_m} m: larger than the "
         f"{limit * 1e3:.2f} mm this cup can hold against a lateral push (beyond it the head "
         "passes over the rim: bearing_arc_deg, rim_edge_radius_m and the cup angles set it); "
         "the literature uses 0.4–2 mm (did you mean displacement_mm?)")
    need(ms.spring_mismatch_m > ms.displacement_m,
         f"microseparation.spring_mismatch_m = {ms.spring_mismatch_m} m: must exceed "
         f"displacement_m = {ms.displacement_m} m (the spring must still push at the set "
         "separation; use spring_mismatch_mm for millimetres)")
    need(run_path == "reduced" and run_mode == "dynamic",
         "microseparation needs run.path = 'reduced' and run.mode = 'dynamic' (the KKT and "
         "quasi-static paths have no swing-phase spring)")


def edge_loading_summary(stats: list[dict], history: list[dict]) -> dict:
    """The summary's edge-loading keys from the measured cycles' statistics.

    Parameters
    ----------
    stats : the ``CycleResult.stats`` of the measured cycles (rim contact time,
        simulated time, peak rim force, maximum separation; SI).
    history : the wear-history rows; with the solved pressure they carry the rim band
        solver's ``rim_peak_pressure_MPa`` (largest over the updates goes to the
        summary); without (Hertz-patch modes, no wear) the key is left out rather
        than estimated.

    Returns
    -------
    dict with ``rim_contact_time_fraction`` (time with the head centre on the rim
    edge over the time simulated; the runner adds the time the sphere's patch
    overhangs the rim to make ``edge_loading_time_fraction``), ``max_separation_mm``
    (largest ``|e| − c``, 0 when the head never left the clearance),
    ``rim_contact_peak_force_N``, ``rim_contact_events`` (entries onto the edge, last
    cycle) and, when given, ``rim_peak_pressure_MPa``.
    """
    time_s = sum(s["simulated_time_s"] for s in stats)
    out = {
        "rim_contact_time_fraction":
            sum(s["rim_contact_time_s"] for s in stats) / time_s if time_s > 0 else 0.0,
        "max_separation_mm": max(s["max_separation_m"] for s in stats) * 1e3,
        "rim_contact_peak_force_N": max(s["peak_rim_force_N"] for s in stats),
        "rim_contact_events_last_cycle": stats[-1]["rim_contact_events"],
    }
    rim_p = [row["rim_peak_pressure_MPa"] for row in history if "rim_peak_pressure_MPa" in row]
    if rim_p:
        out["rim_peak_pressure_MPa"] = max(rim_p)
    return out
