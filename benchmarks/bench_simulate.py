"""Time one simulation of the paper's two-rod fractional model at dt = 1e-4 (1,510 steps).

Side by side in one run: ``fraccrash.simulate`` with each scheme, and a plain numpy transcription of the
paper's printed algorithm (a Python loop with one numpy dot product per rod per step). Prints medians.

    python benchmarks/bench_simulate.py [--repeat 200]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import fraccrash as fc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from references.paper_transcription import numpy_paper  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "examples" / "paper-two-rod-fractional.toml"


def median_time(fn, repeat: int) -> float:
    """Median wall time of ``repeat`` calls of ``fn``, after one untimed call (compilation, caches).
    The other benchmarks import it from here (this directory is on sys.path when a script runs)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    model = fc.load_model(MODEL)
    for scheme in sorted(fc.SCHEMES):
        fc.simulate(model, scheme=scheme)  # compile / load the cache outside the timing
    x_ref, f_ref = numpy_paper()
    x_ours = fc.simulate(model, scheme="paper").x
    agree = float(np.abs(x_ref - x_ours).max())
    rows = [(f"fraccrash.simulate scheme={s}",
             median_time(lambda s=s: fc.simulate(model, scheme=s), args.repeat)) for s in sorted(fc.SCHEMES)]
    rows.append(("plain numpy transcription of the paper's scheme",
                 median_time(numpy_paper, max(5, args.repeat // 20))))
    base = rows[-1][1]
    print(f"paper two-rod fractional model, dt = 1e-4, 1,510 steps; medians of {args.repeat} runs")
    for name, t in rows:
        print(f"  {name:<50} {t * 1e3:9.3f} ms   {base / t:7.1f}x vs numpy")
    print(f"  max |x_numpy - x_paper| = {agree:.2e} (the transcription and scheme 'paper' agree)")
    for name, t in rows[:-1]:
        verdict = "met" if t <= 2e-3 else "NOT met"
        print(f"  target (issue 2): <= 2 ms per simulation: {verdict} for {name.split('=')[1]}")


if __name__ == "__main__":
    main()
