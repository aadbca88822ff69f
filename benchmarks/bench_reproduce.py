"""`fraccrash reproduce`, warm: its wall time beside the SSE of every fit it reports.

Runs the README's command (``fraccrash reproduce --out DIR``, 2 workers on this machine) once untimed (numba
cache, imports), then ``--repeats`` times, each into a fresh directory, and prints the wall times and their
median. A speed without its answer is not reported: the SSE of every fit in ``summary.json`` (the refits of
section 4's cases, the global fit and every row of the comparison table) is printed too, and with
``--baseline FILE`` (an earlier run's ``summary.json``) each is compared with that run's, and the fits whose
SSE rose are counted (issue 14's target: at most 5 s, every fit at or below the baseline's SSE).

    python benchmarks/bench_reproduce.py [--repeats 3] [--baseline out/summary.json] [--save FILE]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 5.0


def _fits(summary: dict) -> dict[str, float]:
    """Every fit's SSE in a reproduce summary, keyed by where it sits (case and model labels)."""
    out = {}
    for case in summary["cases"]:
        out[f"case {case['id']}: refit"] = case["refit"]["sse"]
    out["global fit"] = summary["global_fit"]["sse"]
    for row in summary["comparison"]:
        label = ", ".join(f"{k} {row[k]}" for k in ("model", "rods", "fit") if row.get(k) is not None)
        out[f"comparison: {label}"] = row["sse"]
    return out


def _run(out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "fraccrash", "reproduce", "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", type=Path, help="an earlier run's summary.json to compare every SSE with")
    ap.add_argument("--save", type=Path, help="copy this run's summary.json here (a later run's baseline)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        _run(Path(tmp) / "warm-up")
        times = [_run(Path(tmp) / f"run{k}") for k in range(args.repeats)]
        summary_path = Path(tmp) / "run0" / "summary.json"
        summary = json.loads(summary_path.read_text())
        if args.save:
            shutil.copyfile(summary_path, args.save)
    med = statistics.median(times)
    print(f"fraccrash reproduce, warm: {', '.join(f'{t:.2f}' for t in times)} s; median {med:.2f} s "
          f"(target {TARGET_S:g} s: {'met' if med <= TARGET_S else 'NOT met'})")
    fits = _fits(summary)
    base = _fits(json.loads(args.baseline.read_text())) if args.baseline else {}
    rose = 0
    for name, sse in fits.items():
        extra = ""
        if name in base:
            rel = (sse - base[name]) / base[name]
            rose += rel > 0
            extra = f"  baseline {base[name]:.6e}  ({rel:+.2e} relative)"
        print(f"  SSE {sse:.6e}  {name}{extra}")
    if base:
        print(f"{len(fits)} fits, {rose} with an SSE above the baseline's")


if __name__ == "__main__":
    main()
