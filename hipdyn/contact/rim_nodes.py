"""The rim band's pressure on the nodes of the bearing surfaces (compiled).

The band solver (:mod:`hipdyn.contact.rim_solver`) gives the pressure on a grid of
developed coordinates along the rim edge: x along the rim, s along the cup's
meridian profile.  The wear of a rim row lands on the surfaces' nodes, so each node
is mapped to those coordinates and reads the band's pressure averaged over its
footprint.  One compiled pass over a surface's nodes does it: the rows of a cycle
on the rim call it once per state.
"""

from __future__ import annotations

import math
import threading

import numba
import numpy as np

from hipdyn.contact.rim_solver import RimBand, RimSolution, profile_points


@numba.njit(cache=True)
def _profile_s(px, py, pz, frame, shape):
    """Profile arc length s [m] of one point and its (w, axis × w) components.

    ``frame`` = (axis, w, axis × w) as rows; ``shape`` = (ρ₀, θ_b, r_e, R_c, ρ_t, z_t):
    the band centre's distance from the axis, the bearing half angle, the edge radius,
    the cup radius and the edge tube's centre circle (radius, height).
    """
    z = px * frame[0, 0] + py * frame[0, 1] + pz * frame[0, 2]
    qx = px * frame[1, 0] + py * frame[1, 1] + pz * frame[1, 2]
    qy = px * frame[2, 0] + py * frame[2, 1] + pz * frame[2, 2]
    rho = math.hypot(qx, qy)
    tb, re, rc, tube_r, tube_h = shape[1], shape[2], shape[3], shape[4], shape[5]
    theta = math.atan2(rho, z)
    if theta <= tb:
        s = rc * (theta - tb)
    else:
        # the free-side normal of the edge is −(sin β, cos β): the point minus the tube centre
        beta = math.atan2(-(rho - tube_r), -(z - tube_h))
        s = re * (tb - beta) if beta >= 0.0 else re * tb + (rho - tube_r)
    return s, qx, qy


@numba.njit(cache=True)
def _profile_xs(px, py, pz, frame, shape):
    """Developed band coordinates ``(x, s)`` [m] of one point: x = ρ₀ ψ (the azimuth)."""
    s, qx, qy = _profile_s(px, py, pz, frame, shape)
    return shape[0] * math.atan2(qy, qx), s


@numba.njit(cache=True)
def _profile_many(points, frame, shape, out):
    for i in range(points.shape[0]):
        out[i, 0], out[i, 1] = _profile_xs(points[i, 0], points[i, 1], points[i, 2],
                                           frame, shape)


@numba.njit(cache=True)
def _image_at(S, xq, yq, grid):
    """The band's integral image, bilinear within a cell, at (x, y) [N]."""
    half_len, half_wid, dx, dy = grid[0], grid[1], grid[2], grid[3]
    nx, ny = S.shape[0] - 1, S.shape[1] - 1
    fi = min(max((xq + half_len) / dx, 0.0), float(nx))
    fj = min(max((yq + half_wid) / dy, 0.0), float(ny))
    i0 = min(int(fi), nx - 1)
    j0 = min(int(fj), ny - 1)
    a, b = fi - i0, fj - j0
    return ((1 - a) * ((1 - b) * S[i0, j0] + b * S[i0, j0 + 1])
            + a * ((1 - b) * S[i0 + 1, j0] + b * S[i0 + 1, j0 + 1]))


@numba.njit(cache=True)
def _band_nodes(points, place, areas, centre, reach2, frame, shape, grid, S, idx, val):
    """The nodes within ``√reach2`` of ``centre`` that the band's pressure reaches.

    A node's point is ``place[0] + place[1:4]·points[i] × place[4, 0]`` (the head's
    rotated, scaled directions, or the cup's vertices under the identity).  Writes
    the node indices and their footprint-averaged pressures [Pa] and returns the count.
    """
    floor = 1e-12 * S[S.shape[0] - 1, S.shape[1] - 1]
    centre_s, cos_lo, cos_hi = grid[4], grid[5], grid[6]
    count = 0
    for i in range(points.shape[0]):
        ux, uy, uz = points[i, 0], points[i, 1], points[i, 2]
        k = place[4, 0]
        px = place[0, 0] + k * (place[1, 0] * ux + place[1, 1] * uy + place[1, 2] * uz)
        py = place[0, 1] + k * (place[2, 0] * ux + place[2, 1] * uy + place[2, 2] * uz)
        pz = place[0, 2] + k * (place[3, 0] * ux + place[3, 1] * uy + place[3, 2] * uz)
        d2 = (px - centre[0]) ** 2 + (py - centre[1]) ** 2 + (pz - centre[2]) ** 2
        if d2 >= reach2:
            continue
        norm = math.sqrt(px * px + py * py + pz * pz)
        z = px * frame[0, 0] + py * frame[0, 1] + pz * frame[0, 2]
        if z > cos_lo * norm or z < cos_hi * norm:
            continue
        s, qx, qy = _profile_s(px, py, pz, frame, shape)
        y = s - centre_s
        side = math.sqrt(areas[i])
        h = 0.5 * side
        # a footprint wholly beyond the band's sides or ends carries nothing
        if abs(y) - h >= grid[1]:
            continue
        x = shape[0] * math.atan2(qy, qx)
        if abs(x) - h >= grid[0]:
            continue
        total = (_image_at(S, x + h, y + h, grid) - _image_at(S, x - h, y + h, grid)
                 - _image_at(S, x + h, y - h, grid) + _image_at(S, x - h, y - h, grid))
        # the differences of the integral image leave round-off (~1e-16 F) off the band
        if total > floor:
            idx[count] = i
            val[count] = total / max(side * side, 1e-300)
            count += 1
    return count


