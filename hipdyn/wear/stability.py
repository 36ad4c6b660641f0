"""A stable, adaptive geometry-update interval ΔN, and the increment filter it rests on.

The explicit update ``h ← h + ΔN ḣ(h)`` feeds the worn depth back into the
pressure.  A depth perturbation δh of wavelength λ inside the contact changes
the pressure by ``E* π δh / λ`` (elastic half-space, composite modulus E*) or
by ``K_ef δh`` (elastic foundation), the opposite way (deeper → less pressure),
so one update multiplies it by the amplification factor::

    G(λ) = 1 − ΔN k s · E* π / λ · T(λ)     (half-space)
    G    = 1 − ΔN k s · K_ef                 (foundation, any λ)

with k the wear factor, s the sliding distance per cycle of a node while in
contact and T(λ) the transfer of the increment filter below.  The update is
stable for ``G > −1`` at every resolved λ, and monotone (no flip-flop) for
``G ≥ 0``.

Without a filter the shortest resolved wavelength (twice the node spacing)
sets ΔN_crit ≈ 0.04 Mc for the founding CoC case.  Such short perturbations,
however, wear flat in ``λ / (π k s E*)`` ≈ 0.02 Mc in reality, well inside
one update: the increment is therefore smoothed with a Gaussian of width σ
(1.5 node spacings), transfer ``T(λ) = exp(−2π²σ²/λ²)``, which leaves the
patch-scale shape (millimetres) alone (a relative change of order σ²/a² ≈
0.5 % of the peak) and caps the feedback at ``max_λ T(λ)/λ = e^{−1/2} / (2πσ)``
(at λ = 2πσ).  ΔN then follows from a target amplification ``G_min`` (default
0: monotone, no flip-flop) and an accuracy limit that adapts as the linear
wear rate settles: the rate may change by at most ``rate_tolerance`` per update.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from hipdyn.units import CYCLES_PER_MC
from hipdyn.wear.laws import stability_factor
from hipdyn.wear.surface import WornSurface

#: target lowest amplification factor of an update (−1 is the stability limit; 0 monotone)
TARGET_AMPLIFICATION = 0.0
#: at most this relative change of the linear wear rate between updates
RATE_TOLERANCE = 0.1
#: first interval as a fraction of the running-in time scale of the contact patch
FIRST_FRACTION = 0.2
#: Gaussian filter width in node spacings
FILTER_NODE_SPACINGS = 1.5


def node_spacing_m(surface: WornSurface) -> float:
    """Mean node spacing [m] (square root of the mean node area)."""
    return float(np.sqrt(np.mean(surface.areas_m2[surface.areas_m2 > 0])))


class IncrementFilter:
    """Volume-preserving Gaussian smoothing of a per-node depth increment.

    ``Δh_i ← Σ_j w_ij A_j Δh_j / Σ_j w_ij A_j`` with ``w = exp(−d²/2σ²)`` over
    neighbours within 3σ (chord distance), then rescaled to the unfiltered volume.
    The weights are one sparse matrix, built by :func:`_gaussian_rows` (compiled, on
    a voxel hash of the vertices: 0.05 s for the level-6 head's 41 k nodes and 2.6 M
    weights, where scipy's pair query, COO assembly and index sort took 0.3 s).
    """

    def __init__(self, surface: WornSurface, sigma_m: float):
        self.sigma = float(sigma_m)
        self.areas = surface.areas_m2
        pts = np.ascontiguousarray(surface.unworn_vertices_m(), dtype=float)
        n = len(pts)
        indptr, indices, data = _gaussian_rows(pts, np.ascontiguousarray(self.areas,
                                                                          dtype=float),
                                               self.sigma, 3.0 * self.sigma)
        self.matrix = sp.csr_matrix((data, indices, indptr), shape=(n, n))

    def __call__(self, dh: np.ndarray) -> np.ndarray:
        if not dh.any():
            # the rim and severe parts of a centred run: nothing to spread (and the
            # product would be exactly zero), one sparse product of the mesh saved
            return np.zeros_like(dh)
        out = self.matrix @ dh
        v_in, v_out = float(dh @ self.areas), float(out @ self.areas)
        return out * (v_in / v_out) if v_out > 0 else out


@numba.njit(cache=True)
def _gaussian_rows(pts, areas, sigma, cutoff):
    """CSR rows (indptr, indices, data) of the filter: ``w_ij A_j / Σ_k w_ik A_k``.

    ``w_ij = exp(−|p_i − p_j|²/2σ²)`` for every j within ``cutoff`` (chord distance,
    inclusive, i itself with w = 1).  The vertices are hashed into cubes of side
    ``cutoff``; each row visits the 27 cubes around its own.  Two passes: the counts,
    then the weights (each row's columns in the cubes' order, not sorted: a product
    with the matrix does not need them sorted).
    """
    n = pts.shape[0]
    lo = np.empty(3)
    dims = np.empty(3, dtype=np.int64)
    for a in range(3):
        lo[a] = pts[:, a].min()
        dims[a] = int((pts[:, a].max() - lo[a]) / cutoff) + 1
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx = int((pts[i, 0] - lo[0]) / cutoff)
        cy = int((pts[i, 1] - lo[1]) / cutoff)
        cz = int((pts[i, 2] - lo[2]) / cutoff)
        key[i] = (cx * dims[1] + cy) * dims[2] + cz
    order = np.argsort(key, kind="mergesort")
    # the vertices in the cubes' order, contiguous: a row's candidates are read in runs
    sp_ = np.empty((n, 3))
    for q in range(n):
        sp_[q, 0], sp_[q, 1], sp_[q, 2] = pts[order[q], 0], pts[order[q], 1], pts[order[q], 2]
    cubes = dims[0] * dims[1] * dims[2]
    start = np.zeros(cubes + 1, dtype=np.int64)
    for i in range(n):
        start[key[i] + 1] += 1
    for c in range(cubes):
        start[c + 1] += start[c]
    r2 = cutoff * cutoff
    inv = 0.5 / (sigma * sigma)
    indptr = np.zeros(n + 1, dtype=np.int64)
    for sweep in range(2):
        if sweep == 1:
            for i in range(n):
                indptr[i + 1] += indptr[i]
            indices = np.empty(indptr[n], dtype=np.int32)
            data = np.empty(indptr[n])
        else:
            indices = np.empty(0, dtype=np.int32)
            data = np.empty(0)
        for i in range(n):
            cx = int((pts[i, 0] - lo[0]) / cutoff)
            cy = int((pts[i, 1] - lo[1]) / cutoff)
            cz = int((pts[i, 2] - lo[2]) / cutoff)
            k = indptr[i]
            norm = 0.0
            px, py, pz = pts[i, 0], pts[i, 1], pts[i, 2]
            for x in range(max(cx - 1, 0), min(cx + 2, dims[0])):
                for y in range(max(cy - 1, 0), min(cy + 2, dims[1])):
                    for z in range(max(cz - 1, 0), min(cz + 2, dims[2])):
                        c = (x * dims[1] + y) * dims[2] + z
                        for q in range(start[c], start[c + 1]):
                            dx = px - sp_[q, 0]
                            dy = py - sp_[q, 1]
                            dz = pz - sp_[q, 2]
                            d2 = dx * dx + dy * dy + dz * dz
                            if d2 > r2:
                                continue
                            j = order[q]
                            if sweep == 0:
                                indptr[i + 1] += 1
                            else:
                                w = areas[j] if j == i else math.exp(-d2 * inv) * areas[j]
                                indices[k] = j
                                data[k] = w
                                norm += w
                                k += 1
            if sweep == 1 and norm > 0.0:
                for q in range(indptr[i], k):
                    data[q] /= norm
    return indptr, indices, data


def peak_transfer_over_wavelength(sigma_m: float, lambda_min_m: float) -> float:
    """``max_{λ ≥ λ_min} T(λ)/λ`` [1/m] for the Gaussian filter (σ = 0: 1/λ_min)."""
    if sigma_m <= 0:
        return 1.0 / lambda_min_m
    lam = max(2.0 * math.pi * sigma_m, lambda_min_m)
    return math.exp(-2.0 * math.pi**2 * sigma_m**2 / lam**2) / lam


@dataclass(frozen=True)
class StabilityBound:
    """The feedback stiffness of one contact law: pressure change per unit depth [Pa/m].

    ``stiffness_Pa_per_m`` is ``E* π max T(λ)/λ`` (half-space) or ``K_ef``
    (foundation); ``law`` names which.
    """

    law: str
    stiffness_Pa_per_m: float

    @classmethod
    def half_space(cls, estar_Pa: float, sigma_m: float, lambda_min_m: float):
        return cls("half-space", estar_Pa * math.pi * peak_transfer_over_wavelength(
            sigma_m, lambda_min_m))

    @classmethod
    def foundation(cls, kef_Pa_per_m: float):
        return cls("elastic-foundation", float(kef_Pa_per_m))

    def amplification(self, interval_cycles: float, wear_factor: float, sliding_m: float
                      ) -> float:
        """Lowest amplification factor G of an update of ``interval_cycles``."""
        return 1.0 - interval_cycles * wear_factor * sliding_m * self.stiffness_Pa_per_m

    def interval_for(self, amplification: float, wear_factor: float, sliding_m: float
                     ) -> float:
        """The interval [cycles] whose lowest amplification factor is ``amplification``."""
        rate = wear_factor * sliding_m * self.stiffness_Pa_per_m
        return (1.0 - amplification) / rate if rate > 0 else math.inf


@dataclass
class AdaptiveSchedule:
    """Chooses ΔN per geometry update.

    Parameters
    ----------
    horizon_Mc, upper_Mc : float
        End of the run and the largest interval allowed (``wear.update_interval_Mc``).
    adaptive : bool
        False: always ``upper_Mc`` (the user's fixed choice); :meth:`next` then
        returns a warning when that is unstable.
    running_in_cycles : float
        Time scale of the patch-scale shape [cycles] (see :func:`running_in_time_scale`),
        which the first interval must resolve.
    """

    horizon_Mc: float
    upper_Mc: float
    adaptive: bool = True
    running_in_cycles: float = math.inf
    target_amplification: float = TARGET_AMPLIFICATION
    rate_tolerance: float = RATE_TOLERANCE
    _last_Mc: float = 0.0
    _last_rate: float | None = None

    def next(self, mc_done: float, bound: StabilityBound, wear_factor: float,
             sliding_m: float, linear_rate: float) -> tuple[float, float, str]:
        """(ΔN [Mc], its amplification factor, reason or warning) for the next update.

        ``linear_rate``: the current largest per-cycle depth (any unit; ratios only).
        """
        remaining = self.horizon_Mc - mc_done
        stable = bound.interval_for(self.target_amplification, wear_factor, sliding_m) \
            / CYCLES_PER_MC
        if not self.adaptive:
            d_mc = min(self.upper_Mc, remaining)
            g = bound.amplification(d_mc * CYCLES_PER_MC, wear_factor, sliding_m)
            note = ""
            if g <= -1.0:
                note = (f"wear.update_interval_Mc = {self.upper_Mc} is unstable for this "
                        f"contact (amplification {g:.2f} < −1, {bound.law}): depth "
                        f"perturbations grow from update to update; use at most "
                        f"{2 * stable / (1 - self.target_amplification):.3g} Mc or the "
                        "adaptive schedule")
            elif g < 0.0:
                note = (f"wear.update_interval_Mc = {self.upper_Mc}: amplification {g:.2f} "
                        "< 0, the wear rates oscillate between updates")
            return d_mc, g, note
        if self._last_rate is None:
            accurate = FIRST_FRACTION * self.running_in_cycles / CYCLES_PER_MC
            reason = "first"
        else:
            change = abs(linear_rate / self._last_rate - 1.0) if self._last_rate > 0 else 0.0
            grow = self.rate_tolerance / change if change > 0 else 2.0
            accurate = self._last_Mc * min(2.0, max(0.5, grow))
            reason = "rate"
        candidates = {"stability": stable, "accuracy": accurate, "upper bound": self.upper_Mc}
        reason = min(candidates, key=candidates.get)
        d_mc = min(candidates[reason], remaining)
        # no sliver at the end: split what is left into equal intervals instead
        if d_mc < remaining < 1.25 * d_mc:
            d_mc = 0.5 * remaining
        self._last_Mc = d_mc
        self._last_rate = linear_rate
        return d_mc, bound.amplification(d_mc * CYCLES_PER_MC, wear_factor, sliding_m), reason


def running_in_time_scale(bound_law: str, estar_Pa: float, kef_Pa_per_m: float,
                          contact_radius_m: float, wear_factor: float, sliding_m: float
                          ) -> float:
    """Cycles over which the patch-scale shape (wavelength 2a) wears in [cycles]."""
    if bound_law == "elastic-foundation":
        stiff = kef_Pa_per_m
    else:
        stiff = estar_Pa * math.pi / (2.0 * contact_radius_m)
    rate = wear_factor * sliding_m * stiff
    return 1.0 / rate if rate > 0 else math.inf


@dataclass
class UpdatePlan:
    """One geometry update's ΔN and what chose it."""

    interval_Mc: float
    amplification: float
    reason: str
    sliding_m: float


class WearUpdater:
    """Filters, stability bound and schedule for one run; applies each update to the surfaces.

    Parameters
    ----------
    case : Case
    head, cup : WornSurface
    horizon_Mc, upper_Mc : float
    adaptive : bool
    """

    def __init__(self, case, head: WornSurface, cup: WornSurface, horizon_Mc: float,
                 upper_Mc: float, adaptive: bool = True, peak_force_N: float = 3000.0):
        from hipdyn.contact.laws import HertzContact, foundation_modulus

        self.case, self.head, self.cup = case, head, cup
        spacing = max(node_spacing_m(head), node_spacing_m(cup))
        self.sigma = FILTER_NODE_SPACINGS * spacing
        self.filters = {s.name: IncrementFilter(s, self.sigma) for s in (head, cup)}
        hertz = HertzContact.from_case(case)
        self.estar = hertz.effective_modulus_Pa
        if case.contact.model == "elastic-foundation":
            self.kef = foundation_modulus(case)
            self.bound = StabilityBound.foundation(self.kef)
        else:
            self.kef = 0.0
            self.bound = StabilityBound.half_space(self.estar, self.sigma, 2.0 * spacing)
        self.k = stability_factor(case.material)
        self.a0 = float(hertz.contact_radius(peak_force_N))
        self.schedule = AdaptiveSchedule(horizon_Mc, upper_Mc, adaptive)

    def plan(self, mc_done: float, sliding_m: float, linear_rate: float) -> UpdatePlan:
        """ΔN for the next update from the measured per-node sliding and the current rate."""
        if math.isinf(self.schedule.running_in_cycles):
            self.schedule.running_in_cycles = running_in_time_scale(
                self.bound.law, self.estar, self.kef, self.a0, self.k, sliding_m)
        d_mc, g, reason = self.schedule.next(mc_done, self.bound, self.k, sliding_m,
                                             linear_rate)
        return UpdatePlan(d_mc, g, reason, sliding_m)

    def filtered(self, inc_head: np.ndarray, inc_cup: np.ndarray):
        """The per-cycle increments after the stabilising filter (volumes kept)."""
        return self.filters["head"](inc_head), self.filters["cup"](inc_cup)

    def apply(self, inc_head: np.ndarray, inc_cup: np.ndarray, d_mc: float) -> None:
        """Add ΔN times the (filtered) per-cycle increments to both surfaces."""
        self.head.add_depth(inc_head * d_mc * CYCLES_PER_MC)
        self.cup.add_depth(inc_cup * d_mc * CYCLES_PER_MC)
