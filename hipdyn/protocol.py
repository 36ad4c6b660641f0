"""Activity protocols: a year of walking, stairs, sitting down and standing up on one implant.

A protocol is a case file (every section of a case, the base of all
activities) with a ``[protocol]`` table and ``[[activities]]``::

    [protocol]
    years = 2                      # horizon [years of use]
    updates_per_year = 2           # geometry updates per year (default 1)
    cycles_per_year = 1.2e6        # optional: total, for activities given as a fraction

    [[activities]]
    name = "walking"
    gait = "iso14242-1"            # or file / angles, forces, window, grf, ... as in [gait]
    cycles_per_year = 1.09e6

    [[activities]]
    name = "standing up"
    forces = "StandUp_H3.xlsx"     # OrthoLoad workbook, angles from ...
    angles = "iso14242-1"
    fraction = 0.01                # of [protocol] cycles_per_year

Every activity runs through :class:`hipdyn.runner.CaseRunner` on the **same**
head and cup surfaces: each geometry update of the protocol runs every activity
once, in the order given, for its share of that update's cycles
(``cycles_per_year / updates_per_year``), so the worn geometry each activity
sees is updated in proportion to the cycles of all of them.  Each activity's
per-cycle wear is measured on the geometry it finds (warm-up and measured
cycles as in ``[wear]`` and ``[run]``).  The result directory holds one folder
per activity (its last update's ``hipdyn run`` output) and ``summary.json``
with, per activity and in total, volumetric wear per year and per Mc, the total linear
wear per year, and the head's **penetration** into the cup (creep + wear, as
radiostereometric studies measure it): at the end, at each clinical report year within
the horizon (``penetration_mm_<y>yr`` and its ``_wear_``/``_creep_`` parts, linear
between the protocol's points) and as a rate over the last year, with one row per
activity run in ``penetration.csv``.  Its split into creep and wear is summed as the
penetration grows (:class:`hipdyn.wear.schedule.PenetrationSplit`).  All gait inputs
are read before anything runs, so a bad activity stops the protocol with one line and
nothing written.
"""

from __future__ import annotations

import argparse
import logging
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hipdyn.errors import CaseError, HipdynError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.params import Case, GaitInput, case_from_dict, read_toml
from hipdyn.penetration import REPORT_YEARS
from hipdyn.results import STATE_COMPLETE, STATE_RUNNING, SUMMARY_FILE, wear_field_file
from hipdyn.units import CYCLES_PER_MC, M3_TO_MM3, M_TO_MM, M_TO_UM
from hipdyn.wear.schedule import PenetrationSplit

log = logging.getLogger("hipdyn")

PROTOCOL_KEYS = ("name", "years", "updates_per_year", "cycles_per_year")
#: keys of an activity besides those of a case's [gait] section
ACTIVITY_KEYS = ("name", "cycles_per_year", "fraction", "gait")
#: most activity runs a protocol may need (activities × years × updates per year)
MAX_ACTIVITY_RUNS = 10_000
#: the protocol's penetration after each activity run (years of use, creep and wear parts)
PENETRATION_FILE = "penetration.csv"
PENETRATION_COLUMNS = ("penetration_mm", "penetration_wear_mm", "penetration_creep_mm")


@dataclass(frozen=True)
class Activity:
    """One activity of a protocol.

    Attributes
    ----------
    name : str
        Label; also the folder name of its results (made file-safe).
    cycles_per_year : float
        Gait cycles of this activity per year of use.
    gait : GaitInput
        Its gait input, as a case's ``[gait]`` section.
    """

    name: str
    cycles_per_year: float
    gait: GaitInput


@dataclass(frozen=True)
class Protocol:
    """A base case, its activities and the horizon.

    Attributes
    ----------
    case : Case
        The base case (geometry, material, contact, wear settings ...).
    activities : tuple of Activity
    years : float
        Years of use to predict.
    updates_per_year : int
        Geometry updates per year; each runs every activity once.
    root : Path or None
        Folder of the protocol file (relative gait paths).
    name : str
    """

    case: Case
    activities: tuple[Activity, ...]
    years: float
    updates_per_year: int
    root: Path | None
    name: str = "protocol"

    @property
    def updates(self) -> int:
        """Geometry updates of the whole horizon."""
        return max(1, math.ceil(self.years * self.updates_per_year - 1e-9))

    @property
    def cycles_per_year(self) -> float:
        """All activities' cycles per year."""
        return sum(a.cycles_per_year for a in self.activities)


