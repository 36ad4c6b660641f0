"""The case: every parameter of a simulation, SI inside, units in the key names.

A case is a :class:`Case` made of small frozen sections.  Each field's name
ends in its SI unit (``head_radius_m``, ``youngs_modulus_Pa``); in CASE.toml the
same quantity may also be given in a common engineering unit by changing the
suffix (``radial_clearance_um = 50``, ``youngs_modulus_GPa = 375``) and is
converted on reading.  Unknown keys are rejected with the closest known key.

Material couples are named parameter sets with citations
(:data:`COUPLES`); ``material.couple = "..."`` fills the material section.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from contextlib import suppress
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from hipdyn.contact.laws import DAMPING, NORMAL_CONTACT
from hipdyn.contact.laws import FRICTION_LAWS as _FRICTION
from hipdyn.couples import Material, check_transition, couple_for
from hipdyn.errors import CaseError
from hipdyn.errors import unknown_name as _unknown
from hipdyn.microseparation import Microseparation, validate_microseparation
from hipdyn.orientation import check_angles
from hipdyn.wear.archard import WEAR_PRESSURE
from hipdyn.wear.laws import WEAR_LAWS, check_law_pressure

# Unit suffixes accepted in CASE.toml: suffix -> (SI suffix, factor to SI).
UNIT_ALIASES: dict[str, tuple[str, float]] = {
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "nm": ("m", 1e-9),
    "cm": ("m", 1e-2),
    "MPa": ("Pa", 1e6),
    "GPa": ("Pa", 1e9),
    "g": ("kg", 1e-3),
    "ms": ("s", 1e-3),
    "mm_per_s": ("m_per_s", 1e-3),
    "um_per_s": ("m_per_s", 1e-6),
    "mm3_per_N_m": ("m2_per_N", 1e-9),
    "mPa_s": ("Pa_s", 1e-3),
    "N_per_mm": ("N_per_m", 1e3),
}


@dataclass(frozen=True)
class Geometry:
    """Head and cup geometry.

    The cup frame is the pelvis frame (x anterior, y superior, z lateral for a
    right hip); the cup axis points from the cup centre to its pole.
    ``cup_angle_convention`` says how the two cup angles are meant:
    ``"radiographic"`` (default), ``"operative"`` or ``"anatomical"`` (Murray
    1993; :mod:`hipdyn.orientation`).

    The cup's spherical bearing surface subtends ``bearing_arc_deg`` (< 180° for
    real liners) and ends in a rounded rim edge of radius ``rim_edge_radius_m``
    that joins it tangentially (:mod:`hipdyn.contact.rim`).
    """

    head_radius_m: float = 0.014
    radial_clearance_m: float = 50e-6
    cup_inclination_deg: float = 45.0
    cup_anteversion_deg: float = 15.0
    bearing_arc_deg: float = 168.0
    rim_edge_radius_m: float = 1e-3
    cup_angle_convention: str = "radiographic"

    @property
    def cup_radius_m(self) -> float:
        return self.head_radius_m + self.radial_clearance_m

    @property
    def cup_half_angle_deg(self) -> float:
        """θ_b, the polar angle of the bearing surface's edge from the pole [deg]."""
        return 0.5 * self.bearing_arc_deg


def _renamed_half_angle(value) -> str:
    twice = (f"bearing_arc_deg = {2 * value:g}" if isinstance(value, int | float)
             and not isinstance(value, bool) else "bearing_arc_deg = twice the old value")
    return ("geometry.cup_half_angle_deg is now geometry.bearing_arc_deg, the whole subtended "
            f"angle (twice the half angle): write {twice}")


#: keys an older case file may still use: (section, key) → the line saying what to write now
RENAMED_KEYS = {("geometry", "cup_half_angle_deg"): _renamed_half_angle}


