"""Test helpers (not part of the package): a Hertz oracle, tolerances that cannot pass
vacuously on SI quantities, the gait options of the CLI.

``pytest.approx(x, rel=r)`` keeps a default absolute tolerance of 1e-12, and
``numpy.allclose`` one of 1e-8: both swallow SI wear values (volumes ~1e-17 m³,
depths ~1e-15 m, wear factors ~1e-17 m²/N), so such a check passes at 0× or
1000× the right value.  The project's rule, enforced by
``tests/test_tolerances.py``: every ``approx`` call states ``abs=`` and every
``np.allclose`` / ``np.isclose`` states ``atol=``; :func:`approx_rel` is the
short form of a purely relative comparison.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numba
import numpy as np

from hipdyn.contact.gap import rim_array
from hipdyn.contact.lookup import depth_lookup
from hipdyn.contact.rim import profile_radius
from hipdyn.contact.rim_nodes import profile_coordinates
from hipdyn.contact.rim_solver import RimSolution


def hertz_closed_form(case, force_N: float) -> tuple[float, float, float]:
    """Hertz sphere-in-cup from the case's raw inputs, written out independently of
    :mod:`hipdyn.contact.laws` (an oracle for tests).

    Returns
    -------
    a_m, p0_Pa, delta_m : contact radius, peak pressure, penetration.
    """
    g, m = case.geometry, case.material
    e_star = 1.0 / ((1 - m.head_poisson_ratio**2) / m.head_youngs_modulus_Pa
                    + (1 - m.cup_poisson_ratio**2) / m.cup_youngs_modulus_Pa)
    r_cup = g.head_radius_m + g.radial_clearance_m
    r_star = g.head_radius_m * r_cup / (r_cup - g.head_radius_m)
    a = (3 * force_N * r_star / (4 * e_star)) ** (1 / 3)
    return a, 3 * force_N / (2 * math.pi * a * a), a * a / r_star


def approx_rel(expected, rel: float):
    """``pytest.approx(expected, rel=rel, abs=0)``: relative only, whatever the magnitude."""
    import pytest

    return pytest.approx(expected, rel=rel, abs=0)


#: the comment that exempts one line from the guard
EXEMPT = "# tolerance: default on purpose"
#: call name -> the keyword that must be given explicitly
REQUIRED_KEYWORD = {"approx": "abs", "allclose": "atol", "isclose": "atol"}


def implicit_tolerances(path: str | Path) -> list[str]:
    """``file:line: message`` for each tolerance call relying on a default absolute tolerance.

    Flags ``approx(...)`` (any spelling: ``pytest.approx``, ``approx``) without
    ``abs=``, and ``np.allclose`` / ``np.isclose`` / ``numpy.…`` without
    ``atol=`` (``math.isclose`` defaults to ``abs_tol=0`` and is fine).  A line
    carrying the comment ``# tolerance: default on purpose`` is exempt (for tests
    that demonstrate the vacuous form).
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text, filename=str(path))
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Attribute):
            name = f.attr
            owner = f.value.id if isinstance(f.value, ast.Name) else None
        elif isinstance(f, ast.Name):
            name, owner = f.id, None
        else:
            continue
        need = REQUIRED_KEYWORD.get(name)
        if need is None or (name != "approx" and owner not in ("np", "numpy")):
            continue
        if any(k.arg == need or k.arg is None for k in node.keywords):
            continue
        if EXEMPT in lines[node.lineno - 1]:
            continue
        out.append(f"{path}:{node.lineno}: {ast.unparse(f)}(...) without {need}= relies on "
                   f"a default absolute tolerance; state it ({need}=0 for a relative check, "
                   "or use helpers.approx_rel of tests/helpers.py)")
    return out


def gait_cli_args(*argv: str, show: bool = False):
    """The parsed gait options of ``hipdyn run`` (``show``: of ``hipdyn gait show``)."""
    import argparse

    from hipdyn.gait.options import add_gait_input_arguments
    from hipdyn.gait.show import add_gait_show_arguments

    p = argparse.ArgumentParser()
    add_gait_input_arguments(p, allow_angles_only=show)
    if show:
        add_gait_show_arguments(p)
    return p.parse_args([str(a) for a in argv])


# ---- oracles that the package itself does not use -------------------------------------

@numba.njit
def _gap_at_head_nodes(dirs, depth, e, r, grid_cup, r_cup, r_head, worn, rim):
    out = np.empty(dirs.shape[0])
    for i in range(dirs.shape[0]):
        vx = r[0, 0] * dirs[i, 0] + r[0, 1] * dirs[i, 1] + r[0, 2] * dirs[i, 2]
        vy = r[1, 0] * dirs[i, 0] + r[1, 1] * dirs[i, 1] + r[1, 2] * dirs[i, 2]
        vz = r[2, 0] * dirs[i, 0] + r[2, 1] * dirs[i, 1] + r[2, 2] * dirs[i, 2]
        rad = r_head - depth[i]
        qx, qy, qz = e[0] + rad * vx, e[1] + rad * vy, e[2] + rad * vz
        q = math.sqrt(qx * qx + qy * qy + qz * qz)
        rho = profile_radius(qx / q, qy / q, qz / q, rim[0], rim[1], rim[2], r_cup, rim[3],
                             rim[4], rim[5])
        if worn:
            rho += depth_lookup(grid_cup, qx / q, qy / q, qz / q)
        out[i] = rho - q
    return out


