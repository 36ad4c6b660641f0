"""What a run shows while it goes: a progress bar, or one line per geometry update."""

from __future__ import annotations

import math
import sys
import time

from hipdyn.results import update_text

__all__ = ["Progress"]


class Progress:
    """Progress of one run on stderr.

    Parameters
    ----------
    mode : bool or {"bar", "lines"}
        ``"bar"`` (or True): a tqdm bar of simulated cycles; ``"lines"``: one line per
        geometry update (for logs, where a bar is noise); False: nothing.
    out : Path
        The result directory (named in each line).
    wear : WearCase
        The case's wear section (horizon).
    n_updates : int or None
        Updates the run will make (None: not known ahead).
    cycles_per_update : int
    """

    def __init__(self, mode, out, wear, n_updates: int | None, cycles_per_update: int):
        self.mode = "bar" if mode is True else (mode or None)
        self.out, self.wear, self.n_updates = out, wear, n_updates
        self.cycles_per_update = cycles_per_update
        self._start = time.perf_counter()
        self._bar = None

    def open(self, done_updates: int) -> None:
        if self.mode != "bar":
            return
        from tqdm import tqdm

        total = (None if self.n_updates is None
                 else self.cycles_per_update * (self.n_updates if self.wear.enabled else 1))
        self._bar = tqdm(total=total, initial=done_updates * self.cycles_per_update,
                         unit="cycle", desc="hipdyn", leave=True, dynamic_ncols=True)

    def cycle_done(self) -> None:
        if self._bar is not None:
            self._bar.update(1)

    def update_done(self, st, final: bool = False) -> None:
        """One line on stderr after a geometry update (``mode = "lines"``)."""
        if self.mode != "lines":
            return
        elapsed = time.perf_counter() - self._start
        if not self.wear.enabled:
            line = f"dynamics done: {st.totals['cycles_simulated']} cycle(s)"
        else:
            row = st.history[-1] if st.history else {}
            line = (f"{update_text(st.update, self.n_updates)}: {st.mc_done:.4g} of "
                    f"{self.wear.horizon_Mc:.4g} Mc, linear wear rate cup "
                    f"{row.get('linear_rate_cup_um_per_Mc', math.nan):.4g} / head "
                    f"{row.get('linear_rate_head_um_per_Mc', math.nan):.4g} µm/Mc")
        print(f"hipdyn: {self.out}: {line}, {elapsed:.1f} s elapsed"
              + (" (complete)" if final else ""), file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
