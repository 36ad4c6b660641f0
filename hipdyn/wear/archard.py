"""Archard wear accumulated on the head and cup node sets during the dynamics.

Per accepted integrator step of length Δt, every node inside the contact patch
gets ``Δh = k · p(node) · |v_T(node)| · Δt``, with each surface's own factor k
(``head_wear_factor_m2_per_N``, ``cup_wear_factor_m2_per_N`` of the parameter record,
from the surfaces' ``archard`` laws: :mod:`hipdyn.wear.laws`), where

* the pressure ``p`` is one law of :data:`WEAR_PRESSURE` for Hertz contact
  (``[wear] pressure``): the Hertz ellipsoid ``p0 √(1 − ρ²/a²)`` over the chord
  distance ρ from the contact centre ``Q = R_head n`` (the patch is a few
  degrees wide, chord = arc to 1e-3), scaled so that the patch nodes carry
  exactly F_N (volume-consistent at any resolution), or the mean ``F/(πa²)``, or
  the peak ``p0`` over the patch; with the elastic-foundation contact model it
  is the node's overlap times ``K_ef``, scaled the same way;
* ``v_T(node)`` is the tangential velocity of the head surface relative to the
  (fixed) cup at the node: ``v = ė + ω × (R_head u)``, minus its normal part.

Head nodes live in the femur frame, cup nodes in the pelvis frame.  The nodes
in the patch are found through the coarse cells of :mod:`hipdyn.cells`.  The
node sets are :class:`hipdyn.layout.SurfaceNodes`.

On the cup's rim edge (``rim_status = ON_EDGE``) the patch is centred on the
contact point's direction p/|p| on the cup and on Rᵀn on the head (the head
stripe), with the radius ``rim_patch_radius_m`` (the band itself is narrower
than the mesh; the scaling to F_N keeps the volume), the Hertz-shaped weight,
and no foundation overlaps.
"""

from __future__ import annotations

import math

import numba

from hipdyn.cells import cap_candidates
from hipdyn.contact.lookup import depth_lookup, to_femur
from hipdyn.contact.rim import ON_EDGE


class WearPressure:
    """Pressure over the Hertz patch used by the wear kernel (Hertz contact).

    Contract: ``name`` (the ``[wear] pressure`` spelling), ``code`` (the
    kernel's ``pressure_code``), ``shaped`` (the pressure has a shape over the
    patch that is scaled to carry exactly F_N; otherwise it is uniform).
    """

    name = ""
    code = -1
    shaped = False


class HertzEllipsoid(WearPressure):
    """``p0 √(1 − ρ²/a²)``, scaled so the patch nodes carry F_N (the default)."""

    name, code, shaped = "hertz", 0, True


class MeanPressure(WearPressure):
    """The mean Hertz pressure ``F/(πa²)`` on every node inside the patch."""

    name, code = "mean", 1


class PeakPressure(WearPressure):
    """The peak Hertz pressure ``p0 = 3F/(2πa²)`` on every node inside the patch."""

    name, code = "peak", 2


class SolvedPressure(WearPressure):
    """The pressure solved on the worn gap (:mod:`hipdyn.wear.solved`), outside this kernel.

    The runner collects no Archard depth in the dynamics for it (``accumulate_wear``
    off) and computes the wear in Python; ``code`` is the Hertz ellipsoid's so that
    a kernel asked anyway computes something defined.
    """

    name, code, shaped = "solved", HertzEllipsoid.code, True


#: the wear-pressure registry: ``[wear] pressure`` -> law
WEAR_PRESSURE = {cls.name: cls for cls in (HertzEllipsoid, MeanPressure, PeakPressure,
                                           SolvedPressure)}
_HERTZ = HertzEllipsoid.code
_MEAN = MeanPressure.code


@numba.njit(cache=True)
def _weight(cos_un, rh2, inv_a2, norm_e, clear, depth, i, offset):
    """Relative pressure at node i: Hertz √(1 − ρ²/a²) (``depth`` None), else the
    foundation overlap [m] from the node's depth."""
    if depth is None:
        s = 1.0 - 2.0 * rh2 * (1.0 - cos_un) * inv_a2
        return math.sqrt(s) if s > 0.0 else 0.0
    ov = norm_e * cos_un - clear - depth[i] - offset
    return ov if ov > 0.0 else 0.0


