"""Cost of the plastic slider (issue 11): the paper's fractional two-rod model with and without sliders.

Run:  python benchmarks/bench_slider.py [--quick]

The same two rods (alpha = 0.328 / 0.95, examples/paper-two-rod-fractional.toml, friction mu = 0.5 after the
approach) once as they are and once with a slider on each rod (long: f_y = 2.5, H = 20; short: f_y = 30, H = 0;
both rods yield). Scheme pt2, t in [0, 0.151]. For each dt: median wall time (ms) of repeated runs after a
warm-up (numba compilation excluded), the ratio with / without measured side by side in the same process, and
the error each run achieved (max |x - x_ref| on the run's grid, x_ref the same model at dt = 2.5e-6, linear
interpolation of the reference, which is O(1e-12) there).

The short rod is stiff (t_r = tau_f^(1/alpha) ~ 6e-5) and yields inside its contact layer: for dt >= t_r pt2's
graded steps there start at 0.1 t_r and the error with sliders stays near 1e-7; for dt < t_r they scale with dt
(first 0.1 dt, ratio 1 + 0.3 dt / t_r) and it falls at order ~2 (docs/permanent-crush.md, "Stiff layers").

A second table does the same for scheme gl (first order, full history: O(n^2) per run), its errors against
the same pt2 references, and the cost of gl against pt2 on the model with sliders at the same dt.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from fraccrash.model import Friction, Model, Rod, Simulation
from fraccrash.simulate import simulate

from bench_simulate import median_time  # this directory is on sys.path when the script runs

T_END = 0.151


def models() -> tuple[Model, Model]:
    plain = Model(rods=(Rod("long", 0.328, 36.696, 0.103, 1.0, gap=0.0),
                        Rod("short", 0.95, 98.373, 1e-4, 1.0, engage_time=0.046)),
                  friction=Friction(0.5, "after-approach"), simulation=Simulation(T_END, 1e-4))
    long, short = plain.rods
    sliders = dataclasses.replace(plain, rods=(dataclasses.replace(long, yield_force=2.5, hardening=20.0),
                                               dataclasses.replace(short, yield_force=30.0, hardening=0.0)))
    return plain, sliders


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="two step sizes, fewer repeats")
    args = ap.parse_args()
    plain, sliders = models()
    refs = {m.name + str(i): simulate(m, dt=2.5e-6) for i, m in enumerate((plain, sliders))}
    kinds = [e.kind.value for e in refs["model1"].events]
    print(f"events with sliders: {', '.join(kinds)}")
    print(f"permanent crush (long rod's plastic set) with sliders: {refs['model1'].permanent_crush[1]:.6g}")
    dts = [1e-4, 2.5e-5] if args.quick else [4e-4, 1e-4, 2.5e-5, 1e-5]
    print(f"{'dt':>8} {'median no slider (ms)':>22} {'error':>9} {'median sliders (ms)':>20} {'error':>9} {'ratio':>6}")
    for dt in dts:
        rep = 5 if args.quick else (15 if dt >= 1e-4 else 7)
        out = []
        for i, m in enumerate((plain, sliders)):
            r = simulate(m, dt=dt)
            ref = refs[m.name + str(i)]
            err = float(np.max(np.abs(r.x - np.interp(r.t, ref.t, ref.x))))
            out.append((median_time(lambda m=m, dt=dt: simulate(m, dt=dt), rep), err))
        (t0, e0), (t1, e1) = out
        print(f"{dt:8.1e} {1e3 * t0:22.3f} {e0:9.2e} {1e3 * t1:20.3f} {e1:9.2e} {t1 / t0:6.2f}")
    print("scheme gl:")
    print(f"{'dt':>8} {'median no slider (ms)':>22} {'error':>9} {'median sliders (ms)':>20} {'error':>9} {'ratio':>6} "
          f"{'gl/pt2':>7}")
    for dt in dts:
        rep = 5 if args.quick else (15 if dt >= 1e-4 else 5)
        out = []
        for i, m in enumerate((plain, sliders)):
            r = simulate(m, dt=dt, scheme="gl")
            ref = refs[m.name + str(i)]
            err = float(np.max(np.abs(r.x - np.interp(r.t, ref.t, ref.x))))
            out.append((median_time(lambda m=m, dt=dt: simulate(m, dt=dt, scheme="gl"), rep), err))
        (t0, e0), (t1, e1) = out
        tp = median_time(lambda dt=dt: simulate(sliders, dt=dt), rep)
        print(f"{dt:8.1e} {1e3 * t0:22.3f} {e0:9.2e} {1e3 * t1:20.3f} {e1:9.2e} {t1 / t0:6.2f} {t1 / tp:7.2f}")


if __name__ == "__main__":
    main()