@dataclass(frozen=True)
class Contact:
    """Normal contact law: Hertz stiffness with its damping.

    The head starts at rest ``initial_gap_m`` short of the cup wall along the
    initial load; the gentle first impact (``sqrt(2 F0 gap / m)``, ~0.012 m/s
    for 300 N, 0.45 kg and 0.1 µm) is the contact event whose impact velocity the
    hysteresis laws (``lankarani-nikravesh``, ``flores``, ``hunt-crossley``) refer
    to for as long as the contact persists.  The default ``"viscous"`` law damps
    with the fixed ratio ``damping_ratio`` of the linearised contact instead, so
    the run does not depend on that start; ``tangential_damping_ratio`` damps the
    head centre's motion along the cup wall under every law.

    ``model``: ``"hertz"`` (conformal Hertz, docs/model.md) or
    ``"elastic-foundation"``: the cup as a liner of ``liner_thickness_m`` on a
    rigid backing against a rigid head, pressure ``K_ef · overlap`` on every cup
    node with ``K_ef = (1−ν)E / ((1+ν)(1−2ν) t)`` (the field's law for
    polyethylene, and one that sees the worn cup node by node).
    """

    damping: str = "viscous"
    restitution_coefficient: float = 0.9
    #: ζ of contact.damping = "viscous" (docs/model.md, "Damping")
    damping_ratio: float = 0.2
    #: ζ_t of the head centre's tangential viscous damping (every damping law)
    tangential_damping_ratio: float = 0.01
    impact_velocity_floor_m_per_s: float = 1e-4
    initial_gap_m: float = 1e-7
    model: str = "hertz"
    liner_thickness_m: float = 0.006


@dataclass(frozen=True)
class Friction:
    """Tangential contact law and its parameters."""

    law: str = "stribeck"
    static_coefficient: float = 0.1
    kinetic_coefficient: float = 0.065
    stribeck_velocity_m_per_s: float = 0.01
    stribeck_exponent: float = 2.0
    regularisation_velocity_m_per_s: float = 1e-3
    ambrosio_v0_m_per_s: float = 1e-4
    ambrosio_v1_m_per_s: float = 1e-3
    threlfall_v0_m_per_s: float = 1e-3
    #: law "lubricated": µ in boundary (λ <= boundary_lambda) and full-film lubrication
    boundary_coefficient: float = 0.1
    full_film_coefficient: float = 0.01


@dataclass(frozen=True)
class Body:
    """Moving body (femoral component) inertia and gravity.

    Defaults: head + stem of a cemented femoral component, 0.45 kg with its
    centre of mass 50 mm distal of the head centre (assumption within the
    0.3–0.5 kg range of femoral components (head + stem); the URDF carries the same values).
    """

    mass_kg: float = 0.45
    gravity_m_per_s2: tuple[float, float, float] = (0.0, -9.81, 0.0)


@dataclass(frozen=True)
class GaitInput:
    """Which gait drives the case."""

    name: str = "iso14242-1"
    period_s: float = 1.0
    file: str = ""
    # OpenSim/OrthoLoad input, read by hipdyn.gait.options.case_gait_options
    angles: str = ""
    forces: str = ""
    side: str = ""
    window: str = ""
    grf: str = ""
    grf_column: str = ""
    stride: int = 0


@dataclass(frozen=True)
class Integrator:
    """RKF45 tolerances, step limits, output sampling and the KKT path's Baumgarte gains.

    ``initial_step_s`` is the first trial step, ``min_step_s`` the step below
    which integration stops (underflow); the KKT path stabilises its driving
    constraints with ``Φ̈ + 2α Φ̇ + β² Φ = 0`` (``baumgarte_alpha_per_s``,
    ``baumgarte_beta_per_s``).
    """

    atol_position_m: float = 1e-11
    atol_velocity_m_per_s: float = 1e-6
    rtol: float = 1e-7
    max_step_s: float = 1e-3
    output_interval_s: float = 1e-3
    max_steps_per_cycle: int = 5_000_000
    initial_step_s: float = 1e-6
    min_step_s: float = 1e-14
    baumgarte_alpha_per_s: float = 5.0
    baumgarte_beta_per_s: float = 5.0


