"""Layout checks of a matplotlib Figure, as a reader sees the saved PNG.

``problems(fig)`` lays the figure out (``draw_without_rendering``, the layout engine included)
and returns what a reviewer would flag, one line each:

- a title (the suptitle, an axes' titles), an axis label or a legend whose window extent
  (``artist.get_window_extent(renderer)``) leaves the figure's bbox: clipped in the PNG;
- a legend that covers more than ``max_share`` (2 %) of the data points of an axes: the vertices
  of its lines and the points of its scatters, in display coordinates, that lie inside the
  axes (drawn) and inside the legend's window extent. Every axes the legend overlaps is
  checked, its own and its neighbours (a legend outside its axes can cover the next panel).
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PathCollection
from matplotlib.transforms import Bbox

TOLERANCE_PX = 1.0  # anti-aliasing: an extent may touch the edge
# The legends a reviewer flagged as over the data (the figures before the legends moved out,
# on the workspace data) covered 4.5 % (babbling's q panel), 6.8-7.4 % (imitation profiles)
# and 9.2 % (reconstruction's shoulder_pitch troughs) of their axes' points: 15 % let them all
# pass. A legend outside the axes covers 0 %.
MAX_SHARE = 0.02


def _texts(fig):
    """(what, Text) of every non-empty title and axis label of the figure."""
    out = []
    if fig._suptitle is not None and fig._suptitle.get_text():
        out.append(("suptitle", fig._suptitle))
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        name = ax.get_title() or f"axes {i}"
        for what, t in (("title", ax.title), ("left title", ax._left_title), ("right title", ax._right_title),
                        ("x label", ax.xaxis.label), ("y label", ax.yaxis.label)):
            if t.get_text() and t.get_visible():
                out.append((f"{what} of '{name}'", t))
    return out


def _legends(fig):
    out = [("figure legend", leg) for leg in fig.legends]
    for i, ax in enumerate(fig.axes):
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            out.append((f"legend of '{ax.get_title() or f'axes {i}'}'", leg))
    return out


def data_points(ax) -> np.ndarray:
    """Display coordinates (n x 2) of the axes' line vertices and scatter points that are
    drawn (finite, inside the axes' window)."""
    pts = []
    for line in ax.get_lines():
        if line.get_visible():
            xy = np.asarray(line.get_xydata(), dtype=np.float64)
            if len(xy):
                pts.append(line.get_transform().transform(xy))
    for c in ax.collections:
        if isinstance(c, PathCollection) and c.get_visible():
            off = np.asarray(c.get_offsets(), dtype=np.float64)
            if len(off):
                pts.append(c.get_offset_transform().transform(off))
    if not pts:
        return np.empty((0, 2))
    p = np.concatenate(pts)
    p = p[np.isfinite(p).all(1)]
    box = ax.get_window_extent()
    inside = (p[:, 0] >= box.x0) & (p[:, 0] <= box.x1) & (p[:, 1] >= box.y0) & (p[:, 1] <= box.y1)
    return p[inside]


def _outside(ext: Bbox, fig_box: Bbox) -> bool:
    return (ext.x0 < fig_box.x0 - TOLERANCE_PX or ext.y0 < fig_box.y0 - TOLERANCE_PX
            or ext.x1 > fig_box.x1 + TOLERANCE_PX or ext.y1 > fig_box.y1 + TOLERANCE_PX)


def problems(fig, max_share: float = MAX_SHARE) -> list[str]:
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    out = []
    for what, t in _texts(fig):
        ext = t.get_window_extent(renderer)
        if _outside(ext, box):
            out.append(f"{what} clipped: extent {_px(ext)} outside the figure {_px(box)}")
    for what, leg in _legends(fig):
        ext = leg.get_window_extent(renderer)
        if _outside(ext, box):
            out.append(f"{what} clipped: extent {_px(ext)} outside the figure {_px(box)}")
        for i, ax in enumerate(fig.axes):
            if not ax.get_visible() or not ext.overlaps(ax.get_window_extent()):
                continue
            p = data_points(ax)
            if not len(p):
                continue
            covered = ((p[:, 0] >= ext.x0) & (p[:, 0] <= ext.x1) & (p[:, 1] >= ext.y0) & (p[:, 1] <= ext.y1)).mean()
            if covered > max_share:
                out.append(f"{what} covers {100 * covered:.0f} % of the data points of "
                           f"'{ax.get_title() or f'axes {i}'}' (at most {100 * max_share:.0f} %)")
    return out


def _px(box: Bbox) -> tuple[int, ...]:
    """(x0, y0, width, height) in whole pixels."""
    return tuple(int(round(v)) for v in box.bounds)
