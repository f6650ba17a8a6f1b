#!/usr/bin/env bash
# What a run keeps (issue 16): history = "full" | "none" | a rate in Hz in the plan and
# --history over it (the stored histories' samples and rate; the metrics the same whatever is
# kept), the refusals, a metrics-only run's bytes in the store, and the progress lines of a
# campaign's phases on a terminal (script gives the run one), none when stderr is a pipe.
# usage: history.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
test_dirs "$1" "$2"

expect modes 0 'campaign history_modes: 5 runs' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/m.db"
# full: the 0.6 s at 1 kHz; none: no history row; 100 Hz: every 10th sample; 300 Hz of
# 1 kHz: every 3rd (k = round(1000 / 300)), at the rate kept, 1000 / 3 Hz
expect modes-kept 0 '^full\|601\|1000\.0 none\|\| 100\|61\|100\.0 sweep\|201\|333\.333 sweep\|201\|333\.333 $' -- \
  bash -c "sqlite3 '$tmp/m.db' \"SELECT r.label, h.samples, round(h.rate, 3) FROM run r LEFT JOIN history h USING (run_id) ORDER BY run_id\" | tr '\n' ' '"
# the metrics are the full run's, bit for bit, whatever is kept
expect modes-metrics 0 '^23\|23\|23\|0$' -- q "$tmp/m.db" "SELECT
  (SELECT count(*) FROM metric JOIN run USING (run_id) WHERE label = 'full'),
  (SELECT count(*) FROM metric JOIN run USING (run_id) WHERE label = 'none'),
  (SELECT count(*) FROM metric JOIN run USING (run_id) WHERE label = '100'),
  (SELECT count(*) FROM metric a JOIN run ra ON ra.run_id = a.run_id AND ra.label = 'full'
     JOIN metric b ON b.name = a.name JOIN run rb ON rb.run_id = b.run_id AND rb.label IN ('none', '100')
   WHERE a.value IS NOT b.value OR a.unit IS NOT b.unit)"
# the 100 Hz history is every 10th sample of the full one (runs 1 and 3)
expect modes-samples 0 'kept history: [0-9]+ channels, [0-9]+ samples, every 10-th' -- python3 "$src/tests/history_kept.py" "$src/docs/database.md" "$tmp/m.db" 1 3 10

# refused: above the run's rate, not positive, not a rate; each naming the field and value
expect refuse-above 2 'history = 2000 Hz: above the run.s rate of 1000 Hz; expected a rate from above 0 to 1000 Hz' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r.db" --param keep=2000
expect refuse-zero 2 'history_modes.lua:9: droptest.run: history = 0: expected "full", "none" or a rate in Hz above 0' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r.db" --param keep=0
expect refuse-negative 2 'droptest.run: history = -5: expected "full", "none" or a rate in Hz above 0' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r.db" --param keep=-5
expect refuse-word 2 'droptest.run: history = "half": expected' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r.db" --param keep=half
expect refuse-option 2 '--history fast: expected none, full or a rate in Hz above 0' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r.db" --history fast
expect refuse-option-above 2 '--history = 5000 Hz: above the run.s rate of 1000 Hz' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/r2.db" --history 5000
expect help 0 '--history none\|full\|RATE' -- "$bin" run --help

# --history over the plan's fields
expect override-none 0 'campaign history_modes: 5 runs' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/n.db" --history none
expect override-none-kept 0 '^0\|115$' -- q "$tmp/n.db" "SELECT (SELECT count(*) FROM history), (SELECT count(*) FROM metric)"
expect override-rate 0 'campaign history_modes: 5 runs' -- "$bin" run "$lua/history_modes.lua" --db "$tmp/o.db" --history 50
expect override-rate-kept 0 '^5\|31\|50\.0$' -- q "$tmp/o.db" "SELECT count(*), min(samples), max(rate) FROM history"

