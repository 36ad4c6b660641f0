"""OpenSim input: IK coordinates (.mot/.sto) paired with a JointReaction .sto.

Mapping to hipdyn (docs/gait_input.md)
--------------------------------------
* Angles: ``hip_flexion_<s>``, ``hip_adduction_<s>``, ``hip_rotation_<s>``.  The
  OpenSim hip CustomJoint turns about z, then x, then y of the moving frame
  (body-fixed Z–X–Y) with pelvis and femur frames x anterior, y superior,
  z right — hipdyn's sequence and frames for a right hip, so right-hip values
  pass unchanged.  ``inDegrees=yes`` (or an old header without it) means
  degrees.
* Left hip: mirrored into hipdyn's right-hip frame by ``S = diag(1, 1, −1)``.
  OpenSim's left adduction and rotation axes are already negated (−x, −y), so
  ``S·R_left·S = Rz(flex)·Rx(add)·Ry(rot)`` with the left coordinate values
  unchanged, and every force vector becomes ``S·f`` (z → −z): lateral is +z on
  both sides.
* Force: ``hip_<s>_on_femur_<s>_in_<frame>_f{x,y,z}`` is the force on the
  femur, i.e. on the head, as hipdyn wants; ``hip_<s>_on_pelvis_in_<frame>``
  is its reaction and is negated.  Frames: ``femur_<s>`` (kept as hipdyn's
  femur frame), ``pelvis`` (pelvis frame) and ``ground``, which is rotated
  into the pelvis frame with ``pelvis_tilt`` (about z), ``pelvis_list``
  (about x), ``pelvis_rotation`` (about y) from the coordinates file —
  OpenSim's ground_pelvis order, the same body-fixed Z–X–Y.
"""

from __future__ import annotations

import logging
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipdyn.errors import GaitError
from hipdyn.gait.csv_writer import write_text_atomic
from hipdyn.gait.cycle import (
    BLEND_FRACTION,
    EULER_SEQUENCE,
    GaitCycle,
    GaitTrial,
    heel_strikes,
    mirror_left_to_right,
)
from hipdyn.gait.readers import (
    MAX_ABS_ANGLE_RAD,
    MAX_ABS_FORCE_N,
    check_times,
    read_lines,
    refuse_beyond,
    refuse_degree_like_radians,
    warn_if_radian_like,
)

log = logging.getLogger("hipdyn")

SIDES = ("r", "l")
HIP_COORDINATES = ("hip_flexion_{s}", "hip_adduction_{s}", "hip_rotation_{s}")
PELVIS_COORDINATES = ("pelvis_tilt", "pelvis_list", "pelvis_rotation")
#: JointReaction variants in order of preference: (body the load acts on, frame)
REACTION_VARIANTS = (("femur", "femur"), ("femur", "pelvis"), ("femur", "ground"),
                     ("pelvis", "femur"), ("pelvis", "pelvis"), ("pelvis", "ground"))
_REACTION = re.compile(r"^hip_(?P<side>[rl])_on_(?P<body>femur_[rl]|pelvis)_in_(?P<frame>.+)"
                       r"_f(?P<axis>[xyz])$")
#: keys of the old SIMM / OpenSim-1 header ("datarows 901")
OLD_HEADER_KEYS = ("datacolumns", "datarows", "range")
_FORMAT_DOC = "see docs/gait_input.md, 'OpenSim'"


