"""Unit-level oracles for laws otherwise reached only through multi-minute runs.

Each compares one compiled function at one hand-built state with the same law written out
independently in numpy, at a tolerance (1e-12 relative) far below any plausible bug.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hipdyn.wear.deposit import deposit as _deposit


def test_solved_deposit_carries_the_force_and_each_nodes_own_slip():
    """Nodes off the contact centre, a rotated head (R ≠ I), a translating centre: the
    pressures scale to carry F along n exactly, and each node wears p |v_T| dt with its own
    tangential slip v_T of v = ė + ω × (r R u)."""
    rng = np.random.default_rng(7)
    n = 40
    dirs = rng.normal([0.0, -1.0, 0.0], 0.15, (n, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    areas = rng.uniform(0.5e-7, 1.5e-7, n)
    idx = np.arange(n)[::-1].copy()          # a permuted node order
    val = rng.uniform(1e6, 5e7, n)
    cosn = rng.uniform(0.9, 1.0, n)
    rot = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    ve = np.array([1e-4, -2e-4, 5e-5])
    om = np.array([0.8, -1.5, 0.4])
    r, dt, force = 0.014, 1e-3, 2500.0
    work, slide = np.zeros(n), np.zeros(n)
    tensor = np.zeros((n, 6))
    pmax = _deposit(dirs, rot, areas, idx, val, cosn, n, force, ve, om, r, dt, work, slide,
                    tensor)
    p = val * force / np.sum(areas[idx] * val * cosn)
    assert np.sum(areas[idx] * p * cosn) == pytest.approx(force, rel=1e-12, abs=0)
    u = dirs[idx] @ rot.T
    v = ve + r * np.cross(om, u)
    t = v - np.sum(v * u, axis=1)[:, None] * u
    speed = np.linalg.norm(t, axis=1)
    np.testing.assert_allclose(slide[idx], speed * dt, rtol=1e-12, atol=0)
    np.testing.assert_allclose(work[idx], p * speed * dt, rtol=1e-12, atol=0)
    assert pmax == pytest.approx(p.max(), rel=1e-12, abs=0)
    # the friction-work tensor's trace is the work (p |v|² dt / |v|), in the node's frame
    np.testing.assert_allclose(tensor[idx, :3].sum(axis=1), work[idx], rtol=1e-12, atol=0)
    local = t @ rot                            # Rᵀ t, row-wise
    np.testing.assert_allclose(tensor[idx, 3], p * dt / speed * local[:, 0] * local[:, 1],
                               rtol=1e-10, atol=0)
