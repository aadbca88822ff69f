"""Figures. Every function returns a matplotlib Figure (Agg backend) and never shows or saves it."""

from __future__ import annotations

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .events import EventKind  # noqa: E402
from .result import SimulationResult  # noqa: E402

_EVENT_STYLE = {EventKind.CONTACT: ("tab:green", "--"), EventKind.APPROACH_END: ("black", ":"),
                EventKind.SEPARATION: ("tab:red", "--"), EventKind.RECONTACT: ("tab:purple", "--"),
                EventKind.CAPTURE: ("tab:blue", "-."), EventKind.IMPACT_END: ("gray", "-"),
                EventKind.YIELD: ("tab:orange", "-."), EventKind.YIELD_END: ("tab:brown", ":")}


def mark_events(ax, result: SimulationResult, label: bool = False) -> None:
    """Vertical lines at the events (phase boundaries), optionally labelled."""
    seen = set()
    for ev in result.events:
        color, ls = _EVENT_STYLE[ev.kind]
        text = ev.kind.value + (f" ({ev.rod})" if ev.rod else "")
        ax.axvline(ev.t, color=color, ls=ls, lw=0.8, alpha=0.8,
                   label=text if label and text not in seen else None)
        seen.add(text)


def trajectory_figure(result: SimulationResult, title: str = "", si: bool | None = None):
    """x, v and the forces against t, with the phase boundaries marked."""
    si = result.units is not None if si is None else si
    u = result.units
    ts, xs, vs, fs = (u.time, u.length, u.velocity, u.force) if si else (1, 1, 1, 1)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 8), sharex=True, constrained_layout=True)
    t = result.t * ts
    axes[0].plot(t, result.x * xs, color="tab:blue")
    axes[0].set_ylabel("crush x [m]" if si else "x (dimensionless)")
    axes[1].plot(t, result.v * vs, color="tab:orange")
    axes[1].axhline(0, color="gray", lw=0.5)
    axes[1].set_ylabel("velocity v [m/s]" if si else "v (dimensionless)")
    for name, f in result.forces.items():
        axes[2].plot(t, f * fs, label=f"rod {name}")
    if result.friction.any():
        axes[2].plot(t, result.friction * fs, color="gray", lw=1, label="friction q")
    axes[2].set_ylabel("force [N]" if si else "force (dimensionless)")
    axes[2].set_xlabel("t [s]" if si else "t (dimensionless)")
    for ax in axes:
        if si:
            for ev in result.events:
                color, ls = _EVENT_STYLE[ev.kind]
                ax.axvline(ev.t * ts, color=color, ls=ls, lw=0.8, alpha=0.8)
        else:
            mark_events(ax, result, label=ax is axes[0])
        ax.grid(alpha=0.3)
    axes[2].legend(loc="best", fontsize=8)
    if not si:
        axes[0].legend(loc="lower right", fontsize=7)
    fig.suptitle(f"{title}  scheme={result.scheme}, dt={result.dt:g}, script: {result.script.value}", fontsize=10)
    return fig


def compare_figure(results: dict[str, SimulationResult], title: str = ""):
    """x, v and rod forces of several runs overlaid (label -> result), with x differences to the first."""
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 10), sharex=True, constrained_layout=True)
    labels = list(results)
    ref = results[labels[0]]
    for k, (label, r) in enumerate(results.items()):
        ls = ["-", "--", ":", "-."][k % 4]
        axes[0].plot(r.t, r.x, ls=ls, label=label)
        axes[1].plot(r.t, r.v, ls=ls, label=label)
        for name, f in r.forces.items():
            axes[2].plot(r.t, f, ls=ls, label=f"{name}, {label}")
        if k:
            common = r.t <= min(r.t[-1], ref.t[-1])
            t = r.t[common]
            axes[3].plot(t, r.x[common] - np.interp(t, ref.t, ref.x), ls=ls,
                         label=f"{label} - {labels[0]}")
    axes[0].set_ylabel("x")
    axes[1].set_ylabel("v")
    axes[2].set_ylabel("rod forces")
    axes[3].set_ylabel(f"x - x[{labels[0]}]")
    axes[3].set_xlabel("t (dimensionless)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=10)
    return fig
