"""The tolerance-vs-error table of docs/numerics.md ("Error-controlled stepping"), printed as Markdown.

Run from the repository root: ``python docs/scripts/adaptive_tolerance.py`` (about 6 s on this machine);
it also draws docs/figures/adaptive-tolerance.png (achieved error against the tolerance).
For the paper's example models and the randomized models of tests/schemes/test_randomized.py (seeds
below, t_end = 1), the max error in x over the nodes of a run with rtol = atol = tol (dt = 1e-3 the first
and largest step), divided by tol, with the run's step count. The reference is pt2 at fixed dt = 2e-5 and
1e-5, Richardson-extrapolated; its own error (the dt = 1e-5 run's distance from it) is printed beside.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "schemes"))
from test_randomized import random_model  # noqa: E402

TOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
SEEDS = (1, 2, 3, 5, 6, 7, 9, 10, 11, 249, 394)


def _x_at(r, tq):
    t, i = np.unique(r.t, return_index=True)   # an event node repeats a time
    return CubicHermiteSpline(t, r.x[i], r.v[i])(tq)


def main() -> None:
    cases = [(p.stem, fc.load_model(p), None) for p in sorted((ROOT / "examples").glob("*.toml"))
             if not p.stem.endswith("-si")]
    cases += [(f"randomized, seed {s}", random_model(s), 1.0) for s in SEEDS]
    curves = {}
    print("| model | reference error | " + " | ".join(f"rtol = {t:.0e}" for t in TOLS) + " |")
    print("|---|---|" + "---|" * len(TOLS))
    for name, model, t_end in cases:
        coarse = fc.simulate(model, dt=2e-5, t_end=t_end)
        fine = fc.simulate(model, dt=1e-5, t_end=t_end)
        cells = []
        curves[name] = []
        for tol in TOLS:
            r = fc.simulate(model, dt=1e-3, t_end=t_end, rtol=tol, atol=tol)
            tq = r.t[r.t <= min(coarse.t[-1], fine.t[-1])]
            ref = (4.0 * _x_at(fine, tq) - _x_at(coarse, tq)) / 3.0
            err = float(np.max(np.abs(r.x[: tq.size] - ref)))
            curves[name].append(err)
            cells.append(f"{err / tol:.3f} ({r.stepping.accepted})")
        tq = fine.t[fine.t <= coarse.t[-1]]
        ref_err = np.max(np.abs(fine.x[: tq.size] - (4.0 * fine.x[: tq.size] - _x_at(coarse, tq)) / 3.0))
        print(f"| {name} | {ref_err:.0e} | " + " | ".join(cells) + " |", flush=True)
    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax = fig.add_subplot()
    tols = np.array(TOLS)
    # the paper's models in the first colours, the randomized ones each in a colour of its own (tab20 after them)
    colours = [matplotlib.colormaps["tab10"](k) for k in range(3)]
    colours += [matplotlib.colormaps["tab20"](k) for k in range(6, 20)] + [matplotlib.colormaps["tab20b"](k)
                                                                          for k in range(0, 20, 4)]
    for k, (name, errs) in enumerate(curves.items()):
        style = "-o" if not name.startswith("randomized") else "--."
        ax.loglog(tols, errs, style, lw=1.2 if style == "-o" else 0.8, ms=4, label=name, color=colours[k])
    ax.loglog(tols, tols, "k-", lw=2, label="error = tolerance")
    ax.loglog(tols, 5 * tols, "k:", lw=1.5, label="5 x tolerance")
    ax.set_xlabel("rtol = atol")
    ax.set_ylabel("max |x - x_ref| over the run's nodes")
    ax.set_title("pt2, error-controlled steps (dt = 1e-3 the largest step)")
    ax.legend(fontsize=6.5, ncol=2)
    ax.grid(True, which="major", alpha=0.3)
    fig.savefig(ROOT / "docs" / "figures" / "adaptive-tolerance.png", dpi=130)


if __name__ == "__main__":
    main()
