#!/usr/bin/env bash
# Diagrams and the campaign report as a user meets them: `droptest plot` draws every kind into
# every format (an SVG's curves, legend and text counted by tests/svg_probe.awk, a PNG's curve
# by its colour, a PDF by its signature), refuses what it cannot draw with exit 2
# and leaves no file behind; the paper campaign's HTML report is opened in headless Chromium,
# and its screenshot must show the tables and the figures, not only exist.
# usage: plot.sh DROPTEST SOURCE_DIR PNG_PROBE
set -u
bin=$1
src=$2
probe=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/lib.sh"
db=$tmp/p.db
out=$tmp/out

# What an SVG shows (tests/svg_probe.awk): `drawn FILE CURVES LEGEND POINTS` prints "drawn"
# when the file holds CURVES data lines of as many colours, each of at least POINTS vertices,
# a legend of LEGEND samples, at least 100 characters (title, axis labels and ticks, legend)
# and its closing tag; else what it holds.
drawn() {
  local got
  got=$(awk -f "$src/tests/svg_probe.awk" "$1" | tr '\n' ' ')
  if grep -q "^<svg\|^<?xml" "$1" && [[ $got =~ ^curves\ $2\ points\ ([0-9]+)\ legend\ $3\ glyphs\ ([0-9]+)\ closed\ 1 ]] &&
    [ "${BASH_REMATCH[1]}" -ge "$4" ] && [ "${BASH_REMATCH[2]}" -ge 100 ]; then
    echo drawn
  else
    echo "$got"
  fi
}

expect help 0 'usage: droptest plot' -- "$bin" plot --help
expect campaign 0 'plot written to .*/load_stroke_7\.svg' -- "$bin" run "$src/campaigns/paper_tables.lua" --db "$db" --param out="$out"
expect campaign-files 0 '^5$' -- bash -c "ls '$out' | grep -cE '^(paper_tables\.html|load_stroke_[4-7]\.svg)$'"
for v in 4 6 7; do
  expect "campaign-load-stroke-$v-drawn" 0 '^drawn$' -- drawn "$out/load_stroke_$v.svg" 2 2 100
done
# at 5 m/s the drop test's record (peaks, no history) too: its stroke, a short line on the axis
expect campaign-load-stroke-5-drawn 0 '^drawn$' -- drawn "$out/load_stroke_5.svg" 3 2 2

# Figures that compare (tests/svg_probe.awk; the text of a PDF by pdftotext): the theoretical
# model dashed and wider under the drop simulation's solid line, the gear's operating and
# structural strokes as limit lines, the title engineers use, the measured peaks
probe() { awk -f "$src/tests/svg_probe.awk" "$1" | tr '\n' ' '; }
expect ls-styles 0 ' dashed 1 widths 2 limits 2 $' -- probe "$out/load_stroke_4.svg"
if ! command -v pdftotext >/dev/null; then
  fail=$((fail + 1))
  echo "FAIL pdftotext: poppler-utils is not installed (make test installs it)"
