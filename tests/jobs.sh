#!/usr/bin/env bash
# A campaign's runs at --jobs 2 (simulated in worker processes, stored by the one parent) against
# --jobs 1: the same store, run for run (the same run_ids, metrics bit for bit, verdicts and
# histories); a run failing in a worker stored failed with its message; a lift law in Lua run in
# the parent; a campaign stopped with runs still in the workers, and one interrupted by SIGINT,
# resumed to the same store.
# usage: jobs.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
bin=$1
lua=$2/tests/lua
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# dump DB: what the runs stored, all but their wall time and start, in run_id order
dump() {
  "$bin" sql --db "$1" --csv "SELECT run_id, campaign_id, gear_id, condition_id, source_id, label, status, message, rtol, steps, rhs_evals, jac_evals, root_evals, restarts, error_test_fails, nonlin_fails, plan_key, tag, rig_id FROM run ORDER BY run_id" &&
    "$bin" sql --db "$1" --csv "SELECT run_id, name, printf('%.17g', value), unit FROM metric ORDER BY run_id, name" &&
    "$bin" sql --db "$1" --csv "SELECT verdict_id, criterion_id, run_id, printf('%.17g', value), passed FROM verdict ORDER BY verdict_id" &&
    "$bin" sql --db "$1" --csv "SELECT run_id, samples, rate, channels, hex(data), encoding FROM history ORDER BY run_id"
}
# same A B: the two stores' dumps are byte for byte the same (and not empty)
same() {
  dump "$1" >"$1.txt" && dump "$2" >"$2.txt" && [ "$(wc -l <"$1.txt")" -gt 100 ] && cmp "$1.txt" "$2.txt" && echo same
}

expect jobs-1 3 '50 runs \([0-9]+ failed, 0 kept from before\)' -- "$bin" run "$lua/jobs.lua" --db "$tmp/j1.db" --jobs 1
expect jobs-2 3 '50 runs \([0-9]+ failed, 0 kept from before\)' -- "$bin" run "$lua/jobs.lua" --db "$tmp/j2.db" --jobs 2
expect jobs-same 0 '^same$' -- same "$tmp/j1.db" "$tmp/j2.db"
expect jobs-failed-message 0 '^reduced-mass 0.0 0.5\|failed\|reduced-mass drop needs a sink speed or a start height above 0$' -- sqlite3 "$tmp/j2.db" "SELECT label, status, message FROM run WHERE status <> 'ok' ORDER BY run_id LIMIT 1"
expect jobs-lift-law 0 '^lift law\|ok\|[0-9]+$' -- sqlite3 "$tmp/j2.db" "SELECT label, status, steps FROM run WHERE label = 'lift law'"
expect jobs-3 3 '50 runs' -- "$bin" run "$lua/jobs.lua" --db "$tmp/j3.db" --jobs 3
expect jobs-same-3 0 '^same$' -- same "$tmp/j1.db" "$tmp/j3.db"

# full histories at 20 kHz (1.2 MB a run) at --jobs 16: the runs read ahead are bounded by the
# bytes of their histories, not 16 a worker (the parent held 256 of them, 320 MB)
# (under AddressSanitizer, with its quarantine of freed memory off: the memory held, not freed)
ASAN_OPTIONS="${ASAN_OPTIONS:-}:quarantine_size_mb=0" /usr/bin/time -f "%M" -o "$tmp/rss" "$bin" run "$lua/sweep.lua" --db "$tmp/jr.db" --jobs 16 --param n=300 --param rate=20000 >/dev/null 2>&1
expect jobs-histories-rss 0 "^bounded$" -- bash -c "[ \$(tail -1 '$tmp/rss') -lt 150000 ] && echo bounded"
expect jobs-histories-stored 0 '^300\|300$' -- sqlite3 "$tmp/jr.db" "SELECT count(*), (SELECT count(*) FROM history WHERE samples = 12001) FROM run"

