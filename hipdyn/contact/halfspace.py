"""Pressure on a gap: elastic half-space (hard-on-hard) and elastic foundation (polyethylene).

Both laws take the same input, a rigid gap ``g`` [m] on a grid of cells (square
around a conformal contact, rectangular along the thin band of a rim contact)
around the contact (built by :mod:`hipdyn.contact.gap`), and a normal force,
and return the pressure field that carries exactly that force.

Half-space (:class:`HalfSpaceSolver`)
    The two bodies are replaced by one elastic half-space of composite modulus
    ``E*`` (``1/E* = (1−ν₁²)/E₁ + (1−ν₂²)/E₂``) against a rigid indenter of
    shape ``g``.  A uniform pressure on a rectangular cell displaces the surface
    by Love's closed form (the Boussinesq point load integrated over the cell);
    the displacement of the whole field ``w = K * p`` is a discrete convolution,
    evaluated by FFT on a grid padded to twice its size with the kernel laid out
    on the signed offsets (DC-FFT: no periodic images).  The complementarity
    problem ``p ≥ 0``, ``g + w − δ ≥ 0``, ``p (g + w − δ) = 0``, ``Σ p A = F`` is
    solved by Polonsky & Keer's constrained conjugate gradient, which handles the
    load condition and the contact set inside the iteration; δ, the rigid
    approach, comes out as the mean of ``g + w`` over the contact.  A previous
    pressure field is a warm start.

Elastic foundation (:class:`FoundationSolver`)
    Every cell carries ``p = K_ef · max(δ − g, 0)``, independent of its
    neighbours; δ follows from ``Σ p A = F`` (a piecewise-linear root).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numba
import numpy as np

#: relative change of the pressure field, Σ|Δp| / Σp, at which the iteration stops
PRESSURE_TOLERANCE = 1e-6
MAX_ITERATIONS = 400


@dataclass
class ContactSolution:
    """A pressure field and what goes with it.

    Attributes
    ----------
    pressure_Pa : (n, m) cell pressures.
    approach_m : float
        Rigid approach δ: the deformed gap is ``g + w − δ``.
    iterations : int
    contact_area_m2 : float
    """

    pressure_Pa: np.ndarray
    approach_m: float
    iterations: int
    contact_area_m2: float


def love_kernel(n: int, dx: float, dy: float | None = None, m: int | None = None
                ) -> np.ndarray:
    """Influence coefficients ``∫∫_cell dA / r`` [m] for signed offsets, DC-FFT layout.

    Returns the (2n, 2m) array whose entry [i, j] belongs to the offset
    ``(i dx, j dy)`` for ``i < n``, ``j < m`` and ``((i − 2n) dx, (j − 2m) dy)``
    beyond: the displacement at a cell centre from unit pressure on a rectangular
    cell of sides ``dx`` (along the first index) by ``dy`` (along the second) at
    that offset is ``kernel / (π E*)``.  Love's closed form: with
    ``F(x, y) = x ln(y + r) + y ln(x + r)``, the integral over [x1, x2]×[y1, y2]
    is ``F(x2,y2) − F(x1,y2) − F(x2,y1) + F(x1,y1)``; the corners sit at half-cell
    offsets, so no logarithm ever meets zero.  ``dy`` and ``m`` default to the
    square grid (``dx``, ``n``).
    """
    dy = dx if dy is None else float(dy)
    m = n if m is None else int(m)
    kx = np.arange(2 * n)
    kx = np.where(kx < n, kx, kx - 2 * n).astype(float) * dx
    ky = np.arange(2 * m)
    ky = np.where(ky < m, ky, ky - 2 * m).astype(float) * dy
    x = kx[:, None]
    y = ky[None, :]
    hx, hy = 0.5 * dx, 0.5 * dy

    def corner(a, b):
        r = np.sqrt(a * a + b * b)
        return a * np.log(b + r) + b * np.log(a + r)

    return (corner(x + hx, y + hy) - corner(x - hx, y + hy) - corner(x + hx, y - hy)
            + corner(x - hx, y - hy))


#: at most this many kernel transforms are kept (one per grid the runs have used)
KERNEL_CACHE_SIZE = 64
_KERNELS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_KERNELS_LOCK = threading.Lock()

#: a step whose contact-set changes touch at most ``count × n × m`` ≤ this many
#: kernel entries updates the displacement directly instead of by FFT: on the 48 × 48
#: grid one FFT convolution costs ~130 µs and the compiled direct sum ~1 ns per entry
DIRECT_UPDATE_ENTRIES = 100_000


def kernel_transforms(n: int, dx_m: float, estar_Pa: float, dy_m: float, m: int
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The influence kernel ``love_kernel / (π E*)`` [m/Pa] of a grid and its rfft2, cached.

    Keyed by everything the kernel depends on (cells, cell sides, E*), so an
    entry can never be stale; the arrays are read-only.  A solver re-made for
    a grid already used (the contact grid of every update, the rim band's
    sizes) skips the kernel's logarithms and its FFT.
    """
    key = (int(n), int(m), float(dx_m), float(dy_m), float(estar_Pa))
    hit = _KERNELS.get(key)
    if hit is None:
        kernel = love_kernel(n, dx_m, dy_m, m) / (math.pi * estar_Pa)
        kf = np.fft.rfft2(kernel)
        kernel.flags.writeable = False
        kf.flags.writeable = False
        # the table's and the cycle's solver threads share the cache: two evicting at once
        # would pop the same oldest key twice
        with _KERNELS_LOCK:
            while len(_KERNELS) >= KERNEL_CACHE_SIZE:
                _KERNELS.pop(next(iter(_KERNELS)))
            hit = _KERNELS.setdefault(key, (kernel, kf))
    return hit