@dataclass
class Storage:
    """An OpenSim Storage (.mot/.sto) table.

    Attributes
    ----------
    path : str
        File name, for messages.
    header : dict[str, str]
        Header ``key=value`` (or old ``key value``) pairs, keys lower-case.
    in_degrees : bool or None
        ``inDegrees`` when given; None when the header does not say.
    labels : list[str]
        Column labels, ``labels[0] == "time"``.  OpenSim-4 state paths
        (``/jointset/hip_r/hip_flexion_r/value``) are shortened to the
        coordinate name.
    data : numpy.ndarray, shape (n_rows, n_columns)
        The numbers; column 0 is time [s], strictly increasing.
    row_lines : numpy.ndarray of int, shape (n_rows,)
        1-based file line of each row.
    """

    path: str
    header: dict[str, str]
    in_degrees: bool | None
    labels: list[str]
    data: np.ndarray
    row_lines: np.ndarray

    @property
    def time_s(self) -> np.ndarray:
        """Sample times [s], shape (n_rows,)."""
        return self.data[:, 0]

    def index(self, label: str) -> int | None:
        """Column index of ``label``, or None."""
        try:
            return self.labels.index(label)
        except ValueError:
            return None

    def span(self) -> str:
        """First and last time, for messages."""
        return f"{self.time_s[0]:g}–{self.time_s[-1]:g} s"

    def finite_column(self, j: int) -> np.ndarray:
        """Column ``j``, refused (one line, the first gap's line) unless every value is finite.

        A gap (``nan``) in a column hipdyn does not read — a knee angle, the pelvis's
        translation — does not matter; in one it reads it stops the run here.
        """
        values = self.data[:, j]
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            raise GaitError(f"{self.path}: line {self.row_lines[i]}, column {j + 1} "
                            f"'{self.labels[j]}': {values[i]} is not a finite number; fill the "
                            "gap (e.g. re-run the analysis) or cut the rows out")
        return values

    def check_bound(self, j: int, values: np.ndarray, bound: float, unit: str,
                    advice: str) -> None:
        """Refuse gaps in column ``j`` and values (converted to SI) beyond ``bound``."""
        self.finite_column(j)
        refuse_beyond(self.path, f"column {j + 1} '{self.labels[j]}'", values, self.data[:, j],
                      self.row_lines, bound, unit, advice)


#: a column label that is an OpenSim-4 state path of a coordinate's value
_STATE_PATH = re.compile(r"(^|\s)/\S+/value(\s|$)")


def _short_label(label: str) -> str:
    parts = label.strip("/").split("/")
    if label.startswith("/") and len(parts) >= 2 and parts[-1] == "value":
        return parts[-2]
    return label


def read_storage(path: str | os.PathLike) -> Storage:
    """Read an OpenSim .mot/.sto text file (the layout in docs/gait_input.md, "OpenSim").

    Handles the ``version=1 / nRows / nColumns / inDegrees`` header and the old
    ``datacolumns / datarows / range`` one, trailing tabs, CRLF, whitespace-
    separated rows; row and column counts in the header are checked only
    against the data (a mismatch is logged, not fatal).
    """
    name = str(path)
    lines = read_lines(path, "OpenSim file")
    end = next((i for i, line in enumerate(lines) if line.strip().casefold() == "endheader"),
               None)
    if end is None:
        raise GaitError(f"{name}: no 'endheader' line; expected an OpenSim .mot/.sto file "
                        f"(header, 'endheader', labels, rows; {_FORMAT_DOC})")
    header, in_degrees = _parse_header(name, lines[:end])
    label_no = next((i for i in range(end + 1, len(lines)) if lines[i].strip()), None)
    if label_no is None:
        raise GaitError(f"{name}: nothing after 'endheader' on line {end + 1}; expected a "
                        "label line starting with 'time' and rows of numbers")
    labels = _parse_labels(name, label_no + 1, lines[label_no])
    if in_degrees is None and _STATE_PATH.search(lines[label_no]):
        # an OpenSim-4 states file (coordinates as /jointset/.../value) holds SI values:
        # OpenSim writes its states in radians whatever the header says, or leaves it out
        log.info("%s: no inDegrees in the header; OpenSim-4 state values read as radians", name)
        in_degrees = False
    rows, row_lines = [], []
    for i in range(label_no + 1, len(lines)):
        fields = lines[i].split()
        if not fields:
            continue
        if len(fields) != len(labels):
            raise GaitError(f"{name}: line {i + 1}: {len(fields)} values, expected "
                            f"{len(labels)} (one per label on line {label_no + 1}); fix or "
                            "remove the row")
        rows.append(_parse_numbers(name, i + 1, fields, labels))
        row_lines.append(i + 1)
    if not rows:
        raise GaitError(f"{name}: no data rows after the labels on line {label_no + 1}")
    data = np.array(rows, dtype=float)
    storage = Storage(name, header, in_degrees, labels, data, np.array(row_lines))
    _check_counts(storage)
    _check_time(storage)
    return storage