fi
"$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --sink 5 --out "$tmp/ls5.pdf" >/dev/null 2>&1
pdftotext "$tmp/ls5.pdf" "$tmp/ls5.txt" 2>/dev/null
expect ls-title 0 '^Load-stroke diagram, V_s = 5 m/s, N = 1$' -- grep -x 'Load-stroke diagram.*' "$tmp/ls5.txt"
expect ls-no-translation 0 '^0$' -- bash -c "grep -ci 'power diagram' '$tmp/ls5.txt' || true"
expect ls-strokes 0 'operating stroke 432 mm' -- cat "$tmp/ls5.txt"
expect ls-structural 0 'structural stroke 480 mm, max_stroke <= 480 mm' -- cat "$tmp/ls5.txt"
expect ls-measured 0 '^Drop test, peaks$' -- cat "$tmp/ls5.txt"
# each limit line numbered at the line, named after its number in the legend (names printed
# beside the lines overlapped where two lie close)
expect ls-legend 0 '^1: operating stroke 432 mm$' -- cat "$tmp/ls5.txt"
# --units imperial: the axes and the limit lines in in and lbf by the exact factors (480 mm is
# 480 / 25.4 in, to five figures as the legend names it); the figures were SI whatever the
# report's units
"$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --sink 5 --units imperial --out "$tmp/ls5us.pdf" >/dev/null 2>&1
pdftotext "$tmp/ls5us.pdf" "$tmp/ls5us.txt" 2>/dev/null
expect ls-us-axes 0 '^Stroke / in Strut force / lbf$' -- bash -c "echo \$(grep -x 'Stroke / in' '$tmp/ls5us.txt') \$(grep -x 'Strut force / lbf' '$tmp/ls5us.txt')"
expect ls-us-stroke 0 "structural stroke $(python3 -c 'print("%.5g" % (0.480 / 0.0254))') in" -- cat "$tmp/ls5us.txt"
expect ls-us-no-si 0 '^0$' -- bash -c "grep -c ' mm\\| kN' '$tmp/ls5us.txt' || true"
# ... and the title's sink speed (5 m/s is 5 / 0.3048 ft/s), and each curve's in the legend
# when the curves' conditions differ
expect ls-us-title 0 "^Load-stroke diagram, V_s = $(python3 -c 'print("%g" % (5 / 0.3048))') ft/s, N = 1\$" -- cat "$tmp/ls5us.txt"
"$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --units imperial --out "$tmp/lsallus.pdf" >/dev/null 2>&1
expect ls-us-legend 0 "^Drop simulation, $(python3 -c 'print("%g" % (7 / 0.3048))') ft/s, N = 1\$" -- bash -c "pdftotext '$tmp/lsallus.pdf' - 2>/dev/null"
expect ls-us-legend-no-si 0 '^0$' -- bash -c "pdftotext '$tmp/lsallus.pdf' - 2>/dev/null | grep -c 'm/s' || true"
# the imperial report: the figures' captions, the headline, the rig's note in US units too
# (they said 5 m/s, MPa and kN under tables in ft/s)
"$bin" report --db "$db" --campaign "paper tables" --format html --units imperial --out "$tmp/us.html" >/dev/null 2>&1
v5=$(python3 -c 'print("%g" % (5 / 0.3048))')
expect report-us-caption 0 "<figcaption>Load-stroke diagram at V_s = $v5 ft/s, N = 1: " -- cat "$tmp/us.html"
expect report-us-headline 0 "largest disagreement with the measured row: max_tire_force at V_s = $v5 ft/s, N = 1" -- cat "$tmp/us.html"
expect report-us-rig 0 'lift set-point [0-9.]+ psi gauge \(Eq. 16, T = n p pi R\^2 = [0-9]+ lbf, N = 1.000\)' -- cat "$tmp/us.html"
expect report-us-no-si 0 '^0$' -- bash -c "sed 's/<pre>.*//' '$tmp/us.html' | sed -n '/<h2>Gears/,\$p' | grep -c '[0-9] m/s\\|MPa\\| kN' || true"
expect report-us-md-headline 0 "at V_s = $v5 ft/s, N = 1: " -- "$bin" report --db "$db" --campaign "paper tables" --units imperial
"$bin" plot --db "$db" --campaign "paper tables" --kind sweep --metric system_energy --units imperial --out "$tmp/energyus.pdf" >/dev/null 2>&1
expect sweep-us 0 '^Shock-absorbing system energy / ft-lbf$' -- bash -c "pdftotext '$tmp/energyus.pdf' - 2>/dev/null"
# Fig. 8's panel: the actuators' pressure is gauge (core/rig.c gives it so) and says so
"$bin" plot --db "$db" --campaign "paper tables" --sink 5 --kind time --channels lift,actuator_pressure --out "$tmp/fig8.pdf" >/dev/null 2>&1
expect fig8-gauge 0 '^Pressure, gauge / MPa$' -- bash -c "pdftotext '$tmp/fig8.pdf' - 2>/dev/null"
# a sweep of energies in kJ, no axis exponent
"$bin" plot --db "$db" --campaign "paper tables" --kind sweep --metric system_energy --out "$tmp/energy.pdf" >/dev/null 2>&1
pdftotext "$tmp/energy.pdf" "$tmp/energy.txt" 2>/dev/null
expect sweep-kj 0 '^Shock-absorbing system energy / kJ$' -- cat "$tmp/energy.txt"
expect sweep-no-exponent 0 '^0$' -- bash -c "grep -c '(x10' '$tmp/energy.txt' || true"
# a y label longer than its panel is high goes on two lines, not off the panel
"$bin" plot --db "$db" --campaign "paper tables" --kind sweep --metric max_cg_displacement --out "$tmp/cg.pdf" >/dev/null 2>&1
expect sweep-label-lines 0 '^of centre of gravity / mm$' -- bash -c "pdftotext '$tmp/cg.pdf' - 2>/dev/null"
# a failed criterion: its limit line, and the failed run marked (the limit drop at 1.5 g
# fails; the reserve drop is not judged by it)
expect far25-fail 1 '' -- bash -c "cd '$src' && '$bin' run campaigns/far25.lua --db '$tmp/far.db' --param limit_load_factor=1.5"
"$bin" plot --db "$tmp/far.db" --kind load-stroke --out "$tmp/far.svg" >/dev/null 2>&1
"$bin" plot --db "$tmp/far.db" --kind load-stroke --out "$tmp/far.pdf" >/dev/null 2>&1
expect far25-limits 0 ' limits 3 $' -- probe "$tmp/far.svg"
expect far25-limit-named 0 '^[0-9]: load_factor <= 1.5 \([0-9.]+ kN\)$' -- bash -c "pdftotext '$tmp/far.pdf' - 2>/dev/null"
expect far25-failed 0 '^failed the limit$' -- bash -c "pdftotext '$tmp/far.pdf' - 2>/dev/null"
# a criterion's limit only on the figures of the runs it judges: the reserve drop's structural
# stroke criterion (tag reserve) not on the limit drop's figure, the limit drop's load factor
# and operating stroke criteria (tag limit) not on the reserve drop's (the gear's strokes on both)
"$bin" plot --db "$tmp/far.db" --kind load-stroke --sink "10 ft/s" --out "$tmp/far10.pdf" >/dev/null 2>&1
"$bin" plot --db "$tmp/far.db" --kind load-stroke --sink "12 ft/s" --out "$tmp/far12.pdf" >/dev/null 2>&1
expect far25-limit-own 0 '^load_factor max_stroke <= 432 mm$' -- bash -c "pdftotext '$tmp/far10.pdf' - | grep -o 'load_factor\|max_stroke <= [0-9]* mm' | LC_ALL=C sort | tr '\n' ' ' | sed 's/ \$//'"
expect far25-reserve-own 0 '^max_stroke <= 480 mm operating stroke 432 mm structural stroke 480 mm$' -- bash -c "pdftotext '$tmp/far12.pdf' - | grep -o 'load_factor\|max_stroke <= [0-9]* mm\|[a-z]* stroke [0-9]* mm' | LC_ALL=C sort | tr '\n' ' ' | sed 's/ \$//'"
"$bin" plot --db "$tmp/far.db" --kind sweep --metric load_factor --out "$tmp/farsweep.pdf" >/dev/null 2>&1
expect far25-sweep-failed 0 '^failed the limit$' -- bash -c "pdftotext '$tmp/farsweep.pdf' - 2>/dev/null"
expect far25-pass 0 '^0$' -- bash -c "grep -c 'failed the limit' <(pdftotext '$tmp/ls5.pdf' - 2>/dev/null) || true"
# No label printed over another (tests/pdf_overlap.py reads the PDF's word boxes): the
# business-jet gear's 25.723 drops held to its hand figures (docs/gear-file.md) put six limit
# lines within 50 mm of stroke, whose names, printed beside the lines, overlapped; each is
# numbered at its line and named in the legend. Under --units imperial the five-digit lbf
# ticks overlapped the tire force's axis label, the six-digit ft-lbf ones a sweep's.
mkdir -p "$tmp/bj"
cp "$src/campaigns/gears/bizjet_mlg.lua" "$tmp/bj/gear.lua"
cat >"$tmp/bj/c.lua" <<'LUA'
local dt = require "droptest"
dt.campaign "bizjet 25.723"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = "10 ft/s", tag = "limit" }, model = "theoretical" }
dt.run { gear = gear, condition = dt.condition { sink_speed = "12 ft/s", tag = "reserve" }, model = "theoretical" }
dt.criterion { "max_stroke <= 277.2 mm", tag = "limit" }
dt.criterion { "max_stroke >= 250.8 mm", tag = "limit" }
dt.criterion { "max_stroke <= " .. gear.operating_stroke, tag = "limit" }
dt.criterion { "load_factor <= 2.2", tag = "limit" }
dt.criterion { "load_factor <= 2.0", tag = "limit" }
dt.criterion { "max_stroke <= " .. gear.stroke, tag = "reserve" }
LUA
"$bin" run "$tmp/bj/c.lua" --db "$tmp/bj.db" >/dev/null 2>&1
"$bin" plot --db "$tmp/bj.db" --kind load-stroke --sink "10 ft/s" --out "$tmp/bj10.pdf" >/dev/null 2>&1
overlaps() { python3 "$src/tests/pdf_overlap.py" "$1" | tail -1; }
expect bj-no-overlap 0 '^overlaps 0$' -- overlaps "$tmp/bj10.pdf"
expect bj-named 0 '^1: operating stroke 280 mm, max_stroke <= 280 mm 2: structural stroke 300 mm 3: max_stroke <= 277.2 mm 4: max_stroke >= 250.8 mm 5: load_factor <= 2.2 \([0-9.]+ kN\) 6: load_factor <= 2 \([0-9.]+ kN\)$' -- bash -c "pdftotext '$tmp/bj10.pdf' - | grep '^[1-6]: ' | tr '\\n' ' ' | sed 's/ \$//'"
expect bj-numbered 0 '^1 2 3 4 5 6$' -- bash -c "pdftotext '$tmp/bj10.pdf' - | grep -x '[1-6]\\( [1-6]\\)*' | tr ' ' '\\n' | LC_ALL=C sort | tr '\\n' ' ' | sed 's/ \$//'"
"$bin" plot --db "$tmp/bj.db" --kind load-stroke --units imperial --out "$tmp/bjus.pdf" >/dev/null 2>&1
expect bj-us-no-overlap 0 '^overlaps 0$' -- overlaps "$tmp/bjus.pdf"
expect far25-us-no-overlap 0 '^overlaps 0$' -- bash -c "'$bin' plot --db '$tmp/far.db' --kind load-stroke --units imperial --out '$tmp/farus.pdf' >/dev/null 2>&1; python3 '$src/tests/pdf_overlap.py' '$tmp/farus.pdf' | tail -1"
expect sweep-us-no-overlap 0 '^overlaps 0$' -- overlaps "$tmp/energyus.pdf"
for v in 4 5 6 7; do
  "$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --sink $v --out "$tmp/pt$v.pdf" >/dev/null 2>&1
  expect "paper-$v-no-overlap" 0 '^overlaps 0$' -- overlaps "$tmp/pt$v.pdf"
