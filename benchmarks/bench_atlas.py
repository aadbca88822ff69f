"""Atlas throughput: two-rod fractional simulations per minute on a local pool of 2 workers.

The paper's two-rod fractional model (examples/paper-two-rod-fractional.toml: dt = 1e-4, t_end = 0.151)
swept over friction.mu and short.engage_time around the paper's fitted point (mu = 2.723, T1 = 0.046),
where most runs last the whole t_end (no early capture), the costly case. Each repeat starts a fresh
pool (spawn, numba cache load) and writes a fresh store, so the end-to-end figure includes all of it;
the steady figure leaves out the first batch (worker start-up). Target (issue 6): >= 20,000 per minute.

    python benchmarks/bench_atlas.py [--points 20000] [--repeats 3] [--workers 2]
"""

from __future__ import annotations

import argparse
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    model = load_model(MODEL)
    n = max(1, round(math.sqrt(args.points)))
    spec = make_spec(model, [f"friction.mu=1.5:4:{n}", f"short.engage_time=0.03:0.06:{n}"], dt=1e-4)
    print(f"model {MODEL.name}: dt = {spec.dt:g}, t_end = {spec.t_end:g}, scheme {spec.scheme}; "
          f"{spec.size} points per repeat, {args.workers} workers")
    total, steady = [], []
    for k in range(args.repeats):
        last = []
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            with make_executor(workers=args.workers) as handle:
                run = run_atlas(spec, Path(tmp) / "atlas", executor=handle, progress=last.append)
            wall = time.perf_counter() - t0
        counts = run.table.counts()
        total.append(60 * spec.size / wall)
        steady.append(60 * last[-1].rate)
        print(f"  repeat {k + 1}: {wall:6.2f} s wall, {total[-1]:9,.0f} sims/min end-to-end, "
              f"{steady[-1]:9,.0f} sims/min after the first batch; {counts}")
    med = statistics.median(total)
    print(f"median: {med:,.0f} sims/min end-to-end (incl. pool start-up), "
          f"{statistics.median(steady):,.0f} sims/min steady, on {args.workers} workers "
          f"(target {TARGET:,}: {'met' if med >= TARGET else 'NOT met'})")


if __name__ == "__main__":
    main()
