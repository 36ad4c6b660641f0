"""The compiled lookup of the worn-gap force table (the dynamics RHS reads it).

Kept apart from :mod:`hipdyn.wear.calibrated`, which builds the table on the
solver: the contact kernel imports only this small compiled module.

The law is the gradient of a potential, so that at fixed time it creates no
energy (a force whose size depends on the direction but which points along
``e/|e|`` is not, and it pumps the head's friction-driven vibration).  Per
table row (phase t_j, calibration direction n_j, tangents t₁, t₂), for the
head centre e:

* map coordinates ``a = e·t₁ / e·n_j``, ``b = e·t₂ / e·n_j`` (the gnomonic
  projection of e/|e| on the plane at n_j), clamped to ``[−A, A]``;
* the touching reach ``s(a, b)`` and the approach scale ``log λ(a, b)``, bicubic
  (Catmull–Rom, C¹) on a K × K map over ``[−A, A]²`` whose nodes crowd towards
  n_j (``a = A sinh(κξ)/sinh κ`` at uniform ξ);
* the approach ``δ = |e| − s`` and the force–approach curve of the row's
  calibration direction, stretched by λ: ``f(δ) = f_j(δ/λ)`` (``f_j`` piecewise
  linear in log δ – log F, end segments extended);
* the potential ``U = λ Ψ_j(δ/λ)`` with ``Ψ_j(x) = ∫₀ˣ f_j``, closed form on the
  power-law segments;
* the elastic force on the head ``−∇U = −[f ∇δ + (Ψ_j(x) − x f) ∇λ]``.

Two rows around t are blended linearly in phase (the blend of two potentials,
so the force at fixed t is still a gradient).

Row layout (:func:`row_length`): ``n_j`` (3), ``t₁`` (3), ``t₂`` (3), A, κ, then the
L values log δ_k, the L values log F_k and the L values Ψ_j(δ_k) of the curve,
then the K² values of s [m] and the K² values of log λ (row-major, a first).
"""

from __future__ import annotations

import math

import numba

#: offsets into a table row
NORMAL, TANGENT_1, TANGENT_2, HALF_RANGE, STRETCH, CURVE = 0, 3, 6, 9, 10, 11


def row_length(levels: int, cells: int) -> int:
    """Floats per table row for L = ``levels`` curve points and a K = ``cells`` map."""
    return CURVE + 3 * levels + 2 * cells * cells


@numba.njit(cache=True)
def _catmull(t):
    """Catmull–Rom weights of the four stencil points at t ∈ [0, 1], and their derivatives."""
    t2 = t * t
    t3 = t2 * t
    w0, w1 = 0.5 * (-t3 + 2.0 * t2 - t), 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0)
    w2, w3 = 0.5 * (-3.0 * t3 + 4.0 * t2 + t), 0.5 * (t3 - t2)
    d0, d1 = 0.5 * (-3.0 * t2 + 4.0 * t - 1.0), 0.5 * (9.0 * t2 - 10.0 * t)
    d2, d3 = 0.5 * (-9.0 * t2 + 8.0 * t + 1.0), 0.5 * (3.0 * t2 - 2.0 * t)
    return w0, w1, w2, w3, d0, d1, d2, d3


@numba.njit(cache=True)
def _map_cell(x, half, stretch, cells):
    """Cell index, local coordinate, dξ/dx and whether x lies inside ``[−A, A]``.

    The nodes sit at uniform ``ξ ∈ [−1, 1]`` with ``x = A sinh(κξ)/sinh κ``
    (κ = ``stretch``): dense at the calibration direction, where the worn track's
    walls bend the reach fastest, sparse towards ±A.  Outside ``[−A, A]`` the
    coordinate is clamped (dξ/dx = 0).
    """
    inside = -half <= x <= half
    xc = min(max(x, -half), half)
    q = xc * math.sinh(stretch) / half
    xi = math.asinh(q) / stretch
    dxi = (math.sinh(stretch) / half) / (stretch * math.sqrt(1.0 + q * q)) if inside else 0.0
    u = (xi + 1.0) * 0.5 * (cells - 1)
    i = min(int(u), cells - 2)
    return i, u - i, dxi * 0.5 * (cells - 1)


