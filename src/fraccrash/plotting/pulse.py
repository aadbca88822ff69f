"""Figures of a processed pulse. Every function returns a matplotlib Figure and never shows or saves it.

The figures are built on :class:`matplotlib.figure.Figure` directly, not through pyplot: no backend is
chosen and no global state is touched.
"""

from __future__ import annotations


import numpy as np
from matplotlib.figure import Figure

from ..pulse.metrics import PulseMetrics
from ..pulse.processing import ProcessedPulse
from ..pulse.readers import G0
from ._doc import PULSE, TITLE, figure_doc


def _fmt(x, spec: str, scale: float = 1.0) -> str:
    return "n/a" if x is None else format(x * scale, spec)


def _marks(ax, m: PulseMetrics, label: bool = False) -> None:
    if m.time_of_max_crush_s is not None:
        ax.axvline(m.time_of_max_crush_s * 1e3, color="tab:blue", ls="--", lw=0.8,
                   label="max crush" if label else None)
    if m.separated and m.separation_time_s is not None:
        ax.axvline(m.separation_time_s * 1e3, color="tab:red", ls="--", lw=0.8,
                   label="separation" if label else None)


@figure_doc(*PULSE, TITLE)
def pulse_figure(p: ProcessedPulse, m: PulseMetrics, title: str = ""):
    """Acceleration (raw and filtered), velocity and crush against time, with max crush and separation."""
    fig = Figure(figsize=(7.5, 8.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    tms = p.t * 1e3
    if p.quantity == "acceleration" and p.cfc_applied:
        axes[0].plot(tms, p.raw / G0, color="0.7", lw=0.7, label="unfiltered")
    label = "unfiltered" if p.cfc is None else f"CFC {p.cfc}" + ("" if p.cfc_applied else " (as delivered)")
    axes[0].plot(tms, p.a / G0, color="tab:red", lw=1.2, label=label)
    axes[0].set_ylabel("acceleration [g]")
    axes[0].axhline(0, color="gray", lw=0.5)
    axes[1].plot(tms, p.v, color="tab:orange")
    axes[1].axhline(0, color="gray", lw=0.5)
    axes[1].set_ylabel("velocity [m/s]")
    if m.olc_t1_s is not None and m.olc_t2_s is not None and m.olc_g is not None:
        tt = np.array([0.0, m.olc_t1_s, m.olc_t2_s])
        vo = np.array([p.v0, p.v0, p.v0 - m.olc_g * G0 * (m.olc_t2_s - m.olc_t1_s)])
        axes[1].plot(tt * 1e3, vo, color="tab:purple", lw=1, ls=":", label=f"OLC occupant ({m.olc_g:.1f} g)")
        axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(tms, p.crush, color="tab:blue")
    axes[2].set_ylabel("crush [m]")
    axes[2].set_xlabel("time since first contact [ms]")
    for ax in axes:
        _marks(ax, m, label=ax is axes[0])
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right", fontsize=8)
    text = (f"dv = {_fmt(m.delta_v_m_s, '.2f')} m/s, C_max = {_fmt(m.max_crush_m, '.0f', 1e3)} mm at "
            f"{_fmt(m.time_of_max_crush_s, '.1f', 1e3)} ms, e = {_fmt(m.restitution, '.3f')}")
    fig.suptitle(f"{title}\n{text}" if title else text, fontsize=10)
    return fig


@figure_doc(*PULSE, TITLE)
def force_crush_figure(p: ProcessedPulse, m: PulseMetrics, title: str = ""):
    """Contact force (-m a; -a/g without a mass) against crush, over the impact (first contact to separation)."""
    fig = Figure(figsize=(6.5, 4.8), layout="constrained")
    ax = fig.subplots()
    s = p.after_contact()
    t, a, c = p.t[s], p.a[s], p.crush[s]
    end = m.separation_time_s if m.separation_time_s is not None else t[-1]
    keep = t <= end + 0.5 * p.dt
    if m.mass_kg is not None:
        ax.plot(c[keep], -m.mass_kg * a[keep] / 1e3, color="tab:green")
        ax.set_ylabel("contact force -m a [kN]")
    else:
        ax.plot(c[keep], -a[keep] / G0, color="tab:green")
        ax.set_ylabel("contact force / weight, -a/g")
    if m.max_crush_m is not None:
        ax.axvline(m.max_crush_m, color="tab:blue", ls="--", lw=0.8, label=f"C_max = {m.max_crush_m * 1e3:.0f} mm")
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_xlabel("dynamic crush [m]")
    ax.grid(alpha=0.3)
    if m.max_crush_m is not None:
        ax.legend(loc="best", fontsize=8)
    extra = "" if m.energy_absorbed_j is None else f", E = {m.energy_absorbed_j / 1e3:.1f} kJ"
    esw = "n/a" if m.esw_m_s2 is None else f"{m.esw_m_s2 / G0:.1f}"
    ax.set_title(f"{title}  ESW = {esw} g{extra}".strip(), fontsize=10)
    return fig


_COLORS = ("tab:gray", "tab:olive", "tab:cyan", "tab:orange", "tab:green", "tab:blue")


@figure_doc(("comp", "A rod-law comparison (:mod:`fraccrash.pulse.comparison`)."), TITLE)
def comparison_figure(comp, title: str = ""):
    """The fitted velocity of every candidate against the measured one, and the residuals (SI, ms from
    first contact)."""
    from ..fit import model_series

    u = comp.units
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    ax, axr = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.6]})
    t_ms = comp.data.t * u.time * 1e3
    ax.plot(t_ms, comp.data.values * u.v0, "o", color="black", ms=3, label="measured", zorder=5)
    tt = np.linspace(0.0, float(comp.data.t[-1]), 400)
    best = comp.best.name
    for f, color in zip(comp.fits, _COLORS):
        r = f.result
        y, _ = model_series(r.model, tt, "velocity", scheme=r.scheme, dt=r.dt)
        lw = 2.2 if f.name == best else 1.1
        ax.plot(tt * u.time * 1e3, y * u.v0, color=color, lw=lw,
                label=f"{f.name}: RMSE {f.rmse_si:.3f} m/s, AICc {r.aicc:.1f}")
        axr.plot(t_ms, (r.fit_values - r.data_values) * u.v0, color=color, lw=lw)
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_ylabel("vehicle velocity [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=7.5)
    axr.axhline(0, color="gray", lw=0.6)
    axr.set_ylabel("fit - measured [m/s]")
    axr.set_xlabel("time since first contact [ms]")
    axr.grid(alpha=0.3)
    fig.suptitle(title or f"Model comparison on the same {len(comp.data)} velocity points "
                 f"({comp.spacing_s * 1e3:g} ms apart); thick: smallest AICc", fontsize=10)
    return fig


@figure_doc(("comp", "A rod-law comparison (:mod:`fraccrash.pulse.comparison`)."),
            ("p, m", "The processed pulse and its metrics."), ("mass", "Vehicle mass (kg)."), TITLE)
def force_crush_comparison_figure(comp, p: ProcessedPulse, m: PulseMetrics, mass: float, title: str = ""):
    """Measured contact force -m a against crush (first contact to separation) with the best fit's and the
    best one-rod fit's."""
    from ..pulse.comparison import model_force_crush

    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.subplots()
    s = p.after_contact()
    t, a, c = p.t[s], p.a[s], p.crush[s]
    end = comp.window_s[1]
    keep = t <= end + 0.5 * p.dt
    ax.plot(c[keep], -mass * a[keep] / 1e3, color="black", lw=1.0, label=f"measured (CFC {p.cfc})"
            if p.cfc is not None else "measured (unfiltered)")
    one = min((f for f in comp.fits if f.rods == 1), key=lambda f: f.result.aicc)
    for f, color in ((comp.best, "tab:blue"), (one, "tab:orange")):
        curves = model_force_crush(f.result.model, comp.units, end)
        ax.plot(curves["crush_m"], curves["force_n"] / 1e3, color=color, lw=1.8,
                label=f"{f.name} (RMSE {f.rmse_si:.3f} m/s)")
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_xlabel("dynamic crush [m]")
    ax.set_ylabel("contact force -m a [kN]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"Force-crush, first contact to separation ({end * 1e3:.1f} ms), m = {mass:g} kg",
                 fontsize=10)
    return fig
