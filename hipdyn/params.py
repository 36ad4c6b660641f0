"""The case: every parameter of a simulation, SI inside, units in the key names.

A case is a :class:`Case` made of small frozen sections.  Each field's name
ends in its SI unit (``head_radius_m``, ``youngs_modulus_Pa``); in CASE.toml the
same quantity may also be given in a common engineering unit by changing the
suffix (``radial_clearance_um = 50``, ``youngs_modulus_GPa = 375``) and is
converted on reading (:mod:`hipdyn.case_keys`).  Unknown keys are rejected with
the closest known key; the physical checks are :mod:`hipdyn.validation`.

Material couples are named parameter sets with citations
(:data:`hipdyn.couples.COUPLES`); ``material.couple = "..."`` fills the material
section and brings the keys the couple carries.  :func:`merge_layers` is the one
rule by which layers of case keys (a case file under the command line, a sweep's
base and points, :meth:`Case.replace`'s changes) and a couple's keys combine.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from hipdyn.case_keys import coerce_value, key_in_users_unit, read_toml, resolve_key, toml_value
from hipdyn.couples import Material, couple_for
from hipdyn.errors import CaseError
from hipdyn.errors import unknown_name as _unknown
from hipdyn.microseparation import Microseparation
from hipdyn.validation import AUTO_PRESSURE, validate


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
    #: ζ_t of the head centre's tangential viscous damping (every damping law): 1, the
    #: pendulum mode critically damped, calibrated on simulator evidence that lubricated
    #: ceramic bearings do not sustain friction-induced vibration (docs/model.md, "Tangential
    #: damping"; not on wear)
    tangential_damping_ratio: float = 1.0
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
    #: the zero-slip end of the Stribeck and lubricated laws (hipdyn.contact.laws.STICK_LAWS):
    #: "elastic" (the contact's tangential compliance) or "regularised" (tanh(v/v_ε))
    stick: str = "elastic"
    #: multiplier on the elastic stick's tangential stiffness k_t = κ k_n [−]
    stick_stiffness_scale: float = 1.0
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
    #: the patient's body mass [kg], as ``--body-mass`` (which wins): the mass %BW forces and
    #: the generic load need, and the one %BW figures are reported for; 0: not given
    body_mass_kg: float = 0.0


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
    then ``run.cycles`` measured cycles (a run without wear the same: its summary
    describes the settled cycles, not the start from rest); their mean per-cycle depth times the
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
    #: the shortest interval between re-runs of the measured cycle's dynamics [Mc]
    #: ("solved" pressure; it grows towards dynamics_interval_max_Mc, hipdyn.wear.rerun)
    dynamics_interval_Mc: float = 0.5
    #: the longest interval between re-runs [Mc]; it doubles towards this while a re-run
    #: changes the wear rates by at most dynamics_rate_tolerance beyond their trend
    dynamics_interval_max_Mc: float = 2.0
    #: relative change of the wear rates a re-run may bring for the interval to grow
    #: (0: the interval stays dynamics_interval_Mc)
    dynamics_rate_tolerance: float = 0.005
    #: cells per side of the contact grid the pressure is solved on
    contact_grid_cells: int = 48
    #: solve the pressure once per group of n consecutive loaded output rows (off the rim),
    #: at the group's middle row; the group's rows read that field scaled to their own force
    #: (hipdyn.wear.solve_chains.solve_groups; docs/worn_contact.md, section 2)
    solve_every_rows: int = 12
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
        if self.wear.pressure != AUTO_PRESSURE:
            return self.wear.pressure
        m = self.material
        hard = min(m.head_youngs_modulus_Pa, m.cup_youngs_modulus_Pa) >= HARD_MODULUS_PA
        return "solved" if hard else "hertz"

    def replace(self, **changes: dict[str, Any]) -> Case:
        """Copy with some fields changed: ``case.replace(friction={"law": "none"})``.

        Setting ``material={"couple": NAME}`` also sets the keys the couple carries
        (radial clearance, contact model, liner thickness) unless the same call gives them.
        """
        changes = merge_layers([changes], "override")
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
                lines.append(f"{key} = {toml_value(value)}")
            lines.append("")
        return "\n".join(lines)


#: ``[material]`` shorthands that set both surfaces' ``{side}_{key}`` (a per-surface key wins)
BOTH_FACTORS = "wear_factor_m2_per_N"
BOTH_SURFACES = (BOTH_FACTORS, "critical_pressure_Pa", "severe_factor_ratio",
                 "weibull_scale_Pa", "weibull_modulus", "damage_depth_m")


def section_field_types(section: str) -> dict[str, str]:
    """Key name -> type name of every key a section accepts in SI spelling (its fields, and
    for ``[material]`` the both-surfaces shorthands of ``BOTH_SURFACES``)."""
    types = {f.name: f.type for f in fields(SECTIONS[section])}
    if section == "material":
        types.update(dict.fromkeys(BOTH_SURFACES, "float"))
    return types


def merge_layers(layers: Iterable[dict[str, Any]], where: str) -> dict[str, Any]:
    """One case dictionary from layers of ``{section: {key: value}}``, later layers winning.

    The one rule for every layered case input: a case file under the command line's
    options, a sweep's base file, ``[base]``, entry and grid point, the changes of
    :meth:`Case.replace`.

    * A key replaces an earlier layer's value of the same field, in any unit spelling
      (``radial_clearance_um`` replaces ``radial_clearance_m``).
    * ``material.couple`` replaces the ``[material]`` keys of the earlier layers; the
      material keys of its own layer and of later ones apply on top of the couple.
    * The keys the last couple carries (its radial clearance, contact model, liner
      thickness, ...: :meth:`hipdyn.couples.Couple.case_defaults`) fill the fields that
      no layer gives.

    Unknown sections and keys, and sections that are not tables, pass through: building
    the case reports them (with the closest known name).

    Raises
    ------
    CaseError
        An unknown couple name, prefixed by ``where``.
    """
    out: dict[str, Any] = {}
    for layer in layers:
        material = layer.get("material")
        if isinstance(material, dict) and "couple" in material:
            out["material"] = {}
        for section, values in layer.items():
            if not isinstance(values, dict):
                out[section] = values
                continue
            if not isinstance(out.get(section), dict):
                out[section] = {}
            merged = out[section]
            names = set(section_field_types(section)) if section in SECTIONS else set()
            here: dict[str, str] = {}  # field -> the key of this layer that set it
            for key, value in values.items():
                target = _field_of(key, names)
                if target is not None:
                    if target in here:  # two spellings in one layer: they must agree
                        _check_spellings(section, here[target], values[here[target]], key,
                                         value, names, where)
                    here[target] = key
                    for other in [k for k in merged if _field_of(k, names) == target]:
                        del merged[other]
                merged[key] = value
    material = out.get("material")
    if not isinstance(material, dict) or not isinstance(material.get("couple"), str):
        return out
    for section, carried in couple_for(material["couple"], where).case_defaults().items():
        given = out.get(section, {})
        if not isinstance(given, dict):
            continue  # reported by _build_section
        names = {f.name for f in fields(SECTIONS[section])}
        explicit = {_field_of(key, names) for key in given}
        out[section] = {**{k: v for k, v in carried.items() if k not in explicit}, **given}
    return out


def _check_spellings(section: str, first_key: str, first: Any, key: str, value: Any,
                     names: set[str], where: str) -> None:
    """Refuse one field given twice in one layer with different values (in SI)."""
    def si(k, v):
        factor = resolve_key(k, names)[1]
        number = isinstance(v, (int, float)) and not isinstance(v, bool)
        return float(v) * factor if number else v

    _check_same_value(section, first_key, first, key, value, si(first_key, first), si(key, value),
                      where)


def _field_of(key: str, names: set[str]) -> str | None:
    """The field of ``names`` that ``key`` sets (in any unit spelling), or None."""
    try:
        return resolve_key(key, names)[0]
    except KeyError:  # reported by _build_section with the closest key
        return None


def _build_section(name: str, values: dict[str, Any], base, where: str):
    if not isinstance(values, dict):
        raise CaseError(f"{where}: [{name}] must be a table of key = value pairs")
    types = section_field_types(name)
    names = set(types)
    kwargs = {}
    for key, value in values.items():
        if (name, key) in RENAMED_KEYS:
            raise CaseError(f"{where}: {RENAMED_KEYS[name, key](value)}")
        try:
            field_name, factor = resolve_key(key, names)
        except KeyError:
            raise CaseError(_unknown(f"key in [{name}]", key, names, where,
                                     key_in_users_unit(key, names))) from None
        # merge_layers left one spelling per field (and refused two that disagree)
        kwargs[field_name] = coerce_value(value, factor, types[field_name],
                                          f"{where}: {name}.{key}")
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


def case_from_dict(data: dict[str, Any], where: str = "case") -> Case:
    """Build and validate a :class:`Case` from nested dictionaries."""
    case = Case()
    new = {}
    data = merge_layers([data], where)
    for section, values in data.items():
        if section not in SECTIONS:
            raise CaseError(_unknown("section", section, SECTIONS, where))
        new[section] = _build_section(section, values, getattr(case, section), where)
    try:
        return validate(dataclasses.replace(case, **new))
    except CaseError as exc:
        raise CaseError(f"{where}: {exc}") from None


def load_case(path: str | Path) -> Case:
    """Read CASE.toml.

    Raises
    ------
    CaseError
        Unreadable file, TOML syntax error (with its line and column), unknown
        key, wrong type or impossible value.
    """
    return case_from_dict(read_toml(path, "case")[1], str(path))


