"""Figures. Every function returns a :class:`matplotlib.figure.Figure` and never shows or saves it.

The figures are made without pyplot, so that drawing one changes no global state (no backend is
selected, no figure is registered): ``fig.savefig`` renders them with Agg.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..events import EventKind
from ..result import SimulationResult
from ._doc import TITLE, figure_doc

_EVENT_STYLE = {EventKind.CONTACT: ("tab:green", "--"), EventKind.APPROACH_END: ("black", ":"),
                EventKind.SEPARATION: ("tab:red", "--"), EventKind.RECONTACT: ("tab:purple", "--"),
                EventKind.CAPTURE: ("tab:blue", "-."), EventKind.IMPACT_END: ("gray", "-"),
                EventKind.YIELD: ("tab:orange", "-."), EventKind.YIELD_END: ("tab:brown", ":")}


# x and v have their own colours; forces take theirs from a palette that repeats neither them nor an event's
X_COLOR = "tab:blue"
V_COLOR = "tab:orange"
FORCE_COLORS = ("tab:brown", "darkviolet", "tab:olive", "tab:cyan", "tab:pink", "navy", "darkgoldenrod", "teal",
                "maroon", "slateblue")
"""Rod force colours, in rod order (cycled beyond ten rods)."""
FRICTION_COLOR = "dimgray"
RUN_COLORS = ("tab:blue", "tab:orange", "tab:green", "black", "tab:gray", "goldenrod")
"""compare: one colour per run for x, v and the differences (forces use :data:`FORCE_COLORS`)."""


def mark_events(ax, result: SimulationResult, legend: bool = False, ts: float = 1.0,
                loc: str = "lower right") -> None:
    """Vertical lines at the events of ``result`` (phase boundaries; times scaled by ``ts``), optionally
    named in a legend of their own (kept beside any legend the axes get later)."""
    seen = {}
    for ev in result.events:
        color, ls = _EVENT_STYLE[ev.kind]
        text = ev.kind.value + (f" ({ev.rod})" if ev.rod else "")
        line = ax.axvline(ev.t * ts, color=color, ls=ls, lw=0.8, alpha=0.8)
        seen.setdefault(text, line)
    if legend and seen:
        leg = ax.legend(list(seen.values()), list(seen), loc=loc, fontsize=7, title="events", title_fontsize=7)
        ax.add_artist(leg)


@figure_doc(("result", "The simulation."), TITLE,
            ("si", "Draw in SI units; None: when the result has them."))
def trajectory_figure(result: SimulationResult, title: str = "", si: bool | None = None):
    """x, v and the forces against t, with the phase boundaries marked and named in a legend."""
    si = result.units is not None if si is None else si
    u = result.units
    ts, xs, vs, fs = (u.time, u.length, u.velocity, u.force) if si else (1, 1, 1, 1)
    fig = Figure(figsize=(7.5, 8), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = result.t * ts
    axes[0].plot(t, result.x * xs, color=X_COLOR)
    axes[0].set_ylabel("crush x [m]" if si else "x (dimensionless)")
    axes[1].plot(t, result.v * vs, color=V_COLOR)
    axes[1].axhline(0, color="gray", lw=0.5)
    axes[1].set_ylabel("velocity v [m/s]" if si else "v (dimensionless)")
    for k, (name, f) in enumerate(result.forces.items()):
        axes[2].plot(t, f * fs, color=FORCE_COLORS[k % len(FORCE_COLORS)], label=f"rod {name}")
    if result.friction.any():
        axes[2].plot(t, result.friction * fs, color=FRICTION_COLOR, lw=1, label="friction q")
    axes[2].set_ylabel("force [N]" if si else "force (dimensionless)")
    axes[2].set_xlabel("t [s]" if si else "t (dimensionless)")
    mark_events(axes[0], result, legend=True, ts=ts)
    for ax in axes:
        if ax is not axes[0]:
            mark_events(ax, result, ts=ts)
        ax.grid(alpha=0.3)
    axes[2].legend(loc="best", fontsize=8)
    step = f"dt={result.dt * ts:g} s" if si else f"dt={result.dt:g}"
    fig.suptitle(f"{title}  scheme={result.scheme}, {step}, script: {result.script.value}", fontsize=10)
    return fig


@figure_doc(("results", "Label -> simulation; the first is the reference of the differences."), TITLE,
            ("si", "Draw in SI units; None: when every result has them."))
def compare_figure(results: dict[str, SimulationResult], title: str = "", si: bool | None = None):
    """x, v and rod forces of several runs overlaid (label -> result), with x differences to the first.

    Runs differ by line style (and colour in x, v and the differences); forces are coloured by rod from a
    palette of their own. The first run's events are marked, with their legend."""
    labels = list(results)
    ref = results[labels[0]]
    si = ref.units is not None if si is None else si
    u = ref.units
    ts, xs, vs, fs = (u.time, u.length, u.velocity, u.force) if si else (1, 1, 1, 1)
    fig = Figure(figsize=(7.5, 10), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for k, (label, r) in enumerate(results.items()):
        ls = ["-", "--", ":", "-."][k % 4]
        color = RUN_COLORS[k % len(RUN_COLORS)]
        axes[0].plot(r.t * ts, r.x * xs, ls=ls, color=color, label=label)
        axes[1].plot(r.t * ts, r.v * vs, ls=ls, color=color, label=label)
        for j, (name, f) in enumerate(r.forces.items()):
            axes[2].plot(r.t * ts, f * fs, ls=ls, color=FORCE_COLORS[j % len(FORCE_COLORS)], label=f"{name}, {label}")
        if k:
            common = r.t <= min(r.t[-1], ref.t[-1])
            t = r.t[common]
            axes[3].plot(t * ts, (r.x[common] - np.interp(t, ref.t, ref.x)) * xs, ls=ls, color=color,
                         label=f"{label} - {labels[0]}")
    axes[0].set_ylabel("crush x [m]" if si else "x")
    axes[1].set_ylabel("velocity v [m/s]" if si else "v")
    axes[2].set_ylabel("rod forces [N]" if si else "rod forces")
    axes[3].set_ylabel(f"x - x[{labels[0]}]" + (" [m]" if si else ""))
    axes[3].set_xlabel("t [s]" if si else "t (dimensionless)")
    mark_events(axes[0], ref, legend=True, ts=ts, loc="upper left")
    for ax in axes:
        if ax is not axes[0]:
            mark_events(ax, ref, ts=ts)
        ax.grid(alpha=0.3)
        if ax is not axes[1] and ax.get_legend_handles_labels()[1]:  # v has the same runs as x
            ax.legend(fontsize=7, loc="lower right" if ax is axes[0] else "best")
    import textwrap

    head, sep, runs = title.partition(": ")
    if not sep:
        head, runs = "", title
    runs += f"  (events of {labels[0]})" if ref.events else ""
    # wrapped so that a long list of runs stays inside the figure
    fig.suptitle("\n".join(([head + ":"] if head else []) + textwrap.wrap(runs, 110)), fontsize=9)
    return fig
