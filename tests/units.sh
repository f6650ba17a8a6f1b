#!/usr/bin/env bash
# Units at every edge (docs/cli.md, "Units"): the command line, gear files and scripts take
# quantities with units through the one parser; a drop typed in US units is the SI drop to the
# last bit; a unit of the wrong kind is refused naming the option, the value, the unit and the
# kind expected; reports print in SI or, with --units imperial, in US units by NIST SP 811's
# exact factors; report --sink matches within 0.5 % or lists the speeds the campaign has.
# usage: units.sh DROPTEST REPO
set -u
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
repo=$(cd "$2" && pwd)
. "$repo/tests/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
gear=$repo/campaigns/gears/paper_mlg.lua

# the same drop in SI and in US units, to the last bit: a value with a unit is the number
# times the exact factor, one rounding (10 ft/s is the double 3.048; 20000 lb the double
# 20000 x 0.45359237, which Python's repr prints so that strtod reads it back the same), so
# the JSON of the two drops is byte for byte the same
kg=$(python3 -c 'print(repr(20000 * 0.45359237))')
"$bin" simulate --gear "$gear" --sink 3.048 --mass "$kg" --json >"$tmp/si.json"
"$bin" simulate --gear "$gear" --sink "10 ft/s" --mass "20000 lb" --json >"$tmp/us.json"
expect us-drop-is-si-drop 0 '^identical$' -- bash -c "cmp '$tmp/si.json' '$tmp/us.json' >&2 && grep -q '\"sink_speed\":.*3.048' '$tmp/us.json' && echo identical"
"$bin" simulate --gear "$gear" --sink 3.048 --json >"$tmp/si10.json"
# a gear file in US units: the paper gear's numbers as a US drawing gives them
sed -e 's/stroke = 0.480, /stroke = "18.897637795275591 in",/' -e 's/sprung_mass = 9200,/sprung_mass = "9.2 t",/' "$gear" >"$tmp/us_gear.lua"
"$bin" simulate --gear "$tmp/us_gear.lua" --sink 3.048 --json >"$tmp/usg.json"
expect us-gear-is-si-gear 0 '^same$' -- python3 -c "
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
for k, v in a['metrics'].items():
    w = b['metrics'][k]
    assert (v is None and w is None) or abs(v - w) <= 1e-9 * abs(v) + 1e-12, (k, v, w)
print('same')" "$tmp/si10.json" "$tmp/usg.json"

# refusals: the option, the value, the unit given and the kind expected, or the known units
expect sink-length 2 "^droptest simulate: --sink = '12 mm': mm is a length \(m\), expected a speed \(m/s: m/s, mm/s, ft/s, in/s\)$" -- "$bin" simulate --gear "$gear" --sink "12 mm"
expect sink-unknown 2 "--sink = '12 fps': unknown unit 'fps' \(the units of this field: m/s, mm/s, ft/s, in/s\)" -- "$bin" simulate --gear "$gear" --sink "12 fps"
# a unit in the wrong case is named; a value out of a double's range in SI is refused where it
# is typed (1e306 km was inf m, refused by the range check as "inf m"); "-0 ft/s" is 0
expect sink-case 2 "--sink = '10 FT/S': unknown unit 'FT/S' .*did you mean 'ft/s'\?$" -- "$bin" simulate --gear "$gear" --sink "10 FT/S"
expect height-overflow 2 "^droptest simulate: --height = '1e306 km': out of range in m$" -- "$bin" simulate --gear "$gear" --height "1e306 km"
expect sink-minus-zero 0 'sink speed 0.000 m/s at contact' -- "$bin" simulate --gear "$gear" --sink "-0 ft/s"
expect mass-speed 2 "--mass = '5 m/s': m/s is a speed \(m/s\), expected a mass \(kg" -- "$bin" simulate --gear "$gear" --sink 3 --mass "5 m/s"
expect height-us 0 'sink speed 2.445 m/s' -- "$bin" simulate --gear "$gear" --height "1 ft"
expect report-sink-kind 2 "--sink = '3 kg': kg is a mass" -- "$bin" report --db "$tmp/none.db" --sink "3 kg"
expect units-bad 2 "--units 'metric': expected si or imperial" -- "$bin" report --units metric
sed -e 's/stroke = 0.480, /stroke = "480 kN",/' "$gear" >"$tmp/bad_gear.lua"
expect gear-kind 2 "bad_gear.lua: strut.stroke = '480 kN': kN is a force \(N\), expected a length \(m" -- "$bin" simulate --gear "$tmp/bad_gear.lua" --sink 3
# scripts: M.si checks the kind each field expects (it did not: '3 mm' was taken as a speed)
cat >"$tmp/kind.lua" <<'LUA'
local dt = require "droptest"
local g = dt.gear("gear.lua")
dt.run{gear = g, condition = dt.condition{sink_speed = "3 mm"}}
LUA
cp "$gear" "$tmp/gear.lua"
expect script-kind 2 "kind.lua:3: sink_speed = '3 mm': mm is a length \(m\), expected a speed \(m/s" -- "$bin" run "$tmp/kind.lua" --db "$tmp/k.db" --dry-run
cat >"$tmp/attitude.lua" <<'LUA'
local dt = require "droptest"
print(string.format("%.17g %.17g", dt.condition{sink_speed = 3, attitude = "3 deg"}.attitude,
                    dt.condition{sink_speed = 3, horizontal_speed = "100 ft/s"}.horizontal_speed))
