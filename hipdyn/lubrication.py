"""Lubricating film thickness and lubrication regime over the gait cycle.

The bearing is treated as a ball in a socket under isoviscous-elastic
(soft-EHL) conditions: Hamrock & Dowson's minimum film thickness for a
circular point contact (ASME J Lubr Technol 100:236, 1978), applied to hip
replacements with the ball-in-socket equivalent radius by Jin, Dowson &
Fisher (Proc IMechE H 211:247, 1997)::

    h_min = 2.8 R* (η u / (E′ R*))^0.65 (w / (E′ R*²))^−0.21

with ``R* = R_head R_cup / (R_cup − R_head)``, ``E′ = 2 E*`` (``E*`` the
composite modulus of the Hertz law), ``η`` the lubricant viscosity, ``w`` the
contact force and ``u`` the entraining velocity.

Entraining velocity [choice].  The cup is fixed and the head turns with the
femur's angular velocity ω (pelvis frame, from the gait's Euler angles and
rates).  At the contact point, direction n from the cup centre, the head's
surface moves at ``|ω × n| R_head`` and the cup's at zero; the entraining
(mean) velocity is half their sum, ``u = |ω_t| R_head / 2`` with
``ω_t = ω − (ω·n) n`` (spin about n entrains nothing).  Over the ISO 14242-1
cycle this averages 11.5 mm/s.  ``lubrication.entraining_velocity = "slip"``
uses half the simulated sliding speed instead.  The two agree while the
contact point stays put (frictionless: within 0.2 %); with friction the head
sticks and rolls inside the clearance, the sliding speed drops towards zero
although the surfaces still sweep through the moving contact, and the slip
reading then overstates boundary lubrication (40 % against 10 % of the ISO
cycle with Stribeck 0.1/0.065), which is why the gait reading is the default.

The film is a steady-state estimate at each instant: squeeze-film action
during load changes and at motion reversals (where u → 0 and so h → 0) is not
modelled, so minima are conservative.

Regime: ``λ = h_min / σ`` with σ the composite roughness
``sqrt(Ra_head² + Ra_cup²)``; boundary λ < 1, mixed 1 ≤ λ ≤ 3, full film
λ > 3 (the thresholds of Hamrock & Dowson, *Ball Bearing Lubrication*, Wiley
1981, used for hip bearings by Dowson, Proc IMechE H 215:335, 2001).
"""

from __future__ import annotations

import numpy as np

from hipdyn.contact.laws import (
    FILM_COEFFICIENT,
    FILM_LOAD_EXPONENT,
    FILM_SPEED_EXPONENT,
    HertzContact,
)
from hipdyn.errors import CaseError
from hipdyn.params import Case
from hipdyn.roughness import ROUGHNESS, SurfaceRoughness, composite_roughness_m
from hipdyn.validation import validate_lubrication

__all__ = ["HD_COEFFICIENT", "HD_LOAD_EXPONENT", "HD_SPEED_EXPONENT", "ROUGHNESS",
           "SurfaceRoughness", "add_film_columns", "composite_roughness_m",
           "effective_modulus_Pa", "entraining_velocity_m_per_s", "equivalent_radius_m",
           "femur_angular_velocity", "film_timeseries", "lubrication_summary",
           "min_film_thickness_m", "regime_fractions"]

#: coefficient and exponents of the Hamrock–Dowson isoviscous-elastic formula (the
#: λ-driven friction law's, defined with it in hipdyn.contact.laws)
HD_COEFFICIENT = FILM_COEFFICIENT
HD_SPEED_EXPONENT = FILM_SPEED_EXPONENT
HD_LOAD_EXPONENT = FILM_LOAD_EXPONENT

M_TO_NM = 1e9


def effective_modulus_Pa(case: Case) -> float:
    """E′ = 2 E* [Pa], E* of the Hertz law (:class:`hipdyn.contact.laws.HertzContact`)."""
    return 2.0 * HertzContact.from_case(case).effective_modulus_Pa


def equivalent_radius_m(case: Case) -> float:
    """Ball-in-socket equivalent radius ``R* = R_head R_cup / c`` [m] of the Hertz law."""
    return HertzContact.from_case(case).effective_radius_m