@numba.njit(cache=True)
def map_value(row, start, cells, half, stretch, a, b):
    """Bicubic value and gradient (∂/∂a, ∂/∂b) of the map at ``row[start:start+K²]``.

    Bicubic in the node coordinates ξ (:func:`_map_cell`).  Outside ``[−A, A]``
    the coordinate is clamped and its derivative is zero (the map's border value
    continues: continuous, never extrapolated).
    """
    i, u, ua = _map_cell(a, half, stretch, cells)
    j, v, vb = _map_cell(b, half, stretch, cells)
    wa0, wa1, wa2, wa3, da0, da1, da2, da3 = _catmull(u)
    wb0, wb1, wb2, wb3, db0, db1, db2, db3 = _catmull(v)
    val = 0.0
    ga = 0.0
    gb = 0.0
    for p in range(4):
        ip = min(max(i - 1 + p, 0), cells - 1)
        wa = (wa0, wa1, wa2, wa3)[p]
        da = (da0, da1, da2, da3)[p]
        col_w = 0.0
        col_d = 0.0
        for q in range(4):
            jq = min(max(j - 1 + q, 0), cells - 1)
            z = row[start + ip * cells + jq]
            col_w += (wb0, wb1, wb2, wb3)[q] * z
            col_d += (db0, db1, db2, db3)[q] * z
        val += wa * col_w
        ga += da * col_w
        gb += wa * col_d
    return val, ga * ua, gb * vb


@numba.njit(cache=True)
def curve(row, levels, x):
    """``f_j(x)`` [N] and ``Ψ_j(x) = ∫₀ˣ f_j`` [J] of a row's force–approach curve, x > 0."""
    ld, lf, psi = CURVE, CURVE + levels, CURVE + 2 * levels
    lx = math.log(x)
    i = 0
    while i < levels - 2 and lx > row[ld + i + 1]:
        i += 1
    x0, x1 = row[ld + i], row[ld + i + 1]
    y0, y1 = row[lf + i], row[lf + i + 1]
    # the builder keeps log δ strictly increasing (calibrated._increasing_log_approach)
    m = (y1 - y0) / (x1 - x0)
    f = math.exp(y0 + m * (lx - x0))
    # on the segment F ∝ δ^m: Ψ(x) = Ψ(x_i) + (x f − x_i F_i) / (m + 1); below the first
    # level the first segment continues to 0, where Ψ(x) = x f / (m + 1)
    if i == 0 and lx < x0:
        return f, x * f / (m + 1.0)
    return f, row[psi + i] + (x * f - math.exp(x0 + y0)) / (m + 1.0)


#: a row's law passes to the base law beyond its map: from the map's border |a| or
#: |b| = A to FADE_RANGE·A (gnomonic; 2A ≈ 35° off the row's direction), where its map has
#: no data and the border's values would only be continued
FADE_RANGE = 2.0


@numba.njit(cache=True)
def map_coverage(x, half):
    """Coverage S(x) of a map axis and dS/dx: 1 inside ``[−A, A]``, a smoothstep to 0 at
    ``|x| = FADE_RANGE·A``."""
    ax = abs(x)
    if ax <= half:
        return 1.0, 0.0
    width = (FADE_RANGE - 1.0) * half
    if ax >= half + width:
        return 0.0, 0.0
    u = (ax - half) / width
    ds = -6.0 * u * (1.0 - u) / width
    return 1.0 - u * u * (3.0 - 2.0 * u), (ds if x > 0.0 else -ds)


