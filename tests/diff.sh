#!/usr/bin/env bash
# droptest diff (docs/cli.md): two campaigns that differ in one gear field (the air pressure),
# side by side. Every number of the comparison is checked against the store's own values read
# with `sql` (B - A and (B - A) / |A| computed here, independently); the verdict that changed,
# the conditions only one side has, two stores, two gear variants of one campaign, md, csv
# and json, and the refusals.
# usage: diff.sh DROPTEST REPO
set -u
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
repo=$(cd "$2" && pwd)
. "$repo/tests/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
db=$tmp/d.db
cd "$repo/tests/lua" || exit 2
"$bin" run diff_base.lua --db "$db" >/dev/null 2>&1
"$bin" run diff_base.lua --db "$db" --param name=variant --param pressure=1.3e6 --param speeds=3,4,5,6 >/dev/null 2>&1
cd "$tmp" || exit 2

"$bin" diff --db "$db" base variant --format json >"$tmp/d.json"
"$bin" sql --db "$db" --csv "SELECT c.name, k.sink_speed, m.name, m.value FROM metric m JOIN run r USING (run_id) JOIN campaign c USING (campaign_id) JOIN condition k USING (condition_id) WHERE m.name IN ('max_cg_displacement', 'max_stroke', 'max_tire_force', 'system_energy', 'strut_energy')" >"$tmp/m.csv"
expect json-numbers 0 '^checked 15$' -- python3 -c "
import csv, json, sys
d = json.load(open(sys.argv[1]))
v = {(c, float(s), m): float(x) for c, s, m, x in list(csv.reader(open(sys.argv[2])))[1:]}
n = 0
for row in d['conditions']:
    for m, f in row['figures'].items():
        a, b = v[('base', row['sink_speed'], m)], v[('variant', row['sink_speed'], m)]
        # cJSON prints 15 significant digits where they read back within an ulp
        assert abs(f['a'] - a) <= 1e-15 * abs(a) and abs(f['b'] - b) <= 1e-15 * abs(b), (m, f, a, b)
        assert abs(f['difference'] - (b - a)) <= 1e-12 * abs(a), (m, f)
        assert abs(f['relative_percent'] - 100 * (b - a) / abs(a)) <= 1e-9, (m, f)
        n += 1
