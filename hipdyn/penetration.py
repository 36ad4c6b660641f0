"""Penetration of the head into the cup over years of use: creep plus wear, as clinics measure.

Radiostereometric (RSA) and radiographic studies report the femoral head's
*penetration* into the liner in mm at 3 months, 1, 5 and 10 years and a steady rate in
mm/year.  For polyethylene it is bedding-in (mostly the liner's creep, in the first
months) plus wear; for hard couples it is their linear wear.  This module turns a run
into those figures.

**The clinical year.**  A year of use is :data:`WALKING_CYCLES_PER_YEAR` gait cycles of
walking, the mean that Kinkel et al. (Clin Orthop Relat Res 467:2053, 2009) measured with
step-activity monitors on 105 hip patients: 6144 walking cycles a day, 2.24 million a
year (the spread is sixfold).  The walking cycle is the run's gait (ISO 14242-1 unless
another is given); the other activities of a day (stairs, rising from a chair) are not
in the year: their cycles are few next to walking, and they need gaits of their own
(:mod:`hipdyn.protocol` runs such mixes for the wear).  A cycle is one gait period of
load time for the creep.

**Simulated, then extended** (:func:`project`).  The run simulates a short horizon (its
``wear.horizon_Mc``); up to there the figures are the run's own history (linear between
updates).  Beyond it each cup node goes on at its last update's rates: its wear depth
grows linearly at the last per-cycle increment, and its creep follows the creep law
from its current strain at the last update's duty-rule stress (the strain-hardening
continuation of :mod:`hipdyn.wear.creep`, which slows as t^m).  The penetration at a
time is the deepest node's wear + creep then, plus the head's linear wear.  Held rates
assume the geometry has settled by the end of the simulated horizon: the creep's
relaxation of the pressure and the wear's conformity after that are not followed.

**The split into creep and wear** follows the penetration as it grows
(:class:`hipdyn.wear.schedule.PenetrationSplit`, the same rule as the run's history
rows): each rise of the penetration is shared between creep and wear as the two grow
at the node that is deepest at the end of the rise, and the shares are summed through
the simulated updates and on from the end of the simulation.  Both parts then only
grow (neither mechanism recovers) and they sum to the total.  Reading both parts off
the deepest node instead lets the creep part fall when the deepest point moves from a
crept node to a more worn and less crept one: the linearly growing wear overtakes the
slowing creep at another node (the 10-year projection of ``mop-uhmwpe`` at mesh level
6 fell from 0.245 mm of creep at 5 years to 0.226 mm at 10 that way).

**Steady rate**: ``(P(10 y) − P(0.25 y)) / 9.75 y``, the definition of the 10-year RSA
study the issue compares with (bedding-in is then ``P(0.25 y)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hipdyn.units import CYCLES_PER_MC
from hipdyn.wear.creep import CREEP_LAWS
from hipdyn.wear.schedule import PenetrationSplit

__all__ = ["REPORT_YEARS", "WALKING_CYCLES_PER_YEAR", "Projection", "project",
           "summary_keys"]

#: gait cycles of walking per year of use (Kinkel et al. 2009: 6144 a day, 2.24 million a
#: year, step-activity monitors, 105 hip patients)
WALKING_CYCLES_PER_YEAR = 2.24e6
#: the years at which penetration is reported (RSA studies: 3 months, 1, 2, 5, 10 years)
REPORT_YEARS = (0.25, 1.0, 2.0, 5.0, 10.0)
#: the interval of the steady rate [years]: from bedding-in to 10 years
STEADY_FROM_YEARS, STEADY_TO_YEARS = 0.25, 10.0
UM_TO_MM = 1e-3
#: points of the projection's split between the end of the simulation and the last year
SPLIT_POINTS = 400


@dataclass
class Projection:
    """Penetration against years of use [mm], split into creep and wear.

    Attributes
    ----------
    years : (k,) years of use
    total_mm, wear_mm, creep_mm : (k,) penetration and its two parts (they sum to it)
    simulated_years : float
        Up to here the figures are simulated; beyond, extended at the last rates.
    cycles_per_year : float
    """

    years: np.ndarray
    total_mm: np.ndarray
    wear_mm: np.ndarray
    creep_mm: np.ndarray
    simulated_years: float
    cycles_per_year: float
    notes: list = field(default_factory=list)

    def at(self, years: float) -> tuple[float, float, float]:
        """(total, wear, creep) [mm] at ``years`` (linear between the points)."""
        return tuple(float(np.interp(years, self.years, v))
                     for v in (self.total_mm, self.wear_mm, self.creep_mm))

    def steady_rate(self, part: str = "total") -> float:
        """Steady penetration rate [mm/year] from 0.25 to 10 years (``part``: total, wear,
        creep)."""
        k = ("total", "wear", "creep").index(part)
        return (self.at(STEADY_TO_YEARS)[k] - self.at(STEADY_FROM_YEARS)[k]) \
            / (STEADY_TO_YEARS - STEADY_FROM_YEARS)


def _history_points(history: list[dict], cycles_per_year: float):
    """(years, total, wear, creep) [mm] of a run's history rows (0 at the start)."""
    years, total, wear, creep = [0.0], [0.0], [0.0], [0.0]
    for row in history:
        years.append(row["Mc"] * CYCLES_PER_MC / cycles_per_year)
        if "penetration_um" in row:
            t, w, c = (row[k] * UM_TO_MM for k in
                       ("penetration_um", "penetration_wear_um", "penetration_creep_um"))
        else:  # no creep: the linear wear of both surfaces
            w = (row["linear_wear_cup_um"] + row["linear_wear_head_um"]) * UM_TO_MM
            t, c = w, 0.0
        total.append(t)
        wear.append(w)
        creep.append(c)
    return [np.array(v) for v in (years, total, wear, creep)]


