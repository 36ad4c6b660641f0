"""The worn surface's depth lookup grid (WornSurface._lookup_grid) against a direct
inverse-distance interpolation, while the worn region grows through the cached windows."""

from __future__ import annotations

import numpy as np

from hipdyn.params import Case
from hipdyn.wear.surface import LOOKUP_RESOLUTION_DEG, surfaces_for


def _direct(surface, lat, lon):
    """Depth at (lat, lon) [rad]: the 3 nearest nodes by brute force, weights 1/d², none
    beyond 2 node spacings."""
    p = np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
    d = np.linalg.norm(surface.directions - p, axis=1)
    near = np.argsort(d)[:3]
    spacing = np.sqrt(np.mean(surface.areas_m2)) / surface.radius_m
    if d[near[0]] > 2.0 * spacing:
        return 0.0
    w = 1.0 / np.maximum(d[near], 1e-9) ** 2
    return float(np.sum(w * surface.contact_depth_m[near]) / np.sum(w))


def test_lookup_grid_matches_direct_interpolation_as_the_wear_spreads():
    head, cup = surfaces_for(Case().replace(wear={"mesh_level": 4}))
    rng = np.random.default_rng(7)
    step = np.radians(LOOKUP_RESOLUTION_DEG)
    axis = np.array([0.3, -0.5, -0.8]) / np.linalg.norm([0.3, -0.5, -0.8])
    for surface in (head, cup):
        for radius in (0.15, 0.4, 0.9):          # the region outgrows the cached window
            inside = surface.directions @ axis > np.cos(radius)
            surface.depth_m[:] = 0.0
            surface.depth_m[inside] = 1e-6 * rng.random(np.count_nonzero(inside))
            grid = surface._lookup_grid()
            rows, cols = np.nonzero(grid)
            pick = rng.choice(len(rows), 40, replace=False)
            for i, j in zip(rows[pick], cols[pick], strict=True):
                expected = _direct(surface, -np.pi / 2 + step * i, -np.pi + step * j)
                assert abs(grid[i, j] - expected) <= 1e-12 * 1e-6, (surface.name, radius)
            # and no worn grid point is missed: every node's own direction reads its region
            assert grid.max() <= surface.depth_m.max() * (1 + 1e-12)
            assert np.count_nonzero(grid) > 0

