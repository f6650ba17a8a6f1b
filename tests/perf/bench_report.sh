#!/usr/bin/env bash
# bench_report: `droptest report` on a campaign of 100 000 runs (make perf; docs/performance.md).
# A real campaign (tests/lua/report_sweep.lua: 24 theoretical drops, their histories then
# dropped: metrics-only runs) is replicated through SQL in one transaction into a campaign
# "bench sweep" of 250 sink speeds by 400 lift ratios, each run a copy of one of the 24 with its
# metrics (varied a little by condition) and its verdict. Then `report` is timed in each format
# (REPEAT times: min and median, s) and the HTML's bytes given; then the store is grown to a
# million runs (nine more campaigns, the Tables 3-4 metrics only) and the Tables 3-4 views and
# a one-condition report are timed on it.
# usage: bench_report.sh DROPTEST REPO WORKDIR [REPEAT]
set -eu
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
repo=$(cd "$2" && pwd)
. "$repo/tests/lib.sh" # metric_columns
dir=$3
repeat=${4:-5}
db=$dir/bench_report.db
rm -f "$db" "$db-wal" "$db-shm"
(cd "$repo/tests/lua" && "$bin" run report_sweep.lua --db "$db" >/dev/null) || true # its criteria fail on purpose
[ "$(sqlite3 "$db" "SELECT count(*) FROM run")" = 24 ]
t0=$(date +%s.%N)
sqlite3 "$db" <<SQL
PRAGMA foreign_keys = ON;
BEGIN;
DELETE FROM history;
INSERT INTO campaign (name, script, script_sha256, started_at, ended_at, status, droptest_version, host)
  SELECT 'bench sweep', script, script_sha256, started_at, ended_at, status, droptest_version, host
    FROM campaign WHERE campaign_id = 1;
INSERT INTO criterion (campaign_id, name, quantity, operator, limit_value, unit)
  SELECT 2, name, quantity, operator, limit_value, unit FROM criterion WHERE campaign_id = 1;
WITH RECURSIVE i(k) AS (SELECT 0 UNION ALL SELECT k + 1 FROM i WHERE k < 249),
               j(l) AS (SELECT 0 UNION ALL SELECT l + 1 FROM j WHERE l < 399)
INSERT OR IGNORE INTO condition (sink_speed, lift_ratio, release_height, drop_mass, attitude, horizontal_speed)
  SELECT 2 + k * 0.012, 0.5 + l * 0.00125, t.release_height, t.drop_mass, 0, 0
    FROM i, j, (SELECT * FROM condition WHERE condition_id = 1) t;
CREATE TEMP TABLE grid AS
  SELECT condition_id, 1 + condition_id % 24 AS template FROM condition WHERE condition_id > 24;
INSERT INTO run (campaign_id, gear_id, condition_id, source_id, status, started_at, wall_time, rtol,
                 steps, rhs_evals, jac_evals, root_evals, restarts, error_test_fails, nonlin_fails, tag)
  SELECT 2, t.gear_id, g.condition_id, t.source_id, 'ok', t.started_at, t.wall_time, t.rtol,
         t.steps, t.rhs_evals, t.jac_evals, t.root_evals, t.restarts, t.error_test_fails,
         t.nonlin_fails, t.tag
    FROM grid g JOIN run t ON t.run_id = g.template ORDER BY g.condition_id;
INSERT INTO run_metric (run_id, $(metric_columns "$db" ""))
  SELECT r.run_id, $(metric_columns "$db" "m." " * (1 + 0.0001 * (r.condition_id % 97))")
    FROM run r JOIN grid g USING (condition_id) JOIN run_metric m ON m.run_id = g.template
   WHERE r.campaign_id = 2;
INSERT INTO verdict (criterion_id, run_id, value, passed)
  SELECT k.criterion_id, m.run_id, m.value, m.value <= k.limit_value
    FROM criterion k JOIN run r ON r.campaign_id = k.campaign_id
    JOIN metric m ON m.run_id = r.run_id AND m.name = k.quantity WHERE k.campaign_id = 2;
