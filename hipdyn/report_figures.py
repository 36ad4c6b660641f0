"""Figures comparing result directories: the cycle, contact tracks, wear history, wear maps.

Built on :class:`matplotlib.figure.Figure` directly, without pyplot's global state, so they
are safe in threads and never open a window.  :mod:`hipdyn.report` puts them in its HTML.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hipdyn.errors import ResultsError
from hipdyn.results import Results
from hipdyn.units import M_TO_MM, M_TO_UM
from hipdyn.viz.data import last_cycle
from hipdyn.viz.projection import lambert_azimuthal

#: colour cycle of the plots (matplotlib's tab10)
_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
            "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


# ---- wear history ----------------------------------------------------------------------

def load_wear_history(result: Results | str | Path):
    """Cumulative wear after each geometry update, starting from (0 Mc, 0 mm³).

    Parameters
    ----------
    result : Results or path

    Returns
    -------
    pandas.DataFrame or None
        ``wear_history.csv`` (columns ``Mc``, ``volumetric_wear_{head,cup,total}_mm3``,
        ``linear_wear_{head,cup}_um``, rates per Mc, ...) with a leading row of
        zeros at 0 Mc; None when the run computed no wear.
    """
    import pandas as pd

    path = (result.path if isinstance(result, Results) else Path(result)) / "wear_history.csv"
    if not path.is_file():
        return None
    try:
        hist = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise ResultsError(f"{path}: cannot read the wear history ({exc})") from None
    if "Mc" not in hist.columns:
        raise ResultsError(f"{path}: no 'Mc' column; is this a hipdyn wear_history.csv?")
    start = {c: 0.0 for c in hist.columns if c == "Mc" or c.startswith(("volumetric_wear_",
                                                                        "linear_wear_"))}
    start["update"] = 0
    return pd.concat([pd.DataFrame([start]), hist], ignore_index=True)


# ---- geometry helpers ------------------------------------------------------------------

def equal_area_projection(directions: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Lambert azimuthal equal-area projection of unit vectors about ``centre``.

    Parameters
    ----------
    directions : (n, 3) array
        Unit vectors.
    centre : (3,) array
        Unit vector mapped to the origin.

    Returns
    -------
    (n, 2) array
        Plane coordinates on the unit sphere (multiply by the radius for
        lengths).  The first axis is the component along the frame's x axis
        (anterior) made perpendicular to ``centre``, or along z if x is
        nearly parallel to it; areas on the sphere are preserved.  The
        antipode of ``centre`` gets NaN (see
        :func:`hipdyn.viz.projection.lambert_azimuthal`).
    """
    c = np.asarray(centre, dtype=float)
    c = c / np.linalg.norm(c)
    ref = np.array([1.0, 0.0, 0.0]) if abs(c[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = ref - (ref @ c) * c
    e1 /= np.linalg.norm(e1)
    xy, _ = lambert_azimuthal(directions, c, e1, np.cross(c, e1))
    return xy


def _unit_mean(vectors: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray | None:
    if len(vectors) == 0:
        return None
    m = np.average(vectors, axis=0, weights=weights)
    norm = np.linalg.norm(m)
    return m / norm if norm > 1e-9 else None


def _measured_cycle(result: Results):
    """Rows of the last simulated cycle (last geometry update) with its phase in % of cycle."""
    ts = result.timeseries
    if ts is None or len(ts) == 0 or "time_s" not in ts.columns:
        return None
    last = last_cycle(ts)[0].copy()
    period = float(result.case.get("gait", {}).get("period_s", 1.0))
    t = last["time_s"].to_numpy()
    # output times run over (n T, (n+1) T]; map them onto (0, 100] % of the cycle
    start = (np.ceil(t / period - 1e-9) - 1.0) * period
    last["phase_pct"] = 100.0 * (t - start) / period
    return last.sort_values("phase_pct")


def _track_dirs(result: Results, surface: str) -> np.ndarray:
    rows = _measured_cycle(result)
    if rows is None:
        return np.zeros((0, 3))
    cols = [f"contact_dir_{surface}_{a}" for a in "xyz"]
    if not all(c in rows.columns for c in cols):
        return np.zeros((0, 3))
    loaded = rows["contact_force_N"].to_numpy() > 0
    return rows.loc[loaded, cols].to_numpy()


def _surface_radius_mm(result: Results, surface: str) -> float:
    field = result.wear.get(surface)
    if field is not None:
        return field.radius_m * M_TO_MM
    geo = result.case.get("geometry", {})
    radius = geo.get("head_radius_m", 0.014)
    if surface == "cup":
        radius += geo.get("radial_clearance_m", 0.0)
    return radius * M_TO_MM


def projection_centre(results: Sequence[Results], surface: str) -> np.ndarray:
    """Common projection centre of one surface for all cases.

    The mean loaded contact direction of the measured cycles; if no time
    series is available, the depth-weighted mean wear direction; else the
    superior axis (+y), where the ISO load presses.
    """
    tracks = [_track_dirs(r, surface) for r in results]
    centre = _unit_mean(np.vstack(tracks)) if tracks else None
    if centre is None:
        fields = [r.wear[surface] for r in results if surface in r.wear]
        if fields:
            dirs = np.vstack([f.directions for f in fields])
            w = np.concatenate([f.depth_m * f.areas_m2 for f in fields])
            centre = _unit_mean(dirs, w) if w.sum() > 0 else None
    return centre if centre is not None else np.array([0.0, 1.0, 0.0])


# ---- figures ---------------------------------------------------------------------------

def _figure(width_in: float, height_in: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width_in, height_in), dpi=100, layout="constrained")


def colour(k: int) -> str:
    return _COLOURS[k % len(_COLOURS)]


def plot_cycle(results: Sequence[Results], labels: Sequence[str]):
    """Contact force and slip speed over the last simulated gait cycle of each case.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels sharing the x axis (% of the gait cycle): contact force [N]
        and slip speed [mm/s].
    """
    fig = _figure(8.0, 5.5)
    ax_f, ax_v = fig.subplots(2, 1, sharex=True)
    for k, (r, label) in enumerate(zip(results, labels, strict=True)):
        rows = _measured_cycle(r)
        if rows is None:
            continue
        ax_f.plot(rows["phase_pct"], rows["contact_force_N"], color=colour(k), lw=1.2,
                  label=label)
        ax_v.plot(rows["phase_pct"], rows["slip_speed_mm_s"], color=colour(k), lw=1.2)
    ax_f.set_ylabel("contact force [N]")
    ax_v.set_ylabel("slip speed [mm/s]")
    ax_v.set_xlabel("gait cycle [%] (last simulated cycle)")
    ax_v.set_xlim(0, 100)
    ax_f.legend(fontsize="small", loc="best")
    for ax in (ax_f, ax_v):
        ax.grid(alpha=0.3)
    return fig


def plot_tracks(results: Sequence[Results], labels: Sequence[str]):
    """Contact tracks on the head (femur frame) and the cup (pelvis frame).

    Each loaded sample of the last simulated cycle is projected with
    :func:`equal_area_projection` about the common :func:`projection_centre`
    of its surface and scaled by the surface radius, so the axes are lengths
    on the bearing surface in mm (exact at the centre, area-true everywhere).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(10.0, 4.8)
    axes = fig.subplots(1, 2)
    for ax, surface, frame in zip(axes, ("head", "cup"), ("femur", "pelvis"), strict=True):
        centre = projection_centre(results, surface)
        for k, (r, label) in enumerate(zip(results, labels, strict=True)):
            u = _track_dirs(r, surface)
            if len(u) == 0:
                continue
            xy = equal_area_projection(u, centre) * _surface_radius_mm(r, surface)
            ax.plot(xy[:, 0], xy[:, 1], color=colour(k), lw=0.8, alpha=0.9, label=label)
            ax.plot(xy[0, 0], xy[0, 1], "o", color=colour(k), ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{surface} track ({frame} frame)")
        ax.set_xlabel("x′ on the surface [mm]")
        ax.set_ylabel("y′ on the surface [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="small", loc="best")
    fig.suptitle("equal-area projection about the mean contact direction; dot = cycle start",
                 fontsize="small")
    return fig


def plot_wear_history(results: Sequence[Results], labels: Sequence[str]):
    """Cumulative volumetric wear [mm³] against millions of cycles, from wear_history.csv.

    Solid: total (head + cup); dashed: cup; dotted: head.

    Returns
    -------
    matplotlib.figure.Figure or None
        None when no case computed wear.
    """
    hists = [load_wear_history(r) for r in results]
    if all(h is None for h in hists):
        return None
    fig = _figure(8.0, 4.5)
    ax = fig.subplots()
    for k, (h, label) in enumerate(zip(hists, labels, strict=True)):
        if h is None:
            continue
        c = colour(k)
        ax.plot(h["Mc"], h["volumetric_wear_total_mm3"], "-o", color=c, ms=3,
                label=f"{label} total")
        ax.plot(h["Mc"], h["volumetric_wear_cup_mm3"], "--", color=c, lw=1)
        ax.plot(h["Mc"], h["volumetric_wear_head_mm3"], ":", color=c, lw=1)
    ax.set_xlabel("cycles [Mc = 10⁶ cycles]")
    ax.set_ylabel("cumulative volumetric wear [mm³]")
    ax.set_title("wear: total (solid), cup (dashed), head (dotted)", fontsize="medium")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="best")
    return fig


def _map_geometry(field, centre: np.ndarray):
    """Projected nodes [mm] and the faces wholly on the hemisphere about ``centre``."""
    keep = field.directions @ centre >= 0.0
    faces = field.faces[np.all(keep[field.faces], axis=1)]
    remap = -np.ones(len(keep), dtype=np.int64)
    remap[keep] = np.arange(int(keep.sum()))
    xy = equal_area_projection(field.directions[keep], centre) * field.radius_m * M_TO_MM
    return xy, remap[faces], keep


def _worn_window(maps: list, vmax_um: float, pad_mm: float = 2.0):
    """Square plot limits [mm] around every node worn deeper than 2 % of ``vmax_um``."""
    pts = [xy[depth >= 0.02 * vmax_um] for xy, _, depth in maps]
    pts = np.vstack([p for p in pts if len(p)] or [np.zeros((0, 2))])
    if len(pts) == 0:
        return None
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = max(float((hi - lo).max()) / 2.0 * 1.2, 3.0) + pad_mm
    mid = (lo + hi) / 2.0
    return (mid[0] - half, mid[0] + half), (mid[1] - half, mid[1] + half)


def plot_wear_maps(results: Sequence[Results], labels: Sequence[str]):
    """Wear depth [µm] on the head and the cup of every case (one row per case).

    Each surface is shown in the equal-area projection about its
    :func:`projection_centre` (axes in mm on the surface), zoomed on the worn
    area (common window per surface), with one colour scale per surface
    shared by all cases so that rows compare directly.  Faces are coloured by
    the mean depth of their three nodes.

    Returns
    -------
    matplotlib.figure.Figure or None
        None when no case has a wear field.
    """
    from matplotlib.tri import Triangulation

    with_wear = [(r, label) for r, label in zip(results, labels, strict=True) if r.wear]
    if not with_wear:
        return None
    fig = _figure(9.0, 0.6 + 3.4 * len(with_wear))
    axes = fig.subplots(len(with_wear), 2, squeeze=False)
    for col, surface in enumerate(("head", "cup")):
        centre = projection_centre([r for r, _ in with_wear], surface)
        maps = {}
        for row, (r, _) in enumerate(with_wear):
            field = r.wear.get(surface)
            if field is not None:
                xy, faces, keep = _map_geometry(field, centre)
                maps[row] = (xy, faces, field.depth_m[keep] * M_TO_UM)
        vmax = max((float(d.max(initial=0.0)) for _, _, d in maps.values()), default=0.0)
        vmax = vmax if vmax > 0 else 1.0
        window = _worn_window(list(maps.values()), vmax)
        mappable = None
        for row, (_, label) in enumerate(with_wear):
            ax = axes[row, col]
            if row not in maps:
                ax.set_axis_off()
                continue
            xy, faces, depth_um = maps[row]
            if window is not None:
                # drawing only the faces in view keeps a level-6 mesh quick to render
                inside = ((xy[:, 0] >= window[0][0]) & (xy[:, 0] <= window[0][1])
                          & (xy[:, 1] >= window[1][0]) & (xy[:, 1] <= window[1][1]))
                faces = faces[np.any(inside[faces], axis=1)]
            tri = Triangulation(xy[:, 0], xy[:, 1], faces)
            mappable = ax.tripcolor(tri, facecolors=depth_um[faces].mean(axis=1),
                                    cmap="viridis", vmin=0.0, vmax=vmax, edgecolors="none")
            if window is not None:
                ax.set_xlim(*window[0])
                ax.set_ylim(*window[1])
            ax.set_aspect("equal")
            ax.set_title(f"{label}: {surface} (max {depth_um.max(initial=0.0):.3g} µm)",
                         fontsize="small")
            ax.set_xlabel("x′ [mm]", fontsize="small")
            ax.set_ylabel("y′ [mm]", fontsize="small")
            ax.tick_params(labelsize="small")
        if mappable is not None:
            fig.colorbar(mappable, ax=axes[:, col].tolist(), location="bottom", shrink=0.8,
                         aspect=30, label=f"{surface} wear depth [µm]")
    return fig


def figure_png(fig) -> bytes:
    """PNG bytes of a figure (100 dpi)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
