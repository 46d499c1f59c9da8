#!/bin/sh
# tests/check.sh - the whole suite behind `make check`: the default build, the
# ASan+UBSan build, the parallel tests and the sampler's threads under TSan
# (clang + libomp), the float build (ripples-float) and the fuzzers
# (libFuzzer targets, random parameter runs); ends with one total line
# "N passed, N failed" and a non-zero exit on any failure.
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
run_tally() {  # run_tally CMD...: runs CMD into $log, prints and tallies it;
    # a non-zero exit that no failed test explains (a crash) counts as a failure
    "$@" >"$log" 2>&1
    rc=$?
    cat "$log"
    tally "$log"
    [ "$rc" -eq 0 ] || grep -q ' [1-9][0-9]* failed' "$log" || tf=$((tf + 1))
}
log=$(mktemp)
trap 'rm -f "$log"' EXIT
tests/run.sh build | tee "$log"; tally "$log"
RIPPLES_SANITIZED=1 tests/run.sh build-san | tee "$log"; tally "$log"
TSAN="halt_on_error=1 ignore_noninstrumented_modules=1"
for filter in parallel invariant; do
    echo "== build-tsan/test_model $filter (ThreadSanitizer)"
    run_tally env RIPPLES_SANITIZED=1 TSAN_OPTIONS="$TSAN" build-tsan/test_model "$filter"
done
# the sampler's worker thread against the driver's (observables.csv)
echo "== build-tsan/test_analysis sampler (ThreadSanitizer)"
run_tally env RIPPLES_SANITIZED=1 TSAN_OPTIONS="$TSAN" build-tsan/test_analysis sampler
# accuracy branch: the sync scheme's thread-count test under TSan as well
echo "== build-tsan/test_accuracy parallel (ThreadSanitizer)"
run_tally env RIPPLES_SANITIZED=1 TSAN_OPTIONS="$TSAN" build-tsan/test_accuracy parallel
# the reference's golden checksums once more with glibc's SSE2 expm1 forced
# (the default run above used the CPU's; docs/model.md, "Same results on
# another machine")
echo "== build/test_accuracy tanh_exact_bit_identical (glibc SSE2 expm1)"
run_tally env GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2 build/test_accuracy tanh_exact_bit_identical
# float pass (make float-tests built build-float and ./ripples-float): the
# invariants with their float tolerances (RIPPLES_SANITIZED=1 shortens the runs
# 10x, to keep this pass cheap), the float tests and the CLI smoke
for t in "build-float/test_model invariant" "build-float/test_float" "tests/float.sh ./ripples-float build/ripples"; do
    echo "== $t (float heights)"
    # shellcheck disable=SC2086
    run_tally env RIPPLES_SANITIZED=1 $t
done
# fuzzing (docs/testing.md, "Fuzzing"): each libFuzzer target for 20 s where
# clang links libFuzzer (make fuzz-maybe built them; "skipped" otherwise),
# then 60 s of random-parameter runs of the sanitizer build
echo "== tests/fuzz/run.sh 20 build-fuzz (libFuzzer, ASan+UBSan)"
run_tally tests/fuzz/run.sh 20 build-fuzz
echo "== tests/fuzz_runs.sh build-san/ripples 60 (random parameters, ASan+UBSan)"
run_tally tests/fuzz_runs.sh build-san/ripples 60
echo "== make check: default build, ASan+UBSan build, TSan parallel tests, SSE2 tanh, float build, fuzzers"
echo "$tp passed, $tf failed"
[ "$tf" -eq 0 ]
