#!/bin/bash
# tests/stability.sh RIPPLES - provokes each documented failure of the speed
# options (docs/speed-vs-accuracy.md) and checks the engine stops with exit 3,
# a clear message and the last lattice, never a hang or a silent wrong answer;
# and that `ripples bench --accuracy` writes its CSV and chart.
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(realpath "$(dirname "$0")")
. "$HERE/lib.sh"
in_scratch_dir

SYNC="run --quiet --set model=no --set scheme=sync --size 48x48 --iters 2e6 --frames 0"

# --- the sync scheme's creep limit D = 3/4: below it runs, above it runs away
"$R" $SYNC --set D=0.70 --out below >/dev/null 2>below.err && ok sync_D070_runs || bad sync_D070_runs "$(cat below.err)"
expect_fail sync_D080_runaway_exit3 3 'runaway relief .* scheme=sync needs D <= 0.75' "$R" $SYNC --set D=0.80 --out above
[ -s above.part/last.npy ] && [ ! -e above ] && ok sync_runaway_keeps_last || bad sync_runaway_keeps_last

# --- sync: the cascade bound holds in its whole-lattice relaxation too
expect_fail sync_cascade_exit3 3 'relaxation after the sync step .* exceeded max_topples = 100000' \
    "$R" run --quiet --set scheme=sync --set theta_r=3 --set max_topples=1e5 --set q0=3 --size 32x32 --iters 1e5 --out casc

# --- sync is thread-count independent end to end
"$R" run --quiet --set scheme=sync --size 40x32 --iters 2e5 --threads 1 --frames 0 --out t1 >/dev/null 2>&1
"$R" run --quiet --set scheme=sync --size 40x32 --iters 2e5 --threads 2 --frames 0 --out t2 >/dev/null 2>&1
c1=$(grep '^checksum' t1/summary.ini 2>/dev/null | awk '{print $3}')
c2=$(grep '^checksum' t2/summary.ini 2>/dev/null | awk '{print $3}')
[ -n "$c1" ] && [ "$c1" = "$c2" ] && ok sync_threads_cli || bad sync_threads_cli "1 thread '$c1', 2 threads '$c2'"
grep -qE '^scheme += sync' t1/params.ini && grep -qE '^tanh += fast' t1/params.ini && ok params_record_scheme_tanh \
    || bad params_record_scheme_tanh "$(cat t1/params.ini 2>/dev/null)"

# --- bad values of the new keys
expect_fail bad_tanh_value 2 "tanh = 'approx' is not one of exact\|fast" "$R" run --set tanh=approx --out x
expect_fail bad_scheme_value 2 "scheme = 'async' is not one of serial\|coloured\|sync" "$R" run --set scheme=async --out x

# --- bench --accuracy: a tiny ensemble runs every method (26 rows: 11 NO + 15 SCA)
#     and writes CSV and chart
if "$R" bench --accuracy --quick --seeds 2 --size 16 --iters-scale 0.2 --csv acc/a.csv --png acc/a.png >acc.log 2>&1; then
    ok bench_accuracy_runs; else bad bench_accuracy_runs "$(tail -n 20 acc.log)"; fi
rows=$(grep -cE '^(no|sca),' acc/a.csv 2>/dev/null)
okrows=$(grep -cE '^(no|sca),.*,ok,' acc/a.csv 2>/dev/null)
[ "${rows:-0}" -eq 26 ] && [ "$okrows" -eq 26 ] && ok bench_accuracy_csv_rows || bad bench_accuracy_csv_rows "rows $rows ok $okrows"
hdr=$(grep -E '^model,' acc/a.csv | awk -F, '{print NF}')
bad_width=$(grep -E '^(no|sca),' acc/a.csv | awk -F, -v n="$hdr" 'NF != n' | wc -l)
[ "$bad_width" -eq 0 ] && ok bench_accuracy_csv_columns || bad bench_accuracy_csv_columns "$bad_width rows differ from $hdr columns"
head -c 8 acc/a.png 2>/dev/null | od -An -c | grep -q 'P   N   G' && ok bench_accuracy_png || bad bench_accuracy_png
expect_fail bench_accuracy_bad_option 2 "unknown option '--bogus'" "$R" bench --accuracy --bogus

# --- bench --accuracy --compare: a float CSV scored against a double one (needs
# ./ripples-float from `make float`; skipped without it)
RF=${RIPPLES_FLOAT_BIN:-$HERE/../ripples-float}
if [ -x "$RF" ]; then
    QA="bench --accuracy --quick --seeds 2 --size 16 --iters-scale 0.2"
    "$R" $QA --csv cmp/d.csv --png cmp/d.png >cmp.log 2>&1
    "$RF" $QA --csv cmp/f.csv --png cmp/f.png >>cmp.log 2>&1
    if "$R" bench --accuracy --compare cmp/d.csv cmp/f.csv --csv cmp/c.csv --png cmp/c.png \
        >cmp.out 2>&1; then ok compare_runs; else bad compare_runs "$(tail -n 20 cmp.log cmp.out)"; fi
    nf=$(grep -cE '^(no|sca),.*,ok,' cmp/f.csv 2>/dev/null)
    nc=$(grep -cE '^(no|sca),.*,ok,' cmp/c.csv 2>/dev/null)
    # every float row is scored (tau=1e-12 is below the float floor: left out)
    [ "${nf:-0}" -eq 25 ] && [ "$nc" -eq "$nf" ] && grep -q '^# compare: ' cmp/c.csv \
        && grep -q 'float heights' cmp/c.csv && ok compare_csv_rows || bad compare_csv_rows "f $nf c $nc"
    # the z of a compared row is recomputed from the two CSVs' means and se
    zc=$(awk -F, '$1 == "no" && $2 == "serial other seeds" {print $29}' cmp/c.csv)
    zr=$(awk -F, 'NR == FNR && $1 == "no" && $2 == "serial (reference)" {m = $35; s = $36}
                  NR != FNR && $1 == "no" && $2 == "serial other seeds" {
                      printf "%.4f", ($35 - m) / sqrt(s * s + $36 * $36) }' cmp/d.csv cmp/f.csv)
    [ -n "$zc" ] && awk -v a="$zc" -v b="$zr" 'BEGIN { d = a - b; exit !(d < 1e-3 && d > -1e-3) }' \
        && ok compare_z_relief || bad compare_z_relief "csv z '$zc', recomputed '$zr'"
    head -c 8 cmp/c.png 2>/dev/null | od -An -c | grep -q 'P   N   G' && ok compare_png || bad compare_png
else
    echo "skip compare tests: $RF not built (make float)"
fi
expect_fail compare_needs_two 2 "--compare needs two CSV paths" "$R" bench --accuracy --compare only.csv

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