def _band_frame(band: RimBand) -> tuple[np.ndarray, np.ndarray]:
    """The (axis, w, axis × w) rows and the profile's shape numbers of :func:`_profile_xs`."""
    rim = band.rim
    a = np.asarray(rim.axis, dtype=float)
    frame = np.array([a, band.w, np.cross(a, band.w)], dtype=float)
    rho0 = float(profile_points(rim, np.array([band.centre_s_m]))[0][0])
    shape = np.array([rho0, rim.half_angle_rad, rim.edge_radius_m, rim.cup_radius_m,
                      rim.tube_radius_m, rim.tube_height_m])
    return frame, shape


def profile_coordinates(band: RimBand, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Developed band coordinates (x along the rim, s along the profile) of points [m].

    ``x = ρ₀ ψ`` with ψ the azimuth about the axis from the band's half-plane;
    ``s`` the profile arc length of the point's meridional position: on the
    sphere ``R_c (θ − θ_b)`` inside the cone, on the edge ``r_e γ`` with γ from the
    point's direction about the tube centre, past the edge's end along the face.
    Points a few µm off the surface (the head's) map to the nearest profile point.
    """
    pts = np.ascontiguousarray(np.asarray(points_m, dtype=float).reshape(-1, 3))
    frame, shape = _band_frame(band)
    out = np.empty((len(pts), 2))
    _profile_many(pts, frame, shape, out)
    return out[:, 0], out[:, 1]


def band_nodes(res: RimSolution, points: np.ndarray, areas_m2: np.ndarray, *,
               reach_m: float = math.inf, offset_m=None, rotation=None, scale: float = 1.0
               ) -> tuple[np.ndarray, np.ndarray]:
    """The nodes the band's pressure reaches and their footprint-averaged pressure [Pa].

    The band (~50–150 µm wide) is narrower than a node's spacing (~0.25 mm at mesh
    level 6), so a node reading the pressure at its centre would miss the band or
    catch its peak by chance; the footprint, a square of the node's area, carries
    the band's force onto the nodes it crosses (Σ p̄ A ≈ F, exact for nodes tiling
    the band).  Exact for the cells' piecewise-constant pressure: the band's
    integral image is bilinear within each cell.

    A node's point is ``offset_m + scale · rotation · points[i]`` (default: the
    points themselves); only nodes within ``reach_m`` of the band centre are looked
    at.  One compiled pass over the nodes: the rim rows of a cycle call it once per
    state on every node of a surface.

    Returns
    -------
    idx : (k,) int64 indices of the nodes with pressure, ascending
    pressure_Pa : (k,)
    """
    h_max = 0.5 * math.sqrt(float(np.max(areas_m2, initial=0.0)))
    frame, shape, grid, S, centre = _band_prepared(res, h_max)
    place = np.zeros((5, 3))
    place[0] = 0.0 if offset_m is None else np.asarray(offset_m, dtype=float)
    place[1:4] = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    place[4, 0] = scale
    pts = np.ascontiguousarray(points, dtype=float)
    idx = np.empty(len(pts), dtype=np.int64)
    val = np.empty(len(pts))
    reach2 = reach_m * reach_m if math.isfinite(reach_m) else math.inf
    count = _band_nodes(pts, place, np.ascontiguousarray(areas_m2, dtype=float), centre,
                        reach2, frame, shape, grid, S, idx, val)
    return idx[:count], val[:count]


#: per thread, (solution, footprint half-side, its prepared arrays) of the last band
#: prepared: the head's rim rows map one band solve onto their nodes row after row (each
#: with its own rotation), and preparing it cost more than the compiled pass itself
_PREPARED = threading.local()


def _band_prepared(res: RimSolution, h_max: float):
    """The band's frame, shape, node-reach window, integral image and centre point."""
    last = getattr(_PREPARED, "last", None)
    if last is not None and last[0] is res and last[1] == h_max:
        return last[2]
    band = res.band
    frame, shape = _band_frame(band)
    p = res.solution.pressure_Pa
    # integral image at cell corners, S[i, j] = ∫_{x < x_i, y < y_j} p dA
    S = np.zeros((band.nx + 1, band.ny + 1))
    S[1:, 1:] = np.cumsum(np.cumsum(p, axis=0), axis=1) * band.dx_m * band.dy_m
    # s grows with the polar angle θ from the axis along the profile (sphere, edge, face),
    # so the nodes whose footprints can reach the band lie within the polar angles of its
    # sides' profile points: one dot product rejects the rest of the surface before any
    # arctangent, and keeps off the band the head's points far outside the cup (past the
    # rim plane, whose developed s would otherwise land on the edge)
    rho, z = profile_points(band.rim, np.array([band.centre_s_m - band.half_width_m - h_max,
                                                band.centre_s_m + band.half_width_m + h_max]))
    theta = np.arctan2(rho, z)
    grid = np.array([band.half_length_m, band.half_width_m, band.dx_m, band.dy_m,
                     band.centre_s_m, math.cos(max(theta[0], 0.0)),
                     math.cos(min(theta[1] + h_max / band.rim.cup_radius_m, math.pi))])
    centre = band.points()[band.nx // 2, band.ny // 2]
    prepared = (frame, shape, grid, S, centre)
    _PREPARED.last = (res, h_max, prepared)
    return prepared


def band_node_pressure(res: RimSolution, points_m: np.ndarray, areas_m2: np.ndarray
                       ) -> np.ndarray:
    """The band pressure averaged over each point's footprint (:func:`band_nodes`) [Pa]."""
    idx, val = band_nodes(res, points_m, areas_m2)
    out = np.zeros(len(np.asarray(points_m).reshape(-1, 3)))
    out[idx] = val
    return out