done
# a legend of 28 rows (24 runs, 3 limits, the failed mark): its page grows and keeps the type
# of the page it grew from (PLplot's type grew with the page: the legend ran off the page and
# the ticks and the limits' names over one another)
(cd "$src/tests/lua" && "$bin" run verdict_limits.lua --db "$tmp/tall.db" --param out="$tmp/tall" >/dev/null 2>&1)
"$bin" plot --db "$tmp/tall.db" --kind load-stroke --out "$tmp/tall.pdf" >/dev/null 2>&1
expect tall-legend-no-overlap 0 '^overlaps 0$' -- overlaps "$tmp/tall.pdf"
expect tall-legend-whole 0 '^[0-9]: load_factor <= 1.5 \([0-9.]+ kN\)$' -- bash -c "pdftotext '$tmp/tall.pdf' - 2>/dev/null"
# a sweep's lines are of a model, not of the measured row stored first (a measured drop at one
# condition, then a sweep of sink speed by lift ratio: the figure drew the lone measured point)
mkdir -p "$tmp/msw"
cp "$src/campaigns/gears/paper_mlg.lua" "$tmp/msw/gear.lua"
cat >"$tmp/msw/c.lua" <<'LUA'
local dt = require "droptest"
local g = dt.gear "gear.lua"
dt.measured { gear = g, condition = dt.condition { sink_speed = 5 }, figures = { max_stroke = "424 mm" } }
dt.runs { gear = g, duration = 0.6, sweep = { sink_speed = {4, 5, 6}, lift_ratio = {0.9, 1.0} } }
LUA
"$bin" run "$tmp/msw/c.lua" --db "$tmp/msw.db" >/dev/null 2>&1
"$bin" plot --db "$tmp/msw.db" --kind sweep --metric max_stroke --out "$tmp/msw.pdf" >/dev/null 2>&1
expect sweep-model-lines 0 '^Lift ratio N = 0.9$' -- bash -c "pdftotext '$tmp/msw.pdf' - 2>/dev/null"

# an output folder from the command line takes files below it, not beside it
printf 'local dt = require "droptest"\ndt.plot { kind = "sweep", out = dt.param("out", "x") .. "/../escape.svg" }\n' > "$tmp/escape.lua"
expect out-escape 2 "escape.svg': a script's paths stay inside" -- "$bin" run "$tmp/escape.lua" --db "$tmp/e.db" --param out="$tmp/sub"

# the probe itself: an empty SVG, one cut short and one with a curve missing are not drawn
printf '<svg xmlns="http://www.w3.org/2000/svg"></svg>\n' >"$tmp/empty.svg"
"$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --out "$tmp/whole.svg" >/dev/null 2>&1
head -c 60000 "$tmp/whole.svg" >"$tmp/cut.svg"
grep -v 'stroke:rgb(21.568627%,49.411765%,72.156863%)' "$tmp/whole.svg" >"$tmp/blue-gone.svg"
expect probe-whole 0 '^drawn$' -- drawn "$tmp/whole.svg" 8 8 100
expect probe-empty 0 '^curves 0 points 0 legend 0 glyphs 0 closed 1 ' -- drawn "$tmp/empty.svg" 8 8 100
expect probe-cut 0 'closed 0 ' -- drawn "$tmp/cut.svg" 8 8 100
expect probe-curve-gone 0 '^curves 7 points [0-9]+ legend 7 ' -- drawn "$tmp/blue-gone.svg" 8 8 100

