"""Figures and numbers of docs/permanent-crush.md (issue 11: rods that yield).

Run from the repository root:  python docs/scripts/permanent_crush.py
Writes docs/figures/permanent-crush-*.png and prints the NHTSA 7504 comparison table (with sliders) that
the page quotes, with the predicted permanent crush beside the measured static crush of test.meta.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fraccrash.data import example_meta, nhtsa_7504
from fraccrash.model import Model, Rod, Simulation
from fraccrash.pulse import metrics_of, process
from fraccrash.pulse.comparison import compare_models
from fraccrash.pulse.fitdata import fit_units
from fraccrash.simulate import simulate

OUT = Path(__file__).resolve().parents[1] / "figures"


def _force_crush_panel(ax, r, rod: str, title: str) -> None:
    y = r.x   # the front rod (gap 0): its compression is the block's displacement
    f, p = r.forces[rod], r.plastic[rod]
    ax.plot(y, f, color="tab:blue", lw=1.6, label="rod force f against its compression y = x")
    ty = r.event_time("yield", rod)
    te = r.event_time("yield-end", rod)
    for t, label, color in ((ty, "yield (slider slips)", "tab:orange"), (te, "yield-end (unloading)", "tab:brown")):
        if t is not None:
            k = int(np.searchsorted(r.t, t))
            ax.plot(y[k], f[k], "o", color=color, label=label)
    ax.axvline(p[-1], color="tab:red", ls="--", lw=1.0, label=f"permanent set p = {p[-1]:.4f}")
    ax.annotate("loading", xy=(y[np.searchsorted(r.t, 0.5 * ty)], f[np.searchsorted(r.t, 0.5 * ty)]),
                xytext=(10, -5), textcoords="offset points", fontsize=8)
    ax.set_xlabel("compression y (dimensionless)")
    ax.set_ylabel("rod force f (dimensionless)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower center")


def figure_law() -> None:
    """One standard Zener rod with a slider (f_y = 1.5, H = 2): loading, yield, unloading, permanent set."""
    m = Model(rods=(Rod("rod", 1.0, 0.5, 0.05, 10.0, gap=0.0, yield_force=1.5, hardening=2.0),),
              simulation=Simulation(3.0, 1e-3))
    r = simulate(m)
    fig = Figure(figsize=(9.0, 3.8), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    _force_crush_panel(a1, r, "rod", "force-crush: f_y = 1.5, H = 2 (tau_x = 0.5, tau_f = 0.05, eps = 10)")
    a2.plot(r.t, r.x, label="x (block, = y)")
    a2.plot(r.t, r.plastic["rod"], label="p (plastic set)")
    a2.plot(r.t, r.x - r.plastic["rod"], label="y_ve = y - p (viscoelastic part)")
    for e in r.events:
        if e.kind.value in ("yield", "yield-end", "separation"):
            a2.axvline(e.t, color="gray", ls=":", lw=0.8)
            a2.text(e.t, a2.get_ylim()[1] * 0.95, e.kind.value, rotation=90, fontsize=7, va="top")
    a2.set_xlabel("t (dimensionless)")
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    a2.set_title("until separation: p stays, y_ve (still > 0) relaxes afterwards", fontsize=9)
    fig.savefig(OUT / "permanent-crush-law.png", dpi=130)


def nhtsa() -> dict:
    pulse = nhtsa_7504()
    p = process(pulse)
    m = metrics_of(p)
    units = fit_units(p, None, pulse.mass)
    t0 = time.perf_counter()
    comp = compare_models(p, m, units, sliders=True, starts=4)
    sec = time.perf_counter() - t0
    meta = example_meta("nhtsa-7504")
    rows = comp.table()
    doc = {"seconds": sec, "static_crush_mean_m": float(meta["static_crush_m"]), "n": len(comp.data),
           "window_s": list(comp.window_s), "max_dynamic_crush_m": m.max_crush_m, "rows": rows,
           "params": {f.name: dict(f.result.params) for f in comp.fits}}
    (OUT / "permanent-crush-nhtsa.json").write_text(json.dumps(doc, indent=1, default=float))
    print(f"compare_models with sliders: {sec:.1f} s, n = {len(comp.data)}, window {comp.window_s}")
    print("| model | k | RMSE (m/s) | SSE (m^2/s^2) | AICc | BIC | mu | permanent crush (m) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        pc = r.get("permanent_crush_m")
        bic = r.get("bic")
        print(f"| {r['model']} | {r['k']} | {r['rmse_m_s']:.4f} | {r['sse_m2_s2']:.4g} | {r['aicc']:.1f} | "
              f"{'-' if bic is None else f'{bic:.1f}'} | {r['mu']:.3g} | {'-' if pc is None else f'{pc:.3f}'} |")
    # force-crush of the best slider fit with mu = 0 against the measured one
    best = min((f for f in comp.fits if "slider" in f.name and f.name.endswith("mu = 0")),
               key=lambda f: f.result.aicc)
    model = best.result.model
    r = simulate(model, dt=model.simulation.dt, t_end=10.0 * float(comp.data.t[-1]))
    s = p.after_contact()
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.subplots()
    keep = p.t[s] <= comp.window_s[1] + 0.5 * p.dt
    ax.plot(p.crush[s][keep], -pulse.mass * p.a[s][keep] / 1e3, color="black", lw=1.0, label="measured (CFC 180)")
    ax.plot(r.x * units.length, -r.a * units.g * pulse.mass / 1e3, color="tab:blue", lw=1.6,
            label=f"{best.name} (RMSE {best.rmse_si:.3f} m/s)")
    for e in r.events:
        if e.kind.value in ("yield", "yield-end") and e.rod == "r1":
            k = int(np.searchsorted(r.t, e.t))
            ax.plot(r.x[k] * units.length, -r.a[k] * units.g * pulse.mass / 1e3, "o",
                    color="tab:orange" if e.kind.value == "yield" else "tab:brown", label=f"{e.kind.value} (r1)")
    pc = r.permanent_crush[1] * units.length
    ax.axvline(pc, color="tab:red", ls="--", lw=1.0, label=f"predicted permanent crush {pc:.3f} m")
    ax.axvspan(float(meta["static_crush_m"]), 0.470, color="tab:green", alpha=0.15,
               label="measured static crush: mean 0.351 m .. max 0.470 m")
    ax.axhline(0, color="gray", lw=0.5)
    ax.set_xlabel("crush [m]")
    ax.set_ylabel("contact force -m a [kN]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("NHTSA 7504: force-crush with sliders and no friction (fit to the velocity)", fontsize=10)
    fig.savefig(OUT / "permanent-crush-nhtsa.png", dpi=130)
    return doc


def paper_global() -> None:
    """Global fits (all 14 points; tau_x, tau_f, eps of both rods, the engagement time, mu) of two standard
    Zener rods with and without perfectly plastic sliders at mu = 0 and mu <= 1: does friction still have to
    stand in for plasticity once the protocol is not staged? (Not part of `fraccrash reproduce`, which must
    stay within 30 s.)"""
    from fraccrash.data import paper_data
    from fraccrash.fit import fit
    from fraccrash.paper import EXPLORE_DT, two_rod_model

    base = two_rod_model(True)
    free0 = ["long.tau_x", "long.tau_f", "long.eps", "short.tau_x", "short.tau_f", "short.eps", "short.engage_time"]
    data = paper_data("all")
    print("| rods | mu | k | SSE | AICc | BIC | mu fitted | permanent crush (long) | set of the short rod |")
    print("|---|---|---|---|---|---|---|---|---|")
    for sliders in (False, True):
        for mu in ("mu free", "mu <= 1", "mu = 0"):
            m, free, bounds = base, list(free0), {}
            if sliders:
                m = m.with_values({"long.yield_force": 5.0, "short.yield_force": 50.0})
                free += ["long.yield_force", "short.yield_force"]
            if mu == "mu = 0":
                m = m.with_values({"friction.mu": 0.0})
            else:
                free.append("friction.mu")
                if mu == "mu <= 1":
                    m = m.with_values({"friction.mu": 1.0})
                    bounds["friction.mu"] = (0.0, 1.0)
            t0 = time.perf_counter()
            r = fit(m, data, free, starts=16, seed=0, explore_dt=EXPLORE_DT, bounds=bounds)
            sets = simulate(r.model).plastic if sliders else None
            cells = "- | -" if sets is None else f"{sets['long'][-1]:.4g} | {sets['short'][-1]:.4g}"
            print(f"| standard Zener{' + sliders' if sliders else ''} | {mu} | {len(free)} | {r.sse:.4g} | "
                  f"{r.aicc:.2f} | {r.bic:.2f} | {r.model.friction.mu:.3g} | {cells} | "
                  f"({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    figure_law()
    nhtsa()
    paper_global()
