#!/bin/bash
# tests/fuzz_runs.sh RIPPLES [SECONDS] [SEED] - a random-parameter run fuzzer:
# for SECONDS (default 60) of wall time, tiny runs of RIPPLES (the sanitizer
# build in make check) with the boundary values of every key: NaN, inf, hex
# and other malformed numbers, 0, the ends of each range, huge h0, noise and
# q0, theta_r near 0 and 90, every scheme, order, reading and tanh.  Each run
# must end within 10 s with exit 0, 2 or 3 and, for 2 and 3, a message on
# stderr; a run that is still going at 10 s is sent SIGINT and must then
# stop within 2 s with exit 130 (a long run is no bug, a deaf one is).  An
# exit-0 run must have written only finite results: series.csv, final.npy
# (ripples analyze reads it: its reader refuses non-finite values) and
# summary.ini, where `nan` is allowed only for a measurement that could not
# be made (docs/fits.md: a fit that fails prints nan; the drift of a run
# shorter than its lag).  A failure prints the command line to rerun it.
# SEED (default: from the clock, printed) replays a session.
set -u
R=$(realpath "${1:-./ripples}")
SECONDS_BUDGET=${2:-60}
SEED=${3:-$(( $(date +%s) % 32768 ))}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
in_scratch_dir
export OMP_WAIT_POLICY=passive
RANDOM=$SEED
echo "fuzz_runs: seed $SEED, $SECONDS_BUDGET s"

# pick WORD...: one of the words, at random
pick() { local a=("$@"); echo "${a[$((RANDOM % ${#a[@]}))]}"; }

# Values every numeric key is tried with now and then: not numbers at all.
WILD="nan inf -inf 0x10 1e400 -0 1e-400 '' 1.5e 18446744073709551616"
# Per key: its boundary values (range ends and a step inside, the defaults'
# neighbourhood, the huge and tiny values the issue names).
declare -A V=(
    [model]="no sca"
    [iters]="0 1 2 7 64 300 1e3"
    [delta]="0 1e-300 0.5 12.5 33 1e6"
    [eps]="0 0.3 2 1e6"
    [D]="0 1e-300 0.4 0.75 1 1.999999 2"
    [theta_r]="0 1e-300 1e-9 0.001 1 37 89.9 89.999999 90"
    [flux]="A B C E F"
    [q0]="0 1e-300 0.3 1 1e3 1e6"
    [tau]="0 1e-300 1e-9 1e-6 1 1e6"
    [h0]="-1e12 -1 0 1e6 1e12"
    [noise]="0 1e-300 0.01 1 1e6 1e12"
    [seed]="0 1 18446744073709551615"
    [scheme]="serial coloured sync"
    [order]="fifo lifo"
    [tanh]="exact fast"
    [threads]="1 2"
    [bands]="0 2 4 7 65535"
    [phase_len]="0 1 16 1e12"
    [shift]="0 1"
    [max_topples]="1 10 1e3 1e6 1e8"
    [max_iter_seconds]="0.2 1 2"
    [series_every]="0 1 3 9.2e18"
    [frames]="0 1 2 3"
    [frame_every]="0 1 50"
    [frame_log]="0 1"
    [frame_scale]="run frame"
    [vmin]="-1e12 0 1"
    [vmax]="0 1 1e12"
    [zoom]="0 1 64"
    [shade]="0 1"
    [observe_every]="0 1 10"
    [speed_lag]="0 1 1e6"
    [track_every]="0 1 20"
    [track_grace]="0 2 1000"
    [capture]="0 1 3"
    [capture_defects]="0 1"
    [capture_every]="0 1 7"
    [capture_from]="0 5 9.2e18"
    [capture_before]="0 1 4"
    [capture_after]="0 1 4"
    [capture_rows]="0 1 3 65535"
)
KEYS=("${!V[@]}")
# summary.ini keys that print nan when their measurement cannot be made
# (analyze.c and sampler.c print these as nan; docs/fits.md, docs/observables.md)
NAN_OK='^(fit_[a-z_]*|linear_[a-z_]*|ripple_speed[a-z_]*|defect_[a-z_]*|crest_[a-z_]*|branch_length|orientation[a-z_]*|kinks|antikinks|sigma|sigma_sd)$'

