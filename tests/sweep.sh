#!/bin/bash
# tests/sweep.sh RIPPLES - end-to-end tests of `ripples sweep` on tiny lattices:
# rows and folders, resume after Ctrl-C without redoing finished runs, failed
# runs recorded, results independent of --jobs/threads, refused definitions,
# bad --grid specs, the GNU parallel path (--emit-jobs, --collect), --plot.
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
in_scratch_dir

# col FILE NAME: the column NAME of a CSV without quoted commas in it, header dropped
col() { awk -F, -v n="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == n) c = i; next } { print $c }' "$1"; }
# notime FILE: the CSV without its timing columns (they differ between any two runs)
notime() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i != "update_seconds" && $i != "rate" && $i != "wall_seconds") keep[i] = 1 }
             { s = ""; for (i = 1; i <= NF; i++) if (i in keep) s = s $i ","; print s }' "$1"
}

TINY="--set W=24 --set H=24 --set iters=2e4"

# --- help
"$R" sweep --help | grep -q -- '--emit-jobs' && ok help || bad help

# --- a small sweep: 2 x 2 x 2 seeds = 8 runs, their folders and rows
"$R" sweep --out s1 $TINY --grid delta=5,10 --grid eps=0:0.3:0.3 --seeds 2 --jobs 2 >s1.log 2>&1
rc=$?
[ $rc -eq 0 ] && ok sweep_exit0 || bad sweep_exit0 "exit $rc: $(cat s1.log)"
n=0
for i in 0 1 2 3 4 5 6 7; do [ -s s1/runs/000$i/summary.ini ] && n=$((n + 1)); done
[ $n -eq 8 ] && [ ! -e s1/runs/0008 ] && ok run_folders || bad run_folders "$(ls s1/runs)"
[ "$(wc -l <s1/results.csv)" -eq 9 ] && [ "$(col s1/results.csv status | sort -u)" = ok ] &&
    ok results_rows || bad results_rows "$(cat s1/results.csv)"
[ "$(col s1/results.csv delta | tr '\n' ' ')" = "5 5 5 5 10 10 10 10 " ] &&
    [ "$(col s1/results.csv eps | tr '\n' ' ')" = "0 0 0.3 0.3 0 0 0.3 0.3 " ] &&
    [ "$(col s1/results.csv seed | tr '\n' ' ')" = "1 2 1 2 1 2 1 2 " ] &&
    ok results_axes_order || bad results_axes_order "$(head -3 s1/results.csv)"
grep -q '^5,runs/0005,10,0,2$' s1/manifest.csv && ok manifest || bad manifest "$(cat s1/manifest.csv)"
grep -qE '^delta *= 10$' s1/runs/0005/params.ini && grep -qE '^eps *= 0$' s1/runs/0005/params.ini &&
    grep -qE '^seed *= 2$' s1/runs/0005/params.ini && ok run_params || bad run_params
# the sweep's run 5 is the same lattice as the run a person would start by hand
"$R" run $TINY --set delta=10 --set eps=0 --set seed=2 --frames 0 --threads 1 --out by_hand --quiet >/dev/null 2>&1
want=$(grep '^checksum' by_hand/summary.ini | awk '{print $3}')
got=$(col s1/results.csv checksum | sed -n 6p)
[ -n "$want" ] && [ "$got" = "$want" ] && ok same_as_by_hand || bad same_as_by_hand "$got vs $want"
[ -n "$(col s1/results.csv wavelength | head -n 1)" ] && [ -n "$(col s1/results.csv fit_a | head -n 1)" ] &&
    head -n 1 s1/results.csv | grep -q ',kinks,antikinks,' && ok measurements || bad measurements "$(head -2 s1/results.csv)"
grep -qE '^throughput: .* runs/min, .* iterations/s summed over runs' s1.log && ok throughput_line ||
    bad throughput_line "$(cat s1.log)"

