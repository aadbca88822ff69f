"""The command line answers at once: --help and --version import none of the numerical machinery, and
the help texts' copies of the library's vocabulary stay equal to it. (The times themselves are measured
by benchmarks/bench_cli_startup.py, not asserted: timed tests are flaky on shared machines.)"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "matplotlib", "numba", "tqdm")


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["simulate", "--help"], ["compare", "--help"],
                                  ["atlas", "--help"], ["pulse", "--help"], ["fit", "--help"],
                                  ["reproduce", "--help"]])
def test_help_and_version_import_nothing_heavy(argv):
    code = f"""
import sys
from fraccrash.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
print("LOADED", sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "LOADED []"


def test_the_help_vocabulary_is_the_library_s():
    from fraccrash import atlas, data
    from fraccrash.cli import _names
    from fraccrash.pulse import processing, readers

    assert _names.CFC_CLASSES == processing.CFC_CLASSES
    assert _names.AUTO == processing.AUTO
    assert _names.DEFAULT_CFC == processing.DEFAULT_CFC
    assert _names.UNIT_NAMES == readers.UNIT_NAMES
    assert _names.QUANTITIES == data.QUANTITIES
    assert _names.MAX_AXES == atlas.MAX_AXES


def test_every_command_declares_its_outputs():
    from fraccrash.cli import COMMANDS

    for module in COMMANDS:
        assert module.OUTPUTS and len(set(module.OUTPUTS)) == len(module.OUTPUTS), module.__name__


def test_one_line_when_kernels_compile(capsys):
    numba = pytest.importorskip("numba")
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        pytest.skip("kernels run interpreted")
    from fraccrash.cli import _output

    _output.announce_compilation()

    @numba.njit
    def fresh(a):  # a function no cache holds: calling it compiles
        return a + 1

    try:
        assert fresh(1) == 2 and fresh(2.5) == 3.5  # two compilations, one line
    finally:
        _output.end_compilation_notice()

    @numba.njit
    def after(a):  # compiled once the command has ended: no notice
        return a - 1

    assert after(1) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "compiling" in ln]
    assert lines == ["fraccrash: compiling the numerical kernels, first run only (about 10 s)..."]


def test_compare_models_candidates_are_the_library_s():
    from fraccrash.cli import compare_models
    from fraccrash.pulse.comparison import CANDIDATES

    from fraccrash.pulse.comparison import SLIDER_CANDIDATES

    assert compare_models.CANDIDATE_NAMES == tuple(name for name, _, _ in CANDIDATES)
    assert compare_models.SLIDER_CANDIDATE_NAMES == tuple(c[0] for c in SLIDER_CANDIDATES)
