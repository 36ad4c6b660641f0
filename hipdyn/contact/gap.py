"""The gap between the worn head and the worn cup, exact, node by node and on a contact grid.

Geometry (SI, pelvis frame, origin at the cup centre): the worn cup surface
along the direction u is ``(R_cup + h_cup(u)) u``; the worn head surface is the
sphere of radius ``R_head`` about the head centre ``e``, less the head's depth
``h_head`` read in the femur frame at ``Rᵀ v`` (v the direction from e).  The
gap at a cup point P is its distance to the head surface along the head's
radius through P::

    g = |P − e| − R_head + h_head(Rᵀ v),   v = (P − e)/|P − e|

exact for the spheres and to the square of the wear slope (~1e-3) for the worn
surfaces.  Expanding ``|P − e|`` to first order gives the familiar linearised
gap ``c + h_cup(u) + h_head(Rᵀu) − e·u``; the two differ by
``(|e|² − (e·u)²)/(2R)`` and by reading the head's depth at v instead of u,
which matters once wear depth or offset approach the clearance.

The pressure solvers work on a flat grid of square cells: the tangent plane
at the contact direction n with an orthographic map, a grid point (x, y)
standing for the cup direction ``u = (x t₁ + y t₂)/R_cup + √(1 − ρ²/R_cup²) n``.
The cup's unworn radius along u is its profile's
(:func:`hipdyn.contact.rim.profile_radius`: the sphere within the bearing arc,
the rim edge and the face beyond) when the cup's rim is passed; a cup node's depth
is measured along its direction u, like the sphere's (on the edge the surface
normal leans from u by about the edge angle γ, so there the depth is the normal
depth over cos γ; at the contact's γ ≲ 5° this is within 0.4 %).
Depths are read from the surfaces' latitude–longitude lookup grids
(:meth:`hipdyn.wear.surface.WornSurface.derived`), which interpolate the node
depths; so head and cup wear enter node by node.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numba
import numpy as np

from hipdyn.contact.lookup import depth_lookup
from hipdyn.contact.rim import profile_radius


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors t₁, t₂ completing the unit vector n to a right-handed frame.

    ``t₁ = h × n / |h × n|`` with the helper h = z (x when n is within 26° of z),
    ``t₂ = n × t₁``.  The cross products are written out on floats (a tenth of
    ``np.cross``'s cost on 3-vectors, called once per solve) in its own order of
    operations, so the frame is bit for bit the same.
    """
    n = np.asarray(n, dtype=float)
    n0, n1, n2 = float(n[0]), float(n[1]), float(n[2])
    h0, h1, h2 = (0.0, 0.0, 1.0) if abs(n2) < 0.9 else (1.0, 0.0, 0.0)
    t1 = np.array([h1 * n2 - h2 * n1, h2 * n0 - h0 * n2, h0 * n1 - h1 * n0])
    t1 /= np.linalg.norm(t1)
    a0, a1, a2 = float(t1[0]), float(t1[1]), float(t1[2])
    return t1, np.array([n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0])


#: the ``rim`` argument of a cup without a rim edge: the sphere in every direction
NO_RIM = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 0.0])


def rim_array(rim) -> np.ndarray:
    """The ``rim`` argument of the gap functions for a :class:`hipdyn.contact.rim.CupRim`.

    ``[a_x, a_y, a_z, cos θ_b, sin θ_b, r_e]``; None gives :data:`NO_RIM`.
    """
    if rim is None:
        return NO_RIM
    a = rim.axis
    return np.array([a[0], a[1], a[2], math.cos(rim.half_angle_rad),
                     math.sin(rim.half_angle_rad), rim.edge_radius_m], dtype=float)