# --- rerunning the same sweep redoes nothing
stamps() { for f in "$1"/runs/*/summary.ini; do stat -c '%n %i %y' "$f"; done; }
before=$(stamps s1)
"$R" sweep --out s1 $TINY --grid delta=5,10 --grid eps=0,0.3 --seeds 2 >s1b.log 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q '(0 ran now, 8 had finished before)' s1b.log && [ "$(stamps s1)" = "$before" ] &&
    ok rerun_skips_all || bad rerun_skips_all "exit $rc: $(cat s1b.log)"

# --- results do not depend on --jobs or the threads per run
"$R" sweep --out s2 $TINY --grid delta=5,10 --grid eps=0,0.3 --seeds 2 --jobs 1 --threads-per-run 2 --quiet >/dev/null 2>&1
[ "$(notime s1/results.csv)" = "$(notime s2/results.csv)" ] && [ -n "$(notime s2/results.csv)" ] &&
    ok jobs_independent || bad jobs_independent "$(diff <(notime s1/results.csv) <(notime s2/results.csv) | head -5)"

# --- a different definition into the same folder is refused; --force moves the old one aside
expect_fail changed_refused 2 "s1 holds a different sweep .*'delta = 5,10'.*'delta = 5,20'" \
    "$R" sweep --out s1 $TINY --grid delta=5,20 --grid eps=0,0.3 --seeds 2
[ "$(stamps s1)" = "$before" ] && ok changed_untouched || bad changed_untouched
"$R" sweep --out s1 $TINY --grid delta=5,20 --seeds 1 --force --quiet >/dev/null 2>&1
old=$(ls -d s1/old-* 2>/dev/null | head -n 1)
[ -n "$old" ] && [ "$(ls "$old"/runs/*/summary.ini | wc -l)" -eq 8 ] && [ "$(wc -l <s1/results.csv)" -eq 3 ] &&
    grep -q '^delta = 5,20$' s1/sweep.ini && ok force_moves_aside || bad force_moves_aside "$(ls s1 "$old")"
mkdir notasweep && touch notasweep/x
expect_fail not_a_sweep_folder 2 'notasweep exists and is not a sweep folder' "$R" sweep --out notasweep $TINY

# --- bad specs: clear messages, nothing written
expect_fail grid_backwards 2 "delta=5:1:1': step 1 does not lead from 5 to 1" "$R" sweep --out x --grid delta=5:1:1
expect_fail grid_zero_step 2 "step 0 does not lead" "$R" sweep --out x --grid delta=1:5:0
expect_fail grid_not_number 2 "delta = 'a' is not a finite number" "$R" sweep --out x --grid delta=1,a
expect_fail grid_unknown_key 2 "unknown key 'bogus'" "$R" sweep --out x --grid bogus=1,2
expect_fail grid_out_of_range 2 'D = 2 is out of range; valid range \[0, 2\)' "$R" sweep --out x --grid D=0:3:1
expect_fail grid_log_nonpositive 2 'log-spaced values need lo > 0' "$R" sweep --out x --grid delta=log:0:10:3
expect_fail grid_log_count 2 "N = '2.5' must be an integer" "$R" sweep --out x --grid delta=log:1:10:2.5
expect_fail grid_range_on_choice 2 "model = '0:1:1' is not one of" "$R" sweep --out x --grid model=0:1:1
expect_fail grid_seed_axis 2 'use --seeds N or --seed-list' "$R" sweep --out x --grid seed=1,2
expect_fail grid_duplicate_value 2 'value 1 appears twice' "$R" sweep --out x --grid delta=1,1.0
expect_fail grid_duplicate_axis 2 'delta is already an axis' "$R" sweep --out x --grid delta=1 --grid delta=2
expect_fail grid_no_spec 2 'expected KEY=SPEC' "$R" sweep --out x --grid delta
expect_fail grid_empty_value 2 'empty value' "$R" sweep --out x --grid eps=0,,1
expect_fail set_bad 2 "unknown key 'nope'" "$R" sweep --out x --set nope=1
expect_fail seeds_zero 2 "seeds 0 is out of range" "$R" sweep --out x --seeds 0
expect_fail seed_list_bad 2 "seed = 'x' is not" "$R" sweep --out x --seed-list 1,x
expect_fail no_out 2 '--out DIR is required' "$R" sweep --grid delta=1
expect_fail combination_checked_first 2 'run 1 \(H=3 seed=1\): the coloured scheme needs H >= 4' \
    "$R" sweep --out x --set W=8 --grid H=8,3
