"""Gait input on the command line and in case files: one place that turns a
name, a file or a pair of OpenSim files into a :class:`GaitCycle`.

Options (:func:`add_gait_input_arguments`)::

    --gait NAME_OR_FILE   built-in cycle (iso14242-1, ...) or a hipdyn CSV
    --angles FILE         OpenSim IK .mot / coordinates .sto
    --forces FILE         OpenSim JointReaction .sto, an OrthoLoad-style .csv, or
                          "generic" (hipdyn.gait.generic: angles-only trials)
    --side {r,l}          hip of the OpenSim files (default r)
    --body-mass KG        patient mass (for %BW)
    --window T0:T1|auto   cut one cycle [s] out of the OpenSim trial, or find every
                          stride and average them (auto)
    --grf FILE            heel strikes for auto from an OpenSim GRF .mot
    --grf-column NAME     the foot's vertical force column in that file
    --stride N            one stride of auto instead of the mean
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import GaitCycle, GaitTrial, plausible_body_mass
from hipdyn.gait.generic import (
    GENERIC_FORCES,
    PEAK_BODY_WEIGHTS,
    generic_body_weight_N,
    generic_load,
    is_generic_forces,
)
from hipdyn.gait.hipdyn_csv import read_hipdyn_csv
from hipdyn.gait.iso14242 import BUILTIN
from hipdyn.gait.opensim import read_opensim_trial
from hipdyn.gait.orthoload import hipdyn_to_orthoload, read_orthoload_csv
from hipdyn.gait.orthoload_files import (
    OrthoLoadCycle,
    is_orthoload_file,
    orthoload_load_cycle,
    pair_with_angles,
    read_orthoload_trial_csv,
)
from hipdyn.gait.seam import SeamBlend
from hipdyn.gait.strides import StrideSet, find_strides

log = logging.getLogger("hipdyn")

DEFAULT_GAIT = "iso14242-1"
_OPENSIM_SUFFIXES = (".mot", ".sto")


def add_gait_input_arguments(parser: argparse.ArgumentParser, *,
                             allow_angles_only: bool = False) -> None:
    """Add the gait input options to ``parser`` (an argument group "gait input").

    Parameters
    ----------
    parser : argparse.ArgumentParser
    allow_angles_only : bool
        Whether ``--angles`` may come without ``--forces`` (``gait show``);
        only changes the help text, :func:`gait_from_args` enforces it.
    """
    g = parser.add_argument_group("gait input", "default: the built-in " + DEFAULT_GAIT)
    g.add_argument("--gait", metavar="NAME_OR_FILE",
                   help=f"built-in cycle ({', '.join(BUILTIN)}) or a hipdyn gait CSV")
    g.add_argument("--angles", metavar="FILE",
                   help="OpenSim IK .mot or coordinates .sto (hip_flexion_<side>, ...)")
    forces_help = ("OpenSim JointReaction .sto (hip_<side>_on_femur_<side>_in_*), an "
                   "OrthoLoad-style .csv, or 'generic' (a walking load of "
                   f"{PEAK_BODY_WEIGHTS:g} × body weight, not measured; needs --body-mass); "
                   "needs --angles")
    if allow_angles_only:
        forces_help += "; optional here (angles alone are shown)"
    g.add_argument("--forces", metavar="FILE", help=forces_help)
    g.add_argument("--side", choices=("r", "l"), default=None,
                   help="hip of the OpenSim files: r (default) or l (mirrored into hipdyn's "
                        "right-hip frame)")
    g.add_argument("--body-mass", metavar="KG", type=float, default=None, dest="body_mass",
                   help="patient body mass [kg], for forces in %%BW and %%BW reporting")
    g.add_argument("--window", metavar="T0:T1|auto", default=None,
                   help="cycle window in the OpenSim trial [s], e.g. heel strike to heel "
                        "strike 0.618:1.853; 'auto' finds every stride (from --grf, else from "
                        "hip flexion maxima) and averages them into one mean cycle")
    g.add_argument("--grf", metavar="FILE", default=None,
                   help="OpenSim ground reaction .mot whose heel strikes mark the strides "
                        "(implies --window auto)")
    g.add_argument("--grf-column", metavar="NAME", default=None, dest="grf_column",
                   help="vertical force column of the hip's foot in --grf (default "
                        "ground_force_vy for r, 1_ground_force_vy for l)")
    g.add_argument("--stride", metavar="N", type=int, default=None,
                   help="use stride N (1, 2, ...) of --window auto instead of the mean")


def parse_window(text: str, option: str = "--window") -> tuple[float, float]:
    """``"T0:T1"`` → (T0, T1) [s], with T0 < T1."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        t0, t1 = float(parts[0]), float(parts[1])
    except ValueError:
        raise GaitError(f"{option} {text!r}: expected T0:T1 in seconds, e.g. 0.618:1.853") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise GaitError(f"{option} {text!r}: need finite T0 < T1 in seconds, e.g. 0.618:1.853")
    return t0, t1


