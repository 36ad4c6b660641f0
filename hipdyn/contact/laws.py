"""Contact laws, one registry per family: normal contact, damping, friction.

Contract shared by every law
----------------------------
* A law is a small class built from the case (``from_case``), with a ``name``
  (the CASE.toml spelling).  Friction laws also carry an integer ``code`` that
  selects the same law inside the compiled kernel
  :func:`hipdyn.contact.law_kernels.friction_coefficient`,
  which reads each law's numbers from the parameter record by field name.
* Its Python methods evaluate the law on arrays by calling the compiled
  kernels, so what the tests check is exactly what the hot loop runs.
* It writes its own numbers into the kernel parameter record by field name
  (``write_params``); no slot order to keep.
* SI units throughout: m, m/s, N, Pa.
* ``case`` arguments are :class:`hipdyn.params.Case`; they carry no type
  annotation: the case comes after the laws in the layers (docs/architecture.md),
  and an annotation import, even under ``TYPE_CHECKING``, would run against them.
* It is registered in this module's registry of its family
  (:data:`NORMAL_CONTACT`, :data:`DAMPING`, :data:`FRICTION_LAWS`); the case
  validation (:mod:`hipdyn.validation`), the command line and sweeps read the
  allowed names from there, so a new law is one class here (plus, for friction,
  its branch in :func:`hipdyn.contact.law_kernels.friction_coefficient` and any new fields in
  :data:`hipdyn.layout.PARAMS`).

Normal-contact models
---------------------
A model's ``kernel_data`` is what :func:`hipdyn.contact.kernel.contact` reads
for it: ``None`` for Hertz (nothing beyond the parameters), a
:class:`hipdyn.layout.Foundation` for the elastic foundation.  The kernel tells
the models apart by that argument's type (``if foundation is None``), so each
compiles to its own code.  A new model (e.g. a worn-gap pressure table) adds a
class here, its data named tuple in :mod:`hipdyn.layout`, and one argument of
that type (``None`` for the other models) with its branch in
:func:`hipdyn.contact.kernel.contact`.

Normal force (Lankarani & Nikravesh 1990; Flores et al. 2011; Hunt & Crossley
1975)::

    F_N = K δ^1.5 [1 + χ δ̇ / δ̇⁻],   F_N >= 0

with δ̇⁻ the impact velocity of the current contact event (floored) and χ
depending on the restitution coefficient cₑ and the law.

Friction: ``F_T = −µ_eff(|v_T|) F_N v_T / |v_T|`` where ``µ_eff`` includes the
regularisation near zero slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hipdyn.contact.law_codes import (
    FILM_COEFFICIENT,
    FILM_LOAD_EXPONENT,
    FILM_SPEED_EXPONENT,
    FRICTION_AMBROSIO,
    FRICTION_LUBRICATED,
    FRICTION_NONE,
    FRICTION_STRIBECK,
    FRICTION_THRELFALL,
)
from hipdyn.layout import Foundation, new_params
from hipdyn.roughness import composite_roughness_m


@dataclass(frozen=True)
class HertzContact:
    """Hertz theory of a sphere inside a conforming spherical cup.

    Attributes
    ----------
    effective_modulus_Pa : float
        ``E*``, with ``1/E* = (1−ν₁²)/E₁ + (1−ν₂²)/E₂``.
    effective_radius_m : float
        ``R* = R_head R_cup / (R_cup − R_head)``.
    """

    effective_modulus_Pa: float
    effective_radius_m: float

    @classmethod
    def from_case(cls, case) -> HertzContact:
        g, m = case.geometry, case.material
        inv_e = ((1 - m.head_poisson_ratio**2) / m.head_youngs_modulus_Pa
                 + (1 - m.cup_poisson_ratio**2) / m.cup_youngs_modulus_Pa)
        r_star = g.head_radius_m * g.cup_radius_m / g.radial_clearance_m
        return cls(1.0 / inv_e, r_star)

    def write_params(self, params: np.ndarray) -> None:
        """Set the Hertz stiffness, E* and R* in the kernel parameter record."""
        params["hertz_stiffness_N_per_m1_5"] = self.stiffness
        params["effective_modulus_Pa"] = self.effective_modulus_Pa
        params["effective_radius_m"] = self.effective_radius_m

    @property
    def stiffness(self) -> float:
        """``K = (4/3) E* √R*`` [N/m^1.5]."""
        return 4.0 / 3.0 * self.effective_modulus_Pa * math.sqrt(self.effective_radius_m)

    def force(self, penetration_m):
        """Elastic force ``K δ^1.5`` [N] (zero when separated)."""
        d = np.maximum(np.asarray(penetration_m, dtype=float), 0.0)
        return self.stiffness * d**1.5

    def penetration(self, force_N):
        """Static penetration ``(F/K)^(2/3)`` [m]."""
        return (np.asarray(force_N, dtype=float) / self.stiffness) ** (2.0 / 3.0)

    def contact_radius(self, force_N):
        """Patch radius ``a = (3 F R* / (4 E*))^(1/3)`` [m]."""
        f = np.asarray(force_N, dtype=float)
        return (3.0 * f * self.effective_radius_m / (4.0 * self.effective_modulus_Pa)) ** (1 / 3)

    def peak_pressure(self, force_N):
        """``p0 = 3F / (2π a²)`` [Pa]."""
        f = np.asarray(force_N, dtype=float)
        return 3.0 * f / (2.0 * np.pi * self.contact_radius(f) ** 2)

    def pressure(self, force_N, rho_m):
        """Hertz ellipsoid ``p0 √(1 − ρ²/a²)`` at distance ρ from the centre [Pa]."""
        a = self.contact_radius(force_N)
        s = np.clip(1.0 - (np.asarray(rho_m) / a) ** 2, 0.0, None)
        return self.peak_pressure(force_N) * np.sqrt(s)


@dataclass(frozen=True)
class DampingLaw:
    """Hysteresis damping ``F = K δ^1.5 (1 + χ δ̇/δ̇⁻)``; subclasses give χ(cₑ).

    Every damping law but ``"none"`` (the undamped contact) also carries the
    tangential viscous damping of the head centre, ``F_t = −c_t ė_t`` with
    ``c_t = 2ζ_t √(m F_N/|e|)``
    (:func:`tangential_damping_coefficient`; ``contact.tangential_damping_ratio``).
    """

    restitution: float
    tangential_ratio: float = 0.0
    name = "none"

    @classmethod
    def from_case(cls, case) -> DampingLaw:
        c = case.contact
        # "none" is the undamped contact: no tangential damping either
        tangential = 0.0 if cls is DampingLaw else c.tangential_damping_ratio
        return cls(c.restitution_coefficient, tangential)

    def chi(self) -> float:
        return 0.0

    def normal_scale(self, mass_kg: float) -> float:
        """``2ζ√m`` [√kg] of the viscous normal term (0: none)."""
        return 0.0

    def write_params(self, params: np.ndarray) -> None:
        """Set ``damping_chi`` and the viscous scales (reads ``mass_kg``, set before)."""
        m = float(params["mass_kg"][0])
        params["damping_chi"] = self.chi()
        params["normal_damping_scale_sqrt_kg"] = self.normal_scale(m)
        params["tangential_damping_scale_sqrt_kg"] = 2.0 * self.tangential_ratio * math.sqrt(m)

    def force(self, stiffness, delta, delta_dot, impact_velocity):
        """Normal force [N] for arrays of δ, δ̇ (compiled kernel, vectorised)."""
        from hipdyn.contact.law_kernels import normal_force

        f = np.vectorize(normal_force, otypes=[float])
        return f(stiffness, self.chi(), delta, delta_dot, impact_velocity)


@dataclass(frozen=True)
class LankaraniNikravesh(DampingLaw):
    """χ = 3(1 − cₑ²)/4 (Lankarani & Nikravesh 1990); hipdyn's default."""

    name = "lankarani-nikravesh"

    def chi(self) -> float:
        return 3.0 * (1.0 - self.restitution**2) / 4.0


