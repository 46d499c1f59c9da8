#!/bin/bash
# tests/slurm.sh RIPPLES - runs docs/sweeps.md's Slurm job array for real: brings
# up a one-node Slurm cluster (munged, slurmctld, slurmd from Debian's munge and
# slurm-wlm) whose key, sockets, state, spool, logs and pid files all live in a
# scratch folder, submits the page's sweep.sbatch as an array of 12 tiny runs,
# cancels one running task and resubmits the array as the page says, and checks
# that --collect gives every run exactly once with the checksums of the same
# sweep run locally.  The daemons are stopped on exit.  Prints "skipped" (and
# passes) without the packages or root, and in the sanitizer pass (the runs are
# child processes of the binary under test, checked once is enough).
set -u
R=$(realpath "${1:-./ripples}")
HERE=$(cd "$(dirname "$0")" && pwd)
DOC="$HERE/../docs/sweeps.md"
. "$HERE/lib.sh"

skip() { echo "skipped: $1"; echo "0 passed, 0 failed"; exit 0; }
export PATH="$PATH:/usr/sbin:/sbin"  # the daemons, where a user's PATH lacks them
[ -n "${RIPPLES_SANITIZED:-}" ] && skip "the cluster recipe runs in the default build's pass only"
for c in munged slurmctld slurmd sbatch squeue scancel sinfo; do
    command -v "$c" >/dev/null 2>&1 || skip "$c not installed (sh tools/deps.sh --cluster installs munge and slurm-wlm)"
done
[ "$(id -u)" -eq 0 ] || skip "slurmd needs root to start jobs"

