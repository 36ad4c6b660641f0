"""Parameter sweeps: the SWEEP.toml format, its expansion into cases, and parallel runs.

A sweep file names a base case and the parameters to vary::

    gait = "iso14242-1"                 # optional: gait of every case (name or CSV)

    [base]                              # optional: the case every run starts from
    file = "case.toml"                  # optional CASE.toml it extends (relative to here)
    wear.horizon_Mc = 1.0               # any CASE.toml keys, as dotted keys or sub-tables

    [grid]                              # full factorial over these lists
    "geometry.radial_clearance_um" = [20, 50, 100]
    "friction.law" = ["none", "stribeck"]

    [[cases]]                           # optional explicit variants (crossed with [grid])
    label = "mom"
    "material.couple" = "mom-cocrmo"

Parameters are ``section.key`` as in CASE.toml (unit-suffix aliases such as
``radial_clearance_um`` allowed) or ``gait`` (a built-in cycle name or a
hipdyn gait CSV, relative to the sweep file).  Layers apply in the order base
file, ``[base]``, top-level ``gait``, the ``[[cases]]`` entry, the grid point;
a later layer wins, and setting ``material.couple`` replaces the material
parameters of the layers before it (as ``hipdyn run --couple`` does).

:func:`load_sweep` validates the file: an unknown key, a value of the wrong
type, an unknown name (friction law, couple, gait, ...) or a repeated value is
a :class:`~hipdyn.errors.CaseError` naming the key (and the closest known
one).  A combination that is physically impossible (it fails
:func:`hipdyn.params.validate`) does not stop the sweep: that case is
recorded as failed with the reason, like a case that fails while running.

:func:`run_sweep` runs the cases on a Dask cluster, one result directory per
case under ``OUT/cases/``, and writes the sweep table (``sweep.parquet``,
``sweep.csv``), one plot per metric against each swept parameter
(``plots/*.png``) and ``index.html``.  A case whose directory is complete
with the same inputs is not run again.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import logging
import math
import os
import re
import time
import tomllib
import traceback
import uuid
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from hipdyn.couples import COUPLES
from hipdyn.errors import CaseError, ClusterError, HipdynError, ResultsError
from hipdyn.params import (
    DAMPING_LAWS,
    FRICTION_LAWS,
    PRESSURE_MODES,
    RUN_MODES,
    RUN_PATHS,
    SECTIONS,
    UNIT_ALIASES,
    Case,
    case_from_dict,
    coerce_value,
    read_toml,
    resolve_key,
)
from hipdyn.report import is_number, metric_names
from hipdyn.results import (
    STATE_COMPLETE,
    STATE_FAILED,
    read_state,
    set_state,
    write_bytes_atomic,
    write_json_atomic,
    write_parquet_atomic,
    write_text_atomic,
)

log = logging.getLogger("hipdyn")

#: the sweep-level parameter that selects the gait input
GAIT_KEY = "gait"
#: top-level keys of SWEEP.toml
TOP_LEVEL_KEYS = ("name", "description", "base", "gait", "grid", "cases")
#: written into every case directory: the sweep inputs of that case
SWEEP_CASE_FILE = "sweep_case.json"
#: case directories live here, under the sweep output directory
CASES_DIR = "cases"
#: table columns before the swept parameters
LEAD_COLUMNS = ("case", "status", "error", "reused")
STATUS_COMPLETE, STATUS_FAILED = "complete", "failed"

#: string parameters whose values come from a fixed list (checked when the file is read)
_CHOICES: dict[tuple[str, str], tuple[str, ...]] = {
    ("friction", "law"): FRICTION_LAWS,
    ("contact", "damping"): DAMPING_LAWS,
    ("run", "mode"): RUN_MODES,
    ("run", "path"): RUN_PATHS,
    ("wear", "pressure"): PRESSURE_MODES,
    ("material", "couple"): tuple(COUPLES),
}
_SAFE = re.compile(r"[^A-Za-z0-9._+-]")
#: longest readable part of a case directory name before it is shortened
_NAME_MAX = 120
#: how long to try reaching a --scheduler before giving up [s]
SCHEDULER_TIMEOUT_S = 10


# ---- parameters ------------------------------------------------------------------------

@dataclass(frozen=True)
class Parameter:
    """A sweepable parameter as written in SWEEP.toml.

    Attributes
    ----------
    key : str
        ``section.name`` as written (``name`` may carry a unit alias), or ``gait``.
    section : str
        Case section (``gait`` for the gait key).
    name : str
        Key inside the section as written ("" for the gait key).
    field : str
        SI field of :class:`~hipdyn.params.Case` it sets.
    factor : float
        Factor from the written unit to SI.
    type : str
        Field type (``float``, ``int``, ``str``, ``bool``, ``tuple[...]``).
    """

    key: str
    section: str
    name: str
    field: str
    factor: float
    type: str


def parameter_keys() -> list[str]:
    """Every ``section.key`` SWEEP.toml accepts (SI names and unit aliases) plus ``gait``."""
    keys = [GAIT_KEY]
    for section, cls in SECTIONS.items():
        for f in fields(cls):
            keys.append(f"{section}.{f.name}")
            for alias, (si, _) in UNIT_ALIASES.items():
                if f.name.endswith("_" + si):
                    keys.append(f"{section}.{f.name[: -len(si)]}{alias}")
    return keys


def _field_types(section: str) -> dict[str, str]:
    return {f.name: f.type for f in fields(SECTIONS[section])}


def resolve_parameter(key: str, where: str) -> Parameter:
    """The :class:`Parameter` a SWEEP.toml key names.

    Raises
    ------
    CaseError
        ``"<where>: unknown parameter 'KEY'; did you mean 'CLOSEST'?"``.
    """
    if key == GAIT_KEY:
        return Parameter(key, GAIT_KEY, "", "", 1.0, "str")
    section, _, name = key.partition(".")
    types = _field_types(section) if section in SECTIONS else {}
    try:
        if not name:
            raise KeyError(key)
        field_name, factor = resolve_key(name, set(types))
    except KeyError:
        raise CaseError(_unknown_parameter(key, where)) from None
    return Parameter(key, section, name, field_name, factor, types[field_name])


def _unknown_parameter(key: str, where: str) -> str:
    known = parameter_keys()
    # a bare field name ("radial_clearance_um") is matched against the key after the dot
    if "." not in key:
        bare = {k.partition(".")[2]: k for k in known if "." in k}
        close = difflib.get_close_matches(key, list(bare), n=1, cutoff=0.6)
        close = [bare[c] for c in close]
    else:
        close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
    hint = (f"did you mean '{close[0]}'?" if close else
            "parameters are 'section.key' as in CASE.toml (e.g. 'geometry.radial_clearance_um') "
            "or 'gait'")
    return f"{where}: unknown parameter '{key}'; {hint}"


def check_value(param: Parameter, value: Any, where: str, root: Path) -> Any:
    """Check one value's type (and name, for choice parameters); return it normalised.

    Parameters
    ----------
    param : Parameter
    value : any
        As read from TOML.
    where : str
        Prefix of error messages (file and table).
    root : Path
        Directory that relative gait paths are relative to.

    Returns
    -------
    any
        ``value`` unchanged, except that a gait CSV path becomes absolute.

    Raises
    ------
    CaseError
        Naming the key, the value and what was expected.
    """
    label = f"{where} {param.key}"
    if param.section == GAIT_KEY:
        return gait_spec(value, label, root)
    coerce_value(value, param.factor, param.type, label)
    choices = _CHOICES.get((param.section, param.field))
    if choices is not None and value not in choices:
        close = difflib.get_close_matches(value, choices, n=1, cutoff=0.5)
        hint = f"did you mean '{close[0]}'?" if close else "expected one of " + ", ".join(choices)
        raise CaseError(f"{label}: unknown value '{value}'; {hint}")
    return value


def gait_spec(value: Any, where: str, root: Path) -> str:
    """A built-in gait name unchanged, or the absolute path of an existing gait CSV.

    Raises
    ------
    CaseError
        If ``value`` is not text, or neither a built-in name nor an existing file.
    """
    from hipdyn.gait import BUILTIN

    if not isinstance(value, str) or not value.strip():
        raise CaseError(f"{where}: expected a gait name ({', '.join(BUILTIN)}) or the path of a "
                        f"hipdyn gait CSV in quotes, got {value!r}")
    value = value.strip()
    if value in BUILTIN:
        return value
    path = Path(value).expanduser()
    path = path if path.is_absolute() else root / path
    if not path.is_file():
        close = difflib.get_close_matches(value, list(BUILTIN), n=1, cutoff=0.6)
        hint = f"did you mean '{close[0]}'?" if close else (
            f"give a built-in name ({', '.join(BUILTIN)}) or the path of a hipdyn gait CSV "
            f"(relative paths are relative to {root})")
        raise CaseError(f"{where}: gait '{value}' is neither a built-in cycle nor an existing "
                        f"file; {hint}")
    return str(path.resolve())


# ---- the sweep -------------------------------------------------------------------------

@dataclass(frozen=True)
class SweepCase:
    """One case of a sweep.

    Attributes
    ----------
    name : str
        Result directory name (filesystem-safe, derived from the parameters).
    params : dict
        Swept parameter key -> value as written in SWEEP.toml (gait CSV paths
        absolute).
    case : Case or None
        The case to run; None when the parameters are impossible.
    error : str
        Why the case could not be built ("" when it could).
    """

    name: str
    params: dict
    case: Case | None
    error: str = ""

    def record(self) -> dict:
        """JSON-able description written to ``sweep_case.json`` and compared on reruns."""
        return json.loads(json.dumps({
            "name": self.name, "params": self.params,
            "case": self.case.to_dict() if self.case is not None else None}))


@dataclass(frozen=True)
class Sweep:
    """An expanded sweep.

    Attributes
    ----------
    name : str
        From ``name = ...`` or the file stem.
    keys : tuple of str
        Swept parameters in table order ([[cases]] keys, then [grid] keys).
    cases : tuple of SweepCase
    source : str
        Text of the sweep file ("" when built from a dictionary).
    path : Path or None
    description : str
    """

    name: str
    keys: tuple[str, ...]
    cases: tuple[SweepCase, ...]
    source: str = ""
    path: Path | None = None
    description: str = ""


def load_sweep(path: str | Path) -> Sweep:
    """Read and expand SWEEP.toml.

    Raises
    ------
    CaseError
        Unreadable file, TOML syntax error, or an invalid key or value (the
        message names the file and the key).
    """
    path = Path(path)
    text, data = read_toml(path, "sweep")
    sweep = sweep_from_dict(data, where=str(path), root=path.resolve().parent)
    return Sweep(sweep.name if "name" in data else path.stem, sweep.keys, sweep.cases, text,
                 path, sweep.description)


def sweep_from_dict(data: dict, where: str = "sweep", root: str | Path = ".") -> Sweep:
    """Expand a sweep given as nested dictionaries (the parsed SWEEP.toml).

    Parameters
    ----------
    data : dict
    where : str
        Name used in error messages (the file name).
    root : path
        Directory against which relative paths (base file, gait CSVs) resolve.

    Returns
    -------
    Sweep

    Raises
    ------
    CaseError
        On any invalid key or value; impossible combinations do not raise but
        give cases with ``case=None`` and an ``error``.
    """
    root = Path(root).resolve()
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            close = difflib.get_close_matches(key, TOP_LEVEL_KEYS, n=1, cutoff=0.5)
            hint = (f"did you mean '{close[0]}'?" if close else
                    "known: " + ", ".join(TOP_LEVEL_KEYS))
            if key in SECTIONS and key != GAIT_KEY:
                hint = f"case sections belong under [base], e.g. [base.{key}]"
            raise CaseError(f"{where}: unknown top-level key '{key}'; {hint}")
    sweep_name = data.get("name", "sweep")
    description = data.get("description", "")
    for key, value in (("name", sweep_name), ("description", description)):
        if not isinstance(value, str):
            raise CaseError(f"{where}: {key} must be text in quotes, got {value!r}")
    base_layers = _base_layers(data.get("base", {}), where, root)
    if GAIT_KEY in data:
        if isinstance(data[GAIT_KEY], dict):
            raise CaseError(f"{where}: top-level 'gait' is the gait input (a name or CSV path); "
                            "case [gait] settings belong in [base.gait]")
        spec = gait_spec(data[GAIT_KEY], f"{where}: gait", root)
        base_layers.append({GAIT_KEY: spec})
    grid = _grid(data.get("grid", {}), f"{where}: [grid]", root)
    variants = _variants(data.get("cases", []), f"{where}: [[cases]]", root)
    overlap = set(grid) & {k for v in variants for k in v.params}
    if overlap:
        raise CaseError(f"{where}: '{sorted(overlap)[0]}' is in both [grid] and [[cases]]; "
                        "sweep each parameter in one place")
    # the base alone must be a valid case: an error there would fail every case
    base_case = _build(base_layers, f"{where}: [base]")
    if isinstance(base_case, str):
        raise CaseError(base_case)
    keys = list(dict.fromkeys(k for v in variants for k in v.params)) + list(grid)
    cases = []
    for variant in variants or [_Variant("", {})]:
        for combo in itertools.product(*grid.values()):
            point = dict(zip(grid, combo, strict=True))
            params = {**variant.params, **point}
            built = _build([*base_layers, params], f"{where}: case {_describe(params)}")
            # a label stands for its entry's parameters in the directory name
            name = case_name(point, variant.label) if variant.label else case_name(params)
            if isinstance(built, str):
                cases.append(SweepCase(name, params, None, built))
            else:
                cases.append(SweepCase(name, params, built))
    names = [c.name for c in cases]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise CaseError(f"{where}: two cases get the directory name '{dup}'; give the "
                        "[[cases]] entries distinct labels")
    return Sweep(sweep_name, tuple(keys), tuple(cases), description=description)


def _describe(params: dict) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in params.items()) or "(base)"


def _flatten(table: dict, where: str) -> dict[str, Any]:
    """``{"geometry": {"radial_clearance_um": x}}`` and ``{"geometry.radial_clearance_um": x}``
    both give ``{"geometry.radial_clearance_um": x}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        items = value.items() if isinstance(value, dict) else [(None, value)]
        for sub, v in items:
            if isinstance(v, dict):
                raise CaseError(f"{where}: '{key}.{sub}' is nested too deep; parameters are "
                                "'section.key'")
            flat = key if sub is None else f"{key}.{sub}"
            if flat in out:
                raise CaseError(f"{where}: '{flat}' is given twice")
            out[flat] = v
    return out


