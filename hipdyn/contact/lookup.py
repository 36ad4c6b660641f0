"""Wear depth at a direction: bilinear lookup on a latitude–longitude grid (compiled).

The grids are built by :meth:`hipdyn.wear.surface.WornSurface.derived` after each
geometry update; the hot loop and the wear kernel read them through this one
function.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def depth_lookup(grid, ux, uy, uz):
    """Bilinear wear depth [m] at unit direction u on a latitude–longitude grid.

    ``grid`` has shape (n_lat + 1, n_lon + 1): latitude asin(u_z) from −π/2 to
    π/2, longitude atan2(u_y, u_x) from −π to π (poles on ±z, away from the
    contact tracks, which stay near +y).
    """
    nlat = grid.shape[0] - 1
    nlon = grid.shape[1] - 1
    lat = math.asin(max(-1.0, min(1.0, uz)))
    lon = math.atan2(uy, ux)
    x = (lat + 0.5 * math.pi) / math.pi * nlat
    z = (lon + math.pi) / (2.0 * math.pi) * nlon
    i = min(int(x), nlat - 1)
    j = min(int(z), nlon - 1)
    fx = x - i
    fz = z - j
    return ((1 - fx) * ((1 - fz) * grid[i, j] + fz * grid[i, j + 1])
            + fx * ((1 - fz) * grid[i + 1, j] + fz * grid[i + 1, j + 1]))


@numba.njit(cache=True)
def to_femur(r, x, y, z):
    """Rᵀ (x, y, z): a pelvis-frame vector in the femur frame (``r`` the femur rotation)."""
    return (r[0, 0] * x + r[1, 0] * y + r[2, 0] * z,
            r[0, 1] * x + r[1, 1] * y + r[2, 1] * z,
            r[0, 2] * x + r[1, 2] * y + r[2, 2] * z)


@numba.njit(cache=True)
def head_depth_lookup(head_grid, r, nx, ny, nz):
    """Head wear depth [m] at the pelvis-frame direction n (the head grid is in the femur frame)."""
    hx, hy, hz = to_femur(r, nx, ny, nz)
    return depth_lookup(head_grid, hx, hy, hz)