class HalfSpaceSolver:
    """Force-controlled elastic half-space contact on a grid of rectangular cells.

    Parameters
    ----------
    n : int
        Cells along the first index (x).
    dx_m : float
        Cell side along x [m].
    estar_Pa : float
        Composite modulus E*.
    dy_m : float, optional
        Cell side along y [m] (default ``dx_m``: square cells).
    m : int, optional
        Cells along the second index (y) (default ``n``).

    Gaps and pressures are (n, m) arrays; a cell carries ``p dx dy``.
    """

    def __init__(self, n: int, dx_m: float, estar_Pa: float, dy_m: float | None = None,
                 m: int | None = None, entry_fraction: float = 0.0):
        self.n, self.dx, self.estar = int(n), float(dx_m), float(estar_Pa)
        #: the conjugate direction survives a step that at most this fraction of the loaded
        #: cells entered (0: Polonsky & Keer's reset at any entry; see _step)
        self.entry_fraction = float(entry_fraction)
        if not 0.0 <= self.entry_fraction <= 1.0:
            # a negative fraction would restart at every step (steepest descent), NaN never
            raise ValueError(f"entry_fraction = {entry_fraction}: must lie in [0, 1]")
        self.dy = self.dx if dy_m is None else float(dy_m)
        self.m = self.n if m is None else int(m)
        self.cell_area = self.dx * self.dy
        self._kernel, self._kf = kernel_transforms(self.n, self.dx, self.estar, self.dy,
                                                   self.m)
        #: FFT convolutions, direct displacement updates and grown boxes of the solves so far
        self.convolutions = 0
        self.direct_updates = 0
        self.box_misses = 0
        self._last = None        # (approach, force) of the last solve: the next box's guess

    def displacement(self, p: np.ndarray) -> np.ndarray:
        """Surface displacement [m] of the composite half-space under cell pressures p [Pa]."""
        self.convolutions += 1
        return _convolve(p, self._kf)

    def solve(self, gap_m: np.ndarray, force_N: float, warm: np.ndarray | None = None,
              tol: float = PRESSURE_TOLERANCE, max_iter: int = MAX_ITERATIONS,
              direct: bool = True, box: bool = True, approach_guess_m: float | None = None
              ) -> ContactSolution:
        """Pressure carrying ``force_N`` on the rigid gap ``gap_m`` (n, m) [m].

        ``warm``: a previous pressure field (any scale) to start from; otherwise
        :func:`cold_start`'s field of ``approach_guess_m`` when given, else a uniform
        pressure on the cells within the smallest 10 % of the gap.
        Polonsky & Keer (Wear 231:206, 1999), with the load enforced by
        rescaling after every step.

        Two shortcuts give the same solution (``direct`` and ``box`` False: the
        reference the tests compare with):

        * the displacement of the new pressure is not convolved afresh at every
          step: the step is ``p' = s (p − τ t + c)`` with ``K t`` already at hand
          and ``c`` the few cells that left or entered the contact, so
          ``K p' = s (K p − τ K t + K c)`` with ``K c`` summed directly (when ``c``
          is small, see :data:`DIRECT_UPDATE_ENTRIES`): one FFT convolution per
          iteration instead of two, the same iterates to round-off;
        * the iteration runs on a box of the grid around the contact, not the whole
          grid.  In contact ``g = δ − w`` with ``w > 0``: the loaded cells lie where
          ``g < δ``, and well inside that.  The box holds the cells with
          ``g ≤ BOX_APPROACH_FRACTION × δ``, δ guessed from the last solve's
          approach scaled as Hertz's, ``δ ∝ F^(2/3)`` (a cold solve, without ``warm``,
          from ``approach_guess_m`` if given, else on the whole grid).  Its solution is the whole
          grid's when the deformed gap ``g + w − δ`` is ≥ 0 on every cell outside
          (one full-grid convolution checks it); where it is not, the box grows to
          take those cells in and the iteration goes on from where it is.  On the
          worn founding case the box is about half the grid (the contact a quarter):
          −18 % CPU on a cycle's solves, −15 % on a table's.

        ``approach_guess_m``: the box and the starting field of a cold solve (without
        ``warm``), from an approach the caller expects (the table's λ solves: the
        calibration direction's own at the same force; :func:`cold_start`); it depends
        on the arguments only, so a resumed run repeats an uninterrupted one.  None: a
        cold solve runs on the whole grid from a uniform pressure.
        """
        g0 = np.asarray(gap_m, dtype=float)
        area = self.cell_area
        if force_N <= 0.0:
            return ContactSolution(np.zeros_like(g0), float(g0.min()), 0, 0.0)
        if warm is not None and warm.shape == g0.shape and warm.sum() > 0:
            p = np.maximum(warm, 0.0)
        else:
            p = None
        guess = None
        # a cold solve's expected approach, when finite and positive
        expected = (approach_guess_m if p is None and approach_guess_m is not None
                    and 0.0 < approach_guess_m < math.inf else None)
        # only a warm solve reads the last solve's approach: a cold one depends on its
        # arguments alone (a resumed run repeats the uninterrupted one exactly)
        if box and p is not None and self._last is not None:
            guess = (self._last[0] * (force_N / self._last[1]) ** (2.0 / 3.0)
                     * BOX_APPROACH_FRACTION)
        elif box and expected is not None:
            guess = expected * BOX_APPROACH_FRACTION
        lo = (0, 0, self.n, self.m) if guess is None else _box(g0 <= guess, None, self.n, self.m)
        if expected is not None:
            p = cold_start(g0, expected)
        it = 0
        while True:
            i0, j0, i1, j1 = lo
            sub_p = None if p is None else np.ascontiguousarray(p[i0:i1, j0:j1])
            if sub_p is not None and not sub_p.any():
                sub_p = None
            sol = self._iterate(np.ascontiguousarray(g0[i0:i1, j0:j1]), force_N, sub_p, tol,
                                max_iter - it, direct)
            it += sol.iterations
            p = np.zeros_like(g0)
            p[i0:i1, j0:j1] = sol.pressure_Pa
            if lo == (0, 0, self.n, self.m) or it >= max_iter:
                break
            # the deformed gap outside the box, on the whole grid: where it is negative
            # the contact reaches beyond the box
            reach = g0 + self.displacement(p) < sol.approach_m
            reach[i0:i1, j0:j1] = False
            if not reach.any():
                break
            self.box_misses += 1
            lo = _box(reach, lo, self.n, self.m)
        self._last = (sol.approach_m, force_N)
        return ContactSolution(p, sol.approach_m, it, float(np.count_nonzero(p) * area))

    def _iterate(self, g0: np.ndarray, force_N: float, p: np.ndarray | None, tol: float,
                 max_iter: int, direct: bool) -> ContactSolution:
        """Polonsky & Keer on the grid of ``g0`` (the whole grid or a box of it)."""
        area = self.cell_area
        n, m = g0.shape
        kernel, kf = kernel_transforms(n, self.dx, self.estar, self.dy, m)
        if p is None:
            p = (g0 <= g0.min() + 0.1 * (np.ptp(g0) + 1e-30)).astype(float)
        p *= force_N / (area * p.sum())
        limit = DIRECT_UPDATE_ENTRIES // p.size if direct else -1
        counts = np.zeros(2, dtype=np.int64)
        approach, it = _pk_iterate(g0, p, force_N / area, tol, max_iter, limit, kernel, kf,
                                   counts, self.entry_fraction)
        self.convolutions += int(counts[0])
        self.direct_updates += int(counts[1])
        return ContactSolution(p, approach, it, 0.0)


