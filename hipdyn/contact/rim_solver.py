"""Pressure where the head bears on the cup's rounded rim edge, and the force law fitted to it.

The rim contact is a long thin band: along the rim the head (radius R_h) lies
in the edge's concave parallel circle, nearly conformal (relative curvature
``1/R_h − sin β/ρ``, β = θ_b − γ), while across the edge it meets the convex
rounding of radius r_e (``1/R_h + 1/r_e``).  At 0.05–5 kN on a 1 mm edge the
band is some 20–150 µm wide and millimetres long.  A square grid sized for the
length cannot see the width (and a sharp corner has no width at all: its
pressure grows without bound as the grid refines), so the rim gets its own
grid of rectangular cells in developed coordinates:

* ``x``: arc length along the parallel circle through the band centre
  (azimuth ψ about the cup axis times that circle's radius ρ₀);
* ``y``: arc length along the cup's meridian profile, measured from the
  tangent point where the bearing sphere ends (``s = 0``): the sphere for
  ``s < 0`` (polar angle ``θ_b + s/R_c``), the edge's torus for
  ``0 ≤ s ≤ r_e θ_b`` (``γ = s/r_e``), the flat face beyond.

Every cell centre is a point P of the real cup surface; its rigid gap to the
(possibly displaced) head sphere is exact, ``|P − e| − R_h``, so the edge's
radius is in the gap (sphere, torus and face with their true curvatures and
the kinks they do not have).  The pressure then comes from the elastic
half-space solver (:class:`hipdyn.contact.halfspace.HalfSpaceSolver`, with
``dx ≠ dy``) or, for a polyethylene liner, from the elastic foundation on the
same cells.  Approximations: for the half-space the band is treated as flat
(the normal turns by ``x/ρ₀`` along it: the resultant along the contact normal
is 0.6 % below ``Σ p A = F`` at 1 kN, 1.7 % at 5 kN on the founding geometry);
the foundation, local, weights each cell by its true area and the cosine of its
normal (:meth:`RimBand.load_weights`) and may wrap round the rim; worn depths, when passed, are
read from the surfaces' lookup grids by direction (smoothed over a node spacing).

:func:`rim_law` fits ``F = K δ^m`` to such solves over 50 N–5 kN in a
representative edge configuration (:data:`REFERENCE_SEPARATION_M`): the force
law of the rim contact for the dynamics.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from hipdyn.contact.halfspace import ContactSolution, FoundationSolver, HalfSpaceSolver
from hipdyn.contact.rim import (
    BEYOND_EDGE,
    ON_EDGE,
    CupRim,
    RimCut,
    RimLaw,
    edge_curvatures,
    profile_arc_m,
    profile_points,
    rim_contact,
)

#: pressure tolerance of the rim solves (Σ|Δp|/Σp)
RIM_TOLERANCE = 1e-6
#: band grid cells along the rim and across the edge
RIM_CELLS_ALONG, RIM_CELLS_ACROSS = 64, 48
#: grid half-extent at the start, in the Hertz ellipse's semi-axes; growth when the
#: contact reaches a border
RIM_WINDOW_HERTZ, RIM_WINDOW_GROWTH = 1.6, 1.3
#: the band's half-extents are rounded up onto a geometric ladder of this ratio (the
#: growth's square root, so a grown band stays on it) from :data:`RIM_LADDER_BASE_M`: the
#: rows of a cycle at similar forces then share a band grid, its kernel transforms and its
#: last pressure as their warm start (each new extent cost a kernel build and a cold solve)
RIM_WINDOW_STEP = math.sqrt(RIM_WINDOW_GROWTH)
RIM_LADDER_BASE_M = 1e-6
#: band grids (their solvers and warm starts) a rim solver keeps, the least recent dropped
RIM_GRIDS_KEPT = 8
#: the band is never longer than this fraction of the rim's circle radius: flatness for
#: the half-space; the elastic foundation, local, runs on the curved band (weighted by
#: each cell's area and the cosine of its normal to the load) up to ±69°
RIM_MAX_HALF_LENGTH = 0.4
RIM_MAX_HALF_LENGTH_FOUNDATION = 3.1
#: the representative edge configuration of :func:`rim_law`: the head centre this far
#: from the cup centre, out of the opening over the edge [m]
REFERENCE_SEPARATION_M = 0.5e-3
#: loads of the fit [N] (log-spaced over the range of gait forces on the rim)
FIT_LOADS_N = (50.0, 160.0, 500.0, 1600.0, 5000.0)


# -- Hertz's elliptical contact (the closed form the band solver is tested against) ---------

@dataclass(frozen=True)
class HertzEllipse:
    """Hertz contact of two bodies with gap ``A x² + B y²`` (A ≤ B) under force F.

    Attributes
    ----------
    a_m, b_m : semi-axes along x and y (a ≥ b).
    p0_Pa : peak pressure ``3F/(2π a b)``.
    approach_m : rigid approach δ.
    """

    a_m: float
    b_m: float
    p0_Pa: float
    approach_m: float


def hertz_ellipse(curv_a: float, curv_b: float, force_N: float, estar_Pa: float
                  ) -> HertzEllipse:
    """Hertz's closed form for the gap ``A x² + B y²`` [1/m] (``A ≤ B``), composite E*.

    With the eccentricity e (``b² = a²(1 − e²)``) and K, E the complete elliptic
    integrals of modulus e: ``B/A = (E/(1−e²) − K)/(K − E)``;
    ``a³ = 3F(K − E)/(2π E* e² A)``; ``p0 = 3F/(2π a b)``; ``δ = p0 b K/E*``.
    K is evaluated as ``ellipkm1(1 − e²)`` so that ratios of 10³ and more keep
    their digits.
    """
    if not 0.0 < curv_a <= curv_b:
        raise ValueError("hertz_ellipse needs 0 < A <= B")
    # scipy.optimize costs 0.8 s to import: only where a rim is solved (a run whose rim law
    # is stored, rim_law, needs neither)
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipkm1

    ratio = curv_b / curv_a
    if ratio < 1.0 + 1e-9:
        a = (3.0 * force_N / (8.0 * estar_Pa * curv_a)) ** (1.0 / 3.0)    # R = 1/(2A)
        p0 = 3.0 * force_N / (2.0 * math.pi * a * a)
        return HertzEllipse(a, a, p0, 2.0 * curv_a * a * a)

    def mismatch(log_p):
        p = math.exp(log_p)               # p = 1 − e²
        k, e = ellipkm1(p), ellipe(1.0 - p)
        return (e / p - k) / (k - e) - ratio

    log_p = brentq(mismatch, math.log(1e-14), math.log(1.0 - 1e-9), xtol=1e-14, rtol=1e-13)
    p = math.exp(log_p)
    k, e = ellipkm1(p), ellipe(1.0 - p)
    a = (3.0 * force_N * (k - e) / (2.0 * math.pi * estar_Pa * (1.0 - p) * curv_a)) ** (1 / 3)
    b = a * math.sqrt(p)
    p0 = 3.0 * force_N / (2.0 * math.pi * a * b)
    return HertzEllipse(a, b, p0, p0 * b * k / estar_Pa)


# -- the band grid -------------------------------------------------------------------------

@dataclass
class RimBand:
    """A grid of ``nx × ny`` rectangular cells on the rim, in developed coordinates.

    Attributes
    ----------
    rim : CupRim
    w : (3,) unit vector ⟂ the axis: the meridional half-plane of the band centre.
    centre_s_m : float
        Profile arc length of the band centre (from the tangent point).
    half_length_m, half_width_m : float
        Half extents along the rim (x) and across the edge (y).
    nx, ny : int
    cut : RimCut or None
        The worn rim's conforming cut (:func:`hipdyn.contact.rim.conform_off`): the cells
        it reaches lie on its arc.
    """

    rim: CupRim
    w: np.ndarray
    centre_s_m: float
    half_length_m: float
    half_width_m: float
    nx: int = RIM_CELLS_ALONG
    ny: int = RIM_CELLS_ACROSS
    cut: RimCut | None = None

    @property
    def dx_m(self) -> float:
        return 2.0 * self.half_length_m / self.nx

    @property
    def dy_m(self) -> float:
        return 2.0 * self.half_width_m / self.ny

    def x_m(self) -> np.ndarray:
        """(nx,) cell-centre arc lengths along the rim [m]."""
        return (np.arange(self.nx) + 0.5) * self.dx_m - self.half_length_m

    def s_m(self) -> np.ndarray:
        """(ny,) cell-centre profile arc lengths [m] (from the tangent point)."""
        return self.centre_s_m + (np.arange(self.ny) + 0.5) * self.dy_m - self.half_width_m

    def points(self) -> np.ndarray:
        """(nx, ny, 3) cup-surface points of the cell centres [m], pelvis frame (read-only).

        Computed once per band: a solve reads them for the gap, the load weights and
        the nodes the band reaches.
        """
        cached = self.__dict__.get("_points")
        if cached is None:
            cached = self.__dict__["_points"] = self._points_of()
            cached.flags.writeable = False
        return cached

    def _points_of(self) -> np.ndarray:
        a = self.rim.axis
        v = np.cross(a, self.w)
        rho, z = profile_points(self.rim, self.s_m())
        rho0 = float(profile_points(self.rim, np.array([self.centre_s_m]))[0][0])
        psi = self.x_m() / rho0
        radial = np.cos(psi)[:, None] * self.w + np.sin(psi)[:, None] * v      # (nx, 3)
        pts = z[None, :, None] * a + rho[None, :, None] * radial[:, None, :]
        return pts if self.cut is None else self.cut.apply(a, pts)

    def load_weights(self, centre_m: np.ndarray) -> np.ndarray:
        """(nx, ny) each cell's share of the load along the contact normal, per ``dx dy``.

        Its true area over ``dx dy`` (``ρ(s)/ρ₀``: the parallel circles' radii) times
        the cosine between the head's radius through the cell and through the band
        centre (at contact the head's radius is the surface normal).
        """
        pts = self.points()
        d = pts - np.asarray(centre_m, dtype=float)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        n0 = d[self.nx // 2, self.ny // 2] if self.nx % 2 else 0.5 * (
            d[self.nx // 2 - 1, self.ny // 2] + d[self.nx // 2, self.ny // 2])
        n0 = n0 / np.linalg.norm(n0)
        rho, _ = profile_points(self.rim, self.s_m())
        rho0 = float(profile_points(self.rim, np.array([self.centre_s_m]))[0][0])
        return np.maximum(d @ n0, 0.0) * (rho / rho0)[None, :]

    def gap(self, centre_m: np.ndarray, head_radius_m: float) -> np.ndarray:
        """Exact rigid gap [m] from the head sphere of centre e to each cell, (nx, ny)."""
        d = self.points() - np.asarray(centre_m, dtype=float)
        return np.sqrt(np.einsum("ijk,ijk->ij", d, d)) - head_radius_m


def meridian_of(rim: CupRim, centre_m: np.ndarray) -> np.ndarray:
    """Unit vector ⟂ the axis in the head centre's meridional half-plane."""
    e = np.asarray(centre_m, dtype=float)
    w = e - (e @ rim.axis) * rim.axis
    norm = np.linalg.norm(w)
    if norm < 1e-15:
        helper = np.array([1.0, 0.0, 0.0]) if abs(rim.axis[0]) < 0.9 else np.array([0, 1.0, 0])
        w = np.cross(rim.axis, helper)
        norm = np.linalg.norm(w)
    return w / norm


def edge_angle(rim: CupRim, centre_m: np.ndarray, head_radius_m: float) -> tuple[int, float]:
    """``(status, γ)``: where on the edge a head of centre e touches (γ [rad] from the tangent)."""
    e = np.asarray(centre_m, dtype=float)
    status, _, nx, ny, nz = rim_contact(e[0], e[1], e[2], head_radius_m, *rim.as_tuple())[:5]
    w = meridian_of(rim, e)
    n = np.array([nx, ny, nz])
    beta = math.atan2(float(n @ w), float(n @ rim.axis))
    return int(status), rim.half_angle_rad - beta


def head_on_edge(rim: CupRim, head_radius_m: float, gamma_rad: float, w: np.ndarray
                 ) -> np.ndarray:
    """Head centre [m] that just touches the edge at γ in the half-plane of w."""
    beta = rim.half_angle_rad - gamma_rad
    q = rim.tube_height_m * rim.axis + rim.tube_radius_m * np.asarray(w)
    n = math.sin(beta) * np.asarray(w) + math.cos(beta) * rim.axis
    return q - (head_radius_m + rim.edge_radius_m) * n


def head_at_separation(rim: CupRim, head_radius_m: float, separation_m: float,
                       w: np.ndarray) -> np.ndarray:
    """Head centre touching the edge in the half-plane of w at ``|e| = separation_m``.

    ``|e|`` grows monotonically with γ from the clearance at the tangent point.
    """
    from scipy.optimize import brentq

    def excess(gamma):
        return np.linalg.norm(head_on_edge(rim, head_radius_m, gamma, w)) - separation_m

    top = rim.half_angle_rad
    if excess(0.0) >= 0.0:
        return head_on_edge(rim, head_radius_m, 0.0, w)
    if excess(top) <= 0.0:
        return head_on_edge(rim, head_radius_m, top, w)
    return head_on_edge(rim, head_radius_m, brentq(excess, 0.0, top, xtol=1e-12), w)


@dataclass
class RimSolution:
    """The rim pressure of one state.

    Attributes
    ----------
    band : RimBand
    solution : ContactSolution
        ``pressure_Pa`` (nx, ny) on the band's cells, ``approach_m`` the elastic
        approach δ beyond touching.
    touching_centre_m : (3,) head centre at which the rigid gap just closes.
    gamma_rad : float
        Edge angle of the contact (from the tangent point).
    truncated : bool
        The contact reaches the band's ends at its longest (``RIM_MAX_HALF_LENGTH``
        ρ₀ rounded down onto the band ladder, up to 13 % less): the load is carried over
        more of the rim than the flat band holds
        (soft liners: the pressure there is too high, the approach too deep).
    force_N : float
        The normal force the band carries.
    """

    band: RimBand
    solution: ContactSolution
    touching_centre_m: np.ndarray
    gamma_rad: float
    truncated: bool = False
    force_N: float = 0.0

    @property
    def peak_pressure_Pa(self) -> float:
        return float(self.solution.pressure_Pa.max(initial=0.0))


    @property
    def worn_length_m(self) -> float:
        """The band's effective length along the rim, ``∫q dx / max q`` [m] (q the line
        load): π a/2 for an elliptic band of half-length a."""
        q = self.solution.pressure_Pa.sum(axis=1)
        peak = float(q.max(initial=0.0))
        return float(q.sum() * self.band.dx_m / peak) if peak > 0.0 else 0.0

    @property
    def line_load_N_per_m(self) -> float:
        """Largest load per unit length along the rim, ``max_x Σ_y p dy`` [N/m]."""
        return float((self.solution.pressure_Pa.sum(axis=1) * self.band.dy_m).max(initial=0.0))


class RimSolver:
    """Band pressure on the rim for one geometry and material.

    Parameters
    ----------
    rim : CupRim
    head_radius_m : float
    estar_Pa : float
        Composite modulus (half-space); ignored with ``foundation_modulus_Pa_per_m``.
    foundation_modulus_Pa_per_m : float, optional
        Elastic-foundation modulus ``K_ef`` (polyethylene liners); 0 = half-space.
    nx, ny : int
        Cells along the rim and across the edge.
    """

    def __init__(self, rim: CupRim, head_radius_m: float, estar_Pa: float,
                 foundation_modulus_Pa_per_m: float = 0.0, nx: int = RIM_CELLS_ALONG,
                 ny: int = RIM_CELLS_ACROSS):
        self.rim, self.head_radius = rim, float(head_radius_m)
        self.estar, self.kef = float(estar_Pa), float(foundation_modulus_Pa_per_m)
        self.nx, self.ny = int(nx), int(ny)
        self.max_half_length = (RIM_MAX_HALF_LENGTH_FOUNDATION if self.kef > 0.0
                                else RIM_MAX_HALF_LENGTH)
        # (dx, dy) -> [solver, its last pressure], least recently used first
        self._grids: OrderedDict = OrderedDict()
        #: warm-start each solve from the last on its band grid (the cycles' solves:
        #: :meth:`reset` at each cycle's start); False: every solve cold
        self.warm = False
        #: band grids built (a solver each: its kernel transforms)
        self.grids_built = 0
        #: the worn rim's conforming cut (None: the rim's own profile)
        self.cut: RimCut | None = None

    def _grid(self, dx, dy) -> list:
        """[solver, last pressure or None] of the band grid with cells dx × dy."""
        key = (dx, dy)
        entry = self._grids.get(key)
        if entry is None:
            if self.kef > 0.0:
                solver = FoundationSolver(self.nx, dx, self.kef, dy_m=dy, m=self.ny)
            else:
                solver = HalfSpaceSolver(self.nx, dx, self.estar, dy_m=dy, m=self.ny)
            entry = self._grids[key] = [solver, None]
            self.grids_built += 1
            if len(self._grids) > RIM_GRIDS_KEPT:
                self._grids.popitem(last=False)
        else:
            self._grids.move_to_end(key)
        return entry

    def reset(self) -> None:
        """Forget the warm starts: the next solves start cold (a cycle's first, so that a
        resumed run repeats an uninterrupted one)."""
        for entry in self._grids.values():
            entry[1] = None

    @staticmethod
    def on_ladder(extent_m: float, down: bool = False) -> float:
        """``extent_m`` rounded up (``down``: down) onto the ladder of :data:`RIM_WINDOW_STEP`."""
        x = math.log(extent_m / RIM_LADDER_BASE_M) / math.log(RIM_WINDOW_STEP)
        k = math.floor(x + 1e-9) if down else math.ceil(x - 1e-9)
        return RIM_LADDER_BASE_M * RIM_WINDOW_STEP ** k

    def window(self, gamma_rad: float, force_N: float) -> tuple[float, float]:
        """Initial half-length and half-width [m] from Hertz's ellipse at the edge angle."""
        rim = self.rim
        k_across, k_along = edge_curvatures(rim, min(max(gamma_rad, 0.0), rim.half_angle_rad))
        a_curv = max(0.5 * (1.0 / self.head_radius - k_along), 1e-3)
        b_curv = 0.5 * (1.0 / self.head_radius - k_across)
        estar = self.estar if self.kef <= 0.0 else 1e9          # only a first guess
        h = hertz_ellipse(min(a_curv, b_curv), max(a_curv, b_curv), max(force_N, 1.0), estar)
        rho0 = rim.tube_radius_m - rim.edge_radius_m * math.sin(rim.half_angle_rad - gamma_rad)
        half_len = min(RIM_WINDOW_HERTZ * h.a_m, self.max_half_length * rho0)
        return half_len, RIM_WINDOW_HERTZ * h.b_m

    def solve(self, centre_m: np.ndarray, force_N: float, window=None,
              tol: float = RIM_TOLERANCE, grow: bool = True) -> RimSolution:
        """Pressure carrying ``force_N`` for a head whose centre is at e (or on its line).

        The head is moved along its contact normal until the rigid gap just closes
        (so e may be the dynamics' penetrating centre); the band is centred on the
        contact's edge angle.  ``window`` = (half_length, half_width) [m] fixes the
        grid (no growth); otherwise it starts from Hertz's ellipse and grows
        while the contact reaches a border.  The edge is the rim's own profile: a worn
        rim is passed as its rounded self (:func:`hipdyn.contact.rim.round_off`).
        """
        rim = self.rim
        e = np.asarray(centre_m, dtype=float)
        status, gamma = edge_angle(rim, e, self.head_radius)
        if status == BEYOND_EDGE:
            raise ValueError("the head centre is beyond the edge (dislocated): no rim contact")
        w = meridian_of(rim, e)
        if self.cut is not None:
            centre_s, touching = self._touch_cut(e, w)
            gamma = min(max(centre_s / rim.edge_radius_m, 0.0), rim.half_angle_rad)
        else:
            gamma = max(gamma, 0.0) if status == ON_EDGE else 0.0
            touching = head_on_edge(rim, self.head_radius, gamma, w)
            centre_s = rim.edge_radius_m * gamma
        # the length cap follows the rim's radius at the contact, which varies from row to
        # row: on the ladder too (rounded down, so that it stays a cap)
        cap = self.on_ladder(self.max_half_length
                             * float(profile_points(rim, np.array([centre_s]))[0][0]), down=True)
        if window is not None:
            half_len, half_wid = window
        else:
            half_len, half_wid = self.window(gamma, force_N)
            half_len, half_wid = min(self.on_ladder(half_len), cap), self.on_ladder(half_wid)
        for _ in range(12):
            band = RimBand(rim, w, centre_s, half_len, half_wid, self.nx, self.ny, self.cut)
            # exact touching: the gap is ≥ 0 and vanishes at the contact point (not
            # necessarily a cell centre), so the approach is measured from touching
            gap = np.maximum(band.gap(touching, self.head_radius), 0.0)
            grid = self._grid(band.dx_m, band.dy_m)
            solver = grid[0]
            if self.kef > 0.0:
                sol = solver.solve(gap, force_N, weights=band.load_weights(touching))
            else:
                sol = solver.solve(gap, force_N, warm=grid[1] if self.warm else None, tol=tol)
            grid[1] = sol.pressure_Pa
            p = sol.pressure_Pa
            along = p[0].any() or p[-1].any()
            across = p[:, 0].any() or p[:, -1].any()
            if not grow or window is not None or not (along or across):
                break
            if along and half_len < cap:
                half_len = min(self.on_ladder(half_len * RIM_WINDOW_GROWTH), cap)
            elif across:
                half_wid = self.on_ladder(half_wid * RIM_WINDOW_GROWTH)
            else:
                break
        return RimSolution(band, sol, touching, gamma, bool(along),
                           float(force_N))


    def _touch_cut(self, centre_m: np.ndarray, w: np.ndarray) -> tuple[float, np.ndarray]:
        """(profile arc length s*, touching head centre) on the cut rim for a head at e.

        The worn profile has a crest, so the contact is found on it directly: the point
        of the cut cup's meridional profile (in the head centre's half-plane) nearest to
        the head sphere, by a scan of the whole profile from the pole onto the face
        refined to below a tenth of a micrometre, and the head moved along the line
        through it until the rigid gap closes there.
        """
        rim, e = self.rim, np.asarray(centre_m, dtype=float)
        lo, hi = profile_arc_m(rim)        # the whole profile: a deep cut's crest too
        for _ in range(4):
            s = np.linspace(lo, hi, 1601)
            rho, z = profile_points(rim, s)
            pts = self.cut.apply(rim.axis, z[:, None] * rim.axis + rho[:, None] * w)
            gap = np.linalg.norm(pts - e, axis=1) - self.head_radius
            k = int(np.argmin(gap))
            step = s[1] - s[0]
            lo, hi = s[max(k - 1, 0)] - step, s[min(k + 1, len(s) - 1)] + step
            if step < 1e-7:
                break
        p = pts[k]
        u = (p - e) / np.linalg.norm(p - e)
        return float(s[k]), e + float(gap[k]) * u


# -- the force law for the dynamics ---------------------------------------------------------

def fit_rim_law(solver: RimSolver, loads_N=FIT_LOADS_N,
                separation_m: float = REFERENCE_SEPARATION_M) -> RimLaw:
    """``F = K δ^m`` by least squares in log–log through solves at ``loads_N``.

    The head centre sits ``separation_m`` from the cup centre in the half-plane
    of an arbitrary w ⟂ axis (the rim is axisymmetric), touching the edge.
    """
    rim = solver.rim
    w = meridian_of(rim, np.zeros(3))
    e = head_at_separation(rim, solver.head_radius, separation_m, w)
    loads = np.asarray(loads_N, dtype=float)
    approach = np.array([solver.solve(e, f).solution.approach_m for f in loads])
    m, log_k = np.polyfit(np.log(approach), np.log(loads), 1)
    law = RimLaw(float(math.exp(log_k)), float(m))
    err = float(np.max(np.abs(law.force(approach) / loads - 1.0)))
    return RimLaw(law.stiffness_N_per_m_pow, law.exponent, err)


#: the stored laws' file names in the kernel cache's keyed folder (rim_solver.py is among
#: the sources that key it, so an edit to the solver or its fit starts an empty folder)
_STORED_LAW = "rim-law-{}.json"


@lru_cache(maxsize=32)
def _cached_law(r_cup, half_angle, r_edge, r_head, estar, kef, separation) -> RimLaw:
    """The fitted law, read from the kernel cache's folder when a run stored it there.

    The fit costs five band solves and the first Python calls of the compiled rim
    contact (about 0.7 s with scipy.optimize's import, which a stored law skips:
    more than the whole dynamics of a one-cycle run).  The file holds the fitted
    numbers, keyed by the exact inputs; an unreadable or foreign file is refitted.
    """
    from hipdyn.atomic import write_text_atomic
    from hipdyn.errors import HipdynError
    from hipdyn.jitcache import activate

    # the exact inputs, as hexadecimal floats (the file name's key and the record's check)
    inputs = [float(x).hex() for x in (r_cup, half_angle, r_edge, r_head, estar, kef,
                                       separation)]
    key = hashlib.sha256(repr(tuple(inputs)).encode()).hexdigest()[:24]
    path = activate() / _STORED_LAW.format(key)
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
        if stored.get("inputs") == inputs:
            return RimLaw(float(stored["stiffness_N_per_m_pow"]), float(stored["exponent"]),
                          float(stored["fit_error"]))
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    rim = CupRim(np.array([0.0, 0.0, 1.0]), r_cup, half_angle, r_edge)
    law = fit_rim_law(RimSolver(rim, r_head, estar, kef), separation_m=separation)
    record = {"inputs": inputs,
              "stiffness_N_per_m_pow": law.stiffness_N_per_m_pow, "exponent": law.exponent,
              "fit_error": law.fit_error}
    # a cache that cannot be written only costs the fit next time
    with contextlib.suppress(OSError, HipdynError):
        write_text_atomic(path, json.dumps(record))
    return law


def rim_solver(case) -> RimSolver:
    """The rim solver of a case: its geometry and its couple's contact law."""
    from hipdyn.contact.laws import HertzContact, foundation_modulus

    rim = CupRim.of(case.geometry)
    estar = HertzContact.from_case(case).effective_modulus_Pa
    kef = foundation_modulus(case) if case.contact.model == "elastic-foundation" else 0.0
    return RimSolver(rim, case.geometry.head_radius_m, estar, kef)


def rim_law(case, separation_m: float | None = None) -> RimLaw:
    """The rim force law of a case, fitted to the band solver (cached per geometry/material).

    ``separation_m``: the head centre's distance from the cup centre in the
    fitted configuration (default :data:`REFERENCE_SEPARATION_M`; a run with a
    set microseparation may pass its displacement).  The stiffness depends on it
    (the head sits further round the edge, where the rim is less conformal):
    for the founding case K falls from 1.96e11 to 0.75e11 N/m^1.5 between 0.2 and
    2 mm, while m stays 1.50–1.52.  The rim is axisymmetric about the cup axis, so
    the law does not depend on the cup's orientation; it is fitted with the axis z.
    Cost: five band solves, ~0.2 s, once per inputs: the law is stored (`_cached_law`).
    """
    s = rim_solver(case)
    sep = REFERENCE_SEPARATION_M if separation_m is None else float(separation_m)
    return _cached_law(s.rim.cup_radius_m, s.rim.half_angle_rad, s.rim.edge_radius_m,
                       s.head_radius, s.estar, s.kef, sep)