@numba.njit(cache=True, nogil=True)
def _gap_at_directions(dirs, e, r, grid_cup, grid_head, r_cup, r_head, worn, rim):
    """Exact gap [m] at each cup direction u of ``dirs`` (pelvis frame); the cup's unworn
    radius along u is its profile's (sphere, then the rim edge beyond θ_b).

    One loop, written out: as a call per cell to a compiled helper (arrays passed
    cell by cell, not inlined across the cached functions) it took 1.5x as long.
    """
    out = np.empty(dirs.shape[0])
    ax, ay, az, cos_b, sin_b, r_edge = rim[0], rim[1], rim[2], rim[3], rim[4], rim[5]
    for i in range(dirs.shape[0]):
        ux, uy, uz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        rho = profile_radius(ux, uy, uz, ax, ay, az, r_cup, cos_b, sin_b, r_edge)
        if worn:
            rho += depth_lookup(grid_cup, ux, uy, uz)
        px, py, pz = rho * ux - e[0], rho * uy - e[1], rho * uz - e[2]
        d = math.sqrt(px * px + py * py + pz * pz)
        g = d - r_head
        if worn:
            vx, vy, vz = px / d, py / d, pz / d
            hx = r[0, 0] * vx + r[1, 0] * vy + r[2, 0] * vz
            hy = r[0, 1] * vx + r[1, 1] * vy + r[2, 1] * vz
            hz = r[0, 2] * vx + r[1, 2] * vy + r[2, 2] * vz
            g += depth_lookup(grid_head, hx, hy, hz)
        out[i] = g
    return out


def gap_at_directions(dirs, e, r, grid_cup, grid_head, r_cup, r_head, worn, rim=None):
    """Exact gap [m] at cup directions ``dirs`` (m, 3), pelvis frame.

    ``rim``: the cup's :class:`~hipdyn.contact.rim.CupRim` (or its
    :func:`rim_array`); None: a cup that is the sphere in every direction.
    """
    rim = rim if isinstance(rim, np.ndarray) else rim_array(rim)
    return _gap_at_directions(dirs, e, r, grid_cup, grid_head, r_cup, r_head, worn, rim)


@dataclass
class ContactGrid:
    """A square grid of n × n cells of side dx in the tangent plane at the cup direction n.

    Attributes
    ----------
    normal : (3,) contact direction n (pelvis frame)
    t1, t2 : (3,) tangent basis
    half_width_m : float
    cells : int
    r_cup_m : float
        Radius of the orthographic map.
    """

    normal: np.ndarray
    t1: np.ndarray
    t2: np.ndarray
    half_width_m: float
    cells: int
    r_cup_m: float

    @classmethod
    def around(cls, normal, half_width_m: float, cells: int, r_cup_m: float) -> ContactGrid:
        n = np.asarray(normal, dtype=float)
        n = n / np.linalg.norm(n)
        t1, t2 = tangent_basis(n)
        return cls(n, t1, t2, float(half_width_m), int(cells), float(r_cup_m))

    @property
    def dx_m(self) -> float:
        return 2.0 * self.half_width_m / self.cells

    def centres_m(self) -> np.ndarray:
        """(cells,) cell-centre coordinates along t₁ (and t₂) [m]."""
        return (np.arange(self.cells) + 0.5) * self.dx_m - self.half_width_m

    def directions(self) -> np.ndarray:
        """(cells², 3) cup directions of the cell centres (row-major, x along t₁; read-only).

        Computed once per grid: a row's solve reads them for the gap and its placement
        step for the resultant.
        """
        cached = self.__dict__.get("_directions")
        if cached is None:
            cached = self.__dict__["_directions"] = self._directions_of()
            cached.flags.writeable = False
        return cached

    def _directions_of(self) -> np.ndarray:
        return _grid_directions(self.cells, self.half_width_m, self.r_cup_m, self.t1, self.t2,
                                self.normal)

    def branch(self, rim=None) -> np.ndarray:
        """(cells, cells) :func:`profile_branch` of the cell centres (the cup's ``rim``)."""
        return profile_branch(self.directions(), self.r_cup_m, rim).reshape(self.cells,
                                                                             self.cells)


