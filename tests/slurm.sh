#!/usr/bin/env bash
# droptest slurm on a real Slurm: a one-node cluster started here (munged, slurmctld and slurmd
# of Debian's munge and slurm-wlm, as root, with a generated slurm.conf, a temporary state
# folder and private ports on 127.0.0.1; no cgroups: proctrack/linuxproc, task/none), stopped
# by the PIDs it started on every way out. A 4-shard sweep of 2 000 metrics-only runs goes
# through droptest slurm; the merged store must hold the same runs and figures as the same
# campaign run in one process. Then a task that fails (its shard missing, the merge job
# cancelled) and the missing shard resubmitted with --only.
# usage: slurm.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
bin=$1
lua=$2/tests/lua

# What the test needs, said plainly: it fails (does not skip) without it.
if [ "$(id -u)" != 0 ]; then
  echo "FAIL slurm: the Slurm test starts slurmctld and slurmd and needs root (it runs as $(id -un))"
  exit 1
fi
for p in slurmctld slurmd munged mungekey sbatch scontrol sinfo scancel; do
  if ! command -v "$p" >/dev/null; then
    echo "FAIL slurm: $p is missing: install the Debian packages slurm-wlm and munge (make test does)"
    exit 1
  fi
done

tmp=$(mktemp -d /tmp/droptest-slurm.XXXXXX)
chmod 0755 "$tmp"

# the verb's refusals and its dry run, before the cluster starts (nothing here needs it)
camp=$lua/slurm_sweep.lua
expect help 0 'usage: droptest slurm CAMPAIGN.lua --shards N' -- "$bin" slurm --help
expect help-exit-earlier 0 "a shards folder holding an earlier submission's shards" -- "$bin" slurm --help
expect no-shards 2 'droptest slurm: --shards N is needed' -- "$bin" slurm "$camp" --db "$tmp/x.db" --dry-run
for v in 0 1.5 abc 100001 -3; do
  expect "shards-$v" 2 "droptest slurm: --shards '$v': expected the number of shards, a whole number from 1 to 100000" -- "$bin" slurm "$camp" --shards "$v" --dry-run
done
for v in 0 5 2-1 2, , a 1-x 3--4; do
  expect "only-$v" 2 "droptest slurm: --only '$v': expected shard numbers" -- "$bin" slurm "$camp" --shards 4 --only "$v" --dry-run