print('checked', n)" "$tmp/d.json" "$tmp/m.csv"
expect json-matched 0 '^3 1 0 6$' -- python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))
print(d['matched'], d['verdicts_changed'], len(d['only_a']), d['only_b'][0]['sink_speed'])" "$tmp/d.json"
# the one verdict that changed: max_stroke at 5 m/s, 434 mm before, 428 mm with the higher
# pressure (the store's verdicts say so too)
expect verdict-store 0 '^"base",5(\.0)?,0$' -- "$bin" sql --db "$db" --csv "SELECT c.name, k.sink_speed, v.passed FROM verdict v JOIN run r USING (run_id) JOIN campaign c USING (campaign_id) JOIN condition k USING (condition_id) WHERE c.name = 'base' AND v.passed = 0"
expect verdict-changed 0 '^\| theoretical \| V = 5 m/s, N = 1, m = 9400 kg \| max_stroke <= 0.43 \| fail \| pass \|$' -- "$bin" diff --db "$db" base variant
expect only-b 0 '^- theoretical, V = 6 m/s, N = 1, m = 9400 kg \(run [0-9]+\)$' -- "$bin" diff --db "$db" base variant
expect summary 0 '^3 conditions matched, 0 only in A, 1 only in B; 1 verdicts changed.$' -- "$bin" diff --db "$db" base variant
# md: the stroke at 3 m/s in mm, the difference with its unit and sign, relative to A
a=$("$bin" sql --db "$db" --csv "SELECT printf('%.2f|%.2f|%+.2f mm|%+.2f %%', a.value * 1e3, b.value * 1e3, (b.value - a.value) * 1e3, 100 * (b.value - a.value) / abs(a.value)) FROM metric a, metric b WHERE a.name = 'max_stroke' AND b.name = 'max_stroke' AND a.run_id = (SELECT run_id FROM run JOIN campaign USING (campaign_id) JOIN condition USING (condition_id) WHERE name = 'base' AND sink_speed = 3) AND b.run_id = (SELECT run_id FROM run JOIN campaign USING (campaign_id) JOIN condition USING (condition_id) WHERE name = 'variant' AND sink_speed = 3)" | tail -1 | tr -d '"' | sed 's/|/ | /g')
expect md-stroke 0 "^\| theoretical \| V = 3 m/s, N = 1, m = 9400 kg \| max_stroke / mm \| $a \|$" -- "$bin" diff --db "$db" base variant
# csv in US units: a row per condition and figure, then one per unmatched run; in inches
expect csv-us 0 '^ok$' -- bash -c "'$bin' diff --db '$db' base variant --format csv --units imperial --metrics max_stroke | python3 -c \"
import csv, sys
rows = list(csv.DictReader(sys.stdin))
assert len(rows) == 4, rows
assert rows[0]['unit'] == 'in' and rows[0]['figure'] == 'max_stroke'
a, b = float(rows[0]['A']), float(rows[0]['B'])
assert abs(float(rows[0]['B - A']) - (b - a)) < 1e-6
assert rows[3]['run A'] == '' and rows[3]['run B'] != ''
print('ok')\""
# two stores: B from a copy; by ids
cp "$db" "$tmp/other.db"
expect two-stores 0 '^3 conditions matched, 0 only in A, 1 only in B' -- "$bin" diff --db "$db" --db-b "$tmp/other.db" 1 2
# the same campaign against itself: nothing differs
expect itself 0 '^\| theoretical \| V = 3 m/s, N = 1, m = 9400 kg \| max_stroke / mm \| ([0-9.]+) \| \1 \| \+0.00 mm \| \+0.00 % \|$' -- "$bin" diff --db "$db" base base
# two gear variants of one campaign
cat >"$tmp/two.lua" <<'LUA'
local dt = require "droptest"
local g = dt.gear("gear.lua")
local h = g:with{strut = {air = {pressure = 1.3e6}}}
dt.runs{gears = {g, h}, sweep = {sink_speed = {3, 4}}}
LUA
cp "$repo/campaigns/gears/paper_mlg.lua" "$tmp/gear.lua"
"$bin" run "$tmp/two.lua" --db "$tmp/two.db" >/dev/null 2>&1
expect gear-variants 0 '^2 conditions matched, 0 only in A, 0 only in B; 0 verdicts changed.$' -- "$bin" diff --db "$tmp/two.db" two two --gear-a "paper main gear" --gear-b "paper main gear [strut.air.pressure=1300000.0]"
# without --gear-a and --gear-b each gear is its own row (schema 13): both variants at each
# condition, matched by gear name; and table34 and the report have a row per gear too
expect gears-by-name 0 '^4 conditions matched, 0 only in A, 0 only in B; 0 verdicts changed.$' -- "$bin" diff --db "$tmp/two.db" two two
expect table34-gears 0 '^"paper main gear",2/"paper main gear \[strut.air.pressure=1300000.0\]",2$' -- bash -c "'$bin' sql --db '$tmp/two.db' --csv 'SELECT gear, count(*) FROM table34 GROUP BY gear ORDER BY gear' | tail -n +2 | paste -sd/"
expect report-gears 0 '^2$' -- bash -c "'$bin' report --db '$tmp/two.db' --sink 3 | grep -c '^| Theoretical simulation, paper main gear\( \\\\\[strut.air.pressure=1300000.0\]\)\? |'"
# a side of several gears names each row's gear in Markdown (four rows a condition had read
# alike), and the heading's --gear-a is escaped as every cell is
expect gears-rows 0 '^2$' -- bash -c "'$bin' diff --db '$tmp/two.db' two two --metrics max_stroke | grep -c '^| theoretical, paper main gear \\\\\[strut.air.pressure=1300000.0\] | V = '"
expect gears-only 0 '^- theoretical, paper main gear \\\[strut.air.pressure=1300000.0\], V = 3 m/s' -- "$bin" diff --db "$tmp/two.db" --db-b "$db" two base
expect gear-heading 0 'id [0-9]+, gear paper main gear \\\[strut.air.pressure=1300000.0\]\) against' -- "$bin" diff --db "$tmp/two.db" two two --gear-a "paper main gear [strut.air.pressure=1300000.0]" --gear-b "paper main gear"
# two sources whose names share their first 63 characters are two sources (a key's 64 bytes
# had cut them alike and matched one campaign's measured drop with the other's)
long=$(printf 'S%.0s' $(seq 100))
for s in 1 2; do
  printf 'local dt = require "droptest"\ndt.campaign "long %s"\nlocal g = dt.gear "gear.lua"\ndt.measured { gear = g, condition = dt.condition { sink_speed = 4 }, source = "%s%s", kind = "measured", figures = { max_stroke = "420 mm" } }\n' "$s" "$long" "$s" >"$tmp/long$s.lua"
  "$bin" run "$tmp/long$s.lua" --db "$tmp/long.db" >/dev/null 2>&1
