"""Atlas throughput: two-rod fractional simulations per minute on a local pool of 2 workers.

The paper's two-rod fractional model (examples/paper-two-rod-fractional.toml: dt = 1e-4, t_end = 0.151)
swept over friction.mu and short.engage_time around the paper's fitted point (mu = 2.723, T1 = 0.046),
where most runs last the whole t_end (no early capture), the costly case. Each repeat starts a fresh
pool (spawn, numba cache load) and writes a fresh store, so the end-to-end figure includes all of it;
the steady figure leaves out the first batch (worker start-up). Target (issue 6): >= 20,000 per minute.

``--rtol TOL ...`` also runs the same grid with error-controlled steps (rtol = atol = TOL, the first and
largest step ``--adaptive-dt``), side by side with the fixed-step one in each repeat, and prints how many
points' scripts differ from the fixed-step atlas (issue 14: the error-controlled path may become the
default only where that count is 0).

    python benchmarks/bench_atlas.py [--points 20000] [--repeats 3] [--workers 2] [--rtol 1e-5 1e-6]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import tempfile
import time
from pathlib import Path

from fraccrash import load_model
from fraccrash.atlas import make_spec, run_atlas
from fraccrash.executor import make_executor

MODEL = Path(__file__).resolve().parent.parent / "examples" / "paper-two-rod-fractional.toml"
TARGET = 20_000


def _run(spec, workers: int) -> tuple[float, float, object]:
    """One atlas of ``spec`` in a fresh pool and store: (sims/min end to end, sims/min after the first batch,
    table)."""
    last = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        with make_executor(workers=workers) as handle:
            run = run_atlas(spec, Path(tmp) / "atlas", executor=handle, progress=last.append)
        wall = time.perf_counter() - t0
    return 60 * spec.size / wall, 60 * last[-1].rate, run.table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rtol", type=float, nargs="*", default=[])
    ap.add_argument("--adaptive-dt", type=float, default=1e-3)
    args = ap.parse_args()
    model = load_model(MODEL)
    n = max(1, round(math.sqrt(args.points)))
    vary = [f"friction.mu=1.5:4:{n}", f"short.engage_time=0.03:0.06:{n}"]
    configs = [("fixed", make_spec(model, vary, dt=1e-4))]
    for tol in args.rtol:
        sim = dataclasses.replace(model.simulation, rtol=tol, atol=tol)
        configs.append((f"rtol {tol:g}", make_spec(dataclasses.replace(model, simulation=sim), vary,
                                                   dt=args.adaptive_dt)))
    spec = configs[0][1]
    print(f"model {MODEL.name}: t_end = {spec.t_end:g}, scheme {spec.scheme}; {spec.size} points per repeat, "
          f"{args.workers} workers; fixed dt = {spec.dt:g}"
          + (f", error-controlled dt = {args.adaptive_dt:g} (first and largest step)" if args.rtol else ""))
    total: dict[str, list[float]] = {name: [] for name, _ in configs}
    steady: dict[str, list[float]] = {name: [] for name, _ in configs}
    for k in range(args.repeats):
        fixed_scripts = None
        for name, sp in configs:
            tot, st, table = _run(sp, args.workers)
            total[name].append(tot)
            steady[name].append(st)
            scripts = table.categories()
            extra = ""
            if fixed_scripts is None:
                fixed_scripts = scripts
                extra = f"; {table.counts()}"
            else:
                extra = f"; scripts differing from the fixed-step atlas: {int((scripts != fixed_scripts).sum())}"
            print(f"  repeat {k + 1}, {name:>10}: {tot:9,.0f} sims/min end-to-end, {st:9,.0f} after the first "
                  f"batch{extra}")
    for name, _ in configs:
        med = statistics.median(total[name])
        print(f"median {name}: {med:,.0f} sims/min end-to-end (incl. pool start-up), "
              f"{statistics.median(steady[name]):,.0f} sims/min steady, on {args.workers} workers"
              + (f" (target {TARGET:,}: {'met' if med >= TARGET else 'NOT met'})" if name == "fixed" else ""))


if __name__ == "__main__":
    main()