def _resolved(items: dict[str, Any], where: str) -> dict[Parameter, Any]:
    """Resolve and type-check ``key -> value``; refuse two keys for the same field."""
    out: dict[Parameter, Any] = {}
    fields_seen: dict[tuple[str, str], str] = {}
    for key, value in items.items():
        param = resolve_parameter(key, where)
        other = fields_seen.setdefault((param.section, param.field), key)
        if other != key:
            raise CaseError(f"{where}: '{key}' and '{other}' set the same parameter; keep one")
        out[param] = value
    return out


def _base_layers(base: Any, where: str, root: Path) -> list[dict[str, Any]]:
    """The base case as layers of ``key -> value`` (file, then the [base] table)."""
    if isinstance(base, str):
        base = {"file": base}
    if not isinstance(base, dict):
        raise CaseError(f"{where}: base must be a CASE.toml path in quotes or a [base] table, "
                        f"got {base!r}")
    layers = []
    base = dict(base)
    file = base.pop("file", None)
    if file is not None:
        if not isinstance(file, str):
            raise CaseError(f"{where}: base file must be a path in quotes, got {file!r}")
        path = Path(file).expanduser()
        path = path if path.is_absolute() else root / path
        from hipdyn.params import load_case

        load_case(path)  # full validation with the base file's own name in any message
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        layers.append(_flatten(data, str(path)))
    flat = _flatten(base, f"{where}: [base]")
    for param, value in _resolved(flat, f"{where}: [base]").items():
        flat[param.key] = check_value(param, value, f"{where}: [base]", root)
    layers.append(flat)
    return layers


