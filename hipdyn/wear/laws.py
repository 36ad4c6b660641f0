"""Wear laws of one surface: the registry ``WEAR_LAWS`` (``material.{head,cup}_wear_law``).

A law turns what one node saw over a measured cycle into its depth per cycle.
The inputs per node are

* ``work_Pa_m`` — ``Σ p |v_T| Δt`` over the cycle (pressure × sliding) [Pa·m];
* ``sliding_m`` — ``Σ |v_T| Δt`` over the rows with the node in contact [m];
* ``cross_shear`` — the cross-shear ratio CS of the node's slide track (0–0.5, below).

Contracts (each law is tested against its closed form in ``tests/test_couples_laws.py``;
the mild/severe laws also in ``tests/test_wear_transition.py`` and ``tests/test_wear_weibull.py``):

* :class:`Archard` — ``dh = k · work``: depth ∝ pressure × sliding, k constant.
* :class:`CrossShear` — ``dh = k(CS) · work`` with
  ``k(CS) = k · (ε + (1 − ε) · min(CS, CS_sat) / CS_ref)``: k is the factor of the
  reference cross-shear CS_ref (the ISO 14242-1 cycle's), a straight reciprocating track
  (CS = 0) wears ``ε k``, and the factor stops rising at CS_sat.  This *form* and its
  three constants are hipdyn's calibration (see docs/couples.md); the dependence of
  polyethylene wear on the multidirectionality of sliding is the Leeds group's finding
  (Kang et al., J Biomech 2008 and 2009; Wang, Wear 2001), whose fitted coefficients
  hipdyn does not reproduce.
* :class:`ContactArea` — ``dh = C · sliding``: every node inside the contact wears by C
  per metre slid, whatever its pressure, so that the worn volume is ``C ∫A ds``
  (the contact-area law of Liu, Fisher & Jin, Proc IMechE J 226:552, 2012; the
  coefficient C is hipdyn's calibration).
* :class:`Transition` — mild/severe wear of a hard surface:
  ``dh = k · Σ m(p) p |v_T| Δt`` with the node's own pressure p at each row and
  ``m(p) = 1 + (r − 1) s(p)``: k below the critical contact pressure p_c, r·k above it,
  ``s`` a linear ramp from 0 at ``p_c (1 − w)`` to 1 at ``p_c (1 + w)`` (w = 0: a step at
  p_c).  Written as ``dh = k (work + (r − 1) severe_work)`` with
  ``severe_work = Σ s(p) p |v_T| Δt``, which the solved-pressure wear accumulates per node.
  p_c, r per surface: ``material.{side}_critical_pressure_Pa``,
  ``{side}_severe_factor_ratio``; w: ``material.transition_width_fraction``
  (docs/couples.md: the stress criterion and the ratio, with their sources).
* :class:`Weibull` — mild/severe wear without a cliff: the same
  ``dh = k (work + (r − 1) severe_work)``, with the severe share of the contact at a
  pressure p the probability that a surface element's strength is below the tension p
  puts on it, ``s(p) = 1 − exp(−(p/p_0)^m)`` (two-parameter Weibull: scale p_0, the
  pressure at which 63.2 % of the contact wears severely, and modulus m).  s is smooth
  in p, p_0 and m, rises from 0 at p = 0 and tends to the step at p_0 as m → ∞.  Keys:
  ``material.{side}_weibull_scale_Pa``, ``{side}_weibull_modulus`` and the shared
  ``{side}_severe_factor_ratio`` (docs/couples.md: p_0 and m from the ceramics'
  strength data).

Both mild/severe laws describe their severe share by a :class:`SeverityBand`
``(onset_Pa, scale_Pa, weibull_modulus)``: modulus 0 is the transition's linear ramp from
the onset to the scale (the full severity), a modulus above 0 the Weibull law (onset 0).
The compiled :func:`severity_at` evaluates either inside the solved-pressure kernels.

Which pressure modes support which law (``wear.pressure``): Archard in every mode
(``hertz``, ``mean``, ``peak`` in the compiled kernel; ``solved`` in
:mod:`hipdyn.wear.solved`).  Cross-shear and contact-area need the per-node slide track
and contact membership, which only the solved-pressure wear keeps: they require
``wear.pressure = "solved"`` (:func:`check_law_pressure` says so in one line).
The mild/severe laws need the local pressure too, but below their onset (the
transition's ``p_c (1 − w)``; for the Weibull law the pressure at which s reaches
:data:`SEVERE_ONSET_SHARE`) they *are* Archard with the mild factor k: in the kernel modes
they run as that Archard, which is exact (to that share) as long as the run's peak contact
pressure stays below the onset, and :func:`transition_warnings` puts a summary warning
naming the key when it does not.

Cross-shear ratio (:func:`cross_shear_ratio`): the node's friction-work tensor over the
cycle ``T = Σ p |v|⁻¹ v vᵀ Δt`` (v tangential, so T has a zero eigenvalue along the
normal); its two tangential eigenvalues λ_min ≤ λ_max are the work perpendicular and
parallel to the principal molecular orientation, ``CS = λ_min / (λ_min + λ_max)``.
Straight track: CS = 0; a circle at uniform pressure: CS = 0.5.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

#: the severe share s at which a Weibull surface counts as "in the severe regime" for the
#: kernel modes' warning: below it, the mild Archard those modes run misses at most
#: (r − 1)·1e-3 of the mild work of the most loaded node
SEVERE_ONSET_SHARE = 1e-3


class SeverityBand(NamedTuple):
    """How a surface's severe share s(p) depends on the node pressure p.

    ``weibull_modulus == 0``: a linear ramp from 0 at ``onset_Pa`` to 1 at ``scale_Pa``
    (a step at the onset when the two are equal; ``(inf, inf, 0)``: no severe regime).
    ``weibull_modulus > 0``: ``s = 1 − exp(−(p/scale_Pa)^m)`` (``onset_Pa`` is 0).
    """

    onset_Pa: float
    scale_Pa: float
    weibull_modulus: float = 0.0


#: the band of a law without a severe regime
NO_SEVERE_REGIME = SeverityBand(math.inf, math.inf, 0.0)


@numba.njit(cache=True)
def severity_at(p, onset, scale, modulus):
    """s(p) in [0, 1] of one node pressure p [Pa] (:class:`SeverityBand` fields)."""
    if modulus > 0.0:
        if p <= 0.0:
            return 0.0
        return -math.expm1(-((p / scale) ** modulus))
    if p <= onset:
        return 0.0
    if p >= scale:
        return 1.0
    return (p - onset) / (scale - onset)


def severity(p_Pa, onset: float, scale: float, modulus: float = 0.0) -> np.ndarray:
    """s(p) in [0, 1] for an array of pressures [Pa] (:class:`SeverityBand` fields)."""
    p = np.asarray(p_Pa, dtype=float)
    if modulus > 0.0:
        return -np.expm1(-(np.maximum(p, 0.0) / scale) ** modulus)
    if scale <= onset:
        return (p > onset).astype(float)
    return np.clip((p - onset) / (scale - onset), 0.0, 1.0)


def hertz_load_fraction(p0_Pa, onset: float, scale: float,
                        modulus: float = 0.0) -> np.ndarray:
    """``∫ s(p) p dA / F`` over a Hertz patch of peak ``p0`` (circular or elliptic).

    With ``u = p/p0``, ``dF/F = 3u² du`` over the ellipsoid (an elliptic patch is an
    affine image of the circle: the same fraction).  Linear ramp (modulus 0): the step at
    u_c gives ``1 − u_c³`` and the ramp from u_on to u_full adds
    ``(¾(u₂⁴ − u₁⁴) − u_on (u₂³ − u₁³)) / (u_full − u_on)`` (u₁, u₂ the ramp's ends clipped
    to [0, 1]).  Weibull (modulus m > 0, onset 0): with ``a = (p0/p_0)^m``,
    ``∫₀¹ 3u² exp(−a u^m) du = (3/m) a^(−3/m) γ(3/m, a)`` (γ the lower incomplete gamma
    function), so ``φ = 1 − (3/m) a^(−3/m) γ(3/m, a)``; below a = 1 the same integral as
    the series ``φ = Σ_k (−1)^(k+1) a^k / k! · 3/(k m + 3)`` (24 terms: 1e-25 of the first),
    which avoids the cancellation of 1 − (1 − small).  0 where p0 ≤ 0.
    """
    # imported here: scipy.special costs a quarter of a second, which every case
    # parser (``hipdyn run --help``) would otherwise pay through this module
    from scipy.special import gamma as gamma_function
    from scipy.special import gammainc

    p0 = np.asarray(p0_Pa, dtype=float)
    safe = np.where(p0 > 0, p0, 1.0)
    if modulus > 0.0:
        a = (safe / scale) ** modulus
        s3 = 3.0 / modulus
        small = a < 1.0
        a_big = np.where(small, 1.0, a)
        frac = 1.0 - s3 * a_big ** (-s3) * gamma_function(s3) * gammainc(s3, a_big)
        a_small = np.where(small, a, 0.0)
        series, term = np.zeros_like(a_small), np.ones_like(a_small)
        for k in range(1, 25):
            term = term * a_small / k                      # a^k / k!
            series += (-1.0) ** (k + 1) * term * 3.0 / (k * modulus + 3.0)
        frac = np.where(small, series, frac)
        return np.where(p0 > 0, frac, 0.0)
    u_on, u_full = onset / safe, scale / safe
    lo, hi = np.clip(u_on, 0.0, 1.0), np.clip(u_full, 0.0, 1.0)
    frac = 1.0 - hi**3
    if scale > onset:
        frac = frac + (0.75 * (hi**4 - lo**4) - u_on * (hi**3 - lo**3)) / (u_full - u_on)
    return np.where(p0 > 0, frac, 0.0)


def field_load_fraction(pressure_Pa, onset: float, scale: float,
                        modulus: float = 0.0) -> float:
    """``Σ s(p) p / Σ p`` of a pressure field on equal cells: its load share in the severe
    regime (the rim band's, resolved where the nodes are coarser than the band)."""
    p = np.asarray(pressure_Pa, dtype=float)
    total = float(p.sum())
    return (float((severity(p, onset, scale, modulus) * p).sum() / total)
            if total > 0 else 0.0)


class WearLaw:
    """Depth per cycle of one surface's nodes.

    Contract: ``name`` (the case spelling), ``needs_solved`` (True when the law needs the
    per-node slide track of the solved-pressure wear), ``depth(material, side, work,
    sliding, cross_shear, severe_work)`` -> (n,) depth per cycle [m],
    ``severity_band(material, side)`` -> :class:`SeverityBand`, how a node's work counts
    as severe (``severe_work``; :data:`NO_SEVERE_REGIME`: the law has none),
    ``severe_onset_Pa(material, side)`` (the pressure below which the law is the mild
    Archard, to :data:`SEVERE_ONSET_SHARE` for the Weibull law; inf without a severe
    regime), ``severe_depth(material, side, severe_work)`` -> (n,) the part of the depth per
    cycle worn in the severe regime (zeros without one), ``damaged_severe_work(material,
    side, work, severe_work, severe_depth_m)`` (the severe work once surface damage is
    counted, below; the severe work itself for laws without damage), and
    ``equivalent_factor(material, side)`` (the m²/N by which a pressure
    change feeds back into the depth, for the update-stability bound).
    """

    name = ""
    needs_solved = False

    def severity_band(self, material, side: str) -> SeverityBand:
        return NO_SEVERE_REGIME

    def severe_onset_Pa(self, material, side: str) -> float:
        return self.severity_band(material, side).onset_Pa

    def severe_depth(self, material, side: str, severe_work_Pa_m) -> np.ndarray:
        return np.zeros_like(np.asarray(severe_work_Pa_m, dtype=float))

    def damaged_severe_work(self, material, side, work_Pa_m, severe_work_Pa_m,
                            severe_depth_m) -> np.ndarray:
        return severe_work_Pa_m

    @staticmethod
    def factor(material, side: str) -> float:
        return float(getattr(material, f"{side}_wear_factor_m2_per_N"))

    def depth(self, material, side, work_Pa_m, sliding_m, cross_shear,
              severe_work_Pa_m=None) -> np.ndarray:
        raise NotImplementedError

    def equivalent_factor(self, material, side: str) -> float:
        return self.factor(material, side)


class Archard(WearLaw):
    """``dh = k · Σ p |v_T| Δt`` with the surface's constant factor k [m²/N]."""

    name = "archard"

    def depth(self, material, side, work_Pa_m, sliding_m, cross_shear,
              severe_work_Pa_m=None) -> np.ndarray:
        return self.factor(material, side) * np.asarray(work_Pa_m, dtype=float)


class CrossShear(WearLaw):
    """``dh = k(CS) · Σ p |v_T| Δt``, ``k(CS) = k (ε + (1−ε) min(CS, CS_sat)/CS_ref)``.

    k is ``{side}_wear_factor_m2_per_N`` (the factor at CS_ref); ε, CS_ref and CS_sat are
    ``material.cross_shear_floor_fraction``, ``cross_shear_reference_ratio`` and
    ``cross_shear_saturation_ratio``.
    """

    name = "cross-shear"
    needs_solved = True

    @staticmethod
    def multiplier(material, cross_shear) -> np.ndarray:
        """k(CS)/k for an array of cross-shear ratios (dimensionless)."""
        eps = material.cross_shear_floor_fraction
        cs = np.minimum(np.asarray(cross_shear, dtype=float),
                        material.cross_shear_saturation_ratio)
        return eps + (1.0 - eps) * cs / material.cross_shear_reference_ratio

    def depth(self, material, side, work_Pa_m, sliding_m, cross_shear,
              severe_work_Pa_m=None) -> np.ndarray:
        return self.factor(material, side) * self.multiplier(material, cross_shear) \
            * np.asarray(work_Pa_m, dtype=float)

    def equivalent_factor(self, material, side: str) -> float:
        return self.factor(material, side) * float(
            self.multiplier(material, material.cross_shear_saturation_ratio))


class ContactArea(WearLaw):
    """``dh = C · Σ |v_T| Δt`` over the rows in contact (C = ``{side}_wear_area_coefficient``)."""

    name = "contact-area"
    needs_solved = True

    def depth(self, material, side, work_Pa_m, sliding_m, cross_shear,
              severe_work_Pa_m=None) -> np.ndarray:
        c = float(getattr(material, f"{side}_wear_area_coefficient"))
        return c * np.asarray(sliding_m, dtype=float)

    def equivalent_factor(self, material, side: str) -> float:
        # the depth rate does not depend on the pressure: no pressure feedback; the
        # (smaller) Archard factor is kept as a conservative stand-in for the bound
        return self.factor(material, side)


class Transition(WearLaw):
    """Mild/severe wear: ``dh = k (Σ p |v_T| Δt + (r − 1) Σ s(p) p |v_T| Δt)``.

    k is ``{side}_wear_factor_m2_per_N`` (the mild factor), r
    ``{side}_severe_factor_ratio``, and ``s(p)`` rises linearly from 0 at
    ``p_c (1 − w)`` to 1 at ``p_c (1 + w)`` (p_c ``{side}_critical_pressure_Pa``, w
    ``transition_width_fraction``; w = 0 is a step: severe where p > p_c).  The ramp
    keeps the depth field continuous where the pressure crosses p_c inside a patch.
    """

    name = "transition"
    # below the onset the law is Archard with k, so the kernel modes run it as that
    # Archard and warn when the peak pressure reaches the onset (transition_warnings)
    needs_solved = False

    @staticmethod
    def parameters(material, side: str) -> tuple[float, float, float]:
        """(k [m²/N], p_c [Pa], r) of ``side``."""
        return (float(getattr(material, f"{side}_wear_factor_m2_per_N")),
                float(getattr(material, f"{side}_critical_pressure_Pa")),
                float(getattr(material, f"{side}_severe_factor_ratio")))

    def severity_band(self, material, side: str) -> SeverityBand:
        _, p_c, _ = self.parameters(material, side)
        w = float(material.transition_width_fraction)
        return SeverityBand(p_c * (1.0 - w), p_c * (1.0 + w), 0.0)

    # the module's functions under the names the solved wear and the examples call; a
    # band's third field (the Weibull modulus) passes through, so either law's band works
    severity = staticmethod(severity)
    hertz_load_fraction = staticmethod(hertz_load_fraction)
    field_load_fraction = staticmethod(field_load_fraction)

    def depth(self, material, side, work_Pa_m, sliding_m, cross_shear,
              severe_work_Pa_m=None) -> np.ndarray:
        k, _, r = self.parameters(material, side)
        work = np.asarray(work_Pa_m, dtype=float)
        if severe_work_Pa_m is None:      # kernel modes: no node pressure, the mild Archard
            return k * work
        return k * (work + (r - 1.0) * np.asarray(severe_work_Pa_m, dtype=float))

    def severe_depth(self, material, side: str, severe_work_Pa_m) -> np.ndarray:
        k, _, r = self.parameters(material, side)
        return k * (r - 1.0) * np.asarray(severe_work_Pa_m, dtype=float)

    def damaged_severe_work(self, material, side, work_Pa_m, severe_work_Pa_m,
                            severe_depth_m) -> np.ndarray:
        """The severe work with surface damage: ``sv + D (work − sv)``.

        ``D = 1 − exp(−h_sev / h_d)`` is the damaged share of a node's surface, h_sev the
        depth the node has already lost in the severe regime (``WornSurface.
        severe_depth_m``) and h_d ``{side}_damage_depth_m`` (0: no damage, the default).
        A surface that has lost about a grain layer by grain-scale fracture is itself
        fractured and keeps wearing at the severe factor, whatever its pressure; the
        undamaged rest wears by s(p).  Continuous in h_sev, h_d and p.  The solved wear
        applies it to the rim rows' work only; experimental (docs/couples.md, "Surface
        damage after severe wear": it overshoots the simulators' steady rate).
        """
        h_d = float(getattr(material, f"{side}_damage_depth_m"))
        if h_d <= 0.0 or severe_depth_m is None:
            return severe_work_Pa_m
        work = np.asarray(work_Pa_m, dtype=float)
        sv = np.asarray(severe_work_Pa_m, dtype=float)
        damage = -np.expm1(-np.clip(np.asarray(severe_depth_m, dtype=float), 0.0, None) / h_d)
        return sv + damage * np.clip(work - sv, 0.0, None)

    def equivalent_factor(self, material, side: str) -> float:
        # the mild factor: the pressure feedback of the nodes that wear mildly (all of them
        # in a centred run); a severe node's feedback is r times stronger, which the
        # update-stability bound does not see (docs/couples.md, "limits")
        return self.factor(material, side)


class Weibull(Transition):
    """Mild/severe wear without a cliff: ``dh = k (work + (r − 1) Σ s(p) p |v_T| Δt)``,
    ``s(p) = 1 − exp(−(p/p_0)^m)``.

    k is ``{side}_wear_factor_m2_per_N`` (the mild factor), r ``{side}_severe_factor_ratio``,
    p_0 ``{side}_weibull_scale_Pa`` and m ``{side}_weibull_modulus``.  Read as the share of
    the contact whose surface elements fail at the tension the pressure p puts on them, for
    a material whose strength follows Weibull's distribution of scale σ_0 and modulus m:
    ``p_0 = σ_0 / (σ_t/p)`` (:func:`hipdyn.couples.critical_pressure`).  The depth is
    continuous and smooth in p, p_0, m and r; there is no pressure below which the severe
    term vanishes, only one below which it is negligible (:meth:`severe_onset_Pa`).
    """

    name = "weibull"
    # like the transition: the kernel modes run it as its mild Archard and warn past the onset
    needs_solved = False

    @staticmethod
    def weibull(material, side: str) -> tuple[float, float]:
        """(p_0 [Pa], m) of ``side``."""
        return (float(getattr(material, f"{side}_weibull_scale_Pa")),
                float(getattr(material, f"{side}_weibull_modulus")))

    def severity_band(self, material, side: str) -> SeverityBand:
        p_0, m = self.weibull(material, side)
        return SeverityBand(0.0, p_0, m)

    def severe_onset_Pa(self, material, side: str) -> float:
        # s(p) = share  <=>  p = p_0 (−ln(1 − share))^(1/m)
        p_0, m = self.weibull(material, side)
        return p_0 * (-math.log1p(-SEVERE_ONSET_SHARE)) ** (1.0 / m)


@numba.njit(cache=True)
def patch_multiplier(p0, p_on, p_full, ratio):
    """``1 + (r − 1) φ(p0)``: the factor by which the transition law multiplies the Archard
    volume of one Hertz-shaped patch of peak ``p0`` [Pa] (φ as
    :meth:`Transition.hertz_load_fraction`), for a kernel that spreads the wear of a patch
    (or of the rim band) over its nodes at one factor.  Compiled, for the kernels."""
    if p0 <= p_on or ratio == 1.0:
        return 1.0
    u_on, u_full = p_on / p0, p_full / p0
    hi = min(u_full, 1.0)
    frac = 1.0 - hi * hi * hi
    if p_full > p_on:
        lo = u_on
        frac += (0.75 * (hi**4 - lo**4) - u_on * (hi**3 - lo**3)) / (u_full - u_on)
    return 1.0 + (ratio - 1.0) * frac


#: the wear-law registry: case spelling -> law
WEAR_LAWS: dict[str, WearLaw] = {law.name: law for law in (Archard(), CrossShear(),
                                                          ContactArea(), Transition(),
                                                          Weibull())}


def transition_warnings(material, pressure_mode: str, peak_pressure_Pa: float) -> list[str]:
    """Warnings for a mild/severe surface (transition or Weibull law) run by a kernel
    pressure mode whose peak contact pressure reached the severe onset (there it ran as the
    mild Archard only)."""
    if pressure_mode == "solved" or not math.isfinite(peak_pressure_Pa):
        return []
    out = []
    for side in ("head", "cup"):
        name = getattr(material, f"{side}_wear_law")
        law = WEAR_LAWS.get(name)
        if law is None:
            continue
        p_on = law.severe_onset_Pa(material, side)
        key = (f"{side}_weibull_scale_Pa" if name == Weibull.name
               else f"{side}_critical_pressure_Pa")
        if peak_pressure_Pa >= p_on:
            out.append(f"material.{side}_wear_law = '{name}': the peak contact pressure "
                       f"{peak_pressure_Pa * 1e-6:.0f} MPa reached the severe onset "
                       f"{p_on * 1e-6:.0f} MPa ({key}), but "
                       f"wear.pressure = '{pressure_mode}' keeps no node pressures and wore "
                       "the mild factor only; set [wear] pressure = \"solved\" for the "
                       "severe regime")
    return out


def kernel_factors(case) -> tuple[float, float]:
    """(head, cup) factors [m²/N] of the compiled Archard kernel (``archard`` laws; a case
    whose law needs the solved pressure is rejected by validation before it gets here)."""
    m = case.material
    return float(m.head_wear_factor_m2_per_N), float(m.cup_wear_factor_m2_per_N)


def stability_factor(material) -> float:
    """The larger surface's pressure-feedback factor [m²/N] for the update-stability bound
    (for equal Archard factors: k itself, as before per-surface laws)."""
    return max(WEAR_LAWS[material.head_wear_law].equivalent_factor(material, "head"),
               WEAR_LAWS[material.cup_wear_law].equivalent_factor(material, "cup"))


def check_law_pressure(material, pressure: str) -> str | None:
    """The one-line error for a surface law the pressure mode cannot run, else None."""
    for side in ("cup", "head"):
        name = getattr(material, f"{side}_wear_law")
        law = WEAR_LAWS.get(name)
        if law is not None and law.needs_solved and pressure != "solved":
            return (f"material.{side}_wear_law = '{name}' needs wear.pressure = \"solved\" "
                    f"(the per-node slide track is kept there), not '{pressure}'; set "
                    "[wear] pressure = \"solved\" or use wear law 'archard'")
    return None


def cross_shear_ratio(tensor: np.ndarray) -> np.ndarray:
    """CS = λ_min/(λ_min + λ_max) of per-node friction-work tensors.

    Parameters
    ----------
    tensor : (n, 6) symmetric 3×3 tensors ``Σ w v vᵀ/|v|`` as (xx, yy, zz, xy, xz, yz),
        each with v tangential to its node (one eigenvalue ~0 along the normal)

    Returns
    -------
    (n,) CS in [0, 0.5]; 0 where the node never slid.
    """
    t = np.asarray(tensor, dtype=float).reshape(-1, 6)
    out = np.zeros(len(t))
    # only the nodes that slid (a few per cent of a mesh): a zero tensor has CS 0, and
    # each node's eigenvalues are its own, so the others' come out bit for bit the same
    slid = np.flatnonzero(t.any(axis=1))
    t = t[slid]
    m = np.empty((len(t), 3, 3))
    m[:, 0, 0], m[:, 1, 1], m[:, 2, 2] = t[:, 0], t[:, 1], t[:, 2]
    m[:, 0, 1] = m[:, 1, 0] = t[:, 3]
    m[:, 0, 2] = m[:, 2, 0] = t[:, 4]
    m[:, 1, 2] = m[:, 2, 1] = t[:, 5]
    lam = np.linalg.eigvalsh(m)          # ascending; lam[:, 0] ≈ 0 is the node normal
    lam_min, lam_max = lam[:, 1], lam[:, 2]
    total = lam_min + lam_max
    cs = np.where(total > 0, lam_min / np.where(total > 0, total, 1.0), 0.0)
    out[slid] = np.clip(cs, 0.0, 0.5)
    return out
