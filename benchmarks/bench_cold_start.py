"""The first `fraccrash simulate` after installing from a wheel, with an empty numba cache.

A wheel of this checkout is built (``pip wheel --no-deps``) and installed (``--no-deps --force-reinstall``)
into a venv that holds only the dependencies; every numba cache file of fraccrash and its ``__pycache__``
are deleted; then ``fraccrash simulate examples/paper-two-rod-fractional.toml --out DIR`` runs from a
temporary directory (cold), and once more with the cache it left (warm). Each run reports its wall time
and the CPU time of the child (user and system); ``--repeats`` installs, medians reported. The load
average is printed with each run: on a shared machine the wall times move with it, the CPU times much
less.

``--read-only``: afterwards the cold / warm pair runs once more with site-packages not writable by the
user running it (as in a system-wide install: run as user ``nobody`` when this script runs as root, whose
writes no file mode stops; else with the package's write bits removed), with a fresh per-user cache
directory (``XDG_CACHE_HOME``, where numba then stores its cache): the second run must compile nothing,
and the cache files must be in the per-user directory, none in site-packages.

    python benchmarks/bench_cold_start.py [--venv DIR] [--repeats 3] [--read-only]

``--venv`` is created (numpy, scipy, matplotlib, numba, tqdm from the package index) if it is missing.
"""

from __future__ import annotations

import argparse
import os
import shutil
import stat
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "examples" / "paper-two-rod-fractional.toml"
DEPS = ["numpy", "scipy", "matplotlib", "numba", "tqdm"]


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"


def run(cmd: list[str], **kw) -> tuple[float, float, float, str]:
    """(wall, user CPU, system CPU) seconds of one child run, and its stderr."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, **kw)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err}")
    return wall, usage.ru_utime, usage.ru_stime, err


def clear_cache(package: Path) -> None:
    for p in package.rglob("*.nb[ic]"):
        p.unlink()
    for p in package.rglob("__pycache__"):
        shutil.rmtree(p)


def set_writable(package: Path, writable: bool) -> None:
    for p in [package, *package.rglob("*")]:
        mode = p.stat().st_mode
        w = stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH
        p.chmod(mode | stat.S_IWUSR if writable else mode & ~w)


def pair(exe: str, out: Path, env: dict, label: str, prefix: tuple[str, ...] = ()) -> tuple[float, float, float]:
    """Run the cold then the warm simulate; print and return (cold wall, cold user, warm wall)."""
    cmd = [*prefix, exe, "simulate", str(MODEL), "--out", str(out)]
    w, u, s, err = run(cmd, env=env, cwd=out.parent)
    w2, u2, s2, err2 = run(cmd, env=env, cwd=out.parent)
    notice = "compiling the numerical kernels" in err
    print(f"   {label}: first simulate {w:5.2f} s wall, {u:5.2f} s user + {s:4.2f} s sys "
          f"(notice printed: {'yes' if notice else 'NO'}); second {w2:5.2f} s wall, {u2:4.2f} s user "
          f"(notice: {'YES' if 'compiling' in err2 else 'no'}); load {load()}")
    shutil.rmtree(out)
    return w, u, w2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--venv", type=Path, default=Path(tempfile.gettempdir()) / "fraccrash-cold-venv")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--read-only", action="store_true")
    args = ap.parse_args()
    venv = args.venv
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", *DEPS], check=True)
    exe = str(venv / "bin" / "fraccrash")
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subprocess.run([str(py), "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp / "dist"), str(ROOT)],
                       check=True)
        wheel = next((tmp / "dist").glob("fraccrash-*.whl"))
        site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                   check=True, capture_output=True, text=True).stdout.strip())
        package = site / "fraccrash"
        print(f"cold start from {wheel.name} in {venv} ({os.cpu_count()} CPUs, load {load()})")
        cold_w, cold_u, warm_w = [], [], []
        for k in range(args.repeats):
            if package.exists():
                set_writable(package, True)
            subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
                           check=True)
            clear_cache(package)
            (tmp / "run").mkdir()
            w, u, w2 = pair(exe, tmp / "run" / "out", env, f"run {k + 1}")
            shutil.rmtree(tmp / "run")
            cold_w.append(w)
            cold_u.append(u)
            warm_w.append(w2)
        print(f"   median of {args.repeats}: first {statistics.median(cold_w):.2f} s wall "
              f"({statistics.median(cold_u):.2f} s user), second {statistics.median(warm_w):.2f} s wall")
        if args.read_only:
            clear_cache(package)
            user_cache = tmp / "user-cache"
            (tmp / "run").mkdir()
            user_cache.mkdir()
            ro_env = dict(env, XDG_CACHE_HOME=str(user_cache), HOME=str(tmp / "run"))
            if os.geteuid() == 0:
                nobody = 65534
                tmp.chmod(0o755)
                for d in (tmp / "run", user_cache):
                    os.chown(d, nobody, nobody)
                prefix = ("setpriv", f"--reuid={nobody}", f"--regid={nobody}", "--clear-groups")
                who = "as user nobody"
            else:
                set_writable(package, False)
                prefix = ()
                who = "package made read-only"
            try:
                print(f"site-packages not writable ({who}), per-user cache XDG_CACHE_HOME={user_cache}")
                pair(exe, tmp / "run" / "out", ro_env, "read-only", prefix)
            finally:
                set_writable(package, True)
            in_tree = sum(1 for _ in package.rglob("*.nbi"))
            per_user = sum(1 for _ in user_cache.rglob("*.nbi"))
            print(f"   cache index files: {in_tree} in site-packages, {per_user} in the per-user cache")


if __name__ == "__main__":
    main()
