"""The compiled kernel's own time in each of issue 14's four configurations: the floor no Python could go below.

Every configuration is run as its benchmark runs it, with ``pt2``'s compiled kernel (``run_pt2``) timed on its
own. The kernel's time is what a call would cost with no Python around it at all (no checks, no result, no
set-up), so a target below it cannot be met by any change outside the kernel, only by a kernel that needs
fewer or cheaper steps for the same error. Printed beside each: the whole call's time, the error it achieved
where there is one, and the target.

1. ``simulate`` at error <= 1e-6 and <= 1e-9 in x (the paper's two-rod fractional model, the tolerances
   ``bench_adaptive.py`` finds for them; error against the same Richardson reference): medians.
2. The README's atlas (``bench_atlas.py``'s grid of 20,000 points, fixed dt = 1e-4, and rtol = 1e-6 with
   largest step 1e-3, the one whose scripts all equal the fixed-step ones): the kernel's time per point over
   the grid, in-process, and the throughput 2 workers would reach if a point cost only that.
3. ``fraccrash reproduce``'s fits (the whole plan, in-process, one after the other): the kernel's share of
   their time, and half of it, the wall time 2 workers would need if they only ran the kernel.

    python benchmarks/bench_kernel_floor.py [--repeat 200] [--points 20000] [--skip-reproduce]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicHermiteSpline

import fraccrash as fc
from fraccrash.atlas import make_spec, run_atlas
from fraccrash.schemes import _pt2_kernel as K
from fraccrash.schemes import pt2

MODEL = Path(__file__).resolve().parents[1] / "examples" / "paper-two-rod-fractional.toml"
# (target error in x, rtol = atol found by bench_adaptive.py for it, the target in ms)
SIMULATE = ((1e-6, 10 ** (-15 / 4), 0.1), (1e-9, 1e-7, 0.5))
ATLAS_TARGET = 500_000
REPRODUCE_TARGET_S = 5.0
WORKERS = 2


class _KernelClock:
    """Wraps the kernel the pt2 wrapper calls: its calls' wall times, in order."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self._kernel = K.run_pt2

    def __call__(self, *args):
        t0 = time.perf_counter()
        out = self._kernel(*args)
        self.times.append(time.perf_counter() - t0)
        return out

    def __enter__(self) -> _KernelClock:
        pt2.K.run_pt2 = self
        return self

    def __exit__(self, *exc) -> None:
        pt2.K.run_pt2 = self._kernel


def _x_at(r, tq):
    t, i = np.unique(r.t, return_index=True)
    return CubicHermiteSpline(t, r.x[i], r.v[i])(tq)


def _simulate(model, repeat: int) -> None:
    coarse, fine = fc.simulate(model, dt=1e-5), fc.simulate(model, dt=5e-6)

    def error(r):
        tq = r.t[r.t <= min(coarse.t[-1], fine.t[-1])]
        return float(np.max(np.abs(r.x[: tq.size] - (4.0 * _x_at(fine, tq) - _x_at(coarse, tq)) / 3.0)))

    print(f"1. simulate, {MODEL.name}, medians of {repeat} calls")
    for target, tol, target_ms in SIMULATE:
        def call(tol=tol):
            return fc.simulate(model, dt=1e-3, rtol=tol, atol=tol)
        r = call()
        whole, kernel = [], []
        with _KernelClock() as clock:
            for _ in range(repeat):
                t0 = time.perf_counter()
                call()
                whole.append(time.perf_counter() - t0)
            kernel = clock.times
        k_ms, w_ms = 1e3 * statistics.median(kernel), 1e3 * statistics.median(whole)
        print(f"   error <= {target:.0e} (rtol = atol = {tol:.3g}, error {error(r):.2e}, {r.stepping.accepted} steps): "
              f"kernel {k_ms:.3f} ms, whole call {w_ms:.3f} ms, target {target_ms:g} ms: the kernel alone is "
              f"{k_ms / target_ms:.2f}x the target")


def _atlas(model, points: int) -> None:
    n = max(1, round(math.sqrt(points)))
    vary = [f"friction.mu=1.5:4:{n}", f"short.engage_time=0.03:0.06:{n}"]
    sim = dataclasses.replace(model.simulation, rtol=1e-6, atol=1e-6)
    configs = (("fixed dt 1e-4", make_spec(model, vary, dt=1e-4)),
               ("rtol 1e-6, largest step 1e-3", make_spec(dataclasses.replace(model, simulation=sim), vary, dt=1e-3)))
    print(f"2. atlas, {n * n} points, in-process")
    with tempfile.TemporaryDirectory() as tmp:
        for k, (name, spec) in enumerate(configs):
            run_atlas(spec, Path(tmp) / f"warm{k}")   # compiled kernels, SOE caches
            with _KernelClock() as clock:
                t0 = time.perf_counter()
                run_atlas(spec, Path(tmp) / f"a{k}")
                wall = time.perf_counter() - t0
            per_point = sum(clock.times) / spec.size
            ceiling = WORKERS * 60.0 / per_point
            print(f"   {name}: kernel {1e3 * per_point:.3f} ms a point, whole point {1e3 * wall / spec.size:.3f} ms; "
                  f"{WORKERS} workers running only the kernel: {ceiling:,.0f} sims/min (target {ATLAS_TARGET:,}: "
                  f"{'reachable' if ceiling >= ATLAS_TARGET else 'out of reach'} outside the kernel)")


def _reproduce() -> None:
    from fraccrash.paper.cases import DT
    from fraccrash.paper.plan import _execute, _plan
    _execute(_plan()[-4:-3], "pt2", DT, 0, 8, 1, None)  # warm: compiled kernels
    with _KernelClock() as clock:
        t0 = time.perf_counter()
        fits = _execute(_plan(), "pt2", DT, 0, 8, 1, None)
        wall = time.perf_counter() - t0
    kernel = sum(clock.times)
    print(f"3. reproduce's {len(fits)} fits in one process: {wall:.2f} s, {len(clock.times):,} kernel calls, "
          f"kernel {kernel:.2f} s ({100 * kernel / wall:.0f} %); {WORKERS} workers running only the kernel, "
          f"perfectly shared: {kernel / WORKERS:.2f} s (target {REPRODUCE_TARGET_S:g} s for the whole command)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200)
    ap.add_argument("--points", type=int, default=20_000)
    ap.add_argument("--skip-reproduce", action="store_true")
    args = ap.parse_args()
    model = fc.load_model(MODEL)
    _simulate(model, args.repeat)
    _atlas(model, args.points)
    if not args.skip_reproduce:
        _reproduce()


if __name__ == "__main__":
    main()