@numba.njit(cache=True, nogil=True)
def _grid_directions(cells, half_width, r_cup, t1, t2, n):
    """(cells², 3) unit cup directions of a contact grid's cell centres (row-major).

    The orthographic map: a cell centre (x, y) on the tangent plane is the direction
    ``x t₁ + y t₂ + z n`` with ``z = √(1 − x² − y²)`` (x, y over the map radius;
    z = 0 past the sphere's silhouette), normalised.  The operations run in numpy's
    order (``(a + b) + c``, ``(1 − x²) − y²``), which the tests hold it to bit for bit.
    """
    dx = 2.0 * half_width / cells
    out = np.empty((cells * cells, 3))
    for i in range(cells):
        x = ((i + 0.5) * dx - half_width) / r_cup
        for j in range(cells):
            y = ((j + 0.5) * dx - half_width) / r_cup
            w = 1.0 - x * x - y * y
            z = math.sqrt(w) if w > 0.0 else 0.0
            u0 = x * t1[0] + y * t2[0] + z * n[0]
            u1 = x * t1[1] + y * t2[1] + z * n[1]
            u2 = x * t1[2] + y * t2[2] + z * n[2]
            s = math.sqrt((u0 * u0 + u1 * u1) + u2 * u2)
            k = i * cells + j
            out[k, 0] = u0 / s
            out[k, 1] = u1 / s
            out[k, 2] = u2 / s
    return out


def gap_on_grid(grid: ContactGrid, e, r, grid_cup, grid_head, r_cup, r_head,
                worn: bool = True, rim=None) -> np.ndarray:
    """Exact gap [m] on the contact grid, shape (cells, cells).

    ``rim`` (a :class:`~hipdyn.contact.rim.CupRim`): directions beyond the bearing
    arc see the rim edge and the face, which fall away from the head; None: the
    sphere continues past the rim (the cup of old).
    """
    g = gap_at_directions(grid.directions(), np.asarray(e, dtype=float),
                          np.ascontiguousarray(r, dtype=float), grid_cup, grid_head,
                          float(r_cup), float(r_head), bool(worn), rim)
    return g.reshape(grid.cells, grid.cells)


#: the smooth pieces of the cup's profile (:func:`profile_branch`)
ON_BEARING, ON_RIM_EDGE, ON_FACE = 0, 1, 2


@numba.njit(cache=True, nogil=True)
def _branches(dirs, r_cup, rim):
    out = np.zeros(dirs.shape[0], dtype=np.int8)
    ax, ay, az, cos_b, sin_b, r_edge = rim[0], rim[1], rim[2], rim[3], rim[4], rim[5]
    if r_edge <= 0.0:
        return out
    big = r_cup + r_edge
    z_face, rho_t = big * cos_b - r_edge, big * sin_b
    for i in range(dirs.shape[0]):
        c = dirs[i, 0] * ax + dirs[i, 1] * ay + dirs[i, 2] * az
        if c >= cos_b:
            continue
        s = math.sqrt(max(1.0 - c * c, 0.0))
        # profile_radius's test: the torus up to the polar angle of the edge's end
        out[i] = ON_RIM_EDGE if rho_t * c >= z_face * s else ON_FACE
    return out


def profile_branch(dirs, r_cup, rim=None) -> np.ndarray:
    """(m,) int8: the piece of the cup's profile each direction of ``dirs`` (m, 3) meets.

    :data:`ON_BEARING` (the sphere, θ ≤ θ_b), :data:`ON_RIM_EDGE` (the torus
    rounding the rim) or :data:`ON_FACE` (the flat face), as
    :func:`hipdyn.contact.rim.profile_radius` takes them.  Each piece is smooth;
    where two meet the profile's curvature jumps (1/R_c to 1/r_e at the rim), so
    the gap has a kink there that no parabola through samples on both sides
    resolves (:func:`gap_minimum`).  Without a rim every direction is on the
    bearing sphere.
    """
    rim = rim if isinstance(rim, np.ndarray) else rim_array(rim)
    return _branches(np.ascontiguousarray(dirs, dtype=float), float(r_cup), rim)