def is_protocol(data: dict) -> bool:
    """Whether a parsed TOML file is a protocol (it has ``[[activities]]`` or ``[protocol]``)."""
    return "activities" in data or "protocol" in data


def protocol_from_dict(data: dict[str, Any], where: str = "protocol",
                       root: str | Path | None = None) -> Protocol:
    """Build a :class:`Protocol` from a parsed TOML dict (see the module docstring).

    Raises
    ------
    CaseError
        One line naming ``where``, the activity and the key: no activities, a
        negative or missing number of cycles, unknown keys, ...
    """
    data = dict(data)
    head = data.pop("protocol", {})
    acts = data.pop("activities", None)
    if not isinstance(head, dict):
        raise CaseError(f"{where}: [protocol] must be a table (years = ..., updates_per_year = "
                        "...)")
    for key in head:
        if key not in PROTOCOL_KEYS:
            raise CaseError(f"{where}: unknown key '{key}' in [protocol]; known: "
                            f"{', '.join(PROTOCOL_KEYS)}")
    if not acts:
        raise CaseError(f"{where}: no activities; add at least one [[activities]] table with "
                        "name, a gait input and cycles_per_year")
    if not isinstance(acts, list) or not all(isinstance(a, dict) for a in acts):
        raise CaseError(f"{where}: 'activities' must be [[activities]] tables")
    if "gait" in data:
        raise CaseError(f"{where}: a protocol's gait belongs to its activities; move [gait] "
                        "into the [[activities]] tables")
    case = case_from_dict(data, where)
    years = _positive(head.get("years", 1.0), f"{where}: protocol.years", "years of use, e.g. 1")
    per_year = head.get("updates_per_year", 1)
    if isinstance(per_year, bool) or not isinstance(per_year, int) or per_year < 1:
        raise CaseError(f"{where}: protocol.updates_per_year = {per_year!r}: expected a whole "
                        "number >= 1")
    total = head.get("cycles_per_year")
    if total is not None:
        total = _positive(total, f"{where}: protocol.cycles_per_year", "cycles per year")
    activities = []
    names: set[str] = set()
    for k, raw in enumerate(acts, start=1):
        activity = _activity(raw, k, where, total)
        if activity.name in names:
            raise CaseError(f"{where}: activity {k} '{activity.name}': the name is used twice; "
                            "give every activity its own name")
        names.add(activity.name)
        activities.append(activity)
    shares = sum(float(a.get("fraction", 0.0)) for a in acts if isinstance(a, dict)
                 and isinstance(a.get("fraction"), (int, float)))
    if shares > 1.0 + 1e-9:
        raise CaseError(f"{where}: the activities' fractions add up to {shares:.4g} of "
                        "protocol.cycles_per_year; shares of one total cannot exceed 1 — lower "
                        "them, or give an activity its own cycles_per_year")
    proto = Protocol(case, tuple(activities), years, per_year,
                     Path(root) if root is not None else None,
                     str(head.get("name", "protocol")))
    runs = proto.updates * len(activities)
    if runs > MAX_ACTIVITY_RUNS:
        raise CaseError(f"{where}: {runs} activity runs ({len(activities)} activities × "
                        f"{proto.updates} updates); lower protocol.updates_per_year")
    return proto


def _positive(value, where: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value > 0):
        raise CaseError(f"{where} = {value!r}: expected a positive number ({what})")
    return float(value)


