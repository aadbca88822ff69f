"""Figures of an atlas (``atlas.png``): where each impact script occurs in the swept parameters.

One varied parameter: max crush and the end of the run against the parameter, points coloured by
script, over a script strip.
Two: a map coloured by script. Three: small multiples of such maps, one per value of the third
parameter (at most 12, evenly picked). The model file's own point is marked in every case. Functions
return a matplotlib Figure and never show or save it.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..atlas import SCRIPT_ORDER, AtlasSpec, AtlasTable, Axis
from ._doc import TITLE, figure_doc

SCRIPT_COLORS = {"capture-approach": "#1f77b4", "capture-rebound-all": "#2ca02c",
                 "capture-rebound-partial": "#ff7f0e", "separation": "#d62728", "unfinished": "#d9d9d9",
                 "inadmissible": "#4d4d4d"}
"""Colour of each category (``inadmissible``: the point's parameters break a rule, its row has an error)."""

_CMAP = ListedColormap([SCRIPT_COLORS[s] for s in SCRIPT_ORDER])
_NORM = BoundaryNorm(np.arange(len(SCRIPT_ORDER) + 1) - 0.5, len(SCRIPT_ORDER))
MAX_PANELS = 12
"""Small multiples drawn at most for a third parameter."""


def _codes(table: AtlasTable) -> np.ndarray:
    index = {s: k for k, s in enumerate(SCRIPT_ORDER)}
    return np.array([index.get(c, index["unfinished"]) for c in table.categories()], dtype=float)


def _edges(axis: Axis) -> np.ndarray:
    """Cell edges around the grid values (geometric midpoints on a log axis)."""
    v = axis.values()
    if v.size == 1:
        half = 0.5 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] / 2, v[0] * 2]) if axis.log else np.array([v[0] - half, v[0] + half])
    if axis.log:
        lv = np.log(v)
        mid = 0.5 * (lv[1:] + lv[:-1])
        # the outer edges half a cell beyond the range, kept inside the doubles (an axis from 1e-300 to 1e300
        # put them at 1e-450 and 1e450: 0 and inf, which the plot refuses)
        edges = np.concatenate([[lv[0] - (mid[0] - lv[0])], mid, [lv[-1] + (lv[-1] - mid[-1])]])
        return np.exp(np.clip(edges, _LOG_TINY, _LOG_HUGE))
    mid = 0.5 * v[1:] + 0.5 * v[:-1]
    edges = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    return np.clip(np.nan_to_num(edges, nan=0.0), -_HUGE, _HUGE)


_HUGE = 1e250   # well inside the doubles: log-axis ticks go decades past the edges, overflowing near 1e308
_LOG_TINY, _LOG_HUGE = np.log(1.0 / _HUGE), np.log(_HUGE)


def _label(axis: Axis) -> str:
    return f"{axis.name}" + (" (log scale)" if axis.log else "")


def _inside(axis: Axis, value: float) -> bool:
    e = _edges(axis)
    return min(e[0], e[-1]) <= value <= max(e[0], e[-1])


def _legend_handles(table: AtlasTable) -> list:
    counts = table.counts()
    n = max(1, len(table.rows))
    return [Patch(facecolor=SCRIPT_COLORS[s], edgecolor="0.3", label=f"{s} ({100 * k / n:.1f} %)")
            for s, k in counts.items()]


def _point_label(point: dict[str, float] | None, inside: bool) -> str:
    if point is None:
        return ""
    text = "model file: " + ", ".join(f"{k} = {v:.4g}" for k, v in point.items())
    return text if inside else text + " (outside the map)"


def _map(ax, spec: AtlasSpec, codes2d: np.ndarray, ax0: Axis, ax1: Axis) -> None:
    """A 2-D script map: ax0 along x, ax1 along y; codes2d has shape (ax0.count, ax1.count)."""
    ax.pcolormesh(_edges(ax0), _edges(ax1), codes2d.T, cmap=_CMAP, norm=_NORM, shading="flat")
    if ax0.log:
        ax.set_xscale("log")
    if ax1.log:
        ax.set_yscale("log")
    ax.set_xlabel(_label(ax0))
    ax.set_ylabel(_label(ax1))


def _mark(ax, x: float, y: float) -> Line2D:
    return ax.plot([x], [y], marker="*", ms=16, mfc="white", mec="black", mew=1.2, ls="none", zorder=5)[0]


@figure_doc(("spec", "The atlas's spec."),
            ("table", "Its rows (``AtlasRun.table`` or :func:`~fraccrash.atlas.read_atlas`)."), TITLE)