COMMIT;
SQL
t1=$(date +%s.%N)
runs=$(sqlite3 "$db" "SELECT count(*) FROM run WHERE campaign_id = 2")
echo "store: $runs runs in campaign 'bench sweep', built in $(echo "$t1 - $t0" | bc) s, $(stat -c %s "$db") bytes"

# min and median of REPEAT runs of a command, s
timed() {
  local times=() a b
  for _ in $(seq "$repeat"); do
    a=$(date +%s.%N)
    "$@" >/dev/null
    b=$(date +%s.%N)
    times+=("$(echo "$b - $a" | bc)")
  done
  printf '%s\n' "${times[@]}" | sort -n | awk '{v[NR] = $1} END {printf "min %.2f s, median %.2f s", v[1], v[int((NR + 1) / 2)]}'
}
for f in md csv tex html; do
  echo "report --format $f: $(timed "$bin" report --db "$db" --campaign 'bench sweep' --format $f --out "$dir/bench_report.$f"), $(stat -c %s "$dir/bench_report.$f") bytes"
done

# a million runs: nine more campaigns like it, with the five metrics of Tables 3-4
sqlite3 "$db" <<'SQL'
BEGIN;
WITH RECURSIVE c(n) AS (SELECT 1 UNION ALL SELECT n + 1 FROM c WHERE n < 9)
INSERT INTO campaign (name, script, started_at, status, droptest_version, host)
  SELECT 'bench copy ' || n, script, started_at, status, droptest_version, host
    FROM c, campaign WHERE campaign_id = 2;
INSERT INTO run (campaign_id, gear_id, condition_id, source_id, status, started_at, tag)
  SELECT k.campaign_id, r.gear_id, r.condition_id, r.source_id, r.status, r.started_at, r.tag
    FROM campaign k JOIN run r ON r.campaign_id = 2 WHERE k.name LIKE 'bench copy %'
   ORDER BY k.campaign_id, r.run_id;
INSERT INTO run_metric (run_id, max_cg_displacement, max_stroke, max_tire_force, system_energy,
                        strut_energy)
  SELECT r.run_id, m.max_cg_displacement, m.max_stroke, m.max_tire_force, m.system_energy,
         m.strut_energy
    FROM run r JOIN campaign k ON k.campaign_id = r.campaign_id AND k.name LIKE 'bench copy %'
    JOIN run o ON o.campaign_id = 2 AND o.condition_id = r.condition_id
    JOIN run_metric m ON m.run_id = o.run_id;
COMMIT;
SQL
echo "store: $(sqlite3 "$db" "SELECT count(*) FROM run") runs, $(stat -c %s "$db") bytes"
cid=$(sqlite3 "$db" "SELECT max(campaign_id) FROM campaign")
cond=$(sqlite3 "$db" "SELECT condition_id FROM run WHERE campaign_id = $cid LIMIT 1 OFFSET 5000")
echo "table34 of one campaign and condition: $(timed sqlite3 "$db" "SELECT * FROM table34 WHERE campaign_id = $cid AND condition_id = $cond")"
echo "table34_error of one campaign and condition: $(timed sqlite3 "$db" "SELECT * FROM table34_error WHERE campaign_id = $cid AND condition_id = $cond")"
echo "table34 of one campaign (100 000 rows): $(timed sqlite3 "$db" "SELECT count(*) FROM table34 WHERE campaign_id = $cid")"
echo "report --sink 3.2 of a copy (the summary and 400 conditions' Tables 3-4): $(timed "$bin" report --db "$db" --campaign 'bench copy 9' --sink 3.2)"
echo "report --format md of the first 100 000-run campaign: $(timed "$bin" report --db "$db" --campaign 'bench sweep' --format md)"