# stopped by its hook at run 7 with later runs sent to the workers: nothing of theirs stored,
# and --resume completes the same store
expect jobs-stopped 2 'stopped once run 7 is stored' -- "$bin" run "$lua/jobs.lua" --db "$tmp/js.db" --jobs 2 --param stop=7
expect jobs-stopped-stored 0 '^7$' -- sqlite3 "$tmp/js.db" "SELECT count(*) FROM run"
expect jobs-stopped-resume 3 '50 runs \([0-9]+ failed, 7 kept from before\)' -- "$bin" run "$lua/jobs.lua" --db "$tmp/js.db" --jobs 2 --param stop=7 --resume
expect jobs-stopped-same 0 '^same$' -- same "$tmp/j1.db" "$tmp/js.db"

# SIGINT at --jobs 2 once some runs are stored: 130, then --resume to the same store as one
# uninterrupted run of the same plan (1 202 runs: they are committed 64 at a time, and the
# signal must come before the end)
"$bin" run "$lua/jobs.lua" --db "$tmp/ji.db" --jobs 2 --param n=300 >/dev/null 2>&1 &
pid=$!
wait_runs "$tmp/ji.db" 20
kill -INT $pid
wait $pid
expect jobs-sigint 0 '^130$' -- echo $?
expect jobs-sigint-stored 0 '^interrupted\|1$' -- sqlite3 "$tmp/ji.db" "SELECT c.status, count(*) < 1202 FROM campaign c, run"
expect jobs-sigint-resume 3 '1202 runs \([0-9]+ failed, [0-9]+ kept from before\)' -- "$bin" run "$lua/jobs.lua" --db "$tmp/ji.db" --jobs 2 --param n=300 --resume
"$bin" run "$lua/jobs.lua" --db "$tmp/jn.db" --jobs 1 --param n=300 >/dev/null 2>&1
expect jobs-sigint-same 0 '^same$' -- same "$tmp/jn.db" "$tmp/ji.db"

# a worker killed (SIGKILL) mid-campaign: said on stderr, the rest simulated here, the store the
# same as --jobs 1 (it went on at one process without a word)
"$bin" run "$lua/jobs.lua" --db "$tmp/jk.db" --jobs 2 --param n=300 >"$tmp/jk.out" 2>&1 &
pid=$!
wait_runs "$tmp/jk.db" 20
kill -KILL "$(pgrep -P $pid | head -1)"
wait $pid
expect jobs-killed-exit 0 '^3$' -- echo $?
expect jobs-killed-said 0 "run [0-9]+: a worker process was lost; (the rest of the runs are|the run is) simulated here" -- cat "$tmp/jk.out"
expect jobs-killed-same 0 '^same$' -- same "$tmp/jn.db" "$tmp/jk.db"

# a worker that hangs (stopped by SIGSTOP): the first SIGINT still ends the campaign at once,
# stored as interrupted, its workers ended (it waited for the worker, and a second signal was
# needed)
"$bin" run "$lua/jobs.lua" --db "$tmp/jh.db" --jobs 2 --param n=300 >/dev/null 2>&1 &
pid=$!
wait_runs "$tmp/jh.db" 10
kill -STOP "$(pgrep -P $pid | head -1)"
sleep 0.3
kill -INT $pid
wait $pid
expect jobs-hung-sigint 0 '^130$' -- echo $?
expect jobs-hung-stored 0 '^interrupted$' -- sqlite3 "$tmp/jh.db" "SELECT status FROM campaign"
expect jobs-hung-no-worker 0 '^0$' -- bash -c "pgrep -P $pid | wc -l"
expect jobs-hung-resume 3 '1202 runs \([0-9]+ failed, [0-9]+ kept from before\)' -- "$bin" run "$lua/jobs.lua" --db "$tmp/jh.db" --jobs 2 --param n=300 --resume
expect jobs-hung-same 0 '^same$' -- same "$tmp/jn.db" "$tmp/jh.db"

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
