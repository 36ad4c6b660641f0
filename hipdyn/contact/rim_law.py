"""The rim's force law along the edge, ``F = K(γ) δ^m(γ)``, fitted to the band solver.

Where the head touches the rounded edge sets how well the pair conforms there, and so
the band solver's law: at the edge's tangent point with the bearing sphere (edge angle
γ = 0) the head's patch still lies on the sphere as much as on the edge; round the edge
it lies on the convex rounding alone.  On the founding couple (28 mm, 50 µm, r_e 1 mm)
the fitted ``K`` is 8.6e11 N/m^1.58 with the head centre 0.5 µm past the tangent point
(the sphere's own Hertz law is 5.4e11 N/m^1.5), 3.2e11 at 0.1 mm from the cup centre,
1.2e11 at 0.55 mm (the head riding the edge at 0.5 mm microseparation) and 0.6e11 at
3 mm.  Until 2026-12-25 the kernel read one law, fitted where the head rides: sliding
off the edge into the cup, the head then met a sphere law 4.5× stiffer at the same
approach within the blend band (:func:`hipdyn.simulate.rim_blend_width_rad`), and its
inertia across that step gave relocation spikes of 3.8–4.8 kN under a 1.1 kN load in
re-runs on the worn cup (docs/edge_loading.md §9).

The law is fitted at :data:`EDGE_ANGLE_FRACTIONS` of the riding edge angle (each fit is
:func:`hipdyn.contact.rim_solver.fit_rim_law` at the separation of that angle, stored in
the kernel cache) and read by the kernel at the contact's own γ, log K and m linear in
log γ between the points and held beyond them; the sphere-side blend reads it at γ = 0.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hipdyn.layout import RIM_LAW_POINTS

#: the fitted edge angles, as fractions of the angle at which the head rides the edge at
#: the case's separation (log-spaced: K changes fastest near the tangent point, ×2.7
#: between 0.5 µm and 50 µm past it)
EDGE_ANGLE_FRACTIONS = tuple(np.geomspace(0.01, 2.0, RIM_LAW_POINTS))


def riding_edge_angle(rim, head_radius_m: float, separation_m: float) -> float:
    """γ [rad]: the edge angle at which the head touching the edge is ``separation_m`` from
    the cup centre (0 at or inside the clearance; at most the edge's end at the face)."""
    from scipy.optimize import brentq

    from hipdyn.contact.rim_solver import head_on_edge, meridian_of

    w = meridian_of(rim, np.zeros(3))

    def excess(gamma):
        return float(np.linalg.norm(head_on_edge(rim, head_radius_m, gamma, w))) - separation_m

    top = rim.half_angle_rad
    if excess(0.0) >= 0.0:
        return 0.0
    if excess(top) <= 0.0:
        return top
    return float(brentq(excess, 0.0, top, xtol=1e-14))


def edge_law_table(case, ride_separation_m: float) -> tuple[np.ndarray, list]:
    """(γ_k [rad], the fitted :class:`~hipdyn.contact.rim.RimLaw` at each) of a case.

    ``ride_separation_m``: the head centre's distance from the cup centre where it rides
    the edge (the clearance plus the microseparation).
    """
    from hipdyn.contact.rim_solver import _cached_law, head_on_edge, meridian_of, rim_solver

    s = rim_solver(case)
    rim = s.rim
    ride = riding_edge_angle(rim, s.head_radius, ride_separation_m)
    if ride <= 0.0:
        raise ValueError(f"the riding separation {ride_separation_m} m is inside the clearance")
    top = rim.half_angle_rad
    gammas = np.minimum(ride * np.asarray(EDGE_ANGLE_FRACTIONS), 0.9 * top)
    w = meridian_of(rim, np.zeros(3))
    laws = []
    for gamma in gammas:
        sep = float(np.linalg.norm(head_on_edge(rim, s.head_radius, float(gamma), w)))
        laws.append(_cached_law(rim.cup_radius_m, rim.half_angle_rad, rim.edge_radius_m,
                                s.head_radius, s.estar, s.kef, sep))
    return gammas, laws


def write_edge_law(p: np.ndarray, gammas: np.ndarray, laws: list) -> None:
    """The table in the parameter record's ``rim_law_*`` fields (at most RIM_LAW_POINTS)."""
    n = len(gammas)
    if n > RIM_LAW_POINTS:
        raise ValueError(f"{n} edge-law points: the record holds {RIM_LAW_POINTS}")
    p["rim_law_points"] = n
    p["rim_law_log_gamma"][0, :n] = np.log(gammas)
    p["rim_law_log_stiffness"][0, :n] = [math.log(law.stiffness_N_per_m_pow) for law in laws]
    p["rim_law_exponents"][0, :n] = [law.exponent for law in laws]


@numba.njit(cache=True)
def rim_law_at(p, gamma):
    """(K [N/m^m], m) of the rim law at edge angle γ [rad] (compiled; ``p`` the record).

    ``rim_law_points = 0``: the constant law ``rim_stiffness_N_per_m_pow``,
    ``rim_exponent``.  Otherwise log K and m linear in log γ, held beyond the first and
    last points (γ ≤ 0, the sphere side of the blend, reads the first).
    """
    n = p.rim_law_points
    if n <= 0:
        return p.rim_stiffness_N_per_m_pow, p.rim_exponent
    lg, lk, ex = p.rim_law_log_gamma, p.rim_law_log_stiffness, p.rim_law_exponents
    if gamma <= 0.0:
        return math.exp(lk[0]), ex[0]
    x = math.log(gamma)
    if x <= lg[0]:
        return math.exp(lk[0]), ex[0]
    if x >= lg[n - 1]:
        return math.exp(lk[n - 1]), ex[n - 1]
    i = 0
    while i < n - 2 and x >= lg[i + 1]:
        i += 1
    t = (x - lg[i]) / (lg[i + 1] - lg[i])
    return math.exp(lk[i] + t * (lk[i + 1] - lk[i])), ex[i] + t * (ex[i + 1] - ex[i])