def gap_at_head_nodes(dirs, depth, e, r, grid_cup, r_cup, r_head, worn, rim=None):
    """Exact gap [m] at head nodes (femur-frame directions ``dirs`` (m, 3), node depths).

    The worn head point ``Q = e + (R_head − h_i) R v_i`` against the cup along Q's
    direction: ``g = ρ(Q̂) + h_cup(Q̂) − |Q|``, ρ the cup profile's radius
    (``rim`` as in :func:`hipdyn.contact.gap.gap_at_directions`).
    """
    rim = rim if isinstance(rim, np.ndarray) else rim_array(rim)
    return _gap_at_head_nodes(dirs, depth, e, r, grid_cup, r_cup, r_head, worn, rim)


def linearised_gap(dirs, e, r, grid_cup, grid_head, clearance_m) -> np.ndarray:
    """``c + h_cup(u) + h_head(Rᵀu) − e·u`` at cup directions (m, 3) [m] (for comparison)."""
    out = clearance_m - dirs @ np.asarray(e)
    for i, u in enumerate(dirs):
        hu = np.asarray(r).T @ u
        out[i] += depth_lookup(grid_cup, *u) + depth_lookup(grid_head, *hu)
    return out


def band_node_peak_pressure(res: RimSolution, points_m: np.ndarray, areas_m2: np.ndarray
                            ) -> np.ndarray:
    """The band's largest cell pressure within each node's footprint [Pa] (0 off the band).

    What a stress-dependent wear law should compare with its critical stress on a
    rim row: :func:`hipdyn.contact.rim_solver.band_node_pressure` averages the thin band
    over a node's
    footprint (right for the force and the volume), which hides the band's peak
    by the ratio of the node's width to the band's (3–5 at mesh level 6).
    """
    band = res.band
    p = res.solution.pressure_Pa
    x, s = profile_coordinates(band, points_m)
    y = s - band.centre_s_m
    h = 0.5 * np.sqrt(np.asarray(areas_m2, dtype=float))
    # cell index ranges covered by each footprint (at least the cell the node lies in)
    def span(lo, hi, half, step, n):
        a = np.floor((lo + half) / step).astype(int)
        b = np.floor((hi + half) / step).astype(int)
        return np.clip(a, 0, n), np.clip(b + 1, 0, n)

    i0, i1 = span(x - h, x + h, band.half_length_m, band.dx_m, band.nx)
    j0, j1 = span(y - h, y + h, band.half_width_m, band.dy_m, band.ny)
    out = np.zeros(len(x))
    for k in np.flatnonzero((i1 > i0) & (j1 > j0)):
        out[k] = p[i0[k]:i1[k], j0[k]:j1[k]].max()
    return out


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test interrupts with SIGINT: the default disposition.

    A child inherits an ignored SIGINT (a test runner or an earlier test may leave it
    ignored, as a shell does for background jobs), and Python then installs no
    KeyboardInterrupt handler: the child would never see the test's Ctrl-C.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cycles_with_switch(case, kin, switch: str, *, cells: int, solve_every: int) -> list:
    """:meth:`SolvedWear.cycle` of ``kin`` on fresh surfaces of ``case``, with the solver's
    boolean attribute ``switch`` (a fast path) True, then False (its reference):
    ``[(cycle, head, cup), (cycle, head, cup)]``."""
    from hipdyn.wear.solved import SolvedWear
    from hipdyn.wear.surface import surfaces_for

    out = []
    for on in (True, False):
        head, cup = surfaces_for(case)
        solver = SolvedWear(case, head, cup, cells=cells, solve_every=solve_every)
        setattr(solver, switch, on)
        out.append((solver.cycle(kin), head, cup))
    return out


def kill_in_update(monkeypatch, n: int):
    """Make the n-th ``CaseRunner._update`` call raise KeyboardInterrupt (a SIGINT in the
    middle of that update); returns a function that puts the real update back."""
    import hipdyn.runner as runner

    original = runner.CaseRunner._update
    calls = {"n": 0}

    def killed(self, st):
        calls["n"] += 1
        if calls["n"] == n:
            raise KeyboardInterrupt
        return original(self, st)

    monkeypatch.setattr(runner.CaseRunner, "_update", killed)
    return lambda: monkeypatch.setattr(runner.CaseRunner, "_update", original)