@numba.njit(cache=True)
def _surface_step(surface, nx, ny, nz, vx, vy, vz, wx, wy, wz, rh, a, fn, code, k, dt,
                  norm_e, clear, depth, offset):
    """One surface: contact direction n, centre velocity v and ω in its own frame.

    ``depth`` is None for Hertz contact; for the elastic foundation it is this
    surface's current node depth [m] and ``offset`` the other surface's depth at
    the contact centre.
    """
    nodes, dh, areas = surface.directions, surface.depth_increment_m, surface.areas_m2
    candidates = surface.candidates
    overlap = depth is not None  # a compile-time constant: the foundation variant
    # the patch: nodes with a positive overlap, cos(angle(u, n)) > c/|e| (foundation),
    # or within the Hertz radius a
    cos_b = min(clear / norm_e, 1.0) if overlap else 1.0 - 0.5 * (a / rh) ** 2
    sin_b = math.sqrt(max(0.0, 1.0 - cos_b * cos_b))
    inv_a2 = 1.0 / (a * a)
    rh2 = rh * rh
    p0 = 3.0 * fn / (2.0 * math.pi * a * a)
    p_mean = p0 * 2.0 / 3.0
    shaped = overlap or code == _HERTZ
    # the nodes of the cells that can reach the patch, once for both passes
    count = cap_candidates(surface, nx, ny, nz, cos_b, sin_b)
    if shaped:
        # Scale the pressure shape so that the nodes carry exactly F_N: then the worn
        # volume obeys V = k ∫F ds at any mesh resolution (p0 in the continuum).
        total = 0.0
        for j in range(count):
            i = candidates[j]
            cos_un = nodes[i, 0] * nx + nodes[i, 1] * ny + nodes[i, 2] * nz
            total += areas[i] * _weight(cos_un, rh2, inv_a2, norm_e, clear, depth, i, offset)
        if total <= 0.0:
            return
        p0 = fn / total
    for j in range(count):
        i = candidates[j]
        ux, uy, uz = nodes[i, 0], nodes[i, 1], nodes[i, 2]
        cos_un = ux * nx + uy * ny + uz * nz
        if cos_un <= cos_b:
            continue
        if shaped:
            w = _weight(cos_un, rh2, inv_a2, norm_e, clear, depth, i, offset)
            if w <= 0.0:
                continue
            p = p0 * w
        elif 1.0 - 2.0 * rh2 * (1.0 - cos_un) * inv_a2 <= 0.0:
            # chord² = 2 R² (1 − cos) beyond the Hertz radius
            continue
        elif code == _MEAN:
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
def archard_step(y, params, scratch, wear, dt, foundation, depths):
    """Add one step's Archard depth to both surfaces (scratch holds the contact).

    Parameters
    ----------
    y : (6,) state [m, m/s]; params : PARAMS record (1,); scratch : Scratch
    wear : WearSurfaces, whose ``depth_increment_m`` arrays receive the depth [m],
        or None (wear not collected: nothing to do, and nothing compiled)
    dt : step [s]
    foundation : Foundation or None
        With the elastic foundation the pressure follows the node overlaps
        (its node depths, and the depth grids for the other surface's offset).
    depths : DepthGrids
    """
    if wear is None:
        return
    p = params[0]
    estar, rstar, code = p.effective_modulus_Pa, p.effective_radius_m, p.pressure_code
    clear, rh = p.radial_clearance_m, p.head_radius_m
    k_head, k_cup = p.head_wear_factor_m2_per_N, p.cup_wear_factor_m2_per_N
    r, om, nrm = scratch.rotation, scratch.omega_rad_per_s, scratch.normal
    st = scratch.state[0]
    head, cup = wear.head, wear.cup
    cup_grid, head_grid = depths.cup_m, depths.head_m
    a_rim = p.rim_patch_radius_m

    fn = st.normal_force_N
    if fn <= 0.0:
        return
    on_rim = st.rim_status == ON_EDGE
    a = a_rim if on_rim else (3.0 * fn * rstar / (4.0 * estar)) ** (1.0 / 3.0)
    norm_e = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    nx, ny, nz, vx, vy, vz, wx, wy, wz = nrm[0], nrm[1], nrm[2], y[3], y[4], y[5], \
        om[0], om[1], om[2]
    # Head nodes are in the femur frame: express n, ė and ω there once (Rᵀ·).
    hnx, hny, hnz = to_femur(r, nx, ny, nz)
    hvx, hvy, hvz = to_femur(r, vx, vy, vz)
    hwx, hwy, hwz = to_femur(r, wx, wy, wz)
    if on_rim:
        # the cup's patch at the contact point p on the edge, the head's at Rᵀn
        _surface_step(head, hnx, hny, hnz, hvx, hvy, hvz, hwx, hwy, hwz, rh, a, fn, _HERTZ,
                      k_head, dt, norm_e, clear, None, 0.0)
        _surface_step(cup, st.cup_direction_x, st.cup_direction_y, st.cup_direction_z, vx, vy,
                      vz, wx, wy, wz, rh, a, fn, _HERTZ, k_cup, dt, norm_e, clear, None, 0.0)
    elif foundation is None:
        _surface_step(head, hnx, hny, hnz, hvx, hvy, hvz, hwx, hwy, hwz, rh, a, fn, code,
                      k_head, dt, norm_e, clear, None, 0.0)
        _surface_step(cup, nx, ny, nz, vx, vy, vz, wx, wy, wz, rh, a, fn, code, k_cup, dt,
                      norm_e, clear, None, 0.0)
    else:
        head_depth, cup_depth = foundation.head_depth_m, foundation.cup_depth_m
        # the other surface's depth at the contact centre
        off_cup = depth_lookup(head_grid, hnx, hny, hnz)
        off_head = depth_lookup(cup_grid, nx, ny, nz)
        _surface_step(head, hnx, hny, hnz, hvx, hvy, hvz, hwx, hwy, hwz, rh, a, fn, code,
                      k_head, dt, norm_e, clear, head_depth, off_head)
        _surface_step(cup, nx, ny, nz, vx, vy, vz, wx, wy, wz, rh, a, fn, code, k_cup, dt,
                      norm_e, clear, cup_depth, off_cup)