def _grid(grid: Any, where: str, root: Path) -> dict[str, list]:
    if not isinstance(grid, dict):
        raise CaseError(f"{where} must be a table of 'section.key' = [values]")
    flat = _flatten(grid, where)
    out = {}
    for param, values in _resolved(flat, where).items():
        if not isinstance(values, list) or not values:
            raise CaseError(f"{where} {param.key}: expected a non-empty list of values, e.g. "
                            f"[{values!r}], got {values!r}")
        checked = [check_value(param, v, where, root) for v in values]
        for i, v in enumerate(checked):
            if any(_same(v, w) for w in checked[:i]):
                raise CaseError(f"{where} {param.key}: value {v!r} is listed twice")
        out[param.key] = checked
    return out


def _same(a, b) -> bool:
    if is_number(a) and is_number(b):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


@dataclass(frozen=True)
class _Variant:
    label: str
    params: dict


def _variants(cases: Any, where: str, root: Path) -> list[_Variant]:
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        raise CaseError(f"{where} must be an array of tables ([[cases]] blocks)")
    out = []
    for k, entry in enumerate(cases, start=1):
        entry = dict(entry)
        label = entry.pop("label", "")
        here = f"{where} #{k}"
        if not isinstance(label, str):
            raise CaseError(f"{here}: label must be text in quotes, got {label!r}")
        flat = _flatten(entry, here)
        if not flat and not label:
            raise CaseError(f"{here}: empty entry; give parameters or a label")
        params = {p.key: check_value(p, v, here, root)
                  for p, v in _resolved(flat, here).items()}
        out.append(_Variant(label, params))
    labels = [v.label for v in out if v.label]
    dup = next((lab for lab in labels if labels.count(lab) > 1), None)
    if dup is not None:
        raise CaseError(f"{where}: label '{dup}' is used twice; labels name result directories")
    return out


