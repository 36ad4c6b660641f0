"""Archard wear accumulated on the head and cup node sets during the dynamics.

Per accepted integrator step of length Δt, every node inside the Hertz patch
gets ``Δh = k · p(ρ) · |v_T(node)| · Δt`` (PHYSICS.md §5), where

* ρ is the chord distance from the node to the contact centre
  ``Q = R_head n`` (the patch is a few degrees wide, chord = arc to 1e-3),
* ``p(ρ) = p0 √(1 − ρ²/a²)`` (pressure mode 0, Hertz ellipsoid, with p0 set so
  that the patch nodes carry exactly F_N: volume-consistent at any resolution),
  or the mean ``F/(πa²)`` (mode 1) or the peak ``p0`` (mode 2) over the patch,
* ``v_T(node)`` is the tangential velocity of the head surface relative to the
  (fixed) cup at the node: ``v = ė + ω × (R_head u)``, minus its normal part.

Head nodes live in the femur frame, cup nodes in the pelvis frame.  To find
the nodes in the patch without visiting all of them, nodes are grouped into
cells (a coarse icosphere); a cell is visited only if its angular extent can
reach the patch.  Cost per step: a few hundred dot products plus the nodes in
the patch.

``wear`` tuple layout (built by :func:`hipdyn.wear.surface.wear_context`), per
surface (head first, then cup)::

    nodes (n, 3) unit vectors, dh (n,) accumulated depth [m], areas (n,) [m²],
    cell_centres (c, 3), cell_cos (c,), cell_sin (c,), cell_start (c + 1,) int64,
    cell_members (n,) int64
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hipdyn.layout import (
    P_CLEAR,
    P_ESTAR,
    P_PRESSURE_MODE,
    P_RHEAD,
    P_RSTAR,
    P_WEAR_K,
    PRESSURE_FOUNDATION,
    S_FN,
)
from hipdyn.wear.lookup import depth_lookup

PRESSURE_MODES = {"hertz": 0, "mean": 1, "peak": 2}


@numba.njit(cache=True)
def _weight(mode, cos_un, rh2, inv_a2, norm_e, clear, depth_i, offset):
    """Relative pressure at a node: Hertz √(1 − ρ²/a²), or the foundation overlap [m]."""
    if mode == PRESSURE_FOUNDATION:
        ov = norm_e * cos_un - clear - depth_i - offset
        return ov if ov > 0.0 else 0.0
    s = 1.0 - 2.0 * rh2 * (1.0 - cos_un) * inv_a2
    return math.sqrt(s) if s > 0.0 else 0.0


@numba.njit(cache=True)
def _patch_weight(nodes, areas, centres, ccos, csin, start, members, nx, ny, nz, cos_b,
                  sin_b, inv_a2, rh2, mode, norm_e, clear, depth, offset):
    """Σ A_i w_i over the nodes in the patch (the discrete pressure integral)."""
    total = 0.0
    for c in range(centres.shape[0]):
        d = centres[c, 0] * nx + centres[c, 1] * ny + centres[c, 2] * nz
        if d < cos_b * ccos[c] - sin_b * csin[c]:
            continue
        for m in range(start[c], start[c + 1]):
            i = members[m]
            cos_un = nodes[i, 0] * nx + nodes[i, 1] * ny + nodes[i, 2] * nz
            total += areas[i] * _weight(mode, cos_un, rh2, inv_a2, norm_e, clear, depth[i],
                                        offset)
    return total


@numba.njit(cache=True)
def _surface_step(nodes, dh, areas, centres, ccos, csin, start, members, nx, ny, nz,
                  vx, vy, vz, wx, wy, wz, rh, a, fn, mode, k, dt, norm_e, clear, depth, offset):
    """One surface: nodes, contact direction n, centre velocity v and ω in its own frame.

    ``depth`` is this surface's current node depth and ``offset`` the other
    surface's depth at the contact centre (foundation mode only).
    """
    # the patch: nodes with a positive overlap, cos(angle(u, n)) > c/|e| (foundation),
    # or within the Hertz radius a
    cos_b = (min(clear / norm_e, 1.0) if mode == PRESSURE_FOUNDATION
             else 1.0 - 0.5 * (a / rh) ** 2)
    sin_b = math.sqrt(max(0.0, 1.0 - cos_b * cos_b))
    inv_a2 = 1.0 / (a * a)
    rh2 = rh * rh
    p0 = 3.0 * fn / (2.0 * math.pi * a * a)
    p_mean = p0 * 2.0 / 3.0
    if mode == 0 or mode == PRESSURE_FOUNDATION:
        # Scale the pressure shape so that the nodes carry exactly F_N: then the worn
        # volume obeys V = k ∫F ds at any mesh resolution (p0 in the continuum).
        total = _patch_weight(nodes, areas, centres, ccos, csin, start, members, nx, ny, nz,
                              cos_b, sin_b, inv_a2, rh2, mode, norm_e, clear, depth, offset)
        if total <= 0.0:
            return
        p0 = fn / total
    for c in range(centres.shape[0]):
        d = centres[c, 0] * nx + centres[c, 1] * ny + centres[c, 2] * nz
        # visit the cell if angle(centre, n) <= beta + cell radius
        if d < cos_b * ccos[c] - sin_b * csin[c]:
            continue
        for m in range(start[c], start[c + 1]):
            i = members[m]
            ux, uy, uz = nodes[i, 0], nodes[i, 1], nodes[i, 2]
            cos_un = ux * nx + uy * ny + uz * nz
            if cos_un <= cos_b:
                continue
            if mode == 0 or mode == PRESSURE_FOUNDATION:
                w = _weight(mode, cos_un, rh2, inv_a2, norm_e, clear, depth[i], offset)
                if w <= 0.0:
                    continue
                p = p0 * w
            elif 1.0 - 2.0 * rh2 * (1.0 - cos_un) * inv_a2 <= 0.0:
                # chord² = 2 R² (1 − cos) beyond the Hertz radius
                continue
            elif mode == 1:
                p = p_mean
            else:
                p = p0
            # v = ė + ω × (R u); its normal part is ė·u because (ω × u)·u = 0
            sx = vx + rh * (wy * uz - wz * uy)
            sy = vy + rh * (wz * ux - wx * uz)
            sz = vz + rh * (wx * uy - wy * ux)
            vn = vx * ux + vy * uy + vz * uz
            slip2 = sx * sx + sy * sy + sz * sz - vn * vn
            if slip2 > 0.0:
                dh[i] += k * p * math.sqrt(slip2) * dt


@numba.njit(cache=True)
def archard_step(y, P, scratch, wear, dt, ef):
    """Add one step's Archard depth to both surfaces (scratch holds the contact).

    ``ef`` is the elastic-foundation tuple (its cup node depth, index 2, and head
    node depth, index 8, give the overlaps in foundation mode).
    """
    r, om, nrm, sc = scratch[0], scratch[1], scratch[4], scratch[7]
    fn = sc[S_FN]
    if fn <= 0.0:
        return
    a = (3.0 * fn * P[P_RSTAR] / (4.0 * P[P_ESTAR])) ** (1.0 / 3.0)
    mode = int(P[P_PRESSURE_MODE])
    norm_e = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    clear = P[P_CLEAR]
    # Node depths are read only in foundation mode; the other modes get arrays of the
    # surfaces' own size (the increments) so that the unused read stays in bounds.
    head_depth, cup_depth = wear[1], wear[9]
    off_head = 0.0
    off_cup = 0.0
    if mode == PRESSURE_FOUNDATION:
        head_depth, cup_depth = ef[8], ef[2]
        # the other surface's depth at the contact centre (lookup grids ef[9], ef[10])
        hx = r[0, 0] * nrm[0] + r[1, 0] * nrm[1] + r[2, 0] * nrm[2]
        hy = r[0, 1] * nrm[0] + r[1, 1] * nrm[1] + r[2, 1] * nrm[2]
        hz = r[0, 2] * nrm[0] + r[1, 2] * nrm[1] + r[2, 2] * nrm[2]
        off_cup = depth_lookup(ef[10], hx, hy, hz)
        off_head = depth_lookup(ef[9], nrm[0], nrm[1], nrm[2])
    k = P[P_WEAR_K]
    rh = P[P_RHEAD]
    # Head nodes are in the femur frame: express n, ė and ω there once (Rᵀ·).
    h = np.empty(9)
    vecs = (nrm[0], nrm[1], nrm[2], y[3], y[4], y[5], om[0], om[1], om[2])
    for j in range(3):
        x, yy, z = vecs[3 * j], vecs[3 * j + 1], vecs[3 * j + 2]
        h[3 * j] = r[0, 0] * x + r[1, 0] * yy + r[2, 0] * z
        h[3 * j + 1] = r[0, 1] * x + r[1, 1] * yy + r[2, 1] * z
        h[3 * j + 2] = r[0, 2] * x + r[1, 2] * yy + r[2, 2] * z
    _surface_step(wear[0], wear[1], wear[2], wear[3], wear[4], wear[5], wear[6], wear[7],
                  h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8], rh, a, fn, mode, k, dt,
                  norm_e, clear, head_depth, off_head)
    _surface_step(wear[8], wear[9], wear[10], wear[11], wear[12], wear[13], wear[14],
                  wear[15], nrm[0], nrm[1], nrm[2], y[3], y[4], y[5], om[0], om[1], om[2],
                  rh, a, fn, mode, k, dt, norm_e, clear, cup_depth, off_cup)


def build_cells(nodes: np.ndarray, centres: np.ndarray):
    """Group unit-vector nodes by nearest cell centre.

    Returns
    -------
    cell_cos, cell_sin : (c,) cosine and sine of each cell's angular radius
    start : (c + 1,) int64 offsets into ``members``
    members : (n,) int64 node indices sorted by cell
    """
    owner = np.empty(len(nodes), dtype=np.int64)
    for lo in range(0, len(nodes), 8192):
        owner[lo:lo + 8192] = np.argmax(nodes[lo:lo + 8192] @ centres.T, axis=1)
    members = np.argsort(owner, kind="stable").astype(np.int64)
    counts = np.bincount(owner, minlength=len(centres))
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    cos_r = np.ones(len(centres))
    np.minimum.at(cos_r, owner, np.einsum("ij,ij->i", nodes, centres[owner]))
    # a small margin so rounding never drops a boundary node
    angle = np.arccos(np.clip(cos_r, -1.0, 1.0)) + 1e-6
    return np.cos(angle), np.sin(angle), start, members
