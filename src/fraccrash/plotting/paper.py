"""The figures of ``fraccrash reproduce``: the paper's Figs. 3-6 in its layout, with the experimental
points, and the staged fits with plastic sliders (each a :class:`~matplotlib.figure.Figure`, no pyplot)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..data import paper_data
from ..fit import model_displacement
from ..paper import T1, T_END, one_rod_model, two_rod_model
from ..simulate import simulate
from .simulation import FORCE_COLORS, V_COLOR, mark_events
from ._doc import REPRODUCTION, figure_doc

if TYPE_CHECKING:
    from ..model import Model
    from ..paper import Reproduction


def _subplots(*args, figsize=None, **kwargs):
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(*args, **kwargs)


def _curve(model: Model, t_max: float, scheme: str, dt: float):
    tt = np.linspace(0.0, t_max, 500)
    return tt, model_displacement(model, tt, scheme=scheme, dt=dt)[0]


def _experiment(ax, data, label="experimental [6]") -> None:
    ax.plot(data.t, data.values, "--", color="black", lw=1)
    ax.plot(data.t, data.values, "o", color="black", ms=4, mfc="white", label=label)


def _finish(ax, xlabel="t", ylabel="x") -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")


@figure_doc(REPRODUCTION)
def fig3(rep: Reproduction):
    """Fig. 3: one rod on all data."""
    fig, ax = _subplots(figsize=(6.5, 4.5))
    c = rep.case("one-rod-fractional")
    ax.plot(*_curve(one_rod_model(), T_END, rep.scheme, rep.dt), color="tab:blue",
            label="paper's parameters (alpha=0.999, tau_x=24.886, tau_f=0.047)")
    ax.plot(*_curve(rep.fits["one-rod-fractional"].model, T_END, rep.scheme, rep.dt), color="tab:orange",
            label=f"refit (SSE {c['refit']['sse']:.3g} vs {c['paper']['sse']:.3g})")
    ax.plot(*_curve(rep.fits["global/fractional-one-rod"].model, T_END, rep.scheme, rep.dt), color="tab:green",
            ls=":", label="refit with eps free")
    _experiment(ax, paper_data("all"))
    ax.set_title("Fig. 3: one fractional rod, all data", fontsize=10)
    _finish(ax)
    return fig


@figure_doc(REPRODUCTION)
def fig4(rep: Reproduction):
    """Fig. 4: the first phase, longer rod alone; below it t - x, where the curves differ visibly."""
    fig, (ax, axd) = _subplots(2, 1, figsize=(6.5, 6.5), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 2]})
    data = paper_data("table1")
    curves = ((two_rod_model(False), "tab:blue", "-", "paper, fractional (alpha = 0.328)"),
              (two_rod_model(True), "tab:purple", "-.", "paper, standard Zener"),
              (rep.fits["phase1-fractional"].model, "tab:orange", "--", "refit (fractional and classical alike)"))
    for model, color, ls, label in curves:
        tt, xx = _curve(model, T1, rep.scheme, rep.dt)
        ax.plot(tt, xx, color=color, ls=ls, label=label)
        axd.plot(tt, tt - xx, color=color, ls=ls)
    tt = np.linspace(0, T1, 50)
    ax.plot(tt, tt, color="gray", lw=0.8, ls=":", label="x = t (no deceleration)")
    _experiment(ax, data)
    axd.plot(data.t, data.t - data.values, "o", color="black", ms=4, mfc="white")
    axd.axhline(0, color="gray", lw=0.8, ls=":")
    axd.set_ylabel("t - x (crush lost to deceleration)")
    axd.annotate("points below 0 need x > t:\nfaster than the impact speed", xy=(0.015, -0.0007),
                 xytext=(0.02, -0.0004), fontsize=7, arrowprops={"arrowstyle": "->", "lw": 0.6})
    axd.grid(alpha=0.3)
    axd.set_xlabel("t")
    ax.set_title("Fig. 4: first phase, Table 1", fontsize=10)
    ax.set_ylabel("x")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


@figure_doc(REPRODUCTION)
def fig5(rep: Reproduction):
    """Fig. 5: (a) two fractional rods, (b) two standard Zener rods, all three phases."""
    fig, axes = _subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, classical, key, tag in ((axes[0], False, "phase1-fractional/stage2", "(a) fractional Zener"),
                                    (axes[1], True, "phase1-classical/stage2", "(b) standard Zener")):
        ax.plot(*_curve(two_rod_model(classical), T_END, rep.scheme, rep.dt), color="tab:blue",
                label="paper's parameters")
        ax.plot(*_curve(rep.fits[key].model, T_END, rep.scheme, rep.dt), color="tab:orange", ls="--",
                label="staged refit")
        glob = "global/zener-two-rod" if classical else "global/fractional-two-rod"
        ax.plot(*_curve(rep.fits[glob].model, T_END, rep.scheme, rep.dt), color="tab:green", ls=":",
                label="global fit (all parameters)")
        _experiment(ax, paper_data("all"))
        ax.axvline(T1, color="gray", lw=0.6, ls="--")
        ax.set_title(f"Fig. 5{tag}", fontsize=10)
        _finish(ax)
    return fig


@figure_doc(REPRODUCTION)
def fig6(rep: Reproduction):
    """Fig. 6: (a) velocity, (b) contact forces f (dashed) and p (continuous), two fractional rods."""
    fig, (ax, axf) = _subplots(1, 2, figsize=(11, 4.5))
    rep_fig = rep.paper_figures["reported"]
    runs = []
    for model, style, label in ((two_rod_model(False), "-", "paper's parameters"),
                                (rep.fits["phase1-fractional/stage2"].model, ":", "staged refit")):
        r = simulate(model, scheme=rep.scheme, dt=rep.dt, t_end=T_END + 2 * rep.dt)
        runs.append(r)
        ax.plot(r.t, r.v, ls=style, color=V_COLOR, label=f"v, {label}")
        axf.plot(r.t, r.forces["long"], ls="--" if style == "-" else (0, (1, 2)), color=FORCE_COLORS[0],
                 label=f"f (longer rod), {label}")
        axf.plot(r.t, r.forces["short"], ls=style, color=FORCE_COLORS[1], label=f"p (shorter rod), {label}")
    first = runs[0]
    ax.plot([T_END], [rep_fig["v_T"]], "k*", ms=10, label=f"paper: v(T) = {rep_fig['v_T']}")
    axf.plot([T_END], [rep_fig["f_long_T"]], "k*", ms=10, label=f"paper: f(T) = {rep_fig['f_long_T']}")
    ax.axhline(0, color="gray", lw=0.6)
    for a in (ax, axf):
        a.axvline(rep_fig["T2"], color="gray", lw=0.6, ls=":")
    ax.set_title("Fig. 6(a): velocity of the block", fontsize=10)
    axf.set_title("Fig. 6(b): contact forces", fontsize=10)
    # the events of the run with the paper's parameters, with their own legend (drawn before the curves')
    mark_events(ax, first, legend=True, loc="center right")
    mark_events(axf, first)
    _finish(ax, ylabel="v")
    _finish(axf, ylabel="force")
    return fig


@figure_doc(REPRODUCTION)
def fig_permanent_crush(rep: Reproduction):
    """Issue 11: the classical staged fits with sliders (mu free, <= 1, = 0) against the data, and the
    force-crush of the frictionless one: loading, yield, unloading, permanent set."""
    fig, (ax, axf) = _subplots(1, 2, figsize=(11, 4.5))
    tags = (("", "no sliders, mu free"), ("/sliders/mu<=1", "sliders, mu <= 1"), ("/sliders/mu=0", "sliders, mu = 0"))
    for tag, label in tags:
        m = rep.fits["phase1-classical/stage2" + tag].model
        ax.plot(*_curve(m, T_END, rep.scheme, rep.dt), label=f"{label} (mu = {m.friction.mu:.3g})")
    _experiment(ax, paper_data("all"))
    ax.set_title("Staged classical fits with and without sliders", fontsize=10)
    _finish(ax)
    r = simulate(rep.fits["phase1-classical/stage2/sliders/mu=0"].model, scheme=rep.scheme, dt=rep.dt)
    axs = axf.twinx()   # the short rod's force is ~50x the long rod's
    for name, color, axr in (("long", "tab:blue", axf), ("short", "tab:orange", axs)):
        y = r.x - (r.x[np.searchsorted(r.t, r.event_time("contact", name))] if name == "short" else 0.0)
        on = r.t >= r.event_time("contact", name)
        axr.plot(y[on], r.forces[name][on], color=color, label=f"{name} rod, set p = {r.plastic[name][-1]:.4g}")
        for kind, mk in (("yield", "o"), ("yield-end", "s")):
            t = r.event_time(kind, name)
            if t is not None:
                k = int(np.searchsorted(r.t, t))
                axr.plot(y[k], r.forces[name][k], mk, color=color, ms=6, label=f"{kind} ({name})")
        axr.axvline(r.plastic[name][-1], color=color, ls="--", lw=0.8)
        axr.set_ylabel(f"{name} rod force (dimensionless)", color=color)
    axs.legend(fontsize=8, loc="center right")
    axf.set_title("Force-crush of the frictionless fit with sliders (dashed: permanent set)", fontsize=10)
    axf.set_xlabel("rod compression y")
    axf.grid(alpha=0.3)
    axf.legend(fontsize=8, loc="lower right")
    return fig


FIGURES = {"fig3.png": fig3, "fig4.png": fig4, "fig5.png": fig5, "fig6.png": fig6,
           "permanent-crush.png": fig_permanent_crush}
"""The figures ``fraccrash reproduce`` writes, by file name."""