done
expect partition-bad 2 "--partition 'a;b': expected a partition name" -- "$bin" slurm "$camp" --shards 4 --partition 'a;b' --dry-run
expect time-bad 2 "--time '1h': expected a time limit" -- "$bin" slurm "$camp" --shards 4 --time 1h --dry-run
expect history-bad 2 '--history often: expected none, full or a rate' -- "$bin" slurm "$camp" --shards 4 --history often --dry-run
expect param-bad 2 "--param 'n': expected NAME=VALUE" -- "$bin" slurm "$camp" --shards 4 --param n --dry-run
expect param-dashes 2 "--param '--': expected NAME=VALUE" -- "$bin" slurm "$camp" --shards 4 --param -- --dry-run
expect shard-not-shards 2 "--shards '1/4': expected the number of shards.*--shard K/N is the job script's" -- "$bin" slurm "$camp" --shard 1/4 --dry-run
expect unknown-option 2 "unknown or incomplete option '--jobs'" -- "$bin" slurm "$camp" --shards 4 --jobs 2 --dry-run
expect no-script 2 'expected one campaign script' -- "$bin" slurm --shards 4 --dry-run
expect missing-script 2 "$tmp/none.lua: cannot open: No such file" -- "$bin" slurm "$tmp/none.lua" --shards 4 --dry-run
expect db-folder-missing 2 "--db $tmp/no/x.db: its folder $tmp/no: No such file" -- "$bin" slurm "$camp" --shards 4 --db "$tmp/no/x.db" --dry-run
expect param-unknown 2 "^droptest run: --param speed: the script asks for no parameter" -- "$bin" slurm "$camp" --shards 4 --param speed=3 --dry-run
printf 'local dt = require "droptest"\ndt.campaign(\n' >"$tmp/broken.lua"
expect script-broken 2 "^droptest run: $tmp/broken.lua:3: unexpected symbol" -- "$bin" slurm "$tmp/broken.lua" --shards 4 --dry-run
# the dry run: both scripts and both sbatch commands, every argument quoted; nothing written
out=$("$bin" slurm "$camp" --shards 3 --only 1,3 --db "$tmp/d.db" --partition p1 --time 1:00:00 --param "note=a'b \$(x)" --dry-run -- --account=acc 2>&1)
expect dry-array 0 "^'sbatch' '--parsable' '--job-name=droptest-slurm_sweep' '--chdir=$tmp/d.db.shards' '--array=1,3' '--output=$tmp/d.db.shards/shard_%a_of_3-job%A.log' '--partition=p1' '--time=1:00:00' '--account=acc' '$tmp/d.db.shards/array.sh'\$" -- echo "$out"
expect dry-merge 0 "^'sbatch' .*'--dependency=afterok:ARRAY_JOB_ID,singleton' '--kill-on-invalid-dep=yes' .*'$tmp/d.db.shards/merge.sh'\$" -- echo "$out"
expect dry-quoted 0 "--param 'note=a'\\\\''b \\\$\(x\)'" -- echo "$out"
expect dry-self 0 "^'$(readlink -f "$bin")' run '$camp' --shard \"\\\$k/\\\$n\"" -- echo "$out"
expect dry-nothing-written 1 '' -- test -e "$tmp/d.db.shards"
sed -n '/^# .*array.sh$/,/^# .*merge.sh$/p' <<<"$out" >"$tmp/array.sh"
sed -n '/^# .*merge.sh$/,/^# submitted with$/p' <<<"$out" >"$tmp/merge.sh"
expect dry-sh-syntax 0 '^ok$' -- sh -c "sh -n '$tmp/array.sh' && sh -n '$tmp/merge.sh' && echo ok"
rm -f "$tmp/array.sh" "$tmp/merge.sh" "$tmp/broken.lua"
# sbatch accepting the array (its id with a cluster's name, as --parsable prints it on a
# federation) and refusing the merge: its message, the array's id, and the merge's command
mkdir "$tmp/fakebin"
printf '#!/bin/sh\ncase "$*" in\n*--dependency=*) echo "sbatch: error: Batch job submission failed: refused here" >&2; exit 1 ;;\n*) echo "77;cluster1" ;;\nesac\n' >"$tmp/fakebin/sbatch"
chmod +x "$tmp/fakebin/sbatch"
expect merge-refused 2 "sbatch refused the merge job \(exit 1\): sbatch: error: Batch job submission failed: refused here" -- env PATH="$tmp/fakebin:$PATH" "$bin" slurm "$camp" --shards 2 --db "$tmp/f.db"
expect merge-by-hand 2 "^'sbatch' '--parsable' '--job-name=droptest-slurm_sweep-merge-[0-9a-f]{8}' .*'--dependency=afterok:77,singleton'" -- env PATH="$tmp/fakebin:$PATH" "$bin" slurm "$camp" --shards 2 --db "$tmp/f.db"
# the task's script outside Slurm, as a task of 128 cores would run it: droptest run takes 64
# workers at most, and the shard lands in the shards folder
expect task-by-hand 0 'shard 1 of 2 is in .*/f.db.shards/shard_1_of_2.db$' -- env SLURM_ARRAY_TASK_ID=1 SLURM_CPUS_PER_TASK=128 TMPDIR="$tmp" sh "$tmp/f.db.shards/array.sh"
expect task-by-hand-store 0 '^[1-9][0-9]*$' -- sqlite3 "$tmp/f.db.shards/shard_1_of_2.db" "SELECT count(*) FROM run"
rm -rf "$tmp/fakebin" "$tmp/f.db.shards"
# relative paths made absolute as the shell names them: through a link to the folder, the
# link's name (a shared folder reached by a link is named so on every node)
ln -s "$lua" "$tmp/link"
out=$(cd "$tmp/link" && "$bin" slurm ./slurm_sweep.lua --shards 2 --db s.db --dry-run 2>&1)
expect relative-script 0 "^'[^']*' run '$tmp/link/slurm_sweep.lua' --shard" -- echo "$out"
expect relative-db 0 "'--chdir=$tmp/link/s.db.shards'" -- echo "$out"
rm "$tmp/link"
pids=()
# every daemon this test started, stopped by its PID, then the folder removed
stop_cluster() {
  local p
  # the jobs of this cluster (ours alone: SLURM_CONF names it) ended first, so that no
  # slurmstepd outlives the daemons
  if [ "${#pids[@]}" -gt 2 ] && scancel --user=root 2>/dev/null; then
    for _ in $(seq 1 50); do [ -z "$(squeue --noheader 2>/dev/null)" ] && break; sleep 0.1; done
  fi
  # slurmd, slurmctld, then munged (which the other two use until they end)
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    p=${pids[i]}
    kill "$p" 2>/dev/null
    for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null
    wait "$p" 2>/dev/null
  done
  rm -rf "$tmp"
}
trap stop_cluster EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# two free TCP ports on 127.0.0.1 (the kernel's choice, released at once)
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')

