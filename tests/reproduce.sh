#!/bin/bash
# tests/reproduce.sh RIPPLES - `ripples reproduce` end to end on tiny lattices:
# the table and its files, every verdict from the rule's vocabulary, resume
# without redoing runs, --set reaching every run, the scene files all valid,
# and bad input refused.  What the verdicts are is not tested here (the
# tiny lattices are no reproduction); that the command works is.
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
SCENES="$HERE/../data/paper"
. "$HERE/lib.sh"
in_scratch_dir

TINY="--set W=32 --set H=32 --set iters=1e5 --scenes $SCENES --jobs 2"

# --- help lists the 13 claims
"$R" reproduce --help >help.txt && [ "$(grep -cE '^ +[0-9]+  ' help.txt)" -eq 13 ] &&
    ok help || bad help "$(cat help.txt)"

# --- every scene file is a valid run configuration
n=0
for f in "$SCENES"/*.ini; do
    "$R" run --config "$f" --iters 0 --frames 0 --quiet --out "chk$n" >/dev/null 2>&1 || bad "scene $f"
    n=$((n + 1))
done
[ "$n" -eq 13 ] && ok scenes_valid || bad scenes_valid "$n scene files"

# --- a quick table of three claims (a scan, a threshold, a time series)
"$R" reproduce --quick --only 1,3,8 $TINY --set flux=E --out r1 >r1.out 2>r1.err
rc=$?
[ $rc -eq 0 ] && ok exit0 || bad exit0 "exit $rc: $(tail -5 r1.err)"
[ -s r1/reproduction.md ] && [ -s r1/reproduction.csv ] && ok report_files || bad report_files
[ "$(tail -n +2 r1/reproduction.csv | cut -d, -f1 | tr '\n' ' ')" = "1 3 8 " ] &&
    ok report_rows || bad report_rows "$(cat r1/reproduction.csv)"
v=$(tail -n +2 r1/reproduction.csv | cut -d, -f2 | grep -cvE '^(reproduced|partly|not reproduced)$')
[ "$v" -eq 0 ] && ok verdicts || bad verdicts "$(cat r1/reproduction.csv)"
grep -qE '^\| 3 \| .*\[(yes|no)\].* \| (reproduced|partly|not reproduced) \|$' r1/reproduction.md &&
    ok md_row || bad md_row "$(cat r1/reproduction.md)"
grep -q 'reproduce --quick --set W=32' r1/reproduction.md && ok md_command || bad md_command
grep -qE '^score: ' r1.out && ok score_line || bad score_line "$(cat r1.out)"
# the scan ran its five points, and --set reached every run
[ "$(ls -d r1/c03/runs/0* | grep -vc '\.')" -eq 5 ] && ok scan_points || bad scan_points "$(ls r1/c03/runs)"
[ "$(grep -lE '^flux *= E$' r1/c0*/runs/*/params.ini | wc -l)" -eq "$(ls r1/c0*/runs/*/params.ini | wc -l)" ] &&
    grep -qE '^W *= 32$' r1/c03/runs/0000/params.ini && ok set_reaches_runs || bad set_reaches_runs

# --- rerun: resumes, nothing redone, the same table
stamp=$(stat -c %Y r1/c03/runs/0000/summary.ini)
cp r1/reproduction.csv first.csv
sleep 1
"$R" reproduce --quick --only 1,3,8 $TINY --set flux=E --out r1 >/dev/null 2>&1 && ok rerun ||
    bad rerun
[ "$(stat -c %Y r1/c03/runs/0000/summary.ini)" = "$stamp" ] && ok resume_no_redo || bad resume_no_redo
cmp -s first.csv r1/reproduction.csv && ok resume_same_table || bad resume_same_table

# --- another definition into the same folder is refused; --force moves it aside
expect_fail other_def_refused 2 'force' "$R" reproduce --quick --only 3 $TINY --set flux=A --out r1
"$R" reproduce --quick --only 3 $TINY --set flux=A --out r1 --force >/dev/null 2>&1 &&
    ls -d r1/c03/old-* >/dev/null 2>&1 && ok force_moves_aside || bad force_moves_aside

# --- bad input
expect_fail bad_only 2 'not a claim id' "$R" reproduce --only 99
expect_fail bad_only_text 2 'not a claim id' "$R" reproduce --only 3,x
expect_fail bad_key 2 'unknown key' "$R" reproduce --set nokey=1
expect_fail bad_flux 2 'flux' "$R" reproduce --set flux=Z
expect_fail bad_jobs 2 'jobs' "$R" reproduce --jobs 0
expect_fail bad_option 2 'unknown option' "$R" reproduce --frobnicate
expect_fail no_scenes 2 'scene files' "$R" reproduce --scenes /nonexistent --only 3

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