expect_fail collect_with_grid 2 'reads the definition from' "$R" sweep --collect s1 --grid delta=1
[ ! -e x ] && ok bad_input_writes_nothing || bad bad_input_writes_nothing "$(ls x)"
"$R" sweep --out lg --grid W=log:10:1000:5 --grid eps=lin:0:1:3 --emit-jobs lg.txt --quiet
[ "$(col lg/manifest.csv W | sort -un | tr '\n' ' ')" = "10 32 100 316 1000 " ] &&
    [ "$(col lg/manifest.csv eps | sort -u | tr '\n' ' ')" = "0 0.5 1 " ] && [ "$(wc -l <lg.txt)" -eq 15 ] &&
    ok log_lin_values || bad log_lin_values "$(cat lg/manifest.csv)"
# many values: rounding merges 5000 into 398 distinct W in order, and a
# duplicate is still found after the value index has grown
"$R" sweep --out mv --grid W=lin:3:400:5000 --emit-jobs mv.txt --quiet
[ "$(wc -l <mv.txt)" -eq 398 ] && [ "$(col mv/manifest.csv W | head -n 1)" = 3 ] &&
    [ "$(col mv/manifest.csv W | tail -n 1)" = 400 ] && col mv/manifest.csv W | sort -c -n &&
    [ "$(col mv/manifest.csv W | sort -u | wc -l)" -eq 398 ] &&
    ok many_values_dedup || bad many_values_dedup "$(wc -l <mv.txt) runs"
long=$(seq 1 300 | tr '\n' ',')150
expect_fail many_values_duplicate 2 'value 150 appears twice' "$R" sweep --out x --grid delta=$long
"$R" sweep --out st --grid eps=0:0.3:0.1 --emit-jobs st.txt --quiet
[ "$(col st/manifest.csv eps | tr '\n' ' ')" = "0 0.1 0.2 0.3 " ] && ok step_includes_hi || bad step_includes_hi "$(cat st/manifest.csv)"

# --- a run that blows up is recorded and reported; the others complete
"$R" sweep --out bl $TINY --grid max_topples=1,1e9 --grid delta=5,10 --jobs 2 >bl.out 2>bl.err
rc=$?
[ $rc -eq 1 ] && grep -q 'run 0 blew up (exit 3)' bl.err && grep -q '2 ok, 0 failed, 2 blowup' bl.out &&
    ok blowup_reported || bad blowup_reported "exit $rc: $(cat bl.out bl.err)"
[ "$(col bl/results.csv status | tr '\n' ' ')" = "blowup blowup ok ok " ] &&
    [ "$(col bl/results.csv exit_code | tr '\n' ' ')" = "3 3 0 0 " ] &&
    col bl/results.csv error | head -n 1 | grep -q 'exceeded max_topples = 1' &&
    ok blowup_recorded || bad blowup_recorded "$(cat bl/results.csv)"