@numba.njit(cache=True)
def row_force(row, levels, cells, ex, ey, ez, norm, base_k, base_reach):
    """∇U [N] (the elastic force on the head is its negative), δ [m] and the linearised
    stiffness 1.5 F/δ [N/m] of one table row.

    δ is the approach of what touches: in the fade band the blend of the row's and the
    base law's approaches, each counted where positive (so that δ > 0 wherever the force
    is), the plain blend where neither touches (a separation, negative).

    Inside its map the row's potential is the table's, ``U_j = λ Ψ_j(δ/λ)``.  Beyond it
    (a head far off the calibration cycle's path: the relocation of a re-run with
    microseparation) the map has no data, and the row passes to the base law, Hertz
    ``K δ_b^1.5`` on the locally worn clearance (``δ_b = |e| − base_reach``): ``U = χ U_j
    + (1 − χ) U_b`` with the coverage ``χ = S(a) S(b)`` (:func:`map_coverage`).  Until
    2026-12-25 a row more than 60° off gave no force, and one between its map's border and
    60° the border's values continued: those held the relocated head of microseparation
    re-runs by accident (faded to no force instead, 7 of 8 replayed re-runs of a 5-Mc run
    pushed the head 25 µm into the cup within 5 % of the cycle).  ``base_k = 0``
    fades the row to no force.  ``∇U_b`` is taken along e/|e| (the worn clearance's own
    gradient neglected, as the kernel's sphere law does).
    """
    n0x, n0y, n0z = row[NORMAL], row[NORMAL + 1], row[NORMAL + 2]
    t1x, t1y, t1z = row[TANGENT_1], row[TANGENT_1 + 1], row[TANGENT_1 + 2]
    t2x, t2y, t2z = row[TANGENT_2], row[TANGENT_2 + 1], row[TANGENT_2 + 2]
    half, stretch = row[HALF_RANGE], row[STRETCH]
    dn = ex * n0x + ey * n0y + ez * n0z
    chi, a, b, sa_, sb_, dsa, dsb = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if dn > 0.0:
        a = (ex * t1x + ey * t1y + ez * t1z) / dn
        b = (ex * t2x + ey * t2y + ez * t2z) / dn
        sa_, dsa = map_coverage(a, half)
        sb_, dsb = map_coverage(b, half)
        chi = sa_ * sb_
    # the base law's share: Hertz on the worn clearance along e/|e| (none: the row's own
    # approach, and -|e| where the row has no coverage, as a row without contact)
    db = norm - base_reach if base_k > 0.0 else -norm
    ub, fb, kb = 0.0, 0.0, 0.0
    if db > 0.0 and chi < 1.0:
        fb = base_k * db * math.sqrt(db)
        ub = 0.4 * fb * db
        kb = 1.5 * fb / db
    if chi <= 0.0:
        w = fb / norm
        return w * ex, w * ey, w * ez, db, kb
    smap = CURVE + 3 * levels
    s, sa, sb = map_value(row, smap, cells, half, stretch, a, b)
    d = norm - s
    gx, gy, gz, ut, kt = 0.0, 0.0, 0.0, 0.0, 0.0
    # ∇a = (t₁ − a n_j)/(e·n_j), ∇b likewise
    gax, gay, gaz = (t1x - a * n0x) / dn, (t1y - a * n0y) / dn, (t1z - a * n0z) / dn
    gbx, gby, gbz = (t2x - b * n0x) / dn, (t2y - b * n0y) / dn, (t2z - b * n0z) / dn
    if d > 0.0:
        ll, la, lb = map_value(row, smap + cells * cells, cells, half, stretch, a, b)
        lam = math.exp(ll)
        x = d / lam
        f, psi = curve(row, levels, x)
        # ∇δ = e/|e| − s_a ∇a − s_b ∇b; ∇λ = λ ∇ log λ
        c = (psi - x * f) * lam
        kx = ex / norm - sa * gax - sb * gbx
        ky = ey / norm - sa * gay - sb * gby
        kz = ez / norm - sa * gaz - sb * gbz
        gx = f * kx + c * (la * gax + lb * gbx)
        gy = f * ky + c * (la * gay + lb * gby)
        gz = f * kz + c * (la * gaz + lb * gbz)
        ut = lam * psi
        kt = 1.5 * f / d
    if chi >= 1.0:
        return gx, gy, gz, d, kt
    # U = χ U_j + (1 − χ) U_b: ∇U = χ ∇U_j + (1 − χ) ∇U_b + (U_j − U_b) ∇χ
    w = (1.0 - chi) * fb / norm
    ca, cb = (ut - ub) * dsa * sb_, (ut - ub) * sa_ * dsb
    # the approach of the parts that touch: a row whose reach lies beyond the head while
    # the base law's touches (or the reverse) has a negative blend χ d + (1 − χ) δ_b
    # under a positive force, and the kernel, which gates the contact on δ > 0, dropped
    # kilonewtons there (found by review: 0 N from 20° to 29° off, 2 kN at 30°)
    if base_k <= 0.0:
        approach = d
    elif d > 0.0 or db > 0.0:
        approach = chi * max(d, 0.0) + (1.0 - chi) * max(db, 0.0)
    else:
        approach = chi * d + (1.0 - chi) * db
    return (chi * gx + w * ex + ca * gax + cb * gbx,
            chi * gy + w * ey + ca * gay + cb * gby,
            chi * gz + w * ez + ca * gaz + cb * gbz,
            approach, chi * kt + (1.0 - chi) * kb)