@dataclass(frozen=True)
class Flores(DampingLaw):
    """χ = 8(1 − cₑ)/(5 cₑ) (Flores et al. 2011)."""

    name = "flores"

    def chi(self) -> float:
        return 8.0 * (1.0 - self.restitution) / (5.0 * self.restitution)


@dataclass(frozen=True)
class HuntCrossley(DampingLaw):
    """χ = 3(1 − cₑ)/2 (Hunt & Crossley 1975)."""

    name = "hunt-crossley"

    def chi(self) -> float:
        return 3.0 * (1.0 - self.restitution) / 2.0


@dataclass(frozen=True)
class ViscousDamping(DampingLaw):
    """Fixed damping ratio: ``F = K δ^1.5 + c(δ) δ̇``, ``c = 2ζ √(m · 1.5 F_el/δ)``; default.

    The damping is that of a linear oscillator of the head mass m on the contact's
    linearised stiffness ``dF/dδ = 1.5 K δ^0.5`` with the ratio ζ
    (``contact.damping_ratio``), at every instant: it depends on the present load
    only, not on the impact velocity of the contact event, so a run does not
    remember how it started (``contact.initial_gap_m``).  c → 0 as δ → 0, so the
    force is continuous at contact onset.  Physically it stands for the
    squeeze-film and material damping of a lubricated conformal contact, which no
    impact-restitution law describes in a contact that never separates.
    """

    ratio: float = 0.2
    name = "viscous"

    @classmethod
    def from_case(cls, case) -> ViscousDamping:
        c = case.contact
        return cls(c.restitution_coefficient, c.tangential_damping_ratio, c.damping_ratio)

    def normal_scale(self, mass_kg: float) -> float:
        return 2.0 * self.ratio * math.sqrt(mass_kg)

    def force(self, stiffness, delta, delta_dot, impact_velocity=1.0, mass_kg=1.0):
        """Normal force [N] for arrays of δ, δ̇ (compiled kernels, vectorised)."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        fe = stiffness * d**1.5
        from hipdyn.contact.law_kernels import viscous_damping_coefficient

        c = np.vectorize(viscous_damping_coefficient, otypes=[float])(
            self.normal_scale(mass_kg), fe, d)
        return np.maximum(fe + c * np.asarray(delta_dot, dtype=float), 0.0)


#: the damping registry: CASE.toml ``contact.damping`` -> law
DAMPING = {cls.name: cls for cls in (ViscousDamping, LankaraniNikravesh, Flores, HuntCrossley,
                                     DampingLaw)}


def damping_from_case(case) -> DampingLaw:
    return DAMPING[case.contact.damping].from_case(case)


@dataclass(frozen=True)
class FrictionLaw:
    """Friction law: effective coefficient µ_eff(|v_T|); ``"none"`` (µ = 0) itself.

    Contract of a friction law: a ``name`` (CASE.toml ``friction.law``), an integer
    ``code`` and its branch in the compiled
    :func:`hipdyn.contact.law_kernels.friction_coefficient`, which reads the law's
    numbers from the PARAMS record by field name; ``write_params`` writes them there (a
    law with numbers of its own extends it, and adds their fields to
    :data:`hipdyn.layout.PARAMS`).  :meth:`coefficient_at` evaluates the compiled
    law, so what the tests check is what the hot loop runs.
    """

    mu_s: float
    mu_k: float
    v_s: float
    exponent: float
    v_eps: float
    v0: float
    v1: float
    v_threlfall: float
    name = "none"
    code = FRICTION_NONE
    #: the law's coefficient carries ``tanh(v/v_ε)`` (its low-slip end is a stick law of
    #: :data:`STICK_LAWS`); the Ambrósio and Threlfall laws vanish at zero slip by their
    #: published forms and keep them
    regularised = False

    @classmethod
    def from_case(cls, case) -> FrictionLaw:
        return FRICTION_LAWS[case.friction.law]._build(case)

    @classmethod
    def _build(cls, case) -> FrictionLaw:
        f = case.friction
        return cls(f.static_coefficient, f.kinetic_coefficient, f.stribeck_velocity_m_per_s,
                   f.stribeck_exponent, f.regularisation_velocity_m_per_s,
                   f.ambrosio_v0_m_per_s, f.ambrosio_v1_m_per_s, f.threlfall_v0_m_per_s)

    def write_params(self, params: np.ndarray) -> None:
        """Set the law's code and coefficients in the kernel parameter record, by name."""
        params["friction_code"] = self.code
        params["static_coefficient"] = self.mu_s
        params["kinetic_coefficient"] = self.mu_k
        params["stribeck_velocity_m_per_s"] = self.v_s
        params["stribeck_exponent"] = self.exponent
        params["regularisation_velocity_m_per_s"] = self.v_eps
        params["ambrosio_v0_m_per_s"] = self.v0
        params["ambrosio_v1_m_per_s"] = self.v1
        params["threlfall_v0_m_per_s"] = self.v_threlfall

    def coefficient_at(self, slip_speed, entraining_speed, load_N):
        """µ_eff [−] at slip and entraining speeds [m/s] and loads [N] (compiled kernel;
        arrays broadcast, the result has their shape)."""
        params = new_params()
        self.write_params(params)
        v, u, w = np.broadcast_arrays(*(np.asarray(x, float) for x in
                                        (slip_speed, entraining_speed, load_N)))
        from hipdyn.contact.law_kernels import friction_coefficients

        out = friction_coefficients(params, v.ravel().copy(), w.ravel().copy(),
                                    u.ravel().copy())
        return out.reshape(v.shape)

    def coefficient(self, slip_speed):
        """µ_eff at slip speeds [m/s] (array in, array out)."""
        return self.coefficient_at(slip_speed, 0.0, 0.0)