# munge: its own key, socket, pid and log in the temporary folder
mkdir -m 0700 "$tmp/munge"
mungekey --create --keyfile="$tmp/munge/munge.key" --bits=1024 || exit 1
munged --foreground --force --socket="$tmp/munge/socket" --key-file="$tmp/munge/munge.key" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
  --seed-file="$tmp/munge/seed" 2>"$tmp/munge/stderr" &
pids+=($!)

cpus=$(nproc)
mem=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo) # MiB, with room
mkdir -p "$tmp/state" "$tmp/spool"
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
# a one-node cluster for tests/slurm.sh (Slurm 22.05, slurm.conf(5))
ClusterName=droptest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
# schedule at once (the defaults wait up to 3 s after a submission, 60 s between passes)
SchedulerParameters=batch_sched_delay=0,sched_interval=1
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
: >"$tmp/plugstack.conf"

for _ in $(seq 1 100); do [ -S "$tmp/munge/socket" ] && break; sleep 0.1; done
if [ ! -S "$tmp/munge/socket" ]; then
  echo "FAIL slurm: munged did not start:"; cat "$tmp/munge/stderr" "$tmp/munge/munged.log" 2>/dev/null
  exit 1
fi
slurmctld -D -f "$SLURM_CONF" -i 2>"$tmp/slurmctld.stderr" &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N localhost 2>"$tmp/slurmd.stderr" &
pids+=($!)

# the node idle, 30 s at most
state=
for _ in $(seq 1 300); do
  state=$(sinfo --noheader --nodes=localhost --format=%T 2>/dev/null)
  [ "$state" = idle ] && break
  sleep 0.1
done
if [ "$state" != idle ]; then
  echo "FAIL slurm: the node is not idle after 30 s (sinfo says '${state:-nothing}'); the logs:"
  tail -n 20 "$tmp/slurmctld.log" "$tmp/slurmd.log" "$tmp/slurmctld.stderr" "$tmp/slurmd.stderr" 2>/dev/null
  exit 1
fi