done
expect long-sources 0 '^0 conditions matched, 1 only in A, 1 only in B' -- "$bin" diff --db "$tmp/long.db" "long 1" "long 2"
# a misspelt gear is refused with the campaign's gears (it matched nothing: exit 0, every run "only in A")
expect gear-unknown 2 "campaign 'two' ran no gear 'paper main gear \\[strut.air.pressure=1300000\\]' \\(its gears: 'paper main gear', 'paper main gear \\[strut.air.pressure=1300000.0\\]'\\); did you mean 'paper main gear \\[strut.air.pressure=1300000.0\\]'\\?" -- "$bin" diff --db "$tmp/two.db" two two --gear-a "paper main gear" --gear-b "paper main gear [strut.air.pressure=1300000]"
# refusals
expect no-campaign 2 "no campaign 'varaint' \(by id or name; the store has .*'variant'.*\); did you mean 'variant'\?" -- "$bin" diff --db "$db" base varaint
expect one-campaign 2 'expected two campaigns, A and B \(ids or names\), got 1' -- "$bin" diff --db "$db" base
expect bad-metric 2 "--metrics: unknown metric 'max_strok'.*did you mean 'max_stroke'\?" -- "$bin" diff --db "$db" base variant --metrics max_strok
expect bad-format 2 "--format 'xml': expected md, csv or json" -- "$bin" diff --db "$db" base variant --format xml
expect bad-option 2 "unknown or incomplete option '--gear'; did you mean '--gear-a'\?" -- "$bin" diff --db "$db" base variant --gear x
expect help 0 'usage: droptest diff' -- "$bin" diff --help
expect out-untouched 0 '^absent$' -- bash -c "'$bin' diff --db '$db' base nope --out '$tmp/x.md' 2>/dev/null; test -e '$tmp/x.md' || echo absent"

# memory that does not grow with the runs (issue 16: a 100 000-run campaign within 64 MiB):
# base and variant copied, through SQL, to SMALL and then 10 x SMALL more conditions each, and
# diff's peak resident set in each format, the large store's against the small one's, within
# 16 MB (JSON built the whole document before: 120 MB more at 20 000 conditions). What grows is
# SQLite's sort of a side's runs, bounded by its cache (some 9 MB more under ASan, whose
# allocator pads each block); ASan's quarantine, which would keep what is freed, is off here.
grow() { # grow DB N: N more conditions, each with a copy of both campaigns' run at 3 m/s and
         # its metrics (their row of run_metric, schema 14)
  sqlite3 "$1" "PRAGMA foreign_keys = ON; BEGIN;
WITH RECURSIVE i(k) AS (SELECT 1 UNION ALL SELECT k + 1 FROM i WHERE k < $2)
INSERT INTO condition (sink_speed, lift_ratio, release_height, drop_mass, attitude, horizontal_speed)
  SELECT 10 + k * 1e-3, lift_ratio, release_height, drop_mass, attitude, horizontal_speed
    FROM i, (SELECT * FROM condition WHERE sink_speed = 3);
CREATE TEMP TABLE t AS SELECT r.* FROM run r JOIN condition c USING (condition_id) WHERE c.sink_speed = 3;
INSERT INTO run (campaign_id, gear_id, condition_id, source_id, status, started_at)
  SELECT t.campaign_id, t.gear_id, c.condition_id, t.source_id, 'ok', t.started_at
    FROM t, condition c WHERE c.sink_speed >= 10 ORDER BY t.campaign_id, c.condition_id;
INSERT INTO run_metric (run_id, $(metric_columns "$1" ""))
  SELECT r.run_id, $(metric_columns "$1" "m." " * (1 + r.condition_id * 1e-6)")
    FROM run r JOIN condition c USING (condition_id) JOIN t ON t.campaign_id = r.campaign_id
    JOIN run_metric m ON m.run_id = t.run_id WHERE c.sink_speed >= 10;
COMMIT;"
}
peak_kb() { # peak_kb DB FORMAT: diff's peak resident set, kB
  ASAN_OPTIONS="${ASAN_OPTIONS:-}:quarantine_size_mb=0" python3 -c "
import resource, subprocess, sys
subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, check=True)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)" "$bin" diff --db "$1" base variant --format "$2"
}
cp "$db" "$tmp/small.db" && grow "$tmp/small.db" 2000
cp "$db" "$tmp/large.db" && grow "$tmp/large.db" 20000
expect large-matched 0 '^20003$' -- bash -c "'$bin' diff --db '$tmp/large.db' base variant --format json | python3 -c 'import json, sys; print(json.load(sys.stdin)[\"matched\"])'"
for f in json md csv; do
  small=$(peak_kb "$tmp/small.db" $f) large=$(peak_kb "$tmp/large.db" $f)
  expect memory-$f 0 '^flat$' -- bash -c "[ $((large - small)) -lt 16384 ] && echo flat || echo '$f: $small kB at 2 000 conditions, $large kB at 20 000'"
done

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
