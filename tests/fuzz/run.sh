#!/bin/sh
# tests/fuzz/run.sh SECONDS [BUILD] - runs each libFuzzer target of BUILD
# (default build-fuzz, made by `make fuzz-build`; one per tests/fuzz/fuzz_NAME.c,
# as the Makefile's FUZZ_TARGETS) for SECONDS of wall time
# over its seed corpus tests/fuzz/corpus/NAME with its dictionary
# tests/fuzz/NAME.dict, niced; new inputs go to a scratch folder (the
# corpus in the tree stays the small seed set plus the regression inputs),
# crashes, timeouts and leaks to BUILD/artifacts/NAME-*.  Prints one line per
# target (inputs tried, corpus, crashes) and "N passed, N failed"; a target
# that crashes fails.  Where clang cannot link libFuzzer it prints "skipped"
# and passes.  `tests/fuzz/run.sh --have-libfuzzer` only answers that
# question (exit 0: yes).
set -u
have_libfuzzer() {
    command -v clang >/dev/null 2>&1 || return 1
    d=$(mktemp -d)
    printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' >"$d/t.c"
    clang -fsanitize=fuzzer,address,undefined -o "$d/t" "$d/t.c" >/dev/null 2>&1
    rc=$?
    rm -rf "$d"
    return $rc
}
if [ "${1:-}" = "--have-libfuzzer" ]; then have_libfuzzer; exit $?; fi
secs=${1:-20}
build=${2:-build-fuzz}
here=$(cd "$(dirname "$0")" && pwd)
if ! have_libfuzzer; then
    echo "fuzz: skipped (no clang with libFuzzer)"
    echo "0 passed, 0 failed"
    exit 0
fi
# scratch files of the targets (fuzz_util.h) on tmpfs where there is one
[ -d /dev/shm ] && [ -z "${TMPDIR:-}" ] && export TMPDIR=/dev/shm
pass=0
fail=0
mkdir -p "$build/artifacts"
for src in "$here"/fuzz_*.c; do
    t=${src##*/fuzz_}
    t=${t%.c}
    bin=$build/fuzz_$t
    if [ ! -x "$bin" ]; then
        echo "FAIL fuzz_$t: $bin not built (make fuzz-build)"
        fail=$((fail + 1))
        continue
    fi
    scratch=$(mktemp -d)
    log=$(mktemp)
    # -timeout: an input running this long is a hang; -rss_limit_mb: an
    # allocation this big is a bug in a parser of small files
    nice -n 10 "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
        -dict="$here/$t.dict" -artifact_prefix="$build/artifacts/$t-" -print_final_stats=1 \
        "$scratch" "$here/corpus/$t" >"$log" 2>&1
    rc=$?
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    corp=$(grep -E '^#[0-9]+' "$log" | tail -n 1 | sed -E 's/.*corp: ([^ ]*).*/\1/')
    if [ $rc -eq 0 ]; then
        pass=$((pass + 1))
        echo "ok   fuzz_$t: ${runs:-?} inputs in $secs s, corpus ${corp:-?}, no crash"
    else
        fail=$((fail + 1))
        echo "FAIL fuzz_$t (exit $rc): ${runs:-?} inputs; reproduce with $bin $build/artifacts/$t-*"
        grep -E 'ERROR|fuzz property|runtime error|SUMMARY|artifact' "$log" | head -n 12
    fi
    rm -rf "$scratch" "$log"
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
