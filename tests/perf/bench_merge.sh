#!/usr/bin/env bash
# bench_merge: `droptest merge` of a campaign's shards, 100 000 metrics-only runs in all (make
# perf; docs/performance.md). A real sweep (tests/lua/merge_sweep.lua, 500 runs) is run in SHARDS
# shards; each shard's runs are then replicated through SQL to RUNS / SHARDS runs with plan keys
# of their own (each a copy of one of its real runs: its 23 metrics, its row of run_metric,
# varied a little, and its verdict), and the plan's size set to RUNS. Then the merge into a new store is timed REPEAT
# times (min and median, s, and runs a second at the min; its CPU time, user + system, likewise,
# in runs a CPU-second: a loaded machine changes it less than the wall time), and once more into
# the merged store (everything there already: what a merge again costs).
# usage: bench_merge.sh DROPTEST REPO WORKDIR [REPEAT] [RUNS] [SHARDS]
set -eu
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
repo=$(cd "$2" && pwd)
. "$repo/tests/lib.sh" # metric_columns
dir=$3
repeat=${4:-5}
runs=${5:-100000}
shards=${6:-4}
shard_files=()
for k in $(seq "$shards"); do
  db=$dir/bench_merge_s$k.db
  rm -f "$db" "$db-wal" "$db-shm"
  (cd "$repo/tests/lua" && "$bin" run merge_sweep.lua --param n=100 --shard "$k/$shards" \
    --db "$db" >/dev/null) || true # its criterion fails on purpose
  sqlite3 "$db" <<SQL
PRAGMA foreign_keys = ON;
BEGIN;
CREATE TEMP TABLE tpl AS
  SELECT run_id, row_number() OVER (ORDER BY run_id) - 1 AS t FROM run WHERE plan_key GLOB 'run#*';
CREATE TEMP TABLE old AS SELECT max(run_id) AS last, count(*) AS n FROM tpl;
CREATE TEMP TABLE seq AS
  WITH RECURSIVE c(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM c WHERE i < $runs)
  SELECT i FROM c WHERE (i - 1) % $shards = $k - 1;
INSERT INTO run (campaign_id, gear_id, condition_id, source_id, label, status, message, started_at,
                 wall_time, rtol, steps, rhs_evals, jac_evals, root_evals, restarts,
                 error_test_fails, nonlin_fails, plan_key, tag, rig_id)
  SELECT r.campaign_id, r.gear_id, r.condition_id, r.source_id, r.label, r.status, r.message,
         r.started_at, r.wall_time, r.rtol, r.steps, r.rhs_evals, r.jac_evals, r.root_evals,
         r.restarts, r.error_test_fails, r.nonlin_fails, 'run#' || s.i || '|bench copy', r.tag,
         r.rig_id
    FROM seq s JOIN tpl p ON p.t = s.i % (SELECT n FROM old) JOIN run r ON r.run_id = p.run_id
   ORDER BY s.i;
INSERT INTO run_metric (run_id, $(metric_columns "$db" ""))
  SELECT r.run_id, $(metric_columns "$db" "m." " * (1 + 1e-6 * (r.run_id % 997))")
    FROM run r JOIN tpl p ON p.t = CAST(substr(r.plan_key, 5) AS INTEGER) % (SELECT n FROM old)
    JOIN run_metric m ON m.run_id = p.run_id
   WHERE r.run_id > (SELECT last FROM old);
INSERT INTO verdict (criterion_id, run_id, value, passed)
  SELECT v.criterion_id, r.run_id, v.value, v.passed
    FROM run r JOIN tpl p ON p.t = CAST(substr(r.plan_key, 5) AS INTEGER) % (SELECT n FROM old)
    JOIN verdict v ON v.run_id = p.run_id
   WHERE r.run_id > (SELECT last FROM old);
DELETE FROM run WHERE run_id IN (SELECT run_id FROM tpl);
UPDATE campaign SET parameters = json_set(parameters, '$."--shard-plan"',
    json_set(json_extract(parameters, '$."--shard-plan"'), '$.runs', $runs) || '');
COMMIT;
SQL
  shard_files+=("$db")
done
total=0
for db in "${shard_files[@]}"; do total=$((total + $(sqlite3 "$db" "SELECT count(*) FROM run"))); done
echo "shards: $shards stores, $total runs in all, $(sqlite3 "${shard_files[0]}" "SELECT count(*) FROM metric") metrics in the first, $(stat -c %s "${shard_files[0]}") bytes"

out=$dir/bench_merge.db
times=()
cpus=()
for _ in $(seq "$repeat"); do
  rm -f "$out"
  a=$(date +%s.%N)
  /usr/bin/time -f '%U %S' -o "$dir/bench_merge.time" "$bin" merge --db "$out" "${shard_files[@]}" \
    >/dev/null || [ $? -eq 1 ] # a criterion fails
  b=$(date +%s.%N)
  times+=("$(echo "$b - $a" | bc)")
  cpus+=("$(awk '{print $1 + $2}' "$dir/bench_merge.time")")
done
printf '%s\n' "${cpus[@]}" | sort -n | awk -v n="$total" '{v[NR] = $1}
  END {printf "its CPU time (user + system): min %.2f s, median %.2f s: %.0f runs a CPU-second (issue 17 asks for 50 000)\n", v[1], v[int((NR + 1) / 2)], n / v[1]}'
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores (a shared machine's wall time says more about the load than about the merge: compare CPU seconds)"
[ "$(sqlite3 "$out" "SELECT count(*) || ' ' || c.status FROM run r JOIN campaign c USING (campaign_id) GROUP BY c.status")" = "$total completed" ]
printf '%s\n' "${times[@]}" | sort -n | awk -v n="$total" '{v[NR] = $1}
  END {printf "merge of %d runs into a new store: min %.2f s, median %.2f s: %.0f runs/s\n", n, v[1], v[int((NR + 1) / 2)], n / v[1]}'
a=$(date +%s.%N)
"$bin" merge --db "$out" "${shard_files[@]}" >/dev/null || [ $? -eq 1 ]
b=$(date +%s.%N)
echo "merge again (nothing new): $(echo "$b - $a" | bc) s, $(stat -c %s "$out") bytes"
