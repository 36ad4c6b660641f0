"""Unit-level oracles for laws otherwise reached only through multi-minute runs.

Each compares one compiled function at one hand-built state with the same law written out
independently in numpy, at a tolerance (1e-12 relative) far below any plausible bug.
"""

from __future__ import annotations

import math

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
                    tensor, math.inf, math.inf, None, 0.0)
    p = val * force / np.sum(areas[idx] * val * cosn)
    assert np.sum(areas[idx] * p * cosn) == pytest.approx(force, rel=1e-12, abs=0)
    u = dirs[idx] @ rot.T
    v = ve + r * np.cross(om, u)
    t = v - np.sum(v * u, axis=1)[:, None] * u
    speed = np.linalg.norm(t, axis=1)
    np.testing.assert_allclose(slide[idx], speed * dt, rtol=1e-12, atol=0)
    np.testing.assert_allclose(work[idx], p * speed * dt, rtol=1e-12, atol=0)
    # the peak is the field's own (unscaled: the scaling corrects the nodes' quadrature)
    assert pmax == pytest.approx(val.max(), rel=1e-12, abs=0)
    # the friction-work tensor's trace is the work (p |v|² dt / |v|), in the node's frame
    np.testing.assert_allclose(tensor[idx, :3].sum(axis=1), work[idx], rtol=1e-12, atol=0)
    local = t @ rot                            # Rᵀ t, row-wise
    np.testing.assert_allclose(tensor[idx, 3], p * dt / speed * local[:, 0] * local[:, 1],
                               rtol=1e-10, atol=0)


def _lat_lon_grid(field, n_lat=180, n_lon=360):
    """A depth grid of the layout depth_lookup reads, sampled from ``field(u)``."""
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat + 1)
    lon = np.linspace(-np.pi, np.pi, n_lon + 1)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    u = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1)
    return field(u)


def _head_field(u):
    return 1e-6 * (2.0 + u[..., 0] + 0.5 * u[..., 1] - 0.3 * u[..., 2])


def _cup_field(u):
    return 3e-6 * (1.0 + 0.2 * u[..., 0] ** 2 + 0.4 * u[..., 1])


def test_head_depth_is_looked_up_in_the_femur_frame_under_a_rotation():
    """The head grid is in the femur frame: at pelvis direction n the kernel reads the
    depth at Rᵀn (a wrong transpose reads R n, 2 µm off on this field)."""
    from hipdyn.contact.lookup import head_depth_lookup

    grid = _lat_lon_grid(_head_field)
    rot = Rotation.from_rotvec([0.5, -0.4, 0.7]).as_matrix()
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = rng.normal([0.0, -1.0, 0.0], 0.3)
        n /= np.linalg.norm(n)
        expected = float(_head_field(rot.T @ n))
        got = head_depth_lookup(grid, rot, *n)
        # bilinear on a 1° grid: the error of a smooth field is ~1e-4 of its variation
        assert got == pytest.approx(expected, rel=2e-4, abs=0)
        assert abs(float(_head_field(rot @ n)) - expected) > 5e-8  # R vs Rᵀ is visible


def test_worn_clearance_on_hand_worn_grids():
    """c_eff(n) = c + h_cup(n) + h_head(Rᵀn) on analytic cup and head wear fields."""
    from hipdyn.contact.kernel import effective_clearance

    cup, head = _lat_lon_grid(_cup_field), _lat_lon_grid(_head_field)
    rot = Rotation.from_rotvec([0.2, 0.3, -0.6]).as_matrix()
    n = np.array([0.3, -0.9, 0.2])
    n /= np.linalg.norm(n)
    c = 50e-6
    expected = c + float(_cup_field(n)) + float(_head_field(rot.T @ n))
    # bilinear interpolation on the 1° grids: 0.1 nm here; a lost or mis-rotated term is µm
    assert effective_clearance(c, True, cup, head, rot, *n) == pytest.approx(
        expected, rel=0, abs=2e-10)
    assert effective_clearance(c, False, cup, head, rot, *n) == c  # unworn: the grids unread


def test_rim_contact_is_the_nearest_point_of_the_edge_torus():
    """A head centre outside the bearing cone: the contact is on the rim's edge torus; its
    penetration, normal and point agree with a brute-force search of the torus's tube
    centre circle (10⁵ points), independent of the kernel's closed form."""
    from hipdyn.contact.rim import ON_EDGE, ON_SPHERE, rim_contact

    r_head, r_cup, r_edge = 0.014, 0.01405, 1e-3
    theta_b = np.radians(84.0)
    axis = np.array([0.3, 0.8, 0.52])
    axis /= np.linalg.norm(axis)
    # e just beyond the cone, 40 µm out: the head bears on the rounded edge
    side = np.cross(axis, [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    tilt = theta_b + np.radians(3.0)
    e = 4e-5 * (np.cos(tilt) * axis + np.sin(tilt) * side) + 2.6e-4 * side
    status, delta, nx, ny, nz, px, py, pz = rim_contact(*e, r_head, *axis, r_cup,
                                                        np.cos(theta_b), np.sin(theta_b), r_edge)
    assert status == ON_EDGE
    third = np.cross(axis, side)
    phi = np.linspace(-np.pi, np.pi, 100_001)
    ring = (r_cup + r_edge) * (np.cos(theta_b) * axis[None, :]
                               + np.sin(theta_b) * (np.cos(phi)[:, None] * side
                                                    + np.sin(phi)[:, None] * third))
    d = np.linalg.norm(ring - e, axis=1)
    k = int(np.argmin(d))
    assert delta == pytest.approx(r_head + r_edge - d[k], rel=0, abs=1e-12)
    n_ref = (ring[k] - e) / d[k]
    np.testing.assert_allclose([nx, ny, nz], n_ref, rtol=0, atol=1e-4)
    np.testing.assert_allclose([px, py, pz], ring[k] - r_edge * n_ref, rtol=0, atol=2e-7)
    # inside the cone the sphere is the contact: penetration |e| − (R_cup − R_head)
    inside = 3e-5 * axis
    status, delta, *_ = rim_contact(*inside, r_head, *axis, r_cup, np.cos(theta_b),
                                    np.sin(theta_b), r_edge)
    assert status == ON_SPHERE
    assert delta == pytest.approx(3e-5 - 5e-5, rel=1e-9, abs=0)
