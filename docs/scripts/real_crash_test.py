"""Figures and tables of docs/real-crash-test.md and docs/pulses.md: NHTSA test 7504, end to end.

Run from the repository root:  python docs/scripts/real_crash_test.py
Writes docs/figures/nhtsa7504-*.png and prints the tables the pages quote (metrics at every CFC class,
the model comparison). The same numbers come out of ``fraccrash pulse`` and ``fraccrash compare-models``.
"""

from __future__ import annotations

import time
from pathlib import Path

from matplotlib.figure import Figure

from fraccrash.data import nhtsa_7504
from fraccrash.pulse import G0, metrics_of, process
from fraccrash.pulse.comparison import compare_models
from fraccrash.plotting.pulse import comparison_figure, force_crush_comparison_figure, pulse_figure
from fraccrash.pulse.fitdata import fit_units

FIG = Path(__file__).resolve().parents[1] / "figures"


def save(fig, name: str) -> None:
    fig.savefig(FIG / name, dpi=110)
    print(f"wrote docs/figures/{name}")


def separation_figure(pulse) -> Figure:
    """Acceleration and velocity around the end of contact at every class, with t_s and v_r marked."""
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax, axv = fig.subplots(2, 1, sharex=True)
    for cfc, color in ((None, "0.6"), (600, "tab:orange"), (180, "tab:red"), (60, "tab:blue")):
        p = process(pulse, cfc=cfc)
        m = metrics_of(p)
        keep = (p.t >= 0.05) & (p.t <= 0.11)
        label = "unfiltered" if cfc is None else f"CFC {cfc}"
        ax.plot(p.t[keep] * 1e3, p.a[keep] / G0, color=color, lw=0.8 if cfc is None else 1.3, label=label)
        axv.plot(p.t[keep] * 1e3, p.v[keep], color=color, lw=1.2,
                 label=f"{label}: v_r = {m.rebound_velocity_m_s:.3f} m/s at {m.separation_time_s * 1e3:.1f} ms")
        axv.plot(m.separation_time_s * 1e3, -m.rebound_velocity_m_s, "o", color=color, ms=5)
    ax.axhline(0, color="black", lw=0.6)
    ax.axvline(m.separation_detect_time_s * 1e3, color="black", ls=":", lw=1, label="CFC 60 back at 0 (t_60)")
    ax.set_ylabel("acceleration [g]")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    axv.set_ylabel("velocity [m/s]")
    axv.set_xlabel("time since first contact [ms]")
    axv.legend(fontsize=8, loc="upper right")
    axv.grid(alpha=0.3)
    fig.suptitle("NHTSA 7504: the end of contact rings by hundreds of m/s^2; the velocity minimum does not",
                 fontsize=10)
    return fig


def main() -> None:
    pulse = nhtsa_7504()
    print("| CFC | v_r [m/s] | e | delta-v [m/s] | C_max [m] | t_m [ms] | t_s [ms] | OLC [g] | E [kJ] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for cfc in (None, 1000, 600, 180, 60):
        m = metrics_of(process(pulse, cfc=cfc))
        print(f"| {cfc or 'none'} | {m.rebound_velocity_m_s:.3f} | {m.restitution:.4f} | {m.delta_v_m_s:.2f} | "
              f"{m.max_crush_m:.4f} | {m.time_of_max_crush_s * 1e3:.1f} | {m.separation_time_s * 1e3:.1f} | "
              f"{m.olc_g:.2f} | {m.energy_absorbed_j / 1e3:.1f} |")
    p = process(pulse)                       # CFC 180, the default
    m = metrics_of(p)
    save(pulse_figure(p, m, title="NHTSA 7504, 10FORARIRE00ACXP, CFC 180"), "nhtsa7504-pulse.png")
    save(separation_figure(pulse), "nhtsa7504-separation.png")
    units = fit_units(p, None, pulse.mass)
    t0 = time.perf_counter()
    comp = compare_models(p, m, units)
    print(f"compare_models: {time.perf_counter() - t0:.1f} s")
    print("| model | k | RMSE [m/s] | AICc | ΔAICc | μ | α |")
    print("|---|---|---|---|---|---|---|")
    for row in comp.table():
        alphas = ", ".join(f"{a:.3f}" for a in row["alpha"])
        print(f"| {row['model']} | {row['k']} | {row['rmse_m_s']:.4f} | {row['aicc']:.1f} | {row['delta_aicc']:.1f} | "
              f"{row['mu']:.3g} | {alphas} |")
    for fitted in comp.fits:
        if fitted.law == "fractional-zener":
            se = fitted.result.stderr
            print(f"{fitted.name}: " + ", ".join(f"{k} = {fitted.result.params[k]:.3f} ± {se.get(k, float('nan')):.2g}"
                                                 for k in fitted.result.free if k.endswith(".alpha")))
    best = comp.best
    print(f"best: {best.name}")
    for name, value in best.result.as_dict()["si"]["params"].items():
        print(f"  {name} = {value:.5g}")
    for w in best.result.warnings:
        print(f"  warning: {w}")
    save(comparison_figure(comp), "nhtsa7504-fits.png")
    save(force_crush_comparison_figure(comp, p, m, pulse.mass), "nhtsa7504-force-crush.png")


if __name__ == "__main__":
    main()
