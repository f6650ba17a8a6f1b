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
for v in 4 5 6 7; do
  expect "campaign-load-stroke-$v-drawn" 0 '^drawn$' -- drawn "$out/load_stroke_$v.svg" 2 2 100
done

# an output folder from the command line takes files below it, not beside it
printf 'local dt = require "droptest"\ndt.plot { kind = "sweep", out = dt.param("out", "x") .. "/../escape.svg" }\n' > "$tmp/escape.lua"
expect out-escape 2 "escape.svg': a script's paths stay inside" -- "$bin" run "$tmp/escape.lua" --db "$tmp/e.db" --param out="$tmp/sub"

# the probe itself: an empty SVG, one cut short and one with a curve missing are not drawn
printf '<svg xmlns="http://www.w3.org/2000/svg"></svg>\n' >"$tmp/empty.svg"
"$bin" plot --db "$db" --campaign "paper tables" --kind load-stroke --out "$tmp/whole.svg" >/dev/null 2>&1
head -c 60000 "$tmp/whole.svg" >"$tmp/cut.svg"
grep -v 'stroke:rgb(21.568627%,49.411765%,72.156863%)' "$tmp/whole.svg" >"$tmp/blue-gone.svg"
expect probe-whole 0 '^drawn$' -- drawn "$tmp/whole.svg" 8 8 100
expect probe-empty 0 '^curves 0 points 0 legend 0 glyphs 0 closed 1 $' -- drawn "$tmp/empty.svg" 8 8 100
expect probe-cut 0 'closed 0 $' -- drawn "$tmp/cut.svg" 8 8 100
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
fi

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
