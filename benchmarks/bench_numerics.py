"""Numerics benchmark: fraccrash's schemes (paper, gl, pt2) and pycaputo 0.10, side by side.

Run:  python benchmarks/bench_numerics.py [--quick]     (pycaputo: pip install --group bench)

1. One rod, the paper's phase-1 parameters (alpha = 0.328, tau_x = 36.696, tau_f = 0.103, eps = 1):
   time to reach |x(0.046) - x_ref| <= 1e-6 and 1e-9, x_ref from the mpmath Laplace inversion
   (tests/references/laplace.py). pycaputo solves the multi-order system of issue 4,
   z = tau_f f - eps tau_x x:  D^alpha z = eps (1 - tau_x/tau_f) x - z/tau_f,  x' = v,
   v' = -(z + eps tau_x x)/tau_f, with its implicit ``Trapezoidal`` method (fixed step, exact Jacobian).
2. The paper's two-rod fractional model (examples/paper-two-rod-fractional.toml): time per simulation
   at accuracy 1e-7 (max error in x at the 15 experimental times of Tables 1-2, against pt2 with
   direct memory at dt = 2.5e-6 -- its own self-convergence puts that reference at ~1e-12).
3. Time against the number of steps N for the two-rod model, up to 1e6 steps.

All times are medians of repeated runs, after a warm-up run (numba compilation excluded).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fraccrash  # noqa: E402 (after the sys.path line)
from fraccrash.model import Model, Rod, Simulation  # noqa: E402 (after the sys.path line)
from fraccrash.schemes.gl import run_gl_family  # noqa: E402 (after the sys.path line)
from fraccrash.schemes.pt2 import integrate_pt2  # noqa: E402 (after the sys.path line)

from bench_simulate import median_time  # noqa: E402 (this directory is on sys.path when the script runs)

ALPHA, TAU_X, TAU_F, EPS = 0.328, 36.696, 0.103, 1.0
T_OBS = 0.046
T_EXP = np.array([0.0, 0.015, 0.030, 0.040, 0.046, 0.052, 0.058, 0.065, 0.070, 0.077, 0.091, 0.111, 0.131, 0.151])


def repeats_for(seconds: float) -> int:
    return max(1, min(15, int(0.5 / max(seconds, 1e-6))))


# -- one rod --------------------------------------------------------------------------------------------

def one_rod_model() -> Model:
    return Model(rods=(Rod("rod", ALPHA, TAU_X, TAU_F, EPS, gap=0.0),), simulation=Simulation(t_end=T_OBS, dt=1e-3))


def ours_x_at_obs(scheme: str, n: int) -> float:
    m = one_rod_model()
    dt = T_OBS / n
    if scheme == "pt2":
        raw = integrate_pt2(m, dt, T_OBS)
    else:
        raw = run_gl_family(m, dt, T_OBS, paper=(scheme == "paper"))
    i = int(np.argmin(np.abs(raw.t - T_OBS)))
    assert abs(raw.t[i] - T_OBS) < 1e-12
    return float(raw.x[i])


def pycaputo_x_at_obs(n: int) -> float:
    from pycaputo.controller import make_fixed_controller
    from pycaputo.derivatives import CaputoDerivative
    from pycaputo.fode import caputo
    from pycaputo.stepping import evolve

    jac = np.array([[-1 / TAU_F, EPS * (1 - TAU_X / TAU_F), 0.0], [0.0, 0.0, 1.0],
                    [-1 / TAU_F, -EPS * TAU_X / TAU_F, 0.0]])

    def source(t, y):
        return jac @ y

    dt = T_OBS / n
    m = caputo.Trapezoidal(ds=(CaputoDerivative(ALPHA), CaputoDerivative(1.0), CaputoDerivative(1.0)),
                           control=make_fixed_controller(dt, tstart=0.0, nsteps=n + 1), source=source,
                           y0=(np.array([0.0, 0.0, 1.0]),), source_jac=lambda t, y: jac)
    best = None
    for ev in evolve(m, dtinit=dt):  # dtinit: otherwise the first step is pycaputo's own estimate
        if best is None or abs(ev.t - T_OBS) < abs(best.t - T_OBS):
            best = ev
        if ev.t > T_OBS + 0.5 * dt:
            break
    assert abs(best.t - T_OBS) < 1e-9 * T_OBS
    return float(best.y[1])


def time_to_accuracy(name, x_of_n, ref, targets, n_list, max_seconds):
    """Smallest N on the list reaching each target; its median time. Returns rows."""
    rows = []
    results = {}
    for n in n_list:
        t0 = time.perf_counter()
        err = abs(x_of_n(n) - ref)
        dt_run = time.perf_counter() - t0
        results[n] = err
        if err <= min(targets) or dt_run > max_seconds:
            break
    for tgt in targets:
        ok = [n for n in sorted(results) if results[n] <= tgt]
        if ok:
            n = ok[0]
            once = time.perf_counter()
            x_of_n(n)
            once = time.perf_counter() - once
            tm = median_time(lambda n=n: x_of_n(n), repeats_for(once))
            rows.append((name, tgt, n, results[n], tm))
        else:
            n = max(results)
            rows.append((name, tgt, None, results[n], n))
    return rows


def one_rod_section(quick: bool) -> None:
    from references.laplace import one_rod_laplace

    ref = float(one_rod_laplace(T_OBS, ALPHA, EPS, TAU_X, TAU_F))
    print(f"== one rod, phase-1 parameters: x({T_OBS}) = {ref:.15f} (Laplace inversion)")
    targets = (1e-6, 1e-9)
    geo = lambda lo, hi: sorted({int(round(v)) for v in np.geomspace(lo, hi, 14)})
    rows = []
    rows += time_to_accuracy("pt2", lambda n: ours_x_at_obs("pt2", n), ref, targets, geo(10, 20000), 5.0)
    rows += time_to_accuracy("gl", lambda n: ours_x_at_obs("gl", n), ref, targets,
                             geo(10, 20000 if quick else 100000), 5.0)
    rows += time_to_accuracy("paper", lambda n: ours_x_at_obs("paper", n), ref, targets,
                             geo(10, 20000 if quick else 100000), 5.0)
    try:
        rows += time_to_accuracy("pycaputo Trapezoidal", pycaputo_x_at_obs, ref, targets,
                                 geo(10, 1500 if quick else 5000), 20.0)
    except ImportError:
        print("   (pycaputo not installed: pip install --group bench)")
    print(f"   {'method':22s} {'target':>8s} {'steps N':>9s} {'error':>10s} {'median time':>12s}")
    best = {}
    for name, tgt, n, err, tm in rows:
        if n is None:
            print(f"   {name:22s} {tgt:8.0e} {'not met':>9s} {err:10.2e}  (error at N = {tm})")
        else:
            best[(name, tgt)] = tm
            print(f"   {name:22s} {tgt:8.0e} {n:9d} {err:10.2e} {tm * 1e3:10.3f} ms")
    for tgt in targets:
        a, b = best.get(("pt2", tgt)), best.get(("pycaputo Trapezoidal", tgt))
        if a and b:
            print(f"   speed-up pt2 vs pycaputo Trapezoidal at {tgt:.0e}: {b / a:,.0f}x (target >= 30x)")


# -- two rods -----------------------------------------------------------------------------------------

def two_rod_x(raw) -> np.ndarray:
    from scipy.interpolate import CubicHermiteSpline

    return CubicHermiteSpline(raw.t, raw.x, raw.v)(T_EXP)


def two_rod_section(quick: bool) -> None:
    m = fraccrash.load_model(ROOT / "examples" / "paper-two-rod-fractional.toml")
    ref = two_rod_x(integrate_pt2(m, 5e-6 if quick else 2.5e-6, 0.151, memory="soe", soe_tol=1e-14))
    print("== paper's two-rod fractional model, accuracy 1e-7 (max error at the 15 experimental times)")
    print(f"   {'method':10s} {'dt':>9s} {'error':>10s} {'median time':>12s}")
    hit = None
    for dt in [1e-3, 6e-4, 5e-4, 4e-4, 3e-4, 2.5e-4, 2e-4, 1.5e-4, 1e-4]:
        raw = integrate_pt2(m, dt, 0.151)
        err = float(np.max(np.abs(two_rod_x(raw) - ref)))
        if err <= 1e-7:
            tm = median_time(lambda dt=dt: integrate_pt2(m, dt, 0.151), 30)
            print(f"   {'pt2':10s} {dt:9.1e} {err:10.2e} {tm * 1e3:10.3f} ms   (target <= 1 ms)")
            hit = dt
            break
    if hit is None:
        print("   pt2 did not reach 1e-7 for dt >= 1e-4")
    for name in ("gl", "paper"):
        for dt in [1e-4, 1e-5]:
            # gl/paper nodes are multiples of dt, which contain the experimental times
            raw = run_gl_family(m, dt, 0.151, paper=(name == "paper"))
            idx = [int(np.argmin(np.abs(raw.t - t))) for t in T_EXP]
            err = float(np.max(np.abs(raw.x[idx] - ref)))
            tm = median_time(lambda dt=dt, name=name: run_gl_family(m, dt, 0.151, paper=(name == "paper")), 3)
            print(f"   {name:10s} {dt:9.1e} {err:10.2e} {tm * 1e3:10.3f} ms   (first order: 1e-7 not reachable here)")


def scaling_section(quick: bool) -> None:
    m = fraccrash.load_model(ROOT / "examples" / "paper-two-rod-fractional.toml")
    print("== time against the number of steps N (two-rod model, t_end = 0.151)")
    print(f"   {'N':>9s} {'pt2 (soe)':>12s} {'pt2 (direct)':>13s} {'gl':>12s}")
    times = {}
    for n in [10**3, 10**4, 10**5, 10**6]:
        dt = 0.151 / n
        once = time.perf_counter()
        integrate_pt2(m, dt, 0.151)
        once = time.perf_counter() - once
        tp = median_time(lambda dt=dt: integrate_pt2(m, dt, 0.151), repeats_for(once) if n < 10**6 else 3)
        times[n] = tp
        td = (median_time(lambda dt=dt: integrate_pt2(m, dt, 0.151, memory="direct"), 3)
              if n <= 10**4 else math.nan)
        gl_limit = 10**4 if quick else 10**5
        tg = (median_time(lambda dt=dt: run_gl_family(m, dt, 0.151, paper=False), 3)
              if n <= gl_limit else math.nan)
        print(f"   {n:9d} {tp * 1e3:10.2f} ms {td * 1e3:11.2f} ms {tg * 1e3:10.2f} ms")
    print(f"   pt2: 1e6 steps {times[10**6]:.3f} s (target <= 1 s); 1e5 -> 1e6 costs "
          f"{times[10**6] / times[10**5]:.1f}x (target <= 15x)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sweeps")
    args = ap.parse_args()
    t0 = time.perf_counter()
    one_rod_section(args.quick)
    two_rod_section(args.quick)
    scaling_section(args.quick)
    print(f"(total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