def _parse_header(name: str, lines: list[str]) -> tuple[dict[str, str], bool | None]:
    header: dict[str, str] = {}
    in_degrees = None
    for no, line in enumerate(lines, start=1):
        text = line.strip()
        if "=" in text:
            key, _, value = text.partition("=")
            key, value = key.strip().casefold(), value.strip()
        elif no > 1 and (text.split() or [""])[0].casefold() in OLD_HEADER_KEYS:
            key, value = (*text.split(None, 1), "")[:2]
            key, value = key.casefold(), value.strip()
        else:
            continue  # the name line and free text
        header[key] = value
        if key == "indegrees":
            flag = value.casefold()
            if flag not in ("yes", "no", "true", "false"):
                raise GaitError(f"{name}: line {no}: inDegrees={value}; expected 'yes' or "
                                "'no' (whether angles are in degrees)")
            in_degrees = flag in ("yes", "true")
    return header, in_degrees


def _parse_labels(name: str, no: int, line: str) -> list[str]:
    # Tab-separated labels may hold spaces; old files right-align them with spaces.
    tabbed = "\t" in line
    labels = [c.strip() for c in line.strip(" \t").split("\t")] if tabbed else line.split()
    if "" in labels:
        raise GaitError(f"{name}: line {no}: empty column label at column "
                        f"{labels.index('') + 1}; every column needs a label")
    labels = [_short_label(c) for c in labels]
    if labels[0].casefold() != "time":
        raise GaitError(f"{name}: line {no}: first column label is '{labels[0][:40]}'; "
                        "expected 'time' (the label line follows 'endheader')")
    labels[0] = "time"
    seen: dict[str, int] = {}
    for j, label in enumerate(labels):
        if label in seen:
            raise GaitError(f"{name}: line {no}: column {j + 1} '{label}' duplicates column "
                            f"{seen[label] + 1}; keep one")
        seen[label] = j
    return labels


def _parse_numbers(name: str, no: int, fields: list[str], labels: list[str]) -> list[float]:
    values = []
    for j, text in enumerate(fields):
        try:
            value = float(text)
        except ValueError:
            raise GaitError(f"{name}: line {no}, column {j + 1} '{labels[j]}': "
                            f"'{text[:40]}' is not a number") from None
        if math.isinf(value):
            raise GaitError(f"{name}: line {no}, column {j + 1} '{labels[j]}': {text} is not "
                            "a finite number; fill the gap (e.g. re-run the analysis) or cut "
                            "the rows out")
        # a gap (nan) stands until a column hipdyn reads holds it (Storage.finite_column)
        values.append(value)
    return values


def _check_counts(st: Storage) -> None:
    """Header counts are metadata only (real files lie); log disagreement."""
    n, m = st.data.shape
    for keys, actual, what in ((("nrows", "datarows"), n, "rows"),
                               (("ncolumns", "datacolumns"), m, "columns")):
        for key in keys:
            if key in st.header:
                try:
                    declared = int(float(st.header[key]))
                except ValueError:
                    declared = None
                if declared != actual:
                    log.warning("%s: header says %s=%s but the file holds %d %s; using the "
                                "data", st.path, key, st.header[key], actual, what)


def _check_time(st: Storage) -> None:
    st.finite_column(0)
    check_times(st.path, "column 1 'time'", st.time_s, st.row_lines,
                "a gait trial needs many samples over at least one cycle")