def _build(layers: list[dict[str, Any]], where: str) -> Case | str:
    """Merge the layers into one CASE dictionary and build it; the error text if impossible."""
    data: dict[str, dict[str, Any]] = {}
    for layer in layers:
        # a couple sets the whole material section, so apply it before its neighbours
        for key in sorted(layer, key=lambda k: k != "material.couple"):
            _merge(data, key, layer[key])
    try:
        case = case_from_dict(data, where)
    except CaseError as exc:
        # range checks do not know which case they were given; say it
        return str(exc) if str(exc).startswith(where) else f"{where}: {exc}"
    if case.gait.file and not Path(case.gait.file).is_absolute():
        # workers may run in another directory; pin the file the user meant now
        case = case.replace(gait={"file": str(Path(case.gait.file).resolve())})
    return case


def _merge(data: dict[str, dict[str, Any]], key: str, value: Any) -> None:
    if key == GAIT_KEY:
        from hipdyn.gait import BUILTIN

        gait = data.setdefault(GAIT_KEY, {})
        if value in BUILTIN:
            gait.update(name=value, file="")
        else:
            gait.update(name=Path(value).stem, file=value)
        return
    section, _, name = key.partition(".")
    sec = data.setdefault(section, {})
    if section == "material" and name == "couple":
        sec.clear()
    types = _field_types(section) if section in SECTIONS else {}
    try:
        target = resolve_key(name, set(types))[0]
        # drop an earlier layer's spelling of the same field (e.g. _m vs _um)
        for other in [k for k in sec if resolve_key(k, set(types))[0] == target]:
            del sec[other]
    except KeyError:
        pass  # unknown keys are reported by case_from_dict with the closest match
    sec[name] = value


# ---- names -----------------------------------------------------------------------------

def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith(".0") else text
    if isinstance(value, list):
        return "_".join(_value_text(v) for v in value)
    if isinstance(value, str) and os.sep in value:
        return Path(value).stem  # gait CSVs: the file name says enough; the hash keeps it unique
    return str(value)


def case_name(params: dict[str, Any], label: str = "") -> str:
    """Result directory name of a case: stable, readable and filesystem-safe.

    ``label`` (from [[cases]]) then ``key-value`` for each parameter, joined by
    ``__``, e.g. ``geometry.radial_clearance_um-20__friction.law-none``.
    Characters other than letters, digits and ``._+-`` become ``_``; when that
    (or shortening a very long name) could make two parameter sets look
    alike, an 8-character hash of the exact values is appended.

    Parameters
    ----------
    params : dict
        Swept key -> value.
    label : str

    Returns
    -------
    str
    """
    parts = [label] if label else []
    parts += [f"{k}-{_value_text(v)}" for k, v in params.items()]
    readable = "__".join(parts) or "base"
    safe = _SAFE.sub("_", readable).lstrip(".") or "case"
    lossy = safe != readable or any(isinstance(v, str) and os.sep in v for v in params.values())
    if len(safe) > _NAME_MAX:
        safe, lossy = safe[:_NAME_MAX].rstrip("_-."), True
    if lossy:
        exact = json.dumps([label, params], sort_keys=True, default=str)
        safe += "~" + hashlib.sha1(exact.encode("utf-8")).hexdigest()[:8]
    return safe