# a metrics-only run: at most 2 kB in the store, everything counted (2 000 runs)
expect bytes-run 0 'campaign sweep: 2000 runs' -- "$bin" run "$lua/sweep.lua" --db "$tmp/b.db" --param n=2000 --param history=none
bytes=$(q "$tmp/b.db" "PRAGMA wal_checkpoint(TRUNCATE)" >/dev/null; q "$tmp/b.db" "SELECT (SELECT page_count FROM pragma_page_count) * (SELECT page_size FROM pragma_page_size) / (SELECT count(*) FROM run)")
expect bytes-bound 0 '^ok$' -- bash -c "[ '$bytes' -le 2048 ] && echo ok || echo '$bytes bytes a run'"

# progress lines on a terminal: runs, a calibration's and a design's evaluations with the best
# objective so far, a report's conditions; none when stderr is not a terminal
cp "$src/campaigns/orifice_design.lua" "$src/campaigns/paper_calibrate.lua" "$tmp/"
cp -r "$src/campaigns/gears" "$src/campaigns/data" "$tmp/" 2>/dev/null
expect progress-design 0 '[0-9]+ / 300 evaluations, best mean efficiency 0\.8[0-9]+, ETA' -- script -qec "'$bin' run '$tmp/orifice_design.lua' --db '$tmp/p1.db'" /dev/null
expect progress-design-runs 0 '4 / 4 runs, 0 failed' -- script -qec "'$bin' run '$tmp/orifice_design.lua' --db '$tmp/p1b.db'" /dev/null
# a failed run's message erases the progress line first (it was written after it)
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\nlocal c = {}\nfor i = 1, 30 do c[i] = dt.condition { sink_speed = 2 + i * 0.05 } end\ndt.runs { gear = g, conditions = c, duration = 0.6, history = "none" }\ndt.run { gear = g, condition = dt.condition { sink_speed = 3, drop_mass = 100 } }\n' > "$tmp/mixfail.lua"
cp "$lua/gear.lua" "$tmp/gear.lua" 2>/dev/null
expect progress-cleared 3 $'\033\\[Kdroptest run: run 31 ' -- script -qec "'$bin' run '$tmp/mixfail.lua' --db '$tmp/p3.db' --jobs 1" /dev/null
expect progress-calibration 0 '[0-9]+ / 800 evaluations, best objective 0\.0[0-9]+, ETA' -- script -qec "'$bin' run '$tmp/paper_calibrate.lua' --db '$tmp/p2.db'" /dev/null
expect progress-report 0 '4 conditions, written' -- script -qec "'$bin' report --db '$tmp/p1.db' --out '$tmp/p1.md'" /dev/null
expect progress-report-stdout 1 '^0$' -- bash -c "script -qec \"'$bin' report --db '$tmp/p1.db'\" /dev/null | grep -c 'conditions, written'"
expect progress-pipe 1 '^0$' -- bash -c "'$bin' run '$tmp/orifice_design.lua' --db '$tmp/p3.db' 2>&1 | grep -Ec 'evaluations,|conditions,'"
expect progress-report-pipe 1 '^0$' -- bash -c "'$bin' report --db '$tmp/p1.db' --out '$tmp/p2.md' 2>&1 | grep -c 'conditions'"

# --resume keeps what the runs kept: another --history is refused (it mixed resolutions)
"$bin" run "$lua/sweep.lua" --db "$tmp/hres.db" --param n=3000 --history full >/dev/null 2>&1 &
pid=$!
wait_runs "$tmp/hres.db" 20
kill -INT $pid
wait $pid
expect history-resume-other 2 "was run with --history full; resume with the same parameters" -- "$bin" run "$lua/sweep.lua" --db "$tmp/hres.db" --param n=3000 --history 100 --resume
expect history-resume-same 0 'resuming campaign 1 \(sweep\)' -- "$bin" run "$lua/sweep.lua" --db "$tmp/hres.db" --param n=3000 --history full --resume

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