#: the cycle's sphere solves (hipdyn.wear.solved) keep the conjugate direction through a
#: step in which at most this fraction of the loaded cells entered the contact (a solver's
#: ``entry_fraction``; 0, its default: Polonsky & Keer's reset whenever one enters).  On a
#: conforming pocket warm-started from the last solve row the contact's border moves by a
#: few cells a step: the 20-Mc founding cycle's solves took 22.5 iterations with the reset
#: and 13.9 with 5 %, 0.02 and 0.1 within 1 % of that, the fields as close to converged.
#: The rim band's warm solves iterate more with it (1379 against 1003 over 60 states)
CONJUGACY_ENTRY_FRACTION = 0.05
#: with the conjugacy kept through small entries, the direction restarts where the new
#: residual g is not nearly orthogonal to the last, |g·g_prev| ≥ this × |g|² (Powell's test)
POWELL_RESTART = 0.2


#: a cold solve with an expected approach δ starts from Hertz's field of that approach,
#: ``p ∝ √(δ/2 − g)`` where ``g < δ/2`` (:func:`cold_start`)
COLD_START_EDGE_FRACTION = 0.5


def cold_start(gap_m: np.ndarray, approach_m: float) -> np.ndarray | None:
    """The starting field of a cold solve whose approach is expected near ``approach_m``.

    Hertz's pressure of that approach on the rigid gap g: ``√(δ/2 − g)`` where
    ``g < δ/2`` (for a sphere in a cup, ``g = r²/2R`` and ``δ = a²/R``, so the
    contact's edge ``r = a`` lies at ``g = δ/2`` and the profile is
    ``p₀ √(1 − r²/a²)``), any scale (the solve rescales it to the load).  Off the
    sphere's shape (a worn pocket, another direction than the one δ was measured
    along) it is still a field of about the right extent and shape, where the
    uniform start on the smallest 10 % of the gap is not: a table on the founding cup
    worn over the default run's 17 updates took 7 375 FFT convolutions instead of
    8 501 (its curve's warm solves included; benchmarks/bench_solved_pressure.py),
    the default run 52 878 instead of 56 856, its figures within 1e-4.  The gap's
    minimum is taken to be 0 (the caller's touching position).  None when no cell
    lies below δ/2.
    """
    start = np.sqrt(np.maximum(COLD_START_EDGE_FRACTION * approach_m - gap_m, 0.0))
    return start if start.any() else None