@dataclass
class PreparedGait:
    """A gait cycle and what was done to make it (for ``gait show`` and logs).

    Attributes
    ----------
    cycle : GaitCycle
        The periodic cycle to simulate.
    blend : SeamBlend or None
        The seam blend of a cycle cut from a trial (None for a cycle file).
    strides : StrideSet or None
        The strides found by ``--window auto``.
    sd : numpy.ndarray or None, shape (n, 6)
        Stride-to-stride standard deviation of the mean cycle (rad, N) at its
        samples; None unless the cycle is a mean of strides.
    stride : int or None
        The stride picked by ``--stride N``.
    has_force : bool
        Whether the input held a force (``gait show`` accepts angles alone).
    blended : {"all", "angles", "force"}
        Which channels come from the recording that ``blend``, ``strides`` and
        ``sd`` describe (OrthoLoad loads pair a load recording with angles from
        elsewhere).
    """

    cycle: GaitCycle
    blend: SeamBlend | None = None
    strides: StrideSet | None = None
    sd: np.ndarray | None = None
    stride: int | None = None
    has_force: bool = True
    blended: str = "all"


def gait_from_args(args: argparse.Namespace, *, allow_angles_only: bool = False) -> GaitCycle:
    """The gait cycle the options in ``args`` ask for.

    Parameters
    ----------
    args : argparse.Namespace
        With the attributes :func:`add_gait_input_arguments` adds (missing ones
        count as not given).
    allow_angles_only : bool
        Accept ``--angles`` without ``--forces`` (force zero).

    Returns
    -------
    GaitCycle
        The built-in ``iso14242-1`` when no gait option is given.
    """
    return prepare_gait(args, allow_angles_only=allow_angles_only).cycle