def min_film_thickness_m(load_N, entraining_velocity_m_per_s, viscosity_Pa_s: float,
                         radius_m: float, modulus_Pa: float) -> np.ndarray:
    """Hamrock–Dowson isoviscous-elastic minimum film thickness [m].

    Parameters
    ----------
    load_N : array_like, shape (n,)
        Contact force w [N]; rows with w ≤ 0 give NaN (no load-bearing film).
    entraining_velocity_m_per_s : array_like, shape (n,)
        Entraining velocity u ≥ 0 [m/s]; u = 0 gives h = 0.
    viscosity_Pa_s : float
        η [Pa·s], > 0.
    radius_m : float
        Equivalent radius R* [m].
    modulus_Pa : float
        Effective modulus E′ [Pa].

    Returns
    -------
    numpy.ndarray, shape (n,)
    """
    if not viscosity_Pa_s > 0:
        raise CaseError(f"lubrication.viscosity_Pa_s = {viscosity_Pa_s}: must be > 0")
    w = np.asarray(load_N, dtype=float)
    u = np.abs(np.asarray(entraining_velocity_m_per_s, dtype=float))
    speed = viscosity_Pa_s * u / (modulus_Pa * radius_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        load = w / (modulus_Pa * radius_m**2)
        h = (HD_COEFFICIENT * radius_m * speed**HD_SPEED_EXPONENT
             * np.where(w > 0, load, np.nan) ** HD_LOAD_EXPONENT)
    return h


def femur_angular_velocity(gait, t) -> np.ndarray:
    """Angular velocity of the femur relative to the pelvis, pelvis frame [rad/s].

    For ``R = Rz(f) Rx(a) Ry(r)``: ``ω = ḟ z + ȧ Rz(f) x + ṙ Rz(f) Rx(a) y``.

    Parameters
    ----------
    gait : hipdyn.gait.cycle.GaitCycle
    t : array_like, shape (n,)
        Times [s] (taken modulo the period).

    Returns
    -------
    numpy.ndarray, shape (n, 3)
    """
    ang, rate = gait.evaluate(np.asarray(t, dtype=float))[:2]
    f, a = ang[:, 0], ang[:, 1]
    cf, sf, ca, sa = np.cos(f), np.sin(f), np.cos(a), np.sin(a)
    x_after_z = np.column_stack([cf, sf, np.zeros_like(f)])
    # Rz(f) Rx(a) ŷ = Rz(f) (0, cos a, sin a)
    y_after_zx = np.column_stack([-sf * ca, cf * ca, sa])
    omega = rate[:, 1:2] * x_after_z + rate[:, 2:3] * y_after_zx
    omega[:, 2] += rate[:, 0]
    return omega


def _contact_directions(frame) -> np.ndarray:
    """Unit contact directions n (pelvis frame); the load line where contact is absent."""
    n = frame[[f"contact_dir_cup_{a}" for a in "xyz"]].to_numpy(dtype=float, copy=True)
    norm = np.linalg.norm(n, axis=1)
    missing = norm < 0.5
    if np.any(missing):
        # the head is pressed against the cup opposite the force acting on it
        load = -frame[[f"load_{a}_N" for a in "xyz"]].to_numpy(dtype=float)[missing]
        lnorm = np.linalg.norm(load, axis=1, keepdims=True)
        n[missing] = np.divide(load, lnorm, out=np.zeros_like(load), where=lnorm > 0)
        norm = np.linalg.norm(n, axis=1)
    return np.divide(n, norm[:, None], out=np.zeros_like(n), where=norm[:, None] > 0)


def entraining_velocity_m_per_s(frame, case: Case, gait=None) -> np.ndarray:
    """Entraining velocity u [m/s] at each row of a time series.

    Parameters
    ----------
    frame : pandas.DataFrame
        Columns of :data:`hipdyn.layout.TIMESERIES_COLUMNS` (``time_s``,
        ``contact_dir_cup_*``, ``load_*_N``, ``slip_speed_mm_s`` are read).
    case : Case
    gait : GaitCycle, optional
        Needed for ``lubrication.entraining_velocity = "gait"``.
    """
    if case.lubrication.entraining_velocity == "slip":
        return 0.5e-3 * frame["slip_speed_mm_s"].to_numpy(dtype=float)
    if gait is None:
        raise CaseError("lubrication.entraining_velocity = 'gait' needs the gait cycle; pass "
                        "it or set entraining_velocity = \"slip\"")
    omega = femur_angular_velocity(gait, frame["time_s"].to_numpy(dtype=float))
    n = _contact_directions(frame)
    tangential = omega - np.sum(omega * n, axis=1, keepdims=True) * n
    return 0.5 * case.geometry.head_radius_m * np.linalg.norm(tangential, axis=1)


def film_timeseries(frame, case: Case, gait=None):
    """Film thickness and λ at each row.

    Returns
    -------
    pandas.DataFrame
        Same index as ``frame``; columns ``film_thickness_nm``, ``lambda_ratio``
        (NaN where the contact force is zero) and ``entraining_velocity_mm_s``.
    """
    import pandas as pd

    validate_lubrication(case.lubrication)
    u = entraining_velocity_m_per_s(frame, case, gait)
    h = min_film_thickness_m(frame["contact_force_N"].to_numpy(dtype=float), u,
                             case.lubrication.viscosity_Pa_s, equivalent_radius_m(case),
                             effective_modulus_Pa(case))
    sigma = composite_roughness_m(case)
    return pd.DataFrame({"film_thickness_nm": h * M_TO_NM, "lambda_ratio": h / sigma,
                         "entraining_velocity_mm_s": u * 1e3}, index=frame.index)


def regime_fractions(lambda_ratio, boundary_lambda: float = 1.0,
                     full_film_lambda: float = 3.0) -> dict[str, float]:
    """Shares of the loaded samples in boundary, mixed and full-film lubrication.

    NaN entries (no contact) are left out; the three shares add up to 1.
    """
    lam = np.asarray(lambda_ratio, dtype=float)
    lam = lam[np.isfinite(lam)]
    if lam.size == 0:
        return {"boundary_lubrication_fraction": float("nan"),
                "mixed_lubrication_fraction": float("nan"),
                "full_film_lubrication_fraction": float("nan")}
    boundary = float(np.mean(lam < boundary_lambda))
    full = float(np.mean(lam > full_film_lambda))
    return {"boundary_lubrication_fraction": boundary,
            "mixed_lubrication_fraction": 1.0 - boundary - full,
            "full_film_lubrication_fraction": full}


def lubrication_summary(frame, case: Case, gait=None) -> dict[str, float]:
    """Summary keys of the lubrication regime over the rows of ``frame``.

    Parameters
    ----------
    frame : pandas.DataFrame
        A time series with :data:`hipdyn.layout.TIMESERIES_COLUMNS` (one or more
        measured cycles at a uniform output interval).
    case : Case
    gait : GaitCycle, optional
        The gait that drove the run (for the entraining velocity).

    Returns
    -------
    dict
        ``min_film_thickness_nm``, ``mean_film_thickness_nm``,
        ``lambda_ratio_min``, ``lambda_ratio_mean``,
        ``boundary_lubrication_fraction``, ``mixed_lubrication_fraction``,
        ``full_film_lubrication_fraction`` (over loaded samples),
        ``composite_roughness_nm``, ``mean_entraining_velocity_mm_s``.
    """
    film = film_timeseries(frame, case, gait)
    h = film["film_thickness_nm"].to_numpy()
    lam = film["lambda_ratio"].to_numpy()
    loaded = np.isfinite(h)
    out = {
        "min_film_thickness_nm": float(np.min(h[loaded])) if loaded.any() else float("nan"),
        "mean_film_thickness_nm": float(np.mean(h[loaded])) if loaded.any() else float("nan"),
        "lambda_ratio_min": float(np.min(lam[loaded])) if loaded.any() else float("nan"),
        "lambda_ratio_mean": float(np.mean(lam[loaded])) if loaded.any() else float("nan"),
    }
    lub = case.lubrication
    out.update(regime_fractions(lam, lub.boundary_lambda, lub.full_film_lambda))
    out["composite_roughness_nm"] = composite_roughness_m(case) * M_TO_NM
    out["mean_entraining_velocity_mm_s"] = float(film["entraining_velocity_mm_s"].mean())
    return out


def add_film_columns(frame, case: Case, gait=None):
    """``frame`` with ``film_thickness_nm`` and ``lambda_ratio`` appended (a copy)."""
    film = film_timeseries(frame, case, gait)
    out = frame.copy()
    out["film_thickness_nm"] = film["film_thickness_nm"]
    out["lambda_ratio"] = film["lambda_ratio"]
    return out