# job_state ID: the job's state (PENDING, RUNNING, COMPLETED, FAILED, CANCELLED...); for an
# array, the state of each task, one a line
job_state() {
  scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'
}
# wait_job ID: until the job (every task of an array) has ended, 60 s at most; its states
wait_job() {
  local s
  for _ in $(seq 1 600); do
    s=$(job_state "$1")
    if [ -n "$s" ] && ! grep -Eq 'PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUE' <<<"$s"; then
      echo "$s" | sort -u | tr '\n' ' '
      return 0
    fi
    sleep 0.1
  done
  echo "still: $(echo "$s" | sort -u | tr '\n' ' ')"
}
# job_ids OUTPUT: the array's and the merge's job ids that droptest slurm printed
array_id() { sed -n 's/^array job \([0-9]*\):.*/\1/p' <<<"$1"; }
merge_id() { sed -n 's/^merge job \([0-9]*\):.*/\1/p' <<<"$1"; }
# rows DB: every run's plan key, status and metrics, then its verdicts, sorted by plan key
# (the run ids differ)
rows() {
  "$bin" sql --db "$1" --csv "SELECT r.plan_key, r.label, r.status, m.name, printf('%.17g', m.value), m.unit FROM run r JOIN metric m USING (run_id) ORDER BY r.plan_key, m.name" &&
    "$bin" sql --db "$1" --csv "SELECT r.plan_key, c.name, printf('%.17g', v.value), v.passed FROM verdict v JOIN run r USING (run_id) JOIN criterion c USING (criterion_id) ORDER BY r.plan_key, c.name"
}
# listing DIR: the names in DIR, hidden ones too, on one line
listing() { (cd "$1" && LC_ALL=C ls -A | tr '\n' ' '); }
show_logs() {
  tail -n 5 "$1".shards/*.log 2>/dev/null
  tail -n 20 "$tmp/slurmctld.log" 2>/dev/null
}

# the cluster itself: a job runs, as root
out=$(sbatch --parsable --output="$tmp/hello.log" --wrap 'echo hello from $SLURM_JOB_ID' 2>&1)
expect cluster-job 0 'COMPLETED' -- wait_job "$out"

# the sweep in one process, and through the cluster in 4 shards; a --param with quotes, $( )
# and backquotes, which the job scripts must pass on, not run
note="it's \$(touch $tmp/pwned) \`touch $tmp/pwned\` \"; touch $tmp/pwned; \\ "
sweep=(--param n=2000 --param "note=$note" --history none)
expect one-process 1 '2000 runs \(0 failed' -- "$bin" run "$camp" --db "$tmp/one.db" "${sweep[@]}"
rows "$tmp/one.db" >"$tmp/one.txt"
# same DB: the store's runs, metrics and verdicts are the one process's, all 2000 runs
same() {
  rows "$1" >"$1.txt"
  [ "$(sqlite3 "$1" "SELECT count(DISTINCT plan_key) FROM run")" -eq 2000 ] && cmp "$tmp/one.txt" "$1.txt" && echo same
}
# a folder whose name has a space, a quote and a % (which sbatch --output would replace)
out1="$tmp/o u't%1"
mkdir "$out1"
out=$("$bin" slurm "$camp" --shards 4 --db "$out1/all.db" "${sweep[@]}" 2>&1)
expect submitted 0 '^merge job [0-9]+: into' -- echo "$out"
a=$(array_id "$out")
m=$(merge_id "$out")
expect array-done 0 '^COMPLETED $' -- wait_job "$a"
expect merge-done 0 '^COMPLETED $' -- wait_job "$m"
[ "$fail" -eq 0 ] || show_logs "$out1/all.db"
expect shards-folder 0 '^array.sh merge-job[0-9]+.log merge.sh( shard_[1-4]_of_4-job[0-9]+.log shard_[1-4]_of_4.db){4} $' -- listing "$out1/all.db.shards"
expect same-rows 0 '^same$' -- same "$out1/all.db"
expect completed 0 '^completed$' -- sqlite3 "$out1/all.db" "SELECT status FROM campaign"
expect not-injected 1 '' -- test -e "$tmp/pwned"

# a task that never ran (cancelled, as a pre-empted or failed one): submitted held, task 3
# cancelled, the rest released. The merge job is cancelled (afterok cannot hold), shard 3 is
# missing; the merge script run by hand merges the other three and names the missing one; --only
# 3 runs it alone with a new merge, which completes the store.
mkdir "$tmp/out2"
out=$("$bin" slurm "$camp" --shards 4 --db "$tmp/out2/all.db" "${sweep[@]}" -- --hold 2>&1)
expect submitted-held 0 '^merge job [0-9]+' -- echo "$out"
a=$(array_id "$out")
m=$(merge_id "$out")
scancel "${a}_3"
scontrol release "$a"
scontrol release "$m"
expect held-array 0 'COMPLETED' -- wait_job "$a"
expect held-merge-cancelled 0 '^CANCELLED $' -- wait_job "$m"
expect held-missing 0 '^array.sh merge.sh shard_1_of_4-job[0-9]+.log shard_1_of_4.db shard_2_of_4-job[0-9]+.log shard_2_of_4.db shard_4_of_4-job[0-9]+.log shard_4_of_4.db $' -- listing "$tmp/out2/all.db.shards"
expect merge-script-missing 0 "^'.*' slurm '.*' --shards 4 .*--only 3 -- '--hold'$" -- sh "$tmp/out2/all.db.shards/merge.sh"
expect partial-not-completed 0 '^1\|1[0-9]{3}$' -- sqlite3 "$tmp/out2/all.db" "SELECT status <> 'completed', (SELECT count(*) FROM run) FROM campaign"
expect only-refused-without 2 'shard_1_of_4.db exists, from an earlier submission: --only' -- "$bin" slurm "$camp" --shards 4 --db "$tmp/out2/all.db" "${sweep[@]}"
out=$("$bin" slurm "$camp" --shards 4 --db "$tmp/out2/all.db" --only 3 "${sweep[@]}" 2>&1)
expect submitted-only 0 '^array job [0-9]+: 1 of 4 shards' -- echo "$out"
expect only-array-done 0 '^COMPLETED $' -- wait_job "$(array_id "$out")"
expect only-merge-done 0 '^COMPLETED $' -- wait_job "$(merge_id "$out")"
[ "$fail" -eq 0 ] || show_logs "$tmp/out2/all.db"
expect only-same-rows 0 '^same$' -- same "$tmp/out2/all.db"
expect only-completed 0 '^completed$' -- sqlite3 "$tmp/out2/all.db" "SELECT status FROM campaign"

# a task stopped while it runs (SIGTERM, as pre-emption or its time limit sends): what it
# committed is kept beside the store, and the task's next run (--only 1) resumes it
mkdir "$tmp/out3" "$tmp/scratch"
out=$(TMPDIR=$tmp/scratch "$bin" slurm "$camp" --shards 1 --db "$tmp/out3/all.db" --param n=4000 --history none 2>&1)
expect submitted-3 0 '^merge job [0-9]+' -- echo "$out"
a=$(array_id "$out")
m=$(merge_id "$out")
for _ in $(seq 1 300); do
  db=$(ls "$tmp"/scratch/droptest-shard.*/shard.db 2>/dev/null | head -n 1)
  [ -n "$db" ] && break
  sleep 0.1