# every kind into every device: what the SVG shows (the campaign's four sink speeds, each
# simulated and run on the rig: eight curves; the sweep's five series, one of them measured at
# a single speed, a point without a line), the PNG's curves in their colours and the PNG and
# PDF signatures
for kind in load-stroke time sweep; do
  expect "$kind-svg" 0 '' -- "$bin" plot --db "$db" --campaign "paper tables" --kind "$kind" --out "$tmp/$kind.svg"
  if [ "$kind" = sweep ]; then
    expect "$kind-svg-drawn" 0 '^drawn$' -- drawn "$tmp/$kind.svg" 4 5 2
  else
    expect "$kind-svg-drawn" 0 '^drawn$' -- drawn "$tmp/$kind.svg" 8 8 100
  fi
  expect "$kind-png" 0 '' -- "$bin" plot --db "$db" --campaign "paper tables" --kind "$kind" --out "$tmp/$kind.png"
  expect "$kind-png-is-png" 0 'PNG' -- head -c 8 "$tmp/$kind.png"
  # Set1's blue, the second series' (the rig's, not under another curve; a line 2 px wide
  # across the plot: some 700 pixels)
  read -r blue _ < <("$probe" "$tmp/$kind.png" 55,126,184 | tr '\n' ' ')
  expect "$kind-png-drawn" 0 '^yes$' -- bash -c "[ '${blue:-0}' -ge 300 ] && echo yes || echo 'blue pixels: ${blue:-none}'"
  expect "$kind-pdf" 0 '' -- "$bin" plot --db "$db" --campaign "paper tables" --kind "$kind" --out "$tmp/$kind.pdf"
  expect "$kind-pdf-is-pdf" 0 '^%PDF' -- head -c 5 "$tmp/$kind.pdf"
done
theory=$("$bin" sql --db "$db" --csv "SELECT run_id FROM run_overview WHERE source = 'theoretical' ORDER BY run_id LIMIT 1" | tail -1)
rig=$("$bin" sql --db "$db" --csv "SELECT run_id FROM run_overview WHERE source = 'rig' ORDER BY run_id LIMIT 1" | tail -1)
expect runs 0 '' -- "$bin" plot --db "$db" --run "$theory" --run "$rig" --kind time --channels stroke,lift --out "$tmp/runs.svg"
expect runs-drawn 0 '^drawn$' -- drawn "$tmp/runs.svg" 2 2 500
expect rig-channel 0 '' -- "$bin" plot --db "$db" --run "$rig" --kind time --channels piston_travel,actuator_pressure --out "$tmp/rig.svg"
expect rig-channel-drawn 0 '^drawn$' -- drawn "$tmp/rig.svg" 1 1 500

# refusals: exit 2, the reason, and no file left behind (not even the temporary)
measured=$("$bin" sql --db "$db" --csv "SELECT run_id FROM run_overview WHERE source = 'measured' LIMIT 1" | tail -1)
expect no-history 2 "run $measured has no stored time history" -- "$bin" plot --db "$db" --run "$measured" --kind load-stroke --out "$tmp/bad1.svg"
expect bad-kind 2 "--kind 'power': expected load-stroke, time or sweep" -- "$bin" plot --db "$db" --kind power --out "$tmp/bad2.svg"
expect bad-suffix 2 "bad3.jpg: expected a file ending in .svg, .png or .pdf" -- "$bin" plot --db "$db" --kind sweep --out "$tmp/bad3.jpg"
expect empty-campaign 2 "no campaign named 'nope'" -- "$bin" plot --db "$db" --campaign nope --kind load-stroke --out "$tmp/bad4.svg"
expect no-runs-there 2 "has no run with a stored time history at 9 m/s" -- "$bin" plot --db "$db" --campaign "paper tables" --sink 9 --kind load-stroke --out "$tmp/bad5.svg"
expect bad-channel 2 "unknown channel 'speed'" -- "$bin" plot --db "$db" --run "$theory" --kind time --channels speed --out "$tmp/bad6.svg"
expect not-recorded 2 "did not record channel 'piston_travel'" -- "$bin" plot --db "$db" --run "$theory" --kind time --channels piston_travel --out "$tmp/bad7.svg"
expect campaign-rig-channels 0 '' -- "$bin" plot --db "$db" --campaign "paper tables" --sink 5 --kind time --channels lift,actuator_pressure --out "$tmp/rigch.svg"
expect campaign-rig-channels-drawn 0 '^drawn$' -- drawn "$tmp/rigch.svg" 1 1 500
expect bad-metric 2 "unknown metric 'peak'" -- "$bin" plot --db "$db" --kind sweep --metric peak --out "$tmp/bad8.svg"
expect bad-dir 2 "no/such/x.svg: cannot write" -- "$bin" plot --db "$db" --kind sweep --out "$tmp/no/such/x.svg"
expect no-out 2 '--kind and --out are required' -- "$bin" plot --db "$db" --kind sweep
expect nothing-left 0 '^0$' -- bash -c "ls '$tmp' | grep -c '^bad' || true"

# the HTML report: self-contained (nothing fetched), every part there, and seen in a browser
html=$out/paper_tables.html
expect html-no-network 0 '^0$' -- bash -c "grep -cE '(src|href)=\"(https?:)?//' '$html' || true"
expect html-tables 0 '^4$' -- grep -c '<table class="table34">' "$html"
expect html-figures 0 '^11$' -- grep -o '<img src="data:image/svg+xml;base64,' "$html" -c
# the report's first load-stroke figure (after the summary's seven sweeps), at 4 m/s: the simulation and the rig
grep -o 'data:image/svg+xml;base64,[^"]*' "$html" | sed -n 8p | cut -d, -f2 | base64 -d >"$tmp/html1.svg"
expect html-figure-drawn 0 '^drawn$' -- drawn "$tmp/html1.svg" 2 2 100
expect html-identity 0 'Script SHA-256' -- grep -o 'Script SHA-256' "$html"
expect html-verdicts 0 '0 of 17 verdicts failed' -- cat "$html"
expect html-rig 0 'Rig <b>paper lift-simulation drop rig</b>' -- cat "$html"
# a campaign whose names have no space (a criterion of 250 letters, a gear of 120): its HTML
# and TeX reports are read below
mkdir -p "$tmp/wide"
cp "$src/tests/lua/gear.lua" "$tmp/wide/gear.lua"
cat >"$tmp/wide/c.lua" <<'LUA'
local dt = require "droptest"
dt.campaign "wide"
local g = dt.gear "gear.lua"
dt.criterion { "max_stroke <= 420 mm", name = "N" .. string.rep("L", 249) }
dt.run { gear = g:with{ name = "G" .. string.rep("W", 119) }, condition = dt.condition { sink_speed = 4 }, duration = 0.6 }
dt.report { format = "html", out = "wide.html" }
LUA
"$bin" run "$tmp/wide/c.lua" --db "$tmp/wide.db" >/dev/null 2>&1
chromium=$(command -v chromium || true)
if [ -z "$chromium" ]; then
  fail=$((fail + 1))
  echo "FAIL browser: chromium is not installed (make test installs it)"