# ---- running ---------------------------------------------------------------------------

def _load_case_gait(case: Case):
    """The gait a case asks for, and the case with the gait's period (as ``hipdyn run``)."""
    from hipdyn.gait import load_gait

    spec = case.gait.file or case.gait.name
    gait = load_gait(spec, period_s=None if case.gait.file else case.gait.period_s)
    return gait, case.replace(gait={"period_s": gait.period_s})


def run_sweep_case(task: dict) -> dict:
    """Run one sweep case into its directory (executed on a Dask worker).

    Never raises for a failing case: the error is written to the case's
    ``status.json`` (state ``failed``) and returned in the row, so one bad
    case cannot stop the sweep.

    Parameters
    ----------
    task : dict
        ``name``, ``dir`` (absolute path), ``case`` (:class:`Case`) and
        ``record`` (:meth:`SweepCase.record`).

    Returns
    -------
    dict
        ``case``, ``status`` ("complete" or "failed"), ``error``, the summary
        entries and ``case_wall_time_s`` (time on the worker, incl. loading).
    """
    from hipdyn.runner import run_case

    out = Path(task["dir"])
    start = time.perf_counter()
    try:
        write_json_atomic(out / SWEEP_CASE_FILE, task["record"])
        gait, case = _load_case_gait(task["case"])
        summary = None
        if (out / "checkpoint.npz").is_file():
            try:
                summary = run_case(case, gait, out, resume=True)
            except ResultsError as exc:
                log.info("%s: cannot resume (%s); starting again", out, exc)
        if summary is None:
            summary = run_case(case, gait, out)
    except Exception as exc:
        # any failure of one case (a bug included) is recorded, never raised into the sweep
        message = str(exc) if isinstance(exc, HipdynError) else f"{type(exc).__name__}: {exc}"
        info = {k: v for k, v in read_state(out).items() if k != "state"}
        info["error"] = message
        if not isinstance(exc, HipdynError):
            info["traceback"] = traceback.format_exc()
            log.error("%s failed:\n%s", task["name"], info["traceback"])
        set_state(out, STATE_FAILED, **info)
        return {"case": task["name"], "status": STATUS_FAILED, "error": message,
                "case_wall_time_s": time.perf_counter() - start}
    return {"case": task["name"], "status": STATUS_COMPLETE, "error": "", **summary,
            "case_wall_time_s": time.perf_counter() - start}


def finished_row(out: Path, sc: SweepCase) -> dict | None:
    """The row of a case whose directory already holds a complete run of the same inputs.

    Returns None (run it) unless ``status.json`` says complete and
    ``sweep_case.json`` matches ``sc`` exactly.
    """
    if read_state(out).get("state") != STATE_COMPLETE:
        return None
    try:
        stored = json.loads((out / SWEEP_CASE_FILE).read_text(encoding="utf-8"))
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if stored != sc.record():
        log.info("%s: inputs changed since the last run; running it again", out)
        return None
    return {"case": sc.name, "status": STATUS_COMPLETE, "error": "", **summary}


def warm_up_worker() -> float:
    """Run a tiny case in a temporary directory so this process compiles the kernels.

    numba compiles the simulation kernels once per process (several
    seconds); run this on every worker (``client.run(warm_up_worker)``)
    before timing a sweep.

    Returns
    -------
    float
        Seconds it took.
    """
    import tempfile

    from hipdyn.gait import load_gait
    from hipdyn.runner import run_case

    start = time.perf_counter()
    case = Case().replace(friction={"law": "none"}, run={"cycles": 1},
                          wear={"mesh_level": 3, "horizon_Mc": 0.25, "update_interval_Mc": 0.25,
                                "warmup_cycles": 0})
    with tempfile.TemporaryDirectory(prefix="hipdyn-warm-") as tmp:
        run_case(case, load_gait("iso14242-1"), Path(tmp) / "warm")
    return time.perf_counter() - start