@numba.njit(cache=True)
def table_contact(t, period, ex, ey, ez, phase, rows, levels, cells, base_k, base_reach):
    """Elastic force size F [N], approach δ [m] and its direction at time t (compiled).

    The form the dynamics kernel calls in place of ``δ = |e| − c_eff(n)`` and
    ``K δ^1.5``: the force on the head is ``−F m`` with the unit vector
    ``m = ∇U/|∇U|`` returned (``e/|e|`` when no row touches).  Linear in phase
    between the two rows around t (periodic).  ``base_k`` [N/m^1.5] and ``base_reach``
    [m]: the law beyond the rows' maps (:func:`row_force`; ``base_k = 0``: none); the
    kernel's :func:`hipdyn.contact.kernel.contact` passes Hertz on the worn clearance.
    """
    return table_stiffness(t, period, ex, ey, ez, phase, rows, levels, cells, base_k,
                           base_reach)[:5]


@numba.njit(cache=True)
def table_stiffness(t, period, ex, ey, ez, phase, rows, levels, cells, base_k, base_reach):
    """:func:`table_contact`'s five values and the blend's linearised stiffness [N/m].

    The stiffness is the rows' own ``1.5 F/δ`` blended with their weights: the ratio of
    the blended force to the blended approach is not, where one row touches and the
    other does not (a weight w cancels from ``w F / w δ``, and the hysteresis damping
    took the full row's stiffness for a force w times the row's).
    """
    norm = math.sqrt(ex * ex + ey * ey + ez * ez)
    if norm <= 0.0:
        return 0.0, -1.0, 0.0, 1.0, 0.0, 0.0
    ph = t - period * math.floor(t / period)
    m = phase.shape[0]
    j = 0
    while j < m and phase[j] < ph:
        j += 1
    i = j - 1
    if j == m:
        j = 0
    t0 = phase[i] - (period if i < 0 else 0.0)
    t1 = phase[j] + (period if j <= i and i >= 0 else 0.0)
    w = (ph - t0) / (t1 - t0) if t1 > t0 else 0.0
    w = min(max(w, 0.0), 1.0)
    ax, ay, az, d0, k0 = row_force(rows[i], levels, cells, ex, ey, ez, norm, base_k,
                                   base_reach)
    bx, by, bz, d1, k1 = row_force(rows[j], levels, cells, ex, ey, ez, norm, base_k,
                                   base_reach)
    gx = (1.0 - w) * ax + w * bx
    gy = (1.0 - w) * ay + w * by
    gz = (1.0 - w) * az + w * bz
    size = math.sqrt(gx * gx + gy * gy + gz * gz)
    if size <= 0.0:
        return 0.0, (1.0 - w) * d0 + w * d1, ex / norm, ey / norm, ez / norm, 0.0
    # the approach of the rows that touch (one row may touch before the other)
    delta = (1.0 - w) * max(d0, 0.0) + w * max(d1, 0.0)
    stiff = (1.0 - w) * k0 + w * k1
    return size, delta, gx / size, gy / size, gz / size, stiff


