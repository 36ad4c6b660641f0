"""The compiled forms of the contact laws (what the contact kernel inlines).

Their classes, contracts and registries are in :mod:`hipdyn.contact.laws`, which
imports this module only inside the methods that evaluate a law on arrays: the
command line reads the registries without loading numba.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hipdyn.contact.law_codes import (
    FILM_LOAD_EXPONENT,
    FILM_SPEED_EXPONENT,
    FRICTION_AMBROSIO,
    FRICTION_LUBRICATED,
    FRICTION_STRIBECK,
    FRICTION_THRELFALL,
)


@numba.njit(cache=True)
def normal_force(k, chi, delta, delta_dot, v_impact):
    """Hertz force with hysteresis damping, clipped at zero [N]."""
    if delta <= 0.0:
        return 0.0
    f = k * delta * math.sqrt(delta) * (1.0 + chi * delta_dot / v_impact)
    return f if f > 0.0 else 0.0


@numba.njit(cache=True)
def viscous_damping_coefficient(scale_sqrt_kg, f_elastic, delta, exponent=1.5):
    """``c = 2ζ √(m k_lin)`` [N·s/m] with the linearised stiffness ``k_lin = n F_el / δ``.

    ``scale_sqrt_kg`` is ``2ζ√m``; ``exponent`` n is the elastic law's, F ∝ δ^n.
    For Hertz (n = 1.5), ``1.5 F_el/δ = dF/dδ = 1.5 K δ^0.5`` exactly; for the
    elastic foundation it is the same secant estimate; the rim law has its own n.
    """
    if delta <= 0.0 or f_elastic <= 0.0:
        return 0.0
    return stiffness_damping_coefficient(scale_sqrt_kg, exponent * f_elastic / delta)


@numba.njit(cache=True)
def stiffness_damping_coefficient(scale_sqrt_kg, stiffness_N_per_m):
    """``c = 2ζ √(m k_lin)`` [N·s/m] from the linearised stiffness itself (0 when k ≤ 0).

    The kernel's form: a worn-gap table blends its rows' own stiffnesses
    (:func:`hipdyn.contact.table_law.table_stiffness`).
    """
    if stiffness_N_per_m <= 0.0:
        return 0.0
    return scale_sqrt_kg * math.sqrt(stiffness_N_per_m)


@numba.njit(cache=True)
def tangential_damping_coefficient(scale_sqrt_kg, normal_force_N, curvature_per_m):
    """``c_t = 2ζ_t √(m F_N κ_p)`` [N·s/m]: the head centre's pendulum mode in the clearance.

    Pressed against the cup by F_N, the head centre displaced along the cup wall
    is pulled back with the stiffness ``F_N κ_p``: on the sphere ``κ_p = 1/|e|`` (a
    pendulum of length |e|), on a worn-gap table the table's own
    (:func:`hipdyn.contact.table_law.pendulum_curvature`).
    """
    if normal_force_N <= 0.0 or curvature_per_m <= 0.0:
        return 0.0
    return scale_sqrt_kg * math.sqrt(normal_force_N * curvature_per_m)


@numba.njit(cache=True)
def lubricated_coefficient(film_coef, lam_b, lam_f, mu_b, mu_f, v_eps, u, w, v):
    """µ_eff of the λ-driven law at entraining speed u [m/s], load w [N], slip v [m/s].

    ``λ = A u^0.65 w^−0.21`` (Hamrock–Dowson, ``A = film_coef``);
    ``µ = µ_b + (µ_f − µ_b) s(λ)`` with the C¹ step s from 0 at λ_b to 1 at λ_f;
    times ``tanh(v/v_ε)`` (``v_eps`` 0: not regularised).
    """
    lam = 0.0
    if u > 0.0 and w > 0.0:
        lam = film_coef * u**FILM_SPEED_EXPONENT * w**FILM_LOAD_EXPONENT
    x = (lam - lam_b) / (lam_f - lam_b)
    x = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
    mu = mu_b + (mu_f - mu_b) * x * x * (3.0 - 2.0 * x)
    return mu * math.tanh(v / v_eps) if v_eps > 0.0 else mu


# inlined at numba's IR level: the contact kernel passes it the whole PARAMS record, and an
# out-of-line call measured slower there
@numba.njit(cache=True, inline="always")
def friction_coefficient(p, v, load_N, entraining_m_per_s, regularised):
    """Effective friction coefficient of the case's law at slip speed ``v`` >= 0 [m/s].

    ``p`` is the PARAMS record (``params[0]``): the law is ``p.friction_code``
    (:attr:`FrictionLaw.code`) and reads its own fields of the record by name.
    ``load_N`` [N] and ``entraining_m_per_s`` (the entraining speed, [m/s]) are read by
    the laws that depend on them (``lubricated``).  ``regularised`` multiplies the
    Stribeck and lubricated coefficients by ``tanh(v/v_ε)``; without it they are the
    sliding coefficient the elastic stick (:mod:`hipdyn.contact.stick`) caps its spring at.
    """
    code = p.friction_code
    if code == FRICTION_STRIBECK:
        mu_s, mu_k = p.static_coefficient, p.kinetic_coefficient
        v_s, v_eps = p.stribeck_velocity_m_per_s, p.regularisation_velocity_m_per_s
        mu = mu_k + (mu_s - mu_k) * math.exp(-((v / v_s) ** p.stribeck_exponent))
        return mu * math.tanh(v / v_eps) if regularised else mu
    if code == FRICTION_AMBROSIO:
        mu_k, v0, v1 = p.kinetic_coefficient, p.ambrosio_v0_m_per_s, p.ambrosio_v1_m_per_s
        if v <= v0:
            return 0.0
        if v >= v1:
            return mu_k
        s = (v - v0) / (v1 - v0)
        return mu_k * s * s * (3.0 - 2.0 * s)
    if code == FRICTION_THRELFALL:
        return p.kinetic_coefficient * (1.0 - math.exp(-3.0 * v / p.threlfall_v0_m_per_s))
    if code == FRICTION_LUBRICATED:
        return lubricated_coefficient(p.film_lambda_coefficient, p.boundary_lambda,
                                      p.full_film_lambda, p.boundary_coefficient,
                                      p.full_film_coefficient,
                                      p.regularisation_velocity_m_per_s if regularised else 0.0,
                                      entraining_m_per_s, load_N, v)
    return 0.0


@numba.njit(cache=True)
def friction_coefficients(params, slip, load, entraining):
    """:func:`friction_coefficient` (regularised) of ``params[0]`` at each of the (n,)
    arrays' entries."""
    p = params[0]
    out = np.empty(slip.shape[0])
    for i in range(slip.shape[0]):
        out[i] = friction_coefficient(p, slip[i], load[i], entraining[i], True)
    return out