@contextmanager
def _quiet_distributed():
    """Keep Dask's INFO chatter (nanny start, worker registration) off the terminal."""
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        logger.setLevel(level)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: on the cluster at ``scheduler``, or on a new local cluster.

    The local cluster has ``workers`` single-threaded worker processes
    (default: the number of CPUs); the scheduler, the workers and the
    scheduler's HTTP endpoint listen on 127.0.0.1 only (the HTTP endpoint on
    a free port, so concurrent sweeps do not collide), workers have no
    dashboard; the cluster is closed on exit.

    Raises
    ------
    HipdynError
        If the scheduler cannot be reached.
    """
    import dask
    from dask.distributed import Client, LocalCluster

    with _quiet_distributed(), ExitStack() as stack:
        if scheduler:
            try:
                client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ClusterError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                                  f"({exc}); check the address (e.g. tcp://127.0.0.1:8786) or "
                                  "omit --scheduler to use a local cluster") from None
        else:
            n = workers or os.cpu_count() or 1
            start = time.perf_counter()
            # saturation 1: a worker gets its next case only when it is free, so long cases
            # are never queued behind each other while another worker idles
            with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
                cluster = stack.enter_context(LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address="127.0.0.1:0", worker_dashboard_address=None,
                    silence_logs=logging.CRITICAL))
            client = Client(cluster)
            log.info("local Dask cluster of %d workers on 127.0.0.1 up in %.1f s", n,
                     time.perf_counter() - start)
        # exits in reverse order: the client closes before the cluster
        yield stack.enter_context(client)


@dataclass
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per case (see :func:`sweep_table`).
    out_dir : Path
    files : dict of str -> Path
        ``csv``, ``parquet``, ``index`` (and ``plots``, a directory).
    n_run, n_reused, n_failed : int
        Cases simulated now, found complete from an earlier run, failed.
    wall_time_s : float
    """

    table: Any
    out_dir: Path
    files: dict
    n_run: int
    n_reused: int
    n_failed: int
    wall_time_s: float


