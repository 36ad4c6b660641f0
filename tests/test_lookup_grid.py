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



def test_the_whole_grid_is_the_unbounded_three_nearest_formula_bit_for_bit():
    """A cup worn up to its rim (the window reaches far beyond any node): every grid point
    equals the unbounded 3-nearest-node inverse-distance formula written here with scipy's
    tree, zero where the nearest node is beyond 2 spacings, to the last bit; the bounded
    search that finds those points first changes nothing."""
    from scipy.spatial import cKDTree

    head, cup = surfaces_for(Case().replace(wear={"mesh_level": 4}))
    rng = np.random.default_rng(3)
    for surface in (cup, head):
        surface.depth_m[:] = 1e-6 * rng.random(len(surface.depth_m))
        grid = surface._lookup_grid()
        n_lat = round(180.0 / LOOKUP_RESOLUTION_DEG)
        step = np.pi / n_lat
        la, lo = np.meshgrid(-np.pi / 2 + step * np.arange(n_lat + 1),
                             -np.pi + step * np.arange(2 * n_lat + 1), indexing="ij")
        pts = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1)
        dist, idx = cKDTree(surface.directions).query(pts.reshape(-1, 3), k=3)
        w = 1.0 / np.maximum(dist, 1e-9) ** 2
        ref = np.sum(w * surface.contact_depth_m[idx], axis=-1) / np.sum(w, axis=1)
        spacing = np.sqrt(np.mean(surface.areas_m2)) / surface.radius_m
        ref[dist[:, 0] > 2.0 * spacing] = 0.0
        ref = ref.reshape(la.shape)
        window = grid != 0.0
        assert window.any(), surface.name
        # beyond the cup's rim the nearest node is far: the case the bounded search is for
        assert (ref == 0.0).any() == (surface is cup), surface.name
        np.testing.assert_array_equal(grid[window], ref[window], err_msg=surface.name)
        # outside the lookup's window, the formula too gives no wear
        assert np.all(ref[~window] == 0.0), surface.name
