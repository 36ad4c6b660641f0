"""The stripe's figures (hipdyn.stripe) on planted bands of known size.

A band of rim depth on a fine icosphere (level 7: node spacing h ~0.1 mm on a 14 mm head) must
come back with its length and width within max(3 %, h / size) (the band's edges fall between
nodes: the sampled band's variance is short of the continuous one by about one node row) and
its depth exactly; the figures do not depend on the frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from hipdyn.mesh import icosphere, node_areas
from hipdyn.stripe import stripe_figures, stripe_summary
from hipdyn.wear.stripe_band import (
    MOMENT_COUNT,
    add_moments,
    moment_band,
    projected,
    rounding_section,
    stripe_frame,
    stripe_outline,
)

R = 0.014


@pytest.fixture(scope="module")
def sphere():
    verts, faces = icosphere(7)
    return verts, node_areas(verts, faces, R)


def band(verts, length_m, width_m, depth_m=5e-6):
    """Rim depth on the great-circle band around +x through the equator: |arc along| ≤ L/2,
    |latitude arc| ≤ w/2."""
    along = R * np.arctan2(verts[:, 1], verts[:, 0])
    across = R * np.arcsin(np.clip(verts[:, 2], -1, 1))
    inside = (np.abs(along) <= length_m / 2) & (np.abs(across) <= width_m / 2)
    return np.where(inside, depth_m, 0.0)


@pytest.mark.parametrize("length_mm, width_mm", [(8.0, 1.0), (20.0, 2.0), (4.0, 4.0)])
def test_planted_band_comes_back(sphere, length_mm, width_mm):
    verts, areas = sphere
    depth = band(verts, length_mm * 1e-3, width_mm * 1e-3)
    length, width, deepest = stripe_figures(verts, areas, depth, R)
    h_mm = 0.1
    assert length == pytest.approx(length_mm * 1e-3, rel=max(0.03, h_mm / length_mm), abs=0)
    assert width == pytest.approx(width_mm * 1e-3, rel=max(0.03, h_mm / width_mm), abs=0)
    assert deepest == 5e-6


def test_frame_does_not_matter(sphere):
    verts, areas = sphere
    depth = band(verts, 8e-3, 1e-3)
    q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))
    a = stripe_figures(verts, areas, depth, R)
    b = stripe_figures(verts @ q.T, areas, depth, R)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=0)


def test_no_rim_wear_reports_zero_and_the_summary_keys(sphere):
    verts, areas = sphere

    class Surface:
        directions, areas_m2, radius_m = verts, areas, R
        rim_depth_m = np.zeros(len(verts))

    s = stripe_summary(Surface, Surface)
    assert set(s) == {f"stripe_{side}_{what}" for side in ("head", "cup")
                      for what in ("length_mm", "width_mm", "depth_um", "resolved")}
    assert all(v == 0.0 and v is not True for v in s.values())
    Surface.rim_depth_m = band(verts, 8e-3, 1e-3, 2e-6)
    s = stripe_summary(Surface, Surface)
    assert s["stripe_cup_length_mm"] == pytest.approx(8.0, rel=0.03, abs=0)
    assert s["stripe_head_depth_um"] == pytest.approx(2.0, rel=1e-12, abs=0)


# ---- the resolved figures: moments of band cells, the rounded rim's section -------------

def _uniform_band_points(rng, length_m, width_m, n=200_000):
    """Directions of points spread uniformly over an L × W band on the sphere about +x
    (arc length along the equator, latitude arc across)."""
    along = rng.uniform(-0.5, 0.5, n) * length_m / R
    across = rng.uniform(-0.5, 0.5, n) * width_m / R
    return np.column_stack([np.cos(across) * np.cos(along), np.cos(across) * np.sin(along),
                            np.sin(across)])


@pytest.mark.parametrize("length_mm, width_mm", [(8.0, 0.05), (6.0, 1.5)])
def test_moments_of_a_uniform_band(length_mm, width_mm):
    """Points spread over a band come back as its length and width (sampling noise ~0.3 %)
    in a frame 0.7 mm off the band's centre along it and 40 µm across (a frame off the
    centre across it by β sees the band's great circle sag by about β R (a/R)²/2 over
    its half-length a: 17 µm at β = 0.03 rad, +3 % on a 50 µm band); moments add across
    calls."""
    rng = np.random.default_rng(5)
    u = _uniform_band_points(rng, length_mm * 1e-3, width_mm * 1e-3)
    w = rng.uniform(0.5, 1.5, len(u))
    tilt = np.array([1.0, 0.05, -0.003])
    frame = stripe_frame(tilt)
    whole = np.zeros(MOMENT_COUNT)
    add_moments(whole, projected(frame, u, R), w)
    halves = np.zeros(MOMENT_COUNT)
    for part in (slice(0, 1000), slice(1000, None)):
        add_moments(halves, projected(frame, u[part], R), w[part])
    np.testing.assert_allclose(halves, whole, rtol=1e-9, atol=0)
    length, width, _, along = moment_band(whole)
    assert length == pytest.approx(length_mm * 1e-3, rel=0.01, abs=0)
    assert width == pytest.approx(width_mm * 1e-3, rel=0.01, abs=0)
    # the band's axis is the equator (the frame's y direction mostly)
    axis3 = along[0] * frame[1] + along[1] * frame[2]
    assert abs(axis3[1]) > 0.99


def test_rounding_section_against_a_raster():
    """The removed section's width along the original profile, against an independent
    raster of the two profiles' solids (points in the old solid but not the new, each
    placed at its nearest point of the original profile); its area is the exact one."""
    from hipdyn.contact.rim import CupRim, rounding_area_m2

    rim = CupRim(np.array([0.0, 0.0, 1.0]), 0.01405, np.radians(84.0), 1e-3)
    rounded = rim.rounded(2.0e-3)
    width, area = rounding_section(rim, rounded)
    assert area == rounding_area_m2(rim, rounded)

    def solid(r, rho, z):
        # material: outside the sphere, above the face (towards the dome), and in the corner
        # the tube rounds (between the sphere's and the face's tangent directions from its
        # centre) inside the tube
        dr, dz = rho - r.tube_radius_m, z - r.tube_height_m
        corner = (np.arctan2(dz, dr) >= np.arctan2(-r.tube_height_m, -r.tube_radius_m)) & (
            np.arctan2(dz, dr) <= -0.5 * np.pi)
        out_of_tube = np.hypot(dr, dz) > r.edge_radius_m
        return (np.hypot(rho, z) > r.cup_radius_m) & (z > r.face_height_m) & ~(corner
                                                                            & out_of_tube)

    h = 4e-6
    rho, z = np.meshgrid(np.arange(0.0125, 0.0165, h), np.arange(-0.002, 0.003, h))
    removed = solid(rim, rho, z) & ~solid(rounded, rho, z)
    assert removed.sum() * h * h == pytest.approx(area, rel=0.02, abs=0)
    line = rim.meridian(rounded.half_angle_rad - 0.05, rounded.tube_radius_m + 1e-4, 3000)
    s_line = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    pts = np.column_stack([rho[removed], z[removed]])
    nearest = np.argmin(((pts[:, None, :] - line[None, ::3, :]) ** 2).sum(-1), axis=1)
    s = s_line[::3][nearest]
    assert width == pytest.approx(np.sqrt(12.0 * s.var()), rel=0.05, abs=0)
    assert rounding_section(rim, rim) == (0.0, 0.0)


def test_summary_prefers_the_resolved_figures(sphere):
    """With moments the head's figures are the moments' band and depth V/(L W), the cup's
    width the rounded rim's section and its depth V/(L W) too; without, the nodes'."""
    from hipdyn.contact.rim import CupRim

    verts, areas = sphere
    rng = np.random.default_rng(2)
    moments = np.zeros(MOMENT_COUNT)
    u = _uniform_band_points(rng, 7e-3, 0.8e-3, 50_000)
    add_moments(moments, projected(stripe_frame([1.0, 0, 0]), u, R), np.full(len(u), 1e-9))

    class Surface:
        directions, areas_m2, radius_m = verts, areas, R
        rim_depth_m = band(verts, 8e-3, 1e-3, 2e-6)
        rim_volume_m3 = float(areas @ rim_depth_m)
        stripe_moments = moments * rim_volume_m3 / moments[0]

    rim = CupRim(np.array([0.0, 0.0, 1.0]), 0.01405, np.radians(84.0), 1e-3)
    worn = rim.rounded(1.6e-3)
    s = stripe_summary(Surface, Surface, rim, worn)
    assert s["stripe_head_length_mm"] == pytest.approx(7.0, rel=0.01, abs=0)
    assert s["stripe_head_width_mm"] == pytest.approx(0.8, rel=0.01, abs=0)
    assert s["stripe_head_depth_um"] == pytest.approx(
        Surface.rim_volume_m3 / (s["stripe_head_length_mm"] * s["stripe_head_width_mm"]
                                 * 1e-6) * 1e6, rel=1e-9, abs=0)
    across, _ = rounding_section(rim, worn)
    assert s["stripe_head_resolved"] is True and s["stripe_cup_resolved"] is True
    assert s["stripe_cup_length_mm"] == s["stripe_head_length_mm"]
    assert s["stripe_cup_width_mm"] == pytest.approx(across * 1e3, rel=1e-12, abs=0)
    # L W D is the rim volume on both surfaces
    for side in ("head", "cup"):
        lwd = (s[f"stripe_{side}_length_mm"] * s[f"stripe_{side}_width_mm"]
               * s[f"stripe_{side}_depth_um"] * 1e-12)
        assert lwd == pytest.approx(Surface.rim_volume_m3, rel=1e-12, abs=0)
    # moments that carry a fraction of the rim volume (a run resumed from a checkpoint
    # without them) give way to the nodes, as no moments do
    for share in (0.3, 0.0):
        Surface.stripe_moments = moments * share * Surface.rim_volume_m3 / moments[0]
        s = stripe_summary(Surface, Surface, rim, worn)
        assert s["stripe_head_depth_um"] == pytest.approx(2.0, rel=1e-12, abs=0)
        assert s["stripe_head_resolved"] is False
    s = stripe_summary(Surface, Surface, rim, worn)
    # the nodes' (one node spacing of 0.1 mm in a 1 mm band: test_planted_band_comes_back)
    assert s["stripe_head_width_mm"] == pytest.approx(1.0, rel=0.1, abs=0)
    assert s["stripe_head_depth_um"] == pytest.approx(2.0, rel=1e-12, abs=0)


def test_outline_encloses_the_band():
    """The outline drawn on the maps goes back through :func:`projected` to the band's
    rectangle: its extent along and across is the length and width, about the mean."""
    rng = np.random.default_rng(9)
    u = _uniform_band_points(rng, 6e-3, 1.2e-3, 50_000)
    frame = stripe_frame([1.0, 0.02, 0.0])
    moments = np.zeros(MOMENT_COUNT)
    add_moments(moments, projected(frame, u, R), np.ones(len(u)))
    length, width, mean, along = moment_band(moments)
    ring = stripe_outline(frame, moments, R, length, width)
    np.testing.assert_allclose(np.linalg.norm(ring, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(ring[0], ring[-1], rtol=0, atol=1e-15)
    xy = projected(frame, ring, R) - mean
    a, b = xy @ along, xy @ np.array([-along[1], along[0]])
    assert np.ptp(a) == pytest.approx(length, rel=1e-9, abs=0)
    assert np.ptp(b) == pytest.approx(width, rel=1e-9, abs=0)
    assert stripe_outline(None, moments, R, length, width).shape == (0, 3)


# ---- surviving mutants of 2026-12-24: each surface's own radius, the resolved share ----

def test_node_figures_use_each_surfaces_own_radius(sphere):
    verts, areas = sphere

    class Head:
        directions, areas_m2, radius_m = verts, areas, 0.014
        rim_depth_m = band(verts, 8e-3, 1e-3)

    class Cup(Head):
        radius_m = 0.01405

    s = stripe_summary(Head, Cup)
    for surf, side in ((Head, "head"), (Cup, "cup")):
        length, width, _ = stripe_figures(verts, areas, surf.rim_depth_m, surf.radius_m)
        assert s[f"stripe_{side}_length_mm"] == pytest.approx(length * 1e3, rel=1e-12, abs=0)
        assert s[f"stripe_{side}_width_mm"] == pytest.approx(width * 1e3, rel=1e-12, abs=0)
    assert s["stripe_cup_length_mm"] == pytest.approx(
        s["stripe_head_length_mm"] * 0.01405 / 0.014, rel=1e-6, abs=0)


@pytest.mark.parametrize("share", [0.5, 0.6, 0.95])
def test_moments_at_or_above_the_resolved_share_are_used(sphere, share):
    verts, areas = sphere
    rng = np.random.default_rng(2)
    moments = np.zeros(MOMENT_COUNT)
    u = _uniform_band_points(rng, 7e-3, 0.8e-3, 20_000)
    add_moments(moments, projected(stripe_frame([1.0, 0, 0]), u, R), np.ones(len(u)))

    class Surface:
        directions, areas_m2, radius_m = verts, areas, R
        rim_depth_m = band(verts, 8e-3, 1e-3, 2e-6)
        rim_volume_m3 = float(areas @ rim_depth_m)
        stripe_moments = moments * share * rim_volume_m3 / moments[0]

    s = stripe_summary(Surface, Surface)
    assert s["stripe_head_resolved"] is True
    assert s["stripe_head_length_mm"] == pytest.approx(7.0, rel=0.02, abs=0)