@numba.njit(cache=True, nogil=True)
def _pk_iterate(g0, p, load, tol, max_iter, limit, kernel, kf, counts, entry_fraction):
    """The iteration of :meth:`HalfSpaceSolver._iterate`, compiled: ``p`` in place.

    ``load`` = F/A; ``limit``: the largest count of changed cells whose displacement is
    summed directly (−1: never).  ``counts`` gains [FFT convolutions, direct updates].
    Returns (approach δ, iterations).  Compiled as a whole (the FFTs through rocket-fft's
    numba bindings of DUCC0, pocketfft's successor: a convolution differs from numpy's by
    ~2e-16 of its largest value) because at these grid sizes the
    Python calls around each FFT cost as much as the transform: the 48 × 48 convolution
    takes 55 µs here against 111 µs through numpy's wrappers.
    """
    t = np.zeros_like(p)
    gap = np.zeros_like(p)
    old = np.empty_like(p)
    cells = np.empty((p.size, 2), dtype=np.int64)
    corr = np.empty(p.size)
    state = np.array([1.0, 0.0])        # |g|² of the previous step, conjugacy switch
    approach = 0.0
    it = 0
    w = _convolve(p, kf)
    counts[0] += 1
    relaxed = entry_fraction > 0.0
    prev = np.zeros_like(p) if relaxed else np.zeros((1, 1))
    while it < max_iter:
        it += 1
        approach = _residual(g0, w, p, gap, t, state, prev, relaxed)
        r = _convolve(t, kf)
        counts[0] += 1
        change, tau, scale, count = _step(p, t, r, gap, state, load, old, cells, corr,
                                          kernel[0, 0], entry_fraction)
        # converged when the field has stopped changing *and* the deformed gap is
        # level over the contact: from a warm start the first step can be small
        # while the field is still the last row's (a peak 4 % high, seen at 3 kN)
        if change < tol and (change < 0.1 * tol or math.sqrt(
                state[0] / max(np.count_nonzero(old), 1)) < tol * abs(approach)):
            break
        if 0 <= count <= limit:
            _update_displacement(w, r, tau, scale, kernel, cells, corr, count)
            counts[1] += 1
        else:
            w = _convolve(p, kf)
            counts[0] += 1
    return approach, it


