"""The stripe: the size of the wear the rim rows leave on the head and the cup.

Under microseparation the wear of the rows whose head centre rides the rim edge is kept
apart per node (``WornSurface.rim_depth_m``, docs/couples.md, "Severe wear on the rim").
The rim band is ~0.05–0.1 mm across, narrower than the wear mesh's nodes, so the nodes
alone cannot say how wide the stripe is.  Two descriptions:

**Resolved** (the solved pressure's rim rows, ``WornSurface.stripe_moments``): every rim
row's band solution, cell by cell (work, sliding and severe work through the surface's own
wear law, times the cell's area), is mapped to the surface's directions and its
volume-weighted second moments accumulated in a frame fixed at the surface's first rim
cycle, at its volume-weighted mean direction (:mod:`hipdyn.wear.stripe_band`: the azimuthal
equidistant projection about that direction, which keeps arc lengths from it).  A uniform
band of length L has the variance L²/12 along it, so ``length = √(12 λ_max)`` and
``width = √(12 λ_min)`` of the weighted covariance (λ its eigenvalues).  These are the
figures of the band solver's cells, not of the mesh.

* **Head**: length and width from its moments; depth the mean depth of that band,
  ``V_rim / (L W)`` (V_rim the volume the rim rows wore).  The largest depth is not
  reported: the head's stripe is not in the rim contact (the band solver reads the unworn
  head), so nothing bounds the profile's peaks at the band's own scale; accumulated at
  20–5 µm resolution without feedback, they come out about 1.5 mm per 10⁶ cycles deep.
* **Cup**: length along the rim from its moments; width from the worn rim the contact
  reads, the edge rounded off by the cup's rim volume (:func:`hipdyn.contact.rim.round_off`):
  the material between the original and the rounded profile as a band across the edge,
  its moment width along the original profile; depth ``V_rim / (L W)`` as on the head.

``stripe_{head,cup}_resolved`` says which a surface's figures are.  **Node-based**
(:func:`stripe_figures`, the fall-back when the moments carry less than
:data:`RESOLVED_SHARE` of the rim volume, e.g. a run resumed from a checkpoint that predates
them): the same moments of each node's ``rim_depth_m`` and the deepest node's rim depth.  A
stripe narrower than the node spacing is reported about one spacing wide
(docs/edge_loading.md, "The stripe's figures").  The compiled kernel's Hertz-patch wear
modes keep no rim depths: their figures are 0.

No threshold enters either; a curved band's width includes its sag.
"""

from __future__ import annotations

import numpy as np

from hipdyn.units import M_TO_MM, M_TO_UM
from hipdyn.wear.stripe_band import (
    MOMENT_COUNT,
    add_moments,
    moment_band,
    projected,
    rounding_section,
    stripe_frame,
)

__all__ = ["RESOLVED_SHARE", "stripe_figures", "stripe_summary"]

#: the least share of a surface's rim volume its resolved moments must carry for the summary
#: to report the resolved figures
RESOLVED_SHARE = 0.5


def stripe_figures(directions: np.ndarray, areas_m2: np.ndarray, rim_depth_m: np.ndarray,
                   radius_m: float) -> tuple[float, float, float]:
    """(length [m], width [m], depth [m]) of the rim-worn band of one surface, node-based.

    Parameters
    ----------
    directions : (n, 3) unit node directions (any one frame)
    areas_m2 : (n,) node areas
    rim_depth_m : (n,) each node's depth worn by rim rows
    radius_m : the surface's radius (the projection's scale)

    Returns
    -------
    (0, 0, 0) when no node has rim wear.
    """
    u = np.asarray(directions, dtype=float)
    w = np.clip(np.asarray(rim_depth_m, dtype=float), 0.0, None) * np.asarray(areas_m2,
                                                                                dtype=float)
    if float(w.sum()) <= 0.0:
        return 0.0, 0.0, 0.0
    moments = np.zeros(MOMENT_COUNT)
    add_moments(moments, projected(stripe_frame(w @ u), u, radius_m), w)
    length, width, _, _ = moment_band(moments)
    return length, width, float(np.max(rim_depth_m))


def stripe_summary(head, cup, rim=None, worn_rim=None,
                   cup_across_m: float | None = None) -> dict[str, float]:
    """``stripe_{head,cup}_{length,width}_mm`` and ``stripe_{head,cup}_depth_um`` of two
    worn surfaces (:class:`hipdyn.wear.surface.WornSurface`); 0 without rim wear.

    A surface whose resolved moments (``stripe_moments``) carry at least
    :data:`RESOLVED_SHARE` of its rim volume gets the resolved figures of the module
    docstring, the cup's width and depth from ``rim`` rounded off to ``worn_rim``
    (:class:`hipdyn.contact.rim.CupRim`, both given), or from ``cup_across_m``, the span
    across the edge of the conforming rim's cut; otherwise the node-based ones.
    """
    out: dict[str, float] = {}
    for name, surf in (("head", head), ("cup", cup)):
        moments = getattr(surf, "stripe_moments", None)
        # the moments' weight is the rim rows' volume again (within ~3 %: the cells' and the
        # nodes' quadratures); far short of it, they resolved only part of the run (a run
        # resumed from a checkpoint that predates them) and the nodes speak for all of it
        volume = surf.rim_volume_m3 if moments is not None else 0.0
        if volume > 0.0 and moments[0] >= RESOLVED_SHARE * volume:
            length, width, _, _ = moment_band(moments)
            depth = volume / (length * width) if length * width > 0 else 0.0
            if name == "cup" and cup_across_m:
                width = cup_across_m
                depth = volume / (length * cup_across_m) if length > 0.0 else 0.0
            elif name == "cup" and rim is not None and worn_rim is not None:
                across, area = rounding_section(rim, worn_rim)
                if area > 0.0:
                    # the band across the edge the rounding removed, as long as the wear's
                    # moments say: L W D is the rim volume, as on the head (the rounding
                    # spreads its section over the load's longer worn length)
                    width = across
                    depth = volume / (length * across) if length > 0.0 else 0.0
            out[f"stripe_{name}_resolved"] = True
        else:
            length, width, depth = stripe_figures(surf.directions, surf.areas_m2,
                                                  surf.rim_depth_m, float(surf.radius_m))
            out[f"stripe_{name}_resolved"] = False
        out[f"stripe_{name}_length_mm"] = length * M_TO_MM
        out[f"stripe_{name}_width_mm"] = width * M_TO_MM
        out[f"stripe_{name}_depth_um"] = depth * M_TO_UM
    return out