# -- hip angles and reaction forces --------------------------------------------------------


def _sides_with(st: Storage, pattern: str) -> list[str]:
    return [s for s in SIDES if st.index(pattern.format(s=s)) is not None]


def _angle_columns(st: Storage, names: tuple[str, ...], what: str) -> np.ndarray:
    """Columns ``names`` in radians, shape (n, len(names))."""
    missing = [c for c in names if st.index(c) is None]
    if missing:
        raise GaitError(f"{st.path}: no column '{missing[0]}' ({what}); an OpenSim IK or "
                        f"coordinates file has it")
    idx = [st.index(c) for c in names]
    raw = st.data[:, idx]
    degrees = st.in_degrees is not False
    if st.in_degrees is None:
        log.info("%s: no inDegrees in the header; angles read as degrees", st.path)
    if degrees:
        warn_if_radian_like(raw, f"{st.path}: {', '.join(names)}")
    out = np.deg2rad(raw) if degrees else raw
    said = "the header says inDegrees=no" if "indegrees" in st.header else (
        "an OpenSim-4 states file without inDegrees is read as radians")
    advice = (f"{said}; if these are degrees, set inDegrees=yes"
              if not degrees else "check the column and the file")
    for k, j in enumerate(idx):
        st.check_bound(j, out[:, k], MAX_ABS_ANGLE_RAD, "rad", advice)
    if not degrees and names[0].startswith("hip_"):
        refuse_degree_like_radians(st.path, [f"column {j + 1} '{st.labels[j]}'" for j in idx],
                                   out, "set inDegrees=yes in the header")
    return out


def hip_angles(st: Storage, side: str) -> np.ndarray:
    """Flexion, adduction, internal rotation of hip ``side`` [rad], shape (n, 3).

    The values are those of hipdyn's right-hip frame for either side (module
    docstring).
    """
    names = tuple(c.format(s=side) for c in HIP_COORDINATES)
    if st.index(names[0]) is None:
        other = _sides_with(st, HIP_COORDINATES[0])
        if other:
            raise GaitError(f"{st.path}: no '{names[0]}' column for the "
                            f"{_side_word(side)} hip; the file has the "
                            f"{' and '.join(_side_word(s) for s in other)} hip; use --side "
                            f"{other[0]}")
        hint = (" (this looks like a JointReaction file: pass it as --forces)"
                if any(_REACTION.match(c) for c in st.labels) else "")
        raise GaitError(f"{st.path}: no hip coordinates; expected columns {', '.join(names)}"
                        f" of an OpenSim IK .mot or coordinates .sto{hint}")
    return _angle_columns(st, names, f"{_side_word(side)} hip angle")


def _side_word(side: str) -> str:
    return {"r": "right", "l": "left"}[side]