else
  # headless, as root needs --no-sandbox; a window tall enough for the whole report
  "$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars --window-size=1280,12000 \
    --screenshot="$tmp/shot.png" "file://$html" >/dev/null 2>&1
  "$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --dump-dom "file://$html" 2>/dev/null >"$tmp/dom.html"
  # the browser parsed the tables and the images
  expect dom-tables 0 '^4$' -- grep -c '<table class="table34">' "$tmp/dom.html"
  expect dom-figures 0 '^11$' -- grep -o '<img src="data:image/svg+xml' "$tmp/dom.html" -c
  # What the screenshot shows: the figures' second curve colour (Set1 blue, 55,126,184: the
  # drop simulation in every load-stroke diagram and sweep; about 2 000 pixels a figure), the
  # tables' borders (#888) and ink on a good part of the page.
  read -r blue grey ink < <("$probe" "$tmp/shot.png" 55,126,184 136,136,136 | tr '\n' ' ')
  expect screenshot-figures 0 '^yes$' -- bash -c "[ '${blue:-0}' -ge 12000 ] && echo yes || echo 'blue pixels: ${blue:-none}'"
  expect screenshot-tables 0 '^yes$' -- bash -c "[ '${grey:-0}' -ge 20000 ] && echo yes || echo 'grey pixels: ${grey:-none}'"
  expect screenshot-ink 0 '^yes$' -- bash -c "[ '${ink:-0}' -ge 200000 ] && echo yes || echo 'ink pixels: ${ink:-none}'"
  # names without a space wrap in their cells: the report is as wide as a 1280-pixel window
  # (it had been 4 929 pixels wide); its width is read in an iframe of a page beside it
  printf '<!doctype html><iframe id="f" src="wide.html" style="width:1280px;height:800px"></iframe><script>document.getElementById("f").onload = function () { document.body.setAttribute("data-width", this.contentDocument.documentElement.scrollWidth); };</script>\n' >"$tmp/wide/w.html"
  expect html-long-names 0 'data-width="(1[0-2][0-9][0-9]|[0-9]{1,3})"' -- "$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --allow-file-access-from-files --virtual-time-budget=5000 --dump-dom "file://$tmp/wide/w.html"
fi

# The printable report: print CSS (a page a condition, nothing cut across pages), a PDF by
# headless Chromium with a page for each condition, and a clear refusal without a browser
expect print-css 0 '@media print\{' -- grep -o '@media print{' "$html"
expect print-breaks 0 'section.condition\+section.condition\{break-before:page\}' -- cat "$html"
expect print-avoid 0 'table,tr,figure,pre,section.condition>p.note\{break-inside:avoid\}' -- cat "$html"
expect print-sections 0 '^4$' -- grep -c '^<section class="condition">' "$html"
mkdir -p "$tmp/tmpdir"
expect pdf 0 '' -- env TMPDIR="$tmp/tmpdir" "$bin" report --db "$db" --format pdf --out "$tmp/report.pdf"
expect pdf-temporaries-gone 0 '^0$' -- bash -c "ls -A '$tmp/tmpdir' | wc -l"
expect pdf-signature 0 '^%PDF-' -- head -c 5 "$tmp/report.pdf"
# each condition's table starts a page of its own: its caption on a page no other has
pdftotext "$tmp/report.pdf" "$tmp/report.txt" 2>/dev/null
pages() {
  awk 'BEGIN { RS = "\f" } /V_s = [0-9] m\/s, lift ratio N = 1/ { n++ } END { printf "%d ", n }' "$1"
  grep -o 'V_s = [0-9] m/s, lift ratio N = 1' "$1" | sort -u | wc -l
}
expect pdf-pages 0 '^4 4$' -- pages "$tmp/report.txt"
# a summary of ten metrics keeps its last column (Verdict) on the A4 page (it was cut off at
# max_strut_force): its headers wrap after their names' underscores
"$bin" report --db "$db" --format pdf --metrics max_cg_displacement,max_stroke,max_tire_force,system_energy,strut_energy,load_factor,max_strut_force,max_tire_deflection,strut_efficiency,system_efficiency --out "$tmp/wide.pdf" >/dev/null 2>&1
expect pdf-wide-summary 0 '^1$' -- bash -c "pdftotext -layout '$tmp/wide.pdf' - 2>/dev/null | grep -A3 'summary, a row per condition' | grep -c ' Verdict\$'"
expect pdf-no-browser 2 'neither chromium nor chromium-browser is on PATH: install it \(apt-get install chromium\)' -- env PATH=/nonexistent "$bin" report --db "$db" --format pdf --out "$tmp/nobrowser.pdf"
expect pdf-bad-browser 2 '/bin/false exited with status 1' -- env DROPTEST_CHROMIUM=/bin/false "$bin" report --db "$db" --format pdf --out "$tmp/nobrowser.pdf"
expect pdf-no-such-browser 2 'DROPTEST_CHROMIUM=/nonexistent is not an executable browser' -- env DROPTEST_CHROMIUM=/nonexistent "$bin" report --db "$db" --format pdf --out "$tmp/nobrowser.pdf"
expect pdf-nothing-left 0 '^0$' -- bash -c "ls '$tmp' | grep -c nobrowser || true"
# stopped while the browser prints (a stand-in that waits): the browser stopped too, exit 143,
# no PDF and no temporary left
# (its sleep's length is this test's own, so that another test's stand-ins are not counted)
slow="60.$$"
printf '#!/bin/sh\nexec sleep %s\n' "$slow" >"$tmp/slowbrowser"
chmod +x "$tmp/slowbrowser"
mkdir -p "$tmp/tmpstop"
TMPDIR="$tmp/tmpstop" DROPTEST_CHROMIUM="$tmp/slowbrowser" "$bin" report --db "$db" --format pdf --out "$tmp/stopped.pdf" 2>"$tmp/stopped.err" &
stopper=$!
for _ in $(seq 100); do ls "$tmp/tmpstop" | grep -q droptest-chromium && break; sleep 0.1; done
kill -TERM "$stopper"
wait "$stopper"
stopped=$?
expect pdf-sigterm 0 '^143 interrupted by SIGTERM' -- bash -c "echo $stopped \$(grep -o 'interrupted by SIGTERM' '$tmp/stopped.err')"
expect pdf-sigterm-nothing-left 0 '^0 0$' -- bash -c "echo \$(ls -A '$tmp/tmpstop' | wc -l) \$(ls '$tmp' | grep -c stopped.pdf)"
expect pdf-sigterm-browser-stopped 0 '^0$' -- bash -c "pgrep -fc '^sleep $slow\$' || true"
# a browser that hangs (and leaves a child behind) is stopped, group and all, at the time limit
hung1="61.$$" hung2="62.$$"
printf '#!/bin/sh\nsleep %s &\nexec sleep %s\n' "$hung1" "$hung2" >"$tmp/hungbrowser"
chmod +x "$tmp/hungbrowser"
expect pdf-timeout 2 'hungbrowser did not finish within 1 s and was stopped; no PDF written' -- env DROPTEST_PDF_TIMEOUT=1 DROPTEST_CHROMIUM="$tmp/hungbrowser" timeout 30 "$bin" report --db "$db" --format pdf --out "$tmp/hung.pdf"
expect pdf-timeout-group-stopped 0 '^0 0$' -- bash -c "echo \$(pgrep -fc '^sleep ($hung1|$hung2)\$') \$(ls '$tmp' | grep -c hung.pdf)"
expect pdf-not-terminal 2 'a PDF is not for the terminal' -- script -qec "'$bin' report --db '$db' --format pdf" /dev/null