def run_sweep(sweep: Sweep, out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client=None, progress: bool = False,
              plots: bool = True) -> SweepResult:
    """Run every case of ``sweep`` in parallel and write the sweep table and plots.

    Parameters
    ----------
    sweep : Sweep
    out_dir : path
        Output directory; case ``NAME`` runs in ``out_dir/cases/NAME``.
    workers : int, optional
        Worker processes of the local cluster (default: CPUs, at most the
        number of cases to run).
    scheduler : str, optional
        Address of an existing Dask scheduler (its workers must import hipdyn
        and see ``out_dir`` at the same path).
    client : dask.distributed.Client, optional
        Use this client (it is not closed); overrides ``scheduler``/``workers``.
    progress : bool
        Show a progress bar over finished cases on stderr.
    plots : bool
        Draw the metric plots and the HTML index.

    Returns
    -------
    SweepResult

    Raises
    ------
    HipdynError
        Scheduler unreachable; ``ValueError`` for ``workers < 1``.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers = {workers}: need at least 1")
    start = time.perf_counter()
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    if sweep.source:
        write_text_atomic(out / "sweep.toml", sweep.source)
    rows: dict[str, dict] = {}
    tasks = []
    for sc in sweep.cases:
        case_dir = out / CASES_DIR / sc.name
        if sc.case is None:
            case_dir.mkdir(parents=True, exist_ok=True)
            write_json_atomic(case_dir / SWEEP_CASE_FILE, sc.record())
            set_state(case_dir, STATE_FAILED, error=sc.error)
            rows[sc.name] = {"case": sc.name, "status": STATUS_FAILED, "error": sc.error}
            continue
        done = finished_row(case_dir, sc)
        if done is not None:
            rows[sc.name] = {**done, "reused": True}
            continue
        case_dir.mkdir(parents=True, exist_ok=True)
        tasks.append({"name": sc.name, "dir": str(case_dir), "case": sc.case,
                      "record": sc.record()})
    n_reused = len(rows) - sum(r["status"] == STATUS_FAILED for r in rows.values())
    log.info("sweep %s: %d cases, %d to run, %d already complete", sweep.name,
             len(sweep.cases), len(tasks), n_reused)
    if tasks:
        if client is not None:
            _run_tasks(client, tasks, rows, sweep, out, progress)
        else:
            n = min(workers or os.cpu_count() or 1, len(tasks))
            with dask_client(scheduler, n) as own:
                _run_tasks(own, tasks, rows, sweep, out, progress)
        log.info("%d cases run; %.1f s since the start", len(tasks), time.perf_counter() - start)
    table = sweep_table(sweep, rows)
    files = write_sweep_outputs(sweep, table, out, plots=plots)
    log.info("table and plots written; %.1f s since the start", time.perf_counter() - start)
    n_failed = int((table["status"] == STATUS_FAILED).sum())
    return SweepResult(table, out, files, len(tasks), n_reused, n_failed,
                       time.perf_counter() - start)


def _run_tasks(client, tasks: list[dict], rows: dict, sweep: Sweep, out: Path,
               progress: bool) -> None:
    from dask.distributed import as_completed
    from tqdm import tqdm

    token = uuid.uuid4().hex[:8]  # task keys unique even on a shared cluster
    futures = {client.submit(run_sweep_case, t, key=f"hipdyn-{token}-{t['name']}", pure=False):
               t["name"] for t in tasks}
    bar = tqdm(total=len(futures), desc=f"sweep {sweep.name}", unit="case",
               disable=not progress, dynamic_ncols=True)
    failed = 0
    try:
        for future in as_completed(futures):
            name = futures[future]
            try:
                row = future.result()
            except Exception as exc:
                # the worker process died (KilledWorker) or the result could not travel
                row = {"case": name, "status": STATUS_FAILED,
                       "error": f"worker failure: {type(exc).__name__}: {exc}"}
                set_state(out / CASES_DIR / name, STATE_FAILED, error=row["error"])
            rows[name] = {**row, "reused": False}
            failed += row["status"] == STATUS_FAILED
            bar.update(1)
            bar.set_postfix(failed=failed)
            # the table on disk follows progress, so a killed sweep still leaves it current
            write_table(sweep_table(sweep, rows), out)
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        bar.close()


# ---- the table -------------------------------------------------------------------------

def sweep_table(sweep: Sweep, rows: dict[str, dict]):
    """One row per case: name, status, error, reused, swept parameters, metrics.

    Parameters
    ----------
    sweep : Sweep
    rows : dict
        Case name -> row dict (summary entries of complete cases).

    Returns
    -------
    pandas.DataFrame
        Columns ``case``, ``status`` ("complete", "failed" or "pending"),
        ``error``, ``reused`` (complete from an earlier run), the swept
        parameters as written in SWEEP.toml (units in their names), every
        numeric summary metric (units in the names: ``_um_per_Mc``,
        ``_mm3_per_Mc``, ``_N``, ...), ``case_wall_time_s`` and ``result_dir``
        (relative to the sweep directory).  Rows follow the sweep order.
    """
    import pandas as pd

    present = [rows[c.name] for c in sweep.cases if c.name in rows]
    metrics = [m for m in metric_names(present) if m != "case_wall_time_s"]
    records = []
    for sc in sweep.cases:
        row = rows.get(sc.name, {"status": "pending"})
        rec = {"case": sc.name, "status": row.get("status", "pending"),
               "error": row.get("error", ""), "reused": bool(row.get("reused", False))}
        rec.update({k: sc.params[k] if k in sc.params else value_in_case(sc.case, k)
                    for k in sweep.keys})
        rec.update({m: row.get(m) if is_number(row.get(m)) else math.nan for m in metrics})
        rec["case_wall_time_s"] = row.get("case_wall_time_s", math.nan)
        rec["result_dir"] = f"{CASES_DIR}/{sc.name}"
        records.append(rec)
    table = pd.DataFrame.from_records(records)
    for key in sweep.keys:
        table[key] = _uniform_column(table[key])
    return table


def value_in_case(case: Case | None, key: str) -> Any:
    """The value of a sweep parameter in ``case``, in the unit its key names.

    Used for the table cells of parameters a ``[[cases]]`` entry does not set
    (they hold the base value).  None when ``case`` is None.
    """
    if case is None:
        return None
    param = resolve_parameter(key, "sweep table")
    if param.section == GAIT_KEY:
        return case.gait.file or case.gait.name
    value = getattr(getattr(case, param.section), param.field)
    if isinstance(value, float) and param.factor != 1.0:
        # 12 significant digits undo the round trip through SI (5e-05 / 1e-06 = 50.000...01)
        return float(f"{value / param.factor:.12g}")
    return list(value) if isinstance(value, tuple) else value


def _uniform_column(column):
    """Parquet needs one type per column: mixed values (e.g. numbers and text) become text."""
    values = [v for v in column if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if all(is_number(v) for v in values) or all(isinstance(v, str) for v in values) or all(
            isinstance(v, bool) for v in values):
        return column
    return column.map(lambda v: "" if v is None else (
        ", ".join(map(str, v)) if isinstance(v, list) else str(v)))


def write_table(table, out: Path) -> dict[str, Path]:
    """Write ``sweep.parquet`` and ``sweep.csv`` atomically; return their paths."""
    files = {"parquet": out / "sweep.parquet", "csv": out / "sweep.csv"}
    frame = table.copy()
    for col in frame.columns:
        if frame[col].map(lambda v: isinstance(v, list)).any():
            frame[col] = frame[col].map(lambda v: ", ".join(map(str, v))
                                        if isinstance(v, list) else v)
    write_parquet_atomic(files["parquet"], frame)
    write_text_atomic(files["csv"], frame.to_csv(index=False, float_format="%.10g"))
    return files


# ---- plots and index -------------------------------------------------------------------

#: table columns without a plot: solver bookkeeping (rhs_evaluations and wall_time_s,
#: the cost of a case, are plotted)
UNPLOTTED = ("steps_accepted", "steps_rejected", "case_wall_time_s")


def plotted_metrics(sweep: Sweep, table) -> tuple[list[str], dict[str, float]]:
    """Metrics worth a plot (varying over the complete cases) and the constant ones.

    Returns
    -------
    varying : list of str
    constant : dict
        Metric -> its single value.
    """
    done = table[table["status"] == STATUS_COMPLETE]
    skip = {*LEAD_COLUMNS, *sweep.keys, *UNPLOTTED, "result_dir"}
    varying, constant = [], {}
    for col in table.columns:
        if col in skip:
            continue
        values = done[col].dropna().to_numpy(dtype=float)
        if len(values) == 0:
            continue
        if len(values) > 1 and not all(_same(float(v), float(values[0])) for v in values):
            varying.append(col)
        else:
            constant[col] = float(values[0])
    return varying, constant


def plot_metric(table, metric: str, keys: tuple[str, ...]):
    """One metric against each swept parameter, one line per combination of the others.

    Parameters
    ----------
    table : pandas.DataFrame
        Sweep table (complete cases are plotted).
    metric : str
    keys : tuple of str
        Swept parameters (one panel each).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from hipdyn.report import _colour

    done = table[table["status"] == STATUS_COMPLETE]
    width = 4.6 * len(keys)
    # fixed margins: a layout engine would double the drawing time of each plot
    fig = Figure(figsize=(width, 3.8), dpi=100)
    fig.subplots_adjust(left=0.85 / width, right=1 - 0.15 / width, bottom=0.15, top=0.95,
                        wspace=0.85 / 4.6 * 1.2)
    axes = fig.subplots(1, len(keys), squeeze=False)[0]
    for ax, key in zip(axes, keys, strict=True):
        others = [k for k in keys if k != key]
        order = list(dict.fromkeys(v for v in table[key] if _present(v)))
        numeric = all(is_number(v) for v in order)
        groups = done.groupby(others, dropna=False, sort=False) if others else [((), done)]
        for k, (group_key, group) in enumerate(groups):
            group = group[group[key].map(_present)]
            if numeric:
                group = group.sort_values(key)
                x = group[key].to_numpy(dtype=float)
            else:
                x = [order.index(v) for v in group[key]]
            label = ", ".join(f"{o} = {_value_text(v)}" for o, v in
                              zip(others, group_key if isinstance(group_key, tuple)
                                  else (group_key,), strict=False))
            ax.plot(x, group[metric].to_numpy(dtype=float), "-o", ms=4, color=_colour(k),
                    label=label or None)
        if not numeric:
            ax.set_xticks(range(len(order)), [_value_text(v) for v in order],
                          rotation=20 if len(order) > 3 else 0)
            ax.set_xlim(-0.5, len(order) - 0.5)  # room for the outer tick labels
        ax.set_xlabel(key)
        ax.set_ylabel(metric)
        ax.grid(alpha=0.3)
        if others and len(ax.get_lines()) > 1:
            ax.legend(fontsize="x-small", loc="best")
    return fig