@dataclass(frozen=True)
class Wear:
    """Archard wear and the geometry-update schedule (docs/model.md, docs/worn_contact.md).

    Each geometry update simulates ``warmup_cycles`` (no wear recorded) and
    then ``run.cycles`` measured cycles; their mean per-cycle depth times the
    update interval ΔN is added to the surfaces, until ``horizon_Mc``.
    ``cell_level`` is the icosphere level of the coarse cells the wear kernel
    uses to find the nodes in the contact patch (a speed setting: results do
    not depend on it).
    """

    enabled: bool = True
    horizon_Mc: float = 2.0
    update_interval_Mc: float = 0.5
    warmup_cycles: int = 1
    mesh_level: int = 6
    #: "auto": "solved" for hard-on-hard couples, "hertz" for polyethylene (Case.wear_pressure)
    pressure: str = "auto"
    cell_level: int = 3
    #: "solved" pressure only: ΔN from the stability bound (False: always update_interval_Mc)
    adaptive_interval: bool = True
    #: lowest amplification factor an update may have (−1 unstable, 0 monotone)
    min_amplification: float = 0.0
    #: re-run the dynamics of the measured cycle at least this often [Mc]
    dynamics_interval_Mc: float = 0.5
    #: cells per side of the contact grid the pressure is solved on
    contact_grid_cells: int = 48
    #: solve the pressure at every n-th loaded output row
    solve_every_rows: int = 8
    #: "material" (relative surface velocity, the wear) or "contact-point" (the travel of
    #: the geometric contact point; reported beside, hipdyn.tribology)
    sliding_definition: str = "material"
    #: "none" or "regime": the wear factor times m(λ) in post-processing (hipdyn.tribology)
    lambda_factor: str = "none"
    #: m(λ) in full-film lubrication (λ >= lubrication.full_film_lambda)
    full_film_wear_multiplier: float = 0.0


@dataclass(frozen=True)
class Lubrication:
    """Lubricant and surfaces for the film-thickness estimate (:mod:`hipdyn.lubrication`).

    ``composite_roughness_m`` unset (None) takes the couple's cited value;
    ``entraining_velocity``: ``"gait"`` (|ω_t| R_head / 2 from the gait's
    angular velocity) or ``"slip"`` (half the simulated slip speed).
    """

    viscosity_Pa_s: float = 0.002
    composite_roughness_m: float | None = None
    boundary_lambda: float = 1.0
    full_film_lambda: float = 3.0
    entraining_velocity: str = "gait"


@dataclass(frozen=True)
class Run:
    """What to run: number of cycles of dynamics and the mode."""

    cycles: int = 1
    mode: str = "dynamic"
    path: str = "reduced"


SECTIONS: dict[str, type] = {
    "geometry": Geometry,
    "material": Material,
    "contact": Contact,
    "friction": Friction,
    "body": Body,
    "gait": GaitInput,
    "integrator": Integrator,
    "wear": Wear,
    "lubrication": Lubrication,
    "run": Run,
    "microseparation": Microseparation,
}

# law names come from the one registry of each family
DAMPING_LAWS = tuple(DAMPING)
FRICTION_LAWS = tuple(_FRICTION)
RUN_MODES = ("dynamic", "quasistatic")
CONTACT_MODELS = tuple(NORMAL_CONTACT)
RUN_PATHS = ("reduced", "kkt")
PRESSURE_MODES = tuple(WEAR_PRESSURE)
ENTRAINING_VELOCITIES = ("gait", "slip")
SLIDING_DEFINITIONS = ("material", "contact-point")
LAMBDA_FACTORS = ("none", "regime")


#: both elastic moduli at least this: a hard-on-hard couple (metal, ceramic) [Pa]
HARD_MODULUS_PA = 50e9