# A calibration's bands on its figures (docs/calibration.md): the paper gear calibrated at 5 m/s
# and predicting 4, 6 and 7 m/s; each sweep shades the calibrated source's figures +- 2 sd
# (linearised) under its line, one polygon over the four points, its legend names it, and an
# unbounded sd (NULL in calibration_band) leaves a gap that the legend and the report's caption
# name: the band over 4-5 m/s, a bar at 7 m/s, none at 6 m/s.
cal=$tmp/cal.db
expect cal-campaign 0 'campaign paper calibration' -- "$bin" run "$src/campaigns/paper_calibrate.lua" --db "$cal"
"$bin" plot --db "$cal" --kind sweep --metric max_stroke --out "$tmp/calband.svg" >/dev/null 2>&1
expect cal-band-drawn 0 ' bands 1 9 bars 0 dashed ' -- probe "$tmp/calband.svg"
"$bin" plot --db "$cal" --kind sweep --metric max_stroke --out "$tmp/calband.pdf" >/dev/null 2>&1
expect cal-band-legend 0 '^\+- 2 sd \(linearised\)$' -- bash -c "pdftotext '$tmp/calband.pdf' - 2>/dev/null"
# a band many times its figure (the time of the strut force's peak, +- 19 s on 0.19 s) is cut at
# the frame, and says so, rather than flatten the lines
"$bin" plot --db "$cal" --kind sweep --metric time_max_strut_force --out "$tmp/calcut.pdf" >/dev/null 2>&1
expect cal-band-cut 0 '^\+- 2 sd \(linearised\), cut at the frame$' -- bash -c "pdftotext '$tmp/calcut.pdf' - 2>/dev/null"
expect cal-band-cut-axis 0 '^0\.4$' -- bash -c "pdftotext '$tmp/calcut.pdf' - 2>/dev/null"
"$bin" plot --db "$cal" --kind sweep --metric max_stroke --units imperial --out "$tmp/calbandus.pdf" >/dev/null 2>&1
expect cal-band-imperial 0 '^Maximum shock-absorber stroke / in$' -- bash -c "pdftotext '$tmp/calbandus.pdf' - 2>/dev/null"
cp "$cal" "$tmp/gap.db"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"UPDATE calibration_band SET sd = NULL WHERE metric = 'max_stroke' AND condition_id IN (SELECT condition_id FROM condition WHERE sink_speed = 6)\"); c.commit()" "$tmp/gap.db"
"$bin" plot --db "$tmp/gap.db" --kind sweep --metric max_stroke --out "$tmp/gap.svg" >/dev/null 2>&1
expect cal-band-gap 0 ' bands 1 5 bars 3 dashed ' -- probe "$tmp/gap.svg"
"$bin" plot --db "$tmp/gap.db" --kind sweep --metric max_stroke --out "$tmp/gap.pdf" >/dev/null 2>&1
expect cal-band-gap-legend 0 '^\+- 2 sd \(linearised\); gap: unbounded$' -- bash -c "pdftotext '$tmp/gap.pdf' - 2>/dev/null"
"$bin" report --db "$tmp/gap.db" --format html --out "$tmp/gap.html" >/dev/null 2>&1
expect cal-band-gap-caption 0 'stroke against Sink speed, one line per source; shaded: the calibrated model&#39;s figures \+- 2 sd \(linearised, from its parameters&#39; covariance\); no band \(a gap\) at Sink speed = 6 m/s, where the sd is unbounded' -- cat "$tmp/gap.html"
expect cal-band-caption-bounded 0 '^4$' -- bash -c "grep -o 'one line per source; shaded: the calibrated[^<]*covariance)<' '$tmp/gap.html' | grep -vc unbounded"
"$bin" report --db "$cal" --format html --out "$tmp/cal.html" >/dev/null 2>&1
if [ -n "$chromium" ]; then
  # the shade a reader sees: Set1 blue at a quarter over white (205,223,237), in the five
  # sweeps of the screenshot (about 10 000 pixels a figure); none before the bands
  "$chromium" --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars --window-size=1280,6000 \
    --screenshot="$tmp/calshot.png" "file://$tmp/cal.html" >/dev/null 2>&1
  read -r shade _ < <("$probe" "$tmp/calshot.png" 205,223,237 | tr '\n' ' ')
  expect cal-band-screenshot 0 '^yes$' -- bash -c "[ '${shade:-0}' -ge 20000 ] && echo yes || echo 'band pixels: ${shade:-none}'"
