#!/bin/sh
# tests/layers.sh - the source tree keeps its layers (tools/check-layers.sh):
# the tree as it is passes, and a copy with one upward include (an engine file
# including a lib header), an unknown folder, or an engine header that the run
# driver (a client of ripples.h alone) reaches through an io header fails.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
REPO=$(cd "$HERE/.." && pwd)
pass=0
fail=0
check() { # NAME EXPECTED_EXIT(0|1) SRC_DIR
    "$REPO/tools/check-layers.sh" "$3" >"$tmp/out" 2>&1
    rc=$?
    if { [ "$2" -eq 0 ] && [ $rc -eq 0 ]; } || { [ "$2" -ne 0 ] && [ $rc -ne 0 ]; }; then
        pass=$((pass + 1))
    else
        echo "FAIL $1: exit $rc, expected $2"; cat "$tmp/out"
        fail=$((fail + 1))
    fi
}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check "the tree" 0 "$REPO/src"
mkdir -p "$tmp/t/include"
cp -R "$REPO/src" "$tmp/t/src"
cp "$REPO/include/ripples.h" "$tmp/t/include/"
check "the copy" 0 "$tmp/t/src"
printf '#include "run.h"\n' >>"$tmp/t/src/engine/lattice.c"
check "upward include" 1 "$tmp/t/src"
grep -q 'lattice.c (engine) includes run.h (lib)' "$tmp/out" && pass=$((pass + 1)) ||
    { echo "FAIL the message names the file and both layers"; cat "$tmp/out"; fail=$((fail + 1)); }
rm -rf "$tmp/t/src" && cp -R "$REPO/src" "$tmp/t/src" && mkdir "$tmp/t/src/misc"
check "unknown folder" 1 "$tmp/t/src"
rm -rf "$tmp/t/src" && cp -R "$REPO/src" "$tmp/t/src"
printf '#include "scheme.h"\n' >>"$tmp/t/src/io/snapshots.h"
check "API client reaches the engine" 1 "$tmp/t/src"
grep -q 'run_driver.c, a client of the public API (ripples.h), reaches engine header scheme.h (via snapshots.h)' "$tmp/out" &&
    pass=$((pass + 1)) ||
    { echo "FAIL the message names the client, the header and the includer"; cat "$tmp/out"; fail=$((fail + 1)); }
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
