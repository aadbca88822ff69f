"""Fixed steps against error-controlled steps on the paper's two-rod fractional model, at a given error in x.

For each target error (1e-6 and 1e-9 in x, max over the run's nodes): the largest fixed dt of the sequence
1e-3 * 2^(-k/4) that reaches it, and the largest tolerance rtol = atol = 10^(-k/4) (dt = 1e-3 the first and
largest step) that reaches it; both timed side by side in this run (medians), each time printed beside the
error it achieved, the step counts and the rejected steps. The reference is ``pt2`` at fixed dt = 1e-5 and
5e-6, Richardson-extrapolated (its own error is printed).

    python benchmarks/bench_adaptive.py [--repeat 50]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc
from bench_simulate import median_time  # this directory is on sys.path when the script runs

MODEL = Path(__file__).resolve().parents[1] / "examples" / "paper-two-rod-fractional.toml"
TARGETS = (1e-6, 1e-9)
MAX_STEP = 1e-3


def _x_at(r, tq):
    t, i = np.unique(r.t, return_index=True)   # an event node repeats a time
    return CubicHermiteSpline(t, r.x[i], r.v[i])(tq)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    model = fc.load_model(MODEL)
    coarse, fine = fc.simulate(model, dt=1e-5), fc.simulate(model, dt=5e-6)

    def error(r):
        tq = r.t[r.t <= min(coarse.t[-1], fine.t[-1])]
        ref = (4.0 * _x_at(fine, tq) - _x_at(coarse, tq)) / 3.0
        return float(np.max(np.abs(r.x[: tq.size] - ref)))

    ref_err = error(fine)
    print(f"paper two-rod fractional model (t_end = {model.simulation.t_end}); medians of {args.repeat} runs; "
          f"reference error ~{ref_err:.1e}")
    for target in TARGETS:
        fixed = next((dt, r) for dt in (MAX_STEP * 2 ** (-k / 4) for k in range(80))
                     if error(r := fc.simulate(model, dt=dt)) <= target)
        tol, ra = next((tol, r) for tol in (10 ** (-k / 4) for k in range(8, 60))
                       if error(r := fc.simulate(model, dt=MAX_STEP, rtol=tol, atol=tol)) <= target)
        dt = fixed[0]
        tf = median_time(lambda dt=dt: fc.simulate(model, dt=dt), args.repeat)
        ta = median_time(lambda tol=tol: fc.simulate(model, dt=MAX_STEP, rtol=tol, atol=tol), args.repeat)
        print(f"error <= {target:.0e} in x:")
        print(f"  fixed    dt = {dt:.3e}          {tf * 1e3:8.3f} ms  error {error(fixed[1]):.2e}  "
              f"steps {fixed[1].stepping.accepted}")
        print(f"  adaptive rtol = atol = {tol:.2e}  {ta * 1e3:8.3f} ms  error {error(ra):.2e}  "
              f"steps {ra.stepping.accepted} (+{ra.stepping.rejected} rejected)  speed-up {tf / ta:.2f}x")


if __name__ == "__main__":
    main()