@dataclass(frozen=True)
class Stribeck(FrictionLaw):
    """Velocity weakening: ``µ = µk + (µs − µk) exp(−(v/v_s)^p)``, times ``tanh(v/v_ε)``.

    The negative slope between µs and µk is what drives stick-slip
    micro-vibration (founding paper's friction case).
    """

    name = "stribeck"
    code = FRICTION_STRIBECK
    regularised = True


@dataclass(frozen=True)
class Ambrosio(FrictionLaw):
    """Ambrósio's modified Coulomb: µk times a C¹ ramp from 0 at v0 to 1 at v1."""

    name = "ambrosio"
    code = FRICTION_AMBROSIO


@dataclass(frozen=True)
class Threlfall(FrictionLaw):
    """Threlfall: ``µk (1 − exp(−3 v / v0))``."""

    name = "threlfall"
    code = FRICTION_THRELFALL


@dataclass(frozen=True)
class Lubricated(FrictionLaw):
    """Friction driven by the lubrication regime: ``µ(λ)``, off unless chosen.

    ``µ = µ_b + (µ_f − µ_b) s(λ)``, s the C¹ smooth step ``3x² − 2x³`` of
    ``x = (λ − λ_b)/(λ_f − λ_b)``: the boundary coefficient µ_b
    (``friction.boundary_coefficient``) below ``lubrication.boundary_lambda``,
    the full-film coefficient µ_f above ``full_film_lambda``, a smooth fall in
    the mixed regime (the Stribeck curve read against the film parameter λ,
    Hamrock & Dowson's regime thresholds; the step's shape is hipdyn's choice).
    λ is evaluated in the kernel at every instant from the Hamrock–Dowson film
    (:mod:`hipdyn.lubrication`) with the present contact force and the gait's
    entraining speed ``|ω × n| R_head / 2``: ``λ = A u^0.65 F_N^−0.21``, one
    coefficient A precomputed here, two powers per evaluation.  Regularised by
    ``tanh(v/v_ε)`` like the Stribeck law.
    """

    film_coefficient: float = 0.0
    boundary_lambda: float = 1.0
    full_film_lambda: float = 3.0
    boundary_coefficient: float = 0.1
    full_film_coefficient: float = 0.01
    name = "lubricated"
    code = FRICTION_LUBRICATED
    regularised = True

    #: load of :meth:`coefficient` [N] (the founding case's peak)
    reference_load_N = 3000.0

    @classmethod
    def _build(cls, case) -> Lubricated:
        lub, f = case.lubrication, case.friction
        # µ_s, µ_k of the contract are the boundary and full-film coefficients here
        base = FrictionLaw._build(case)
        return cls(f.boundary_coefficient, f.full_film_coefficient, base.v_s, base.exponent,
                   base.v_eps, base.v0, base.v1, base.v_threlfall, film_coefficient(case),
                   lub.boundary_lambda, lub.full_film_lambda, f.boundary_coefficient,
                   f.full_film_coefficient)

    def coefficient(self, slip_speed):
        """µ_eff at slip speeds [m/s] of the head over the still cup (entraining speed v/2)
        at :attr:`reference_load_N`; :meth:`coefficient_at` takes any u and load."""
        v = np.asarray(slip_speed, float)
        return self.coefficient_at(v, 0.5 * v, self.reference_load_N)

    def write_params(self, params: np.ndarray) -> None:
        super().write_params(params)
        params["film_lambda_coefficient"] = self.film_coefficient
        params["boundary_lambda"] = self.boundary_lambda
        params["full_film_lambda"] = self.full_film_lambda
        params["boundary_coefficient"] = self.boundary_coefficient
        params["full_film_coefficient"] = self.full_film_coefficient


