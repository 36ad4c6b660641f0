"""Surface roughness of the bearing couples: the σ of the film parameter λ = h/σ.

Its own module, in the data layer below the laws (docs/architecture.md), so that
both the film estimate (:mod:`hipdyn.lubrication`) and the compiled λ-driven
friction law (:mod:`hipdyn.contact.laws`) read it.  ``case`` arguments (a
:class:`hipdyn.params.Case`) are not annotated with that type: the case comes
later in the layers, and importing it, even for type checkers only, would run
against them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hipdyn.errors import CaseError


@dataclass(frozen=True)
class SurfaceRoughness:
    """Arithmetic mean roughness Ra [m] of head and cup, with the source."""

    head_m: float
    cup_m: float
    source: str

    @property
    def composite_m(self) -> float:
        return math.hypot(self.head_m, self.cup_m)


_CERAMIC, _METAL, _UHMWPE = 5e-9, 10e-9, 100e-9
_SOURCE = ("typical Ra of polished bearing surfaces used in hip lubrication analyses "
           "(Jin, Dowson & Fisher, Proc IMechE H 211:247, 1997; Dowson, Proc IMechE H "
           "215:335, 2001): ceramic ~0.005 µm, CoCrMo ~0.01 µm, UHMWPE 0.1–1 µm (lower end, "
           "new liner)")

#: default roughness per material couple (keys of :data:`hipdyn.couples.COUPLES`)
ROUGHNESS: dict[str, SurfaceRoughness] = {
    "coc-alumina": SurfaceRoughness(_CERAMIC, _CERAMIC, _SOURCE),
    "coc-biolox-delta": SurfaceRoughness(_CERAMIC, _CERAMIC, _SOURCE),
    "mom-cocrmo": SurfaceRoughness(_METAL, _METAL, _SOURCE),
    "mop-uhmwpe": SurfaceRoughness(_METAL, _UHMWPE, _SOURCE),
    "cop-uhmwpe": SurfaceRoughness(_CERAMIC, _UHMWPE, _SOURCE),
    "mop-xlpe": SurfaceRoughness(_METAL, _UHMWPE, _SOURCE),
    "cop-xlpe": SurfaceRoughness(_CERAMIC, _UHMWPE, _SOURCE),
}


def composite_roughness_m(case) -> float:
    """Composite roughness σ [m]: ``lubrication.composite_roughness_m`` or the couple's.

    Raises
    ------
    CaseError
        When the case sets none and the couple has no default.
    """
    given = case.lubrication.composite_roughness_m
    if given is not None:
        return float(given)
    try:
        return ROUGHNESS[case.material.couple].composite_m
    except KeyError:
        raise CaseError(f"lubrication.composite_roughness_m: couple "
                        f"'{case.material.couple}' has no default roughness; set "
                        "composite_roughness_nm in [lubrication]") from None
