#!/bin/sh
# tests/python.sh BUILD - the Python module's tests (tests/test_python.py)
# against BUILD/libripples.so and BUILD/ripples, with a python3 that has
# numpy (Debian's python3-numpy: tools/deps.sh).  Skipped, with a note, for
# the sanitizer builds (an ASan library cannot be loaded into python3) and
# where no numpy is found.
set -u
build=${1:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
. "$ROOT/tests/lib.sh"
if [ -n "${RIPPLES_SANITIZED:-}" ]; then
    echo "skipped: sanitized build"
    echo "0 passed, 0 failed"
    exit 0
fi
PY=$(numpy_python)
if [ -z "$PY" ]; then
    echo "FAIL python_numpy: no python3 with numpy (sh tools/deps.sh installs python3-numpy)"
    echo "0 passed, 1 failed"
    exit 1
fi
B=$(cd "$ROOT" && realpath "$build")
cd "$ROOT" || exit 1
OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive} RIPPLES_LIB="$B/libripples.so" RIPPLES_BIN="$B/ripples" \
    PYTHONPATH="$ROOT/python" exec "$PY" tests/test_python.py
