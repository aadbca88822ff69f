"""How fast the command line answers: ``fraccrash --version`` and ``fraccrash COMMAND --help``.

Median wall time of ``--runs`` runs each (target, issue 12: <= 0.3 s). The first ``simulate`` after
installing (compiling the kernels) is measured by ``benchmarks/bench_cold_start.py``.

    python benchmarks/bench_cli_startup.py [--runs 11]
"""

from __future__ import annotations

import argparse
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = ["simulate", "compare", "atlas", "pulse", "fit", "reproduce"]


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"


def timed(cmd: list[str], **kw) -> tuple[float, float]:
    """(wall, CPU user+sys of the child) seconds of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, **kw)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def startup(exe: str, runs: int) -> None:
    print(f"1. start-up, median of {runs} runs (load {load()})")
    for args in (["--version"], ["--help"], *([c, "--help"] for c in COMMANDS)):
        walls = [timed([exe, *args])[0] for _ in range(runs)]
        print(f"   fraccrash {' '.join(args):<18} {1000 * statistics.median(walls):6.0f} ms "
              f"(min {1000 * min(walls):.0f}, max {1000 * max(walls):.0f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=11)
    args = ap.parse_args()
    exe = shutil.which("fraccrash") or str(Path(sys.executable).parent / "fraccrash")
    startup(exe, args.runs)


if __name__ == "__main__":
    main()
