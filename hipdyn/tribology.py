"""Post-processing of a measured cycle: the contact-point sliding reading and λ-weighted wear.

Two readings of "sliding distance"
----------------------------------
hipdyn's wear is Archard's law on the *material* sliding: at each node of each
surface inside the patch, the relative surface velocity (``wear.sliding_definition
= "material"``, the default and the only reading that builds the depth maps).
The founding paper's companion work speaks of the sliding distance "of the
contact point".  :func:`contact_point_sliding` computes that reading from the
time series: the geometric contact point, direction ``n`` on each surface
(``contact_dir_cup_*`` in the pelvis frame, ``contact_dir_head_*`` in the femur
frame), travels ``R · Σ|Δn|`` over the rows, and Archard's law on that travel
gives ``V = k Σ F̄ R |Δn|`` per surface (F̄ the mean of the two rows' contact
force).  When the head rolls in the clearance, its centre moving by ``Δe``
turns the contact normal by ``|Δe|/|e|`` while the contact point on the surface
moves ``R |Δe| / c``, about 280× the centre's motion in a 50 µm clearance; a
micro-vibrating head therefore gives a large contact-point travel, and one that
grows as the output step shrinks (more of the vibration is resolved).  That
sampling dependence marks the reading as a measure of the normal's jitter, not
of material sliding.

``wear.sliding_definition = "contact-point"`` makes
``volumetric_wear_selected_total_mm3_per_Mc`` the contact-point figure; the
depth maps, linear wear and ``volumetric_wear_total_mm3_per_Mc`` stay material
(the contact-point reading has no depth distribution to give).

Wear factor against λ
---------------------
With ``wear.lambda_factor = "regime"`` (off by default) the Archard factor is
multiplied by ``m(λ) = 1 − (1 − m_f) s(λ)``, ``s`` the C¹ smooth step from 0 at
``lubrication.boundary_lambda`` to 1 at ``full_film_lambda`` and ``m_f``
``wear.full_film_wear_multiplier``: full wear in boundary lubrication, where the
asperities carry the load, ``m_f`` in full film, a smooth share in between (the
load-sharing picture of mixed lubrication: the asperities' share of the load
falls from 1 to 0 across 1 < λ < 3; Hamrock & Dowson's regime thresholds).  The
multiplier is applied in post-processing: ``wear_lambda_multiplier`` is its
mean weighted by each row's Archard increment ``F v_slip Δt``, and
``volumetric_wear_lubricated_total_mm3_per_Mc`` that mean times the material
volume; the depth maps are not reweighted.
"""

from __future__ import annotations

import numpy as np

from hipdyn.errors import CaseError
from hipdyn.params import Case
from hipdyn.units import CYCLES_PER_MC, M3_TO_MM3, M_TO_MM
from hipdyn.validation import LAMBDA_FACTORS, SLIDING_DEFINITIONS

__all__ = ["LAMBDA_FACTORS", "SLIDING_DEFINITIONS", "contact_point_sliding",
           "lambda_wear_multiplier", "regime_share", "smoothstep", "tribology_summary",
           "wear_multiplier"]


def smoothstep(x):
    """C¹ step ``3x² − 2x³`` on [0, 1], 0 below and 1 above (array in, array out)."""
    s = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def regime_share(lambda_ratio, boundary_lambda: float, full_film_lambda: float):
    """Full-film share ``s(λ)`` [0–1]: 0 at and below λ_b, 1 at and above λ_f."""
    lam = np.asarray(lambda_ratio, dtype=float)
    return smoothstep((lam - boundary_lambda) / (full_film_lambda - boundary_lambda))


def wear_multiplier(lambda_ratio, boundary_lambda: float, full_film_lambda: float,
                    full_film_multiplier: float):
    """``m(λ) = 1 − (1 − m_f) s(λ)`` (NaN λ, an unloaded row, gives 1)."""
    lam = np.nan_to_num(np.asarray(lambda_ratio, dtype=float), nan=0.0)
    return 1.0 - (1.0 - full_film_multiplier) * regime_share(lam, boundary_lambda,
                                                              full_film_lambda)


def _directions(frame, surface: str) -> np.ndarray:
    return frame[[f"contact_dir_{surface}_{a}" for a in "xyz"]].to_numpy(dtype=float)


