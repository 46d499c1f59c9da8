#!/bin/bash
# tests/restart.sh RIPPLES - checkpoints, `ripples run --restart` and the
# snapshot stack from the command line: a run continued from its checkpoint
# ends on the checksum of the run in one go (both models, serial and
# coloured, another thread count), Ctrl-C leaves a checkpoint that does the
# same, a changed key or a damaged file is refused with a message, and
# snapshots.npy is a valid .npy at the end and after an early stop.
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
in_scratch_dir

# checksum NAME.log: the checksum in run folder NAME's summary.ini (--quiet prints nothing)
checksum() { awk '$1 == "checksum" {print $3}' "${1%.log}/summary.ini" 2>/dev/null; }
PY=$(numpy_python)

SMALL="--size 40x24 --iters 4e5 --seed 3 --frames 2 --quiet"
for m in no sca; do
    for s in serial coloured; do
        "$R" run $SMALL --model $m --scheme $s --threads 1 --set checkpoint_every=2e5 \
            --out a-$m-$s >a-$m-$s.log 2>&1
        "$R" run --restart a-$m-$s/checkpoint.ckpt --threads 2 --quiet --out b-$m-$s >b-$m-$s.log 2>&1
        if [ -n "$(checksum a-$m-$s.log)" ] && [ "$(checksum a-$m-$s.log)" = "$(checksum b-$m-$s.log)" ]; then
            ok "restart_same_checksum_${m}_$s"
        else
            bad "restart_same_checksum_${m}_$s" "$(checksum a-$m-$s.log) vs $(checksum b-$m-$s.log); $(cat b-$m-$s.log)"
        fi
    done
done
# the restarted folder holds the outputs from the checkpoint's t on
t0=$(sed -n 's/^t = //p' a-sca-serial/checkpoint.ckpt | head -n 1)
[ "$(sed -n 2p b-sca-serial/series.csv | cut -d, -f1)" = "$t0" ] &&
    [ "$(tail -n 1 b-sca-serial/series.csv | cut -d, -f1)" = 400000 ] &&
    [ -e b-sca-serial/frames/frame_000001.png ] && [ ! -e b-sca-serial/frames/frame_000000.png ] &&
    ok restart_outputs_continue || bad restart_outputs_continue "t0 $t0; $(head -n 3 b-sca-serial/series.csv)"
grep -q '^topples = ' b-sca-serial/summary.ini &&
    [ "$(sed -n 's/^topples = //p' a-sca-serial/summary.ini)" = "$(sed -n 's/^topples = //p' b-sca-serial/summary.ini)" ] &&
    ok restart_counters_continue || bad restart_counters_continue

# Ctrl-C: last.ckpt beside last.npy, and it continues to the same end, for
# both schemes (the serial one stops between iterations, before the next
# draw; the coloured one at the end of a phase); the signal is sent once the
# first series row shows the handler is in place
ITERS=3e6
[ -n "${RIPPLES_SANITIZED:-}" ] && ITERS=1e6   # sanitizers run 10-20x slower
for sch in coloured serial; do
    LONG="--size 64x48 --iters $ITERS --model sca --seed 4 --frames 0 --quiet --set snapshots=300 --scheme $sch"
    "$R" run $LONG --out int-$sch >int-$sch.log 2>&1 &
    pid=$!
    for _ in $(seq 200); do
        [ "$(cat int-$sch.part/series.csv.part 2>/dev/null | wc -l)" -ge 2 ] && break
        sleep 0.05
    done
    kill -INT $pid
    wait $pid
    rc=$?
    [ $rc -eq 130 ] && [ -s int-$sch.part/last.ckpt ] && [ -s int-$sch.part/last.npy ] &&
        grep -q 'ripples run --restart' int-$sch.log && ok interrupt_writes_checkpoint_$sch ||
        bad interrupt_writes_checkpoint_$sch "exit $rc; $(cat int-$sch.log)"
    "$R" run --restart int-$sch.part/last.ckpt --quiet --out int2-$sch >int2-$sch.log 2>&1
    "$R" run $LONG --out full-$sch >full-$sch.log 2>&1
    [ -n "$(checksum full-$sch.log)" ] && [ "$(checksum full-$sch.log)" = "$(checksum int2-$sch.log)" ] &&
        ok interrupt_restart_same_checksum_$sch ||
        bad interrupt_restart_same_checksum_$sch "$(checksum full-$sch.log) vs $(checksum int2-$sch.log); $(tail -n 3 int2-$sch.log)"
