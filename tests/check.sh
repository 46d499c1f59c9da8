#!/bin/sh
# tests/check.sh - the whole suite behind `make check`: the default build, the
# ASan+UBSan build, the parallel tests under TSan (clang + libomp) and the
# float build (ripples-float); ends
# with one total line "N passed, N failed" and a non-zero exit on any failure.
# The builds are made by the Makefile before this runs.
set -u
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"  # as tests/run.sh
tp=0
tf=0
tally() {  # tally LOGFILE: adds the last summary line of LOGFILE
    line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$1" | tail -n 1)
    if [ -z "$line" ]; then tf=$((tf + 1)); return; fi
    tp=$((tp + $(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')))
    tf=$((tf + $(echo "$line" | sed -E 's/.* ([0-9]+) failed.*/\1/')))
}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
tests/run.sh build | tee "$log"; tally "$log"
RIPPLES_SANITIZED=1 tests/run.sh build-san | tee "$log"; tally "$log"
for filter in parallel invariant; do
    echo "== build-tsan/test_model $filter (ThreadSanitizer)"
    RIPPLES_SANITIZED=1 TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
        build-tsan/test_model "$filter" >"$log" 2>&1
    rc=$?
    cat "$log"
    tally "$log"
    [ "$rc" -eq 0 ] || grep -q ' [1-9][0-9]* failed' "$log" || tf=$((tf + 1))
done
# accuracy branch: the sync scheme's thread-count test under TSan as well
echo "== build-tsan/test_accuracy parallel (ThreadSanitizer)"
RIPPLES_SANITIZED=1 TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1" \
    build-tsan/test_accuracy parallel >"$log" 2>&1
rc=$?
cat "$log"
tally "$log"
[ "$rc" -eq 0 ] || grep -q ' [1-9][0-9]* failed' "$log" || tf=$((tf + 1))
# float pass (make float-tests built build-float and ./ripples-float): the
# invariants with their float tolerances (RIPPLES_SANITIZED=1 shortens the runs
# 10x, to keep this pass cheap), the float tests and the CLI smoke
for t in "build-float/test_model invariant" "build-float/test_float" "tests/float.sh ./ripples-float build/ripples"; do
    echo "== $t (float heights)"
    # shellcheck disable=SC2086
    RIPPLES_SANITIZED=1 $t >"$log" 2>&1
    rc=$?
    cat "$log"
    tally "$log"
    [ "$rc" -eq 0 ] || grep -q ' [1-9][0-9]* failed' "$log" || tf=$((tf + 1))
done
echo "== make check: default build, ASan+UBSan build, TSan parallel tests, float build"
echo "$tp passed, $tf failed"
[ "$tf" -eq 0 ]