@dataclass(frozen=True)
class Case:
    """All inputs of one simulation (SI units)."""

    geometry: Geometry = field(default_factory=Geometry)
    material: Material = field(default_factory=Material)
    contact: Contact = field(default_factory=Contact)
    friction: Friction = field(default_factory=Friction)
    body: Body = field(default_factory=Body)
    gait: GaitInput = field(default_factory=GaitInput)
    integrator: Integrator = field(default_factory=Integrator)
    wear: Wear = field(default_factory=Wear)
    lubrication: Lubrication = field(default_factory=Lubrication)
    run: Run = field(default_factory=Run)
    microseparation: Microseparation = field(default_factory=Microseparation)

    @property
    def wear_pressure(self) -> str:
        """The wear-pressure mode in force: ``wear.pressure``, with ``"auto"`` resolved.

        ``"auto"`` is the pressure solved on the worn gap (``"solved"``) for
        hard-on-hard couples (CoC, MoM, CoM: both moduli >= HARD_MODULUS_PA) and
        the Hertz patch (``"hertz"``) for a polyethylene liner, whose solved
        foundation path is slower and less tested.
        """
        if self.wear.pressure != "auto":
            return self.wear.pressure
        m = self.material
        hard = min(m.head_youngs_modulus_Pa, m.cup_youngs_modulus_Pa) >= HARD_MODULUS_PA
        return "solved" if hard else "hertz"

    def replace(self, **changes: dict[str, Any]) -> Case:
        """Copy with some fields changed: ``case.replace(friction={"law": "none"})``.

        Setting ``material={"couple": NAME}`` also sets the keys the couple carries
        (radial clearance, contact model, liner thickness) unless the same call gives them.
        """
        changes = with_couple_defaults(changes, "override")
        new = {}
        for section, values in changes.items():
            if section not in SECTIONS:
                raise CaseError(_unknown("section", section, SECTIONS, "the case"))
            new[section] = _build_section(section, values, getattr(self, section), "override")
        return validate(dataclasses.replace(self, **new))

    def to_dict(self) -> dict[str, dict[str, Any]]:
        out = {}
        for name in SECTIONS:
            sec = dataclasses.asdict(getattr(self, name))
            out[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in sec.items()}
        return out

    def to_toml(self) -> str:
        """TOML text with every resolved parameter (SI keys)."""
        lines = ["# hipdyn case: every parameter, SI units in the key names", ""]
        for name, values in self.to_dict().items():
            lines.append(f"[{name}]")
            for key, value in values.items():
                if value is None:  # unset optional value: TOML has no null
                    lines.append(f"# {key}: not set (the default applies)")
                    continue
                lines.append(f"{key} = {_toml_value(value)}")
            lines.append("")
        return "\n".join(lines)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _with_users_unit(key: str, names: set[str]) -> str | None:
    """The closest field of ``names`` spelt in the unit suffix the user wrote, for the
    "did you mean" hint (``radial_clearence_um`` → ``radial_clearance_um``)."""
    for alias, (si, _) in sorted(UNIT_ALIASES.items(), key=lambda kv: -len(kv[0])):
        if key.endswith("_" + alias):
            stems = {n[: -len(si)]: n for n in names if n.endswith("_" + si)}
            close = difflib.get_close_matches(key[: -len(alias)], list(stems), n=1, cutoff=0.5)
            if close:
                return close[0] + alias
    return None


def resolve_key(key: str, names: set[str]) -> tuple[str, float]:
    """Map a user key (maybe in another unit suffix) to the SI field name and factor.

    Raises KeyError when ``key`` names no field of ``names``.
    """
    if key in names:
        return key, 1.0
    for alias, (si, factor) in sorted(UNIT_ALIASES.items(), key=lambda kv: -len(kv[0])):
        suffix = "_" + alias
        if key.endswith(suffix):
            candidate = key[: -len(suffix)] + "_" + si
            if candidate in names:
                return candidate, factor
    raise KeyError(key)


#: ``[material]`` shorthands that set both surfaces' ``{side}_{key}`` (a per-surface key wins)
BOTH_FACTORS = "wear_factor_m2_per_N"
BOTH_SURFACES = (BOTH_FACTORS, "critical_pressure_Pa", "severe_factor_ratio")


def section_field_types(section: str) -> dict[str, str]:
    """Key name -> type name of every key a section accepts in SI spelling (its fields, and
    for ``[material]`` the both-surfaces shorthands of ``BOTH_SURFACES``)."""
    types = {f.name: f.type for f in fields(SECTIONS[section])}
    if section == "material":
        types.update(dict.fromkeys(BOTH_SURFACES, "float"))
    return types


def with_couple_defaults(data: dict[str, Any], where: str) -> dict[str, Any]:
    """``data`` with the keys its ``material.couple`` carries added beneath the given ones.

    A couple brings its radial clearance, contact model and liner thickness; a key that
    ``data`` gives for the same field (in any unit spelling) wins.
    """
    mat = data.get("material")
    if not isinstance(mat, dict) or not isinstance(mat.get("couple"), str):
        return data
    out = dict(data)
    for section, defaults in couple_for(mat["couple"], where).case_defaults().items():
        given = out.get(section, {})
        if not isinstance(given, dict):
            continue  # reported by _build_section
        names = {f.name for f in fields(SECTIONS[section])}
        explicit = set()
        for key in given:
            with suppress(KeyError):  # reported by _build_section with the closest key
                explicit.add(resolve_key(key, names)[0])
        out[section] = {**{k: v for k, v in defaults.items() if k not in explicit}, **given}
    return out