done

# refused: a key that changes the simulation, a finished checkpoint, damage, another build
CK=a-sca-serial/checkpoint.ckpt
expect_fail restart_refuses_changed_key 2 'written with delta = 12.5, this run has delta = 5' \
    "$R" run --restart $CK --set delta=5 --quiet --out x1
expect_fail restart_refuses_nothing_to_run 2 'not before iters = 100000' \
    "$R" run --restart $CK --iters 1e5 --quiet --out x2
head -c 300 $CK >trunc.ckpt
expect_fail restart_refuses_truncated 2 'trunc.ckpt: .*truncated' "$R" run --restart trunc.ckpt --out x3
cp $CK flip.ckpt
printf 'Z' | dd of=flip.ckpt bs=1 seek=100 conv=notrunc 2>/dev/null
expect_fail restart_refuses_damaged 2 'header is damaged' "$R" run --restart flip.ckpt --out x4
echo 'delta = 3' >notckpt.ini
expect_fail restart_refuses_other_file 2 'not a ripples checkpoint' "$R" run --restart notckpt.ini --out x5
expect_fail restart_refuses_init 2 'would be ignored' \
    "$R" run --restart $CK --init a-sca-serial/final.npy --quiet --out x7
OMP_NUM_THREADS=2 "$R" run --restart $CK --quiet --out thr >/dev/null 2>&1
grep -q '^threads *= 2$' thr/params.ini && ok restart_threads_of_this_machine ||
    bad restart_threads_of_this_machine "$(grep threads thr/params.ini)"
expect_fail restart_missing_file 2 'cannot open checkpoint nope.ckpt' "$R" run --restart nope.ckpt --out x6
[ ! -e x1 ] && [ ! -e x1.part ] && [ ! -e x4 ] && ok refused_restart_writes_nothing || bad refused_restart_writes_nothing

# snapshots: K = N at the end, the t of each in snapshots.csv, log spacing
"$R" run --size 40x24 --iters 2e5 --scheme serial --frames 0 --quiet --set snapshots=5 --out sn >/dev/null 2>&1
"$R" run --size 40x24 --iters 2e5 --scheme serial --frames 0 --quiet --set snapshots=4 --set snapshot_log=1 --out sl >/dev/null 2>&1
[ "$(cut -d, -f2 sn/snapshots.csv | tr '\n' ' ')" = "t 0 50000 100000 150000 200000 " ] &&
    ok snapshots_even_times || bad snapshots_even_times "$(cat sn/snapshots.csv)"
[ "$(cut -d, -f2 sl/snapshots.csv | tr '\n' ' ')" = "t 0 960 13856 200000 " ] &&
    ok snapshots_log_times || bad snapshots_log_times "$(cat sl/snapshots.csv)"
[ "$(stat -c %s sn/snapshots.npy)" -eq $((128 + 5 * 40 * 24 * 8)) ] &&
    head -c 128 sn/snapshots.npy | grep -q "'shape': (5, 24, 40)" && ok snapshots_npy_header ||
    bad snapshots_npy_header "$(head -c 128 sn/snapshots.npy)"
# the interrupted run left snapshots.npy.part counting what it wrote
k=$(($(wc -l <int-coloured.part/snapshots.csv.part) - 1))
[ "$k" -ge 1 ] && [ "$k" -lt 300 ] &&
    head -c 128 int-coloured.part/snapshots.npy.part | grep -q "'shape': ($k, 48, 64)" &&
    ok snapshots_valid_after_stop || bad snapshots_valid_after_stop "k=$k; $(head -c 128 int-coloured.part/snapshots.npy.part)"
if [ -n "$PY" ]; then
    if "$PY" - <<'EOF'
import numpy as np
a = np.load("sn/snapshots.npy", mmap_mode="r")
f = np.load("sn/final.npy")
assert a.shape == (5, 24, 40) and isinstance(a, np.memmap), a.shape
assert (a[-1] == f).all()
b = np.load("int-coloured.part/snapshots.npy.part", mmap_mode="r")
assert b.shape[1:] == (48, 64) and b.shape[0] >= 1
EOF
    then ok snapshots_numpy_mmap; else bad snapshots_numpy_mmap; fi
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