LUA
expect script-attitude 0 "^$(python3 -c 'import math; print("%.17g %.17g" % (3 * (math.pi / 180), 100 * 0.3048))')\$" -- "$bin" run "$tmp/attitude.lua" --db "$tmp/a.db" --dry-run
cat >"$tmp/crit.lua" <<'LUA'
local dt = require "droptest"
dt.criterion "max_stroke <= 5 kN"
LUA
expect criterion-kind 2 "crit.lua:2: criterion 'max_stroke <= 5 kN' limit = '5 kN': kN is a force \(N\), expected a length \(m" -- "$bin" run "$tmp/crit.lua" --db "$tmp/c.db" --dry-run
cat >"$tmp/crit_us.lua" <<'LUA'
local dt = require "droptest"
local g = dt.gear("gear.lua")
dt.criterion "max_stroke <= 17 in"
dt.run{gear = g, condition = dt.condition{sink_speed = "10 ft/s"}}
dt.report{units = "imperial", out = "r_us.md"}
dt.report{out = "r_si.md"}
LUA
expect criterion-us 0 '' -- "$bin" run "$tmp/crit_us.lua" --db "$tmp/us.db"
expect criterion-us-limit 0 '^"0.431800"$' -- "$bin" sql --db "$tmp/us.db" --csv "SELECT printf('%.6f', limit_value) FROM criterion"

# the report in US units: each figure the SI one times the exact factor (NIST SP 811: 1 in =
# 0.0254 m, 1 lbf = 4.4482216152605 N, 1 ft-lbf = 0.3048 x 4.4482216152605 J)
"$bin" sql --db "$tmp/us.db" --csv "SELECT name, value FROM metric WHERE name IN ('max_stroke', 'max_tire_force', 'system_energy') ORDER BY name" | tail -n +2 | tr -d '"' >"$tmp/si.csv"
"$bin" report --db "$tmp/us.db" --units imperial --format csv --sink "10 ft/s" >"$tmp/us.csv"
expect report-us-header 0 'sink speed / ft/s,lift ratio,condition,"Maximum vertical displacement of center of gravity / in","Maximum shock-absorber stroke / in","Maximum tire vertical force / lbf","Shock-absorbing system energy / ft-lbf"' -- cat "$tmp/us.csv"
expect report-us-values 0 '^converted$' -- python3 -c "
import csv, sys
si = dict(l.strip().split(',') for l in open(sys.argv[1]))
row = list(csv.reader(open(sys.argv[2])))[1]
assert abs(float(row[1]) - 10.0) < 1e-8, row[1]
assert abs(float(row[5]) - float(si['max_stroke']) / 0.0254) < 1e-6, (row[5], si)
assert abs(float(row[6]) - float(si['max_tire_force']) / 4.4482216152605) < 1e-6, row[6]
assert abs(float(row[7]) - float(si['system_energy']) / (0.3048 * 4.4482216152605)) < 1e-6, row[7]
print('converted')" "$tmp/si.csv" "$tmp/us.csv"
expect run-report-us 0 '^\| Theoretical simulation \| 15.22 \| 14.30 \| 35469.56 \| 32885.54 \|' -- cat "$tmp/r_us.md"
expect run-report-us-title 0 'V_s = 10 ft/s, lift ratio N = 1$' -- cat "$tmp/r_us.md"
# its verdict table in US units too: limit, value and margin in in, the condition in ft/s and lb
expect run-report-us-verdict 0 '^\| passed \| max_stroke <= 17 in \| max_stroke <= 17.000 in \| [0-9.]+ in \| \+[0-9.]+ in \| .* \| 10.000 \| 1.000 \| [0-9.]+ \| 0.00 \|$' -- cat "$tmp/r_us.md"
expect run-report-us-verdict-head 0 '\| Sink speed / ft/s \| Lift ratio \| Drop mass / lb \|' -- cat "$tmp/r_us.md"
expect run-report-si 0 '^\| Theoretical simulation \| 386.58 \| 363.22 \| 157.78 \| 44586.81 \|' -- cat "$tmp/r_si.md"
expect simulate-us 0 'maximum shock-absorber stroke +[0-9.]+ in ' -- "$bin" simulate --gear "$gear" --sink "10 ft/s" --units imperial

# report --sink: 3.05 finds the drop stored at 3.048 m/s (within 0.5 %); 3.2 lists the speeds
expect sink-near 0 'V_s = 3.048 m/s' -- "$bin" report --db "$tmp/us.db" --sink 3.05
expect sink-none 2 "has no successful run at 3.2 m/s \(within 0.5 %\); its sink speeds: 3.048 m/s" -- "$bin" report --db "$tmp/us.db" --sink 3.2
# and refused before anything is printed: nothing on stdout (the verdicts came out before)
expect sink-none-stdout 0 '^0$' -- sh -c '"$1" report --db "$2" --sink 3.2 2>/dev/null | wc -c' sh "$bin" "$tmp/us.db"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
