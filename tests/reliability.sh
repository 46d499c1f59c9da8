#!/bin/bash
# tests/reliability.sh RIPPLES - one writer per folder (two runs, two sweeps,
# two --force started together), prompt stops (SIGINT/SIGTERM inside
# avalanches that never end, inside the initial relaxation), the wall-time
# bound of a cascade, and bad values that were once taken or crashed: hex
# numbers, NaN/inf/huge render options, frame_log with 0 iterations, a
# lattice larger than the memory (issue 16).  Under the sanitizer build
# (tests/run.sh build-san) the float-to-int and 0/0 cases trip UBSan if the
# guards are gone.
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
in_scratch_dir
export OMP_WAIT_POLICY=passive

# elapsed T0: seconds since T0 (date +%s.%N), 2 decimals
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }'; }
# under_limit SECONDS LIMIT: SECONDS <= LIMIT
under_limit() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a <= b) }'; }
# A stop must come within this many seconds of the signal: generous for a
# loaded CI machine and a sanitizer build; the engine polls every few ms.
STOP_LIMIT=2
# a run of about 1-2 s (more under the sanitizers): long enough to overlap
LONG="--model sca --size 48x48 --iters 1e6 --frames 2 --threads 1 --quiet"
[ -n "${RIPPLES_SANITIZED:-}" ] && LONG="--model sca --size 48x48 --iters 2e5 --frames 2 --threads 1 --quiet"

# --- one writer per folder: two `run --force` on one folder, started together
"$R" run $LONG --seed 1 --out f1 >/dev/null 2>&1   # the folder both replace
"$R" run $LONG --seed 1 --out f1 --force >fa.log 2>&1 &
pa=$!
"$R" run $LONG --seed 3 --out f1 --force >fb.log 2>&1 &
pb=$!
wait $pa; ra=$?
wait $pb; rb=$?
# exactly one ran; the other was refused at once, naming the first one's pid
if [ $ra -eq 0 ] && [ $rb -eq 2 ]; then win=1 loser=fb.log holder=$pa
elif [ $ra -eq 2 ] && [ $rb -eq 0 ]; then win=3 loser=fa.log holder=$pb
else win=none; fi
if [ "$win" != none ] && grep -q "f1 is in use by another ripples process (pid $holder," "$loser"; then
    ok lock_force_refuses_second; else bad lock_force_refuses_second "exits $ra $rb: $(cat fa.log fb.log)"; fi
# the folder is one run's, whole: its params, its lattice
"$R" run $LONG --seed "${win#none}" --out f1check >/dev/null 2>&1
grep -qE "^seed *= ${win}$" f1/params.ini && cmp -s f1/final.npy f1check/final.npy &&
    ! ls | grep -qE '^f1\.(part|lock|old)' && ok lock_force_one_run || bad lock_force_one_run "$(ls; grep seed f1/params.ini)"

# --- two plain runs into a new folder, started together
"$R" run $LONG --out f2 >ga.log 2>&1 &
pa=$!
"$R" run $LONG --out f2 >gb.log 2>&1 &
pb=$!
wait $pa; ra=$?
wait $pb; rb=$?
[ $((ra + rb)) -eq 2 ] && [ $((ra * rb)) -eq 0 ] && cat ga.log gb.log | grep -q 'f2 is in use' &&
    [ -s f2/summary.ini ] && ok lock_run_refuses_second || bad lock_run_refuses_second "exits $ra $rb: $(cat ga.log gb.log)"

# --- a lock file left by a killed process (kill -9) does not block the next run
echo 999999 >f3.lock
"$R" run --model no --size 8x8 --iters 100 --frames 0 --quiet --out f3 >f3.log 2>&1 &&
    [ -s f3/summary.ini ] && [ ! -e f3.lock ] && ok lock_stale_file || bad lock_stale_file "$(cat f3.log)"

