"""The compiled per-row kernels of the solved wear: the grid pressure mapped to the surface
nodes, and each node's share of the force, work, sliding and friction-work tensor.

Called by :class:`hipdyn.wear.solved.SolvedWear`: the rim rows one by one, the sphere rows
that share a solve in one call of :func:`sphere_rows`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hipdyn.cells import cap_candidates
from hipdyn.wear.laws import severity_at

__all__ = ["add_power_sum", "deposit", "node_pressure", "sphere_rows"]


@numba.njit(cache=True)
def node_pressure(dirs, cand, rot, e, n, t1, t2, p, dx, half, r_map, r_node, is_head,
                   cos_min, idx, val, cosn):
    """Pressure at the candidate nodes ``cand`` that fall on the grid; returns their count.

    Cup nodes sit at ``R_cup u``; head nodes at ``e + R_head R v``; both are mapped to
    the grid through the direction of that point from the cup centre.
    """
    m = 0
    cells = p.shape[0]
    for ci in range(cand.shape[0]):
        i = cand[ci]
        ux = rot[0, 0] * dirs[i, 0] + rot[0, 1] * dirs[i, 1] + rot[0, 2] * dirs[i, 2]
        uy = rot[1, 0] * dirs[i, 0] + rot[1, 1] * dirs[i, 1] + rot[1, 2] * dirs[i, 2]
        uz = rot[2, 0] * dirs[i, 0] + rot[2, 1] * dirs[i, 1] + rot[2, 2] * dirs[i, 2]
        c = ux * n[0] + uy * n[1] + uz * n[2]
        if c < cos_min:
            continue
        if is_head:
            qx, qy, qz = e[0] + r_node * ux, e[1] + r_node * uy, e[2] + r_node * uz
            q = math.sqrt(qx * qx + qy * qy + qz * qz)
            qx, qy, qz = qx / q, qy / q, qz / q
        else:
            qx, qy, qz = ux, uy, uz
        x = r_map * (qx * t1[0] + qy * t1[1] + qz * t1[2])
        y = r_map * (qx * t2[0] + qy * t2[1] + qz * t2[2])
        fi = (x + half) / dx - 0.5
        fj = (y + half) / dx - 0.5
        if fi < 0.0 or fj < 0.0 or fi > cells - 1 or fj > cells - 1:
            continue
        i0 = min(int(fi), cells - 2)
        j0 = min(int(fj), cells - 2)
        a = fi - i0
        b = fj - j0
        pv = ((1 - a) * ((1 - b) * p[i0, j0] + b * p[i0, j0 + 1])
              + a * ((1 - b) * p[i0 + 1, j0] + b * p[i0 + 1, j0 + 1]))
        if pv <= 0.0:
            continue
        idx[m] = i
        val[m] = pv
        cosn[m] = c
        m += 1
    return m


@numba.njit(cache=True)
def carried_load(areas, idx, val, cosn, m):
    """``Σ A p cos θ`` [N] over the nodes ``idx[:m]``: the load their pressures carry along
    n (the node quadrature that :func:`deposit` and :func:`add_power_sum` scale to the force)."""
    total = 0.0
    for j in range(m):
        total += areas[idx[j]] * val[j] * cosn[j]
    return total


@numba.njit(cache=True)
def deposit(dirs, rot, areas, idx, val, cosn, m, force, ve, om, r_head, dt, work, slide,
             tensor, p_on, p_full, severe, modulus):
    """Scale the node pressures to carry ``force`` along n, then add per node ``p |v_T| dt``
    (work), ``|v_T| dt`` (slide) and the friction-work tensor ``p v vᵀ/|v| dt`` in the
    node's own frame (xx, yy, zz, xy, xz, yz; head nodes: femur frame, ``Rᵀ v``).

    Every argument is positional and required: a call that leaves defaults to numba takes
    its slow dispatch path (0.27 ms a call instead of 3.5 µs; the rim rows of a 2-Mc
    microseparation run lost 6.6 s to it).  ``severe`` None (with ``p_on`` = inf): no
    severe work.

    With ``severe`` given, also ``s(p) p |v_T| dt`` of the nodes above ``p_on`` (the
    mild/severe laws' severe work, s from :func:`hipdyn.wear.laws.severity_at` of the band
    ``(p_on, p_full, modulus)``: modulus 0 a linear rise to 1 at ``p_full`` (a step when
    equal), modulus > 0 the Weibull share of scale ``p_full``).

    The scaling corrects the node quadrature of the force (Σ A p cos θ of point samples
    misses 4–5 % of a Hertz patch at mesh level 6), so that the worn volume keeps
    Archard's; the pressure itself — the threshold s(p) reads and the peak returned —
    is the field's value at the node, unscaled (scaled, the unworn peak read 123.7 MPa
    against the solver's 117.3 and Hertz's 116.8)."""
    total = carried_load(areas, idx, val, cosn, m)
    if total <= 0.0:
        return 0.0
    scale = force / total
    pmax = 0.0
    for j in range(m):
        i = idx[j]
        ux = rot[0, 0] * dirs[i, 0] + rot[0, 1] * dirs[i, 1] + rot[0, 2] * dirs[i, 2]
        uy = rot[1, 0] * dirs[i, 0] + rot[1, 1] * dirs[i, 1] + rot[1, 2] * dirs[i, 2]
        uz = rot[2, 0] * dirs[i, 0] + rot[2, 1] * dirs[i, 1] + rot[2, 2] * dirs[i, 2]
        sx = ve[0] + r_head * (om[1] * uz - om[2] * uy)
        sy = ve[1] + r_head * (om[2] * ux - om[0] * uz)
        sz = ve[2] + r_head * (om[0] * uy - om[1] * ux)
        vn = sx * ux + sy * uy + sz * uz
        tx, ty, tz = sx - vn * ux, sy - vn * uy, sz - vn * uz
        v2 = tx * tx + ty * ty + tz * tz
        v = math.sqrt(v2) if v2 > 0.0 else 0.0
        pt = val[j]
        pv = pt * scale
        work[i] += pv * v * dt
        slide[i] += v * dt
        if severe is not None and pt > p_on:
            severe[i] += severity_at(pt, p_on, p_full, modulus) * pv * v * dt
        if v > 0.0:
            # the tangential slip in the node's frame (Rᵀ t; R = I for cup nodes)
            lx = rot[0, 0] * tx + rot[1, 0] * ty + rot[2, 0] * tz
            ly = rot[0, 1] * tx + rot[1, 1] * ty + rot[2, 1] * tz
            lz = rot[0, 2] * tx + rot[1, 2] * ty + rot[2, 2] * tz
            w = pv * dt / v
            tensor[i, 0] += w * lx * lx
            tensor[i, 1] += w * ly * ly
            tensor[i, 2] += w * lz * lz
            tensor[i, 3] += w * lx * ly
            tensor[i, 4] += w * lx * lz
            tensor[i, 5] += w * ly * lz
        if pt > pmax:
            pmax = pt
    return pmax


@numba.njit(cache=True)
def add_power_sum(acc, areas, idx, unit, cosn, m, load_power, exponent):
    """Add ``(p_unit/L)^n Σ_rows F^n Δt`` at the nodes ``idx[:m]``: the creep sum of rows
    that share one pressure map.

    ``unit``: the nodes' pressures per newton of a solved field, ``L`` =
    :func:`carried_load` of them, ``load_power`` = ``Σ F^n Δt`` over the rows.  Each
    row's node pressure is ``p = F p_unit / L`` (scaled to carry F along n, as
    :func:`deposit` scales it), so its ``p^n Δt = (p_unit/L)^n F^n Δt``: the rows'
    sum takes one power per node, not one per node and row.  On a polyethylene
    liner's patch (8 200 cup nodes a solve) the per-row sums took 2.3 s of the 21 s
    of CPU of a 1-Mc mop-uhmwpe run.
    """
    total = carried_load(areas, idx, unit, cosn, m)
    if total <= 0.0 or load_power <= 0.0:
        return
    for j in range(m):
        acc[idx[j]] += (unit[j] / total) ** exponent * load_power


@numba.njit(cache=True, nogil=True)
def sphere_rows(rows, force, rotation, velocity, omega, dt, normal, t1, t2, p_unit, dx, half,
                e, cos_min, r_cup, r_head, reuse_cup_map, cup, cup_acc, cup_band, head,
                head_acc, head_band, cup_map, cup_count, work, peak, creep, creep_n,
                cos_turn):
    """:func:`node_pressure` and :func:`deposit` of both surfaces for the sphere rows ``rows``
    that share one solved field ``p_unit`` (pressure per newton) on one grid.

    The per-row part of :meth:`hipdyn.wear.solved.SolvedWear.cycle`, compiled as a whole
    (without a Python round trip per row: that loop cost about as much as the kernels).

    Consecutive rows are taken together while the femur has turned by less than the
    angle whose cosine is ``cos_turn`` since the first of them (``cos_turn`` > 1: every
    row alone, the reference): their nodes read the field once, at the middle row's
    placement and velocities, with the rows' summed Δt and their mean force
    ``Σ F Δt / Σ Δt`` (so the load integral of every group is the rows' own).  The field
    is the same for all of them (frozen between solves); what a group leaves out is
    the head's node positions and the sliding speeds of the rows between, which move
    by less than the turn times the head radius (half a node spacing in the solved
    schedule); a mild/severe law's severe share reads the group's mean pressure.  Each
    row's peak node pressure is its own (the cup's map is the same,
    scaled by the row's force); the liner's creep sum Σ p^n Δt is each row's own too,
    summed over the rows of a map as ``(p_unit/L)^n Σ F^n Δt`` (:func:`add_power_sum`).

    ``cup``, ``head``: :class:`hipdyn.layout.SurfaceNodes`; ``*_acc``: (work, slide,
    tensor, severe work) of each surface; ``*_band``: its severity band (p_on, p_full,
    modulus); ``cup_map``: (indices, unit pressures, cosines) of the cup's node map of
    this field, made on the first row when ``cup_count`` < 0 (every row when
    ``reuse_cup_map`` is False); ``work``: (indices, values, cosines) buffers;
    ``peak``: per-row peak node pressure (out); ``creep``: the cup's Σ p^n Δt (size 0:
    the liner does not creep).  Returns the cup map's node count.
    """
    eye = np.eye(3)
    sin_min = math.sqrt(1.0 - cos_min * cos_min)
    cup_idx, cup_unit, cup_cos = cup_map
    idx, val, cosn = work
    p = np.empty_like(p_unit)            # the row's field, p_unit × F
    cup_val = np.empty(cup_unit.shape[0])
    dh_cup, sl_cup, tn_cup, sv_cup = cup_acc
    dh_head, sl_head, tn_head, sv_head = head_acc
    n_rows = rows.shape[0]
    creep_load = 0.0                     # Σ F^n Δt of the rows on the current cup map
    k = 0
    while k < n_rows:
        # the group: consecutive rows while the femur has turned less than the bound
        first = rows[k]
        end = k + 1
        while end < n_rows and rows[end] == rows[end - 1] + 1:
            r0, r1 = rotation[first], rotation[rows[end]]
            trace = 0.0
            for a in range(3):
                for b in range(3):
                    trace += r0[a, b] * r1[a, b]
            if 0.5 * (trace - 1.0) < cos_turn:
                break
            end += 1
        j = rows[k + (end - 1 - k) // 2]
        if end - k == 1:
            f = force[j]
            step = dt[j]
        else:
            step = 0.0
            load = 0.0
            for q in range(k, end):
                step += dt[rows[q]]
                load += force[rows[q]] * dt[rows[q]]
            f = load / step if step > 0.0 else force[j]
        rot = rotation[j]
        ve = velocity[j]
        om = omega[j]
        for a in range(p.shape[0]):
            for b in range(p.shape[1]):
                p[a, b] = p_unit[a, b] * f
        # the cup's nodes do not move: until the next solve every row maps the same field
        # onto the same nodes, so the map is made once per solve and scaled by the force
        if cup_count < 0 or not reuse_cup_map:
            if creep_load != 0.0:       # the rows of the map before: their creep sum
                add_power_sum(creep, cup.areas_m2, cup_idx, cup_unit, cup_cos, cup_count,
                              creep_load, creep_n)
                creep_load = 0.0
            cnt = cap_candidates(cup, normal[0], normal[1], normal[2], cos_min, sin_min)
            cup_count = node_pressure(cup.directions, cup.candidates[:cnt], eye, e, normal,
                                      t1, t2, p_unit, dx, half, r_cup, r_head, False,
                                      cos_min, cup_idx, cup_unit, cup_cos)
        for q in range(cup_count):
            cup_val[q] = cup_unit[q] * f
        pm = deposit(cup.directions, eye, cup.areas_m2, cup_idx, cup_val, cup_cos,
                     cup_count, f, ve, om, r_head, step, dh_cup, sl_cup, tn_cup,
                     cup_band[0], cup_band[1], sv_cup, cup_band[2])
        for q in range(k, end):
            jq = rows[q]
            fq = force[jq]
            peak[jq] = pm if end - k == 1 else pm * (fq / f if f > 0.0 else 0.0)
            if creep.shape[0] > 0:
                creep_load += fq ** creep_n * dt[jq]
        # the head's cap axis in the femur frame, Rᵀ n
        nx = rot[0, 0] * normal[0] + rot[1, 0] * normal[1] + rot[2, 0] * normal[2]
        ny = rot[0, 1] * normal[0] + rot[1, 1] * normal[1] + rot[2, 1] * normal[2]
        nz = rot[0, 2] * normal[0] + rot[1, 2] * normal[1] + rot[2, 2] * normal[2]
        cnt = cap_candidates(head, nx, ny, nz, cos_min, sin_min)
        cnt = node_pressure(head.directions, head.candidates[:cnt], rot, e, normal, t1, t2,
                            p, dx, half, r_cup, r_head, True, cos_min, idx, val, cosn)
        deposit(head.directions, rot, head.areas_m2, idx, val, cosn, cnt, f, ve, om, r_head,
                step, dh_head, sl_head, tn_head, head_band[0], head_band[1], sv_head,
                head_band[2])
        k = end
    if creep_load != 0.0:               # (a NaN force reaches the creep sum, as it did row by row)
        add_power_sum(creep, cup.areas_m2, cup_idx, cup_unit, cup_cos, cup_count, creep_load,
                      creep_n)
    return cup_count
