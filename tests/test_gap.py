"""The worn gap: exact sphere-to-surface distance, node by node on both surfaces, conformity."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import gap_at_head_nodes, linearised_gap
from scipy.spatial.transform import Rotation

from hipdyn.contact.gap import gap_at_directions
from hipdyn.params import Case
from hipdyn.runner import surfaces_for
from hipdyn.wear.solved import SolvedWear

RH, C = 0.014, 50e-6
RC = RH + C
NONE = np.zeros((2, 2))


def _dirs(n=200, seed=1):
    u = np.random.default_rng(seed).normal(size=(n, 3))
    u[:, 1] = np.abs(u[:, 1]) + 2.0          # around +y, where the contact is
    return u / np.linalg.norm(u, axis=1, keepdims=True)


@pytest.mark.slow
def test_unworn_gap_is_the_sphere_to_sphere_distance():
    e = np.array([10e-6, 45e-6, -8e-6])
    u = _dirs()
    g = gap_at_directions(u, e, np.eye(3), NONE, NONE, RC, RH, False)
    exact = np.linalg.norm(RC * u - e, axis=1) - RH
    assert np.max(np.abs(g - exact)) < 1e-13
    # the linearised form misses (|e|² − (e·u)²)/(2R): tens of nm here, and grows as e²
    lin = linearised_gap(u, e, np.eye(3), NONE, NONE, C)
    second = (e @ e - (u @ e) ** 2) / (2 * RC)
    assert np.max(np.abs(g - lin - second)) < 2e-10
    assert np.max(second) > 1e-9
    # head nodes see the same gap: the head point along u from e to the cup sphere
    v = u                                      # R = I: femur = pelvis
    gh = gap_at_head_nodes(v, np.zeros(len(v)), e, np.eye(3), NONE, RC, RH, False)
    q = e + RH * v
    assert np.max(np.abs(gh - (RC - np.linalg.norm(q, axis=1)))) < 1e-13


@pytest.mark.slow
def test_head_wear_enters_node_by_node_through_the_rotation():
    """A bump worn into the head (femur frame) opens the gap where R carries it, not elsewhere."""
    case = Case().replace(wear={"mesh_level": 6})
    head, _cup = surfaces_for(case)
    rot = Rotation.from_euler("ZXY", [0.3, -0.1, 0.2]).as_matrix()
    target = np.array([0.0, 1.0, 0.0])          # pelvis direction that should see the bump
    v0 = rot.T @ target                         # where the bump must sit on the head
    dist = np.linalg.norm(head.directions - v0, axis=1) * RH
    head.depth_m = 4e-6 * np.exp(-0.5 * (dist / 1.5e-3) ** 2)
    grid_head = head.derived()["grid"]
    e = np.array([0.0, C, 0.0])
    u = np.array([target, [math.sin(0.2), math.cos(0.2), 0.0]])
    g = gap_at_directions(u, e, rot, NONE, grid_head, RC, RH, True)
    g0 = gap_at_directions(u, e, rot, NONE, NONE, RC, RH, False)
    assert (g - g0)[0] == pytest.approx(4e-6, rel=0.03, abs=0)
    # 2.8 mm away along the cup: exp(-0.5 (2.8/1.5)^2) of the bump
    assert (g - g0)[1] == pytest.approx(4e-6 * math.exp(-0.5 * (0.2 * RH / 1.5e-3) ** 2),
                                        rel=0.1, abs=0)
    # and read on the head nodes themselves, with their own depths
    gh = gap_at_head_nodes(head.directions, head.depth_m, e, rot, NONE, RC, RH, True)
    gh0 = gap_at_head_nodes(head.directions, np.zeros(len(head.depth_m)), e, rot, NONE, RC,
                            RH, False)
    assert np.max(np.abs((gh - gh0) - head.depth_m)) < 1e-12


@pytest.mark.slow
def test_conforming_dimple_widens_the_contact_without_overlap():
    """Cup dimple = the head sphere translated by d along the load: wider, lower, no overlap."""
    case = Case().replace(friction={"law": "none"}, wear={"mesh_level": 6},
                          material={"head_poisson_ratio": 0.26, "cup_poisson_ratio": 0.26,
                                    "head_youngs_modulus_Pa": 380e9,
                                    "cup_youngs_modulus_Pa": 380e9})
    n = np.array([0.0, 1.0, 0.0])
    unworn_head, unworn_cup = surfaces_for(case)
    ref = SolvedWear(case, unworn_head, unworn_cup, cells=48)
    _, sol0, _ = ref.solve(n, np.eye(3), 3000.0)

    head, cup = surfaces_for(case)
    d = C + 8e-6
    cos = cup.directions @ n
    sin2 = np.clip(1 - cos**2, 0, None)
    reach = d * cos + np.sqrt(RH**2 - d * d * sin2)   # head sphere about d n, along u
    cup.depth_m = np.maximum(reach - RC, 0.0)
    worn = SolvedWear(case, head, cup, cells=48)
    for _ in range(2):                                 # settle the touching position
        _grid, sol, e = worn.solve(n, np.eye(3), 3000.0)
    assert sol.contact_area_m2 > 1.5 * sol0.contact_area_m2
    # the peak falls less than the mean: a conforming dimple loads its rim (punch-like)
    assert sol.pressure_Pa.max() < 0.85 * sol0.pressure_Pa.max()
    assert 3000.0 / sol.contact_area_m2 < 0.4 * 3000.0 / sol0.contact_area_m2
    # the rigid head at the touching position overlaps no node of the worn cup
    touch = e - sol.approach_m * n
    grids = (cup.derived()["grid"], head.derived()["grid"])
    g_nodes = gap_at_directions(cup.directions[cos > 0.5], touch, np.eye(3), grids[0],
                                grids[1], RC, RH, True)
    assert g_nodes.min() > -0.05e-6
    # the solved gap closes where it carries load, and opens nowhere below zero
    assert (touch @ n) == pytest.approx(d, abs=0.3e-6)


def test_the_gap_minimum_is_not_refined_across_the_rim_kink():
    """At the rim the cup's profile curvature jumps (1/R_c → 1/r_e): one cell onto the edge
    the gap rises steeply.  A parabola through samples on both sides put the minimum
    below every sample (the touching reach of a 20-Mc pocket 10 µm short); on one smooth
    piece the refinement stays and recovers the vertex between cells."""
    from hipdyn.contact.gap import ON_BEARING, ON_RIM_EDGE, gap_minimum

    dx = 0.5e-3                                    # cell side [m]
    x = (np.arange(7) - 3) * dx
    xx, yy = np.meshgrid(x, x, indexing="ij")
    # the bearing sphere (x <= 0): a worn pocket's floor, 2e-2 /m of curvature, falling
    # towards the rim at x = 0; beyond it the rounded edge (r_e = 1 mm) falls away
    sphere = 1e-2 * (xx**2 + yy**2) - 2e-3 * xx
    edge = 1e-2 * yy**2 + xx**2 / (2.0 * 1e-3)
    gap = np.where(xx <= 0.0, sphere, edge)
    branch = np.where(xx <= 0.0, ON_BEARING, ON_RIM_EDGE).astype(np.int8)
    # the true minimum of this piecewise gap is 0 at the kink (x = 0, y = 0)
    bare, _ = gap_minimum(gap)
    low, cell = gap_minimum(gap, branch)
    assert cell == (3, 3)
    assert bare < -10e-6                           # the bug: ~14 µm below every sample
    assert low == pytest.approx(0.0, abs=1e-12)    # y refines (0 there); x stays the sample
    # one smooth piece: the vertex half a cell off the samples is recovered exactly
    smooth = 1e-2 * ((xx - 0.5 * dx) ** 2 + yy**2) + 1e-6
    low, _ = gap_minimum(smooth, np.zeros_like(branch))
    assert low == pytest.approx(1e-6, abs=1e-15)


def test_profile_branch_follows_the_profile_radius():
    """The pieces the gap's refinement keeps apart are profile_radius's: sphere within
    θ_b, the torus up to its end at the face, the face beyond; the radius is continuous."""
    from hipdyn.contact.gap import ON_BEARING, ON_FACE, ON_RIM_EDGE, profile_branch, rim_array
    from hipdyn.contact.rim import CupRim, profile_radius

    case = Case()
    rim = CupRim.of(case.geometry)
    a = rim.axis
    w = np.cross(a, [1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    # up to 89°: the face (which starts at 87.8° here) meets every ray that rises
    theta = np.radians(np.linspace(80.0, 89.0, 2001))
    dirs = np.cos(theta)[:, None] * a + np.sin(theta)[:, None] * w
    br = profile_branch(dirs, rim.cup_radius_m, rim)
    assert br[0] == ON_BEARING and br[-1] == ON_FACE and np.all(np.diff(br) >= 0)
    assert np.all(br[np.cos(theta) >= math.cos(rim.half_angle_rad)] == ON_BEARING)
    assert np.any(br == ON_RIM_EDGE)
    args = rim.as_tuple()
    r = np.array([profile_radius(*u, *args) for u in dirs])
    # continuous where the piece changes: the step there is no larger than its neighbours'
    step = np.abs(np.diff(r))
    for k in np.flatnonzero(np.diff(br)):
        assert step[k] <= 2.0 * max(step[k - 1], step[k + 1]) + 1e-12, k
    assert np.all(profile_branch(dirs, rim.cup_radius_m, None) == ON_BEARING)
    assert np.array_equal(profile_branch(dirs, rim.cup_radius_m, rim_array(rim)), br)


def _numpy_directions(grid):
    """The orthographic map's directions as numpy writes them (the compiled one's reference)."""
    x = grid.centres_m() / grid.r_cup_m
    xx, yy = np.meshgrid(x, x, indexing="ij")
    z = np.sqrt(np.clip(1.0 - xx**2 - yy**2, 0.0, None))
    u = xx[..., None] * grid.t1 + yy[..., None] * grid.t2 + z[..., None] * grid.normal
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return u.reshape(-1, 3)


def test_grid_frame_and_directions_are_numpys_bit_for_bit():
    """The written-out tangent frame and the compiled grid directions repeat numpy's
    arithmetic exactly (the friction runs' figures move by ~1 % on round-off alone), on
    grids inside and wider than the sphere's silhouette and normals near either helper."""
    from hipdyn.contact.gap import ContactGrid, tangent_basis

    rng = np.random.default_rng(7)
    normals = [rng.normal(size=3) for _ in range(40)] + [np.array([0.1, -0.2, 0.95]),
                                                          np.array([0.0, 0.0, -1.0])]
    for k, n in enumerate(normals):
        n = n / np.linalg.norm(n)
        helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        t1 = np.cross(helper, n)
        t1 /= np.linalg.norm(t1)
        a, b = tangent_basis(n)
        assert np.array_equal(a, t1) and np.array_equal(b, np.cross(n, t1))
        half = 20e-3 if k % 5 == 0 else float(rng.uniform(1e-3, 12e-3))  # some past R
        grid = ContactGrid.around(n, half, int(rng.choice([24, 47, 48])), 0.01405)
        assert np.array_equal(grid.directions(), _numpy_directions(grid))