def _build_section(name: str, values: dict[str, Any], base, where: str):
    if not isinstance(values, dict):
        raise CaseError(f"{where}: [{name}] must be a table of key = value pairs")
    types = section_field_types(name)
    names = set(types)
    kwargs = {}
    spelt: dict[str, str] = {}  # field -> the key that set it (a unit spelling may repeat it)
    for key, value in values.items():
        if (name, key) in RENAMED_KEYS:
            raise CaseError(f"{where}: {RENAMED_KEYS[name, key](value)}")
        try:
            field_name, factor = resolve_key(key, names)
        except KeyError:
            raise CaseError(_unknown(f"key in [{name}]", key, names, where,
                                     _with_users_unit(key, names))) from None
        si = coerce_value(value, factor, types[field_name], f"{where}: {name}.{key}")
        if field_name in spelt:
            _check_same_value(name, spelt[field_name], values[spelt[field_name]], key, value,
                              kwargs[field_name], si, where)
        spelt[field_name] = key
        kwargs[field_name] = si
    if name == "material":
        for short in BOTH_SURFACES:
            both = kwargs.pop(short, None)
            if both is not None:  # the per-surface keys, when also given, win
                kwargs.setdefault(f"head_{short}", both)
                kwargs.setdefault(f"cup_{short}", both)
        if "couple" in kwargs:
            overrides = {k: v for k, v in kwargs.items() if k != "couple"}
            return dataclasses.replace(couple_for(kwargs["couple"], where).material,
                                       **overrides)
    return dataclasses.replace(base, **kwargs)


def _check_same_value(section: str, first_key: str, first_raw: Any, key: str, raw: Any,
                      first_si: Any, si: Any, where: str) -> None:
    """Refuse one field given twice in two unit spellings with different values.

    Equal values (``radial_clearance_um = 50`` and ``radial_clearance_m = 5e-5``) are
    accepted: they say the same thing; anything else would let the later key win
    silently.
    """
    same = first_si == si
    if not same and isinstance(si, float) and isinstance(first_si, float):
        same = math.isclose(first_si, si, rel_tol=1e-9, abs_tol=0.0)
    if not same:
        raise CaseError(f"{where}: [{section}] sets one quantity twice with different values: "
                        f"{first_key} = {first_raw!r} and {key} = {raw!r}; keep one of the two "
                        "keys")


def coerce_value(value: Any, factor: float, typ: str, where: str):
    """Check ``value`` against the field type name ``typ`` and convert it to SI.

    Raises CaseError naming ``where`` when the type is wrong or the number is not finite.
    """
    if value is None and typ.endswith("| None"):  # an optional value left unset
        return None
    if typ == "str":
        if not isinstance(value, str):
            raise CaseError(f"{where}: expected a text value in quotes, got {value!r}")
        return value
    if typ == "bool":
        if not isinstance(value, bool):
            raise CaseError(f"{where}: expected true or false, got {value!r}")
        return value
    if typ == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise CaseError(f"{where}: expected a whole number, got {value!r}")
        return value
    if typ.startswith("tuple"):
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise CaseError(f"{where}: expected a list of three numbers, got {value!r}")
        return tuple(coerce_value(v, factor, "float", where) for v in value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{where}: expected a number, got {value!r}")
    out = float(value) * factor
    if not math.isfinite(out):
        raise CaseError(f"{where}: expected a finite number, got {value!r}")
    return out


def case_from_dict(data: dict[str, Any], where: str = "case") -> Case:
    """Build and validate a :class:`Case` from nested dictionaries."""
    case = Case()
    new = {}
    data = with_couple_defaults(data, where)
    for section, values in data.items():
        if section not in SECTIONS:
            raise CaseError(_unknown("section", section, SECTIONS, where))
        new[section] = _build_section(section, values, getattr(case, section), where)
    try:
        return validate(dataclasses.replace(case, **new))
    except CaseError as exc:
        raise CaseError(f"{where}: {exc}") from None


def read_toml(path: str | Path, kind: str = "case") -> tuple[str, dict]:
    """Text and parsed content of a TOML input file (a case, a sweep ...).

    Raises
    ------
    CaseError
        Missing or unreadable file, or a TOML syntax error (with its line and
        column), naming the file.
    """
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise CaseError(f"{path}: no such {kind} file; give the path of a "
                        f"{kind.upper()}.toml") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: cannot read the {kind} file as UTF-8 text ({exc})") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}; fix that line and run again") from None


def load_case(path: str | Path) -> Case:
    """Read CASE.toml.

    Raises
    ------
    CaseError
        Unreadable file, TOML syntax error (with its line and column), unknown
        key, wrong type or impossible value.
    """
    return case_from_dict(read_toml(path, "case")[1], str(path))


def _require(cond: bool, msg: str) -> None:
    if not cond:
        raise CaseError(msg)


