"""The cup's rim as the band contact reads it once the rim rows have worn it.

The rim rows' wear is kept out of the nodes' contact lookups (a node-scale groove fed
back at the edge runs away under the severe factor: ``WornSurface.rim_depth_m``).  The
contact reads it instead as one meridional section, the cup's rim-row volume over the
worn length along the rim, given a shape by ``microseparation.rim_wear_shape``:

* ``"rounding"`` — the edge rounded off to the larger radius that removes the section
  (:func:`hipdyn.contact.rim.round_off`);
* ``"conforming"`` (experimental) — the unworn edge cut by the head's own circle from
  where the head rests on it in swing (:func:`hipdyn.contact.rim.conform_off`).
"""

from __future__ import annotations

import numpy as np

from hipdyn.contact.rim import CupRim, RimCut, conform_off, round_off
from hipdyn.params import Case
from hipdyn.wear.stripe_band import moment_band
from hipdyn.wear.surface import WornSurface


class WornRim:
    """The worn rim of one cup, rebuilt when its section (or rest position) changes.

    Attributes
    ----------
    rim : CupRim
        The unworn rim.
    worn_length_m : float
        The worn length along the rim [m]: the last cycle's band (``∫q dx / max q`` of
        its line load q), set by each cycle with rim rows.
    rest_centre_m : (3,) or None
        Where the head rests on the edge in swing: the most separated rim row of the last
        cycle (the conforming cut's centre).
    """

    def __init__(self, case: Case, cup: WornSurface):
        self.rim = CupRim.of(case.geometry)
        self.cup = cup
        self.shape = case.microseparation.rim_wear_shape
        self.head_radius_m = case.geometry.head_radius_m
        self.worn_length_m = 0.0
        self.rest_centre_m = None
        self._rounded = (0, self.rim)        # (section key, the rim rounded by it)
        self._cut = (None, None)             # (key, the conforming cut)

    def rest_on(self, centres_m: np.ndarray) -> None:
        """Take the rest position from a cycle's rim-row head centres (n, 3), n ≥ 1."""
        centres = np.asarray(centres_m, dtype=float)
        self.rest_centre_m = centres[int(np.argmax(np.linalg.norm(centres, axis=1)))]

    def rounded(self) -> CupRim:
        """The rim rounded off by the section over the last cycle's worn length."""
        volume = self.cup.rim_volume_m3
        if volume <= 0.0 or self.worn_length_m <= 0.0:
            return self.rim
        area = volume / self.worn_length_m
        key = round(area * 1e18)
        if key != self._rounded[0]:
            self._rounded = (key, round_off(self.rim, area))
        return self._rounded[1]

    def cut(self) -> RimCut | None:
        """The conforming cut of the section, None before any rim wear or rest row."""
        volume = self.cup.rim_volume_m3
        # the worn length along the rim from the cup's accumulated stripe (its moments'
        # band: the wear so far, carried by the checkpoint), not the last cycle's band:
        # that length, re-read each update, fed back through the section (volume /
        # length) into the cut and the next band, and alternated by 4.3 <-> 7.9 mm from
        # update to update after 3 Mc at 0.5 mm
        moments = self.cup.stripe_moments
        length = moment_band(moments)[0] if moments is not None and moments[0] > 0.0 \
            else self.worn_length_m
        rest = self.rest_centre_m
        if volume <= 0.0 or length <= 0.0 or rest is None:
            return None
        area = volume / length
        key = (round(area * 1e18), tuple(np.round(np.asarray(rest) * 1e9)))
        if key != self._cut[0]:
            self._cut = (key, conform_off(self.rim, area, self.head_radius_m, rest))
        return self._cut[1]

    def band_geometry(self) -> tuple[CupRim, RimCut | None]:
        """(rim, cut) the band solver reads: the rounded rim, or the unworn one and its
        conforming cut."""
        if self.shape == "conforming":
            return self.rim, self.cut()
        return self.rounded(), None

    def cut_across_m(self) -> float:
        """The profile length the conforming cut spans across the edge [m] (0: none)."""
        cut = self.cut() if self.shape == "conforming" else None
        return cut.section(self.rim)[0] if cut is not None else 0.0