#: the tangential step of :func:`pendulum_curvature` [m]: far below the map's node spacing
#: (tens of µm), far above round-off of the force (1e-13 of it)
PROBE_STEP_M = 1e-8


@numba.njit(cache=True)
def pendulum_curvature(t, period, ex, ey, ez, nx, ny, nz, phase, rows, levels, cells):
    """The head's pendulum stiffness per unit force on the table's worn surfaces [1/m].

    The table's force ``F m`` is the gradient of a potential, so its derivative along
    the tangent plane of m is the stiffness that pulls a displaced head centre back
    along the cup wall.  On the unworn sphere it is ``F/|e|`` (a pendulum of length
    |e|); a worn pocket that conforms to the head is stiffer, by the ratio of |e| to the
    pocket's own pendulum length.  Returns the larger eigenvalue of the symmetrised 2 × 2
    tangential block (two one-sided probes of :data:`PROBE_STEP_M`), divided by F; 0 when
    no row touches or no direction restores.
    """
    f0, _, m0x, m0y, m0z = table_contact(t, period, ex, ey, ez, phase, rows, levels, cells,
                                         0.0, 0.0)
    if f0 <= 0.0:
        return 0.0
    # tangents of m: t1 ⟂ m from the axis least aligned with it, t2 = m × t1
    if abs(nx) < 0.9:
        ax, ay, az = 1.0, 0.0, 0.0
    else:
        ax, ay, az = 0.0, 1.0, 0.0
    d = ax * nx + ay * ny + az * nz
    t1x, t1y, t1z = ax - d * nx, ay - d * ny, az - d * nz
    s = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x, t1y, t1z = t1x / s, t1y / s, t1z / s
    t2x, t2y, t2z = ny * t1z - nz * t1y, nz * t1x - nx * t1z, nx * t1y - ny * t1x
    h = PROBE_STEP_M
    f1, _, m1x, m1y, m1z = table_contact(t, period, ex + h * t1x, ey + h * t1y, ez + h * t1z,
                                         phase, rows, levels, cells, 0.0, 0.0)
    f2, _, m2x, m2y, m2z = table_contact(t, period, ex + h * t2x, ey + h * t2y, ez + h * t2z,
                                         phase, rows, levels, cells, 0.0, 0.0)
    # ∂(F m)/∂e along t_j, projected on t_i: the block k_ij (per h)
    d1x, d1y, d1z = f1 * m1x - f0 * m0x, f1 * m1y - f0 * m0y, f1 * m1z - f0 * m0z
    d2x, d2y, d2z = f2 * m2x - f0 * m0x, f2 * m2y - f0 * m0y, f2 * m2z - f0 * m0z
    k11 = (t1x * d1x + t1y * d1y + t1z * d1z) / h
    k22 = (t2x * d2x + t2y * d2y + t2z * d2z) / h
    k12 = 0.5 * ((t1x * d2x + t1y * d2y + t1z * d2z) + (t2x * d1x + t2y * d1y + t2z * d1z)) / h
    mean, half = 0.5 * (k11 + k22), 0.5 * (k11 - k22)
    top = mean + math.sqrt(half * half + k12 * k12)
    # no restoring direction (the head on a ridge of the table): 0, the sphere's is used
    return top / f0 if top > 0.0 else 0.0
