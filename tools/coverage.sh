#!/usr/bin/env bash
# Line and branch coverage of fraccrash, one command (about 20 minutes on 2 cores: 4 compiled, 16 interpreted):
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
# left out, interpreted they take tens of minutes and add no branch the others miss: the one gl run at
# dt = 2e-5, the error-controlled runs down to rtol = 1e-10 and the stiff-layer slider tests (references at
# dt = 1.25e-6)
NUMBA_DISABLE_JIT=1 "$PY" -m coverage run -m pytest -q -p no:cacheprovider \
    tests/schemes tests/fractional tests/test_energy.py tests/test_energy_reference.py tests/references/test_forces.py \
    tests/test_scripts.py tests/test_result.py \
    -k "not (test_friction_always_capture_and_scripts_match_gl or test_error_proportional_to_tolerance or
        stiff_rod_yielding or finely_graded or expected_steps_bounds or compare_takes_tolerances or
        compare_models_takes)"

"$PY" -m coverage combine -q
"$PY" -m coverage report
if [[ "${1:-}" == "--html" ]]; then
    "$PY" -m coverage html -q && echo "htmlcov/index.html" >&2
fi
