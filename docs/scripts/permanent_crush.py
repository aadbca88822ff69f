"""Figures and numbers of docs/permanent-crush.md (issue 11: rods that yield).

Run from the repository root:  python docs/scripts/permanent_crush.py
Writes docs/figures/permanent-crush-*.png, the fits' numbers to docs/figures/permanent-crush-*.json, and
prints the tables the page quotes: the NHTSA 7504 comparison with sliders (standard and fractional Zener
rods), with the predicted permanent crush beside the measured static crush of test.meta, and the global fits
of the paper's data with and without sliders (standard and fractional Zener rods). The staged fits of the
paper's data are computed by ``fraccrash reproduce`` (its report's model comparison), not here; and the
errors of the known limit (a stiff rod yielding inside its contact layer, ``stiff_layer_limit``).
About 3 minutes on one core.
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


def gl_verification() -> None:
    """Scheme gl with sliders: max errors against the alpha = 1 hybrid reference (tests/references/hybrid_slider.py)
    and, for fractional rods, against pt2 at dt = 1e-4 on random admissible models (as in
    tests/schemes/test_gl_slider.py, 60 seeds)."""
    import math
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
    from references.hybrid_slider import SliderRod, solve
    from schemes.test_gl_slider import STEPS, _random_fractional_model
    from slider_cases import CASES

    def slope(dts, errs):
        return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])

    print("| case | error | " + " | ".join(f"{dt:g}" for dt in STEPS) + " | fitted slope |")
    print("|---|---|" + "---|" * len(STEPS) + "---|")
    for case in ("one-rod", "two-rods-friction"):
        rods, friction = CASES[case]
        model = Model(rods=rods, friction=friction, simulation=Simulation(3.0, 1e-3))
        errs = {"x": [], "yield / yield-end times": [], "final plastic sets": []}
        for dt in STEPS:
            r = simulate(model, scheme="gl", dt=dt)
            ref = solve([SliderRod(q.tau_x, q.tau_f, q.eps, q.gap, q.engage_time, q.yield_force,
                                   0.0 if q.hardening is None else q.hardening) for q in rods],
                        friction.mu, friction.active, 3.0, t_eval=np.array(r.t))
            errs["x"].append(np.max(np.abs(r.x - ref.x)))
            mine = [e.t for e in r.events if e.kind.value in ("yield", "yield-end")]
            theirs = [t for t, k, _ in ref.events if k in ("yield", "yield-end")]
            errs["yield / yield-end times"].append(max(abs(a - b) for a, b in zip(mine, theirs)))
            errs["final plastic sets"].append(max(abs(r.plastic[q.name][-1] - ref.p[i][-1])
                                                  for i, q in enumerate(rods)))
        for what, e in errs.items():
            print(f"| {case} | {what} | " + " | ".join(f"{v:.3g}" for v in e) + f" | {slope(STEPS, e):.2f} |")
    dts = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
    slopes, last, psets, same = [], [], [], 0
    for seed in range(60):
        model = _random_fractional_model(np.random.default_rng(seed))
        ref = simulate(model, dt=1e-4)
        grid = np.linspace(0.0, ref.t[-1], 500)
        errs, pe, kinds = [], [], True
        for dt in dts:
            r = simulate(model, scheme="gl", dt=dt)
            k = grid <= r.t[-1]
            errs.append(np.max(np.abs(np.interp(grid[k], r.t, r.x) - np.interp(grid[k], ref.t, ref.x))))
            pe.append(max(abs(p[-1] - ref.plastic[n][-1]) for n, p in r.plastic.items()) / dt)
            kinds = kinds and [(e.kind, e.rod) for e in r.events] == [(e.kind, e.rod) for e in ref.events]
        slopes.append(slope(dts, errs))
        last.append(errs[-1] / dts[-1])
        psets.append(max(pe))
        same += kinds and math.isfinite(slopes[-1])
    print(f"gl against pt2 on 60 random fractional models with sliders: fitted slopes {min(slopes):.2f}-"
          f"{max(slopes):.2f} (median {np.median(slopes):.2f}); error at dt = 1.25e-4 <= {max(last):.2f} dt; final "
          f"plastic sets within {max(psets):.2f} dt; the same events in {same} of 60")


def nhtsa() -> dict:
    pulse = nhtsa_7504()
    p = process(pulse)
    m = metrics_of(p)
    units = fit_units(p, None, pulse.mass)
    t0 = time.perf_counter()
    comp = compare_models(p, m, units, sliders=True, fractional_sliders=True, starts=4)
    sec = time.perf_counter() - t0
    meta = example_meta("nhtsa-7504")
    rows = comp.table()
    doc = {"seconds": sec, "static_crush_mean_m": float(meta["static_crush_m"]), "n": len(comp.data),
           "window_s": list(comp.window_s), "max_dynamic_crush_m": m.max_crush_m, "rows": rows,
           "params": {f.name: dict(f.result.params) for f in comp.fits}}
    print(f"compare_models with sliders: {sec:.1f} s, n = {len(comp.data)}, window {comp.window_s}")
    print("| model | k | RMSE (m/s) | SSE (m^2/s^2) | AICc | BIC | mu | alpha | permanent crush (m) | "
          "second rod's set (m) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for f, r in zip(comp.fits, rows):
        pc = r.get("permanent_crush_m")
        bic = r.get("bic")
        second = "-"
        if pc is not None and f.rods == 2:
            res = simulate(f.result.model, dt=f.result.model.simulation.dt, t_end=10.0 * float(comp.data.t[-1]))
            second = f"{res.plastic['r2'][-1] * units.length:.3f}"
            r["second_rod_set_m"] = float(res.plastic["r2"][-1] * units.length)
        alpha = ", ".join(f"{a:.3g}" for a in r["alpha"]) if r["law"] == "fractional-zener" else "1"
        print(f"| {r['model']} | {r['k']} | {r['rmse_m_s']:.4f} | {r['sse_m2_s2']:.4g} | {r['aicc']:.1f} | "
              f"{'-' if bic is None else f'{bic:.1f}'} | {r['mu']:.3g} | {alpha} | "
              f"{'-' if pc is None else f'{pc:.3f}'} | {second} |")
    (OUT / "permanent-crush-nhtsa.json").write_text(json.dumps(doc, indent=1, default=float))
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


def paper_global() -> list[dict]:
    """Global fits (all 14 points; tau_x, tau_f, eps of both rods, the engagement time, mu; alpha of both rods
    for fractional Zener rods) of two standard and two fractional Zener rods with and without perfectly plastic
    sliders at mu free, mu <= 1 and mu = 0: does friction still have to stand in for plasticity once the
    protocol is not staged? A fractional fit also starts from the standard Zener fit with the same sliders and
    friction (which it nests, alpha = 1). (Not part of `fraccrash reproduce`, which must stay within 30 s.)"""
    from fraccrash.data import paper_data
    from fraccrash.fit import fit
    from fraccrash.paper import EXPLORE_DT, two_rod_model

    free0 = ["long.tau_x", "long.tau_f", "long.eps", "short.tau_x", "short.tau_f", "short.eps", "short.engage_time"]
    data = paper_data("all")
    print("| rods | mu | k | SSE | AICc | BIC | mu fitted | alpha (long, short) | set of the long (front) rod | "
          "set of the short rod |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows, done = [], {}
    for law, base, alphas in (("standard Zener", two_rod_model(True), []),
                              ("fractional Zener", two_rod_model(False), ["long.alpha", "short.alpha"])):
        for sliders, mu in ((s, mu) for s in (False, True) for mu in ("mu free", "mu <= 1", "mu = 0")):
            m, free, bounds = base, free0 + alphas, {}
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
            nested = done.get(("standard Zener", sliders, mu)) if alphas else None
            t0 = time.perf_counter()
            r = fit(m, data, free, starts=16, seed=0, explore_dt=EXPLORE_DT, bounds=bounds,
                    extra_starts=[] if nested is None else [{k: nested.model.value(k) for k in free}])
            sec = time.perf_counter() - t0
            done[(law, sliders, mu)] = r
            sets = simulate(r.model).plastic if sliders else None
            cells = "- | -" if sets is None else f"{sets['long'][-1]:.4g} | {sets['short'][-1]:.4g}"
            alpha = f"{r.model.rod('long').alpha:.3g}, {r.model.rod('short').alpha:.3g}" if alphas else "1, 1"
            print(f"| {law}{' + sliders' if sliders else ''} | {mu} | {len(free)} | {r.sse:.4g} | "
                  f"{r.aicc:.2f} | {r.bic:.2f} | {r.model.friction.mu:.3g} | {alpha} | {cells} | ({sec:.1f} s)",
                  flush=True)
            rows.append({"rods": law, "sliders": sliders, "mu": mu, "k": len(free), "sse": r.sse, "aicc": r.aicc,
                         "bic": r.bic, "mu_fitted": r.model.friction.mu, "params": dict(r.params), "seconds": sec,
                         "sets": None if sets is None else {k: float(v[-1]) for k, v in sets.items()}})
    (OUT / "permanent-crush-paper-global.json").write_text(json.dumps(rows, indent=1, default=float))
    return rows


def stiff_layer_limit() -> list[dict]:
    """pt2 with a stiff rod that yields inside its contact layer: the paper's fractional two-rod model with
    sliders (the model of benchmarks/bench_slider.py; the short rod's t_r = tau_f^(1/alpha) ~ 6.2e-5 yields
    ~5e-5 after its contact, inside its graded layer). Max error in x on the run's grid, in the short rod's
    yield and yield-end times and in its final plastic set, against the same scheme at dt = 1.25e-6; the same
    model without sliders beside it; fitted slopes over dt <= 5e-5 (dt < t_r, where the steps of a layer that
    can yield scale with dt)."""
    import dataclasses

    from fraccrash.model import Friction

    plain = Model(rods=(Rod("long", 0.328, 36.696, 0.103, 1.0, gap=0.0),
                        Rod("short", 0.95, 98.373, 1e-4, 1.0, engage_time=0.046)),
                  friction=Friction(0.5, "after-approach"), simulation=Simulation(0.151, 1e-4))
    long, short = plain.rods
    sliders = dataclasses.replace(plain, rods=(dataclasses.replace(long, yield_force=2.5, hardening=20.0),
                                               dataclasses.replace(short, yield_force=30.0, hardening=0.0)))

    def err(r, ref):
        return float(np.max(np.abs(r.x - np.interp(r.t, ref.t, ref.x))))

    ref, ref0 = simulate(sliders, dt=1.25e-6), simulate(plain, dt=1.25e-6)
    t_y, t_ye = ref.event_time("yield", "short"), ref.event_time("yield-end", "short")
    print(f"short rod: t_r = {short.tau_f ** (1 / short.alpha):.3g}, yields {t_y - 0.046:.3g} after its contact")
    print("| dt | error in x | yield time (short) | yield-end time (short) | plastic set (short) "
          "| error in x, no sliders |")
    print("|---|---|---|---|---|---|")
    rows = []
    for dt in (2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5):
        r = simulate(sliders, dt=dt)
        row = {"dt": dt, "x": err(r, ref), "t_yield": abs(r.event_time("yield", "short") - t_y),
               "t_yield_end": abs(r.event_time("yield-end", "short") - t_ye),
               "p": abs(float(r.plastic["short"][-1]) - float(ref.plastic["short"][-1])),
               "x_plain": err(simulate(plain, dt=dt), ref0)}
        rows.append(row)
        print(f"| {dt:g} | " + " | ".join(f"{v:.3g}" for k, v in row.items() if k != "dt") + " |")
    fine = [row for row in rows if row["dt"] <= 5e-5]
    slopes = {k: float(np.polyfit(np.log([row["dt"] for row in fine]), np.log([row[k] for row in fine]), 1)[0])
              for k in ("x", "t_yield", "t_yield_end", "p", "x_plain")}
    print("slopes over dt <= 5e-5: " + ", ".join(f"{k} {v:.2f}" for k, v in slopes.items()))
    return rows


if __name__ == "__main__":
    stiff_layer_limit()
    figure_law()
    gl_verification()
    nhtsa()
    paper_global()
