"""The rim band solver: rectangular Love cells, Hertz's ellipse and line contact, the real
rim's pressure converging only with its edge radius in the gap, and the fitted rim law."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hipdyn.contact.halfspace import HalfSpaceSolver, love_kernel
from hipdyn.contact.rim import ON_EDGE, CupRim, edge_curvatures, rim_contact
from hipdyn.contact.rim_solver import (
    FIT_LOADS_N,
    REFERENCE_SEPARATION_M,
    RimBand,
    RimSolver,
    edge_angle,
    fit_rim_law,
    head_at_separation,
    head_on_edge,
    hertz_ellipse,
    meridian_of,
    profile_points,
    rim_law,
    rim_solver,
)
from hipdyn.params import Case

E, NU = 380e9, 0.26
ESTAR = 1.0 / (2 * (1 - NU**2) / E)          # alumina on alumina
RH, C = 0.014, 50e-6
RC = RH + C
AXIS = np.array([0.0, 0.0, 1.0])
HALF = math.radians(84.0)                    # bearing arc 168°


def quadratic_gap(nx, ny, hx, hy, curv_x, curv_y):
    dx, dy = 2 * hx / nx, 2 * hy / ny
    x = (np.arange(nx) + 0.5) * dx - hx
    y = (np.arange(ny) + 0.5) * dy - hy
    return dx, dy, curv_x * x[:, None] ** 2 + curv_y * y[None, :] ** 2


def test_love_kernel_rectangle_closed_forms():
    """Centre of a uniform a × b rectangle: ∫∫dA/r = 2a ln((b+d)/(d−b))/2 + ...; far away
    dx dy / r; square cells as before."""
    dx, dy = 3e-4, 2e-5
    k = love_kernel(8, dx, dy, 12)
    assert k.shape == (16, 24)
    hx, hy = dx / 2, dy / 2
    d = math.hypot(hx, hy)
    centre = 4 * (hx * math.log((hy + d) / hx) + hy * math.log((hx + d) / hy))
    assert k[0, 0] == pytest.approx(centre, rel=1e-12, abs=0)
    # far field along each axis and off-axis (signed offsets in the DC-FFT layout)
    assert k[3, 11] == pytest.approx(dx * dy / math.hypot(3 * dx, 11 * dy), rel=0.01, abs=0)
    assert k[6, 0] == pytest.approx(dx * dy / (6 * dx), rel=5e-3, abs=0)
    assert k[-5, -11] == pytest.approx(dx * dy / math.hypot(5 * dx, 11 * dy), rel=5e-3, abs=0)
    np.testing.assert_array_equal(love_kernel(8, dx), love_kernel(8, dx, dx, 8))


def test_hertz_ellipse_reduces_to_the_circle():
    """A ≈ B: the elliptic closed form meets the circular Hertz contact."""
    f, r = 1000.0, 0.014
    a = (3 * f * r / (4 * ESTAR)) ** (1 / 3)
    h = hertz_ellipse(0.5 / r, 0.5 / r * (1 + 1e-6), f, ESTAR)
    assert h.a_m == pytest.approx(a, rel=1e-5, abs=0)
    assert h.b_m == pytest.approx(a, rel=1e-5, abs=0)
    assert h.approach_m == pytest.approx(a * a / r, rel=1e-5, abs=0)
    assert h.p0_Pa == pytest.approx(3 * f / (2 * math.pi * a * a), rel=1e-5, abs=0)


@pytest.mark.parametrize("r_cyl", [1e-3, 0.2e-3])
def test_rectangular_cells_give_hertz_ellipse(r_cyl):
    """Sphere R = 14 mm on a crossed convex cylinder r (1 mm: a/b ≈ 6; 0.2 mm: ≈ 12), 1 kN:
    peak pressure, approach and area of the half-space solution on cells with dx ≠ dy
    against Hertz (semi-axes from the complete elliptic integrals)."""
    f = 1000.0
    ca, cb = 0.5 / RH, 0.5 * (1 / RH + 1 / r_cyl)
    h = hertz_ellipse(ca, cb, f, ESTAR)
    assert h.a_m / h.b_m > 5
    dx, dy, gap = quadratic_gap(64, 48, 1.3 * h.a_m, 1.3 * h.b_m, ca, cb)
    assert dx / dy > 4
    sol = HalfSpaceSolver(64, dx, ESTAR, dy_m=dy, m=48).solve(gap, f, tol=1e-8)
    assert sol.pressure_Pa.sum() * dx * dy == pytest.approx(f, rel=1e-9, abs=0)
    assert sol.pressure_Pa.max() == pytest.approx(h.p0_Pa, rel=0.01, abs=0)
    assert sol.approach_m == pytest.approx(h.approach_m, rel=0.01, abs=0)
    assert sol.contact_area_m2 == pytest.approx(math.pi * h.a_m * h.b_m, rel=0.03, abs=0)


def test_long_band_centre_is_a_hertz_line_contact():
    """A 6 mm long cylinder-like gap y²/(2R'): away from its ends the centre row carries
    p0 = √(w E*/(π R')) over the half-width b = √(4 w R'/(π E*)) (w its load per length)."""
    rp = 1.0 / (1 / RH + 1 / 1e-3)
    length, w_nominal = 6e-3, 3e5
    b_nominal = math.sqrt(4 * w_nominal * rp / (math.pi * ESTAR))
    nx, ny = 96, 64
    dx, dy = length / nx, 3 * b_nominal / ny
    y = (np.arange(ny) + 0.5) * dy - 1.5 * b_nominal
    gap = np.repeat((y**2 / (2 * rp))[None, :], nx, axis=0)
    sol = HalfSpaceSolver(nx, dx, ESTAR, dy_m=dy, m=ny).solve(gap, w_nominal * length,
                                                             tol=1e-8)
    row = sol.pressure_Pa[nx // 2]
    w = row.sum() * dy
    assert 0.85 < w / w_nominal < 1.0        # the flat ends carry more than their share
    p0 = math.sqrt(w * ESTAR / (math.pi * rp))
    b = math.sqrt(4 * w * rp / (math.pi * ESTAR))
    assert row.max() == pytest.approx(p0, rel=0.01, abs=0)
    inside = np.abs(y) < 0.8 * b
    assert np.max(np.abs(row[inside] - p0 * np.sqrt(1 - (y[inside] / b) ** 2))) < 0.02 * p0


def test_profile_is_the_sphere_then_the_torus_then_the_face():
    """Arc-length profile: on the sphere |P| = R_c, on the edge |P − q| = r_e, the face at
    the height of the torus's lowest point; continuous with a continuous tangent."""
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    s = np.array([-2e-3, -1e-9, 0.0, 1e-9, 0.5e-3, rim.edge_radius_m * HALF - 1e-9,
                  rim.edge_radius_m * HALF + 1e-9, rim.edge_radius_m * HALF + 1e-3])
    rho, z = profile_points(rim, s)
    assert math.hypot(rho[0], z[0]) == pytest.approx(RC, rel=1e-12, abs=0)
    on_torus = np.hypot(rho[3:6] - rim.tube_radius_m, z[3:6] - rim.tube_height_m)
    np.testing.assert_allclose(on_torus, rim.edge_radius_m, rtol=1e-12)
    assert z[-1] == pytest.approx(rim.tube_height_m - rim.edge_radius_m, rel=1e-12, abs=0)
    assert rho[-1] == pytest.approx(rim.tube_radius_m + 1e-3, rel=1e-12, abs=0)
    # continuity at both joints (to the 1e-9 m steps)
    assert abs(rho[2] - rho[1]) < 2e-9 and abs(z[3] - z[1]) < 2e-9
    assert abs(rho[6] - rho[5]) < 2e-9 and abs(z[6] - z[5]) < 2e-9
    # unit speed: arc length is arc length
    ss = np.linspace(-1e-3, 3e-3, 4001)
    r2, z2 = profile_points(rim, ss)
    speed = np.hypot(np.diff(r2), np.diff(z2)) / np.diff(ss)
    np.testing.assert_allclose(speed, 1.0, atol=1e-6)


def test_band_gap_is_exact_and_touches_at_the_edge_point():
    """A head placed on the edge at γ touches it there (rim_contact: δ = 0, on the edge) and
    the band's gap is |P − e| − R_h ≥ 0, vanishing at the contact point."""
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    w = np.array([1.0, 0.0, 0.0])
    gamma = math.radians(3.0)
    e = head_on_edge(rim, RH, gamma, w)
    status, delta = rim_contact(*e, RH, *rim.as_tuple())[:2]
    assert status == ON_EDGE and abs(delta) < 1e-15
    assert edge_angle(rim, e, RH)[1] == pytest.approx(gamma, rel=1e-9, abs=0)
    band = RimBand(rim, w, rim.edge_radius_m * gamma, 2e-3, 40e-6, 33, 33)
    gap = band.gap(e, RH)
    assert gap.min() > -1e-15
    assert gap[16, 16] < 1e-15                       # the centre cell is the contact point
    pts = band.points()
    assert np.linalg.norm(pts[16, 16] - rim.edge_points(w, gamma)[0]) < 1e-12
    e2 = head_at_separation(rim, RH, 0.5e-3, w)
    assert np.linalg.norm(e2) == pytest.approx(0.5e-3, rel=1e-9, abs=0)


def _reference(r_edge, separation=0.5e-3):
    rim = CupRim(AXIS, RC, HALF, r_edge)
    return rim, head_at_separation(rim, RH, separation, meridian_of(rim, np.zeros(3)))


@pytest.mark.parametrize(("r_edge", "separation"), [(0.25e-3, 1.5e-3), (1e-3, 0.5e-3),
                                                    (2e-3, 0.5e-3)])
def test_rim_peak_pressure_is_the_local_line_contact_and_hertz_ellipse(r_edge, separation):
    """On the real rim (1 kN) the band's widest row is a line contact of
    R' = 1/(1/R_h + 1/r_e), and the whole band Hertz's ellipse of the edge's principal
    curvatures (ratio ~10³: the band is 50–120 times longer than wide).  The head sits far
    enough round the edge for the band to stay on the torus (with r_e = 0.25 mm at 0.5 mm
    it straddles the tangent point and the peak is 5 % below the torus's line contact)."""
    rim, e = _reference(r_edge, separation)
    res = RimSolver(rim, RH, ESTAR).solve(e, 1000.0)
    rp = 1.0 / (1 / RH + 1 / rim.edge_radius_m)
    w = res.line_load_N_per_m
    assert res.peak_pressure_Pa == pytest.approx(math.sqrt(w * ESTAR / (math.pi * rp)),
                                                 rel=0.01, abs=0)
    k_across, k_along = edge_curvatures(rim, res.gamma_rad)
    h = hertz_ellipse(0.5 * (1 / RH - k_along), 0.5 * (1 / RH - k_across), 1000.0, ESTAR)
    assert h.a_m / h.b_m > 50
    assert res.peak_pressure_Pa == pytest.approx(h.p0_Pa, rel=0.005, abs=0)
    assert res.solution.approach_m == pytest.approx(h.approach_m, rel=0.005, abs=0)
    assert not res.truncated


def _peaks(r_edge, across):
    rim, e = _reference(r_edge)
    return [RimSolver(rim, RH, ESTAR, nx=48, ny=n).solve(e, 1000.0, window=(5.5e-3, 60e-6))
            .peak_pressure_Pa for n in across]


def test_rim_pressure_converges_with_the_edge_radius_in_the_gap():
    """Refining the band across the edge (12 → 96 cells over 120 µm): with r_e = 1 mm the
    peak settles (3.88, 3.90, 3.90, 3.90 GPa); with a sharp corner (r_e = 1 µm) it keeps
    growing (12.7 → 27 GPa and on): the radius must be resolved."""
    across = (12, 24, 48, 96)
    rounded = _peaks(1e-3, across)
    assert abs(rounded[-1] / rounded[-2] - 1) < 0.002
    assert abs(rounded[1] / rounded[-1] - 1) < 0.01
    assert rounded[-1] == pytest.approx(3.90e9, rel=0.01, abs=0)
    sharp = _peaks(1e-6, across)
    assert sharp[-1] > 2.0 * sharp[0]
    assert all(b > a for a, b in itertools.pairwise(sharp))


def test_rim_law_fits_the_solver_at_other_loads():
    """F = K δ^m fitted over 50 N–5 kN reproduces the solver at loads outside the fit, and is
    cached per geometry (alumina CoC, founding geometry)."""
    case = Case()
    law = rim_law(case)
    assert rim_law(case) is law
    # the interface the dynamics uses: hipdyn.contact.rim.RimLaw
    from hipdyn.contact.rim import RimLaw

    assert isinstance(law, RimLaw)
    assert 1.45 < law.exponent < 1.56
    assert law.fit_error < 0.01
    solver = rim_solver(case)
    e = head_at_separation(solver.rim, RH, 0.5e-3, meridian_of(solver.rim, np.zeros(3)))
    for f in (80.0, 300.0, 1000.0, 3000.0):
        delta = solver.solve(e, f).solution.approach_m
        assert law.force(delta) == pytest.approx(f, rel=0.01, abs=0)
    assert law.force(-1e-6) == 0.0
    np.testing.assert_array_equal(law.force(np.array([0.0, -1.0])), [0.0, 0.0])


def _band_tiling(res, spacing):
    """Points tiling the band's patch of the cup surface at ``spacing`` (and their areas)."""
    band = res.band
    x = np.arange(-band.half_length_m, band.half_length_m, spacing) + 0.5 * spacing
    s = np.arange(-band.half_width_m, band.half_width_m, spacing) + 0.5 * spacing
    tile = RimBand(band.rim, band.w, band.centre_s_m, band.half_length_m, band.half_width_m,
                   len(x), len(s))
    tile.half_length_m, tile.half_width_m = 0.5 * len(x) * spacing, 0.5 * len(s) * spacing
    return tile.points().reshape(-1, 3), np.full(len(x) * len(s), spacing * spacing)


@pytest.mark.parametrize("spacing", [5e-6, 0.25e-3])
def test_band_pressure_onto_nodes_keeps_the_force(spacing):
    """Nodes tiling the band read its pressure averaged over their footprints: Σ p̄ A = F,
    for nodes finer than the band (5 µm) and coarser than its width (0.25 mm, mesh level 6)."""
    from helpers import band_node_peak_pressure

    from hipdyn.contact.rim_nodes import band_node_pressure, profile_coordinates

    rim, e = _reference(1e-3)
    res = RimSolver(rim, RH, ESTAR).solve(e, 1000.0)
    pts, areas = _band_tiling(res, spacing)
    p = band_node_pressure(res, pts, areas)
    assert np.sum(p * areas) == pytest.approx(1000.0, rel=0.02, abs=0)
    # the footprint's peak is the band's peak wherever the footprint covers it
    peak = band_node_peak_pressure(res, pts, areas)
    assert peak.max() == pytest.approx(res.peak_pressure_Pa, rel=1e-12, abs=0)
    assert np.all(peak >= p * (1 - 1e-9))
    if spacing < 1e-5:
        assert p.max() == pytest.approx(res.peak_pressure_Pa, rel=0.05, abs=0)
    else:
        assert p.max() < 0.5 * res.peak_pressure_Pa      # the average hides the thin band
    # the band's own cell centres map back onto their developed coordinates
    x, s = profile_coordinates(res.band, res.band.points().reshape(-1, 3))
    xx, ss = np.meshgrid(res.band.x_m(), res.band.s_m(), indexing="ij")
    np.testing.assert_allclose(x, xx.ravel(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s, ss.ravel(), rtol=0, atol=1e-12)


def test_soft_liner_band_is_the_foundation_on_the_edge_paraboloid():
    """Polyethylene (elastic foundation) on the rim: at light loads, where the band's gap is
    Hertz's quadratic, F = π K_ef δ²/(2√(AB)); at gait loads the band reaches far round the
    rim (weighted by its cells' normals) without being cut off, and the fitted law holds."""
    case = Case().replace(material={"couple": "mop-uhmwpe"})
    solver = rim_solver(case)
    assert solver.kef > 0
    rim = solver.rim
    e = head_at_separation(rim, solver.head_radius, 2e-3, meridian_of(rim, np.zeros(3)))
    for f in (1.0, 5.0):
        res = solver.solve(e, f)
        k_across, k_along = edge_curvatures(rim, res.gamma_rad)
        a_c, b_c = 0.5 * (1 / RH - k_along), 0.5 * (1 / RH - k_across)
        d = res.solution.approach_m
        assert math.pi * solver.kef * d * d / (2 * math.sqrt(a_c * b_c)) == pytest.approx(
            f, rel=0.01, abs=0)
    law = rim_law(case)
    assert 2.0 < law.exponent < 2.5 and law.fit_error < 0.03
    e05 = head_at_separation(rim, solver.head_radius, 0.5e-3, meridian_of(rim, np.zeros(3)))
    for f in (300.0, 3000.0):
        res = solver.solve(e05, f)
        assert not res.truncated
        assert law.force(res.solution.approach_m) == pytest.approx(f, rel=0.03, abs=0)


def test_head_nodes_outside_the_cup_take_no_band_pressure():
    """A liner's band wraps far round the rim (half-length ~2.9 ρ₀) and is mm wide, so its
    reach takes in the whole head; a head node past the edge (outside the cup, where the
    developed s of a point off the surface lands back on the edge) must carry none of it.
    The head's rotated, scaled directions give the same nodes as their points."""
    from hipdyn.contact.rim_nodes import band_nodes
    from hipdyn.mesh import icosphere

    case = Case().replace(material={"couple": "mop-uhmwpe"})
    solver = rim_solver(case)
    rim, r = solver.rim, solver.head_radius
    e = head_at_separation(rim, r, 0.4e-3, meridian_of(rim, np.zeros(3)))
    res = solver.solve(e, 3000.0)
    dirs = icosphere(5)[0]
    areas = np.full(len(dirs), 4.0 * np.pi * r * r / len(dirs))
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    idx, p = band_nodes(res, dirs @ turn, areas, offset_m=res.touching_centre_m,
                        rotation=turn, scale=r)
    pts = res.touching_centre_m + r * dirs
    idx2, p2 = band_nodes(res, pts, areas)
    np.testing.assert_array_equal(idx, idx2)
    np.testing.assert_allclose(p, p2, rtol=1e-9, atol=0)
    theta = np.degrees(np.arccos(pts[idx] @ rim.axis / np.linalg.norm(pts[idx], axis=1)))
    face = np.degrees(np.arctan2(rim.tube_radius_m, rim.tube_height_m - rim.edge_radius_m))
    assert len(idx) > 100
    assert theta.max() < face + 2.0, theta.max()


def test_the_rim_law_is_stored_and_read_back(tmp_path, monkeypatch):
    """The fitted rim law is stored in the kernel cache's keyed folder: a later process
    reads the same numbers instead of five band solves (0.33 s of CPU per run); a foreign
    or damaged file is refitted and replaced."""
    from hipdyn import jitcache
    from hipdyn.contact import rim_solver as rs

    monkeypatch.setattr(jitcache, "activate", lambda: tmp_path)
    inputs = (0.01405, 1.4661, 1e-3, 0.014, 1.8e11, 0.0, 2e-4)
    fitted = rs._cached_law.__wrapped__(*inputs)
    files = list(tmp_path.glob("rim-law-*.json"))
    assert len(files) == 1

    def no_fit(*args, **kwargs):
        raise AssertionError("refitted although the law was stored")

    monkeypatch.setattr(rs, "fit_rim_law", no_fit)
    assert rs._cached_law.__wrapped__(*inputs) == fitted
    # other inputs under the same name (a hash collision, a hand-edited file): refitted
    import json

    record = json.loads(files[0].read_text())
    record["inputs"][3] = 1.0.hex()
    record["stiffness_N_per_m_pow"] *= 2.0
    files[0].write_text(json.dumps(record))
    monkeypatch.undo()
    monkeypatch.setattr(jitcache, "activate", lambda: tmp_path)
    assert rs._cached_law.__wrapped__(*inputs) == fitted
    files[0].write_text("{not json")
    assert rs._cached_law.__wrapped__(*inputs) == fitted
    assert rs._cached_law.__wrapped__(*inputs[:-1], 5e-4) != fitted



# ---- surviving mutants of 2026-12-24: the circle branch, the band's load weights, its
# truncation flag, the fitted law's error ----

def test_hertz_ellipse_exact_circle_branch():
    """A == B exactly (the circular branch): a = (3FR/4E*)^(1/3), δ = a²/R, R = 1/(2A)."""
    f, r = 1000.0, 0.014
    a = (3 * f * r / (4 * ESTAR)) ** (1 / 3)
    h = hertz_ellipse(0.5 / r, 0.5 / r, f, ESTAR)
    assert h.a_m == pytest.approx(a, rel=1e-12, abs=0) and h.b_m == h.a_m
    assert h.approach_m == pytest.approx(a * a / r, rel=1e-12, abs=0)
    assert h.p0_Pa == pytest.approx(3 * f / (2 * math.pi * a * a), rel=1e-12, abs=0)


def test_band_load_weights_are_the_parallel_circle_ratio():
    """Rays from a far centre are parallel (cos = 1 to ~1e-12): the weight of a cell is its
    true area over dx dy, ρ(s)/ρ₀, ρ the cell centre's distance from the axis."""
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    w = meridian_of(rim, np.array([1.0, 0.0, 0.0]))
    band = RimBand(rim, w, 0.5e-3, 2e-3, 0.6e-3, nx=33, ny=24)
    pts = band.points()
    centre_pt = pts[16].mean(axis=0)
    n_out = centre_pt - (centre_pt @ AXIS) * AXIS
    far = centre_pt - 1e3 * n_out / np.linalg.norm(n_out)
    rho = np.linalg.norm(pts - (pts @ AXIS)[..., None] * AXIS, axis=-1)
    c = RimBand(rim, w, 0.5e-3, 1e-9, 1e-9, nx=1, ny=1).points()[0, 0]
    rho0 = np.linalg.norm(c - (c @ AXIS) * AXIS)
    assert np.ptp(rho) > 1e-2 * rho0                    # the ratio varies across the band
    np.testing.assert_allclose(band.load_weights(far), rho / rho0, rtol=1e-9, atol=0)


def test_truncated_flags_the_ends_along_the_rim_only():
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    solver = RimSolver(rim, RH, ESTAR)
    e = head_at_separation(rim, RH, 0.5e-3, meridian_of(rim, np.zeros(3)))
    free = solver.solve(e, 1000.0)
    assert not free.truncated
    hl, hw = free.band.half_length_m, free.band.half_width_m
    assert solver.solve(e, 1000.0, window=(0.3 * hl, 3.0 * hw)).truncated
    assert not solver.solve(e, 1000.0, window=(3.0 * hl, 0.3 * hw)).truncated


def test_rim_law_fit_error_is_the_largest_misfit():
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    solver = RimSolver(rim, RH, ESTAR)
    law = fit_rim_law(solver)
    e = head_at_separation(rim, RH, REFERENCE_SEPARATION_M, meridian_of(rim, np.zeros(3)))
    mis = [abs(law.force(solver.solve(e, f).solution.approach_m) / f - 1) for f in FIT_LOADS_N]
    assert law.fit_error == pytest.approx(max(mis), rel=1e-6, abs=0)


def test_band_extents_are_rounded_up_onto_the_ladder():
    """An extent goes up to the next rung (never down, at most one step of √1.3), a rung
    stays where it is, and a grown band (×1.3, two steps) lands on a rung again."""
    from hipdyn.contact.rim_solver import RIM_WINDOW_GROWTH, RIM_WINDOW_STEP

    for x in (3.7e-5, 1.0e-4, 2.3456e-4, 1.1e-3):
        up = RimSolver.on_ladder(x)
        assert x <= up < x * RIM_WINDOW_STEP * (1 + 1e-12)
        assert RimSolver.on_ladder(up) == pytest.approx(up, rel=1e-12, abs=0)
        grown = RimSolver.on_ladder(up * RIM_WINDOW_GROWTH)
        assert grown == pytest.approx(up * RIM_WINDOW_GROWTH, rel=1e-9, abs=0)


def _relocation_states(rim, n=60):
    """Head centres sliding off the edge while the load rises: a relocation's band states."""
    w = meridian_of(rim, np.zeros(3))
    return [(head_at_separation(rim, RH, s, w), f)
            for s, f in zip(np.linspace(0.6e-3, 0.2e-3, n), np.linspace(300.0, 2500.0, n),
                            strict=True)]


def test_warm_started_band_solves_share_grids_and_keep_the_cold_accuracy():
    """A cycle's band solves (``warm``): rows at nearby forces share a band grid (one
    solver built, not one per extent), start from the last pressure on it and so iterate
    less, and are as close to the converged field as cold solves at the same tolerance
    (peaks within 0.5 %, the Weibull-weighted load Σ p (p/p_0)^10 within 0.2 %);
    ``reset`` makes the next solve cold again."""
    rim = CupRim(AXIS, RC, HALF, 1e-3)
    states = _relocation_states(rim)
    warm = RimSolver(rim, RH, ESTAR)
    warm.warm = True
    cold = RimSolver(rim, RH, ESTAR)
    ref = RimSolver(rim, RH, ESTAR)
    p0 = 2.195e9
    its = {"warm": 0, "cold": 0}
    severe = {"warm": 0.0, "ref": 0.0}
    for e, f in states:
        a, b = warm.solve(e, f, tol=1e-3), cold.solve(e, f, tol=1e-3)
        r = ref.solve(e, f, tol=1e-8)
        its["warm"] += a.solution.iterations
        its["cold"] += b.solution.iterations
        assert a.peak_pressure_Pa == pytest.approx(r.peak_pressure_Pa, rel=5e-3, abs=0)
        for key, sol in (("warm", a), ("ref", r)):
            p = sol.solution.pressure_Pa
            severe[key] += float(np.sum(p * (p / p0) ** 10)) * sol.band.dx_m * sol.band.dy_m
    assert severe["warm"] == pytest.approx(severe["ref"], rel=2e-3, abs=0)
    assert warm.grids_built < len(states) // 4, "rows at nearby forces share a grid"
    assert its["warm"] < 0.9 * its["cold"]      # 0.80 here; 0.53 over a microseparation cycle
    # the band keeps Polonsky & Keer's strict rule: its warm solves took 1379 iterations with
    # the sphere's relaxed one (hipdyn.contact.halfspace.CONJUGACY_ENTRY_FRACTION)
    assert all(entry[0].entry_fraction == 0.0 for entry in warm._grids.values())
    # after reset the same state solves as a cold solver does, to the bit
    e, f = states[-1]
    warm.reset()
    again = warm.solve(e, f, tol=1e-3)
    fresh = RimSolver(rim, RH, ESTAR).solve(e, f, tol=1e-3)
    np.testing.assert_array_equal(again.solution.pressure_Pa, fresh.solution.pressure_Pa)
