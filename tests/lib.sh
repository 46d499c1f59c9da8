# tests/lib.sh - helpers shared by the shell tests (sourced): pass/fail counters,
# ok NAME, bad NAME [DETAIL], expect_fail NAME CODE PATTERN CMD..., in_scratch_dir
pass=0
fail=0

# in_scratch_dir: makes a fresh folder T, removed when the script exits, and
# works in it (resolve paths given on the command line before calling this)
in_scratch_dir() {
    T=$(mktemp -d)
    trap 'rm -rf "$T"' EXIT
    cd "$T" || exit 1
}

ok()   { pass=$((pass + 1)); echo "ok   $1"; }
bad()  { fail=$((fail + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && echo "$2" | head -n 20; }

# expect_fail NAME CODE PATTERN CMD...: CMD exits with CODE and stderr matches PATTERN
expect_fail() {
    local name=$1 code=$2 pat=$3
    shift 3
    local err rc
    err=$("$@" 2>&1 >/dev/null)
    rc=$?
    if [ "$rc" -eq "$code" ] && echo "$err" | grep -qE -- "$pat"; then ok "$name"; else
        bad "$name" "exit $rc (want $code), stderr: $err"; fi
}

# numpy_python: prints a python3 that imports numpy (Debian's python3-numpy
# belongs to /usr/bin/python3, which a python3 earlier on PATH may hide), or
# nothing
numpy_python() {
    for p in python3 /usr/bin/python3; do
        if command -v "$p" >/dev/null 2>&1 && "$p" -c 'import numpy' 2>/dev/null; then
            echo "$p"
            return
        fi
    done
}