def prepare_gait(args, *, allow_angles_only: bool = False) -> PreparedGait:
    """As :func:`gait_from_args`, with the strides and the seam blend it used.

    ``args`` is any object with the attributes of :func:`add_gait_input_arguments`
    (an argparse namespace, or :func:`case_gait_options` of a case).
    """
    gait, angles, forces = (getattr(args, k, None) for k in ("gait", "angles", "forces"))
    side, window = getattr(args, "side", None), getattr(args, "window", None)
    grf, stride = getattr(args, "grf", None), getattr(args, "stride", None)
    grf_col = getattr(args, "grf_column", None)
    mass = checked_cli_mass(getattr(args, "body_mass", None))
    if gait is not None and not str(gait).strip():
        # an empty name must not fall back to the built-in cycle (as [gait] name = "")
        raise GaitError(f"--gait '': names no gait; give a built-in name ({', '.join(BUILTIN)})"
                        " or the path of a hipdyn gait CSV (leave --gait out for the default "
                        f"{DEFAULT_GAIT})")
    if gait and (angles or forces):
        raise GaitError("--gait cannot be combined with --angles/--forces; give either a "
                        "gait (name or hipdyn CSV) or OpenSim files")
    if forces and is_generic_forces(forces):
        return _generic_input(angles, side or "r", _window_choice(window, grf, grf_col, stride),
                              grf, grf_col, stride, mass)
    if forces and is_orthoload_file(forces):
        return _orthoload_input(forces, angles, side or "r",
                                _window_choice(window, grf, grf_col, stride), grf, grf_col,
                                stride, mass)
    one_cycle_angles = not angles or angles in BUILTIN or \
        Path(angles).suffix.casefold() == ".csv"
    if forces and Path(forces).suffix.casefold() == ".csv" and one_cycle_angles:
        # an OrthoLoad-style load of one cycle: with its own angle columns, the angles of one
        # cycle (a built-in name or a hipdyn gait CSV) matched by phase, or none (zero
        # angles, warned); the window options cut OpenSim trials only
        for option, value in (("--side", side), ("--window", window), ("--grf", grf),
                              ("--grf-column", grf_col), ("--stride", stride)):
            if value is not None:
                raise GaitError(f"{option} applies to OpenSim angle trials; --forces {forces} "
                                "is one cycle of load (drop it, or give --angles ik.mot)")
        motion = load_gait(angles, body_mass_kg=mass) if angles else None
        return PreparedGait(read_orthoload_csv(forces, body_mass_kg=mass, angles=motion))
    if forces and not angles:
        raise GaitError(f"--forces {forces}: needs --angles FILE with the hip angles of the "
                        "same trial")
    if angles and not forces and not allow_angles_only:
        raise GaitError(f"--angles {angles}: needs --forces FILE (an OpenSim JointReaction "
                        ".sto or OrthoLoad-style .csv); a simulation needs the hip load; without "
                        f"one, '--forces {GENERIC_FORCES} --body-mass KG' runs a generic walking "
                        f"load of {PEAK_BODY_WEIGHTS:g} × body weight (docs/gait_input.md)")
    if not angles:
        for option, value in (("--side", side), ("--window", window), ("--grf", grf),
                              ("--grf-column", grf_col), ("--stride", stride)):
            if value is not None:
                raise GaitError(f"{option} applies to OpenSim files only; add --angles FILE "
                                "(and --forces FILE)")
        return PreparedGait(load_gait(gait or DEFAULT_GAIT, body_mass_kg=mass))
    auto, t_window = _window_choice(window, grf, grf_col, stride)
    side = side or "r"
    if forces and Path(forces).suffix.casefold() == ".csv":
        motion = read_opensim_trial(angles, None, side=side, body_mass_kg=mass)
        picked = _select(motion, auto, t_window, grf, grf_col, stride, side)
        cycle = read_orthoload_csv(forces, body_mass_kg=mass, angles=picked.cycle)
        return dataclasses.replace(picked, cycle=cycle, sd=None, blended="angles")
    trial = read_opensim_trial(angles, forces, side=side, body_mass_kg=mass)
    picked = _select(trial, auto, t_window, grf, grf_col, stride, side)
    picked.has_force = bool(forces)
    return picked


def _window_choice(window, grf, grf_col, stride) -> tuple[bool, tuple[float, float] | None]:
    """(auto, (T0, T1) or None) from --window/--grf/--stride; --grf and --stride imply auto."""
    text = None if window is None else str(window).strip()
    auto = text is not None and text.casefold() == "auto"
    if stride is not None and (isinstance(stride, bool) or not isinstance(stride, int)
                               or stride < 1):
        raise GaitError(f"--stride {stride}: expected a stride number 1, 2, ... (leave "
                        "--stride out to average all strides; in a case file gait.stride = 0 "
                        "says the same)")
    if text is not None and not auto:
        if grf is not None or stride is not None or grf_col is not None:
            option = "--grf" if grf is not None else ("--stride" if stride is not None
                                                      else "--grf-column")
            raise GaitError(f"{option} goes with --window auto (strides found automatically), "
                            f"not with --window {text}; drop one of them")
        return False, parse_window(text)
    if grf_col is not None and grf is None:
        raise GaitError(f"--grf-column {grf_col}: needs --grf FILE (the ground reaction file)")
    return auto or grf is not None or stride is not None, None


def _select(trial: GaitTrial, auto: bool, window, grf, grf_col, stride, side,
            events=None) -> PreparedGait:
    """The cycle of ``trial``: a mean of strides, one stride, a window, or all of it."""
    if not auto:
        t0, t1 = window if window is not None else (None, None)
        cycle, blend = trial.to_cycle_with_blend(t0, t1)
        return PreparedGait(cycle, blend)
    strides = find_strides(trial, grf, side, grf_col, events=events)
    if stride is not None:
        cycle, blend = strides.stride_cycle(stride)
        return PreparedGait(cycle, blend, strides, stride=stride)
    cycle, blend, sd = strides.mean_cycle()
    return PreparedGait(cycle, blend, strides, sd)


