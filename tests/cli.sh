#!/usr/bin/env bash
# The command line as a user meets it: --help on every verb, exit codes (0 ok, 1 run failed,
# 2 bad arguments or input), messages that name the option or file, JSON keys, CSV layout.
# usage: cli.sh DROPTEST SOURCE_DIR
set -u
bin=$1
src=$2
gear=$src/campaigns/gears/paper_mlg.lua
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/lib.sh"

expect top-help 0 'simulate' -- "$bin" --help
expect help-verb 0 'usage: droptest simulate' -- "$bin" help simulate
expect simulate-help 0 'Exit codes: 0 ok, 1' -- "$bin" simulate --help
expect version 0 '^droptest [0-9]' -- "$bin" --version

# the stored history, read by the Python reader docs/database.md gives (python3 where there is one)
"$bin" simulate --gear "$gear" --sink 5 --db "$tmp/reader.db" --csv "$tmp/reader.csv" >/dev/null 2>&1
if command -v python3 >/dev/null; then
  expect history-reader 0 '^history reader: 13 channels, 13013 samples checked$' -- python3 "$src/tests/history_reader.py" "$src/docs/database.md" "$tmp/reader.db" 1 "$tmp/reader.csv"
else
  echo "history-reader: skipped, no python3"
fi
expect no-verb 2 'usage: droptest VERB' -- "$bin"
expect unknown-verb 2 "unknown verb 'fly'" -- "$bin" fly
expect no-gear 2 '--gear FILE is required' -- "$bin" simulate --sink 5
expect no-sink 2 '--sink V \(m/s\) or --height H \(m\) is required' -- "$bin" simulate --gear "$gear"
expect height-negative 2 "^droptest simulate: --height -1 m: expected 0 to 20 m$" -- "$bin" simulate --gear "$gear" --height -1
expect height-high 2 "^droptest simulate: --height 20.5 m: expected 0 to 20 m$" -- "$bin" simulate --gear "$gear" --height 20.5
expect bad-number 2 "--sink = 'abc': expected a number, with a unit or not" -- "$bin" simulate --gear "$gear" --sink abc
expect bad-lift 2 'lift_ratio = 1.5: expected 0 to 1 \(Eq. 10' -- "$bin" simulate --gear "$gear" --sink 5 --lift 1.5
expect bad-model 2 "--model 'rigg': expected theoretical, reduced-mass or rig" -- "$bin" simulate --gear "$gear" --sink 5 --model rigg
expect bad-option 2 "unknown or incomplete option '--sinc'" -- "$bin" simulate --gear "$gear" --sinc 5
expect missing-gear 2 "cannot open $tmp/none.lua" -- "$bin" simulate --gear "$tmp/none.lua" --sink 5
sed 's/sprung_mass = 9200/sprung_mass = -1/' "$gear" >"$tmp/bad.lua"
expect bad-gear 2 "$tmp/bad.lua: sprung_mass = -1 kg: expected a mass above 0 kg" -- "$bin" simulate --gear "$tmp/bad.lua" --sink 5
expect run-failed 1 'run failed: effective mass 9.97413 kg is not above the unsprung mass' -- "$bin" simulate --gear "$gear" --model reduced-mass --sink 0.1
expect bad-rtol 2 'droptest simulate: rtol = 0.5: expected 1e-12 to 1e-2' -- "$bin" simulate --gear "$gear" --sink 5 --rtol 0.5
# one condition is one run: simulate's --sink and --height, and a campaign's condition by speed
# or by height, store one condition and the same figures (before: simulate stored no release
# height, so one run had two conditions, and --height ran a fall from it where a campaign ran
# from touchdown, so one condition had two runs)
one=$tmp/one.db
"$bin" simulate --gear "$gear" --sink 5 --db "$one" >/dev/null
"$bin" simulate --gear "$gear" --height "$(awk 'BEGIN { printf "%.17g", 25 / (2 * 9.80665) }')" --db "$one" >/dev/null
"$bin" run "$src/tests/lua/one_condition.lua" --db "$one" >/dev/null
expect one-condition 0 '^4 +1 +1 +1$' -- "$bin" sql --db "$one" "SELECT count(*), count(DISTINCT round(c.sink_speed, 9)), count(DISTINCT round(c.release_height, 9)), count(DISTINCT round(m.value, 3)) FROM run r JOIN condition c USING (condition_id) JOIN metric m ON m.run_id = r.run_id AND m.name = 'time_max_tire_force'"
expect one-condition-figures 0 '^4 +1$' -- "$bin" sql --db "$one" "SELECT count(*), count(DISTINCT round(value, 0)) FROM metric WHERE name = 'max_tire_force'"