def validate(case: Case) -> Case:
    """Check that a case is physically possible; return it unchanged.

    Raises
    ------
    CaseError
        Naming the parameter, its value and the admissible range.
    """
    g, m, c, f, b, i = (case.geometry, case.material, case.contact, case.friction,
                        case.body, case.integrator)
    _require(g.head_radius_m > 0, f"geometry.head_radius_m = {g.head_radius_m}: must be > 0")
    _require(g.head_radius_m < 0.1,
             f"geometry.head_radius_m = {g.head_radius_m} m: heads are 0.011–0.03 m; "
             "did you give millimetres? use head_radius_mm")
    _require(g.radial_clearance_m > 0,
             f"geometry.radial_clearance_m = {g.radial_clearance_m}: must be > 0 "
             "(the cup must be larger than the head)")
    _require(g.radial_clearance_m < 0.1 * g.head_radius_m,
             f"geometry.radial_clearance_m = {g.radial_clearance_m} m is larger than 10 % of the "
             "head radius; clearances are 1e-5–5e-4 m (did you mean radial_clearance_um?)")
    _require(90 < g.bearing_arc_deg < 180,
             f"geometry.bearing_arc_deg = {g.bearing_arc_deg}: must be in (90, 180) (the "
             "angle the cup's spherical bearing surface subtends; liners have 150–175°)")
    _require(g.rim_edge_radius_m > 0,
             f"geometry.rim_edge_radius_m = {g.rim_edge_radius_m} m: must be > 0 (the radius "
             "rounding the cup's rim; a sharp corner has no resolvable edge pressure; liners "
             "have 0.2–4 mm, e.g. rim_edge_radius_mm = 1)")
    _require(g.rim_edge_radius_m <= 0.25 * g.head_radius_m,
             f"geometry.rim_edge_radius_m = {g.rim_edge_radius_m} m: must be at most a "
             "quarter of the head radius (rim edge radii are 0.2–4 mm; did you give "
             "millimetres? use rim_edge_radius_mm)")
    check_angles(g.cup_inclination_deg, g.cup_anteversion_deg, g.cup_angle_convention)
    validate_material(m, case.wear.pressure)
    _require(c.damping in DAMPING_LAWS, _unknown("damping law", c.damping, DAMPING_LAWS,
                                                  "contact.damping"))
    _require(0 <= c.damping_ratio <= 10,
             f"contact.damping_ratio = {c.damping_ratio}: must be in [0, 10] (ζ of the "
             "viscous damping law; 1 is critical damping)")
    _require(0 <= c.tangential_damping_ratio <= 10,
             f"contact.tangential_damping_ratio = {c.tangential_damping_ratio}: must be in "
             "[0, 10] (ζ_t of the head centre's tangential damping; 0 switches it off)")
    _require(0 < c.restitution_coefficient <= 1,
             f"contact.restitution_coefficient = {c.restitution_coefficient}: must be in (0, 1]")
    _require(c.impact_velocity_floor_m_per_s > 0,
             "contact.impact_velocity_floor_m_per_s must be > 0")
    _require(c.model in CONTACT_MODELS, _unknown("contact model", c.model, CONTACT_MODELS,
                                                 "contact.model"))
    _require(0 < c.liner_thickness_m < g.head_radius_m,
             f"contact.liner_thickness_m = {c.liner_thickness_m}: must be > 0 and below the "
             "head radius (liners are 3–12 mm; use liner_thickness_mm)")
    _require(not (c.model == "elastic-foundation" and case.run.mode == "quasistatic"),
             "run.mode = 'quasistatic' supports contact.model = 'hertz' only")
    _require(0 <= c.initial_gap_m < g.radial_clearance_m,
             f"contact.initial_gap_m = {c.initial_gap_m}: must be in [0, radial clearance)")
    _require(f.law in FRICTION_LAWS, _unknown("friction law", f.law, FRICTION_LAWS,
                                              "friction.law"))
    _require(0 <= f.kinetic_coefficient <= f.static_coefficient <= 2,
             f"friction: need 0 <= kinetic ({f.kinetic_coefficient}) <= static "
             f"({f.static_coefficient}) <= 2")
    for name in ("stribeck_velocity_m_per_s", "regularisation_velocity_m_per_s",
                 "ambrosio_v0_m_per_s", "threlfall_v0_m_per_s"):
        _require(getattr(f, name) > 0, f"friction.{name} must be > 0")
    _require(f.ambrosio_v1_m_per_s > f.ambrosio_v0_m_per_s,
             "friction.ambrosio_v1_m_per_s must exceed ambrosio_v0_m_per_s")
    _require(f.stribeck_exponent > 0, "friction.stribeck_exponent must be > 0")
    _require(0 <= f.full_film_coefficient <= f.boundary_coefficient <= 2,
             f"friction: need 0 <= full_film_coefficient ({f.full_film_coefficient}) <= "
             f"boundary_coefficient ({f.boundary_coefficient}) <= 2")
    _require(0.01 <= b.mass_kg <= 50, f"body.mass_kg = {b.mass_kg}: expected 0.01–50 kg")
    _require(case.gait.period_s > 0, "gait.period_s must be > 0")
    _require(i.atol_position_m > 0 and i.atol_velocity_m_per_s > 0 and 0 < i.rtol < 1,
             "integrator tolerances must be > 0 (and rtol < 1)")
    _require(1e-5 <= i.output_interval_s <= 0.1,
             f"integrator.output_interval_s = {i.output_interval_s:g}: must be in [1e-5, 0.1] s "
             "(1e-3 samples a 1 s cycle 1000 times)")
    _require(i.max_step_s > 0, "integrator.max_step_s must be > 0")
    _require(1000 <= i.max_steps_per_cycle <= 1_000_000_000,
             f"integrator.max_steps_per_cycle = {i.max_steps_per_cycle}: must be in [1000, 1e9]")
    _require(0 < i.min_step_s <= i.initial_step_s <= i.max_step_s,
             "integrator: need 0 < min_step_s <= initial_step_s <= max_step_s")
    _require(i.baumgarte_alpha_per_s >= 0 and i.baumgarte_beta_per_s >= 0,
             "integrator.baumgarte_alpha_per_s and baumgarte_beta_per_s must be >= 0")
    w = case.wear
    _require(w.horizon_Mc > 0 and 0 < w.update_interval_Mc <= w.horizon_Mc,
             f"wear: need 0 < update_interval_Mc ({w.update_interval_Mc}) <= horizon_Mc "
             f"({w.horizon_Mc})")
    _require(w.horizon_Mc / w.update_interval_Mc <= 10_000,
             "wear: more than 10 000 geometry updates; raise update_interval_Mc")
    _require(0 <= w.warmup_cycles <= 100,
             f"wear.warmup_cycles = {w.warmup_cycles}: must be in 0–100")
    _require(1 <= w.cell_level <= 5, f"wear.cell_level = {w.cell_level}: must be 1–5 "
             "(icosphere level of the cells that find the contact patch)")
    _require(3 <= w.mesh_level <= 8, f"wear.mesh_level = {w.mesh_level}: must be 3–8 "
             "(6 gives ~1.1° node spacing)")
    _require(w.pressure in PRESSURE_MODES or w.pressure == "auto",
             _unknown("pressure mode", w.pressure, (*PRESSURE_MODES, "auto"),
                      "wear.pressure"))
    _require(w.sliding_definition in SLIDING_DEFINITIONS,
             _unknown("sliding definition", w.sliding_definition, SLIDING_DEFINITIONS,
                      "wear.sliding_definition"))
    _require(w.lambda_factor in LAMBDA_FACTORS,
             _unknown("λ wear factor", w.lambda_factor, LAMBDA_FACTORS, "wear.lambda_factor"))
    _require(0 <= w.full_film_wear_multiplier <= 1,
             f"wear.full_film_wear_multiplier = {w.full_film_wear_multiplier}: must be in [0, 1]")
    validate_lubrication(case.lubrication)
    _require(1 <= case.run.cycles <= 1000,
             f"run.cycles = {case.run.cycles}: must be in 1–1000 (cycles per geometry update)")
    _require(16 <= w.contact_grid_cells <= 256,
             f"wear.contact_grid_cells = {w.contact_grid_cells}: must be 16–256 (48 resolves "
             "a 3.5 mm patch with ~15 cells per radius)")
    _require(w.solve_every_rows >= 1, "wear.solve_every_rows must be >= 1")
    _require(w.dynamics_interval_Mc > 0, "wear.dynamics_interval_Mc must be > 0")
    _require(-1.0 < w.min_amplification < 1.0,
             f"wear.min_amplification = {w.min_amplification}: must be in (−1, 1) "
             "(−1 is the stability limit of the update, 0 keeps it monotone)")
    _require(case.run.mode in RUN_MODES, _unknown("mode", case.run.mode, RUN_MODES, "run.mode"))
    _require(case.run.path in RUN_PATHS, _unknown("path", case.run.path, RUN_PATHS, "run.path"))
    validate_microseparation(case.microseparation, g, case.run.mode, case.run.path)
    return case