def _present(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def write_sweep_outputs(sweep: Sweep, table, out: Path, *, plots: bool = True) -> dict:
    """Write the table, the plots (``plots/METRIC.png``) and ``index.html``.

    Returns
    -------
    dict
        ``csv``, ``parquet``, ``index`` and ``plots`` paths.
    """
    from hipdyn.report import figure_png

    files = write_table(table, out)
    figures: list[tuple[str, str]] = []
    varying, constant = plotted_metrics(sweep, table)
    if plots and sweep.keys:
        for metric in varying:
            name = f"plots/{metric}.png"
            write_bytes_atomic(out / name, figure_png(plot_metric(table, metric, sweep.keys)))
            figures.append((metric, name))
    # plots of an earlier run whose metric no longer varies would contradict the index
    current = {out / name for _, name in figures}
    for old in (out / "plots").glob("*.png"):
        if old not in current:
            old.unlink()
    files["plots"] = out / "plots"
    files["index"] = out / "index.html"
    write_text_atomic(files["index"], _index_html(sweep, table, figures, constant))
    return files


#: metrics shown in the index table and the command-line summary
KEY_METRICS = ("volumetric_wear_total_mm3_per_Mc", "linear_wear_cup_um_per_Mc",
               "linear_wear_head_um_per_Mc", "peak_contact_pressure_MPa", "max_penetration_um",
               "sliding_distance_mm_per_cycle", "wall_time_s")


def summary_columns(sweep: Sweep, table) -> list[str]:
    """Columns of the short sweep summary: case, status, swept parameters, key metrics."""
    cols = ["case", "status", *sweep.keys, *(m for m in KEY_METRICS if m in table.columns)]
    return cols


def _index_html(sweep: Sweep, table, figures: list[tuple[str, str]],
                constant: dict[str, float]) -> str:
    import html

    from hipdyn.report import html_page, html_table

    n_failed = int((table["status"] == STATUS_FAILED).sum())
    parts = [f"<p>{len(table)} cases, {int((table['status'] == STATUS_COMPLETE).sum())} "
             f"complete, {n_failed} failed. Full table (all metrics, units in the column "
             "names; Mc = 10⁶ gait cycles): <a href=\"sweep.csv\">sweep.csv</a>, "
             "<a href=\"sweep.parquet\">sweep.parquet</a>; result directories under "
             f"<code>{CASES_DIR}/</code>.</p>"]
    if sweep.description:
        parts.insert(0, f"<p>{html.escape(sweep.description)}</p>")
    short = table[summary_columns(sweep, table)].set_index("case")
    parts += ["<h2>Cases</h2>", html_table(short)]
    failed = table[table["status"] == STATUS_FAILED]
    if len(failed):
        parts += ["<h2>Failed cases</h2>",
                  html_table(failed[["case", "error"]].set_index("case"))]
    if figures:
        parts.append("<h2>Metrics against the swept parameters</h2>")
        parts += [f'<h3>{html.escape(m)}</h3><img alt="{html.escape(m)}" src="{html.escape(f)}">'
                  for m, f in figures]
    if constant:
        items = "".join(f"<li>{html.escape(k)} = {v:.6g}</li>" for k, v in constant.items())
        parts += ["<h2>Metrics equal in every complete case</h2>", f"<ul>{items}</ul>"]
    if sweep.source:
        parts += ["<h2>Sweep file</h2>", f"<pre>{html.escape(sweep.source)}</pre>"]
    return html_page(f"hipdyn sweep: {sweep.name}", "\n".join(parts))
