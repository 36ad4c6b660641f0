"""The cup's rim: where the spherical bearing surface ends and the edge that rounds it off.

Geometry (SI, pelvis frame, origin at the cup centre, ``a`` the unit pole axis
from the centre to the dome).  The bearing surface is the sphere of radius
``R_c`` for polar angles ``θ ≤ θ_b`` from ``a`` (``θ_b`` half the bearing arc).
There it joins, tangentially, a rounded edge of radius ``r_e``: the part of a
torus whose tube centre line is the circle

    q(w) = z_t a + ρ_t w,   z_t = (R_c + r_e) cos θ_b,   ρ_t = (R_c + r_e) sin θ_b,

(w a unit vector ⟂ a), the rounding's centre lying inside the liner.  In the
meridional half-plane of w the edge is traced by its free-side normal turning
from the sphere's (−q̂, towards the centre) to the face's (−a, out of the
opening): ``p(γ) = q + r_e n(γ)`` with

    n(γ) = −sin(θ_b − γ) w − cos(θ_b − γ) a,   0 ≤ γ ≤ θ_b.

The cup's surface (sphere cap, edge, then the flat face) is continuous with a
continuous normal, so the contact laws built on it have no jump at the
transition: a head centre inside the cone ``θ(e) ≤ θ_b`` touches the sphere
along ``e/|e|`` (penetration ``|e| − c``); outside it touches the edge at the
point of the torus nearest to it, along the line from its tube centre ``q``
through ``e`` (penetration ``R_h + r_e − |e − q|``).  On the cone both give
the same penetration and normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

#: rim_contact's status codes: inside the cone (the sphere), on the edge, beyond the edge
ON_SPHERE, ON_EDGE, BEYOND_EDGE = 0, 1, 2


@dataclass(frozen=True)
class CupRim:
    """The rim of a cup: pole axis, cup radius, bearing half angle and edge radius (SI).

    Attributes
    ----------
    axis : (3,) unit pole axis, pelvis frame.
    cup_radius_m : float
    half_angle_rad : float
        θ_b, half the bearing arc.
    edge_radius_m : float
        r_e, the radius rounding the edge.
    """

    axis: np.ndarray
    cup_radius_m: float
    half_angle_rad: float
    edge_radius_m: float

    @classmethod
    def of(cls, geometry) -> CupRim:
        """The rim of a case's ``Geometry`` section."""
        from hipdyn.orientation import geometry_pole_axis

        return cls(geometry_pole_axis(geometry), geometry.cup_radius_m,
                   math.radians(geometry.cup_half_angle_deg), geometry.rim_edge_radius_m)

    @property
    def tube_height_m(self) -> float:
        """z_t: the tube centre circle's distance from the centre along the axis."""
        return (self.cup_radius_m + self.edge_radius_m) * math.cos(self.half_angle_rad)

    @property
    def tube_radius_m(self) -> float:
        """ρ_t: the tube centre circle's radius."""
        return (self.cup_radius_m + self.edge_radius_m) * math.sin(self.half_angle_rad)

    def edge_points(self, w: np.ndarray, gamma_rad) -> np.ndarray:
        """Points ``p(γ)`` [m] of the edge in the half-plane of the unit ``w`` ⟂ axis, (k, 3)."""
        gamma = np.atleast_1d(np.asarray(gamma_rad, dtype=float))
        beta = self.half_angle_rad - gamma
        q = self.tube_height_m * self.axis + self.tube_radius_m * np.asarray(w)
        return (q[None, :] - self.edge_radius_m * (np.sin(beta)[:, None] * w[None, :]
                                                   + np.cos(beta)[:, None] * self.axis[None, :]))

    @property
    def face_height_m(self) -> float:
        """z_f: the flat face's height along the axis, ``z_t − r_e`` (the plane ⟂ a)."""
        return self.tube_height_m - self.edge_radius_m

    def rounded(self, edge_radius_m: float) -> CupRim:
        """The same sphere and face joined by a larger rounding radius r′ ≥ r_e.

        The rounding stays tangent to the sphere and to the face plane: its tube
        centre is at ``z_f + r′`` along the axis and ``R_c + r′`` from the centre,
        so the bearing arc ends earlier (θ_b′ < θ_b).  What wear of the edge leaves
        when it rounds the rim off (:func:`round_off`).
        """
        r = float(edge_radius_m)
        z_t = self.face_height_m + r
        rho_t = math.sqrt(max((self.cup_radius_m + r) ** 2 - z_t * z_t, 0.0))
        return CupRim(self.axis, self.cup_radius_m, math.atan2(rho_t, z_t), r)

    def meridian(self, theta_start_rad: float, rho_end_m: float, n: int = 400) -> np.ndarray:
        """(k, 2) points (ρ, z) [m] of the profile from polar angle θ_s on the sphere
        through the edge to radius ρ_end on the face (ρ_end ≥ the face's start)."""
        tb, re = self.half_angle_rad, self.edge_radius_m
        th = np.linspace(theta_start_rad, tb, n)
        sphere = self.cup_radius_m * np.column_stack([np.sin(th), np.cos(th)])
        beta = np.linspace(tb, 0.0, n)
        edge = np.column_stack([self.tube_radius_m - re * np.sin(beta),
                                self.tube_height_m - re * np.cos(beta)])
        face = np.array([[max(rho_end_m, edge[-1, 0]), self.face_height_m]])
        return np.vstack([sphere, edge[1:], face])

    def as_tuple(self) -> tuple:
        """Arguments for :func:`rim_contact`, after the head centre and head radius."""
        a = self.axis
        return (float(a[0]), float(a[1]), float(a[2]), self.cup_radius_m,
                math.cos(self.half_angle_rad), math.sin(self.half_angle_rad),
                self.edge_radius_m)