def validate_material(m: Material, pressure: str) -> None:
    """Each surface's constants, density, wear law and factor (CaseError naming the key)."""
    for side in ("head", "cup"):
        e = getattr(m, f"{side}_youngs_modulus_Pa")
        nu = getattr(m, f"{side}_poisson_ratio")
        _require(1e8 <= e <= 2e12,
                 f"material.{side}_youngs_modulus_Pa = {e:g}: expected 1e8–2e12 Pa "
                 "(use youngs_modulus_GPa for gigapascals)")
        _require(0 <= nu < 0.5, f"material.{side}_poisson_ratio = {nu}: must be in [0, 0.5)")
        rho = m.density(side)
        _require(300 <= rho <= 25_000,
                 f"material.{side}_density_kg_per_m3 = {rho:g}: expected 300–25000 kg/m³ "
                 "(polyethylene ~935, alumina ~3950, CoCrMo ~8300)")
        law = getattr(m, f"{side}_wear_law")
        _require(law in WEAR_LAWS, _unknown("wear law", law, WEAR_LAWS,
                                            f"material.{side}_wear_law"))
        k = m.factor(side)
        _require(0 <= k < 1e-12,
                 f"material.{side}_wear_factor_m2_per_N = {k:g}: must be >= 0 and is "
                 "1e-19–1e-14 m²/N for hip couples (use "
                 f"{side}_wear_factor_mm3_per_N_m for mm³/(N·m))")
        c = getattr(m, f"{side}_wear_area_coefficient")
        _require(0 <= c < 1e-5,
                 f"material.{side}_wear_area_coefficient = {c:g}: must be >= 0 (depth per metre "
                 "slid in contact; polyethylene ~1e-9)")
        _require(law != "contact-area" or c > 0,
                 f"material.{side}_wear_area_coefficient must be > 0 for "
                 f"{side}_wear_law = 'contact-area'")
    _require(0 < m.cross_shear_reference_ratio <= 0.5,
             f"material.cross_shear_reference_ratio = {m.cross_shear_reference_ratio}: must be "
             "in (0, 0.5] (CS of the reference cycle)")
    _require(0 <= m.cross_shear_floor_fraction <= 1,
             f"material.cross_shear_floor_fraction = {m.cross_shear_floor_fraction}: must be in "
             "[0, 1] (k at CS = 0 over k at the reference)")
    _require(0 < m.cross_shear_saturation_ratio <= 0.5,
             f"material.cross_shear_saturation_ratio = {m.cross_shear_saturation_ratio}: must be "
             "in (0, 0.5]")
    check_transition(m)
    msg = check_law_pressure(m, pressure)
    _require(msg is None, msg or "")


