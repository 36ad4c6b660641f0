"""The cup mesh with its rim edge: nodes on the sphere cap and on the torus, exact areas, a
clean triangulation, and the gap that sees the edge fall away beyond the bearing arc."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import gap_at_head_nodes

from hipdyn.contact.gap import ContactGrid, gap_on_grid
from hipdyn.contact.rim import CupRim, profile_radius
from hipdyn.mesh import cup_axis, cup_with_rim
from hipdyn.params import Case
from hipdyn.wear.surface import cup_surface, surfaces_for

RC, RE = 0.01405, 1e-3
HALF = 84.0
AXIS = cup_axis(45.0, 15.0)


def closed_form_areas(rc=RC, half_deg=HALF, re=RE):
    tb = math.radians(half_deg)
    cap = 2 * math.pi * rc * rc * (1 - math.cos(tb))
    band = 2 * math.pi * re * ((rc + re) * math.sin(tb) * tb - re * (1 - math.cos(tb)))
    return cap, band


@pytest.mark.parametrize("level", [4, 5])
def test_cup_mesh_covers_cap_and_edge_with_exact_areas(level):
    """Σ node areas = 2πR_c²(1 − cos θ_b) + 2π r_e (ρ_t θ_b − r_e (1 − cos θ_b)); the raw
    triangles already come within 2.1 % (level 4) / 0.9 % (level 5) of the edge band."""
    dirs, radii, faces, on_edge = cup_with_rim(level, AXIS, HALF, RC, RE)
    cup = cup_surface(RC, AXIS, HALF, level, RE)
    cap, band = closed_form_areas()
    assert cup.areas_m2.sum() == pytest.approx(cap + band, rel=1e-12, abs=0)
    assert cup.areas_m2[on_edge].sum() < band          # the θ_b ring shares both parts
    p = (dirs * radii[:, None])[faces]
    tri = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    edge_tri = on_edge[faces].any(axis=1)
    tol = {4: 0.025, 5: 0.012}[level]
    assert tri[edge_tri].sum() == pytest.approx(band, rel=tol, abs=0)
    assert tri[~edge_tri].sum() == pytest.approx(cap, rel=tol / 5, abs=0)
    assert np.all(cup.areas_m2 > 0)


def test_cup_mesh_is_a_clean_disc_with_the_edge_on_the_torus():
    """Every edge in one or two triangles, the only border the outer ring at the face, no
    unused node, normals away from the cavity; edge nodes on the torus, the rest on the
    sphere within the bearing arc."""
    dirs, radii, faces, on_edge = cup_with_rim(4, AXIS, HALF, RC, RE)
    rim = CupRim(AXIS, RC, math.radians(HALF), RE)
    edges = np.sort(np.vstack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts) == {1, 2}
    border = np.unique(uniq[counts == 1])
    pos = dirs * radii[:, None]
    # the border: the rounding's end, at the face's height below the tube centre circle
    height = pos[border] @ AXIS
    np.testing.assert_allclose(height, rim.tube_height_m - RE, rtol=0, atol=1e-12)
    assert len(np.unique(faces)) == len(dirs)
    p = pos[faces]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", normal, p.mean(axis=1)) > 0)
    # the torus: |p − q(w)| = r_e with w the node's azimuth direction
    pe = pos[on_edge]
    w = pe - (pe @ AXIS)[:, None] * AXIS
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    q = rim.tube_height_m * AXIS + rim.tube_radius_m * w
    np.testing.assert_allclose(np.linalg.norm(pe - q, axis=1), RE, rtol=1e-12)
    sphere = ~on_edge
    np.testing.assert_allclose(radii[sphere], RC, rtol=0, atol=0)
    assert np.all(dirs[sphere] @ AXIS >= math.cos(math.radians(HALF)) - 1e-12)
    # the profile radius along each node's direction is the node's radius
    args = (*AXIS, RC, math.cos(math.radians(HALF)), math.sin(math.radians(HALF)), RE)
    prof = np.array([profile_radius(*u, *args) for u in dirs])
    np.testing.assert_allclose(prof, radii, rtol=1e-12)


def test_case_cup_mesh_node_counts_and_worn_positions():
    """The founding case's cup (mesh level from the case) carries the edge; node positions
    are each node's own radius plus its depth."""
    case = Case()
    _head, cup = surfaces_for(case)
    edge = cup.node_radii_m > cup.radius_m
    assert edge.sum() > 100
    assert len(cup.directions) == len(cup.areas_m2) == len(cup.depth_m)
    cup.depth_m = np.full(len(cup.depth_m), 1e-6)
    r = np.linalg.norm(cup.vertices_m(), axis=1)
    np.testing.assert_allclose(r, cup.node_radii_m + 1e-6, rtol=1e-12)
    cap, band = closed_form_areas(case.geometry.cup_radius_m, case.geometry.cup_half_angle_deg,
                                  case.geometry.rim_edge_radius_m)
    assert cup.areas_m2.sum() == pytest.approx(cap + band, rel=1e-12, abs=0)


def test_gap_beyond_the_bearing_arc_sees_the_edge():
    """A head pushed towards the rim: inside the cone the gap is the sphere's; beyond θ_b
    the rounded edge falls away, so the gap exceeds the sphere-continued one there, and
    more the further out."""
    rim = CupRim(AXIS, RC, math.radians(HALF), RE)
    rh = RC - 50e-6
    # contact direction at θ = θ_b − 1°, head centre 40 µm out along it
    w = np.cross(AXIS, [1.0, 0.0, 0.0])
    w /= np.linalg.norm(w)
    th = math.radians(HALF - 1.0)
    n = math.cos(th) * AXIS + math.sin(th) * w
    e = 40e-6 * n
    grid = ContactGrid.around(n, 2e-3, 41, RC)
    none = np.zeros((2, 2))
    g_rim = gap_on_grid(grid, e, np.eye(3), none, none, RC, rh, worn=False, rim=rim)
    g_sph = gap_on_grid(grid, e, np.eye(3), none, none, RC, rh, worn=False)
    u = grid.directions().reshape(41, 41, 3)
    theta = np.degrees(np.arccos(np.clip(u @ AXIS, -1, 1)))
    inside = theta <= HALF
    np.testing.assert_array_equal(g_rim[inside], g_sph[inside])
    beyond = theta > HALF + 0.5
    assert beyond.any() and np.all(g_rim[beyond] > g_sph[beyond])
    # the same on the head's nodes
    head, _ = surfaces_for(Case())
    gh = gap_at_head_nodes(head.directions, head.depth_m, e, np.eye(3), none, RC, rh, False,
                           rim)
    gh0 = gap_at_head_nodes(head.directions, head.depth_m, e, np.eye(3), none, RC, rh, False)
    out = head.directions @ AXIS < math.cos(math.radians(HALF + 0.5))
    assert np.all(gh[out] >= gh0[out]) and np.any(gh[out] > gh0[out] + 1e-6)