def project(case, head, cup, history: list[dict], last_step, creep_stress_Pa=None, *,
            cycles_per_year: float = WALKING_CYCLES_PER_YEAR, period_s: float = 1.0,
            years=REPORT_YEARS, points: int = 60) -> Projection:
    """Penetration over years from a finished run (see the module docstring).

    Parameters
    ----------
    case : hipdyn.params.Case
    head, cup : WornSurface
        The surfaces at the end of the run.
    history : list of dict
        The run's history rows (``wear_history.csv``).
    last_step : hipdyn.wear.schedule.Step
        The last update's per-cycle increments [m/cycle].
    creep_stress_Pa : (n,) or None
        The cup nodes' duty-rule stress of the last update (None: no creep).
    cycles_per_year : float
    period_s : float
        The gait period [s] (load time per cycle, for the creep).
    years : sequence of float
        Years to include beyond the history (the report points).
    points : int
        Extra points between the end of the simulation and the last year (for a curve).
    """
    hy, ht, hw, hc = _history_points(history, cycles_per_year)
    done_cycles = history[-1]["Mc"] * CYCLES_PER_MC if history else 0.0
    simulated = done_cycles / cycles_per_year
    last = max(max(years), simulated)
    ahead = np.unique(np.concatenate([
        [y for y in years if y > simulated],
        np.geomspace(max(simulated, 1e-3), last, points) if last > simulated else []]))
    ahead = ahead[ahead > simulated]
    if not len(ahead):
        return Projection(hy, ht, hw, hc, simulated, cycles_per_year, [])
    thickness = case.contact.liner_thickness_m
    law = CREEP_LAWS[case.material.cup_creep_law]
    strain = cup.creep_depth_m / thickness
    inc_cup = last_step.inc_cup_m if last_step is not None else np.zeros(len(cup.depth_m))
    inc_head = last_step.inc_head_m if last_step is not None else np.zeros(len(head.depth_m))
    head_rate = float(inc_head.max(initial=0.0))

    def fields(n_more: float):
        """(cup wear (n,), cup creep (n,), head linear wear) [m] ``n_more`` cycles on."""
        wear = cup.depth_m + inc_cup * n_more
        if creep_stress_Pa is not None:
            creep = law.advance(case.material, strain, creep_stress_Pa,
                                n_more * period_s) * thickness
        else:
            creep = cup.creep_depth_m
        return wear, creep, head.linear_m + head_rate * n_more

    # the split is summed along the way: a fine grid between the report points keeps the
    # shares of a rise during which the deepest node changes close to the continuous split
    fine = np.unique(np.concatenate([ahead, np.geomspace(
        max(simulated, 1e-3), last, SPLIT_POINTS)]))
    fine = fine[fine > simulated]
    creep0 = hc[-1] * 1e-3 if history else cup.penetration_m[1]
    total_m, wear_m, creep_m = _split(fields, fine * cycles_per_year - done_cycles, creep0)
    keep = np.isin(fine, ahead)
    notes = [f"simulated to {simulated:.3g} years ({done_cycles / CYCLES_PER_MC:.3g} Mc at "
             f"{cycles_per_year:.3g} cycles/year); beyond, wear at the last update's rate and "
             "creep by its law at the last update's stress"]
    return Projection(np.concatenate([hy, fine[keep]]),
                      np.concatenate([ht, total_m[keep] * 1e3]),
                      np.concatenate([hw, wear_m[keep] * 1e3]),
                      np.concatenate([hc, creep_m[keep] * 1e3]), simulated,
                      cycles_per_year, notes)


def _split(fields, cycles_ahead: np.ndarray, creep0_m: float):
    """Penetration [m] at ``cycles_ahead`` (increasing) and its wear and creep parts.

    ``fields(n)`` gives the cup's wear and creep depths (n,) and the head's linear wear
    ``n`` cycles after the end of the simulation.  The penetration is
    ``max(wear + creep) + head``; each rise ``ΔP`` from one point to the next is shared
    in the ratio of the creep and wear increments of the node deepest at the later point
    (the head's wear counts as wear), starting from the creep part ``creep0_m`` at the
    end of the simulation.  Both parts are non-decreasing when every node's wear and
    creep are, and they sum to the penetration.
    """
    wear, creep, head_m = fields(0.0)
    split = PenetrationSplit(wear, creep, head_m, creep0_m)
    out = np.empty((3, len(cycles_ahead)))
    for k, n in enumerate(cycles_ahead):
        out[:, k] = split.advance(*fields(float(n)))
    return out


def _year_tag(y: float) -> str:
    return f"{y:g}yr"


def summary_keys(p: Projection) -> dict:
    """``penetration_mm_<y>yr`` and its ``_creep_``/``_wear_`` parts at the report years, the
    steady rates [mm/year] and the year's cycles."""
    out = {"cycles_per_year": p.cycles_per_year, "years_simulated": p.simulated_years}
    for y in REPORT_YEARS:
        total, wear, creep = p.at(y)
        tag = _year_tag(y)
        out[f"penetration_mm_{tag}"] = total
        out[f"penetration_wear_mm_{tag}"] = wear
        out[f"penetration_creep_mm_{tag}"] = creep
    for part in ("total", "wear", "creep"):
        name = "penetration" if part == "total" else f"penetration_{part}"
        out[f"{name}_rate_mm_per_year"] = p.steady_rate(part)
    out["linear_wear_rate_um_per_year"] = p.steady_rate("wear") / UM_TO_MM
    return out