def _cycles(frame) -> int:
    return max(int(frame["cycle"].nunique()), 1) if "cycle" in frame else 1


def contact_point_sliding(frame, case: Case) -> dict[str, float]:
    """The contact-point reading of sliding and Archard wear over the rows of ``frame``.

    Parameters
    ----------
    frame : pandas.DataFrame
        Consecutive rows of :data:`hipdyn.layout.TIMESERIES_COLUMNS` (one or more
        measured cycles; a ``cycle`` column, if present, gives their number).
        Reads ``contact_force_N`` and ``contact_dir_{cup,head}_*``; rows with no
        contact (zero direction) break the travel.
    case : Case

    Returns
    -------
    dict
        ``sliding_distance_contact_point_{cup,head}_mm_per_cycle``,
        ``volumetric_wear_contact_point_{cup,head}_mm3_per_Mc`` and
        ``volumetric_wear_contact_point_total_mm3_per_Mc``.
    """
    g = case.geometry
    force = frame["contact_force_N"].to_numpy(dtype=float)
    f_mid = 0.5 * (force[1:] + force[:-1])
    cycles = _cycles(frame)
    out: dict[str, float] = {}
    total = 0.0
    for surface, radius in (("cup", g.cup_radius_m), ("head", g.head_radius_m)):
        n = _directions(frame, surface)
        loaded = np.linalg.norm(n, axis=1) > 0.5
        both = loaded[1:] & loaded[:-1]
        step = np.linalg.norm(np.diff(n, axis=0), axis=1) * radius
        step = np.where(both, step, 0.0)
        k = case.material.factor(surface)       # each surface's own Archard factor
        volume = k * float(np.sum(f_mid * step)) / cycles * CYCLES_PER_MC * M3_TO_MM3
        out[f"sliding_distance_contact_point_{surface}_mm_per_cycle"] = \
            float(np.sum(step)) / cycles * M_TO_MM
        out[f"volumetric_wear_contact_point_{surface}_mm3_per_Mc"] = volume
        total += volume
    out["volumetric_wear_contact_point_total_mm3_per_Mc"] = total
    return out


def lambda_wear_multiplier(frame, case: Case) -> float:
    """Mean of ``m(λ)`` weighted by each row's Archard increment ``F v_slip``.

    ``frame`` needs ``contact_force_N``, ``slip_speed_mm_s`` and ``lambda_ratio``
    (:func:`hipdyn.lubrication.add_film_columns`) at a uniform output step; NaN
    when nothing slides under load.
    """
    lub, w = case.lubrication, case.wear
    weight = (frame["contact_force_N"].to_numpy(dtype=float)
              * frame["slip_speed_mm_s"].to_numpy(dtype=float))
    m = wear_multiplier(frame["lambda_ratio"].to_numpy(dtype=float), lub.boundary_lambda,
                        lub.full_film_lambda, w.full_film_wear_multiplier)
    total = float(np.sum(weight))
    return float(np.sum(weight * m) / total) if total > 0 else float("nan")


def tribology_summary(frame, case: Case, material_volume_mm3_per_Mc: float | None) -> dict:
    """The summary keys of this module for the measured cycle(s) in ``frame``.

    ``material_volume_mm3_per_Mc`` is the run's (material) total wear rate, or
    None when wear is off; the selected and the λ-weighted volume need it.
    """
    w = case.wear
    if w.sliding_definition not in SLIDING_DEFINITIONS:
        raise CaseError(f"wear.sliding_definition = '{w.sliding_definition}': expected one of "
                        f"{', '.join(SLIDING_DEFINITIONS)}")
    out: dict = {"sliding_definition": w.sliding_definition}
    out.update(contact_point_sliding(frame, case))
    if material_volume_mm3_per_Mc is not None:
        out["volumetric_wear_selected_total_mm3_per_Mc"] = (
            out["volumetric_wear_contact_point_total_mm3_per_Mc"]
            if w.sliding_definition == "contact-point" else material_volume_mm3_per_Mc)
    if w.lambda_factor == "regime" and "lambda_ratio" in frame:
        mult = lambda_wear_multiplier(frame, case)
        out["wear_lambda_multiplier"] = mult
        if material_volume_mm3_per_Mc is not None:
            out["volumetric_wear_lubricated_total_mm3_per_Mc"] = mult * material_volume_mm3_per_Mc
    return out