runs=0 stopped=0
declare -A CODES=()
t_start=$(date +%s)
while [ $(( $(date +%s) - t_start )) -lt "$SECONDS_BUDGET" ]; do
    runs=$((runs + 1))
    args=(run --quiet --out r --size "$(pick 3 4 5 7 8 16 24)x$(pick 3 4 5 8 13 16 24)"
          --iters "$(pick 0 1 10 100 300)" --set "max_iter_seconds=$(pick 0.2 1 2)")
    nk=$((1 + RANDOM % 6))
    for _ in $(seq $nk); do
        k=${KEYS[$((RANDOM % ${#KEYS[@]}))]}
        # shellcheck disable=SC2086
        if [ $((RANDOM % 12)) -eq 0 ]; then v=$(pick $WILD); else v=$(pick ${V[$k]}); fi
        [ "$v" = "''" ] && v=""
        args+=(--set "$k=$v")
    done
    rm -rf r r.part r.lock
    "$R" "${args[@]}" >out.log 2>err.log &
    pid=$!
    rc=""
    for _ in $(seq 200); do  # 10 s in 50 ms steps
        if ! kill -0 $pid 2>/dev/null; then break; fi
        sleep 0.05
    done
    if kill -0 $pid 2>/dev/null; then
        kill -INT $pid
        for _ in $(seq 40); do kill -0 $pid 2>/dev/null || break; sleep 0.05; done
        if kill -0 $pid 2>/dev/null; then
            kill -KILL $pid
            wait $pid
            bad "run_$runs" "no stop 2 s after SIGINT (running for 10 s): $R ${args[*]}"
            continue
        fi
        wait $pid
        rc=$?
        stopped=$((stopped + 1))
        if [ $rc -ne 130 ] || [ ! -s r.part/last.npy ]; then
            bad "run_$runs" "SIGINT after 10 s gave exit $rc: $R ${args[*]}: $(cat err.log)"
        fi
        continue
    fi
    wait $pid
    rc=$?
    CODES[$rc]=$(( ${CODES[$rc]:-0} + 1 ))
    why=""
    case $rc in
        0)
            if [ ! -s r/summary.ini ] || [ ! -s r/final.npy ] || [ ! -s r/series.csv ]; then why="missing outputs"
            elif grep -qiE '(^|,)[+-]?(nan|inf)' r/series.csv; then why="non-finite series.csv: $(grep -iE 'nan|inf' r/series.csv | head -n 2)"
            elif ! "$R" analyze r/final.npy >/dev/null 2>an.log; then why="final.npy unreadable: $(cat an.log)"
            else
                badkeys=$(awk -F' = ' -v ok="$NAN_OK" 'tolower($2) ~ /^[+-]?inf/ || (tolower($2) ~ /^[+-]?nan/ && $1 !~ ok) { print $1 "=" $2 }' r/summary.ini)
                [ -n "$badkeys" ] && why="non-finite summary.ini: $badkeys"
            fi ;;
        2|3)
            grep -qE '^ripples( [a-z]+)?: .{10,}' err.log || why="no message: $(cat err.log)" ;;
        *)
            why="exit $rc: $(tail -n 5 err.log)" ;;
    esac
    if [ -n "$why" ]; then bad "run_$runs" "$why
    rerun: $R ${args[*]}"; fi
done
summary=""
for c in "${!CODES[@]}"; do summary="$summary exit $c: ${CODES[$c]},"; done
echo "fuzz_runs: $runs runs in $(( $(date +%s) - t_start )) s (seed $SEED):$summary stopped after 10 s: $stopped"
[ "$fail" -eq 0 ] && ok "fuzz_runs_${runs}_runs" || true
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
