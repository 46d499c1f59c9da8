#!/bin/sh
# tests/run.sh BUILD_DIR - runs every test program of one build and sums their
# "N passed, N failed" lines into one closing line; exits non-zero on failure.
set -u
build=${1:-build}
# Barrier waits sleep instead of spin: results do not depend on it, and on a
# shared machine spinning threads can slow the coloured tests 100x
# (docs/performance.md, "On a busy machine").
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
total_p=0
total_f=0
for t in "$build/test_model" "$build/test_stats" "$build/test_io" "$build/test_analysis" "$build/test_fit" "$build/test_render" "$build/test_capture" "$build/test_crests" "$build/test_crests_window" "$build/test_crests_row" "$build/test_plot" "$build/test_accuracy" "$build/test_lib" "$build/test_reference" "$build/test_cli" "tests/cli.sh $build/ripples" "tests/restart.sh $build/ripples" "tests/install.sh $build" "tests/python.sh $build" "tests/sweep.sh $build/ripples" "tests/reliability.sh $build/ripples" "tests/reproduce.sh $build/ripples" "tests/stability.sh $build/ripples" "tests/docs.sh $build" "tests/layers.sh" "tests/slurm.sh $build/ripples"; do
    echo "== $t"
    log=$(mktemp)
    t0=$(date +%s)
    # shellcheck disable=SC2086
    $t >"$log" 2>&1
    rc=$?
    cat "$log"
    echo "-- $t: $(( $(date +%s) - t0 )) s"   # wall time, to keep the suite short
    line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    rm -f "$log"
    if [ -z "$line" ]; then
        echo "!! $t ended without a summary (exit $rc)"
        total_f=$((total_f + 1))
        continue
    fi
    p=$(echo "$line" | sed -E 's/^([0-9]+) passed.*/\1/')
    f=$(echo "$line" | sed -E 's/.* ([0-9]+) failed.*/\1/')
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
    total_p=$((total_p + p))
    total_f=$((total_f + f))
done
echo "== all tests of $build"
echo "$total_p passed, $total_f failed"
[ "$total_f" -eq 0 ]
