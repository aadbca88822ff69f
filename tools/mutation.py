#!/usr/bin/env python
"""Mutation testing for fraccrash: plant each curated bug of tools/mutants.toml, run its tests, report.

    python tools/mutation.py                      # every mutant (about 25-40 minutes on 2 cores)
    python tools/mutation.py --only pt2-newmark-beta,energy-rectangle-rule
    python tools/mutation.py --check              # only check that every mutant applies
    python tools/mutation.py --tests-from REV     # the same mutants against the tests of a git revision
    python tools/mutation.py --report mutation.md # also write the report as Markdown
    python tools/mutation.py --render run.log     # the report again from a run's log (e.g. after an
                                                  # equivalence argument in mutants.toml changed)
    python tools/mutation.py --deselect NODEID    # leave out a test that fails unmutated (a known bug
                                                  # being fixed elsewhere); the report names it

Why a curated script and not mutmut or cosmic-ray: the code where a wrong number misleads a user is
mostly numba-compiled (the pt2 and gl stepping loops, the SOE and Grünwald-Letnikov helpers). mutmut 3
mutates by "trampolines" (every function rewritten to dispatch on an environment variable at call
time), which numba cannot compile, so it cannot mutate a kernel. cosmic-ray rewrites the file on disk,
which numba can compile, but it runs one fixed test command per mutant (the whole suite: 60-90 s plus
~20 s of kernel compilation, times hundreds of operator mutants, is hours) and it does not know that
numba's cache does not notice when a compiled function's callee in another module changed (a mutant
of ``fractional/weights.py`` would run against the cached, unmutated ``gl`` kernel and "survive").
This script:

* copies src/, tests/, examples/ and pyproject.toml into a fixed scratch directory and runs pytest
  there with ``PYTHONPATH`` pointing at the copy (checked: ``fraccrash.__file__`` must be in it);
* for a mutant in a module whose compiled functions other compiled modules call (``_codes.py``,
  ``fractional/``), uses an empty numba cache (everything is recompiled, ~20 s); for a kernel module
  (``_pt2_kernel.py``, ``_gl_kernel.py``), a copy of the warm cache (numba recompiles the mutated
  module only); for pure-Python modules, the warm cache the unmutated baseline run built;
* runs only the test set the mutant names (the tests that target that module, fastest first) with
  ``-x``, so a killed mutant costs seconds; a mutant whose tests exceed 5x the baseline time (at
  least 300 s) counts as killed by timeout (a user would notice a hang too) and is reported as such
  (on a loaded machine, re-run timeouts with --only before believing them);
* reports every mutant: killed (by which test), survived, or equivalent (argued in mutants.toml; run
  anyway, not counted in the score).

Score = killed / (all - equivalent). The mutants and the test sets live in tools/mutants.toml.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MUTANTS = ROOT / "tools" / "mutants.toml"
SCRATCH = Path(tempfile.gettempdir()) / "fraccrash-mutation"
# compiled modules that no other compiled module calls: when one of them is mutated, numba's own source
# stamp invalidates its cache entries, and every other entry of the warm cache stays valid
LEAF_KERNELS = {"schemes/_pt2_kernel.py", "schemes/_gl_kernel.py"}


@dataclass
class Mutant:
    id: str
    file: str
    find: str
    replace: str
    tests: str
    equivalent: str | None = None


@dataclass
class Outcome:
    mutant: Mutant
    status: str          # killed | survived | timeout | error
    detail: str
    seconds: float


def load(path: Path) -> tuple[dict[str, list[str]], list[Mutant]]:
    data = tomllib.loads(path.read_text())
    sets = data["sets"]
    mutants = [Mutant(**m) for m in data["mutant"]]
    ids = [m.id for m in mutants]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise SystemExit(f"repeated mutant ids: {sorted(dup)}")
    for m in mutants:
        if m.tests not in sets:
            raise SystemExit(f"{m.id}: unknown test set {m.tests!r}")
    return sets, mutants


def check(mutants: list[Mutant], src: Path) -> list[str]:
    """Problems: a `find` that does not occur exactly once."""
    bad = []
    for m in mutants:
        text = (src / "fraccrash" / m.file).read_text()
        k = text.count(m.find)
        if k != 1:
            bad.append(f"{m.id}: `find` occurs {k} times in {m.file}")
    return bad


def prepare(tests_from: str | None, scratch: Path) -> Path:
    """A fresh copy of the project in scratch/repo (mtimes kept, so numba's cache stamps stay valid)."""
    repo = scratch / "repo"
    if repo.exists():
        shutil.rmtree(repo)
    repo.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
    shutil.copytree(ROOT / "src", repo / "src", ignore=ignore)
    shutil.copytree(ROOT / "examples", repo / "examples", ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", repo / "pyproject.toml")
    if tests_from is None:
        shutil.copytree(ROOT / "tests", repo / "tests", ignore=ignore)
    else:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", tests_from, "tests"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(repo)], input=archive, check=True)
    return repo


def env_for(repo: Path, cache: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(repo / "src") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["NUMBA_CACHE_DIR"] = str(cache)
    env.pop("NUMBA_DISABLE_JIT", None)
    env["MPLBACKEND"] = "Agg"
    return env


def run_tests(repo: Path, tests: list[str], env: dict[str, str], timeout: float,
              deselect: tuple[str, ...] = ()) -> tuple[str, str, float]:
    files = [t for t in tests if (repo / t).exists()]
    if not files:
        return "error", "no test file of the set exists", 0.0
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", "-W",
           "ignore::UserWarning", *(f"--deselect={d}" for d in deselect), *files]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", f"tests still running after {timeout:.0f} s", time.perf_counter() - t0
    dt = time.perf_counter() - t0
    if proc.returncode == 0:
        return "survived", "all tests passed", dt
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", proc.stdout, flags=re.M)
    return "killed", failed[0] if failed else f"pytest exit {proc.returncode}", dt


def compiled(path: Path) -> bool:
    return "@njit" in path.read_text()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="comma-separated mutant ids")
    ap.add_argument("--check", action="store_true", help="only check that every mutant applies")
    ap.add_argument("--tests-from", metavar="REV", help="use the tests/ of this git revision")
    ap.add_argument("--report", metavar="FILE", help="also write the report (Markdown) here")
    ap.add_argument("--render", metavar="LOG", type=Path, help="only render the report of a run's log")
    ap.add_argument("--deselect", metavar="NODEID", action="append", default=[],
                    help="a pytest node id to leave out of every test set (repeatable); for a test that "
                         "fails unmutated, so that the baseline passes. The report lists it")
    ap.add_argument("--scratch", metavar="DIR", type=Path, default=SCRATCH,
                    help=f"scratch directory (default {SCRATCH}); two runs at once need two")
    args = ap.parse_args(argv)
    scratch = args.scratch.resolve()
    sets, mutants = load(MUTANTS)
    bad = check(mutants, ROOT / "src")
    if bad:
        print("\n".join(bad), file=sys.stderr)
        return 1
    if args.check:
        print(f"{len(mutants)} mutants apply cleanly")
        return 0
    if args.render:
        report = render_log(args.render, {m.id: m for m in mutants}, args.tests_from, tuple(args.deselect))
        print(report)
        if args.report:
            Path(args.report).write_text(report)
        return 0
    if args.only:
        wanted = {s.strip() for s in args.only.split(",")}
        unknown = wanted - {m.id for m in mutants}
        if unknown:
            print(f"unknown mutant ids: {sorted(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.id in wanted]

    deselect = tuple(args.deselect)
    repo = prepare(args.tests_from, scratch)
    warm = scratch / "numba-warm"
    shutil.rmtree(warm, ignore_errors=True)
    env = env_for(repo, warm)
    where = subprocess.run([sys.executable, "-c", "import fraccrash; print(fraccrash.__file__)"], env=env,
                           cwd=repo, capture_output=True, text=True, check=True).stdout.strip()
    if not where.startswith(str(repo / "src")):
        print(f"the scratch copy is not the one imported ({where}); is fraccrash installed non-editable?",
              file=sys.stderr)
        return 1

    # baseline: every used test set passes unmutated (this also warms the numba cache)
    used = sorted({m.tests for m in mutants})
    base_time: dict[str, float] = {}
    t_start = time.perf_counter()
    for name in used:
        status, detail, dt = run_tests(repo, sets[name], env, timeout=3600, deselect=deselect)
        if status != "survived":
            print(f"baseline: test set {name!r} does not pass unmutated: {detail} (a known failure: --deselect it)",
                  file=sys.stderr)
            return 1
        base_time[name] = dt
        print(f"baseline {name:<11} {dt:6.1f} s", flush=True)

    outcomes: list[Outcome] = []
    for k, m in enumerate(mutants, start=1):
        target = repo / "src" / "fraccrash" / m.file
        original = target.read_text()
        st = target.stat()
        target.write_text(original.replace(m.find, m.replace, 1))
        cache = warm
        if compiled(target):
            cache = scratch / "numba-mutant"
            shutil.rmtree(cache, ignore_errors=True)
            if m.file in LEAF_KERNELS:
                shutil.copytree(warm, cache)
        try:
            timeout = max(300.0, 5.0 * base_time[m.tests] + (60.0 if cache != warm else 0.0))
            status, detail, dt = run_tests(repo, sets[m.tests], env_for(repo, cache), timeout, deselect)
        finally:
            target.write_text(original)
            os.utime(target, ns=(st.st_atime_ns, st.st_mtime_ns))   # the warm cache stays valid
        outcomes.append(Outcome(m, status, detail, dt))
        mark = " (argued equivalent)" if m.equivalent else ""
        print(f"[{k:3d}/{len(mutants)}] {m.id:<38} {status:<9} {dt:6.1f} s  {detail}{mark}", flush=True)
    total = time.perf_counter() - t_start
    shutil.rmtree(scratch / "numba-mutant", ignore_errors=True)

    report = render(outcomes, total, args.tests_from, deselect)
    print()
    print(report)
    if args.report:
        Path(args.report).write_text(report)
    return 0


LOG_LINE = re.compile(r"^\[\s*\d+/\d+\] (\S+)\s+(killed|survived|timeout|error)\s+([\d.]+) s  (.*?)"
                      r"(?: \(argued equivalent\))?$")


def render_log(log: Path, by_id: dict[str, Mutant], tests_from: str | None, deselect: tuple[str, ...] = ()) -> str:
    """The report of a finished run from its log lines, with the mutants' current arguments."""
    outcomes = []
    for line in log.read_text().splitlines():
        m = LOG_LINE.match(line)
        if m:
            outcomes.append(Outcome(by_id[m.group(1)], m.group(2), m.group(4), float(m.group(3))))
    wall = re.search(r"Wall time ([\d.]+) min", log.read_text())
    return render(outcomes, 60 * float(wall.group(1)) if wall else float("nan"), tests_from, deselect)


def render(outcomes: list[Outcome], total: float, tests_from: str | None, deselect: tuple[str, ...] = ()) -> str:
    counted = [o for o in outcomes if not o.mutant.equivalent]
    killed = [o for o in counted if o.status in ("killed", "timeout")]
    score = 100.0 * len(killed) / len(counted) if counted else float("nan")
    lines = [f"# Mutation testing report ({'tests of ' + tests_from if tests_from else 'working-tree tests'})", "",
             f"{len(outcomes)} mutants, {len(outcomes) - len(counted)} argued equivalent; "
             f"killed {len(killed)} of {len(counted)} non-equivalent: **{score:.1f} %**. "
             f"Wall time {total / 60:.1f} min.", ""]
    if deselect:
        lines += ["Deselected (they fail unmutated, so they kill nothing here): "
                  + ", ".join(f"`{d}`" for d in deselect) + ".", ""]
    lines += ["| mutant | file | result | s | detail |", "|---|---|---|---|---|"]
    for o in outcomes:
        res = o.status + (" (equivalent)" if o.mutant.equivalent else "")
        lines.append(f"| {o.mutant.id} | {o.mutant.file} | {res} | {o.seconds:.0f} | {o.detail} |")
    surv = [o for o in outcomes if o.status in ("survived", "error")]
    lines += ["", "## Survivors", ""]
    if not surv:
        lines.append("None.")
    for o in surv:
        why = o.mutant.equivalent.replace("\n", " ") if o.mutant.equivalent else "not equivalent: a test gap"
        lines.append(f"- **{o.mutant.id}** ({o.mutant.file}): {why}")
    wrongly = [o for o in outcomes if o.mutant.equivalent and o.status in ("killed", "timeout")]
    if wrongly:
        lines += ["", "Marked equivalent but killed (the argument is wrong, or a test is too strict):"]
        lines += [f"- {o.mutant.id}: {o.detail}" for o in wrongly]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