def _generic_input(angles, side, choice, grf, grf_col, stride, mass) -> PreparedGait:
    """An OpenSim angles trial with the generic walking load (:mod:`hipdyn.gait.generic`)."""
    if not angles:
        raise GaitError(f"--forces {GENERIC_FORCES}: needs --angles FILE (an OpenSim IK .mot "
                        "or coordinates .sto); the generic load has no motion of its own")
    if angles in BUILTIN or Path(angles).suffix.casefold() not in _OPENSIM_SUFFIXES:
        raise GaitError(f"--forces {GENERIC_FORCES}: --angles {angles} is not an OpenSim "
                        ".mot/.sto trial; a built-in or hipdyn gait CSV has its own load: give "
                        "it as --gait instead")
    generic_body_weight_N(mass)            # refuse a missing mass before reading files
    auto, t_window = choice
    trial = read_opensim_trial(angles, None, side=side, body_mass_kg=mass)
    picked = _select(trial, auto, t_window, grf, grf_col, stride, side)
    sd = None
    if picked.sd is not None:
        sd = picked.sd.copy()
        sd[:, 3:] = np.nan                 # the load is not the trial's
    return dataclasses.replace(picked, cycle=generic_load(picked.cycle, mass), sd=sd,
                               blended="angles")


def _orthoload_input(forces, angles, side, choice, grf, grf_col, stride, mass) -> PreparedGait:
    """OrthoLoad's own files (.xlsx, .HIP, trial CSV) with angles from ``angles``.

    Angles: none → the built-in ISO 14242-1 cycle; a built-in name or hipdyn CSV → that
    cycle; an OpenSim file → its cycle (window options apply to it).  With a trial CSV the
    window options cut the load trial instead (its force plate gives the strides).
    """
    auto, t_window = choice
    is_trial = Path(forces).suffix.casefold() == ".csv"
    opensim_angles = angles is not None and angles not in BUILTIN and \
        Path(angles).suffix.casefold() in _OPENSIM_SUFFIXES
    if is_trial and opensim_angles:
        raise GaitError(f"--angles {angles}: with an OrthoLoad trial CSV (--forces {forces}) "
                        "the window options cut the load trial; give the angles as one cycle "
                        "(a built-in name or a hipdyn gait CSV)")
    if grf is not None and not opensim_angles:
        raise GaitError(f"--grf {grf}: applies to an OpenSim angles trial; OrthoLoad files "
                        "bring their own cycle (a trial CSV its force plate)")
    picked = PreparedGait(load_gait(DEFAULT_GAIT))
    label = f"built-in {DEFAULT_GAIT} cycle (no --angles given)"
    if angles is None:
        log.warning("%s: OrthoLoad records no hip angles and no --angles was given: using the "
                    "%s", forces, label)
    elif opensim_angles:
        trial = read_opensim_trial(angles, None, side=side, body_mass_kg=mass)
        picked = _select(trial, auto, t_window, grf, grf_col, stride, side)
        picked.blended = "angles"
        label = f"OpenSim {angles} ({picked.cycle.name})"
    else:
        if auto or t_window is not None:
            raise GaitError(f"--window/--stride: --angles {angles} is one cycle already and "
                            f"--forces {forces} holds one; drop the window options")
        picked = PreparedGait(load_gait(angles))
        label = f"{angles} cycle"
    if not is_trial:
        loads = orthoload_load_cycle(forces)
        cycle = pair_with_angles(loads, picked.cycle, label, mass)
        return dataclasses.replace(picked, cycle=cycle, sd=None)
    olt = read_orthoload_trial_csv(forces)
    motion = picked.cycle
    if not auto and t_window is None:
        auto = True                       # a trial is no cycle: strides by default
    if auto and olt.heel_strikes_s is None:
        raise GaitError(f"{forces}: no force-plate column ('plate'/'FP' ... Fz) to find the "
                        "strides; give the cycle by hand (--window T0:T1)")
    events = (None if not auto else
              (olt.heel_strikes_s, f"heel strikes from the force plate of {Path(forces).name}",
               "its force plate"))
    load_pick = _select(olt.trial, auto, t_window, None, None, stride, side, events)
    fc = load_pick.cycle
    loads = OrthoLoadCycle(fc.time_s / fc.period_s, hipdyn_to_orthoload(fc.force_N),
                           fc.period_s, olt.body_weight_N, fc.name, fc.source)
    cycle = pair_with_angles(loads, motion, label, mass)
    sd = None
    if load_pick.sd is not None:
        sd = load_pick.sd.copy()
        sd[:, :3] = np.nan                # the angles are not the load trial's
    return dataclasses.replace(load_pick, cycle=cycle, sd=sd, blended="force")


