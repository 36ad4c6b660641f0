"""Gait input on the command line and in case files: one place that turns a
name, a file or a pair of OpenSim files into a :class:`GaitCycle`.

Options (:func:`add_gait_input_arguments`)::

    --gait NAME_OR_FILE   built-in cycle (iso14242-1, ...) or a hipdyn CSV
    --angles FILE         OpenSim IK .mot / coordinates .sto
    --forces FILE         OpenSim JointReaction .sto, or an OrthoLoad-style .csv
    --side {r,l}          hip of the OpenSim files (default r)
    --body-mass KG        patient mass (for %BW)
    --window T0:T1        cut one cycle [s] out of the OpenSim trial
"""

from __future__ import annotations

import argparse
import logging
import math
import os
from pathlib import Path

from hipdyn.errors import GaitError
from hipdyn.gait.cycle import GaitCycle
from hipdyn.gait.iso14242 import BUILTIN
from hipdyn.gait.opensim import read_opensim
from hipdyn.gait.orthoload import read_orthoload_csv
from hipdyn.gait.readers import read_hipdyn_csv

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
    forces_help = ("OpenSim JointReaction .sto (hip_<side>_on_femur_<side>_in_*), or an "
                   "OrthoLoad-style .csv; needs --angles")
    if allow_angles_only:
        forces_help += "; optional here (angles alone are shown)"
    g.add_argument("--forces", metavar="FILE", help=forces_help)
    g.add_argument("--side", choices=("r", "l"), default=None,
                   help="hip of the OpenSim files: r (default) or l (mirrored into hipdyn's "
                        "right-hip frame)")
    g.add_argument("--body-mass", metavar="KG", type=float, default=None, dest="body_mass",
                   help="patient body mass [kg], for forces in %%BW and %%BW reporting")
    g.add_argument("--window", metavar="T0:T1", default=None,
                   help="cycle window in the OpenSim trial [s], e.g. heel strike to heel "
                        "strike 0.618:1.853")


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
    gait, angles, forces = (getattr(args, k, None) for k in ("gait", "angles", "forces"))
    side, window = getattr(args, "side", None), getattr(args, "window", None)
    mass = getattr(args, "body_mass", None)
    if mass is not None and not (math.isfinite(mass) and 0 < mass < 1000):
        raise GaitError(f"--body-mass {mass:g}: expected the patient's mass in kg, e.g. 72.6")
    if gait and (angles or forces):
        raise GaitError("--gait cannot be combined with --angles/--forces; give either a "
                        "gait (name or hipdyn CSV) or OpenSim files")
    if forces and not angles:
        raise GaitError(f"--forces {forces}: needs --angles FILE with the hip angles of the "
                        "same trial")
    if angles and not forces and not allow_angles_only:
        raise GaitError(f"--angles {angles}: needs --forces FILE (an OpenSim JointReaction "
                        ".sto or OrthoLoad-style .csv); a simulation needs the hip load")
    if not angles:
        for option, value in (("--side", side), ("--window", window)):
            if value is not None:
                raise GaitError(f"{option} applies to OpenSim files only; add --angles FILE "
                                "(and --forces FILE)")
        return load_gait(gait or DEFAULT_GAIT, body_mass_kg=mass)
    t_window = parse_window(window) if window is not None else None
    if forces and Path(forces).suffix.casefold() == ".csv":
        motion = read_opensim(angles, None, side=side or "r", window=t_window,
                              body_mass_kg=mass)
        return read_orthoload_csv(forces, body_mass_kg=mass, angles=motion)
    return read_opensim(angles, forces, side=side or "r", window=t_window, body_mass_kg=mass)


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
