#!/usr/bin/env bash
# Line and branch coverage of fraccrash, one command (about 7 minutes on 2 cores):
#
#   tools/coverage.sh            # report on the terminal
#   tools/coverage.sh --html     # and htmlcov/index.html
#
# Two runs are merged. (1) The whole suite as CI runs it: the numba-compiled kernels are machine code
# there, invisible to coverage. (2) The tests that drive the kernels' branches again with
# NUMBA_DISABLE_JIT=1, so the same kernels run as Python and are measured. Subprocesses (the CLI tests,
# the interpreted-path checks) and process-pool workers are measured too (pyproject: [tool.coverage.run]).
# Needs coverage >= 7.10 (`pip install --group dev`, or `pip install 'coverage>=7.10'`).
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python}"
"$PY" -c 'import coverage, sys; sys.exit(tuple(map(int, coverage.__version__.split(".")[:2])) < (7, 10))' || {
    echo "tools/coverage.sh needs coverage >= 7.10: pip install --group dev (or pip install 'coverage>=7.10')" >&2
    exit 2
}
export COVERAGE_FILE="$PWD/.coverage"
rm -f .coverage .coverage.*

echo "== 1/2: the suite, compiled kernels" >&2
"$PY" -m coverage run -m pytest -q -p no:cacheprovider

echo "== 2/2: the kernel tests, interpreted (NUMBA_DISABLE_JIT=1)" >&2
# the one gl run at dt = 2e-5 (84 s interpreted) adds no branch the others miss
NUMBA_DISABLE_JIT=1 "$PY" -m coverage run -m pytest -q -p no:cacheprovider \
    tests/schemes tests/fractional tests/test_energy.py tests/test_energy_reference.py tests/references/test_forces.py \
    tests/test_scripts.py tests/test_result.py \
    -k "not test_friction_always_capture_and_scripts_match_gl"

"$PY" -m coverage combine -q
"$PY" -m coverage report
if [[ "${1:-}" == "--html" ]]; then
    "$PY" -m coverage html -q && echo "htmlcov/index.html" >&2
fi
