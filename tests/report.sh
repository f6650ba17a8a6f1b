#!/usr/bin/env bash
# The report of a sweep (docs/cli.md, report): its summary table against the store, its verdict
# matrix against the verdict table, its figures looked inside, the conditions it left out.
# usage: report.sh DROPTEST REPO
set -u
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
repo=$(cd "$2" && pwd)
. "$repo/tests/lib.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
db=$tmp/s.db
(cd "$repo/tests/lua" && "$bin" run report_sweep.lua --db "$db" >/dev/null 2>&1)
"$bin" report --db "$db" >"$tmp/r.md"
# a summary row per condition (24), the values those of the store in mm
expect summary-rows 0 '^24$' -- bash -c "awk '/summary, a row per condition/ {f = 1} /verdicts, Sink/ {f = 0} f && /^\\| [0-9]/' '$tmp/r.md' | wc -l"
awk '/summary, a row per condition/ {f = 1} /verdicts, Sink/ {f = 0} f && /^\| [0-9]/' "$tmp/r.md" |
  awk -F' *\\| *' '{printf "%s|%s|%s\n", $3, $4, $6}' >"$tmp/summary.txt"
"$bin" sql --db "$db" --csv "SELECT c.sink_speed, c.lift_ratio, printf('%.2f', m.value * 1000) FROM run r JOIN condition c USING (condition_id) JOIN metric m ON m.run_id = r.run_id AND m.name = 'max_stroke' ORDER BY c.sink_speed, c.lift_ratio" |
  tail -n +2 | awk -F, '{printf "%g|%g|%s\n", $1, $2, $3}' | tr -d '"' >"$tmp/sql.txt"
expect summary-values 0 '^same$' -- bash -c "diff '$tmp/summary.txt' '$tmp/sql.txt' >&2 && echo same"
# the verdict matrix: a cell per (sink speed, lift ratio), as the verdict table has it
awk '/verdicts, Sink speed/ {f = 1} /conditions left out/ {f = 0} f && /^\| [0-9]/' "$tmp/r.md" |
  awk -F' *\\| *' 'BEGIN {split("0.6 0.8 0.9 1", n, " ")} {for (i = 3; i < NF; i++) printf "%g|%s|%s\n", $2, n[i - 2], $i == "pass" ? 1 : 0}' | sort >"$tmp/matrix.txt"
"$bin" sql --db "$db" --csv "SELECT c.sink_speed, c.lift_ratio, v.passed FROM verdict v JOIN run r USING (run_id) JOIN condition c USING (condition_id)" |
  tail -n +2 | tr -d '"' | awk -F, '{printf "%g|%g|%s\n", $1, $2, $3}' | sort >"$tmp/verdicts.txt"