def hip_reaction(st: Storage, side: str) -> tuple[np.ndarray, str]:
    """Hip contact force on the femoral head of ``side`` [N], shape (n, 3), and its frame.

    Returns
    -------
    force : numpy.ndarray, shape (n, 3)
        In OpenSim axes of the returned frame (not yet mirrored).
    frame : {"femur", "pelvis", "ground"}
    """
    variants: dict[tuple[str, str], dict[str, int]] = {}
    frames_seen: set[str] = set()
    sides_seen: set[str] = set()
    for j, label in enumerate(st.labels):
        m = _REACTION.match(label)
        if not m:
            continue
        sides_seen.add(m["side"])
        if m["side"] != side:
            continue
        body = "pelvis" if m["body"] == "pelvis" else "femur"
        if m["body"] not in ("pelvis", f"femur_{side}"):
            continue
        frame = {f"femur_{side}": "femur", "pelvis": "pelvis", "ground": "ground"}.get(m["frame"])
        frames_seen.add(m["frame"])
        if frame is not None:
            variants.setdefault((body, frame), {})[m["axis"]] = j
    if not sides_seen:
        raise GaitError(f"{st.path}: no hip joint reaction columns; expected "
                        f"hip_{side}_on_femur_{side}_in_femur_{side}_fx/fy/fz (an OpenSim "
                        "JointReaction .sto with joint hip_r or hip_l)")
    if side not in sides_seen:
        other = sorted(sides_seen)[0]
        raise GaitError(f"{st.path}: no hip_{side}_* reaction columns for the "
                        f"{_side_word(side)} hip; the file has the {_side_word(other)} hip; "
                        f"use --side {other}")
    for body, frame in REACTION_VARIANTS:
        axes = variants.get((body, frame))
        if axes is None:
            continue
        prefix = _variant_prefix(side, body, frame)
        missing = [a for a in "xyz" if a not in axes]
        if missing:
            raise GaitError(f"{st.path}: column '{prefix}_f{missing[0]}' missing next to "
                            f"'{prefix}_f{next(iter(axes))}'; all of fx, fy, fz are needed")
        force = st.data[:, [axes["x"], axes["y"], axes["z"]]]
        for k, a in enumerate("xyz"):
            st.check_bound(axes[a], force[:, k], MAX_ABS_FORCE_N, "N",
                           "check that the file holds forces in N")
        if body == "pelvis":
            force = -force  # the reaction on the pelvis is minus the load on the femur
        log.info("%s: hip contact force from %s_f[xyz]", st.path, prefix)
        return force, frame
    supported = ", ".join(f"{_variant_prefix(side, b, f)}_f[xyz]" for b, f in REACTION_VARIANTS)
    raise GaitError(f"{st.path}: hip_{side} reaction expressed in {sorted(frames_seen)}, which "
                    f"hipdyn cannot map; supported: {supported}; re-run JointReaction with "
                    "express_in_frame child, parent or ground")


def _variant_prefix(side: str, body: str, frame: str) -> str:
    body_name = f"femur_{side}" if body == "femur" else "pelvis"
    frame_name = f"femur_{side}" if frame == "femur" else frame
    return f"hip_{side}_on_{body_name}_in_{frame_name}"


# -- trials and cycles ---------------------------------------------------------------