fi

# A dense calibrated sweep (100 predicted speeds, drawn as a line without symbols) beside the
# single points of the drop test and the uncalibrated gear at 5 m/s: each point drawn as a
# symbol, not lost (a line of one point is nothing)
dense=$tmp/dense.db
expect dense-campaign 0 'campaign dense calibration' -- "$bin" run "$src/tests/lua/calibrate_dense.lua" --db "$dense" --param campaigns="$src/campaigns"
"$bin" plot --db "$dense" --kind sweep --metric max_stroke --out "$tmp/dense.pdf" >/dev/null 2>&1
expect dense-lone-points 0 '^4$' -- bash -c "pdftotext '$tmp/dense.pdf' - 2>/dev/null | grep -o '●' | wc -l"
# the band stops at the 64th predicted condition (the first 64 alone are banded): the legend and
# the report's caption say so, rather than leave the rest of the line silently bare
expect dense-band-legend 0 '^\+- 2 sd \(linearised\); none past the first 64 predicted$' -- bash -c "pdftotext '$tmp/dense.pdf' - 2>/dev/null"
"$bin" report --db "$dense" --format html --out "$tmp/dense.html" >/dev/null 2>&1
expect dense-band-caption 0 'stroke against Sink speed, one line per source; shaded: [^<]*covariance\); no band at 36 of its conditions, past the first 64 predicted ones, which alone are banded' -- cat "$tmp/dense.html"
# the notes under the conditions' tables say +- where a band is stored, and that none is where
# it is not (they said "+- is two standard deviations" under a row with no +-): a store migrated
# from before schema 12, its calibration without bands
cp "$cal" "$tmp/old.db"
sqlite3 "$tmp/old.db" "DELETE FROM calibration_band; UPDATE calibration SET misfit = NULL, unidentified = NULL"
"$bin" report --db "$tmp/old.db" --format md >"$tmp/old.md" 2>&1
expect old-store-no-band-note 0 '^4 0$' -- bash -c "echo \$(grep -c 'no band (+-) is stored for its figures here (a calibration before schema 12' '$tmp/old.md') \$(grep -c '+- is two\|[0-9] +- [0-9]' '$tmp/old.md')"

# every sd unbounded at 64 conditions: the caption lists whole values and counts the rest, then
# says where the sd is unbounded and where no band was computed (it was cut mid-value, "4.76, 4
# m/s, where the ", and lost the rest)
cp "$dense" "$tmp/densenull.db"
python3 -c "import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); c.execute(\"UPDATE calibration_band SET sd = NULL WHERE metric = 'max_stroke'\"); c.commit()" "$tmp/densenull.db"
"$bin" report --db "$tmp/densenull.db" --format html --out "$tmp/densenull.html" >/dev/null 2>&1
expect dense-null-caption 0 'no band \(a gap\) at Sink speed = 3.04, 3.08, [0-9., ]*, 4.76 m/s and 20 more, where the sd is unbounded; no band at 36 of its conditions' -- cat "$tmp/densenull.html"

# every sd of a figure unbounded: nothing shaded, and neither the caption nor the legend says it
# is ("shaded: ... +- 2 sd" and "+- 2 sd (linearised); gap: unbounded" before)
cp "$cal" "$tmp/allnull.db"
sqlite3 "$tmp/allnull.db" "UPDATE calibration_band SET sd = NULL WHERE metric = 'max_stroke'"
"$bin" report --db "$tmp/allnull.db" --format html --out "$tmp/allnull.html" >/dev/null 2>&1
expect all-unbounded-caption 0 'stroke against Sink speed, one line per source; not shaded: the calibrated model&#39;s figures have no band; no band \(a gap\) at Sink speed = 4, 5, 6, 7 m/s, where the sd is unbounded' -- cat "$tmp/allnull.html"
"$bin" plot --db "$tmp/allnull.db" --kind sweep --metric max_stroke --out "$tmp/allnull.pdf" >/dev/null 2>&1
expect all-unbounded-legend 0 '^no band: its sd is unbounded$' -- bash -c "pdftotext '$tmp/allnull.pdf' - 2>/dev/null"

# six banded lines (six calibrations): each band's legend box in its own line's shade, as its
# band is; the colour map's five spare entries gave the first box the sixth band's colour
expect six-campaign 0 'campaign six calibrations' -- "$bin" run "$src/tests/lua/calibrate_six.lua" --db "$tmp/six.db" --param campaigns="$src/campaigns"
"$bin" plot --db "$tmp/six.db" --kind sweep --metric max_stroke --out "$tmp/six.svg" >/dev/null 2>&1
# (the shades' colours, then how many fills of each there are: a band and its box)
expect six-band-colours 0 '^6 2$' -- bash -c "grep -o 'fill:rgb([^)]*);fill-opacity:0.25;' '$tmp/six.svg' | sort | uniq -c | awk '{n++; c[\$1]} END {printf \"%d\", n; for (k in c) printf \" %s\", k; print \"\"}'"

# Two gear variants at the same conditions: a curve each on the load-stroke diagram and a line
# each on the sweep, each named by its gear (the latest run of one gear used to hide the other)
(cd "$src/tests/lua" && "$bin" run plot_variants.lua --db "$tmp/var.db" >/dev/null 2>&1)
"$bin" plot --db "$tmp/var.db" --campaign "plot variants" --sink 5 --kind load-stroke --out "$tmp/var_ls.svg" >/dev/null 2>&1
"$bin" plot --db "$tmp/var.db" --campaign "plot variants" --kind sweep --metric max_stroke --out "$tmp/var_sw.svg" >/dev/null 2>&1
expect variants-load-stroke-drawn 0 '^drawn$' -- drawn "$tmp/var_ls.svg" 2 2 100
expect variants-sweep-drawn 0 '^drawn$' -- drawn "$tmp/var_sw.svg" 2 2 3
"$bin" plot --db "$tmp/var.db" --campaign "plot variants" --sink 5 --kind load-stroke --out "$tmp/var_ls.pdf" >/dev/null 2>&1
"$bin" plot --db "$tmp/var.db" --campaign "plot variants" --kind sweep --metric max_stroke --out "$tmp/var_sw.pdf" >/dev/null 2>&1
for k in ls sw; do
  expect "variants-$k-named" 0 '^2$' -- bash -c "pdftotext '$tmp/var_$k.pdf' - 2>/dev/null | grep -cxE 'Theoretical simulation, (paper main gear|large orifice)'"