# --- two sweeps into one folder, started together: one runs, one is refused
SW="sweep $([ -n "${RIPPLES_SANITIZED:-}" ] && echo "--set W=24 --set H=24 --set iters=2e4" || echo "--set W=32 --set H=32 --set iters=1e5") --grid delta=5,10 --seeds 2 --jobs 2 --quiet"
"$R" $SW --out w1 >wa.log 2>&1 &
pa=$!
"$R" $SW --out w1 >wb.log 2>&1 &
pb=$!
wait $pa; ra=$?
wait $pb; rb=$?
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "status") c = i; next } { print $c }' w1/results.csv >st.txt 2>/dev/null
[ $((ra + rb)) -eq 2 ] && [ $((ra * rb)) -eq 0 ] && cat wa.log wb.log | grep -q 'w1 is in use by another ripples process (pid' &&
    [ "$(sort -u st.txt)" = ok ] && [ "$(wc -l <st.txt)" -eq 4 ] && ! grep -q 'exit = [^0]' w1/runs/*.status &&
    ok lock_sweep_refuses_second || bad lock_sweep_refuses_second "exits $ra $rb: $(cat wa.log wb.log st.txt)"
# the sweep's children lock their own run folders: none left behind
! ls w1 w1/runs | grep -q '\.lock$' && [ ! -e w1.lock ] && ok lock_sweep_cleans || bad lock_sweep_cleans "$(ls w1 w1/runs)"
# --collect shares the lock (it only reads the runs): it works on the finished sweep
"$R" sweep --collect w1 --quiet >/dev/null 2>&1 && ok lock_collect_shared || bad lock_collect_shared

# a holder that is not ripples (flock(1), no pid in the file) still excludes:
# --collect is refused beside a sweep's exclusive lock, a run beside any lock
if command -v flock >/dev/null 2>&1; then
    flock w1.lock sleep 3 &
    hp=$!
    sleep 0.3
    expect_fail lock_collect_refused_beside_sweep 2 'w1 is in use by another ripples process \(lock file w1.lock\)' \
        "$R" sweep --collect w1 --quiet
    kill $hp 2>/dev/null; wait $hp 2>/dev/null
    rm -f w1.lock
    flock -s f4.lock sleep 3 &
    hp=$!
    sleep 0.3
    expect_fail lock_run_refused_beside_shared 2 'f4 is in use' "$R" run --model no --size 8x8 --iters 10 --out f4
    kill $hp 2>/dev/null; wait $hp 2>/dev/null
    [ ! -e f4 ] && [ ! -e f4.part ] && ok lock_refused_writes_nothing || bad lock_refused_writes_nothing "$(ls)"
fi

# --- stops inside avalanches that would not end for minutes (issue 16's recipes)
# stop_within NAME SIGNAL DELAY RUN-ARGS...: starts the run into folder st,
# sends SIGNAL after DELAY s, asserts exit 130 within STOP_LIMIT s with a
# readable last.npy and last.ini saying the bonds may be unstable
stop_within() {
    local name=$1 sig=$2 delay=$3
    shift 3
    rm -rf st st.part
    "$R" run "$@" --frames 0 --threads 1 --quiet --out st >st.log 2>&1 &
    local pid=$!
    sleep "$delay"
    local t0
    t0=$(date +%s.%N)
    kill -"$sig" $pid
    wait $pid
    local rc=$? dt
    dt=$(elapsed "$t0")
    if [ $rc -eq 130 ] && under_limit "$dt" $STOP_LIMIT && "$R" analyze st.part/last.npy >/dev/null 2>&1 &&
        grep -q '^bonds_stable = 0$' st.part/last.ini && grep -q '^reason = interrupted$' st.part/last.ini; then
        ok "$name"; echo "     stopped $dt s after SIG$sig"
    else bad "$name" "exit $rc after $dt s: $(cat st.log; cat st.part/last.ini 2>&1)"; fi
}
stop_within stop_q0_huge INT 1 --model sca --size 64x64 --iters 2e6 --set q0=1e6
stop_within stop_theta_r_small TERM 1 --model sca --size 64x64 --iters 2e6 --set theta_r=0.001
stop_within stop_h0_lifo INT 1 --model sca --size 33x16 --iters 2000 --set h0=1e12 --set order=lifo \
    --set D=0 --set max_topples=1e18
stop_within stop_coloured INT 1 --model sca --scheme coloured --size 64x64 --iters 2e6 --set q0=1e6
stop_within stop_sync INT 1 --model sca --scheme sync --size 64x64 --iters 2e6 --set q0=1e6
# the initial relaxation of a rough start (a whole-lattice cascade)
stop_within stop_initial_relaxation INT 1 --model sca --size 200x200 --iters 10 --set noise=1e6 \
    --set theta_r=0.001 --set max_topples=1e18
grep -q '^t = 0$' st.part/last.ini && ok stop_initial_relaxation_t0 || bad stop_initial_relaxation_t0 "$(cat st.part/last.ini)"

# --- the blow-up guards: max_topples (default about 1 s of topples at 150x150)
# and the wall time of one cascade
# (h0 = 1e12: a bond at tan(theta_r) + one ulp re-topples forever, its move rounding away)
if [ -z "${RIPPLES_SANITIZED:-}" ]; then MT=""; want=100000000; else MT="--set max_topples=1e6"; want=1000000; fi
t0=$(date +%s.%N)
expect_fail blowup_default_max_topples 3 "avalanche cascade at iteration 18 exceeded max_topples = $want\$" \
    "$R" run --model sca --scheme serial --size 33x16 --iters 2000 --set h0=1e12 --set order=lifo --set D=0 $MT \
    --frames 0 --quiet --out bt
dt=$(elapsed "$t0")
under_limit "$dt" 20 && ok blowup_default_bounded || bad blowup_default_bounded "$dt s"
# (two bands: the first iteration's cascade takes seconds; with the default
# 16 its band cascades are about 0.3 s each, so a fast host ended the run)
expect_fail blowup_wall_time 3 'ran longer than max_iter_seconds = 0.3 s' \
    "$R" run --model sca --size 150x150 --iters 10 --set bands=2 --set theta_r=0.001 --set q0=1e6 \
    --set max_topples=1e18 --set max_iter_seconds=0.3 --frames 0 --quiet --out bw
grep -q '^reason = blowup$' bw.part/last.ini && grep -q '^bonds_stable = 0$' bw.part/last.ini &&
    ok blowup_last_ini || bad blowup_last_ini "$(cat bw.part/last.ini 2>&1)"

# --- undefined behaviour once reached (the sanitizer build stops on it)
"$R" run --model no --size 8x8 --iters 0 --set frame_log=1 --quiet --out fl >fl.log 2>&1 &&
    [ -s fl/frames/frame_000009.png ] && ok frame_log_iters0 || bad frame_log_iters0 "$(cat fl.log)"
for z in nan inf 1e20 -1e20 2.5; do
    expect_fail "render_zoom_$z" 2 "zoom '?$z" "$R" render fl/final.npy --out z.png --zoom "$z"
done
for y in nan 1e20 -3; do
    expect_fail "render_profile_row_$y" 2 "profile-row '?$y" "$R" render fl/final.npy --out z.png --profile-row "$y"
done

expect_fail render_crop_huge 2 "crop '0,0,99999999999,3': expected X,Y,W,H" "$R" render fl/final.npy --out z.png --crop 0,0,99999999999,3
"$R" render fl/final.npy --out zc.png --crop 1,2,4,3 >/dev/null 2>&1 && [ -s zc.png ] && ok render_crop_ok || bad render_crop_ok

# --- refused where they were taken
expect_fail iters_hex 2 "iters = '0x10' is not" "$R" run --iters 0x10 --out x
expect_fail q0_hex 2 "q0 = '0x1p0' is not a finite number" "$R" run --set q0=0x1p0 --out x
expect_fail q0_inf 2 "q0 = 'inf' is not a finite number" "$R" run --set q0=inf --out x
expect_fail delta_nan 2 "delta = 'nan' is not a finite number" "$R" run --set delta=nan --out x
expect_fail render_vmin_nan 2 "vmin 'nan' is not a finite number" "$R" render fl/final.npy --out z.png --vmin nan --vmax 1
expect_fail render_vmin_inf 2 "vmin '-inf' is not a finite number" "$R" render fl/final.npy --out z.png --vmin -inf --vmax inf
expect_fail render_vmin_above 2 'vmin 1 must be below --vmax 0' "$R" render fl/final.npy --out z.png --vmin 1 --vmax 0
expect_fail render_vmin_alone 2 'needs both --vmin and --vmax' "$R" render fl/final.npy --out z.png --vmin 1
[ ! -e z.png ] && ok render_refusals_write_nothing || bad render_refusals_write_nothing
# a path params.ini could not hold (fuzz_config found " #", a comment on reading back)
expect_fail init_path_comment 2 "init = 'a #b' cannot be written to params.ini" "$R" run --set 'init=a #b' --out x
# a lattice larger than the memory: refused before anything is allocated or written
expect_fail memory_refused 2 'a 4096 x 4096 run needs about [0-9.]+ GB of memory, but 0.0524 GB is available \(RIPPLES_MEM_AVAILABLE_MB\); choose a smaller --size' \
    env RIPPLES_MEM_AVAILABLE_MB=50 "$R" run --size 4096x4096 --out big
RIPPLES_MEM_AVAILABLE_MB=50 "$R" run --model no --size 64x64 --iters 100 --frames 0 --quiet --out small >/dev/null 2>&1 &&
    ok memory_small_runs || bad memory_small_runs
avail_kb=$(awk '/^MemAvailable:/ { print $2 }' /proc/meminfo 2>/dev/null)
if [ -n "$avail_kb" ] && [ "$avail_kb" -lt 100000000 ]; then  # under 100 GB: 65535^2 cannot fit
    expect_fail memory_refused_65535 2 'a 65535 x 65535 run needs about [0-9.]+ GB of memory, but [0-9.]+ GB is available \(MemAvailable' \
        "$R" run --size 65535x65535 --out big
fi
[ ! -e big ] && [ ! -e big.part ] && [ ! -e big.lock ] && ok memory_writes_nothing || bad memory_writes_nothing "$(ls)"

# --- an output path that is a pipe (or a device: /dev/null as root) is refused,
# never replaced by the commit's rename
mkfifo pipe
expect_fail afile_not_regular 1 'pipe: it exists and is not a regular file' \
    "$R" render fl/final.npy --out pipe
[ -p pipe ] && ok afile_pipe_kept || bad afile_pipe_kept "$(ls -l pipe)"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