done
wait_runs "$db" 50
scancel --signal=TERM --full "${a}_1"
expect stopped-array 0 '^FAILED $' -- wait_job "$a"
expect stopped-merge-cancelled 0 '^CANCELLED $' -- wait_job "$m"
expect stopped-log 0 'shard 1 of 1 stopped \(exit 143\): its next run resumes .*shard_1_of_1.partial.db' -- cat "$tmp/out3/all.db.shards/shard_1_of_1-job$a.log"
expect stopped-refused 2 'shard_1_of_1.partial.db exists, from an earlier submission' -- "$bin" slurm "$camp" --shards 1 --db "$tmp/out3/all.db" --param n=4000 --history none
out=$(TMPDIR=$tmp/scratch "$bin" slurm "$camp" --shards 1 --db "$tmp/out3/all.db" --param n=4000 --history none --only 1 2>&1)
a=$(array_id "$out")
expect resumed-array 0 '^COMPLETED $' -- wait_job "$a"
expect resumed-merge 0 '^COMPLETED $' -- wait_job "$(merge_id "$out")"
expect resumed-log 0 '4000 runs \(0 failed, [1-9][0-9]* kept from before\)' -- cat "$tmp/out3/all.db.shards/shard_1_of_1-job$a.log"
expect resumed-stored 0 '^4000\|completed$' -- sqlite3 "$tmp/out3/all.db" "SELECT count(*), (SELECT status FROM campaign) FROM run"
expect resumed-partial-gone 1 '' -- test -e "$tmp/out3/all.db.shards/shard_1_of_1.partial.db"
expect scratch-removed 0 '^$' -- ls "$tmp/scratch"

# sbatch refusing a job: its message shown, exit 2
expect sbatch-refuses 2 'sbatch refused the job array \(exit 1\): .*(partition|Invalid)' -- "$bin" slurm "$camp" --shards 2 --db "$tmp/out5.db" "${sweep[@]}" --partition nosuch
# sbatch missing from PATH
expect sbatch-missing 2 '^droptest slurm: sbatch: cannot run it: No such file or directory: is Slurm installed here' -- env PATH=/nonexistent "$bin" slurm "$camp" --shards 2 --db "$tmp/out4.db" "${sweep[@]}"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