def rounding_area_m2(rim: CupRim, rounded: CupRim) -> float:
    """Meridional area [m²] between a rim's profile and a rounder one of the same sphere
    and face (the material the larger radius removes, per unit length of rim)."""
    theta_s = min(rim.half_angle_rad, rounded.half_angle_rad) - 1e-3
    rho_end = max(rim.tube_radius_m, rounded.tube_radius_m) + 1e-6
    old = rim.meridian(theta_s, rho_end)
    new = rounded.meridian(theta_s, rho_end)
    ring = np.vstack([old, new[::-1]])
    # about the ring's first point: the coordinates (~R_c) dwarf the area (~r_e²)
    x, y = ring[:, 0] - ring[0, 0], ring[:, 1] - ring[0, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


#: the largest rounding radius the edge's wear may reach, in edge radii (a liner worn past
#: it has lost its rim: the bearing arc would end more than ~25° earlier)
MAX_ROUNDING_FACTOR = 8.0


def round_off(rim: CupRim, area_m2: float) -> CupRim:
    """The rim rounded until it has lost ``area_m2`` of meridional section [m²].

    Edge wear concentrated at the rim (microseparation's relocation) removes the
    edge's material along the path the head takes across it; hipdyn represents
    that worn edge by the larger rounding radius r′ whose profile lies ``area_m2``
    inside the original (:func:`rounding_area_m2`), capped at
    ``MAX_ROUNDING_FACTOR`` r_e.
    """
    if area_m2 <= 0.0:
        return rim
    r0 = rim.edge_radius_m
    r_max = MAX_ROUNDING_FACTOR * r0
    if rounding_area_m2(rim, rim.rounded(r_max)) <= area_m2:
        return rim.rounded(r_max)
    from scipy.optimize import brentq

    r = brentq(lambda x: rounding_area_m2(rim, rim.rounded(x)) - area_m2, r0, r_max,
               xtol=1e-9 * r0)
    return rim.rounded(r)


@numba.njit(cache=True)
def rim_contact(ex, ey, ez, r_head, ax, ay, az, r_cup, cos_b, sin_b, r_edge):
    """Where the head of centre e touches the cup: on the sphere cap or on the rim edge.

    Parameters
    ----------
    ex, ey, ez : head centre [m] from the cup centre, pelvis frame.
    r_head : head radius [m].
    ax, ay, az : unit pole axis.
    r_cup : cup radius [m].
    cos_b, sin_b : cos and sin of θ_b, half the bearing arc.
    r_edge : rim edge radius [m].

    Returns
    -------
    status : int
        ON_SPHERE, ON_EDGE or BEYOND_EDGE (the nearest point of the torus lies past
        the edge's end at the face: the head has left over the rim).
    delta : float
        Penetration [m] into the unworn surface (> 0 overlapping).
    nx, ny, nz : float
        Unit normal from the head centre towards the contact point (the force
        on the head is along −n).
    px, py, pz : float
        The contact point on the cup surface [m].
    """
    norm_e = math.sqrt(ex * ex + ey * ey + ez * ez)
    ea = ex * ax + ey * ay + ez * az
    # the sphere: inside the cone θ(e) <= θ_b (a centred head counts as inside)
    if norm_e < 1e-15 or ea >= norm_e * cos_b:
        if norm_e < 1e-15:
            nx, ny, nz = ax, ay, az
        else:
            nx, ny, nz = ex / norm_e, ey / norm_e, ez / norm_e
        return (ON_SPHERE, norm_e - (r_cup - r_head), nx, ny, nz,
                r_cup * nx, r_cup * ny, r_cup * nz)
    # the edge: the tube centre q in e's meridional half-plane
    wx, wy, wz = ex - ea * ax, ey - ea * ay, ez - ea * az
    norm_w = math.sqrt(wx * wx + wy * wy + wz * wz)
    if norm_w < 1e-15:
        # e on the axis, out of the opening: every rim point is equally far; any w
        if abs(ax) < 0.9:
            wx, wy, wz = 0.0 * ax, -az, ay
        else:
            wx, wy, wz = az, 0.0 * ay, -ax
        norm_w = math.sqrt(wx * wx + wy * wy + wz * wz)
    wx, wy, wz = wx / norm_w, wy / norm_w, wz / norm_w
    big = r_cup + r_edge
    qx = big * (cos_b * ax + sin_b * wx)
    qy = big * (cos_b * ay + sin_b * wy)
    qz = big * (cos_b * az + sin_b * wz)
    dx, dy, dz = qx - ex, qy - ey, qz - ez
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    nx, ny, nz = dx / d, dy / d, dz / d
    # the free-side normal −n in the (w, a) half-plane: γ = θ_b − atan2(n·w, n·a)
    beta = math.atan2(nx * wx + ny * wy + nz * wz, nx * ax + ny * ay + nz * az)
    status = ON_EDGE if beta >= 0.0 else BEYOND_EDGE
    px, py, pz = qx - r_edge * nx, qy - r_edge * ny, qz - r_edge * nz
    return status, r_head + r_edge - d, nx, ny, nz, px, py, pz


def edge_curvatures(rim: CupRim, gamma_rad: float) -> tuple[float, float]:
    """Principal curvatures [1/m] of the edge at γ, seen from the free side.

    Returns ``(κ_across, κ_along)``: across the edge (in the meridional plane) the
    surface is convex, ``−1/r_e``; along the rim (the parallel circle) it is
    concave, ``sin(θ_b − γ)/ρ(γ)`` with ``ρ`` the point's distance from the axis
    (Meusnier).  Convex is negative so that the head's relative curvature is
    ``1/R_h − κ``.
    """
    beta = rim.half_angle_rad - gamma_rad
    rho = rim.tube_radius_m - rim.edge_radius_m * math.sin(beta)
    return -1.0 / rim.edge_radius_m, math.sin(beta) / rho


@numba.njit(cache=True)
def profile_radius(ux, uy, uz, ax, ay, az, r_cup, cos_b, sin_b, r_edge):
    """Distance [m] from the cup centre to the unworn cup surface along the unit u.

    The sphere ``R_c`` inside the cone θ ≤ θ_b; beyond it the ray meets the edge's
    torus (its nearer intersection with the tube of radius r_e about the circle
    q) until the polar angle of the edge's end at the face, then the face plane
    ``z = z_t − r_e``; a ray that never meets the face (θ ≥ 90° over a face at
    or below the centre) returns 1 m, far from any head.  ``r_edge <= 0``: the
    sphere everywhere (a cup without a rim).
    """
    c = ux * ax + uy * ay + uz * az
    if r_edge <= 0.0 or c >= cos_b:
        return r_cup
    s = math.sqrt(max(1.0 - c * c, 0.0))
    big = r_cup + r_edge
    z_t, rho_t = big * cos_b, big * sin_b
    # the edge's end, where the rounding meets the face: (ρ_t, z_t − r_e)
    z_face = z_t - r_edge
    if rho_t * c >= z_face * s:
        # |t u − q|² = r_e² in the meridional plane, u = (s, c), q = (ρ_t, z_t)
        b = rho_t * s + z_t * c
        disc = b * b - (big * big - r_edge * r_edge)
        return b - math.sqrt(max(disc, 0.0))
    if c > 1e-12 and z_face > 0.0:
        return z_face / c
    return 1.0


@dataclass(frozen=True)
class RimLaw:
    """Rim-contact force ``F = K δ^m`` (δ the penetration into the rim edge [m]).

    Attributes
    ----------
    stiffness_N_per_m_pow : float
        K [N/m^m].
    exponent : float
        m.
    fit_error : float
        Largest relative force error of the fit at its own loads.
    """

    stiffness_N_per_m_pow: float
    exponent: float
    fit_error: float = 0.0

    def force(self, delta):
        """Normal force [N] at penetration δ [m] (0 for δ ≤ 0); arrays allowed."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        f = self.stiffness_N_per_m_pow * d ** self.exponent
        return float(f) if f.ndim == 0 else f


@dataclass(frozen=True)
class RimCut:
    """A worn rim that conforms to the head: the edge cut by a circle of the head's radius.

    In every meridional half-plane (the cut is axisymmetric, as :func:`round_off`'s
    rounding is) the cup's material inside the circle of centre ``(ρ, z)`` =
    ``(rho_m, z_m)`` and radius ``radius_m`` is worn away: the surface there is the
    circle's arc.  Where the arc meets the bearing sphere it leaves a crest, not a
    tangent junction (:func:`conform_off`).
    """

    rho_m: float
    z_m: float
    radius_m: float

    def apply(self, axis: np.ndarray, points_m: np.ndarray) -> np.ndarray:
        """``points_m`` (…, 3) of the unworn cup surface moved onto the arc where the
        cut removed the material under them (the others unchanged)."""
        p = np.asarray(points_m, dtype=float)
        z = p @ axis
        radial = p - z[..., None] * axis
        rho = np.linalg.norm(radial, axis=-1)
        dr, dz = rho - self.rho_m, z - self.z_m
        dist = np.hypot(dr, dz)
        inside = dist < self.radius_m
        if not inside.any():
            return p
        scale = self.radius_m / np.where(dist > 0.0, dist, 1.0)
        unit = radial / np.where(rho > 0.0, rho, 1.0)[..., None]
        moved = ((self.z_m + dz * scale)[..., None] * axis
                 + (self.rho_m + dr * scale)[..., None] * unit)
        return np.where(inside[..., None], moved, p)

    def section(self, rim: CupRim) -> tuple[float, float, float]:
        """(across [m], depth [m], area [m²]) of what the cut removed from ``rim``'s
        profile: the length of profile it spans, its deepest point along the
        circle's radius and the meridional area."""
        return _cut_section(rim, self)


def profile_points(rim: CupRim, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cup's meridian profile at arc lengths s [m] from the tangent point.

    Returns ``(ρ, z)`` [m]: distance from the axis and height along it, for the
    sphere (s < 0), the edge's torus (0 ≤ s ≤ r_e θ_b) and the flat face beyond.
    """
    s = np.asarray(s_m, dtype=float)
    rc, re, tb = rim.cup_radius_m, rim.edge_radius_m, rim.half_angle_rad
    theta = tb + np.minimum(s, 0.0) / rc
    beta = tb - np.clip(s / re, 0.0, tb)
    beyond = np.maximum(s - re * tb, 0.0)
    rho = np.where(s < 0.0, rc * np.sin(theta),
                   rim.tube_radius_m - re * np.sin(beta) + beyond)
    z = np.where(s < 0.0, rc * np.cos(theta), rim.tube_height_m - re * np.cos(beta))
    return rho, z


#: how far along the face beyond the edge a cut's profile is sampled [m]
FACE_REACH_M = 5e-3


def profile_arc_m(rim: CupRim) -> tuple[float, float]:
    """(s_pole, s_face): the profile arc lengths of the pole (the whole bearing sphere
    lies between it and the tangent point, s = 0) and of :data:`FACE_REACH_M` along the
    face beyond the edge."""
    return (-rim.cup_radius_m * rim.half_angle_rad,
            rim.edge_radius_m * rim.half_angle_rad + FACE_REACH_M)


def _profile_samples(rim: CupRim, n: int = 20000) -> np.ndarray:
    """(n, 2) points (ρ, z) of ``rim``'s profile from the pole through the edge onto the
    face (:func:`profile_arc_m`): a cut however deep lies inside it."""
    s = np.linspace(*profile_arc_m(rim), n)
    return np.column_stack(profile_points(rim, s))


def _cut_section(rim: CupRim, cut: RimCut, prof: np.ndarray | None = None
                 ) -> tuple[float, float, float]:
    """:meth:`RimCut.section`; ``prof`` the rim's :func:`_profile_samples` when the
    caller has them (a root search evaluates many cuts of one rim)."""
    if prof is None:
        prof = _profile_samples(rim)
    d = np.hypot(prof[:, 0] - cut.rho_m, prof[:, 1] - cut.z_m)
    inside = np.flatnonzero(d < cut.radius_m)
    if inside.size < 2:
        return 0.0, 0.0, 0.0
    seg = prof[inside[0]:inside[-1] + 1]
    # the arc back from the last point inside to the first, on the circle (the minor arc)
    a0 = math.atan2(seg[0, 1] - cut.z_m, seg[0, 0] - cut.rho_m)
    a1 = math.atan2(seg[-1, 1] - cut.z_m, seg[-1, 0] - cut.rho_m)
    span = (a0 - a1 + math.pi) % (2.0 * math.pi) - math.pi
    phi = a1 + np.linspace(0.0, span, 200)
    arc = np.column_stack([cut.rho_m + cut.radius_m * np.cos(phi),
                           cut.z_m + cut.radius_m * np.sin(phi)])
    ring = np.vstack([seg, arc])
    x, y = ring[:, 0] - ring[0, 0], ring[:, 1] - ring[0, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    across = float(np.sum(np.hypot(*np.diff(seg, axis=0).T)))
    return across, float(cut.radius_m - d[inside].min()), area


def conform_off(rim: CupRim, area_m2: float, head_radius_m: float,
                rest_centre_m) -> RimCut | None:
    """The rim worn by ``area_m2`` of meridional section into the head's shape.

    Under microseparation the head rests on the edge in swing (its centre at
    ``rest_centre_m``, pelvis frame: the most separated state on the edge) and
    relocates across it as the load rises; the material it removes is that under its
    own sphere.  hipdyn represents the worn edge by the head's circle (radius R_h) in
    the meridional plane, centred at the rest centre and sunk into the edge towards
    the rounding's centre line (along the contact normal) until the section it removes
    is ``area_m2`` (:class:`RimCut`).  Nothing is fitted: the arc's junction with the
    bearing sphere is a crest whose angle follows from R_h, R_c and the separation
    (about ``|e|/R_c`` rad), where :func:`round_off`'s rounding is tangent.  None when
    nothing is worn.
    """
    if area_m2 <= 0.0:
        return None
    from scipy.optimize import brentq

    e = np.asarray(rest_centre_m, dtype=float)
    z = float(e @ rim.axis)
    c0 = np.array([float(np.linalg.norm(e - z * rim.axis)), z])
    toward = np.array([rim.tube_radius_m, rim.tube_height_m]) - c0
    toward /= np.linalg.norm(toward)

    def cut(depth):
        c = c0 + depth * toward
        return RimCut(float(c[0]), float(c[1]), float(head_radius_m))

    prof = _profile_samples(rim)         # sampled once for the whole root search

    def excess(depth):
        return _cut_section(rim, cut(depth), prof)[2] - area_m2

    top = MAX_ROUNDING_FACTOR * rim.edge_radius_m
    if excess(top) <= 0.0:
        return cut(top)
    # the rest centre (the dynamics' penetrating one) may already reach µm into the edge:
    # the bracket starts with the circle drawn back clear of it
    low = -rim.edge_radius_m
    return cut(brentq(excess, low, top, xtol=1e-12))