def _activity(raw: dict, k: int, where: str, total: float | None) -> Activity:
    name = raw.get("name")
    label = f"{where}: activity {k}" + (f" '{name}'" if isinstance(name, str) else "")
    if not isinstance(name, str) or not name.strip():
        raise CaseError(f"{label}: no name; add name = \"walking\" (or another label)")
    gait_keys = {f.name for f in GaitInput.__dataclass_fields__.values()}
    for key in raw:
        if key not in ACTIVITY_KEYS and key not in gait_keys:
            raise CaseError(f"{label}: unknown key '{key}'; an activity has name, "
                            "cycles_per_year or fraction, and gait keys (gait, file, angles, "
                            "forces, side, window, grf, grf_column, stride, period_s)")
    has_cycles, has_fraction = "cycles_per_year" in raw, "fraction" in raw
    if has_cycles == has_fraction:
        raise CaseError(f"{label}: give exactly one of cycles_per_year and fraction")
    if has_cycles:
        cycles = raw["cycles_per_year"]
        if isinstance(cycles, bool) or not isinstance(cycles, (int, float)) or not (
                math.isfinite(cycles) and cycles > 0):
            raise CaseError(f"{label}: cycles_per_year = {cycles!r}: expected a positive number "
                            "of gait cycles per year (e.g. 1.09e6 for walking)")
    else:
        frac = raw["fraction"]
        if total is None:
            raise CaseError(f"{label}: fraction needs [protocol] cycles_per_year (the total)")
        if isinstance(frac, bool) or not isinstance(frac, (int, float)) or not 0 < frac <= 1:
            raise CaseError(f"{label}: fraction = {frac!r}: expected a share in (0, 1]")
        cycles = frac * total
    # an activity's 'name' is its label; a built-in gait is named by 'gait'
    gait = {k: v for k, v in raw.items() if k in gait_keys and k != "name"}
    spec = raw.get("gait")
    inputs = [k for k in ("gait", "file", "angles", "forces") if raw.get(k) not in (None, "")]
    if "gait" in inputs and len(inputs) > 1:
        raise CaseError(f"{label}: both {' and '.join(inputs)}: one gait input per activity; "
                        "keep gait = NAME for a built-in cycle or file/angles/forces for files")
    if spec is not None:
        if not isinstance(spec, str):
            raise CaseError(f"{label}: gait = {spec!r}: expected a built-in name or a CSV path")
        from hipdyn.gait import BUILTIN

        gait.update(name=spec, file="") if spec in BUILTIN else gait.update(file=spec)
    try:
        section = case_from_dict({"gait": gait}, label).gait
    except CaseError as exc:
        raise CaseError(str(exc)) from None
    if not (section.file or section.angles or section.forces or spec):
        raise CaseError(f"{label}: no gait input; add gait = \"iso14242-1\", file = "
                        "\"cycle.csv\" or angles/forces files")
    return Activity(name.strip(), float(cycles), section)


def load_protocol(path: str | Path) -> Protocol:
    """Read a protocol TOML file (module docstring)."""
    _, data = read_toml(path, "protocol")
    if not is_protocol(data):
        raise CaseError(f"{path}: no [[activities]]; a protocol lists its activities (or use "
                        "'hipdyn run' for a single case)")
    return protocol_from_dict(data, str(path), Path(path).resolve().parent)


# -- running -------------------------------------------------------------------------


def _gaits(proto: Protocol) -> list[GaitCycle]:
    """Every activity's gait, read up front (a bad file stops before anything runs)."""
    from hipdyn.gait.options import gait_for_case

    out = []
    for k, a in enumerate(proto.activities, start=1):
        try:
            out.append(gait_for_case(proto.case.replace(gait=_gait_dict(a.gait)), proto.root))
        except HipdynError as exc:
            raise type(exc)(f"activity {k} '{a.name}': {exc}") from None
    return out


def _gait_dict(g: GaitInput) -> dict:
    return {f: getattr(g, f) for f in GaitInput.__dataclass_fields__}