expect table 0 'maximum shock-absorber stroke +[0-9.]+ mm' -- "$bin" simulate --gear "$gear" --sink 5
for key in max_cg_displacement max_stroke max_tire_force max_strut_force system_energy \
  strut_energy strut_efficiency load_factor; do
  expect "json-$key" 0 "\"$key\":[[:space:]]+[0-9.e+-]+" -- "$bin" simulate --gear "$gear" --sink 5 --json
done
expect json-reduced 0 '"effective_mass":[[:space:]]+[0-9]' -- "$bin" simulate --gear "$gear" --sink 5 --model reduced-mass --json

# CSV: a header naming every channel with its unit, then one row per sample from t = 0
"$bin" simulate --gear "$gear" --sink 5 --duration 0.1 --rate 500 --csv "$tmp/h.csv" >/dev/null
expect csv-header 0 '^time \[s\],cg_displacement \[m\],stroke \[m\],tire_deflection \[m\],cg_velocity \[m/s\],axle_velocity \[m/s\],air_force \[N\],oil_force \[N\],friction_force \[N\],limit_force \[N\],strut_force \[N\],tire_force \[N\],lift \[N\]$' -- head -1 "$tmp/h.csv"
expect csv-rows 0 '^51$' -- bash -c "tail -n +2 '$tmp/h.csv' | wc -l"
expect csv-last 0 '^0.1,' -- tail -1 "$tmp/h.csv"
expect csv-unwritable 2 "--csv $tmp/no/dir/h.csv: cannot write" -- "$bin" simulate --gear "$gear" --sink 5 --csv "$tmp/no/dir/h.csv"
mkdir "$tmp/dir"
expect csv-onto-dir 2 "--csv $tmp/dir: cannot write: it is a folder" -- "$bin" simulate --gear "$gear" --sink 5 --csv "$tmp/dir"
expect csv-nothing-left 0 '^none$' -- bash -c "ls -A '$tmp' | grep '^\.' || echo none"

# The results store from the command line
db=$tmp/c.db
expect sql-help 0 'usage: droptest sql' -- "$bin" sql --help
expect report-help 0 'usage: droptest report' -- "$bin" report --help
expect store-1 0 'stored as run 1 in .*c.db \(campaign simulate\)' -- "$bin" simulate --gear "$gear" --sink 5 --db "$db"
expect store-2 0 'stored as run 2' -- "$bin" simulate --gear "$gear" --sink 6 --db "$db"
expect store-failed 1 'effective mass' -- "$bin" simulate --gear "$gear" --model reduced-mass --sink 0.1 --db "$db"
expect sql-table 0 '^run_id +source +status' -- "$bin" sql --db "$db" "SELECT run_id, source, status FROM run_overview ORDER BY run_id"
expect sql-failed-kept 0 '^3 +failed +effective mass 9.97413 kg is not above the unsprung mass' -- "$bin" sql --db "$db" "SELECT run_id, status, message FROM run WHERE status = 'failed'"
# what a verb prints is checked to have reached standard output, for every verb
i=0
for v in "sql sql --db '$db' 'SELECT * FROM run'" "sql sql --json --db '$db' 'SELECT * FROM run'" \
         "sql sql --db '$db' 'SELECT 1'" "simulate simulate --gear '$gear' --sink 5" \
         "simulate simulate --json --gear '$gear' --sink 5" "sql help sql"; do
  i=$((i + 1))
  expect "stdout-full-$i" 2 "^droptest ${v%% *}: standard output: write failed: " -- bash -c "'$bin' ${v#* } >/dev/full"