expect matrix-cells 0 '^24$' -- bash -c "wc -l <'$tmp/matrix.txt'"
expect matrix-verdicts 0 '^same$' -- bash -c "diff '$tmp/matrix.txt' '$tmp/verdicts.txt' >&2 && echo same"
expect matrix-has-both 0 '^ok$' -- bash -c "grep -q '|0\$' '$tmp/matrix.txt' && grep -q '|1\$' '$tmp/matrix.txt' && echo ok"
# the conditions left out of the Tables 3-4, and the command that prints them
expect left-out 0 "24 of 24 conditions left out of the per-condition tables" -- cat "$tmp/r.md"
expect left-out-none 0 '^0$' -- bash -c "grep -c '^| Theoretical simulation' '$tmp/r.md' || true"
cmd=$(grep -o "droptest report --db .* --conditions all --format md" "$tmp/r.md")
expect left-out-command 0 '^24$' -- bash -c "cd '$tmp' && eval \"'$bin' \${0#droptest }\" | grep -c '^| Theoretical simulation'" "$cmd"
expect chosen-conditions 0 '^2$' -- bash -c "'$bin' report --db '$db' --conditions 1,2 | grep -c '^| Theoretical simulation'"
expect chosen-sink 0 '^4$' -- bash -c "'$bin' report --db '$db' --sink 3 | grep -c '^| Theoretical simulation'"
expect metrics-chosen 0 '^\| Condition \| Sink speed / m/s \| Lift ratio N \| load_factor \| max_stroke / mm \| Verdict \|$' -- "$bin" report --db "$db" --metrics load_factor,max_stroke
expect metrics-unknown 2 "--metrics: unknown metric 'peak'" -- "$bin" report --db "$db" --metrics peak
expect conditions-bad 2 "--conditions 'x': expected all" -- "$bin" report --db "$db" --conditions x
expect csv-summary 0 '^24$' -- bash -c "'$bin' report --db '$db' --format csv | grep -c '^\"report sweep\",'"
# the HTML's sweep figure: one line per lift ratio (4), and a contour
"$bin" report --db "$db" --format html --out "$tmp/r.html"
grep -o 'data:image/svg+xml;base64,[^"]*' "$tmp/r.html" | sed -n 1p | cut -d, -f2 | base64 -d >"$tmp/sweep.svg"
expect sweep-lines 0 '^curves 4$' -- bash -c "awk -f '$repo/tests/svg_probe.awk' '$tmp/sweep.svg' | grep curves"
expect sweep-legend 0 '^legend 4$' -- bash -c "awk -f '$repo/tests/svg_probe.awk' '$tmp/sweep.svg' | grep legend"
expect contour-caption 0 'Contour: maximum shock-absorber stroke over Sink speed and Lift ratio N' -- cat "$tmp/r.html"
# a step error inside a loop is the report's failure, not the end of its rows: the verdict
# table's page overwritten (the HTML reads the verdicts first, through their index: the
# headline's count of them, then the verdicts' table)
cp "$db" "$tmp/bad.db"
sqlite3 "$tmp/bad.db" "PRAGMA journal_mode = DELETE" >/dev/null
page=$(sqlite3 "$tmp/bad.db" "SELECT rootpage FROM sqlite_schema WHERE name = 'verdict'")
size=$(sqlite3 "$tmp/bad.db" "PRAGMA page_size")
printf '\377\377\377\377\377\377\377\377' | dd of="$tmp/bad.db" bs=1 seek=$(((page - 1) * size)) conv=notrunc status=none
expect step-error 2 '(counting|reading) the verdicts: database disk image is malformed' -- "$bin" report --db "$tmp/bad.db" --format html --out "$tmp/bad.html"
# three swept condition variables: no sweep figure over two of them (it joined the third's
# values into a saw-tooth line), said by plot and in the report
(cd "$repo/tests/lua" && "$bin" run report_sweep3.lua --db "$tmp/s3.db" >/dev/null 2>&1)
expect sweep3-plot 2 'sweeps drop_mass as well as sink_speed and lift_ratio: a figure over two of them would join' -- "$bin" plot --db "$tmp/s3.db" --kind sweep --metric max_stroke --out "$tmp/s3.svg"
expect sweep3-contour 2 'sweeps drop_mass as well as' -- "$bin" plot --db "$tmp/s3.db" --kind contour --metric max_stroke --out "$tmp/s3c.svg"
"$bin" report --db "$tmp/s3.db" --format html --out "$tmp/s3.html" 2>/dev/null
expect sweep3-report 0 'The campaign sweeps 3 condition variables: a figure over two of them' -- cat "$tmp/s3.html"
expect sweep3-matrix-worst 0 'verdicts, Sink speed / m/s against Lift ratio N \(each cell the worst over the other swept variables\)' -- "$bin" report --db "$tmp/s3.db"
expect conditions-unknown 2 "--conditions 999: campaign 'report sweep3' has no condition of that id" -- "$bin" report --db "$tmp/s3.db" --conditions 999 --out "$tmp/unknown.md"
expect conditions-unknown-nothing 0 '^absent$' -- bash -c "test -e '$tmp/unknown.md' || echo absent"
expect sweep3-no-figure 0 '^0$' -- bash -c "grep -c 'data:image/svg' '$tmp/s3.html' | head -1; true"
# the verdicts with their limits (docs/cli.md, report): a campaign with many failing verdicts,
# its reports written by run; stdout empty (the reports went to files), the talk on stderr
vl=$tmp/vl
(cd "$repo/tests/lua" && "$bin" run verdict_limits.lua --db "$tmp/vl.db" --param out="$vl" >"$tmp/vl.out" 2>"$tmp/vl.err")
expect vl-exit 0 '^1$' -- bash -c "cd '$repo/tests/lua' && '$bin' run verdict_limits.lua --db '$tmp/vl2.db' --param out='$tmp/vl2' >/dev/null 2>&1; echo \$?"
expect vl-stdout-empty 0 '^0$' -- bash -c "wc -c <'$tmp/vl.out'"
expect vl-hook-print-stderr 0 '^hook: 32 failed$' -- cat "$tmp/vl.err"
# written by run, the report shows the campaign as it ended (it said running, Ended -)
expect vl-html-status 0 '<th>Status</th><td>completed</td>' -- cat "$vl/verdicts.html"
expect vl-html-ended 0 '<th>Ended \(UTC\)</th><td>20[0-9]{2}-[0-9]{2}-[0-9]{2}T[0-9:]{8}Z</td>' -- cat "$vl/verdicts.html"
# a verdict row: the named criterion's limit with its unit, the value, the margin (limit - value)
# and the run's condition, as verdict_overview has them
worst=$(sqlite3 "$tmp/vl.db" "SELECT printf('%.2f mm|%+.2f mm|%d|%.3f|%.3f|%.1f', value * 1e3, margin * 1e3, run_id, sink_speed, lift_ratio, drop_mass) FROM verdict_overview WHERE criterion = 'stroke' ORDER BY margin LIMIT 1")
IFS='|' read -r wv wm wr ws wl wk <<<"$worst"
expect vl-html-limit 0 "<tr class=\"fail\"><td>FAILED</td><td>stroke</td><td>max_stroke &lt;= 420.00 mm</td><td>$wv</td><td>$wm</td><td>$wr: theoretical, paper main gear</td><td>$ws</td><td>$wl</td><td>$wk</td><td>0.00</td></tr>" -- cat "$vl/verdicts.html"
expect vl-html-rows 0 '^48$' -- bash -c "grep -c '^<tr class=\"\\(pass\\|fail\\)\"><td>\\(passed\\|FAILED\\)</td>' '$vl/verdicts.html'"
expect vl-html-sign 0 'Margin: how far the value lies inside the limit' -- cat "$vl/verdicts.html"
# Markdown prints "<=" as it reads, not HTML's "&lt;=" (which a Markdown file shows raw)
expect vl-md-limit 0 "^\\| FAILED \\| stroke \\| max_stroke <= 420.00 mm \\| $wv \\| $wm \\| $wr: theoretical" -- cat "$vl/verdicts.md"
expect vl-md-no-entity 0 '^0$' -- bash -c "grep -c '&lt;\\|&gt;' '$vl/verdicts.md' || true"
# a dimensionless criterion prints its figures without a unit (no "1")
expect vl-md-dimensionless 0 '^\| FAILED \| load_factor <= 1.5 \| load_factor <= 1.5 \| [0-9.]+ \| -[0-9.]+ \| ' -- cat "$vl/verdicts.md"
# what Markdown does need escaped in a cell: a | (it ends the cell), and a < or & that would
# open an HTML tag or an entity; a < before a space or = stays as it is
mkdir -p "$tmp/mde"
cp "$repo/tests/lua/gear.lua" "$tmp/mde/gear.lua"
cat >"$tmp/mde/c.lua" <<'LUA'
local dt = require "droptest"
dt.campaign "md escapes"
dt.criterion { "max_stroke <= 420 mm", name = "a|b <br> &amp; c < d" }
dt.run { gear = dt.gear "gear.lua", condition = dt.condition { sink_speed = 3 }, duration = 0.6 }
LUA
"$bin" run "$tmp/mde/c.lua" --db "$tmp/mde.db" >/dev/null 2>&1
expect md-escape-cell 0 '^\| (passed|FAILED) \| a\\\|b &lt;br> &amp;amp; c < d \| max_stroke <= 420.00 mm \| ' -- "$bin" report --db "$tmp/mde.db"
"$bin" report --db "$tmp/vl.db" --format tex >"$tmp/vl.tex"
expect vl-tex-limit 0 '^FAILED & stroke & max\\_\\allowbreak\{\}stroke \\textless\{\}= 420.00 mm & [0-9.]+ mm & -[0-9.]+ mm & ' -- cat "$tmp/vl.tex"
# the note under a cut verdict table (TeX lists 40 of 48) names the store its query reads
expect vl-tex-all-db 0 "all of them: droptest sql --db '[^']*vl\.db' \"SELECT" -- bash -c "sed 's/\\\\allowbreak{}//g' '$tmp/vl.tex'"
# the terminal: one line per criterion with its count, the worst case with its condition and
# margin, and where every verdict is listed; never a line per verdict
expect vl-term-count 0 '^criteria failed: 32 of 48 verdicts$' -- cat "$tmp/vl.err"
expect vl-term-stroke 0 "^  stroke \\(max_stroke <= 420.00 mm\\): 11 failed; worst: $wv \\(margin $wm\\), run $wr: theoretical, gear paper main gear; sink $ws m/s, lift ratio $wl, mass $wk kg, attitude 0.00 deg$" -- cat "$tmp/vl.err"
expect vl-term-unitless 0 '^  load_factor <= 1.5: 21 failed; worst: [0-9.]+ \(margin -[0-9.]+\), run ' -- cat "$tmp/vl.err"
expect vl-term-lines 0 '^2$' -- bash -c "grep -c ' failed; worst: ' '$tmp/vl.err'"
expect vl-term-pointer 0 "^  every verdict with its limit, margin and condition: droptest report --db '$tmp/vl.db' --campaign 'verdict limits' --format html --out report.html; the failures: " -- cat "$tmp/vl.err"
pointer=$(grep -o 'droptest sql --db .*' "$tmp/vl.err")
expect vl-term-pointer-runs 0 '^33$' -- bash -c "eval \"'$bin' \${0#droptest } --csv\" | wc -l" "$pointer"
# the honest headline (issue 18): every comparison report but the CSV, and the campaign's
# closing summary, name the largest model-measured disagreement beside the verdict count; it is
# the view's largest error, recomputed here from table34_error
(cd "$repo/campaigns" && "$bin" run paper_calibrate.lua --db "$tmp/pc.db" >"$tmp/pc.out" 2>&1)
big=$("$bin" sql --db "$tmp/pc.db" --csv "SELECT printf('%.2f', 100 * max(max(coalesce(max_cg_displacement_error, 0), coalesce(max_stroke_error, 0), coalesce(max_tire_force_error, 0), coalesce(system_energy_error, 0), coalesce(strut_energy_error, 0)))) FROM table34_error WHERE candidate_kind = 'model' AND reference_kind = 'measured'" | tail -1 | tr -d '"')
expect headline-summary 0 "largest disagreement with the measured row: max_tire_force at V_s = 5 m/s, N = 1: Theoretical simulation $big % from Drop test" -- cat "$tmp/pc.out"
expect headline-md 0 "^criteria: 3 passed, 0 failed; largest disagreement with the measured row: max_tire_force at V_s = 5 m/s, N = 1: Theoretical simulation $big % from Drop test\.\$" -- "$bin" report --db "$tmp/pc.db"
expect headline-tex 0 "largest disagreement with the measured row: max\\\\_\\\\allowbreak\\{\\}tire\\\\_\\\\allowbreak\\{\\}force at V\\\\_\\\\allowbreak\\{\\}s = 5 m/s, N = 1: Theoretical simulation $big \\\\% from" -- "$bin" report --db "$tmp/pc.db" --format tex
expect headline-html 0 "<p class=\"note\">criteria: 3 passed, 0 failed; largest disagreement" -- "$bin" report --db "$tmp/pc.db" --format html
# ... at the HTML's top, under the campaign's identity and above its gears and verdicts, as
# docs/cli.md says every report opens with it (before: under the criteria table)
expect headline-html-top 0 '^top$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format html | awk '/largest disagreement/ { print (below ? \"below\" : \"top\"); exit } /<h2>Gears and rigs/ { below = 1 }'"
expect headline-csv 0 '^0$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format csv | grep -c 'largest disagreement' || true"
# the calibration's uncertainty (schema 12): every parameter's sd or its flag, the bands of
# the calibrated figures where calibrated and where predicted, and +- beside them in the report
expect cal-sd 0 '^12$' -- "$bin" sql --db "$tmp/pc.db" --csv "SELECT count(*) FROM calibration_parameter WHERE unidentified IN (0, 1) AND (sd > 0 OR sd IS NULL)"
# four figures, twelve parameters with priors: a misfit and the unidentified, said
expect cal-condition 0 '^1$' -- "$bin" sql --db "$tmp/pc.db" --csv "SELECT count(*) FROM calibration WHERE misfit > 3 AND noise = 0.01 AND unidentified BETWEEN 1 AND 12 AND global_method = 'mlsl'"
expect cal-untrusted 0 'WARNING: a misfit of [0-9.]+ \(above 3\): the model family cannot fit the drop test within its noise, and its predictions are not to be trusted' -- cat "$tmp/pc.out"
# each parameter's figures in its unit, and what +- is
expect cal-units 0 'strut.air.volume +0.0079 -> +[0-9.e-]+ \+- [0-9.e-]+ m3 +\[0.0079, 0.012\] m3 prior 0.0079 \+- 0.001 m3' -- cat "$tmp/pc.out"
expect cal-sd-note 0 'figures. noise 0.01; \+- is one standard deviation' -- cat "$tmp/pc.out"
expect cal-unidentified 0 'WARNING: [0-9]+ of 12 parameters are not identified by the data' -- cat "$tmp/pc.out"
# ... naming them, and saying what would identify one (before: a count alone)
expect cal-unidentified-named 0 'parameters are not identified by the data \(strut\.oil\.main\.orifice\[1\], strut\.oil\.main\.orifice\[2\], .*strut\.friction\.seal; .*to identify one, match a figure or a time history that moves it' -- cat "$tmp/pc.out"
expect cal-bands 0 '^prediction,3$' -- bash -c "'$bin' sql --db '$tmp/pc.db' --csv \"SELECT role, count(DISTINCT condition_id) FROM calibration_band WHERE metric = 'max_stroke' GROUP BY role\" | tr -d '\"' | grep prediction"
expect cal-band-md 0 '^\| Theoretical simulation, calibrated at 5 m/s \| [0-9.]+ \+- [0-9.]+ \|' -- "$bin" report --db "$tmp/pc.db" --sink 6
# the report says what the calibration says of itself, under each calibrated row (issue 18:
# "the report says the prediction is not to be trusted"); nothing in CSV
expect cal-trust-md 0 "The calibration's misfit [0-9.]+ \(reduced chi-square: near 1 when the model fits the drop test within its noise, above 3 it cannot\), [0-9]+ of 12 parameters unidentified by the data: its figures here are not to be trusted\.\$" -- "$bin" report --db "$tmp/pc.db" --sink 6
expect cal-trust-html 0 '^4$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format html | grep -o 'its figures here are not to be trusted' | wc -l"
# the HTML shows the calibration itself: each parameter with its sd and flag, the misfit's
# warning (before: only on standard error and in the store)
expect cal-html-section 0 '^10$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format html | sed -n '/<h2>Calibrations<\/h2>/,/<\/table>/p' | grep -o '<td>UNIDENTIFIED</td>' | wc -l"
expect cal-html-misfit 0 'misfit 2[0-9.]+ .*WARNING: the misfit is above 3' -- bash -c "'$bin' report --db '$tmp/pc.db' --format html | grep -A1 '<h2>Calibrations</h2>'"
expect cal-trust-csv 0 '^0$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format csv | grep -c 'not to be trusted' || true"
expect cal-band-csv 0 '^0$' -- bash -c "'$bin' report --db '$tmp/pc.db' --format csv | grep -c -- '+-' || true"
# failed runs (a drop mass below the unsprung mass): listed with their conditions and stored
# reasons in md, html and tex; a campaign whose runs all failed reports them (exit 0, a report
# written), in CSV as its one table
(cd "$repo/tests/lua" && "$bin" run report_failed.lua --db "$tmp/rf.db" >/dev/null 2>&1
 "$bin" run report_failed.lua --db "$tmp/rf.db" --param all=1 >/dev/null 2>&1)
why=$("$bin" sql --db "$tmp/rf.db" --csv "SELECT message FROM run WHERE campaign_id = 1 AND status = 'failed' ORDER BY run_id LIMIT 1" | tail -1 | tr -d '"')
expect failed-md 0 "^\\| 2 \\| Theoretical simulation \\| paper main gear \\| 3 \\| 1 \\| 0 \\| 0 \\| 100 \\| $why \\|\$" -- "$bin" report --db "$tmp/rf.db" --campaign "some failed"
expect failed-md-title 0 '^### Campaign some failed: 2 failed runs$' -- "$bin" report --db "$tmp/rf.db" --campaign "some failed"
expect failed-html 0 "<tr><td>2<td>Theoretical simulation<td>paper main gear<td>3<td>1<td>0<td>0<td>100<td>$why\$" -- "$bin" report --db "$tmp/rf.db" --campaign "some failed" --format html
expect failed-tex 0 '^3 & Theoretical simulation & paper main gear & 4 & 1 & 0 & 0 & 90 & drop\\_\\allowbreak\{\}mass = 90 kg: not above the unsprung mass' -- "$bin" report --db "$tmp/rf.db" --campaign "some failed" --format tex
expect failed-csv-apart 0 '^0$' -- bash -c "'$bin' report --db '$tmp/rf.db' --campaign 'some failed' --format csv | grep -c 'unsprung' || true"
expect all-failed-md 0 '^### Campaign all failed: 2 failed runs$' -- "$bin" report --db "$tmp/rf.db" --campaign "all failed"
expect all-failed-csv 0 '^4 100 drop_mass = 100 kg: not above the unsprung mass 200 kg/5 90 drop_mass = 90 kg' -- bash -c "'$bin' report --db '$tmp/rf.db' --campaign 'all failed' --format csv | python3 -c \"
import csv, sys
print('/'.join(' '.join((r['Run'], r['Drop mass / kg'], r['Reason'])) for r in csv.DictReader(sys.stdin)))\""
# past 200 failed runs: md lists 200 and counts the rest with the query; CSV, data, has all
cp "$tmp/rf.db" "$tmp/rf250.db"
sqlite3 "$tmp/rf250.db" "WITH RECURSIVE i(k) AS (SELECT 1 UNION ALL SELECT k + 1 FROM i WHERE k < 250) INSERT INTO run (campaign_id, gear_id, condition_id, source_id, status, message, started_at) SELECT campaign_id, gear_id, condition_id, source_id, 'failed', 'made to fail ' || k, started_at FROM i, (SELECT * FROM run WHERE status = 'failed' ORDER BY run_id DESC LIMIT 1)"
expect failed-past-200-md 0 "^52 more failed runs not listed; all of them: droptest sql --db '[^']*rf250\.db' \"SELECT \* FROM run WHERE campaign_id = 2 AND status = 'failed'\"\.$" -- "$bin" report --db "$tmp/rf250.db" --campaign "all failed"
expect failed-past-200-csv 0 '^252 made to fail 250$' -- bash -c "'$bin' report --db '$tmp/rf250.db' --campaign 'all failed' --format csv | python3 -c \"
import csv, sys
r = list(csv.DictReader(sys.stdin))
print(len(r), r[-1]['Reason'])\""
expect all-failed-sink 2 "campaign 'all failed' has no successful run at 3 m/s" -- "$bin" report --db "$tmp/rf.db" --campaign "all failed" --sink 3
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