# -- case files ---------------------------------------------------------------------

#: [gait] keys of a case that select OpenSim input (hipdyn.params.GaitInput)
CASE_OPENSIM_KEYS = ("angles", "forces", "side", "window", "grf", "grf_column", "stride")


def case_gait_options(gait_section, root: str | os.PathLike | None = None,
                      body_mass_kg: float | None = None) -> argparse.Namespace:
    """The gait options a case's ``[gait]`` section stands for.

    Parameters
    ----------
    gait_section : hipdyn.params.GaitInput
        ``name``/``file`` (a cycle) or ``angles``/``forces`` (OpenSim or
        OrthoLoad files) with ``side``, ``window`` (``"T0:T1"`` or ``"auto"``),
        ``grf``, ``grf_column`` and ``stride`` (0 = mean of all strides).
    root : path-like, optional
        Folder that relative file names are relative to (the case file's).
    body_mass_kg : float, optional
        Patient mass [kg] given on the command line.

    Returns
    -------
    argparse.Namespace
        For :func:`prepare_gait`.
    """
    g = gait_section

    def path(value: str) -> str | None:
        if not value:
            return None
        if root is not None and not Path(value).is_absolute() and value not in BUILTIN \
                and not is_generic_forces(value):
            return str(Path(root) / value)
        return value

    values = {k: getattr(g, k, "") for k in CASE_OPENSIM_KEYS}
    if not values["angles"] and not str(g.file).strip() and not str(g.name).strip():
        # an empty name must not fall back to the built-in cycle: it names no gait
        raise GaitError(f"gait.name = {g.name!r} names no gait; give a built-in name "
                        f"({', '.join(BUILTIN)}), gait.file = \"cycle.csv\" or gait.angles "
                        f"(drop gait.name for the default {DEFAULT_GAIT})")
    if not values["angles"]:
        given = [f"gait.{k}" for k, v in values.items() if v not in ("", 0, None)]
        if given:
            raise GaitError(f"{given[0]} applies to OpenSim files only; add "
                            "gait.angles = \"ik.mot\" (and gait.forces)")
        return argparse.Namespace(gait=path(g.file) or g.name or DEFAULT_GAIT,
                                  body_mass=body_mass_kg)
    if g.file:
        raise GaitError("gait.file and gait.angles exclude each other; give a gait CSV or "
                        "OpenSim files")
    return argparse.Namespace(
        gait=None, angles=path(values["angles"]), forces=path(values["forces"]),
        side=values["side"] or None, window=values["window"] or None,
        grf=path(values["grf"]), grf_column=values["grf_column"] or None,
        stride=values["stride"] or None, body_mass=body_mass_kg)


def gait_for_run(args: argparse.Namespace, case) -> tuple[GaitCycle, object]:
    """The gait of ``hipdyn run`` (command-line gait options win over the case's [gait]).

    Parameters
    ----------
    args : argparse.Namespace
        ``hipdyn run`` arguments (``case`` is the case file path or None).
    case : hipdyn.params.Case

    Returns
    -------
    gait : GaitCycle
    case : hipdyn.params.Case
        With ``gait.period_s`` set to the gait's period.
    """
    options = ("gait", "angles", "forces", "side", "window", "grf", "grf_column", "stride")
    mass = run_body_mass(args, case)
    if any(getattr(args, k, None) is not None for k in options):
        gait = gait_from_args(argparse.Namespace(**{**vars(args), "body_mass": mass}))
        # record the command-line gait in the case (case.toml of the results)
        given = {k: getattr(args, k, None) for k in CASE_OPENSIM_KEYS}
        for k in ("angles", "forces", "grf"):
            if given[k] and given[k] not in BUILTIN and not is_generic_forces(given[k]):
                given[k] = str(Path(given[k]).resolve())
        record = {k: (v if v is not None else ("" if k != "stride" else 0))
                  for k, v in given.items()}
        return gait, case.replace(gait={"name": args.gait or "", "file": "",
                                        "period_s": gait.period_s, **record,
                                        "body_mass_kg": gait.body_mass_kg or 0.0})
    case_file = getattr(args, "case", None)
    root = Path(case_file).resolve().parent if case_file else None
    gait = gait_for_case(case, root, mass, where=case_file)
    return gait, case.replace(gait={"period_s": gait.period_s,
                                    "body_mass_kg": gait.body_mass_kg or 0.0})