def atlas_figure(spec: AtlasSpec, table: AtlasTable, title: str = ""):
    """The atlas figure for one, two or three varied parameters (see the module docstring)."""
    if len(table.rows) != spec.size:
        raise ValueError(f"the table has {len(table.rows)} rows, the grid {spec.size} points")
    codes = _codes(table).reshape(spec.shape)
    point = spec.model_point()
    handles = _legend_handles(table)
    u = spec.model.units
    run = (f"dt = {spec.dt * u.time:g} s, t_end = {spec.t_end * u.time:g} s (parameters dimensionless)" if u
           else f"dt = {spec.dt:g}, t_end = {spec.t_end:g}")
    head = (f"{title}: " if title else "") + f"{spec.size} points, scheme {spec.scheme}, {run}"
    axes = spec.axes
    if len(axes) == 1:
        fig = _figure_1d(spec, table, codes, point, handles)
    elif len(axes) == 2:
        fig = Figure(figsize=(8.8, 5.6), layout="constrained")
        ax = fig.subplots()
        _map(ax, spec, codes, axes[0], axes[1])
        if point is not None:
            inside = _inside(axes[0], point[axes[0].name]) and _inside(axes[1], point[axes[1].name])
            if inside:
                handles.append(_mark(ax, point[axes[0].name], point[axes[1].name]))
            else:
                handles.append(Line2D([], [], marker="*", ms=12, mfc="white", mec="black", ls="none"))
            handles[-1].set_label(_point_label(point, inside))
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, title="impact script",
                  title_fontsize=9, frameon=False)
    else:
        fig = _figure_3d(spec, codes, point, handles)
    fig.suptitle(head, fontsize=10)
    return fig


def _figure_1d(spec, table, codes, point, handles):
    axis = spec.axes[0]
    v = axis.values()
    fig = Figure(figsize=(8.8, 6.4), layout="constrained")
    top, mid, strip = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [3, 3, 1]})
    colors = [SCRIPT_COLORS[SCRIPT_ORDER[int(k)]] for k in codes]
    for ax, name, label in ((top, "max_crush", "max crush (dimensionless)"),
                            (mid, "t_final", "end of the run t_final\n(impact end, or t_end)")):
        y = table.column(name)
        ax.plot(v, y, color="0.6", lw=0.8, zorder=1)
        ax.scatter(v, y, c=colors, s=18, edgecolors="0.3", linewidths=0.4, zorder=2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    strip.pcolormesh(_edges(axis), [0, 1], codes[None, :], cmap=_CMAP, norm=_NORM, shading="flat")
    strip.set_yticks([])
    strip.set_ylabel("script")
    strip.set_xlabel(_label(axis))
    if axis.log:
        strip.set_xscale("log")
    if point is not None:
        x = point[axis.name]
        inside = _inside(axis, x)
        if inside:
            for a in (top, mid, strip):
                line = a.axvline(x, color="black", ls="--", lw=1.2)
        else:
            line = Line2D([], [], color="black", ls="--")
        line.set_label(_point_label(point, inside))
        handles.append(line)
    top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, title="impact script",
               title_fontsize=9, frameon=False)
    return fig


def _figure_3d(spec, codes, point, handles):
    a0, a1, a2 = spec.axes
    v2 = a2.values()
    picks = np.unique(np.round(np.linspace(0, a2.count - 1, min(a2.count, MAX_PANELS))).astype(int))
    ncols = min(4, picks.size)
    nrows = math.ceil(picks.size / ncols)
    # at least 4.4 in tall: the legend (outside, upper right) must fit below the title
    fig = Figure(figsize=(3.1 * ncols + 2.6, max(4.4, 2.8 * nrows + 0.6)), layout="constrained")
    grid = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    nearest = None
    if point is not None and _inside(a2, point[a2.name]):
        nearest = int(picks[np.argmin(np.abs(v2[picks] - point[a2.name]))])
    marked = False
    for ax, k in zip(grid.flat, picks):
        _map(ax, spec, codes[:, :, k], a0, a1)
        ax.set_title(f"{a2.name} = {v2[k]:.4g}", fontsize=9)
        if k == nearest and _inside(a0, point[a0.name]) and _inside(a1, point[a1.name]):
            star = _mark(ax, point[a0.name], point[a1.name])
            marked = True
        if not ax.get_subplotspec().is_last_row():
            ax.set_xlabel("")
        if not ax.get_subplotspec().is_first_col():
            ax.set_ylabel("")
    for ax in list(grid.flat)[picks.size:]:
        ax.set_visible(False)
    if point is not None:
        if not marked:
            star = Line2D([], [], marker="*", ms=12, mfc="white", mec="black", ls="none")
        star.set_label((_point_label(point, marked) + (" (nearest panel)" if marked else "")).replace(", ", ",\n"))
        handles.append(star)
    note = f"{picks.size} of {a2.count} values of {a2.name} shown" if picks.size < a2.count else None
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, title="impact script", title_fontsize=9,
               frameon=False)
    if note:
        fig.supxlabel(note, fontsize=8)
    return fig