def _on(st: Storage, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``values`` sampled at ``st``'s times, interpolated at times ``t`` (cubic)."""
    if t.size == st.time_s.size and np.array_equal(t, st.time_s):
        return values
    from scipy.interpolate import CubicSpline  # imported where used: ~0.5 s at start-up

    return CubicSpline(st.time_s, values)(t)


def read_opensim_trial(angles_path: str | os.PathLike,
                       forces_path: str | os.PathLike | None = None, *, side: str = "r",
                       body_mass_kg: float | None = None) -> GaitTrial:
    """Read an OpenSim coordinates file and JointReaction file as one trial.

    Parameters
    ----------
    angles_path : str or path-like
        IK ``.mot`` or coordinates ``.sto`` with ``hip_*_<side>`` columns.
    forces_path : str or path-like, optional
        JointReaction ``.sto``; without it the force is zero (angles only).
    side : {"r", "l"}
        Which hip; a left hip is mirrored into hipdyn's right-hip frame.
    body_mass_kg : float, optional
        Patient mass [kg], kept for %BW reporting.

    Returns
    -------
    GaitTrial
        On the finer of the two files' time bases, over their common span.
    """
    if side not in SIDES:
        raise GaitError(f"side '{side}' unknown; use 'r' or 'l'")
    ang = read_storage(angles_path)
    angles = hip_angles(ang, side)
    names = Path(ang.path).name
    if forces_path is None:
        return GaitTrial(ang.time_s.copy(), angles, np.zeros_like(angles), "pelvis",
                         names, f"OpenSim {ang.path} ({_side_word(side)} hip, angles only)",
                         body_mass_kg)
    frc = read_storage(forces_path)
    force, frame = hip_reaction(frc, side)
    start = max(ang.time_s[0], frc.time_s[0])
    stop = min(ang.time_s[-1], frc.time_s[-1])
    if not stop > start:
        raise GaitError(f"{frc.path}: times {frc.span()} do not overlap those of {ang.path} "
                        f"({ang.span()}); pair files of the same trial")
    finer = min((ang, frc), key=lambda s: np.median(np.diff(s.time_s)))
    t = finer.time_s[(finer.time_s >= start) & (finer.time_s <= stop)]
    if t.size < 2:
        raise GaitError(f"{frc.path}: overlaps {ang.path} only from {start:g} to {stop:g} s; "
                        "pair files of the same trial")
    angles = _on(ang, angles, t)
    force = _on(frc, force, t)
    if frame == "ground":
        pelvis = _on(ang, _angle_columns(ang, PELVIS_COORDINATES,
                                         "pelvis orientation, needed to rotate the ground-frame"
                                         " hip force into the pelvis frame"), t)
        from scipy.spatial.transform import Rotation

        force = Rotation.from_euler(EULER_SEQUENCE, pelvis).inv().apply(force)
        frame = "pelvis"
    if side == "l":
        force = mirror_left_to_right(force)
    return GaitTrial(t, angles, force, frame, f"{names} + {Path(frc.path).name}",
                     f"OpenSim {ang.path} + {frc.path} ({_side_word(side)} hip)", body_mass_kg)


def read_opensim(angles_path: str | os.PathLike, forces_path: str | os.PathLike | None = None,
                 *, side: str = "r", window: tuple[float, float] | None = None,
                 body_mass_kg: float | None = None,
                 blend_fraction: float = BLEND_FRACTION) -> GaitCycle:
    """One periodic gait cycle from OpenSim files.

    Parameters
    ----------
    angles_path, forces_path, side, body_mass_kg
        As :func:`read_opensim_trial`.
    window : (float, float), optional
        Cycle start and end [s], e.g. heel strike to heel strike; default the
        whole common span (a warning is logged when it is not one cycle).
    blend_fraction : float
        Share of the cycle over which the end mismatch is blended
        (:meth:`GaitTrial.to_cycle`).
    """
    trial = read_opensim_trial(angles_path, forces_path, side=side, body_mass_kg=body_mass_kg)
    t0, t1 = window if window is not None else (None, None)
    return trial.to_cycle(t0, t1, blend_fraction)


def grf_heel_strikes(path: str | os.PathLike, column: str = "ground_force_vy",
                     threshold_N: float = 20.0) -> np.ndarray:
    """Heel-strike times [s] from an OpenSim ground-reaction ``.mot``.

    Parameters
    ----------
    path : str or path-like
        GRF file.
    column : str
        Vertical force of one foot [N] (which prefix is which foot is set by the
        trial's ExternalLoads XML).
    threshold_N : float
        Contact threshold [N].
    """
    st = read_storage(path)
    j = st.index(column)
    if j is None:
        found = ", ".join(c for c in st.labels if c.endswith("vy")) or "none"
        raise GaitError(f"{st.path}: no column '{column}'; vertical force columns found: "
                        f"{found}")
    return heel_strikes(st.time_s, st.finite_column(j), threshold_N)


def write_storage(path: str | os.PathLike, labels: list[str], data: np.ndarray, *,
                  in_degrees: bool, name: str = "hipdyn") -> Path:
    """Write a table as an OpenSim Storage (.mot/.sto) file, atomically.

    Parameters
    ----------
    labels : list of str
        Column labels, the first ``"time"``.
    data : numpy.ndarray, shape (n_rows, len(labels))
    in_degrees : bool
        The ``inDegrees`` header flag.
    """
    data = np.asarray(data, dtype=float)
    head = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}",
            f"inDegrees={'yes' if in_degrees else 'no'}", "endheader", "\t".join(labels)]
    body = ["\t".join(f"{v:.12g}" for v in row) for row in data]
    return write_text_atomic(path, "\n".join(head + body) + "\n")