def validate_lubrication(lub: Lubrication) -> None:
    _require(lub.viscosity_Pa_s > 0,
             f"lubrication.viscosity_Pa_s = {lub.viscosity_Pa_s}: must be > 0 (bovine serum "
             "~0.001-0.002 Pa s; use viscosity_mPa_s for millipascal-seconds)")
    _require(lub.viscosity_Pa_s < 1.0,
             f"lubrication.viscosity_Pa_s = {lub.viscosity_Pa_s}: above 1 Pa s; did you give "
             "millipascal-seconds? use viscosity_mPa_s")
    r = lub.composite_roughness_m
    _require(r is None or r > 0,
             f"lubrication.composite_roughness_m = {r}: must be > 0 (omit it for the couple's "
             "value; use composite_roughness_nm for nanometres)")
    _require(r is None or r < 1e-4,
             f"lubrication.composite_roughness_m = {r} m: above 100 µm; did you give "
             "nanometres? use composite_roughness_nm")
    _require(0 < lub.boundary_lambda < lub.full_film_lambda,
             f"lubrication: need 0 < boundary_lambda ({lub.boundary_lambda}) < "
             f"full_film_lambda ({lub.full_film_lambda})")
    _require(lub.entraining_velocity in ENTRAINING_VELOCITIES,
             _unknown("entraining velocity", lub.entraining_velocity, ENTRAINING_VELOCITIES,
                      "lubrication.entraining_velocity"))
