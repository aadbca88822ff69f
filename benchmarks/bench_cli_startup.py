"""How fast the command line answers: --version / --help, and the first `simulate` after installing.

1. ``fraccrash --version`` and ``fraccrash COMMAND --help`` for every command: median wall time of
   ``--runs`` runs each (target, issue 12: <= 0.3 s).
2. Cold start: a wheel of this checkout is installed (``--no-deps --force-reinstall``) into a venv that
   holds only the dependencies, every numba cache of fraccrash is deleted, and
   ``fraccrash simulate examples/paper-two-rod-fractional.toml`` is timed (wall and CPU seconds of the
   child), then once more with the cache it left (warm). ``--repeats`` installs, medians reported
   (target, issue 12: <= 8 s on an idle 2-core machine). The load average is printed with each run: on
   a shared machine the wall times move with it, the CPU times much less.

    python benchmarks/bench_cli_startup.py [--runs 11] [--repeats 3] [--venv DIR] [--skip-cold]

``--venv`` is created (with numpy, scipy, matplotlib, numba, tqdm from the package index) if missing.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "examples" / "paper-two-rod-fractional.toml"
COMMANDS = ["simulate", "compare", "atlas", "pulse", "fit", "reproduce"]
DEPS = ["numpy", "scipy", "matplotlib", "numba", "tqdm"]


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


def cold(venv: Path, repeats: int) -> None:
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", *DEPS], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([str(py), "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp / "dist"), str(ROOT)],
                       check=True)
        wheel = next((tmp / "dist").glob("fraccrash-*.whl"))
        site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                   check=True, capture_output=True, text=True).stdout.strip())
        exe = str(venv / "bin" / "fraccrash")
        env = dict(os.environ)
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("NUMBA_DISABLE_JIT", None)
        print(f"2. cold start from {wheel.name} in {venv}")
        cold_w, cold_c, warm_w = [], [], []
        for k in range(repeats):
            subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
                           check=True)
            for p in (site / "fraccrash").rglob("*.nb[ic]"):  # pip leaves numba's cache files behind
                p.unlink()
            out = tmp / f"o{k}"
            w, c = timed([exe, "simulate", str(MODEL), "--out", str(out)], env=env)
            w2, _ = timed([exe, "simulate", str(MODEL), "--out", str(out)], env=env)
            cached = sum(1 for _ in (site / "fraccrash").rglob("*.nbi"))
            cold_w.append(w)
            cold_c.append(c)
            warm_w.append(w2)
            print(f"   run {k + 1}: first simulate {w:5.2f} s wall, {c:5.2f} s CPU; second {w2:5.2f} s "
                  f"({cached} cache index files in site-packages; load {load()})")
            shutil.rmtree(out)
        print(f"   median: first {statistics.median(cold_w):.2f} s wall ({statistics.median(cold_c):.2f} s CPU), "
              f"second {statistics.median(warm_w):.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=11)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir()) / "fraccrash-bench-venv")
    ap.add_argument("--skip-cold", action="store_true")
    args = ap.parse_args()
    exe = shutil.which("fraccrash") or str(Path(sys.executable).parent / "fraccrash")
    startup(exe, args.runs)
    if not args.skip_cold:
        cold(args.venv, args.repeats)


if __name__ == "__main__":
    main()