# --- the cluster, confined to the scratch folder
in_scratch_dir
S=$T/cluster
mkdir -p "$S/munge" "$S/state" "$S/spool" "$S/log" "$S/run" bin
chmod 700 "$S/munge"
stop_cluster() {  # the jobs left (a test that failed midway), then the daemons, by their pid files
    local pids="" p f
    if [ -n "${SLURM_CONF:-}" ] && [ -n "$(squeue -h 2>/dev/null)" ]; then
        scancel --user=root 2>/dev/null
        for _ in $(seq 100); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.1; done
    fi
    for f in "$S/run/slurmd.pid" "$S/run/slurmctld.pid" "$S/munge/munged.pid"; do
        p=$(cat "$f" 2>/dev/null) && [ -n "$p" ] && pids="$pids $p"
    done
    [ -n "$pids" ] || return 0
    # shellcheck disable=SC2086
    kill $pids 2>/dev/null
    for _ in $(seq 50); do
        local alive=0
        for p in $pids; do kill -0 "$p" 2>/dev/null && alive=1; done
        [ $alive -eq 0 ] && break
        sleep 0.1
    done
}
trap 'stop_cluster; rm -rf "$T"' EXIT
dump_logs() { for f in "$S"/log/*.log "$S/munge/munged.log"; do echo "== $f"; tail -n 15 "$f"; done 2>/dev/null; }

dd if=/dev/urandom of="$S/munge/munge.key" bs=1024 count=1 2>/dev/null
chmod 400 "$S/munge/munge.key"
munged --force --key-file="$S/munge/munge.key" --socket="$S/munge/munge.sock" \
    --pid-file="$S/munge/munged.pid" --log-file="$S/munge/munged.log" \
    --seed-file="$S/munge/munged.seed" || { bad munged "$(cat "$S/munge/munged.log")"; echo "$pass passed, $fail failed"; exit 1; }

host=$(hostname -s)
port=$((20000 + ($$ % 1000) * 20))  # a port range of its own, away from a real cluster's 6817
cat >"$S/slurm.conf" <<EOF
ClusterName=ripplestest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SrunPortRange=$((port + 2))-$((port + 19))
AuthType=auth/munge
AuthInfo=socket=$S/munge/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/run/slurmctld.pid
SlurmdPidFile=$S/run/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
ReturnToService=2
SlurmdParameters=config_overrides
KillWait=5
NodeName=$host NodeAddr=127.0.0.1 CPUs=6 RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$S/slurm.conf"
slurmctld -f "$SLURM_CONF" && slurmd -f "$SLURM_CONF" || { bad daemons "$(dump_logs)"; echo "$pass passed, $fail failed"; exit 1; }
up=0
for _ in $(seq 100); do
    [ "$(sinfo -h -o %T 2>/dev/null)" = idle ] && { up=1; break; }
    sleep 0.2
done
[ $up -eq 1 ] && ok cluster_up || { bad cluster_up "$(sinfo 2>&1; dump_logs)"; echo "$pass passed, $fail failed"; exit 1; }

# --- the page's recipe, with /shared/sw in the scratch folder and 12 runs of
# a fraction of a second (a task must still be running when it is cancelled);
# the node claims 6 CPUs so that tasks do not queue behind Slurm's start-up cost
SW=$T/shared/sw
mkdir -p "$T/shared"
TINY="--set W=32 --set H=32 --set iters=3e6"
block=$(awk '/^\*\*Slurm job array\*\*/ { f = 1 } f && /^```sh/ { b = 1; next } b && /^```/ { exit } b' "$DOC")
emit=$(echo "$block" | grep '^ripples sweep .*--emit-jobs')
script=$(echo "$block" | sed -n "/^cat > sweep.sbatch <<'EOF'/,/^EOF/p" | sed '1d;$d')
submit=$(echo "$block" | grep '^sbatch ')
collect=$(echo "$block" | grep '^ripples sweep --collect')
[ -n "$emit" ] && [ -n "$script" ] && [ -n "$submit" ] && [ -n "$collect" ] && ok recipe_found ||
    bad recipe_found "$block"
# the page's sizes, made tiny: 6 deltas x 2 seeds
reduce() { sed -e "s#/shared/sw#$SW#g" -e "s#--set iters=1e7#$TINY#" -e 's#--grid delta=5:50:5 --seeds 4#--grid delta=5:30:5 --seeds 2#'; }
ln -s "$R" bin/ripples
export PATH="$T/bin:$PATH"   # the page runs `ripples` from PATH; sbatch passes the environment on
echo "$script" | reduce >sweep.sbatch
eval "$(echo "$emit" | reduce)" >emit.log 2>&1 || bad emit "$(cat emit.log)"
N=$(( $(wc -l <"$SW/manifest.csv") - 1 ))
[ "$N" -eq 12 ] && ok twelve_runs || bad twelve_runs "N = $N"

# submit_array: runs the page's sbatch line; sets JOB
submit_array() {
    local out
    out=$(eval "$submit" 2>&1)
    JOB=$(echo "$out" | sed -n 's/^Submitted batch job \([0-9]*\)$/\1/p')
    [ -n "$JOB" ] || { bad sbatch "$out"; return 1; }
}
# wait_job: until no task of $JOB is queued or running (at most 3 minutes)
wait_job() {
    for _ in $(seq 900); do
        [ -z "$(squeue -h -j "$JOB" 2>/dev/null)" ] && return 0
        sleep 0.2
    done
    return 1
}

submit_array && ok submitted
# cancel the first task seen running its run (its runs/NNNN.part exists)
killed=""
for _ in $(seq 300); do
    for d in "$SW"/runs/*.part; do
        [ -d "$d" ] || continue
        i=$((10#$(basename "$d" .part)))
        [ "$i" -ge 1 ] && { killed=$i; break; }
    done
    [ -n "$killed" ] && break
    sleep 0.05
done
if [ -n "$killed" ]; then
    scancel "${JOB}_$killed"
    ok "scancel_task_$killed"
else
    bad scancel "no task was seen running: $(squeue 2>&1)"
fi
wait_job && ok array_done || bad array_done "$(squeue; dump_logs)"
k4=$(printf %04d "${killed:-0}")
[ ! -e "$SW/runs/$k4/summary.ini" ] && ok cancelled_run_unfinished ||
    bad cancelled_run_unfinished "run $k4 finished although its task was cancelled"
# the collect the page gives then reports the missing run and exits 1
(cd "$T" && eval "$(echo "$collect" | reduce)") >collect1.log 2>&1
rc=$?
[ $rc -eq 1 ] && grep -qE '(interrupted|pending)' collect1.log && ok collect_reports_missing ||
    bad collect_reports_missing "exit $rc: $(cat collect1.log)"

# resubmitting the whole array redoes only the cancelled run
before=$(for f in "$SW"/runs/*/summary.ini; do stat -c '%n %Y %i' "$f"; done | grep -v "/$k4/")
submit_array && wait_job && ok resubmitted || bad resubmitted "$(squeue; dump_logs)"
after=$(for f in "$SW"/runs/*/summary.ini; do stat -c '%n %Y %i' "$f"; done | grep -v "/$k4/")
[ "$before" = "$after" ] && ok finished_runs_untouched || bad finished_runs_untouched "$(diff <(echo "$before") <(echo "$after"))"
(cd "$T" && eval "$(echo "$collect" | reduce)") >collect2.log 2>&1
rc=$?
[ $rc -eq 0 ] && ok collect_all_ok || bad collect_all_ok "exit $rc: $(cat collect2.log; cat "$SW"/slurm-*.out)"

# --- the same sweep run locally: the same checksums, every run exactly once
eval "$(echo "$emit" | reduce | sed -e "s#--out $SW#--out $T/local#" -e 's#--emit-jobs [^ ]*##')" --quiet >local.log 2>&1 ||
    bad local_sweep "$(cat local.log)"
# col FILE NAME...: the columns NAME... of a CSV (no quoted commas in these)
col() {
    awk -F, -v names="$*" 'NR == 1 { n = split(names, want, " "); for (i = 1; i <= NF; i++) idx[$i] = i; next }
        { s = ""; for (j = 2; j <= n; j++) s = s $(idx[want[j]]) " "; print s }' "$1"
}
cluster=$(col "$SW/results.csv" index delta seed status checksum)
local=$(col "$T/local/results.csv" index delta seed status checksum)
[ "$(echo "$cluster" | awk '{print $1}' | sort -n | uniq | wc -l)" -eq 12 ] &&
    [ "$(echo "$cluster" | wc -l)" -eq 12 ] && ok every_run_once || bad every_run_once "$cluster"
[ "$(echo "$cluster" | awk '$4 == "ok" && $5 != ""' | wc -l)" -eq 12 ] && [ "$cluster" = "$local" ] &&
    ok same_checksums_as_local || bad same_checksums_as_local "$(diff <(echo "$cluster") <(echo "$local"))"
# the page's %A_%a: the cancelled attempt and the resubmitted one each left a log
[ "$(ls "$SW" | grep -c "^slurm-[0-9]*_${killed}\.out$")" -eq 2 ] && ok two_logs_for_cancelled_task ||
    bad two_logs_for_cancelled_task "$(ls "$SW")"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