# --- Ctrl-C: stop, keep what finished, exit 130; the rerun does only the rest
"$R" sweep --out ic $TINY --set iters=1e5 --seeds 12 --jobs 1 --threads-per-run 1 >ic.log 2>&1 &
pid=$!
for _ in $(seq 600); do [ -e ic/runs/0000/summary.ini ] && break; sleep 0.05; done
kill -INT $pid
wait $pid
rc=$?
nd=$(ls ic/runs/*/summary.ini 2>/dev/null | wc -l)
[ $rc -eq 130 ] && [ "$nd" -ge 1 ] && [ "$nd" -lt 12 ] && grep -q 'interrupted; rerun' ic.log &&
    [ "$(wc -l <ic/results.csv)" -eq 13 ] && col ic/results.csv status | grep -qE 'interrupted|pending' &&
    ok interrupt_stops || bad interrupt_stops "exit $rc, $nd done: $(cat ic.log)"
before=$(stamps ic)
"$R" sweep --out ic $TINY --set iters=1e5 --seeds 12 --jobs 2 >ic2.log 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q "($((12 - nd)) ran now, $nd had finished before)" ic2.log &&
    [ "$(col ic/results.csv status | sort -u)" = ok ] && [ "$(stamps ic | head -n "$nd")" = "$before" ] &&
    ! ls ic/runs | grep -q part && ok resume_completes || bad resume_completes "exit $rc: $(cat ic2.log)"

# --- the GNU parallel path: --emit-jobs, parallel, --collect gives the direct sweep's results
if command -v parallel >/dev/null 2>&1; then
    "$R" sweep --out gp $TINY --grid max_topples=1,1e9 --grid delta=5,10 --emit-jobs gp.txt --quiet
    [ "$(wc -l <gp.txt)" -eq 4 ] && grep -q -- "--job-index 3 " gp.txt && [ ! -e gp/runs/0000 ] &&
        ok emit_jobs || bad emit_jobs "$(cat gp.txt)"
    parallel --will-cite --jobs 2 <gp.txt >gp.log 2>&1
    prc=$?
    "$R" sweep --collect gp --quiet
    crc=$?
    [ $prc -eq 2 ] && [ $crc -eq 1 ] && [ "$(notime gp/results.csv)" = "$(notime bl/results.csv)" ] &&
        ok parallel_collect_same || bad parallel_collect_same "parallel $prc, collect $crc: $(diff <(notime gp/results.csv) <(notime bl/results.csv) | head)"
    out=$("$R" sweep --out gp --job-index 2)
    [ $? -eq 0 ] && echo "$out" | grep -q 'had finished; nothing to do' && ok job_index_done || bad job_index_done "$out"
    "$R" sweep --out gp --job-index 0 >/dev/null 2>&1
    [ $? -eq 3 ] && ok job_index_exit_code || bad job_index_exit_code
    expect_fail job_index_range 2 'gp has runs 0 to 3' "$R" sweep --out gp --job-index 4
else
    echo "skip parallel_collect_same (GNU parallel not installed: apt-get install parallel)"
fi

# --- plots: a PNG per --plot, from a sweep or from --collect; bad specs refused
if "$R" sweep --collect s2 --plot wavelength:delta:eps --plot relief:delta >pl.log 2>&1; then
    png=s2/plot-wavelength-vs-delta-by-eps.png
    [ "$(head -c 8 "$png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] &&
        [ "$(od -An -tu1 -j16 -N8 "$png" | tr -s ' ' | sed 's/^ //')" = "0 0 3 32 0 0 2 48" ] &&
        [ -s s2/plot-relief-vs-delta.png ] && grep -q "plot: $png" pl.log &&
        ok plot_png || bad plot_png "$(cat pl.log)"
else
    bad plot_png "$(cat pl.log)"
fi
expect_fail plot_unknown_column 2 "no column 'nope' in results.csv" "$R" sweep --collect s2 --plot nope:delta
# a typo in --plot stops the sweep before its first run, every bad name reported
"$R" sweep --out pt $TINY --grid delta=5,10 --plot wavelenght:delta --plot relief:dleta >pt.log 2>&1
rc=$?
[ $rc -eq 2 ] && [ ! -e pt ] && grep -q "no column 'wavelenght' in results.csv (did you mean 'wavelength'?)" pt.log &&
    grep -q "no column 'dleta' in results.csv (did you mean 'delta'?)" pt.log &&
    ok plot_typo_before_runs || bad plot_typo_before_runs "exit $rc: $(cat pt.log; ls pt 2>&1)"
# every bad --set and --grid value of one sweep is reported at once
"$R" sweep --out ae --set D=9 --set W=1 --grid eps=a,b --grid bogus=1 >ae.log 2>&1
rc=$?
[ $rc -eq 2 ] && [ ! -e ae ] && [ "$(grep -c '^ripples sweep: ' ae.log)" -eq 4 ] && ok sweep_all_errors_at_once ||
    bad sweep_all_errors_at_once "exit $rc: $(cat ae.log)"
# the sync warning at a run's start is not taken for its error
"$R" sweep --out sw8 --set W=24 --set H=24 --set iters=2e5 --set model=no --set scheme=sync --grid D=0.7,0.8 --quiet >sw8.log 2>&1
rc=$?
[ $rc -eq 1 ] && grep -q 'warning: scheme = sync' sw8/runs/0001.log && col sw8/results.csv error | sed -n 2p | grep -q 'runaway relief' &&
    ok warning_not_error || bad warning_not_error "exit $rc: $(cat sw8.log; col sw8/results.csv error)"
# a swept key and the seed are columns too
"$R" sweep --out pk $TINY --grid bands=2,4 --seeds 2 --plot relief:bands --plot relief:seed --quiet >pk.log 2>&1 &&
    [ -s pk/plot-relief-vs-bands.png ] && ok plot_swept_key || bad plot_swept_key "$(cat pk.log)"
expect_fail plot_bad_spec 2 "--plot 'wavelength': expected Y:X" "$R" sweep --collect s2 --plot wavelength
expect_fail plot_no_paths 2 "expected Y:X" "$R" sweep --collect s2 --plot ../x:delta

# --- a run folder deleted by hand: pending in --collect, redone (alone) by a rerun;
#     a long axis (2000 values) is read back from sweep.ini (--collect exits 1: all pending)
"$R" sweep --out del --set W=16 --set H=16 --set iters=1000 --grid delta=1,2,3 --quiet >/dev/null 2>&1
rm -rf del/runs/0001
"$R" sweep --collect del --quiet >/dev/null 2>&1
grep -q '^1,runs/0001,.*,pending,,run folder missing' del/results.csv && ok deleted_run_pending ||
    bad deleted_run_pending "$(sed -n 3p del/results.csv)"
"$R" sweep --out del --set W=16 --set H=16 --set iters=1000 --grid delta=1,2,3 >del.log 2>&1 &&
    grep -q '(1 ran now, 2 had finished before)' del.log && [ -s del/runs/0001/summary.ini ] &&
    ok deleted_run_redone || bad deleted_run_redone "$(cat del.log)"
"$R" sweep --out long --set W=8 --set H=8 --set iters=0 --grid delta=1:2000:1 --emit-jobs long.txt >/dev/null 2>&1 &&
    { "$R" sweep --collect long --quiet; [ $? -eq 1 ]; } && [ "$(tail -n +2 long/results.csv | wc -l)" -eq 2000 ] &&
    ok long_axis_read_back || bad long_axis_read_back

# --- two --force moves within one second keep both earlier sweeps
"$R" sweep --out ff --set W=8 --set H=8 --set iters=0 --grid delta=1 --quiet >/dev/null 2>&1
"$R" sweep --out ff --set W=8 --set H=8 --set iters=0 --grid delta=2 --force --quiet >/dev/null 2>&1 &&
    "$R" sweep --out ff --set W=8 --set H=8 --set iters=0 --grid delta=3 --force --quiet >/dev/null 2>&1 &&
    [ "$(ls -d ff/old-* | wc -l)" -eq 2 ] && ok force_twice_keeps_both || bad force_twice_keeps_both "$(ls ff)"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