def film_coefficient(case) -> float:
    """A of ``λ = A u^0.65 w^−0.21`` [SI]: the Hamrock–Dowson film over the roughness σ.

    ``h = 2.8 R* (η u/(E′R*))^0.65 (w/(E′R*²))^−0.21`` with E′ = 2E* and R* of the
    Hertz law (the same as :func:`hipdyn.lubrication.min_film_thickness_m`).
    """
    hertz = HertzContact.from_case(case)
    r, e = hertz.effective_radius_m, 2.0 * hertz.effective_modulus_Pa
    eta = case.lubrication.viscosity_Pa_s
    return (FILM_COEFFICIENT * r * (eta / (e * r)) ** FILM_SPEED_EXPONENT
            * (1.0 / (e * r * r)) ** FILM_LOAD_EXPONENT / composite_roughness_m(case))


#: the friction registry: CASE.toml ``friction.law`` -> law
FRICTION_LAWS = {cls.name: cls for cls in (FrictionLaw, Stribeck, Ambrosio, Threlfall,
                                           Lubricated)}


# ---- stick: the friction law's end at zero slip ------------------------------------------

@dataclass(frozen=True)
class RegularisedStick:
    """Stick as the coefficient's ``tanh(v/v_ε)``: below v_ε friction is the viscous force
    ``µ F_N v/v_ε``, so a stuck head creeps at the speed that carries the tangential load.

    Contract of a stick law: a ``name`` (CASE.toml ``friction.stick``), ``from_case`` and
    ``write_params``, which sets ``stick_elastic`` and ``tangential_stiffness_ratio`` of
    :data:`hipdyn.layout.PARAMS`.  A stick law acts on the laws whose
    :attr:`FrictionLaw.regularised` is set (Stribeck, lubricated) and leaves the others.
    The viscous slope ``µ F_N/v_ε`` (3e5 N·s/m at 3 kN) is the stiffest term of the
    head's equations whenever the head sticks: an explicit step must stay below about
    ``2.8 m v_ε/(µ F_N)`` (4 µs).
    """

    name = "regularised"

    @classmethod
    def from_case(cls, case) -> RegularisedStick:
        return cls()

    def write_params(self, params: np.ndarray) -> None:
        params["stick_elastic"] = False
        params["tangential_stiffness_ratio"] = 0.0