@numba.njit(cache=True, nogil=True)
def _convolve(p, kf):
    """``K * p`` on the (n, m) grid of p, ``kf`` the rfft2 of K in DC-FFT layout (2n, 2m).

    As 1-D transforms that let the FFT pad p with zeros itself (half the rows of
    the forward transform are zero and half the rows of the inverse are not needed).
    Compiled: numpy's FFT inside numba comes from rocket-fft (a dependency for this).
    """
    n, m = p.shape
    a = np.fft.rfft(p, n=2 * m, axis=1)
    b = np.fft.fft(a, n=2 * n, axis=0)
    b *= kf
    c = np.fft.ifft(b, axis=0)[:n]
    return np.ascontiguousarray(np.fft.irfft(c, n=2 * m, axis=1)[:, :m])


#: the box holds the cells whose gap is below this fraction of the guessed approach
#: (HalfSpaceSolver.solve; Hertz's contact edge sits at 0.5).  0.7 on the worn founding
#: cycle: 9 of 125 boxes grew once; 0.5: 45 grew, more iterations; 0.9: larger boxes
BOX_APPROACH_FRACTION = 0.7
#: box sides are rounded up to a multiple of this many cells (fewer kernel sizes to cache)
BOX_STEP = 4


def _box(mask: np.ndarray, old, n: int, m: int) -> tuple[int, int, int, int]:
    """Index box ``(i0, j0, i1, j1)`` holding the cells of ``mask`` (and the box ``old``),
    one cell of margin, sides rounded up to :data:`BOX_STEP` within the (n, m) grid."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        return (0, 0, n, m)
    i0, i1, j0, j1 = rows[0] - 1, rows[-1] + 2, cols[0] - 1, cols[-1] + 2
    if old is not None:
        i0, j0, i1, j1 = min(i0, old[0]), min(j0, old[1]), max(i1, old[2]), max(j1, old[3])
    out = []
    for a, b, size in ((i0, i1, n), (j0, j1, m)):
        a, b = max(int(a), 0), min(int(b), size)
        want = min(-(-(b - a) // BOX_STEP) * BOX_STEP, size)
        a = max(min(a, size - want), 0)
        out.append((a, a + want))
    return (out[0][0], out[1][0], out[0][1], out[1][1])


@numba.njit(cache=True)
def _residual(g0, w, p, gap, t, state, prev, relaxed):
    """Deformed gap minus its mean over the contact (into ``gap``); new conjugate direction t.

    Returns the mean, the rigid approach δ.  ``state`` = [|g|² before, δ-switch].
    ``relaxed`` (the conjugacy kept through small entries, :func:`_step`): ``prev`` keeps
    the last residual, and the direction restarts (β = 0) where the new residual is not
    nearly orthogonal to it, ``|g·g_prev| ≥`` :data:`POWELL_RESTART` ``|g|²`` (Powell's
    restart test): without it a warm solve of a 20-Mc pocket, its box grown once, stalled
    for 400 iterations with β ≈ 1 at a constant step.
    """
    n0, n1 = p.shape
    if relaxed:
        prev[:, :] = gap
    total = 0.0
    count = 0
    for i in range(n0):
        for j in range(n1):
            gap[i, j] = g0[i, j] + w[i, j]
            if p[i, j] > 0.0:
                total += gap[i, j]
                count += 1
    mean = total / max(count, 1)
    g_norm = 0.0
    dot = 0.0
    for i in range(n0):
        for j in range(n1):
            gap[i, j] -= mean
            if p[i, j] > 0.0:
                g_norm += gap[i, j] * gap[i, j]
                if relaxed:
                    dot += gap[i, j] * prev[i, j]
    beta = state[1] * g_norm / state[0] if state[0] > 0.0 else 0.0
    if relaxed and abs(dot) >= POWELL_RESTART * g_norm:
        beta = 0.0
    for i in range(n0):
        for j in range(n1):
            t[i, j] = gap[i, j] + beta * t[i, j] if p[i, j] > 0.0 else 0.0
    state[0] = g_norm
    return mean


@numba.njit(cache=True)
def _step(p, t, r, gap, state, load, old, cells, corr, self_m_per_Pa, entry_fraction):
    """One constrained step along t (``r = K t``); returns (Σ|Δp|/Σp, τ, scale, count).

    Cells leaving p ≥ 0 are set to zero; cells outside the contact that overlap
    enter it (and reset the conjugacy when more than ``entry_fraction`` of the loaded
    cells entered, or the step was no descent, τ ≤ 0); the total is rescaled to
    ``load`` = F/A.
    An overlapping cell enters with ``−τ g``; where the contact's deformed gap is
    level (one loaded cell: t = 0, so τ = 0) it enters with the pressure that
    would close its overlap on its own, ``−g / K₀₀`` (``self_m_per_Pa`` = K₀₀, the
    cell's displacement per pascal at its centre).  Without it a warm start holding
    one cell of the contact never grew: that cell carried the whole load (2.1 kN on
    0.16 mm², an approach of 31 µm, seen on a worn founding cup).
    ``old`` is a work array.  The new field is ``scale (p − τ t + c)``: the
    ``count`` cells of ``c`` (the clipped and the entering ones) go to ``cells``
    (index pairs) and ``corr`` (their c).
    """
    n0, n1 = p.shape
    r_sum = 0.0
    count = 0
    for i in range(n0):
        for j in range(n1):
            if p[i, j] > 0.0:
                r_sum += r[i, j]
                count += 1
    r_mean = r_sum / max(count, 1)
    num = 0.0
    den = 0.0
    for i in range(n0):
        for j in range(n1):
            if p[i, j] > 0.0:
                num += gap[i, j] * t[i, j]
                den += (r[i, j] - r_mean) * t[i, j]
    tau = num / den if den != 0.0 else 0.0
    entered = 0
    loaded = 0
    total = 0.0
    k = 0
    for i in range(n0):
        for j in range(n1):
            o = p[i, j]
            old[i, j] = o
            if o > 0.0:
                new = o - tau * t[i, j]
                if new > 0.0:
                    p[i, j] = new
                else:
                    p[i, j] = 0.0
                    cells[k, 0], cells[k, 1] = i, j
                    corr[k] = -new
                    k += 1
            elif gap[i, j] < 0.0:
                p[i, j] = -(tau if tau > 0.0 else 1.0 / self_m_per_Pa) * gap[i, j]
                entered += 1
                cells[k, 0], cells[k, 1] = i, j
                corr[k] = p[i, j]
                k += 1
            total += p[i, j]
            if p[i, j] > 0.0:
                loaded += 1
    # the direction is kept after a descent step (τ > 0) that few cells entered: a step
    # along a direction that no longer descends restarts it (see _residual for Powell's).
    # The τ guard applies in the strict mode too, where no solve has met τ ≤ 0 without an
    # entry (120 solves bit-identical to the rule before it, 2026-12-25 review)
    state[1] = 0.0 if entered > entry_fraction * loaded or tau <= 0.0 else 1.0
    scale = load / total if total > 0.0 else 0.0
    change = 0.0
    for i in range(n0):
        for j in range(n1):
            p[i, j] *= scale
            change += abs(p[i, j] - old[i, j])
    return change / load, tau, scale, k


@numba.njit(cache=True)
def _update_displacement(w, r, tau, scale, kernel, cells, corr, count):
    """``w ← scale (w − τ r + K c)`` in place, ``K c`` summed over the ``count`` cells of c.

    ``kernel`` is the (2n, 2m) influence array in DC-FFT layout: the offset
    ``(i − i₀, j − j₀)`` sits at index ``(i − i₀) mod 2n, (j − j₀) mod 2m``.
    """
    n0, n1 = w.shape
    k0, k1 = kernel.shape
    for i in range(n0):
        for j in range(n1):
            w[i, j] -= tau * r[i, j]
    for c in range(count):
        i0 = cells[c, 0]
        j0 = cells[c, 1]
        v = corr[c]
        for i in range(n0):
            di = i - i0
            if di < 0:
                di += k0
            for j in range(n1):
                dj = j - j0
                if dj < 0:
                    dj += k1
                w[i, j] += v * kernel[di, dj]
    for i in range(n0):
        for j in range(n1):
            w[i, j] *= scale


def foundation_pressure(gap_m: np.ndarray, force_N: float, modulus_Pa_per_m: float,
                        cell_area_m2: float, weights: np.ndarray | None = None
                        ) -> ContactSolution:
    """Elastic-foundation pressure ``K_ef max(δ − g, 0)`` carrying ``force_N``.

    δ solves ``Σ_cells K_ef A w max(δ − g, 0) = F``: sort the gaps, the sum is
    piecewise linear in δ with slope ``K_ef A Σw`` over the m smallest gaps.
    ``weights`` w (shape of the gap, default 1): each cell's share of the force
    along the load, e.g. its true area over ``A`` times the cosine between its
    normal and the load on a curved band.
    """
    g = np.asarray(gap_m, dtype=float)
    if force_N <= 0.0:
        return ContactSolution(np.zeros_like(g), float(g.min()), 0, 0.0)
    order = np.argsort(g.ravel(), kind="stable")
    s = g.ravel()[order]
    wt = np.ones_like(s) if weights is None else np.asarray(weights, dtype=float).ravel()[order]
    target = force_N / (modulus_Pa_per_m * cell_area_m2)
    # with δ between s[m-1] and s[m]: Σ_{i<m} w_i (δ − s_i) = W_m δ − (Σ w s)_m
    cw = np.cumsum(wt)
    cws = np.cumsum(wt * s)
    at_next = np.append(cw[:-1] * s[1:] - cws[:-1], np.inf)
    j = int(np.searchsorted(at_next, target))
    delta = (target + cws[j]) / cw[j]
    p = modulus_Pa_per_m * np.maximum(delta - g, 0.0)
    return ContactSolution(p, float(delta), 1, float(np.count_nonzero(p) * cell_area_m2))


class FoundationSolver:
    """The elastic-foundation law behind the solver interface of :class:`HalfSpaceSolver`."""

    def __init__(self, n: int, dx_m: float, modulus_Pa_per_m: float,
                 dy_m: float | None = None, m: int | None = None):
        self.n, self.dx, self.modulus = int(n), float(dx_m), float(modulus_Pa_per_m)
        self.dy = self.dx if dy_m is None else float(dy_m)
        self.m = self.n if m is None else int(m)
        self.cell_area = self.dx * self.dy

    def solve(self, gap_m, force_N, warm=None, tol=None, max_iter=None, weights=None
              ) -> ContactSolution:
        return foundation_pressure(gap_m, force_N, self.modulus, self.cell_area, weights)
