"""Archard wear from the pressure solved on the worn gap, over one measured cycle.

Input is the cycle's kinematics at the output rows (1 ms): head centre e,
its velocity ė, the femur rotation R, the contact direction n and the normal
force F_N, taken from :attr:`hipdyn.simulate.CycleResult.rows` (columns
:data:`hipdyn.layout.TIMESERIES_COLUMNS`), and the femur's angular velocity ω
from the gait spline.  Nothing here depends on the compiled dynamics kernels.

Per row (or every ``solve_every`` rows, the pressure of the nearest solve then
scaled to the row's force):

1. the exact gap between the worn surfaces on a tangent-plane grid around n
   (:mod:`hipdyn.contact.gap`), the head centre on the line of n at the depth
   that the previous solve found;
2. the pressure carrying F_N on that gap by the couple's law
   (:mod:`hipdyn.contact.halfspace`), warm-started from the previous solve;
3. every node of both surfaces inside the grid reads the pressure at its own
   position (head nodes through R) and collects ``p |v_T| Δt``, ``|v_T| Δt`` and its
   friction-work tensor ``p v vᵀ/|v| Δt`` with its own sliding velocity
   ``v = ė + ω × (R_head u)``, tangential part.  The node pressures are scaled so that
   their resultant along n is F_N.
4. after the cycle each surface's wear law (:mod:`hipdyn.wear.laws`: Archard,
   cross-shear, contact-area, transition) turns these into the depth per cycle; with
   Archard the worn volume follows ``k ∫F ds`` up to the spread of the sliding speed over
   the patch.  The transition law also needs each node's work above its severe onset,
   ``Σ s(p) p |v_T| Δt``, which step 3 collects at the node's own pressure of that row.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from hipdyn.contact.gap import (
    ContactGrid,
    closing_rates,
    gap_minimum,
    gap_on_grid,
    support_cos,
)
from hipdyn.contact.halfspace import CONJUGACY_ENTRY_FRACTION, FoundationSolver, HalfSpaceSolver
from hipdyn.contact.rim import ON_EDGE, rim_contact
from hipdyn.contact.rim_nodes import band_nodes
from hipdyn.contact.rim_solver import RimSolution, RimSolver
from hipdyn.params import Case
from hipdyn.wear.creep import CREEP_LAWS, NoCreep, equivalent_stress
from hipdyn.wear.deposit import deposit, sphere_rows
from hipdyn.wear.kinematics import (  # noqa: F401  (re-exported: callers read them here)
    MIN_FORCE_N,
    CycleKinematics,
    angular_velocity,
    write_solved_contact,
)
from hipdyn.wear.laws import WEAR_LAWS, Transition, cross_shear_ratio
from hipdyn.wear.solve_chains import RowFields, at_peak, solve_groups
from hipdyn.wear.stability import node_spacing_m
from hipdyn.wear.stripe_band import cycle_moments, rim_cross_shear
from hipdyn.wear.surface import WornSurface
from hipdyn.wear.worn_rim import WornRim

#: pressure tolerance of the solves along a cycle, Σ|Δp|/Σp per iteration (looser than
#: the tests' 1e-6: against 1e-5 at every row, 1e-3 at every 8th row changed one cycle's
#: largest depth by 1e-4 and its depth field by 5e-4 (L1) on a worn founding case)
CYCLE_TOLERANCE = 1e-3
#: the rows between two solves read the field together while the femur turns by less than
#: this fraction of the head's node spacing (hipdyn.wear.deposit.sphere_rows): a head node
#: then moves less than half a spacing between the rows of a group.  On the ISO cycle at
#: mesh level 6 (0.1° of femur turn a row, 0.25 mm spacing) a group holds about 5 rows:
#: the default run's figures moved by at most 0.04 %, mop-uhmwpe's (1 Mc) by 0.12 %
ROW_GROUP_NODE_FRACTION = 0.5
#: grid half-width at the start, in Hertz radii at the peak force
GRID_HALF_WIDTH_HERTZ = 1.6
#: the grid grows by this factor whenever the contact reaches its border cells
GRID_GROWTH = 1.3
#: a rim row is re-solved once its force has moved by more than this fraction from the
#: last band solve's: the relocation impact raises the rim force five-fold within a few
#: output rows, and a field carried over that by scaling is far off
RIM_RESOLVE_FORCE_CHANGE = 0.1
#: the band solves of the rim rows: every this many rim rows (and whenever the rim force
#: has moved by RIM_RESOLVE_FORCE_CHANGE); kept at 8 when the sphere's groups grew to 16
#: rows, which moved the 2-Mc microseparation volume (0.5 mm) by 1.9 %
RIM_SOLVE_EVERY_ROWS = 8
#: damping of the placement's Newton step per update (SolvedWear._track)
TRACK_GAIN = 0.7
#: the largest move of a placement per update [rad] (0.6°)
TRACK_MAX_STEP_RAD = 0.01
#: the smallest step scale an overshooting placement is damped to
TRACK_MIN_SCALE = 1.0 / 64.0

@dataclass
class CycleWear:
    """Per-cycle wear of both surfaces from the solved pressure.

    Attributes
    ----------
    head_dh_m, cup_dh_m : (n,) depth per cycle, by each surface's wear law
    head_slide_m, cup_slide_m : (n,) sliding distance per node while in contact
    head_cross_shear, cup_cross_shear : (n,) cross-shear ratio CS of each node's track
    stats : dict (peak pressure, contact radius at peak force, solver figures)
    series : dict of per-row arrays (force_N, peak_pressure_Pa, contact_radius_m, approach_m)
    head_rim_share, cup_rim_share : (n,) each node's fraction of its depth worn on rim rows
    head_severe_share, cup_severe_share : (n,) each node's fraction of its depth worn in the
        severe regime (``WornSurface.severe_depth_m``)
    cup_creep_stress_Pa : (n,) or None
        The stress each cup node creeps under over the cycle, ``(⟨p^n⟩)^(1/n)`` (the duty
        rule of :mod:`hipdyn.wear.creep`); None when the liner does not creep.
    """

    head_dh_m: np.ndarray
    cup_dh_m: np.ndarray
    head_slide_m: np.ndarray
    cup_slide_m: np.ndarray
    head_cross_shear: np.ndarray = None
    cup_cross_shear: np.ndarray = None
    stats: dict = field(default_factory=dict)
    series: dict = field(default_factory=dict)
    head_rim_share: np.ndarray = None
    cup_rim_share: np.ndarray = None
    cup_creep_stress_Pa: np.ndarray = None
    head_severe_share: np.ndarray = None
    cup_severe_share: np.ndarray = None
    #: {"head": (6,), "cup": (6,)} the rim rows' wear resolved on the band's cells: moments
    #: of one cycle (:mod:`hipdyn.stripe`; weights in m³ per cycle)
    stripe_moments: dict = None


class SolvedWear:
    """Solver and node mapping for one case; call :meth:`cycle` once per geometry update.

    Parameters
    ----------
    case : Case
    head, cup : WornSurface
        Their current depths define the gap.
    cells : int
        Contact-grid cells per side.
    solve_every : int
        Solve at every ``solve_every``-th loaded row (1 = every output row).
    """

    def __init__(self, case: Case, head: WornSurface, cup: WornSurface, cells: int = 48,
                 solve_every: int = 1, peak_force_N: float = 3000.0):
        from hipdyn.contact.laws import HertzContact, foundation_modulus

        self.case, self.head, self.cup = case, head, cup
        #: the rim as the band contact reads it once worn (hipdyn.wear.worn_rim)
        self.worn = WornRim(case, cup)
        self.rim = self.worn.rim
        self._rim_args = self.rim.as_tuple()
        self._rim_solver = None
        self._rim_cache: dict = {}
        self.rim_solves = 0
        self.cells = int(cells)
        self.solve_every = max(1, int(solve_every))
        hertz = HertzContact.from_case(case)
        self.estar = hertz.effective_modulus_Pa
        self.foundation = case.contact.model == "elastic-foundation"
        self.kef = foundation_modulus(case) if self.foundation else 0.0
        if self.foundation:
            # a soft liner overlaps over a wide cap: start at 0.35 R (the grid grows when
            # the contact reaches its border)
            half = 0.35 * case.geometry.head_radius_m
        else:
            half = GRID_HALF_WIDTH_HERTZ * float(hertz.contact_radius(max(peak_force_N, 1.0)))
        self.half_width = half
        self._solver = None
        self._warm = None
        self._reach = None
        self._worn_for = (None, None, False)
        #: map each solved field onto the cup's nodes once per solve (False: once per row,
        #: the reference the tests compare with)
        self.reuse_cup_map = True
        #: rows between two solves read the field together while the femur turns less
        #: than ROW_GROUP_NODE_FRACTION of the head's node spacing (False: every row alone,
        #: the reference the tests compare with; hipdyn.wear.deposit.sphere_rows)
        self.group_rows = True
        self.solve_seconds = 0.0
        self.solves = 0
        self.tol = CYCLE_TOLERANCE
        # the creep law's stress exponent n (the cup nodes collect Σ p^n Δt), or None
        creep = CREEP_LAWS[case.material.cup_creep_law]
        self.creep_exponent = (None if creep.name == NoCreep.name
                               else creep.stress_exponent(case.material))

    def _make_solver(self):
        dx = 2.0 * self.half_width / self.cells
        if self.foundation:
            self._solver = FoundationSolver(self.cells, dx, self.kef)
        else:
            self._solver = HalfSpaceSolver(self.cells, dx, self.estar,
                                           entry_fraction=CONJUGACY_ENTRY_FRACTION)
        self._warm = None

    def solve(self, normal, rotation, force_N: float, grids=None,
              approach_guess_m: float | None = None):
        """Pressure on the current worn gap for one state; returns (grid, solution, centre e).

        The head centre lies on the line of n; its distance from the cup centre is
        set so that the rigid gap just closes (min g = 0) and the solver's approach
        δ is then the elastic approach.  The grid grows until the contact clears
        its border cells.  ``approach_guess_m``: a cold half-space solve's box
        and starting field (:meth:`HalfSpaceSolver.solve`).
        """
        g = self.case.geometry
        if grids is None:
            grids = (self.cup.derived()["grid"], self.head.derived()["grid"])
        if self._solver is None:
            self._make_solver()
        # read the depths at all? Once per pair of lookup grids (new at every depth change)
        if self._worn_for[0] is not grids[0] or self._worn_for[1] is not grids[1]:
            self._worn_for = (grids[0], grids[1], self.cup.worn or self.head.worn)
        worn = self._worn_for[2]
        for _ in range(8):
            grid = ContactGrid.around(normal, self.half_width, self.cells, g.cup_radius_m)
            reach = self._reach if self._reach is not None else g.radial_clearance_m
            e = reach * grid.normal
            gap = gap_on_grid(grid, e, rotation, grids[0], grids[1], g.cup_radius_m,
                              g.head_radius_m, worn, self.rim)
            # touching position: the closest point's gap falls by Δs·cos θ when e moves
            # by Δs along n
            lo, cell = gap_minimum(gap, grid.branch(self.rim))
            rates = closing_rates(grid)
            touch = reach + lo / rates[cell]
            # the gap at the touching position itself: moving e by Δ along n closes a
            # cell by Δ cos θ, not Δ.  (The gap at the last row's reach, shifted to a zero
            # minimum, is curved as |e|(1 − cos θ), not c(1 − cos θ): with |e| = c + δ the
            # pair looked 6 % more conforming, and a warm-started solve put the unworn
            # peak at 122 MPa where a cold one, Hertz and an independent BEM give 117.)
            touching = gap + (reach - touch) * rates
            start = time.perf_counter()
            if self.foundation:
                # the liner's approach (tens of µm over a cap of ~0.8 rad) closes each
                # cell by δ cos θ: p = K max(δ cos θ − g, 0) = K cos θ max(δ − g/cos θ, 0),
                # and the cell's share of the force along n is p dx²
                sol = self._solver.solve(touching / rates, force_N, weights=rates)
                sol.pressure_Pa *= rates
            else:
                # the half-space keeps Hertz's uniform approach (its δ(1 − cos θ) is
                # below 0.1 µm, 0.5 % of the unworn peak)
                sol = self._solver.solve(touching, force_N, warm=self._warm, tol=self.tol,
                                         approach_guess_m=approach_guess_m)
            self.solve_seconds += time.perf_counter() - start
            self.solves += 1
            p = sol.pressure_Pa
            border = p[0].any() or p[-1].any() or p[:, 0].any() or p[:, -1].any()
            if not border:
                break
            wider = min(self.half_width * GRID_GROWTH, g.cup_radius_m)
            if wider <= self.half_width:
                break           # the orthographic map ends at the sphere's silhouette
            self.half_width = wider
            self._make_solver()
        self._warm = sol.pressure_Pa
        self._reach = touch + sol.approach_m
        return grid, sol, self._reach * grid.normal

    def on_edge(self, centre_m) -> bool:
        """Whether a head centre e bears on the rim edge (outside the bearing arc's cone)."""
        e = np.asarray(centre_m, dtype=float)
        status = rim_contact(e[0], e[1], e[2], self.case.geometry.head_radius_m,
                             *self._rim_args)[0]
        return status == ON_EDGE

    @property
    def rim_worn_length_m(self) -> float:
        """The worn length along the rim [m] (:attr:`WornRim.worn_length_m`)."""
        return self.worn.worn_length_m

    @rim_worn_length_m.setter
    def rim_worn_length_m(self, value: float) -> None:
        self.worn.worn_length_m = float(value)

    def solve_rim(self, centre_m, force_N: float) -> RimSolution:
        """The rim band's pressure for a head centre e on the edge (the band solver).

        Its ``peak_pressure_Pa`` is the state's rim peak pressure (the summary's
        ``rim_peak_pressure_MPa`` is the largest over the cycle).  The band lies on
        the worn rim (:meth:`WornRim.band_geometry`) and reads no node depths: the
        nodes the rim rows wear carry that wear as ``rim_depth_m``, which the contact
        reads as the edge's rounding (or, with ``rim_wear_shape = "conforming"``, the
        unworn rim and its cut) instead.
        """
        rim, cut = self.worn.band_geometry()
        if self._rim_solver is None or self._rim_solver.rim is not rim:
            self._rim_solver = RimSolver(rim, self.case.geometry.head_radius_m,
                                         self.estar, self.kef)
            self._rim_solver.warm = True
        self._rim_solver.cut = cut
        start = time.perf_counter()
        res = self._rim_solver.solve(centre_m, force_N, tol=self.tol)
        self.solve_seconds += time.perf_counter() - start
        self.rim_solves += 1
        return res

    def _rim_nodes(self, res: RimSolution, surf: WornSurface, rot, idx, val, cosn) -> int:
        """Footprint-averaged band pressure [Pa] at the nodes the band reaches; their count."""
        band = res.band
        reach = 1.5 * math.hypot(band.half_length_m, band.half_width_m) + 3.0 * math.sqrt(
            float(surf.areas_m2.max()))
        if surf.name == "head":
            near, p = band_nodes(res, surf.directions, surf.areas_m2, reach_m=reach,
                                 offset_m=res.touching_centre_m, rotation=rot,
                                 scale=surf.radius_m)
        else:
            cache = self._rim_cache
            if "cup_vertices" not in cache:
                cache["cup_vertices"] = np.ascontiguousarray(surf.unworn_vertices_m())
            # the cup's nodes do not move: the rows that share a band solve (the forces
            # within RIM_RESOLVE_FORCE_CHANGE) share its nodes too
            hit = cache.get("cup_band")
            if hit is not None and hit[0] is res:
                near, p = hit[1], hit[2]
            else:
                near, p = band_nodes(res, cache["cup_vertices"], surf.areas_m2, reach_m=reach)
                cache["cup_band"] = (res, near, p)
        cnt = len(near)
        idx[:cnt] = near
        val[:cnt] = p
        cosn[:cnt] = 1.0                 # the band's force is Σ p A (flat-band approximation)
        return cnt

    @staticmethod
    def _track(kin: CycleKinematics, j: int, grid, sol) -> None:
        """Move row j's placement towards equilibrium with its load, for the next update.

        The head centre sits where the contact's resultant carries the load.  Between
        re-runs of the dynamics the surfaces wear under a fixed placement, so the
        resultant there turns away from the load (the pocket's walls deepen unevenly)
        and the next re-run would find the head elsewhere (the jumps of the rate at
        re-runs).  One Newton step per update on ``r(n) = m`` (the resultant direction
        r of the solved pressure, the load direction m), with the table's Jacobian,
        damped by :data:`TRACK_GAIN` and capped at :data:`TRACK_MAX_STEP_RAD`, keeps
        the placement on the equilibrium as the wear moves it: no extra solve.
        """
        u = grid.directions()
        cos = u @ grid.normal
        # the force on a cell of projected area dx² acts along u on dx²/cos θ
        force = (sol.pressure_Pa.reshape(-1) / np.maximum(cos, 1e-6)) @ u
        size = float(np.linalg.norm(force))
        if size <= 0.0:
            return
        miss = kin.load_direction[j] - force / size
        res = np.array([miss @ grid.t1, miss @ grid.t2])
        jac = np.eye(2) if kin.jacobian is None else kin.jacobian[j]
        if kin.step_scale is None:
            kin.step_scale = np.ones(len(kin.time_s))
            kin.last_step = np.zeros((len(kin.time_s), 2))
        # the table's Jacobian is the solver's only to a few per cent, and the wear moves the
        # equilibrium between updates: a step that overshot (the residual now points back
        # against it) halves the row's scale, one that did not lets it grow back.  Without
        # this, placements flipped between two states at every update late in a 20-Mc run
        # (the rates alternating by 10 %, ΔN collapsing to 0.005 Mc)
        scale = kin.step_scale[j]
        scale = (max(0.5 * scale, TRACK_MIN_SCALE) if res @ kin.last_step[j] < 0.0
                 else min(1.0, 1.25 * scale))
        try:
            step = TRACK_GAIN * scale * np.linalg.solve(jac, res)
        except np.linalg.LinAlgError:
            step = TRACK_GAIN * scale * res
        size = float(np.linalg.norm(step))
        if size > TRACK_MAX_STEP_RAD:
            step *= TRACK_MAX_STEP_RAD / size
        kin.step_scale[j], kin.last_step[j] = scale, step
        n = grid.normal + step[0] * grid.t1 + step[1] * grid.t2
        kin.normal[j] = n / np.linalg.norm(n)

    def cycle(self, kin: CycleKinematics) -> CycleWear:
        """Wear per cycle on both surfaces for the kinematics ``kin`` on the current geometry."""
        g = self.case.geometry
        head, cup = self.head, self.cup
        grids = (cup.derived()["grid"], head.derived()["grid"])
        nh, nc = len(head.depth_m), len(cup.depth_m)
        dh_head, dh_cup = np.zeros(nh), np.zeros(nc)     # Σ p |v| dt first [Pa·m]
        sl_head, sl_cup = np.zeros(nh), np.zeros(nc)
        tn_head, tn_cup = np.zeros((nh, 6)), np.zeros((nc, 6))
        # the transition law's severe work Σ s(p) p |v| dt (zero for the other laws)
        mat = self.case.material
        sv_head, sv_cup = np.zeros(nh), np.zeros(nc)
        # the rim rows' share of both (each node's rim_depth_m grows by it)
        rw_head, rw_cup = np.zeros(nh), np.zeros(nc)
        rs_head, rs_cup = np.zeros(nh), np.zeros(nc)
        # Σ p^n Δt of the cup nodes, for the liner's creep (None: it does not creep)
        creep_n = self.creep_exponent
        pn_cup = np.zeros(nc) if creep_n is not None else None
        rl_head, rl_cup = np.zeros(nh), np.zeros(nc)
        rim_force, rim_length = 0.0, 0.0
        band_head = WEAR_LAWS[mat.head_wear_law].severity_band(mat, "head")
        band_cup = WEAR_LAWS[mat.cup_wear_law].severity_band(mat, "cup")
        idx = np.empty(max(nh, nc), dtype=np.int64)
        val = np.empty(max(nh, nc))
        cosn = np.empty(max(nh, nc))
        cup_idx = np.empty(nc, dtype=np.int64)
        cup_unit, cup_cos = np.empty(nc), np.empty(nc)
        cup_nodes = -1
        eye = np.eye(3)
        m = len(kin.time_s)
        peak_p = np.zeros(m)
        radius = np.zeros(m)
        approach = np.zeros(m)
        solved = None
        rim = None
        rim_loaded = 0
        rim_rows: list[tuple[RimSolution, int]] = []
        rim_peak = np.zeros(m)
        its = []
        i_peak = int(np.argmax(kin.force_N))
        e_peak = np.zeros(3)
        solves0, seconds0 = self.solves, self.solve_seconds
        if self._rim_solver is not None:
            # the band solves of a cycle start cold, as the sphere's (a resumed run repeats
            # an uninterrupted one); within it each band grid warm-starts its next solve
            self._rim_solver.reset()
        # each row visits the nodes of the coarse cells that reach its cap (hipdyn.cells:
        # cells of the node directions, built once per surface), ~4x fewer than the
        # cycle's candidates; the cap test in _node_pressure keeps the same nodes
        cells = {s.name: s.kernel_nodes(self.case.wear.cell_level) for s in (cup, head)}
        rotation = np.ascontiguousarray(kin.rotation, dtype=float)
        velocity = np.ascontiguousarray(kin.velocity_m_per_s, dtype=float)
        omega = np.ascontiguousarray(kin.omega_rad_per_s, dtype=float)
        dt_s = np.ascontiguousarray(kin.dt_s, dtype=float)
        force_N = np.ascontiguousarray(kin.force_N, dtype=float)
        creep_acc = pn_cup if pn_cup is not None else np.zeros(0)
        pending: list[int] = []
        turn = ROW_GROUP_NODE_FRACTION * node_spacing_m(head) / g.head_radius_m
        cos_turn = math.cos(turn) if self.group_rows else 2.0

        def flush(rows: list[int], solved, cup_nodes: int) -> int:
            """The sphere rows waiting on the field ``solved``, in one compiled call."""
            if not rows:
                return cup_nodes
            grid, p_unit, e, cos_min = solved
            cup_nodes = sphere_rows(
                np.array(rows, dtype=np.int64), force_N, rotation, velocity, omega, dt_s,
                grid.normal, grid.t1, grid.t2, p_unit, grid.dx_m, grid.half_width_m,
                np.asarray(e, dtype=float), cos_min, g.cup_radius_m, g.head_radius_m,
                self.reuse_cup_map, cells[cup.name], (dh_cup, sl_cup, tn_cup, sv_cup),
                band_cup, cells[head.name], (dh_head, sl_head, tn_head, sv_head), band_head,
                (cup_idx, cup_unit, cup_cos), cup_nodes, (idx, val, cosn), peak_p, creep_acc,
                float(creep_n or 0.0), cos_turn)
            rows.clear()
            return cup_nodes

        # the sphere rows' fields, solved in chains on threads as the rows below read them
        edge = [kin.force_N[j] > MIN_FORCE_N and self.on_edge(kin.centre_m[j]) for j in range(m)]
        owner = solve_groups(kin.force_N > MIN_FORCE_N, np.asarray(edge), self.solve_every)
        fields = RowFields(self, kin, sorted(set(owner.values())), grids)
        field_of = -1                        # the solve row whose field `solved` holds
        if any(edge):
            self.worn.rest_on(np.asarray(kin.centre_m)[np.asarray(edge)])
        for j in range(m):
            f = float(kin.force_N[j])
            if f <= MIN_FORCE_N:
                continue
            if edge[j]:
                # on the rim edge: the band solver, its pressure onto both surfaces' nodes
                # (the sphere rows before it first, in row order)
                cup_nodes = flush(pending, solved, cup_nodes)
                if (rim is None or rim_loaded % RIM_SOLVE_EVERY_ROWS == 0
                        or abs(f - rim.force_N) > RIM_RESOLVE_FORCE_CHANGE * rim.force_N):
                    rim = self.solve_rim(kin.centre_m[j], f)
                rim_loaded += 1
                rot = np.ascontiguousarray(kin.rotation[j])
                # between solves (forces within RIM_RESOLVE_FORCE_CHANGE) the band's
                # peak scales as Hertz's, F^(1/3) (_deposit scales the nodes' footprint
                # pressures to carry the row's force)
                scale = (f / rim.force_N) ** (1.0 / 3.0) if rim.force_N > 0 else 1.0
                band_p = rim.solution.pressure_Pa * scale
                if f > rim_force:
                    rim_force, rim_length = f, rim.worn_length_m
                for surf, r, dh, sl, tn, sv, band, rw, rs, rl in (
                        (cup, eye, dh_cup, sl_cup, tn_cup, sv_cup, band_cup, rw_cup, rs_cup,
                         rl_cup),
                        (head, rot, dh_head, sl_head, tn_head, sv_head, band_head, rw_head,
                         rs_head, rl_head)):
                    cnt = self._rim_nodes(rim, surf, r, idx, val, cosn)
                    nodes = idx[:cnt]
                    work0, slide0 = dh[nodes].copy(), sl[nodes].copy()
                    # the rim's severe work is the resolved band's (below), not the nodes'
                    deposit(surf.directions, r, surf.areas_m2, idx, val, cosn, cnt, f,
                            kin.velocity_m_per_s[j], kin.omega_rad_per_s[j],
                            g.head_radius_m, float(kin.dt_s[j]), dh, sl, tn, math.inf,
                            math.inf, None, 0.0)
                    work = dh[nodes] - work0
                    # no creep under the rim band: its GPa-scale footprint pressures are far
                    # outside any creep test, and like the rim's wear (rim_depth_m) a
                    # node-scale creep groove fed back at the edge runs away
                    rw[nodes] += work
                    rl[nodes] += sl[nodes] - slide0
                    # the band is narrower than a node, whose footprint-averaged pressure
                    # would hide its peak: the severe share is the resolved band's
                    if band[0] < math.inf:
                        severe = Transition.field_load_fraction(band_p, *band) * work
                        sv[nodes] += severe
                        rs[nodes] += severe
                rim_rows.append((rim, j))
                rim_peak[j] = rim.peak_pressure_Pa * scale
                peak_p[j] = rim_peak[j]
                approach[j] = rim.solution.approach_m
                if j == i_peak:
                    e_peak = np.array(rim.touching_centre_m, dtype=float)
                continue
            if owner[j] != field_of:
                cup_nodes = flush(pending, solved, cup_nodes)
                cup_nodes = -1                   # the cup's node map of the new field
                field_of = owner[j]
                grid, sol, e = fields[field_of]
                # nodes beyond the loaded cells (plus the interpolation's reach) read p = 0
                x = grid.centres_m()
                loaded_r = np.hypot(x[:, None], x[None, :])[sol.pressure_Pa > 0]
                support = float(loaded_r.max(initial=0.0)) + 2.0 * grid.dx_m
                cos_min = support_cos(support, g.cup_radius_m)
                # per newton of the force it was solved at (the middle row's): each row of
                # the group scales it to its own force
                solved = (grid, np.ascontiguousarray(
                    sol.pressure_Pa / max(float(kin.force_N[field_of]), 1e-300)), e,
                          cos_min)
                its.append(sol.iterations)
                if kin.load_direction is not None:
                    self._track(kin, field_of, grid, sol)
                approach[field_of] = sol.approach_m
                radius[field_of] = math.sqrt(sol.contact_area_m2 / math.pi)
            if j == i_peak:
                e_peak = np.array(solved[2], dtype=float)
            pending.append(j)
        flush(pending, solved, cup_nodes)
        fields.close()
        # each surface's law turns work, sliding and cross-shear into depth
        cs_head, cs_cup = cross_shear_ratio(tn_head), cross_shear_ratio(tn_cup)
        # surface damage: a node that has worn severely keeps wearing severely under the
        # rim band (a no-op unless material.{side}_damage_depth_m > 0; hipdyn.wear.laws).
        # Only the rim rows' work: on the sphere the damaged nodes at the bearing's edge,
        # which the patch overhangs in stance, ran away at r·k under the stance load
        for surf, side, rwork, svw, rsw in ((head, "head", rw_head, sv_head, rs_head),
                                            (cup, "cup", rw_cup, sv_cup, rs_cup)):
            law = WEAR_LAWS[getattr(mat, f"{side}_wear_law")]
            extra = law.damaged_severe_work(mat, side, rwork, rsw, surf.severe_depth_m) - rsw
            svw += extra
            rsw += extra
        severe_fraction = {s.name: float(s.areas_m2 @ sv / (s.areas_m2 @ w)) if w.any() else 0.0
                           for s, sv, w in ((head, sv_head, dh_head), (cup, sv_cup, dh_cup))}
        depth, rim_share, severe_share = {}, {}, {}
        for side, work, sl, cs, sv, rw, rs, rl in (
                ("head", dh_head, sl_head, cs_head, sv_head, rw_head, rs_head, rl_head),
                ("cup", dh_cup, sl_cup, cs_cup, sv_cup, rw_cup, rs_cup, rl_cup)):
            law = WEAR_LAWS[getattr(mat, f"{side}_wear_law")]
            depth[side] = law.depth(mat, side, work, sl, cs, sv)
            on_rim = law.depth(mat, side, rw, rl, cs, rs)
            rim_share[side] = np.divide(on_rim, depth[side], out=np.zeros_like(on_rim),
                                        where=depth[side] > 0.0).clip(0.0, 1.0)
            severe = law.severe_depth(mat, side, sv)
            severe_share[side] = np.divide(severe, depth[side], out=np.zeros_like(severe),
                                           where=depth[side] > 0.0).clip(0.0, 1.0)
        dh_head, dh_cup = depth["head"], depth["cup"]
        if rim_length > 0.0:
            self.rim_worn_length_m = rim_length
        n_solves = self.solves - solves0
        stats = {
            "solves": n_solves,
            "solve_ms_per_call": (self.solve_seconds - seconds0) / max(n_solves, 1) * 1e3,
            "mean_iterations": float(np.mean(its)) if its else 0.0,
            "peak_pressure_Pa": float(peak_p.max(initial=0.0)),
            "contact_radius_at_peak_m": at_peak(radius, i_peak, owner),
            "approach_at_peak_m": at_peak(approach, i_peak, owner),
            "grid_half_width_m": self.half_width,
            "centre_at_peak_m": e_peak,
            "max_node_sliding_m": float(max(sl_cup.max(initial=0), sl_head.max(initial=0))),
            "rim_peak_pressure_Pa": float(rim_peak.max(initial=0.0)),
            "rim_rows": int(np.count_nonzero(rim_peak)),
            # Σ a s(p) p|v|dt / Σ a p|v|dt: the share of the (mild-factor) worn volume done in
            # the severe regime (transition law; 0 for the other laws)
            "head_severe_work_fraction": severe_fraction[head.name],
            "cup_severe_work_fraction": severe_fraction[cup.name],
            # the rim as worn (the edge's rounding radius) and the worn length along it
            "rim_edge_radius_m": self.worn.rounded().edge_radius_m,
            "rim_worn_length_m": self.rim_worn_length_m,
        }
        loaded_cup = sl_cup > 0
        stats["cup_cross_shear_mean"] = float(np.average(
            cs_cup[loaded_cup], weights=tn_cup[loaded_cup, :3].sum(axis=1))) \
            if loaded_cup.any() and tn_cup[loaded_cup, :3].sum() > 0 else 0.0
        creep_stress = (None if pn_cup is None else
                        equivalent_stress(pn_cup, float(np.sum(kin.dt_s)), creep_n))
        return CycleWear(dh_head, dh_cup, sl_head, sl_cup, cs_head, cs_cup, stats,
                         {"force_N": kin.force_N, "peak_pressure_Pa": peak_p,
                          "contact_radius_m": radius, "approach_m": approach,
                          "rim_peak_pressure_Pa": rim_peak},
                         rim_share["head"], rim_share["cup"], creep_stress,
                         severe_share["head"], severe_share["cup"],
                         cycle_moments(head, cup, rim_rows, kin, (band_head, band_cup), {
                             side: rim_cross_shear(mat, surf.areas_m2 * rw, cs)
                             for side, surf, rw, cs in (("head", head, rw_head, cs_head),
                                                        ("cup", cup, rw_cup, cs_cup))},
                             mat, g.head_radius_m))

