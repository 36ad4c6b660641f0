"""Colour scales shared by the 3D scene and the PNG maps.

Both viewers map wear depth linearly from 0 to the largest depth of head
and cup together, so the two components can be compared by colour.
"""

from __future__ import annotations

import io
import math

import numpy as np

from hipdyn.viz.data import M_TO_UM, ViewerError

DEFAULT_COLORMAP = "viridis"
#: contact-track colours (3D scene and PNG maps), away from the usual colormaps' hues
TRACK_CUP_RGB = (1.0, 0.1, 0.6)
TRACK_HEAD_RGB = (0.95, 0.35, 0.0)

#: smallest colour-scale top [m]; an unworn run still gets a valid scale
MIN_SCALE_TOP_M = 1e-9


def get_colormap(name: str):
    """A matplotlib colormap by name.

    Raises
    ------
    ViewerError
        If matplotlib has no colormap of that name.
    """
    import matplotlib

    try:
        return matplotlib.colormaps[name]
    except KeyError:
        raise ViewerError(f"unknown colormap {name!r}; use a matplotlib name such as "
                          "viridis, inferno, magma, plasma, cividis or turbo") from None


def scale_top_m(max_depth_m: float) -> float:
    """Top of the depth colour scale [m] for a largest depth [m]."""
    return max(float(max_depth_m), MIN_SCALE_TOP_M)


def depth_colours(depth_m: np.ndarray, top_m: float, cmap) -> np.ndarray:
    """Per-vertex RGB for wear depths.

    Parameters
    ----------
    depth_m : numpy.ndarray, shape (n,)
        Wear depth [m].
    top_m : float
        Depth mapped to the top colour [m].
    cmap : matplotlib.colors.Colormap

    Returns
    -------
    numpy.ndarray, shape (n, 3)
        RGB in [0, 1], float32.
    """
    t = np.clip(np.asarray(depth_m, dtype=float) / top_m, 0.0, 1.0)
    return cmap(t)[:, :3].astype(np.float32)


def nice_factor(target: float) -> float:
    """Largest 1-2-5 number not above ``target`` (a factor a reader can say aloud)."""
    if not target > 0 or not math.isfinite(target):
        return 0.0
    exp = math.floor(math.log10(target))
    for mantissa in (5.0, 2.0):
        if mantissa * 10.0**exp <= target * (1 + 1e-12):
            return mantissa * 10.0**exp
    return 10.0**exp


def colorbar_png(cmap, top_m: float, notes: list[str], legend: list[tuple[str, str]] = (),
                 height_px: int = 480, dpi: int = 100) -> bytes:
    """A vertical colour bar in µm as PNG bytes (a texture for the 3D scene).

    Parameters
    ----------
    cmap : matplotlib.colors.Colormap
    top_m : float
        Depth at the top of the bar [m].
    notes : list of str
        Lines of text under the bar (maxima, exaggeration factors).
    legend : list of (label, colour)
        Line samples, e.g. the contact tracks.
    height_px : int
        Image height [px]; the width is 0.55 of it.

    Returns
    -------
    bytes
        An RGB PNG with a white background.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    fig = Figure(figsize=(0.55 * height_px / dpi, height_px / dpi), dpi=dpi, facecolor="white")
    cax = fig.add_axes((0.12, 0.40, 0.16, 0.52))
    norm = mpl.colors.Normalize(vmin=0.0, vmax=top_m * M_TO_UM)
    fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    cax.set_title("wear depth [µm]", fontsize=10, loc="left")
    cax.tick_params(labelsize=9)
    y = 0.33
    for label, colour in legend:
        fig.add_artist(mpl.lines.Line2D([0.06, 0.22], [y + 0.008, y + 0.008], color=colour, lw=3,
                                        transform=fig.transFigure))
        fig.text(0.26, y, label, fontsize=9)
        y -= 0.05
    for line in notes:
        fig.text(0.06, y, line, fontsize=8)
        y -= 0.045
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="white")
    return buf.getvalue()