done

# a variant's long name (the field it changed, as gear:with names it) ends inside the page,
# in smaller type, where it was cut at the right edge: every word's box within the page's width
long="paper main gear [strut.oil.main.orifice=0.000200000000000, strut.air.pressure=1300000.0]"
(cd "$src/tests/lua" && "$bin" run plot_variants.lua --db "$tmp/long.db" --param name="$long" >/dev/null 2>&1)
for k in load-stroke sweep; do
  "$bin" plot --db "$tmp/long.db" --campaign "plot variants" --sink 5 --kind $k --metric max_stroke --out "$tmp/long_$k.pdf" >/dev/null 2>&1
  expect "variants-long-name-inside-$k" 0 '^inside$' -- bash -c "pdftotext -bbox '$tmp/long_$k.pdf' - 2>/dev/null | awk -F'\"' '/<page /{w=\$2} /<word /{if (\$6 + 0 > w - 2) out = out \" \" \$6} /orifice/{seen=1} END{print (seen && out == \"\") ? \"inside\" : \"cut at\" out}'"
done

# and the PDF report keeps every column of its verdicts on the A4 page (the table ran past the
# 14 mm margin, its Attitude column cut): every word within the page less its margin
"$bin" report --db "$tmp/long.db" --format pdf --units imperial --out "$tmp/long.pdf" >/dev/null 2>&1
expect variants-long-name-report-inside 0 '^inside$' -- bash -c "pdftotext -bbox '$tmp/long.pdf' - 2>/dev/null | awk -F'\"' '/<page /{w=\$2} /<word /{if (\$6 + 0 > w - 39.2) out = out \" \" \$6} />Attitude</{seen=1} END{print (seen && out == \"\") ? \"inside\" : \"cut at\" out}'"

# The TeX tables fit the page: compiled by pdflatex, no box too wide
if ! command -v pdflatex >/dev/null; then
  fail=$((fail + 1))
  echo "FAIL pdflatex: texlive-latex-base is not installed (make test installs it)"
else
  mkdir -p "$tmp/tex"
  "$bin" report --db "$db" --format tex --conditions all --out "$tmp/tex/r.tex" >/dev/null 2>&1
  printf '\\documentclass{article}\n\\usepackage{longtable,tabularx,lscape}\n\\begin{document}\n\\input{r.tex}\n\\end{document}\n' >"$tmp/tex/doc.tex"
  (cd "$tmp/tex" && pdflatex -interaction=nonstopmode -halt-on-error doc.tex >/dev/null 2>&1)
  expect tex-compiles 0 '^%PDF' -- head -c 4 "$tmp/tex/doc.pdf"
  expect tex-fits 0 '^0$' -- bash -c "grep -c 'Overfull .hbox' '$tmp/tex/doc.log' || true"
  expect tex-one-float-a-condition 0 '^4$' -- grep -c '^\\begin{table}' "$tmp/tex/r.tex"
  # a gear variant's long name wraps at its field's path and value, in the verdicts' run
  # column and the Tables 3-4 source column, where its one word ran 68 pt into the next column
  mkdir -p "$tmp/texv"
  "$bin" report --db "$tmp/long.db" --format tex --units imperial --out "$tmp/texv/r.tex" >/dev/null 2>&1
  cp "$tmp/tex/doc.tex" "$tmp/texv/doc.tex"
  (cd "$tmp/texv" && pdflatex -interaction=nonstopmode -halt-on-error doc.tex >/dev/null 2>&1)
  expect tex-variant-compiles 0 '^%PDF' -- head -c 4 "$tmp/texv/doc.pdf"
  expect tex-variant-wraps 0 '^0$' -- bash -c "grep -c 'Overfull .hbox.* in paragraph' '$tmp/texv/doc.log' || true"
  # a name without a space wraps in its column (one of 250 letters had run 1 260 pt past it)
  mkdir -p "$tmp/wide/tex"
  "$bin" report --db "$tmp/wide.db" --format tex --out "$tmp/wide/tex/r.tex" >/dev/null 2>&1
  cp "$tmp/tex/doc.tex" "$tmp/wide/tex/doc.tex"
  (cd "$tmp/wide/tex" && pdflatex -interaction=nonstopmode -halt-on-error doc.tex >/dev/null 2>&1)
  expect tex-long-names 0 '^0$' -- bash -c "grep -c 'Overfull .hbox' '$tmp/wide/tex/doc.log' || true"
fi

# a label's control characters print as spaces: a newline had broken a legend entry into lines
# printed over the next entries' (a measured label "m\n# two\nthree" over "1: operating stroke")
mkdir -p "$tmp/nl"
cp "$src/tests/lua/gear.lua" "$tmp/nl/gear.lua"
cat >"$tmp/nl/c.lua" <<'LUA'
local dt = require "droptest"
dt.campaign "newline"
local g = dt.gear "gear.lua"
local c = dt.condition { sink_speed = 4 }
dt.run { gear = g, condition = c, duration = 0.6, label = "run\none" }
dt.measured { gear = g, condition = c, source = "m", kind = "measured", label = "meas\n# two\nthree",
              figures = { max_stroke = "420 mm" } }
LUA
"$bin" run "$tmp/nl/c.lua" --db "$tmp/nl.db" >/dev/null 2>&1
"$bin" plot --db "$tmp/nl.db" --kind load-stroke --out "$tmp/nl.pdf" >/dev/null 2>&1
expect legend-newline 0 'meas # two three' -- pdftotext -layout "$tmp/nl.pdf" -
expect legend-newline-run 0 'run one' -- pdftotext -layout "$tmp/nl.pdf" -

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
