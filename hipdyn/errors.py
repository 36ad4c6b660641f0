"""One exception hierarchy for hipdyn.

Every error a user can provoke derives from :class:`HipdynError`; the command line
prints its message on one line and exits with code 2.  Messages say what was
wrong, where (file, line, column, key) and what to do about it.
"""

from __future__ import annotations

import difflib


class HipdynError(Exception):
    """Base class of every error hipdyn raises on purpose."""

    exit_code = 2


class CaseError(HipdynError):
    """An invalid case parameter: unknown key, wrong unit, impossible value."""


class GaitError(HipdynError):
    """Gait input that cannot be read or makes no sense (file, line, column)."""


class ModelError(HipdynError):
    """The URDF model or its frames are missing or inconsistent."""


class IntegrationError(HipdynError):
    """The integrator could not proceed (step-size underflow, step budget, NaN).

    Parameters
    ----------
    message : str
        What happened, with the likely cause and remedy.
    t : float
        Simulation time [s] at which integration stopped.
    state : numpy.ndarray or None
        State vector at that time.
    """

    def __init__(self, message: str, t: float = float("nan"), state=None):
        super().__init__(message)
        self.t = t
        self.state = state


class NonPhysicalStateError(IntegrationError):
    """The simulated state left the physical range (penetration, NaN)."""


class DislocationError(NonPhysicalStateError):
    """The head has left the cup over the rim edge (the rim contact is BEYOND_EDGE)."""


class ResultsError(HipdynError):
    """A result directory is missing, incomplete or unreadable."""


class ClusterError(HipdynError):
    """A Dask scheduler that cannot be reached or used for a sweep."""


class ViewerError(HipdynError):
    """A viewer request that cannot be met (no wear fields, bad option, busy port)."""


def closest(key: str, known, cutoff: float = 0.5) -> str | None:
    """The known name most like ``key`` (difflib ratio at least ``cutoff``), or None."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=cutoff)
    return close[0] if close else None


def unknown_name(kind: str, key: str, known, where: str, suggestion: str | None = None, *,
                 cutoff: float = 0.5, otherwise: str | None = None) -> str:
    """Message for an unknown name: where, what, and the closest known one (or all of them).

    ``suggestion`` replaces the closest-match search (e.g. a key spelt in the user's unit);
    ``otherwise`` replaces the list of every known name when nothing is close (for long
    lists: say what a name looks like instead).
    """
    close = suggestion or closest(key, known, cutoff)
    if close:
        hint = f"did you mean '{close}'?"
    else:
        hint = otherwise or "known: " + ", ".join(sorted(known))
    return f"{where}: unknown {kind} '{key}'; {hint}"