def run_body_mass(args: argparse.Namespace, case) -> float | None:
    """The patient's mass of a run [kg]: ``--body-mass``, else the case's
    (:func:`case_body_mass`)."""
    cli = checked_cli_mass(getattr(args, "body_mass", None))
    return cli if cli is not None else case_body_mass(case.gait, getattr(args, "case", None))


def checked_cli_mass(mass: float | None) -> float | None:
    """``--body-mass`` as given, refused by its option name unless a plausible mass."""
    if mass is not None and not plausible_body_mass(mass):
        raise GaitError(f"--body-mass {mass:g}: expected the patient's mass in kg, e.g. 72.6")
    return mass


def case_body_mass(gait_section, where: str | None = None) -> float | None:
    """``gait.body_mass_kg`` of a case's ``[gait]`` [kg]; None when not given (0).

    Raises
    ------
    GaitError
        A value that is not a plausible mass, named by its key (and ``where``, the case file).
    """
    value = float(getattr(gait_section, "body_mass_kg", 0.0))
    if value == 0.0:
        return None
    if not plausible_body_mass(value):
        raise GaitError(f"{str(where) + ' [gait]: ' if where else ''}gait.body_mass_kg = "
                        f"{value:g}: expected the patient's mass in kg, e.g. 72.6 (0: not "
                        "given)")
    return value


def gait_for_case(case, root: str | os.PathLike | None = None,
                  body_mass_kg: float | None = None, where: str | None = None) -> GaitCycle:
    """The gait a case's ``[gait]`` section asks for (``hipdyn run`` and sweeps).

    A built-in cycle runs at ``gait.period_s``; a CSV or OpenSim input at its own
    period.  Relative paths are relative to ``root``.  ``where`` (the case file)
    prefixes errors about the section's keys, which name the command-line
    option of the same meaning (``gait.window`` ↔ ``--window``).  ``body_mass_kg``
    (``--body-mass``) wins over the section's ``body_mass_kg``.
    """
    g = case.gait
    if body_mass_kg is None:
        body_mass_kg = case_body_mass(g, where)
    try:
        opts = case_gait_options(g, root, body_mass_kg)
        if opts.gait is not None:
            return load_gait(opts.gait, period_s=None if g.file else g.period_s,
                             body_mass_kg=body_mass_kg)
        return prepare_gait(opts).cycle
    except GaitError as exc:
        if where is None or str(exc).startswith(str(where)):
            raise
        raise GaitError(f"{where} [gait]: {exc}") from None


def load_gait(spec: str, period_s: float | None = None, *,
              body_mass_kg: float | None = None) -> GaitCycle:
    """A built-in gait by name, or a hipdyn gait CSV by path.

    Parameters
    ----------
    spec : str
        A key of :data:`hipdyn.gait.BUILTIN` or a CSV path.
    period_s : float, optional
        Cycle duration [s]; default 1 s for built-ins, the file's own for a CSV
        (which is time-stretched when a period is given).
    body_mass_kg : float, optional
        Patient mass [kg] (for %BW).

    Returns
    -------
    GaitCycle
    """
    spec = str(spec).strip()
    if period_s is not None and not (math.isfinite(period_s) and period_s > 0):
        raise GaitError(f"gait '{spec}': period {period_s} s must be a positive number")
    if spec in BUILTIN:
        cycle = BUILTIN[spec](period_s if period_s is not None else 1.0)
        return cycle.with_body_mass(body_mass_kg) if body_mass_kg is not None else cycle
    path = Path(spec)
    if path.suffix.casefold() in _OPENSIM_SUFFIXES:
        raise GaitError(f"{spec}: an OpenSim file is not a hipdyn gait CSV; pass it as "
                        "--angles (and the JointReaction file as --forces)")
    if not spec or not (path.suffix.casefold() == ".csv" or os.path.exists(spec)):
        raise GaitError(f"gait '{spec}': neither a built-in name ({', '.join(BUILTIN)}) nor "
                        "a CSV file; give one of those names or the path of a hipdyn gait CSV")
    return read_hipdyn_csv(path, period_s=period_s, body_mass_kg=body_mass_kg)