done
expect sql-csv 0 '^run_id,sink_speed$' -- "$bin" sql --db "$db" --csv "SELECT run_id, sink_speed FROM run_overview"
# no statement ("" or a comment only): refused, not exit 0 with no document on stdout
expect sql-json-none 2 'the SQL text holds no statement' -- "$bin" sql --db "$db" --json ' -- nothing'
expect sql-json 0 '"sink_speed":[[:space:]]+6' -- "$bin" sql --db "$db" --json "SELECT run_id, sink_speed FROM run_overview"
expect sql-syntax 2 "c.db: SQL error: near \"SELEC\": syntax error" -- "$bin" sql --db "$db" "SELEC 1"
expect sql-readonly 2 'c.db: refused: writing to the table run; droptest sql only reads the store' -- "$bin" sql --db "$db" "DELETE FROM run"
# sql only reads: whatever would write a file, the schema or the connection is refused before
# anything runs (exit 2, nothing printed, no file made)
expect sql-vacuum-into 2 "refused: the statement VACUUM INTO '$tmp/copy.db' would write" -- "$bin" sql --db "$db" "VACUUM INTO '$tmp/copy.db'"
expect sql-vacuum-no-file 0 '^none$' -- bash -c "ls '$tmp/copy.db' 2>/dev/null || echo none"
expect sql-writable-schema 2 'refused: PRAGMA writable_schema = 1' -- "$bin" sql --db "$db" "PRAGMA writable_schema = 1"
expect sql-temp-table 2 'refused: a temporary table' -- "$bin" sql --db "$db" "CREATE TEMP TABLE t AS SELECT * FROM run"
expect sql-checkpoint 2 'refused: PRAGMA wal_checkpoint' -- "$bin" sql --db "$db" "PRAGMA wal_checkpoint(TRUNCATE)"
expect sql-attach 2 'refused: ATTACH' -- "$bin" sql --db "$db" "ATTACH '$tmp/other.db' AS other"
expect sql-attach-no-file 0 '^none$' -- bash -c "ls '$tmp/other.db' 2>/dev/null || echo none"
expect sql-extension 2 'refused: the function load_extension\(\)' -- "$bin" sql --db "$db" "SELECT load_extension('libm.so.6')"
expect sql-checked-first 1 '^0$' -- bash -c "'$bin' sql --db '$db' \"SELECT 'printed'; DELETE FROM run\" 2>&1 | grep -c printed"
# a table-valued pragma that does not only read (pragma_journal_mode runs its PRAGMA as the
# statement steps) is refused with the rest of the text, before the first result prints
expect sql-pragma-table 2 '^droptest sql: [^ ]+: refused: PRAGMA journal_mode \(as the table pragma_journal_mode\); droptest sql only reads the store$' -- "$bin" sql --db "$db" "SELECT 'printed' AS a; SELECT * FROM pragma_journal_mode"
expect sql-pragma-table-count 2 'refused: PRAGMA OPTIMIZE \(as the table PRAGMA_OPTIMIZE\)' -- "$bin" sql --db "$db" "SELECT 'printed' AS a; SELECT count(*) FROM PRAGMA_OPTIMIZE"
expect sql-pragma-table-nothing 1 '^0$' -- bash -c "'$bin' sql --db '$db' \"SELECT 'printed' AS a; SELECT * FROM pragma_journal_mode\" 2>&1 | grep -c printed"
expect sql-pragma-table-read 0 '^"run_id"$' -- "$bin" sql --db "$db" --csv "SELECT name FROM pragma_table_info('run') LIMIT 1; SELECT * FROM pragma_user_version"
# an escape sequence in a cell does not reach the terminal through the aligned table (as ?);
# CSV and JSON are data, and keep the text as stored
expect sql-term-table 0 '^\?\[2Jx\?\]0;t\?  \?$' -- "$bin" sql --db "$db" "SELECT char(27) || '[2Jx' || char(27) || ']0;t' || char(7) AS t, char(127) AS u"
expect sql-term-header 0 '^a\?b *$' -- "$bin" sql --db "$db" "SELECT 1 AS \"a$(printf '\033')b\""
expect sql-term-csv 0 '^"1b5b324a78"$' -- bash -c "'$bin' sql --db '$db' --csv \"SELECT char(27) || '[2Jx' AS t\" | tail -1 | od -An -tx1 | tr -d ' \\n' | sed 's/^22\\(.*\\)220a$/\\\"\\1\\\"/'"
# --json gives numbers as stored: an integer above 2^53 exactly, a real so that it reads back
# equal (every stored metric, against the exact text of SQLite's quote()), an infinity as null
cp "$db" "$tmp/num.db"
sqlite3 "$tmp/num.db" "CREATE TABLE numbers (i INTEGER, d REAL, f REAL, inf REAL); INSERT INTO numbers VALUES (9007199254740993, 0.1 + 0.2, 5, 1e999)"
expect sql-json-exact 0 '^exact$' -- bash -c "'$bin' sql --db '$tmp/num.db' --json 'SELECT * FROM numbers' | python3 -c '
import json, sys
r = json.load(sys.stdin)[0]
ok = r[\"i\"] == 2**53 + 1 and r[\"d\"] == 0.1 + 0.2 and r[\"f\"] == 5.0 and type(r[\"f\"]) is float and r[\"inf\"] is None
print(\"exact\" if ok else r)'"
"$bin" sql --db "$db" --json "SELECT run_id || name AS k, value FROM metric" >"$tmp/metrics.json"
sqlite3 -separator ' ' "$db" "SELECT run_id || name, quote(value) FROM metric" >"$tmp/metrics.txt"
expect sql-json-metrics 0 '^[1-9][0-9]* equal$' -- python3 -c "
import json
got = {r['k']: r['value'] for r in json.load(open('$tmp/metrics.json'))}
want = {k: float(v) for k, v in (l.split() for l in open('$tmp/metrics.txt'))}
print(len(want), 'equal' if got == want and want else 'differ')"
expect sql-csv-exact 0 '^9007199254740993,0.30000000000000004,5.0,inf$' -- "$bin" sql --db "$tmp/num.db" --csv "SELECT * FROM numbers"
# CSV injection by another route than the reports: a text cell that a spreadsheet would take
# for a formula is quoted and led by ', a number that starts with '-' stays a number
expect sql-csv-formula 0 "^\"'=HYPERLINK\\(\"\"x\"\"\\)\",-5,\"plain\"\$" -- "$bin" sql --db "$tmp/num.db" --csv "SELECT '=HYPERLINK(\"x\")' AS t, -5 AS n, 'plain' AS p"
expect sql-pragma-read 0 '^0 +run_id ' -- "$bin" sql --db "$db" "PRAGMA table_info(run)"
expect sql-missing 2 "$tmp/none.db: cannot open" -- "$bin" sql --db "$tmp/none.db" "SELECT 1"
expect sqlite3-shell 0 '^3$' -- sqlite3 "$db" "SELECT count(*) FROM run"
expect report-md 0 '^\| Theoretical simulation \| 495\.[0-9]+ \| 434\.[0-9]+ \|' -- "$bin" report --db "$db" --sink 5
expect report-html 0 '<table class="table34">' -- "$bin" report --db "$db" --format html --conditions all
expect report-tex 0 'begin\{tabular\}' -- "$bin" report --db "$db" --format tex --conditions all
expect report-csv 0 '^"?simulate"?,5,1,' -- "$bin" report --db "$db" --format csv --conditions all
expect report-format 2 "--format 'docx': expected md, csv, tex, html or pdf" -- "$bin" report --db "$db" --format docx
expect report-campaign 2 "no campaign named 'nope'" -- "$bin" report --db "$db" --campaign nope
expect report-sink 2 "has no successful run at 9 m/s" -- "$bin" report --db "$db" --sink 9
"$bin" report --db "$db" --conditions all --out "$tmp/r.md" >/dev/null
expect report-out 0 'Theoretical simulation' -- cat "$tmp/r.md"
expect report-out-bad 2 "--out $tmp/no/r.md: cannot write" -- "$bin" report --db "$db" --out "$tmp/no/r.md"
# The rig model (docs/rig-file.md). Eq. 16 for N = 1 on the paper's bench: p = N (M_C + M_U) g
# / (n pi R^2) with 9400 kg, four actuators of R = 0.1 m; the report prints it in MPa.
rig=$src/campaigns/rigs/paper_rig.lua
eq16=$(awk 'BEGIN { printf "%.4f", 9400 * 9.80665 / (4 * atan2(0, -1) * 0.1 * 0.1) / 1e6 }')
expect rig-eq16 0 "gauge pressure set-point \(Eq. 16\) +$eq16 MPa" -- "$bin" simulate --gear "$gear" --model rig --rig "$rig" --sink 5
expect rig-eq16-ratio 0 'n p pi R\^2 / weight \(Eq. 16\) +1\.000000' -- "$bin" simulate --gear "$gear" --model rig --rig "$rig" --sink 5
expect rig-needs-rig 2 '--model rig needs --rig FILE' -- "$bin" simulate --gear "$gear" --model rig --sink 5
expect rig-only-rig 2 '--rig FILE is for --model rig' -- "$bin" simulate --gear "$gear" --rig "$rig" --sink 5
printf 'return { name = "bad", actuator = { count = 4, radius = 0.1, rod_mass = 5, stroke = 0.9,\n pad = { stiffness = 0 } }, wheel = { inertia = 1 } }\n' > "$tmp/bad_rig.lua"
expect rig-bad-file 2 "$tmp/bad_rig.lua: actuator.pad.stiffness = 0 N/m: expected a pad stiffness above 0" -- "$bin" simulate --gear "$gear" --model rig --rig "$tmp/bad_rig.lua" --sink 5
expect rig-json 0 '"spin_up_time":[[:space:]]+0\.0[0-9]+' -- "$bin" simulate --gear "$gear" --model rig --rig "$rig" --sink 5 --horizontal-speed 30 --attitude 5 --json
expect rig-attitude-vertical 1 'attitude = 0.0872665 rad: the theoretical model drops vertically' -- "$bin" simulate --gear "$gear" --sink 5 --attitude 5
"$bin" simulate --gear "$gear" --model rig --rig "$rig" --sink 5 --db "$tmp/rig.db" --csv "$tmp/rig.csv" >/dev/null
expect rig-stored 0 '^paper lift-simulation drop rig\|rig\|21$' -- sqlite3 "$tmp/rig.db" "SELECT g.name, s.name, json_array_length(h.channels) FROM run JOIN rig g USING (rig_id) JOIN source s USING (source_id) JOIN history h USING (run_id)"
expect rig-csv 0 'piston_travel \[m\],actuator_pressure \[Pa\],drag_force \[N\]' -- head -1 "$tmp/rig.csv"

# A store the user may only read (a 444 file in a 555 folder, not as root: as nobody when the
# tests run as root). The read-only verbs open it read-only and leave nothing beside it; a WAL
# store with no -shm file to read through is read as the file alone when no commit waits in its
# -wal file, and refused plainly when one does; an old store asks to be migrated by a verb
# that writes.
if [ "$(id -u)" -ne 0 ]; then
  reader=()
elif command -v setpriv >/dev/null; then
  reader=(setpriv --reuid="$(id -u nobody)" --regid="$(id -g nobody)" --clear-groups)
elif command -v runuser >/dev/null; then
  reader=(runuser -u nobody --)
else
  reader=(skip)
fi
if [ "${reader[0]:-}" = skip ]; then
  echo "skipped the read-only store tests: running as root without setpriv or runuser to drop it"
else
  ro=$(mktemp -d)
  trap 'chmod -R u+w "$ro"; rm -rf "$tmp" "$ro"' EXIT
  chmod 755 "$ro"
  mkdir "$ro/store" "$ro/pending" "$ro/stale" "$ro/old" "$ro/out"
  chmod 777 "$ro/out"
  sqlite3 "$db" "PRAGMA wal_checkpoint(TRUNCATE)" >/dev/null
  cp "$db" "$ro/store/c.db"
  # a commit still in the -wal file, copied while the writer had the store open
  cp "$db" "$ro/p.db"
  printf 'CREATE TABLE extra (x); INSERT INTO extra VALUES (42);\n.shell for f in db db-wal db-shm; do cp %s.$f %s.$f; done\n' \
    "$ro/p" "$ro/stale/c" | sqlite3 "$ro/p.db" >/dev/null
  cp "$ro/stale/c.db" "$ro/stale/c.db-wal" "$ro/pending/"
  cp "$db" "$ro/old/c.db"
  sqlite3 "$ro/old/c.db" "PRAGMA user_version = 7" >/dev/null
  chmod 444 "$ro"/*/c.db*
  chmod 555 "$ro/store" "$ro/pending" "$ro/stale" "$ro/old"
  sum_before=$(cat "$ro"/*/c.db* | md5sum)
  expect ro-sql 0 '^3$' -- "${reader[@]}" "$bin" sql --db "$ro/store/c.db" "SELECT count(*) AS n FROM run"
  expect ro-report 0 '^\| Theoretical simulation \| 495\.' -- "${reader[@]}" "$bin" report --db "$ro/store/c.db" --sink 5
  expect ro-plot 0 '' -- "${reader[@]}" "$bin" plot --db "$ro/store/c.db" --run 1 --kind time --out "$ro/out/p.svg"
  # drawn, not only begun: one run's curves, in one colour (tests/svg_probe.awk)
  expect ro-plot-drawn 0 '^curves 1 points [0-9]{3,} legend 1 .* closed 1( |$)' -- bash -c "awk -f '$src/tests/svg_probe.awk' '$ro/out/p.svg' | paste -sd ' '"
  expect ro-sql-write 2 'refused: writing to the table run' -- "${reader[@]}" "$bin" sql --db "$ro/store/c.db" "DELETE FROM run"
  expect ro-nothing-beside 0 '^c\.db$' -- ls "$ro/store"
  expect ro-stale-wal 0 '^42$' -- "${reader[@]}" "$bin" sql --db "$ro/stale/c.db" "SELECT x FROM extra"
  expect ro-pending-wal 2 "pending/c.db: cannot read it from a folder you may not write: its write-ahead log .*pending/c.db-wal holds commits not yet in the file" -- "${reader[@]}" "$bin" sql --db "$ro/pending/c.db" "SELECT x FROM extra"
  expect ro-old 2 'old/c.db: schema version 7 must be migrated to 14; open it once for writing' -- "${reader[@]}" "$bin" report --db "$ro/old/c.db"
  expect ro-untouched 0 "^$sum_before\$" -- bash -c "cat '$ro'/*/c.db* | md5sum"
  # in a shared folder a reader leaves SQLite's -wal and -shm files, its own: the store's
  # owner, another user, is then told which file stops it writing
  if [ "$(id -u)" -eq 0 ] && [ "${reader[0]}" = setpriv ] && id daemon >/dev/null 2>&1; then
    mkdir -m 777 "$ro/shared"
    cp "$db" "$ro/shared/c.db"
    chown daemon "$ro/shared/c.db"
    "${reader[@]}" "$bin" sql --db "$ro/shared/c.db" "SELECT 1" >/dev/null
    expect ro-shared-writer 2 'shared/c.db-(wal|shm) is not writable for you \(left by another user' -- setpriv --reuid="$(id -u daemon)" --regid="$(id -g daemon)" --clear-groups "$bin" simulate --gear "$gear" --sink 5 --db "$ro/shared/c.db"
  fi
fi

cp "$tmp/h.csv" "$tmp/text.db"
expect store-not-db 2 "$tmp/text.db: not a droptest database" -- "$bin" simulate --gear "$gear" --sink 5 --db "$tmp/text.db"

# stdout is what was asked for, stderr the talk (docs/cli.md): JSON and CSV that parse
cat >"$tmp/asked.lua" <<LUA
local dt = require "droptest"
dt.campaign "asked"
local g = dt.gear "$gear"
dt.runs { gear = g, duration = 0.3, sweep = { sink_speed = {3, 4} } }
dt.criterion "max_stroke <= 1 mm"
function on_finish(s) print("hook talk") end
dt.report { format = "csv" }
LUA
sed -i "s|dt.gear \"$gear\"|dt.gear \"$(basename "$gear")\"|" "$tmp/asked.lua"
cp "$gear" "$tmp/"
"$bin" run "$tmp/asked.lua" --db "$tmp/asked.db" >"$tmp/asked.out" 2>"$tmp/asked.err"
expect asked-run-exit 0 '^1$' -- bash -c "'$bin' run '$tmp/asked.lua' --db '$tmp/asked2.db' >/dev/null 2>&1; echo \$?"
expect asked-run-csv 0 '^csv 3 rows$' -- python3 -c "import csv, sys; r = [x for x in csv.reader(open(sys.argv[1])) if x]; assert len({len(x) for x in r}) == 1, r; print('csv', len(r), 'rows')" "$tmp/asked.out"
expect asked-run-talk 0 '^hook talk$' -- cat "$tmp/asked.err"
expect asked-run-summary 0 '^campaign asked: 2 runs' -- cat "$tmp/asked.err"
expect asked-run-failed 0 '^criteria failed: 2 of 2 verdicts$' -- cat "$tmp/asked.err"
expect asked-run-dry 0 '^campaign asked \(.*\): dry run' -- bash -c "'$bin' run '$tmp/asked.lua' --dry-run 2>/dev/null"
expect asked-sim-json 0 '^json ok$' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --json --db '$tmp/asked.db' 2>'$tmp/sim.err' | python3 -c 'import json, sys; d = json.load(sys.stdin); assert d[\"status\"] == \"ok\"; print(\"json ok\")'"
expect asked-sim-stored-stderr 0 '^  stored as run [0-9]+ in ' -- cat "$tmp/sim.err"
expect asked-sim-table 0 '^0$' -- bash -c "'$bin' simulate --gear '$gear' --sink 5 --db '$tmp/asked.db' 2>/dev/null | grep -c 'stored as run'; true"
expect asked-report-csv 0 '^csv ok$' -- bash -c "'$bin' report --db '$tmp/asked.db' --campaign asked --format csv 2>/dev/null | python3 -c 'import csv, sys; r = [x for x in csv.reader(sys.stdin) if x]; assert len(r) == 3 and len({len(x) for x in r}) == 1; print(\"csv ok\")'"
expect asked-sql-csv 0 '^csv ok$' -- bash -c "'$bin' sql --db '$tmp/asked.db' --csv 'SELECT run_id, label FROM run' 2>/dev/null | python3 -c 'import csv, sys; r = list(csv.reader(sys.stdin)); assert r[0] == [\"run_id\", \"label\"] and len(r) == 5, r; print(\"csv ok\")'"
# a gear file's print goes to stderr: simulate --json stays JSON (the print was in it)
{ echo "print('gear talk')"; cat "$gear"; } >"$tmp/talk_gear.lua"
expect asked-gear-print 0 '^json ok$' -- bash -c "'$bin' simulate --gear '$tmp/talk_gear.lua' --sink 5 --json 2>/dev/null | python3 -c 'import json, sys; json.load(sys.stdin); print(\"json ok\")'"
expect asked-gear-print-stderr 0 '^gear talk$' -- bash -c "'$bin' simulate --gear '$tmp/talk_gear.lua' --sink 5 --json 2>&1 >/dev/null"
# sql --json of several statements: one document, an array of each statement's array; one
# statement's result as before, its array of objects
expect sql-json-several 0 '^\[\[1, 2\], \[3\], \[\]\]$' -- bash -c "'$bin' sql --db '$tmp/asked.db' --json 'SELECT 1 AS a UNION ALL SELECT 2; SELECT 3 AS b; SELECT 4 WHERE 0' | python3 -c 'import json, sys; d = json.load(sys.stdin); print([[list(o.values())[0] for o in s] for s in d])'"
expect sql-json-one 0 '^\[\{.a.: 1\}\]$' -- bash -c "'$bin' sql --db '$tmp/asked.db' --json 'SELECT 1 AS a' | python3 -c 'import json, sys; print(json.load(sys.stdin))'"
expect sql-json-error-nothing 0 '^0 2$' -- bash -c "'$bin' sql --db '$tmp/asked.db' --json 'SELECT 1; SELECT abs(-9223372036854775808)' 2>/dev/null | wc -c | tr '\\n' ' '; echo \${PIPESTATUS[0]}"
# one exit-code table: docs/cli.md's codes are those of --help, run --help, README and lua-api.md
codes=$(grep -oE '^\| [0-9]+ \|' "$src/docs/cli.md" | tr -dc '0-9\n' | sort -n | tr '\n' ' ')
expect exit-codes-table 0 '^0 1 2 3 124 130 143 $' -- echo "$codes"
for c in $codes; do
  expect "exit-code-$c-help" 0 "[^0-9]$c[^0-9]" -- "$bin" --help
  expect "exit-code-$c-readme" 0 "[^0-9]$c[^0-9]" -- bash -c "sed -n '/^Every verb takes/,/^\$/p' '$src/README.md'"
  expect "exit-code-$c-lua-api" 0 "\\*\\*$c\\*\\*" -- cat "$src/docs/lua-api.md"
  expect "exit-code-$c-run-help" 0 "[^0-9]$c[^0-9]" -- bash -c "'$bin' run --help | sed -n '/^Exit codes/,\$p' | tr '\\n' ' '"
done
expect help-version 0 'droptest --version +print the version' -- "$bin" --help

# the second gear of docs/gear-file.md loads and drops, and holds to the hand energy balance
# worked out there: E = 1/2 M V^2 = 34 189 J, stroke 0.264 m and load factor 2.0 at 3.048 m/s
bj=$src/campaigns/gears/bizjet_mlg.lua
expect bizjet-limit 0 '^bizjet ok$' -- bash -c "'$bin' simulate --gear '$bj' --sink 3.048 --json | python3 -c '
import json, sys
m = json.load(sys.stdin)[\"metrics\"]
e = 0.5 * 7360 * 3.048 ** 2
assert abs(m[\"drop_mass\"] - 7360) < 1e-9, m[\"drop_mass\"]
assert abs(m[\"system_energy\"] / e - 1) < 0.03, (m[\"system_energy\"], e)
assert abs(m[\"max_stroke\"] / 0.264 - 1) < 0.05, m[\"max_stroke\"]
assert abs(m[\"load_factor\"] / 2.0 - 1) < 0.10, m[\"load_factor\"]
assert m[\"max_stroke\"] < 0.280, m[\"max_stroke\"]
print(\"bizjet ok\")'"
expect bizjet-reserve 0 '^reserve ok$' -- bash -c "'$bin' simulate --gear '$bj' --sink 3.658 --json | python3 -c '
import json, sys
m = json.load(sys.stdin)[\"metrics\"]
assert m[\"max_stroke\"] < 0.300, m[\"max_stroke\"]
print(\"reserve ok\")'"
# did you mean: a misspelt verb or option gets the nearest known one
expect verb-near 2 "unknown verb 'simulat'; did you mean 'simulate'\?" -- "$bin" simulat
expect option-near 2 "unknown or incomplete option '--snk'; did you mean '--sink'\?" -- "$bin" simulate --gear "$gear" --snk 5
expect option-near-report 2 "unknown or incomplete option '--uints=si'; did you mean '--units'\?" -- "$bin" report --uints=si
# check: each file validated without running, every problem at file:line, exit 0 or 2
sed -e 's/stroke = 0.480, /stroke = "480 kg",/' "$gear" >"$tmp/kind_gear.lua"
sed -e 's/polytropic = 1.1,/polytopic = 1.1,/' "$gear" >"$tmp/typo_gear.lua"
printf 'local dt = require "droptest"\nlocal g = dt.gear("gear.lua")\ndt.run{gear = g, condition = dt.condition{sink_speed = 3, lift_ratoi = 1}}\n' >"$tmp/typo_campaign.lua"
cp "$gear" "$tmp/gear.lua"
expect check-good 0 'paper_mlg.lua: a gear file, good' -- "$bin" check "$gear" "$src/campaigns/rigs/paper_rig.lua" "$src/campaigns/paper_tables.lua" "$src/tests/fuzz/replay/crlf.csv"
expect check-kind 2 "kind_gear.lua:16: strut.stroke = '480 kg': kg is a mass \(kg\), expected a length" -- "$bin" check "$tmp/kind_gear.lua"
expect check-typo 2 "typo_gear.lua:23: unknown field 'strut.air.polytopic' .*did you mean 'polytropic'\?" -- "$bin" check "$tmp/typo_gear.lua" "$gear"
expect check-count 2 "1 of 2 files with problems" -- "$bin" check "$tmp/typo_gear.lua" "$gear"
expect check-campaign 2 "typo_campaign.lua:3: droptest.condition: unknown field 'lift_ratoi' .*did you mean 'lift_ratio'\?" -- "$bin" check "$tmp/typo_campaign.lua"
# a campaign's problem is said as the other files' are, at file:line first: not run's
# "droptest run: " and its stack traceback through droptest's own Lua half (droptest:558)
printf 'local dt = require "droptest"\ndt.criterion "max_strok <= 0.43"\n' >"$tmp/crit_campaign.lua"
expect check-campaign-line 2 "^[^ ]*crit_campaign.lua:2: criterion 'max_strok <= 0.43': unknown quantity 'max_strok' .*did you mean 'max_stroke'\?$" -- "$bin" check "$tmp/crit_campaign.lua"
expect check-campaign-no-traceback 0 '^0$' -- bash -c "'$bin' check '$tmp/crit_campaign.lua' 2>&1 | grep -c 'droptest run\|traceback\|droptest:[0-9]' || true"
# a file whose name starts with '-', after "--": a gear and a campaign (which check ran as
# run's options: "unknown or incomplete option")
cp "$gear" "$tmp/-dash_gear.lua"
printf 'local dt = require "droptest"\ndt.campaign("dash")\n' >"$tmp/-dash_campaign.lua"
expect check-dashdash 0 '^-dash_campaign.lua: a campaign, good$' -- bash -c "cd '$tmp' && '$bin' check -- -dash_gear.lua -dash_campaign.lua"
expect check-record 2 "bad_unit.csv:[0-9]+: " -- "$bin" check "$src/tests/fuzz/replay/bad_unit.csv"
expect check-missing 2 "none.lua: cannot open" -- "$bin" check "$tmp/none.lua"
expect check-nothing 2 'no file given' -- "$bin" check
# a file's bytes in a message reach the terminal harmless (a column named with an escape)
sed 's/^time \[s\],/time [s],x\x1b[2J [m],/' "$src/tests/fuzz/replay/crlf.csv" >"$tmp/escape.csv"
expect check-escape 0 '^clean$' -- bash -c "'$bin' check '$tmp/escape.csv' 2>&1 | grep -q \$'\\033' || echo clean"
# a script error names the user's line first, not the library's: a unit the parser does not
# know, found inside droptest.condition, was told at "droptest:163"
printf 'local dt = require "droptest"\nlocal g = dt.gear("gear.lua")\n\ndt.run{gear = g, condition = dt.condition{sink_speed = "3 fps"}}\n' >"$tmp/unit_campaign.lua"
expect script-line 2 "^droptest run: [^ ]*unit_campaign.lua:4: sink_speed = '3 fps': unknown unit 'fps'" -- "$bin" run "$tmp/unit_campaign.lua" --dry-run

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