@dataclass(frozen=True)
class ElasticStick:
    """Stick as the contact's tangential compliance (the default).

    While the head sticks, the head's and the cup's material points that touched are
    joined by a tangential spring ``F_T = −k_t z_T``, z the head point's displacement
    from the cup point in the tangent plane; ``|F_T|`` is capped at ``µ(|v_T|) F_N`` (the
    law's sliding coefficient, without ``tanh``), and where the cap binds the head
    slides and the cup point is dragged along at ``|z| = µ F_N/k_t``
    (:mod:`hipdyn.contact.stick`).  ``k_t = κ k_n``, k_n the normal law's tangent
    stiffness ``n F/δ`` and κ the ratio of tangential to normal contact stiffness of
    the contact model (:meth:`HertzModel.tangential_stiffness_ratio`,
    :meth:`ElasticFoundationModel.tangential_stiffness_ratio`) times
    ``friction.stick_stiffness_scale``.  In sliding nothing depends on the slip speed's
    size but µ itself, so the head's equations are no stiffer than the normal contact.
    """

    ratio: float
    name = "elastic"

    @classmethod
    def from_case(cls, case) -> ElasticStick:
        model = NORMAL_CONTACT[case.contact.model]
        return cls(model.tangential_stiffness_ratio(case) * case.friction.stick_stiffness_scale)

    def write_params(self, params: np.ndarray) -> None:
        params["stick_elastic"] = True
        params["tangential_stiffness_ratio"] = self.ratio


#: the stick registry: CASE.toml ``friction.stick`` -> law
STICK_LAWS = {cls.name: cls for cls in (ElasticStick, RegularisedStick)}


def stick_from_case(case):
    """The case's stick law; the regularised one for a law without ``tanh(v/v_ε)``."""
    if not FRICTION_LAWS[case.friction.law].regularised:
        return RegularisedStick()
    return STICK_LAWS[case.friction.stick].from_case(case)


# ---- normal-contact models ---------------------------------------------------------------