def _folder(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "activity"


def run_protocol(proto: Protocol, out_dir: str | Path, *, progress: bool = False,
                 force: bool = False) -> dict:
    """Run every activity on shared surfaces for ``proto.years``; return the summary.

    ``out_dir`` follows the rules of a result directory (:mod:`hipdyn.resultdir`): locked
    while the protocol runs, refused when it holds a run unless ``force``, ``status.json``
    running until the protocol's summary is written; each activity's folder is a run
    directory of its own.

    Returns
    -------
    dict
        ``activities``: per activity ``cycles_per_year``, ``volumetric_wear_total_mm3_per_year``,
        ``..._head_/_cup_mm3_per_year``, ``volumetric_wear_total_mm3_per_Mc``,
        ``share_of_wear``; and in total ``volumetric_wear_total_mm3_per_year``,
        ``linear_wear_cup_um_per_year``, ``linear_wear_head_um_per_year``,
        ``volumetric_wear_total_mm3_per_Mc`` (per million cycles of all activities).
    """
    from hipdyn.resultdir import ResultDir

    if not proto.case.wear.enabled:
        raise CaseError("protocol: wear.enabled = false; a protocol predicts wear per year")
    gaits = _gaits(proto)
    folder = ResultDir(out_dir).open_new(force=force)
    try:
        folder.set_state(STATE_RUNNING, update=0, updates=proto.updates, protocol=True)
        summary = _run_activities(proto, gaits, folder, progress, force)
    except BaseException as exc:
        folder.mark_failed(str(exc) if isinstance(exc, HipdynError)
                           else f"{type(exc).__name__}: {exc}")
        raise
    finally:
        folder.release()
    return summary


def _run_activities(proto: Protocol, gaits: list, folder, progress: bool, force: bool) -> dict:
    from hipdyn.runner import CaseRunner
    from hipdyn.wear.surface import surfaces_for

    out = folder.path
    head, cup = surfaces_for(proto.case)
    step_years = proto.years / proto.updates
    gained = {a.name: np.zeros(2) for a in proto.activities}    # head, cup volume [m³]
    runs = {}
    # the head's penetration into the cup (creep + wear) after every activity's share, its
    # two parts summed along the way (the rule of a run's history rows)
    split = PenetrationSplit(cup.depth_m, cup.creep_depth_m, head.linear_m)
    track = [{"update": 0, "activity": "", "years": 0.0, "penetration_mm": 0.0,
              "penetration_wear_mm": 0.0, "penetration_creep_mm": 0.0}]
    years = 0.0
    for u in range(proto.updates):
        for a, gait in zip(proto.activities, gaits, strict=True):
            mc = a.cycles_per_year * step_years / CYCLES_PER_MC
            case = proto.case.replace(gait={**_gait_dict(a.gait), "period_s": gait.period_s},
                                      wear={"horizon_Mc": mc, "update_interval_Mc": mc})
            # the activity folders are the protocol's own: each update replaces the last
            runner = CaseRunner(case, gait, out / _folder(a.name), progress=progress,
                                force=u > 0 or force, surfaces=(head, cup))
            before = np.array([head.volume_m3, cup.volume_m3])
            runs[a.name] = runner.run()
            gained[a.name] += np.array([head.volume_m3, cup.volume_m3]) - before
            years += step_years * a.cycles_per_year / proto.cycles_per_year
            total, wear, creep = split.advance(cup.depth_m, cup.creep_depth_m, head.linear_m)
            track.append({"update": u + 1, "activity": a.name, "years": years,
                          "penetration_mm": total * M_TO_MM,
                          "penetration_wear_mm": wear * M_TO_MM,
                          "penetration_creep_mm": creep * M_TO_MM})
            log.info("protocol update %d/%d: %s, %.4g Mc", u + 1, proto.updates, a.name, mc)
        folder.set_state(STATE_RUNNING, update=u + 1, updates=proto.updates, protocol=True)
    total_volume = head.volume_m3 + cup.volume_m3
    total_cycles = proto.cycles_per_year * proto.years
    per_activity = {}
    for a in proto.activities:
        vh, vc = gained[a.name]
        v = vh + vc
        mc = a.cycles_per_year * proto.years / CYCLES_PER_MC
        per_activity[a.name] = {
            "cycles_per_year": a.cycles_per_year,
            "gait": runs[a.name]["gait"],
            "volumetric_wear_head_mm3_per_year": vh * M3_TO_MM3 / proto.years,
            "volumetric_wear_cup_mm3_per_year": vc * M3_TO_MM3 / proto.years,
            "volumetric_wear_total_mm3_per_year": v * M3_TO_MM3 / proto.years,
            "volumetric_wear_total_mm3_per_Mc": v * M3_TO_MM3 / mc,
            "share_of_wear": v / total_volume if total_volume > 0 else 0.0,
            "peak_contact_force_N": runs[a.name]["peak_contact_force_N"],
            "sliding_distance_mm_per_cycle": runs[a.name]["sliding_distance_mm_per_cycle"],
        }
    summary = {
        "protocol": proto.name,
        "years": proto.years,
        "geometry_updates": proto.updates,
        "cycles_per_year": proto.cycles_per_year,
        "volumetric_wear_total_mm3_per_year": total_volume * M3_TO_MM3 / proto.years,
        "volumetric_wear_head_mm3_per_year": head.volume_m3 * M3_TO_MM3 / proto.years,
        "volumetric_wear_cup_mm3_per_year": cup.volume_m3 * M3_TO_MM3 / proto.years,
        "linear_wear_cup_um_per_year": cup.linear_m * M_TO_UM / proto.years,
        "linear_wear_head_um_per_year": head.linear_m * M_TO_UM / proto.years,
        "volumetric_wear_total_mm3_per_Mc": total_volume * M3_TO_MM3 * CYCLES_PER_MC
        / total_cycles,
        "volumetric_wear_total_mm3": total_volume * M3_TO_MM3,
        **penetration_keys(track, proto.years),
        "activities": per_activity,
    }
    for surf in (head, cup):
        folder.write_npz(wear_field_file(surf.name), directions=surf.directions,
                         vertices_m=surf.unworn_vertices_m(), faces=surf.faces,
                         areas_m2=surf.areas_m2, depth_m=surf.depth_m,
                         creep_depth_m=surf.creep_depth_m,
                         rate_m_per_year=surf.depth_m / proto.years,
                         radius_m=np.array(surf.radius_m), frame=np.array(surf.frame))
    import pandas as pd

    # one row per activity run (and the unworn start)
    folder.write_text(PENETRATION_FILE,
                      pd.DataFrame(track).to_csv(index=False, float_format="%.9g"))
    folder.write_json(SUMMARY_FILE, summary)
    folder.set_state(STATE_COMPLETE, update=proto.updates, updates=proto.updates, protocol=True)
    return summary


def penetration_keys(track: list[dict], years: float) -> dict:
    """The summary's penetration [mm]: at the end, its creep and wear parts, at each of the
    clinical report years the protocol reaches (linear between its points), and the mean
    rate over its last year (over the whole horizon when shorter)."""
    t = np.array([r["years"] for r in track])
    cols = {k: np.array([r[k] for r in track]) for k in PENETRATION_COLUMNS}
    out = {k: float(v[-1]) for k, v in cols.items()}
    for y in REPORT_YEARS:
        if y <= years * (1 + 1e-9):
            for k, v in cols.items():
                out[f"{k}_{y:g}yr"] = float(np.interp(y, t, v))
    start = max(years - 1.0, 0.0)
    p = cols["penetration_mm"]
    out["penetration_rate_mm_per_year"] = (
        float((p[-1] - np.interp(start, t, p)) / (years - start)) if years > start else 0.0)
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m hipdyn.protocol PROTOCOL.toml --out DIR``."""
    p = argparse.ArgumentParser(prog="python -m hipdyn.protocol",
                                description="Run an activity protocol (wear per year of use).")
    p.add_argument("protocol", help="PROTOCOL.toml")
    p.add_argument("--out", default="hipdyn-protocol", help="result directory")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="hipdyn: %(message)s")
    try:
        summary = run_protocol(load_protocol(args.protocol), args.out,
                               progress=sys.stderr.isatty())
    except HipdynError as exc:
        print(f"hipdyn: error: {exc}", file=sys.stderr)
        return exc.exit_code
    print_summary(summary, args.out)
    return 0


def print_summary(summary: dict, out: str | Path) -> None:
    """The protocol's totals and per-activity wear per year, for the terminal."""
    print(f"hipdyn protocol results in {out}/")
    print(f"  volumetric wear, total   {summary['volumetric_wear_total_mm3_per_year']:10.4f} "
          "mm³/year")
    print(f"  linear wear, cup         {summary['linear_wear_cup_um_per_year']:10.4f} µm/year")
    print(f"  linear wear, head        {summary['linear_wear_head_um_per_year']:10.4f} µm/year")
    print(f"  penetration (end)        {summary['penetration_mm']:10.4f} mm "
          f"(creep {summary['penetration_creep_mm']:.4f}, wear "
          f"{summary['penetration_wear_mm']:.4f})")
    for name, a in summary["activities"].items():
        print(f"  {name:<24} {a['volumetric_wear_total_mm3_per_year']:10.4f} mm³/year "
              f"({a['cycles_per_year']:.3g} cycles/year, {100 * a['share_of_wear']:.1f} %)")


if __name__ == "__main__":
    sys.exit(main())