def gap_minimum(gap: np.ndarray, branch: np.ndarray | None = None
                ) -> tuple[float, tuple[int, int]]:
    """Smallest value of a smooth gap sampled on a grid, refined below the grid [m].

    A parabola through the smallest cell and its neighbours along each axis
    removes the sampling error of the bare minimum (for a gap of curvature κ up
    to κ dx²/8 per axis), so the touching position does not jump by nanometres
    as the grid moves with the contact direction.  Returns the value and the
    index of the smallest cell.

    ``branch`` (same shape, from :func:`profile_branch`) says on which smooth
    piece of the cup's profile each cell lies.  Along an axis whose three cells
    are not all on the smallest cell's piece, the gap has a kink between them
    (at the rim the profile's curvature jumps from 1/R_c to 1/r_e: one cell onto
    the edge the gap rises by ~dx²/2r_e, 115 µm on a 0.47 mm cell), and a
    parabola through the kink puts the minimum that rise/8 below every sample
    (measured: the touching reach of a head pressing on the rim of a 20-Mc
    pocket 10 µm short).  There the bare sample stands, too high by at most
    half the gap's change towards the kink over the half cell.
    """
    i, j = np.unravel_index(int(np.argmin(gap)), gap.shape)
    low = float(gap[i, j])
    for di, dj in ((1, 0), (0, 1)):
        ia, ja, ib, jb = i - di, j - dj, i + di, j + dj
        if ia < 0 or ja < 0 or ib >= gap.shape[0] or jb >= gap.shape[1]:
            continue
        if branch is not None and not (branch[ia, ja] == branch[i, j] == branch[ib, jb]):
            continue
        a, b = gap[ia, ja], gap[ib, jb]
        curv = a - 2.0 * gap[i, j] + b
        if curv > 0.0:
            low -= (a - b) ** 2 / (8.0 * curv)
    return low, (int(i), int(j))


def closing_rates(grid: ContactGrid) -> np.ndarray:
    """(cells, cells) cos θ of every cell: how fast its gap closes per metre along n.

    Read-only: it depends on the grid's size alone, so it is computed once per size
    (a cycle solves on one size: 125 rows a cycle computed the same array).
    """
    return _closing_rates(grid.cells, grid.half_width_m, grid.r_cup_m)


@functools.lru_cache(maxsize=32)
def _closing_rates(cells: int, half_width_m: float, r_cup_m: float) -> np.ndarray:
    x = (np.arange(cells) + 0.5) * (2.0 * half_width_m / cells) - half_width_m
    # the arithmetic of closing_rate, cell by cell (the same value to the last bit)
    rho2 = (x[:, None] ** 2 + x[None, :] ** 2) / r_cup_m**2
    out = np.sqrt(np.maximum(1.0 - rho2, 1e-6))
    out.flags.writeable = False
    return out


def closing_rate(grid: ContactGrid, cell: tuple[int, int]) -> float:
    """How fast the gap at ``cell`` closes per metre the head centre moves along n: cos θ.

    The closest point of a worn dimple can sit well off n (at the rim of the worn
    region, θ ≈ 0.3 rad), where moving e along n closes the gap by only cos θ.
    """
    x = grid.centres_m()
    rho2 = (x[cell[0]] ** 2 + x[cell[1]] ** 2) / grid.r_cup_m**2
    return math.sqrt(max(1.0 - rho2, 1e-6))


def support_cos(support_m: float, r_map_m: float) -> float:
    """cos of the largest angle from n at which a node can fall on the loaded cells.

    The contact grid is an orthographic map: a direction at angle α from n lies at the
    projected radius ``R sin α``, so the cells within ``support_m`` of the grid centre
    reach out to ``α = asin(support/R)``, and the cap's cosine is
    ``√(1 − (support/R)²)`` (0 once the support reaches the sphere's silhouette).

    Until 2026-12-23 the cap was ``cos(support/R)``, which reads the projected radius as
    an arc: for the wide polyethylene patch (support 12–14.5 mm on a 14.1 mm cup) it
    kept the nodes within 55–59° of n while the loaded cells reached 62–72°, so a band of
    nodes inside the rim never read the pressure the grid put on them, and the nodes
    just inside the cut carried their force (docs/creep.md, "The creep pits").
    """
    rho = min(max(float(support_m) / float(r_map_m), 0.0), 1.0)
    return math.sqrt(1.0 - rho * rho)