class HertzModel:
    """Conformal Hertz contact ``F = K δ^1.5`` with the head centre offset as normal.

    Contract of a normal-contact model: ``name``; ``needs_surfaces`` (the kernel
    data is built from the node sets); ``kernel_data(case, head, cup,
    cell_level)``, the argument :func:`hipdyn.contact.kernel.contact` reads for
    it; ``peak_pressure_Pa(case, peak_force_N, max_penetration_m)`` for the
    per-cycle summary.
    """

    name = "hertz"
    needs_surfaces = False

    @staticmethod
    def kernel_data(case, head, cup, cell_level: int) -> None:
        return None

    @staticmethod
    def peak_pressure_Pa(case, peak_force_N: float, max_penetration_m: float) -> float:
        return float(HertzContact.from_case(case).peak_pressure(peak_force_N))

    @staticmethod
    def tangential_stiffness_ratio(case) -> float:
        """Mindlin's ``k_t/k_n = 4G*/E*`` of two elastic bodies [−].

        ``k_t = 8 G* a`` with ``1/G* = (2−ν₁)/G₁ + (2−ν₂)/G₂`` and ``k_n = 2 E* a``
        (Mindlin 1949; Johnson, Contact Mechanics, §7.2); ``2(1−ν)/(2−ν)`` for like
        materials (0.82 at ν = 0.3).
        """
        m = case.material
        inv_g = sum((2 - nu) * 2 * (1 + nu) / e for e, nu in (
            (m.head_youngs_modulus_Pa, m.head_poisson_ratio),
            (m.cup_youngs_modulus_Pa, m.cup_poisson_ratio)))
        return 4.0 / inv_g / HertzContact.from_case(case).effective_modulus_Pa


class ElasticFoundationModel:
    """Cup liner on a rigid backing: ``p_i = K_ef · overlap_i`` on every cup node.

    ``K_ef = (1−ν)E / ((1+ν)(1−2ν) t)`` with the cup's E, ν and the liner
    thickness t (rigid head).  See :class:`HertzModel` for the contract.
    """

    name = "elastic-foundation"
    needs_surfaces = True

    @staticmethod
    def modulus(case) -> float:
        """``K_ef`` [Pa/m] of the cup liner."""
        m, t = case.material, case.contact.liner_thickness_m
        e, nu = m.cup_youngs_modulus_Pa, m.cup_poisson_ratio
        return (1 - nu) * e / ((1 + nu) * (1 - 2 * nu) * t)

    @classmethod
    def kernel_data(cls, case, head, cup, cell_level: int) -> Foundation:
        """The cup nodes with their clearances beyond the sphere, the head node depths and ``K_ef``.

        A cup node's ``cup_depth_m`` is its wear depth plus the edge profile's rise
        above the bearing sphere (``radii − R_c``, zero on the bearing surface), so the
        node sum sees the rim edge fall away (:mod:`hipdyn.contact.rim`).
        """
        rise = cup.node_radii_m - cup.radius_m
        return Foundation(cup.kernel_nodes(cell_level),
                          np.ascontiguousarray(cup.contact_depth_m + rise),
                          np.ascontiguousarray(head.contact_depth_m), cls.modulus(case))

    @classmethod
    def peak_pressure_Pa(cls, case, peak_force_N: float,
                         max_penetration_m: float) -> float:
        # the largest node pressure: K_ef times the largest overlap
        return cls.modulus(case) * max(max_penetration_m, 0.0)

    @staticmethod
    def tangential_stiffness_ratio(case) -> float:
        """``k_t/k_n = (G/t)/K_ef = (1−2ν)/(2(1−ν))`` of the liner on its backing [−].

        A layer of thickness t bonded to a rigid backing resists a tangential shift of
        its surface with the shear stiffness G/t per area, and an approach with the
        confined modulus K_ef (the head rigid): 1/6 at the polyethylenes' ν = 0.4, the
        confined liner being far stiffer in compression than in shear.
        """
        nu = case.material.cup_poisson_ratio
        return (1 - 2 * nu) / (2 * (1 - nu))


#: ``K_ef`` [Pa/m] of a case's cup liner (the elastic-foundation law)
foundation_modulus = ElasticFoundationModel.modulus

#: the normal-contact registry: CASE.toml ``contact.model`` -> model
NORMAL_CONTACT = {cls.name: cls for cls in (HertzModel, ElasticFoundationModel)}
