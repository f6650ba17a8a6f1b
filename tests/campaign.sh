#!/usr/bin/env bash
# Campaign scripts as `droptest run` carries them out: the Lua API (tests/lua/api.lua asserts
# inside Lua), the sandbox (each escape gives its error), runaway loops and a memory bomb
# stopped, a Lua error in the solver's lift law failing only its run, exit codes, --dry-run
# writing nothing, --resume after SIGKILL redoing nothing finished, and the shipped campaigns.
# usage: campaign.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
test_dirs "$1" "$2"

expect help 0 'usage: droptest run CAMPAIGN.lua' -- "$bin" run --help
expect api 0 '^api: ok$' -- "$bin" run "$lua/api.lua" --db "$tmp/api.db" --param speed=6
expect api-stored 0 '^4\|1\|5$' -- q "$tmp/api.db" "SELECT sum(source_kind = 'model'), sum(source_kind = 'measured'), count(*) FROM run_overview"
expect user-metric 0 '^4$' -- q "$tmp/api.db" "SELECT count(*) FROM metric WHERE name = 'peak_deceleration' AND unit = 'm/s2' AND value > 0"
expect script-hash 0 '^64\|completed\|\{"speed":"6"\}$' -- q "$tmp/api.db" "SELECT length(script_sha256), status, parameters FROM campaign"
expect unknown-param 2 "--param nope: the script asks for no parameter of that name" -- "$bin" run "$lua/api.lua" --db "$tmp/api.db" --param speed=6 --param nope=1
expect bad-param 2 "--param 'speed': expected NAME=VALUE" -- "$bin" run "$lua/api.lua" --param speed

# --param of any length: a long name named whole, a long value whole, too many refused
long=$(printf 'n%.0s' $(seq 1 2000))
expect param-long-name 2 "--param n{2000}: the script asks for no parameter" -- "$bin" run "$lua/param_long.lua" --dry-run --param "$long=1"
expect param-long-value 0 "^text length 5000$" -- "$bin" run "$lua/param_long.lua" --dry-run --param "text=$(printf 'v%.0s' $(seq 1 5000))"
many=(); for i in $(seq 1 65); do many+=(--param "p$i=1"); done
expect param-too-many 2 "--param 'p65': more than 64 parameters" -- "$bin" run "$lua/param_long.lua" --dry-run "${many[@]}"
long_dir=$tmp/$(printf 'd%.0s' $(seq 1 200))/$(printf 'e%.0s' $(seq 1 200))/$(printf 'f%.0s' $(seq 1 200))/$(printf 'g%.0s' $(seq 1 200))/$(printf 'h%.0s' $(seq 1 200))
mkdir -p "$long_dir" && cp "$lua/param_long.lua" "$long_dir/"
expect script-folder-long 2 "the script's folder is longer than 1023 characters" -- "$bin" run "$long_dir/param_long.lua" --dry-run

expect label-long 2 "label = 'x{40}\.\.\.': 300 characters, at most 255 here" -- "$bin" run "$lua/label_long.lua" --db "$tmp/ll.db"
expect tag-long 2 "tag = 't{40}\.\.\.': 100 characters, at most 63 here" -- "$bin" run "$lua/label_long.lua" --db "$tmp/ll.db" --param what=tag
# the sandbox: each escape named, with file and line and a traceback
for e in os io package load dofile debug gc; do
  expect "escape-$e" 2 "escape_$e.lua:[0-9]+: unknown global '(os|io|package|load|dofile|debug|collectgarbage)'" -- "$bin" run "$lua/escape_$e.lua" --db "$tmp/esc.db"
done
expect escape-require 2 "escape_require.lua:1: module 'os' not found \(a campaign can require only 'droptest'\)" -- "$bin" run "$lua/escape_require.lua" --db "$tmp/esc.db"
expect escape-dump 2 "escape_dump.lua:1: attempt to call a nil value \(field 'dump'\)" -- "$bin" run "$lua/escape_dump.lua" --db "$tmp/esc.db"
expect escape-metatable 2 "escape_metatable.lua:1: attempt to index a boolean value" -- "$bin" run "$lua/escape_metatable.lua" --db "$tmp/esc.db"
# the real libraries are nowhere to be had: not through require, not through the string
# metatable; the userdata's shared metatables are not handed out
expect escape-require-g 2 "escape_require_g.lua:1: module '_G' not found" -- "$bin" run "$lua/escape_require_g.lua" --db "$tmp/esc.db"
expect escape-nul 2 "escape_nul.lua:3: .*a path with a NUL character inside" -- "$bin" run "$lua/escape_nul.lua" --db "$tmp/esc.db"
expect escape-require-string 2 "escape_require_string.lua:1: module 'string' not found" -- "$bin" run "$lua/escape_require_string.lua" --db "$tmp/esc.db"
expect escape-require-core 2 "escape_require_core.lua:1: module 'droptest.core' not found" -- "$bin" run "$lua/escape_require_core.lua" --db "$tmp/esc.db"
expect escape-string-dump 2 "escape_string_dump.lua:2: attempt to call a nil value \(local 'dump'\)" -- "$bin" run "$lua/escape_string_dump.lua" --db "$tmp/esc.db"
expect escape-gear-gc 2 "escape_gear_gc.lua:4: attempt to index a string value \(local 'mt'\)" -- "$bin" run "$lua/escape_gear_gc.lua" --db "$tmp/esc.db"
expect escape-result-index 2 "escape_result_index.lua:6: attempt to index a string value \(local 'mt'\)" -- "$bin" run "$lua/escape_result_index.lua" --db "$tmp/esc.db"
expect escape-bench-index 2 "escape_bench_index.lua:4: attempt to index a nil value \(field '__index'\)" -- "$bin" run "$lua/escape_bench_index.lua" --db "$tmp/esc.db"
# the string-metatable route: the strings' shared metatable cannot be read, replaced or
# written through a string value, and the script's string table is its own copy, so that
# changing it reaches neither the strings' methods nor the host's library
expect escape-string-setmetatable 2 "escape_string_setmetatable.lua:2: bad argument #1 to 'setmetatable' \(table expected, got string\)" -- "$bin" run "$lua/escape_string_setmetatable.lua" --db "$tmp/esc.db"
expect escape-string-newindex 2 "escape_string_newindex.lua:2: attempt to index a string value \(constant ''\)" -- "$bin" run "$lua/escape_string_newindex.lua" --db "$tmp/esc.db"
expect escape-string-index 2 "escape_string_index.lua:3: attempt to index a nil value \(local 'lib'\)" -- "$bin" run "$lua/escape_string_index.lua" --db "$tmp/esc.db"
expect escape-string-rawget 2 "escape_string_rawget.lua:2: bad argument #1 to 'rawget' \(table expected, got boolean\)" -- "$bin" run "$lua/escape_string_rawget.lua" --db "$tmp/esc.db"
expect escape-string-copy 2 "escape_string_copy.lua:9: methods: abab X; host: droptest:[0-9]+: sink_speed = '3 parsec': unknown unit 'parsec'" -- "$bin" run "$lua/escape_string_copy.lua" --db "$tmp/esc.db"
expect escape-string-rep 2 "escape_string_rep.lua: memory limit of 16 MiB exceeded \(raise it with --max-memory\)" -- "$bin" run "$lua/escape_string_rep.lua" --db "$tmp/esc.db" --max-memory 16
expect escape-path 2 "escape_path.lua:2: path '../../campaigns/gears/paper_mlg.lua': a script's paths stay inside the campaign's folder" -- "$bin" run "$lua/escape_path.lua" --db "$tmp/esc.db"
expect escape-import 2 "path '/etc/passwd': a script's paths stay inside" -- "$bin" run "$lua/escape_import.lua" --db "$tmp/esc.db"
# tests/lua's gear and rig are copies of the shipped ones (a link would lead a script outside
# its folder): they stay the same
expect fixture-gear 0 '^same$' -- bash -c "cmp '$lua/gear.lua' '$src/campaigns/gears/paper_mlg.lua' && echo same"
expect fixture-rig 0 '^same$' -- bash -c "cmp '$lua/rig.lua' '$src/campaigns/rigs/paper_rig.lua' && echo same"
# symbolic links: a script's path resolved, links followed, stays in the campaign's folder or
# under what the command line gave; a campaign a colleague sends may ship links (git keeps them)
sl=$tmp/sl
mkdir -p "$sl/sub" "$tmp/outside"
cp "$lua/escape_symlink.lua" "$lua/gear.lua" "$lua/rig.lua" "$sl/"
cp "$lua/gear.lua" "$lua/rig.lua" "$sl/sub/"
cp "$lua/gear.lua" "$lua/rig.lua" "$tmp/outside/"
printf 'time [s],tire_force [N]\n0,0\n' >"$tmp/outside/drop.csv"
ln -s "$tmp/outside" "$sl/lnk"
ln -s / "$sl/lnk2"
ln -s sub "$sl/in"
ln -s "$tmp/outside" "$sl/sub/out"
outside_msg="a script's paths stay inside the campaign's folder .* \\(it leads outside through a symbolic link\\)"
for w in report report-new-folder plot import gear rig replay record-folder record; do
  expect "symlink-$w" "$([ $w = record ] && echo 0 || echo 2)" "path 'lnk2?(/[^']*)?': $outside_msg" -- "$bin" run "$sl/escape_symlink.lua" --db "$tmp/sl.db" --param what=$w
done
expect symlink-nothing-written 0 '^drop.csv gear.lua rig.lua $' -- bash -c "ls '$tmp/outside' | tr '\n' ' '"
expect symlink-import-quiet 1 '^$' -- bash -c "'$bin' run '$sl/escape_symlink.lua' --db '$tmp/sl.db' --param what=import 2>&1 | grep root"
printf 'secret line,x\n' >"$tmp/outside/secret.csv"
expect symlink-import-given 2 "secret.csv:1: column 1: expected 'name \\[unit\\]' \\(the text is not quoted: the file lies outside the campaign's folder\\)" -- "$bin" run "$sl/escape_symlink.lua" --db "$tmp/sl.db" --param what=import-param --param file="$tmp/outside/secret.csv"
expect symlink-import-given-quiet 1 '^$' -- bash -c "'$bin' run '$sl/escape_symlink.lua' --db '$tmp/sl.db' --param what=import-param --param file='$tmp/outside/secret.csv' 2>&1 | grep secret.line"
cp "$tmp/outside/secret.csv" "$sl/"
expect symlink-import-inside 2 "secret.csv:1: column 1 'secret line': expected" -- "$bin" run "$sl/escape_symlink.lua" --db "$tmp/sl.db" --param what=import-param --param file="$sl/secret.csv"
expect symlink-inside 0 '^inside: ok' -- "$bin" run "$sl/escape_symlink.lua" --db "$tmp/sl.db" --param what=inside
expect symlink-param 2 "path '$sl/in/out/gear.lua': $outside_msg" -- "$bin" run "$sl/escape_symlink.lua" --db "$tmp/sl.db" --param what=param --param dir="$sl/in"
# escape sequences in a script's names do not reach the terminal: the summary and the failed
# criteria print control characters as ?, the store keeps the text as given
cat >"$sl/esc_term.lua" <<'LUA'
local dt = require "droptest"
dt.campaign "\27[2Jclear\27]0;title\7"
local g = dt.gear "gear.lua"
dt.run { gear = g, condition = dt.condition { sink_speed = 3 } }
dt.criterion { "max_stroke <= 1 mm", name = "\27[31mred" }
LUA
expect term-summary 1 '^campaign \?\[2Jclear\?\]0;title\?: 1 runs' -- "$bin" run "$sl/esc_term.lua" --db "$tmp/term.db"
expect term-criterion 1 '^  \?\[31mred \(max_stroke <= 1.00 mm\): 1 failed; worst: ' -- "$bin" run "$sl/esc_term.lua" --db "$tmp/term.db"
expect term-no-escape 1 '^0$' -- bash -c "'$bin' run '$sl/esc_term.lua' --db '$tmp/term.db' 2>&1 | grep -c \$'[\\x01-\\x08\\x0b-\\x1f\\x7f]'"
expect term-stored 0 '^1B5B324A636C656172$' -- q "$tmp/term.db" "SELECT DISTINCT substr(hex(name), 1, 18) FROM campaign WHERE name LIKE '%clear%'"
# and by the other routes: the dry run's plan, the resume line, simulate's gear name
expect term-dry-run 0 '^0$' -- bash -c "'$bin' run '$sl/esc_term.lua' --dry-run 2>&1 | grep -c \$'[\\x01-\\x08\\x0b-\\x1f\\x7f]'; true"
expect term-resume 0 '^0$' -- bash -c "'$bin' run '$sl/esc_term.lua' --db '$tmp/term.db' --resume 2>&1 | grep -c \$'[\\x01-\\x08\\x0b-\\x1f\\x7f]'; true"
{ echo "local g = (function()"; cat "$lua/gear.lua"; echo "end)()"; printf 'g.name = "N\\27[2J"\nreturn g\n'; } >"$tmp/esc_gear.lua"
expect term-simulate 0 '^N\?\[2J: theoretical model' -- "$bin" simulate --gear "$tmp/esc_gear.lua" --sink 3
expect traceback 2 'stack traceback:' -- "$bin" run "$lua/escape_os.lua" --db "$tmp/esc.db"
expect recorded 0 "^failed\|.*escape_os.lua:1: unknown global 'os'" -- q "$tmp/esc.db" "SELECT status, message FROM campaign WHERE name = 'escape_os'"
expect path-from-cli 0 "^api: ok" -- "$bin" run "$lua/api.lua" --db "$tmp/api2.db" --param speed=6

# limits: instructions, pcall cannot swallow them, memory, time, hooks
expect loop 2 'loop.lua:2: instruction limit of 1000000 exceeded \(raise it with --max-instructions\)' -- "$bin" run "$lua/loop.lua" --db "$tmp/lim.db" --max-instructions 1e6
expect pcall-loop 2 'instruction limit of 1000000 exceeded' -- "$bin" run "$lua/pcall_loop.lua" --db "$tmp/lim.db" --max-instructions 1e6
expect no-escape 1 '^0$' -- bash -c "'$bin' run '$lua/pcall_loop.lua' --db '$tmp/lim.db' --max-instructions 1e6 2>&1 | grep -c escaped"
expect memory 2 'memory.lua: memory limit of 16 MiB exceeded \(raise it with --max-memory\)' -- "$bin" run "$lua/memory.lua" --db "$tmp/lim.db" --max-memory 16
# pcall and xpcall do not swallow the memory limit (before: caught, and the script went on)
expect memory-pcall 2 'pcall_memory.lua:6: memory limit of 16 MiB exceeded \(raise it with --max-memory\)' -- "$bin" run "$lua/pcall_memory.lua" --db "$tmp/lim.db" --max-memory 16
printf 'while true do end\n' >"$tmp/loop_gear.lua"
# a loop in a gear file that a campaign loads: the error names the gear file's line, where
# the limit was hit (before: droptest:41, the library's line the re-armed hook met next)
printf 'local dt = require "droptest"\ndt.campaign "loop gear"\nlocal g = dt.gear "loop_gear.lua"\n' >"$tmp/loop_gear_campaign.lua"
expect gear-loop-where 2 'loop_gear.lua:1: instruction limit of 100000 exceeded \(raise it with --max-instructions\)' -- "$bin" run "$tmp/loop_gear_campaign.lua" --db "$tmp/lim.db" --max-instructions 100000
# a gear file read on its own (simulate) has fixed limits: the message names no option
expect gear-loop-fixed 2 'loop_gear.lua:1: instruction limit of 10000000 exceeded \(a file read on its own gets no more\)' -- "$bin" simulate --gear "$tmp/loop_gear.lua" --sink 3
expect seconds 2 'time limit of 0.5 s exceeded \(raise it with --max-seconds\)' -- "$bin" run "$lua/loop.lua" --db "$tmp/lim.db" --max-seconds 0.5 --max-instructions 1e12
expect hook-loop 2 'on_run: .*hook_loop.lua:5: instruction limit' -- "$bin" run "$lua/hook_loop.lua" --db "$tmp/hook.db" --max-instructions 1e6
expect hook-run-kept 0 '^1\|failed$' -- q "$tmp/hook.db" "SELECT (SELECT count(*) FROM run), status FROM campaign"

# a finaliser that loops, in a campaign and in a gear file: refused where it is set (before,
# droptest hung: Lua runs no hook inside a finaliser)
expect gc-loop 2 "gc_loop.lua:2: setmetatable: a metatable with __gc" -- timeout -k 5 30 "$bin" run "$lua/gc_loop.lua" --db "$tmp/gc.db"
{ echo 'setmetatable({}, {__gc = function() while true do end end})'; cat "$lua/gear.lua"; } >"$tmp/gc_gear.lua"
expect gc-loop-gear 2 "gc_gear.lua:1: setmetatable: a metatable with __gc" -- timeout -k 5 30 "$bin" simulate --gear "$tmp/gc_gear.lua" --sink 3

# the watchdog: a long C call is not stopped by the hook; at --max-seconds and 2 s of grace
# the process ends, exit 124 (timeout -k 5 30 only bounds a failure)
expect watchdog-backtrack 124 "a script call went on 2 s past its time limit of 1 s, .*the watchdog ends droptest \(exit 124\)" -- timeout -k 5 30 "$bin" run "$lua/backtrack.lua" --db "$tmp/wd.db" --max-seconds 1
expect watchdog-find-loop 2 "find_loop.lua:4: time limit of 1 s exceeded" -- timeout -k 5 30 "$bin" run "$lua/find_loop.lua" --db "$tmp/wd.db" --max-seconds 1
# a SIGALRM that is not the watchdog's timer (kill -ALRM) is not the time limit: the loop
# runs on to its instruction limit (before: ended 2 s later as "past its time limit", 124)
"$bin" run "$lua/loop.lua" --db "$tmp/wd.db" --max-seconds 60 --max-instructions 2e9 >"$tmp/alrm.out" 2>&1 &
alrm=$!
for _ in $(seq 1 3000); do  # until it catches SIGALRM (the watchdog's handler is installed)
  m=$(awk '/^SigCgt:/ {print $2}' "/proc/$alrm/status" 2>/dev/null) || break
  [ -n "$m" ] && (( (16#$m >> 13) & 1 )) && break
  sleep 0.01
done
kill -ALRM "$alrm"
sleep 3
expect watchdog-alien-alarm 0 '^running$' -- bash -c "kill -0 $alrm 2>/dev/null && echo running"
kill -INT "$alrm"
wait "$alrm"
# a message handler that loops on a limit error is not run (Lua would run it hookless)
expect xpcall-loop 2 'xpcall_loop.lua:4: instruction limit of 1000000 exceeded' -- timeout -k 5 30 "$bin" run "$lua/xpcall_loop.lua" --db "$tmp/wd.db" --max-instructions 1e6 --max-seconds 20
# a bench spec's table given a metatable after the test was declared: the plan's copy is read
expect bench-spec-index 0 'drop tests: 1 passed, 0 failed' -- timeout -k 5 60 "$bin" run "$lua/bench_spec_index.lua" --db "$tmp/bsi.db" --max-seconds 3
# a gear file that raises a table: the message begins with the file's name, as every other
printf 'error {}\n' >"$tmp/error_table.lua"
expect gear-error-table 2 "^droptest simulate: $tmp/error_table.lua: \\(error object is a table value\\)" -- "$bin" simulate --gear "$tmp/error_table.lua" --sink 3
# SIGTERM in a long C call: the grace, then 143; a second SIGTERM (sent apart, so that the
# kernel does not merge the two): at once
# wait_handler PID: until the process catches SIGTERM (its handler is installed)
wait_handler() {
  for _ in $(seq 1 3000); do
    local m
    m=$(awk '/^SigCgt:/ {print $2}' "/proc/$1/status" 2>/dev/null) || return 0
    [ -n "$m" ] && (( (16#$m >> 14) & 1 )) && return 0
    sleep 0.01
  done
}
# term_run once|twice: SIGTERM (twice) to a run in a long C call; a guard kills it after 30 s,
# so that a droptest that outlives its signals fails the test instead of hanging the suite
term_run() {
  "$bin" run "$lua/backtrack.lua" --db "$tmp/term.db" --max-seconds 600 & local pid=$!
  wait_handler $pid; kill -TERM $pid
  if [ "$1" = twice ]; then sleep 0.5; kill -TERM $pid; fi
  (sleep 30; kill -KILL $pid) >/dev/null 2>&1 & local guard=$!
  wait $pid; local rc=$?
  kill $guard 2>/dev/null
  return $rc
}
expect sigterm-grace 143 "interrupted, and a script call did not stop within 2 s" -- term_run once
expect sigterm-twice 143 "interrupted again: ending now" -- term_run twice
# --max-seconds bounds a calibration: its search stops, stored as stopped
expect calibrate-time 0 "calibration slow: stopped at the time limit of 0.3 s" -- "$bin" run "$lua/calibrate_slow.lua" --db "$tmp/cals.db" --max-seconds 0.3 --jobs 1
# its stored message says the time limit, not an interrupt
expect calibrate-time-stored 0 '^stopped\|stopped at the time limit after [0-9]+ evaluations' -- q "$tmp/cals.db" "SELECT status, message FROM calibration"

expect calibrate-time-stored 0 "^stopped$" -- q "$tmp/cals.db" "SELECT status FROM calibration"

# time histories are C memory, counted against --max-memory: refused before the run when they
# cannot fit, held while their results live (before, a loop reached 5 GB under 16 MiB)
expect history-huge 2 "history_memory.lua:8: duration = 60 s at rate = 1e\+06 Hz: a time history of 5950.9 MiB, more than the memory limit of 16 MiB leaves \(--max-memory\)" -- timeout -k 5 30 "$bin" run "$lua/history_memory.lua" --db "$tmp/hm.db" --max-memory 16 --param mode=huge
expect history-dropped 0 "^history memory: dropped ok$" -- timeout -k 5 30 "$bin" run "$lua/history_memory.lua" --db "$tmp/hm.db" --max-memory 16 --param mode=drop
expect history-kept 2 "history_memory.lua:14: duration = 1 s at rate = 100000 Hz: a time history of 9.9 MiB, more than" -- timeout -k 5 30 /usr/bin/time -f "%M" -o "$tmp/rss" "$bin" run "$lua/history_memory.lua" --db "$tmp/hm.db" --max-memory 16 --param mode=keep
expect history-rss 0 "^bounded$" -- bash -c "[ \$(tail -1 '$tmp/rss') -lt 200000 ] && echo bounded"

# a bench's records are C memory too: one that cannot fit is refused at arm, records kept are
# counted while they live (before, twelve kept records of 1.8 MiB passed a 16 MiB limit)
expect record-arm 2 "record_memory.lua:12: bench:arm: rate = 20000 Hz for duration = 100000 s: a record of 183105.5 MiB, more than the memory limit of 16 MiB leaves \\(--max-memory\\)" -- timeout -k 5 30 "$bin" run "$lua/record_memory.lua" --db "$tmp/rm.db" --max-memory 16 --param mode=arm
expect record-kept 2 "record_memory.lua:19: bench:arm: rate = 20000 Hz for duration = 1 s: a record of 1.8 MiB, more than the memory limit of 16 MiB leaves" -- timeout -k 5 30 "$bin" run "$lua/record_memory.lua" --db "$tmp/rm.db" --max-memory 16 --param mode=keep
expect record-closed 0 "^record memory: closed ok$" -- timeout -k 5 30 "$bin" run "$lua/record_memory.lua" --db "$tmp/rm.db" --max-memory 16 --param mode=close

# a gear or rig file whose tables carry an __index that raises, loops or eats memory: an error
# naming the file, the field and the reason (before: exit 134, no message)
ix() { { echo "local g = (function()"; cat "$lua/$1"; echo "end)()"; echo "$2"; echo "return g"; } >"$tmp/$3"; }
ix gear.lua 'setmetatable(g.strut.air, {__index = function(t, k) error("no field " .. k) end})' ix_error.lua
ix gear.lua 'setmetatable(g.strut.friction, {__index = function() while true do end end})' ix_loop.lua
ix gear.lua 'setmetatable(g.strut.oil.rebound, {__index = function() local t = {} for i = 1, 1e9 do t[i] = ("x"):rep(100000) .. i end end})' ix_memory.lua
expect gear-index-error 2 "ix_error.lua: strut.air.curve: reading the field failed: .*ix_error.lua:[0-9]+: no field curve" -- "$bin" simulate --gear "$tmp/ix_error.lua" --sink 3
expect gear-index-loop 2 "ix_loop.lua: strut.friction.velocity: reading the field failed: .*instruction limit" -- "$bin" simulate --gear "$tmp/ix_loop.lua" --sink 3
expect gear-index-memory 2 "ix_memory.lua: strut.oil.rebound.orifice_compression: reading the field failed: not enough memory" -- "$bin" simulate --gear "$tmp/ix_memory.lua" --sink 3
cp "$lua/gear.lua" "$tmp/gear.lua"
ix rig.lua 'setmetatable(g.platform, {__index = function(t, k) error("no field " .. k) end})' ix_rig.lua
printf 'local dt = require "droptest"\ndt.rig "ix_rig.lua"\n' >"$tmp/ix_rig_campaign.lua"
expect rig-index-error 2 "ix_rig.lua: platform.slip_curve: reading the field failed: .*no field" -- "$bin" run "$tmp/ix_rig_campaign.lua" --db "$tmp/ix.db"
# the host reads its plan raw and checks what it finds: a planned entry the script changed
# after planning neither crashes it (before: SEGV, exit 134) nor runs the script's code
expect plan-figures 0 "1 measured" -- "$bin" run "$lua/plan_figures.lua" --db "$tmp/pf.db"
expect plan-figures-dry 0 "criteria: 0" -- "$bin" run "$lua/plan_figures.lua" --dry-run
expect plan-index 0 "1 runs \(0 failed" -- "$bin" run "$lua/plan_index.lua" --db "$tmp/pi.db"
expect plan-index-dry 0 "runs: 1" -- "$bin" run "$lua/plan_index.lua" --dry-run

# a Lua error inside the solver's lift law: that run fails with the message, the other runs
expect lift-error 3 "lift law: .*lift_error.lua:5: the lift law broke" -- "$bin" run "$lua/lift_error.lua" --db "$tmp/lift.db"
expect lift-stored 0 "^failed\|lift law: .*the lift law broke" -- q "$tmp/lift.db" "SELECT status, message FROM run WHERE run_id = 1"
# energy balance with a lift that decays: the lift work is what the lift law did
expect lift-decay-energy 0 '^ok\|1$' -- q "$tmp/lift.db" "SELECT status, energy_residual < 1e-3 FROM run_overview WHERE run_id = 2"

# exit codes of verdicts and errors
expect criterion-fail 1 'criteria failed:' -- "$bin" run "$lua/criterion_fail.lua" --db "$tmp/crit.db"
expect verdicts 0 '^max_stroke <= 100 mm\|0$' -- q "$tmp/crit.db" "SELECT criterion, passed FROM verdict_overview ORDER BY passed LIMIT 1"
expect bad-lift 2 'bad_lift.lua:2: lift_ratio = 1.5: expected 0 to 1 \(Eq. 10: N <= 1\)' -- "$bin" run "$lua/bad_lift.lua" --db "$tmp/err.db"
expect syntax 2 'syntax.lua:5: ' -- "$bin" run "$lua/syntax.lua" --db "$tmp/err.db"
expect metric-error 2 'user metric broken: .*metric_error.lua:4: attempt to perform arithmetic on a nil value' -- "$bin" run "$lua/metric_error.lua" --db "$tmp/merr.db"
expect metric-no-half-run 0 '^0\|failed$' -- q "$tmp/merr.db" "SELECT (SELECT count(*) FROM run), status FROM campaign"
expect missing-script 2 "cannot open" -- "$bin" run "$tmp/none.lua"

# the plan names each gear whole (two variants' names were cut to the same 28 characters) and
# gives each run's drop mass (a condition's drop_mass below the gear's looked like the rest)
expect plan-variant-named 0 '^ +4 +theoretical +paper main gear \[strut.oil.main.orifice=0.0002, more\] +4\.000 +1\.000 +0\.8158 +9400\.0 ' -- "$bin" run "$lua/plot_variants.lua" --dry-run --param "name=paper main gear [strut.oil.main.orifice=0.0002, more]"
printf 'local dt = require "droptest"\ndt.run { gear = dt.gear(dt.param("gear", "")), condition = dt.condition { sink_speed = 5, drop_mass = "100 lb" } }\n' >"$tmp/plan_mass.lua"
expect plan-drop-mass 0 '^ +1 +theoretical +paper main gear +5\.000 +1\.000 +[0-9.]+ +45\.4 ' -- "$bin" run "$tmp/plan_mass.lua" --dry-run --param gear="$lua/gear.lua"

# a lazy sweep: the product made one run at a time, in the plan's order
expect lazy-plan 0 'runs: 8' -- "$bin" run "$lua/lazy.lua" --dry-run
expect lazy-order 0 '^ +2 +theoretical .* 5\.000 +0\.500 ' -- "$bin" run "$lua/lazy.lua" --dry-run
expect lazy-run 0 '8 runs \(0 failed' -- "$bin" run "$lua/lazy.lua" --db "$tmp/lazy.db"
expect lazy-stored 0 '^4\|2\|8$' -- q "$tmp/lazy.db" "SELECT count(DISTINCT condition_id), count(DISTINCT source), count(DISTINCT label) FROM run_overview"
expect lazy-bad-first 2 'lazy_bad_first.lua:3: sink_speed = 40 m/s: expected 0 to 20 m/s' -- "$bin" run "$lua/lazy_bad_first.lua" --dry-run
expect lazy-bad 2 'sink_speed = 25 m/s: expected 0 to 20 m/s' -- "$bin" run "$lua/lazy_bad.lua" --db "$tmp/lazybad.db"

# the progress line: on a terminal (script gives the run one), not when stderr is a pipe
expect progress-tty 0 '8 / 8 runs, 0 failed, ETA [0-9]+ s' -- script -qec "'$bin' run '$lua/lazy.lua' --db '$tmp/tty.db'" /dev/null
expect progress-pipe 1 '^0$' -- bash -c "'$bin' run '$lua/lazy.lua' --db '$tmp/tty2.db' 2>&1 | grep -c ETA"

# --dry-run writes nothing
expect dry-run 0 'runs: 4' -- "$bin" run "$lua/api.lua" --db "$tmp/dry.db" --dry-run --param speed=6
expect dry-nothing 0 '^none$' -- bash -c "ls '$tmp'/dry.db* 2>/dev/null || echo none"

# --resume after SIGKILL: the finished runs are kept, nothing finished is redone (3 000 runs:
# runs are committed a fifth of a second at a time, and the kill must come before the end)
"$bin" run "$lua/series.lua" --db "$tmp/series.db" --param n=3000 >/dev/null 2>&1 &
pid=$!
wait_runs "$tmp/series.db" 40
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
before=$(sqlite3 "$tmp/series.db" "SELECT count(*) FROM run")
expect killed-mid-series 0 '^running$' -- q "$tmp/series.db" "SELECT status FROM campaign"
"$bin" run "$lua/series.lua" --db "$tmp/series.db" --param n=3000 --resume >"$tmp/resume.out" 2>&1
expect resume-says 0 '^resuming campaign 1 \(series\)$' -- cat "$tmp/resume.out"
expect "resume-keeps-$before" 0 "3000 runs \(0 failed, $before kept from before\)" -- cat "$tmp/resume.out"
expect resume-complete 0 '^3000\|3000\|1\|completed$' -- q "$tmp/series.db" "SELECT count(*), count(DISTINCT plan_key), count(DISTINCT campaign_id), (SELECT status FROM campaign) FROM run"

# Ctrl-C: stops between runs, exit 130, the campaign stored as interrupted; --resume goes on
"$bin" run "$lua/series.lua" --db "$tmp/int.db" --param n=3000 >"$tmp/int.out" 2>&1 &
pid=$!
wait_runs "$tmp/int.db" 30
kill -INT "$pid"
wait "$pid"
expect sigint-code 0 '^130$' -- echo "$?"
expect sigint-said 0 'interrupted after [0-9]+ (of [0-9]+ )?runs; --resume continues it' -- cat "$tmp/int.out"
expect sigint-stored 0 '^interrupted\|interrupted after' -- q "$tmp/int.db" "SELECT status, message FROM campaign"
expect sigint-resume 0 '3000 runs \(0 failed, [0-9]+ kept from before\)' -- "$bin" run "$lua/series.lua" --db "$tmp/int.db" --param n=3000 --resume
# SIGTERM between runs: the same, and exit 143 (before: 130, as for Ctrl-C)
"$bin" run "$lua/series.lua" --db "$tmp/term2.db" --param n=3000 >"$tmp/term2.out" 2>&1 &
pid=$!
wait_runs "$tmp/term2.db" 30
kill -TERM "$pid"
wait "$pid"
expect sigterm-code 0 '^143$' -- echo "$?"
expect sigterm-stored 0 '^interrupted\|interrupted after' -- q "$tmp/term2.db" "SELECT status, message FROM campaign"
# a result kept past its hook keeps its figures, its history let go (before: ok false, no metrics)
expect kept-result 0 '^kept: ok true, max_stroke 0\.[0-9]+ m, history nil \(this result.s time history was let go after its hooks' -- "$bin" run "$lua/kept_result.lua" --db "$tmp/kr.db"
# a parameter given twice is said so (before: "the script asks for no parameter of that name")
expect param-twice 2 '^droptest run: --param n: given twice \(3 and 4\)$' -- "$bin" run "$lua/series.lua" --db "$tmp/x.db" --param n=3 --param n=4 --dry-run
# a --param value grants outside paths only when it names one, and never the root
mkdir -p "$tmp/grant/sub" "$tmp/cwd/sub"
cp "$lua/param_grant.lua" "$tmp/grant/"
cp "$lua/gear.lua" "$tmp/grant/sub/gear.lua"
printf 'return 1\n' >"$tmp/cwd/sub/gear.lua"   # a gear file the script must not reach
expect param-grant-root 2 "path '/etc/hostname': a script's paths stay inside the campaign's folder" -- "$bin" run "$tmp/grant/param_grant.lua" --db "$tmp/grant.db" --param sep=/ --param what=root
expect param-grant-relative 0 'loaded from the campaign.s folder: paper main gear' -- bash -c "cd '$tmp/cwd' && '$bin' run '$tmp/grant/param_grant.lua' --db '$tmp/grant.db' --param what=relative --param p=sub"
# --resume continues only a campaign run with the same --param values: one campaign must not
# mix runs at two settings (the row as a SIGKILL leaves it: 'running')
rp=$tmp/rp.db
"$bin" run "$lua/series.lua" --db "$rp" --param n=3 >/dev/null 2>&1
sqlite3 "$rp" "UPDATE campaign SET status = 'running'"
expect resume-other-param 2 "^droptest run: --resume: the campaign 'series' was run with --param n=3; resume with the same parameters, or run it anew$" -- "$bin" run "$lua/series.lua" --db "$rp" --param n=4 --resume
expect resume-no-param 2 "was run with --param n=3; resume with the same" -- "$bin" run "$lua/series.lua" --db "$rp" --resume
expect resume-other-untouched 0 '^1\|3\|running$' -- q "$rp" "SELECT count(*), (SELECT count(*) FROM run), status FROM campaign"
expect resume-same-param 0 'resuming campaign 1 \(series\)' -- "$bin" run "$lua/series.lua" --db "$rp" --param n=3 --resume
sqlite3 "$rp" "UPDATE campaign SET status = 'interrupted', parameters = '{}'"
expect resume-extra-param 2 "the campaign 'series' was run without --param n; resume" -- "$bin" run "$lua/series.lua" --db "$rp" --param n=3 --resume
# a failed run kept by --resume still counts: "1 failed" and exit 3, as without the stop
expect resume-failed-stop 2 'on_run: .*stopped once run 2 is stored' -- "$bin" run "$lua/resume_failed.lua" --db "$tmp/rf.db"
expect resume-failed-counted 3 '3 runs \(1 failed, 2 kept from before\)' -- "$bin" run "$lua/resume_failed.lua" --db "$tmp/rf.db" --resume

# the shipped campaigns
camp=$src/campaigns
expect paper-tables 0 '\| \\\|Theoretical simulation \(paper\) - Drop test\\\| / Drop test x 100% \| 0.22% \| 0.05% \| 2.65% \| 3.30% \| - \|' -- "$bin" run "$camp/paper_tables.lua" --db "$tmp/shipped.db" --param out="$tmp/out1"
expect rig-api 0 '^rig api: ok$' -- "$bin" run "$lua/rig_api.lua" --db "$tmp/rig.db"
expect rig-stored 0 '^2\|1\|2$' -- q "$tmp/rig.db" "SELECT count(rig_id), count(DISTINCT rig_id), sum(source_id = (SELECT source_id FROM source WHERE name = 'rig')) FROM run"
expect rig-check 0 'criteria: 13 passed, 0 failed' -- "$bin" run "$camp/rig_check.lua" --db "$tmp/shipped.db"
expect rig-spin-up 0 'spin-up none, drag' -- "$bin" run "$camp/rig_check.lua" --db "$tmp/rig_check.db"
expect paper-tables-rig 0 '^\| Drop simulation \| 494\.[0-9]+ \| 433\.[0-9]+ \|' -- "$bin" run "$camp/paper_tables.lua" --db "$tmp/shipped2.db" --param out="$tmp/out2"
# Eq. 16 for N = 1 on the paper's bench, p = (M_C + M_U) g / (n pi R^2), as the report prints it
eq16=$(awk 'BEGIN { printf "%.4f", 9400 * 9.80665 / (4 * atan2(0, -1) * 0.1 * 0.1) / 1e6 }')
expect paper-tables-eq16 0 "^Drop simulation on paper lift-simulation drop rig: lift set-point $eq16 MPa gauge \(Eq. 16" -- "$bin" report --db "$tmp/shipped2.db" --sink 5
# calibration: converged, stored whole, the calibrated gear a gear row that says where it comes
# from, and the report says which condition served for the calibration
expect calibrate 0 'calibration Table 3 drop test: converged in [0-9]+ evaluations' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/cal.db"
expect calibrate-criteria 0 'criteria: 3 passed, 0 failed' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/cal2.db"
expect calibrate-stored 0 '^converged\|12\|4\|1\|1$' -- q "$tmp/cal.db" "SELECT c.status, (SELECT count(*) FROM calibration_parameter), (SELECT count(*) FROM calibration_residual), (SELECT count(*) FROM calibration_iteration) = c.evaluations, (SELECT count(*) FROM calibration_sensitivity) > 0 FROM calibration c"
expect calibrate-gear 0 "^paper main gear, metering pin \[calibrated: Table 3 drop test\]\|calibration 'Table 3 drop test' \(campaign 1\) of .*strut.air.volume=" -- q "$tmp/cal.db" "SELECT g.name, g.origin FROM calibration c JOIN gear g ON g.gear_id = c.calibrated_gear_id"
expect calibrate-report 0 'calibrated at 5 m/s: predicted; this condition was not used for its calibration' -- "$bin" report --db "$tmp/cal.db" --sink 6
# the rig model calibrated by the rig's own paths: the truth's pads back, the calibrated rig a
# rig row of its own that runs the calibration's condition and the two predicted ones
expect calibrate-rig 0 'calibration rig pads: converged' -- "$bin" run "$lua/calibrate_rig.lua" --db "$tmp/calrig.db"
expect calibrate-rig-found 0 '^rig.actuator.pad.stiffness\|800000$' -- q "$tmp/calrig.db" "SELECT path, printf('%.0f', round(final / 1000) * 1000) FROM calibration_parameter WHERE position = (SELECT min(position) FROM calibration_parameter)"
expect calibrate-rig-runs 0 '^calibration\|1\|paper lift-simulation drop rig \[calibrated: rig pads\] prediction\|2\|paper lift-simulation drop rig \[calibrated: rig pads\]$' -- bash -c "sqlite3 '$tmp/calrig.db' \"SELECT r.tag, count(*), g.name FROM run r JOIN source s USING (source_id) JOIN rig g USING (rig_id) WHERE s.name = 'calibrated:rig pads' GROUP BY r.tag ORDER BY r.tag\" | paste -sd ' '"
expect calibrate-budget 0 'calibration Table 3 drop test: stopped at its budget of 3 evaluations' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/cal3.db" --param max_evaluations=3
expect calibrate-budget-stored 0 '^budget\|3$' -- q "$tmp/cal3.db" "SELECT status, evaluations FROM calibration"
cp "$lua/gear.lua" "$tmp/gear.lua"
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\ndt.run { gear = g, condition = dt.condition{sink_speed = 5} }\ndt.calibrate { name = "x", gear = g, targets = {{condition = dt.condition{sink_speed = 5}, figures = {max_stroke = 0.42}}}, parameters = {{"strut.air.volume", 0.001, 0.005}} }\n' > "$tmp/cal_bounds.lua"
expect calibrate-bounds 2 "cal_bounds.lua:4: parameter 'strut.air.volume': bounds \[0.001, 0.005\] exclude every valid gear" -- "$bin" run "$tmp/cal_bounds.lua" --db "$tmp/calb.db"
expect calibrate-bounds-no-run 0 '^0$' -- q "$tmp/calb.db" "SELECT count(*) FROM run"
# a prior refused at its line before any run (before: sd = 0 or NaN was silently no prior, a
# mean outside the bounds ran and was reported as the model family's misfit)
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\ndt.run { gear = g, condition = dt.condition{sink_speed = 5} }\ndt.calibrate { name = "x", gear = g, targets = {{condition = dt.condition{sink_speed = 5}, figures = {max_stroke = 0.42}}}, parameters = {{"strut.air.volume", 0.008, 0.01, sd = 0}} }\n' > "$tmp/cal_sd0.lua"
expect calibrate-prior-sd0 2 "cal_sd0.lua:4: droptest.calibrate: parameters\[1\]: prior sd 0: expected above 0" -- "$bin" run "$tmp/cal_sd0.lua" --db "$tmp/cals0.db"
sed 's/sd = 0}/sd = 0.001, mean = 0.5}/' "$tmp/cal_sd0.lua" > "$tmp/cal_mean.lua"
expect calibrate-prior-mean 2 "cal_mean.lua:4: parameter 'strut.air.volume': prior mean 0.5 outside the bounds \[0.008, 0.01\]" -- "$bin" run "$tmp/cal_mean.lua" --db "$tmp/calm.db"
expect calibrate-prior-no-run 0 '^0$' -- q "$tmp/calm.db" "SELECT count(*) FROM run"
# the search's names and budgets at the script's line too (before: after the campaign's runs)
sed 's/sd = 0}}/}}, global = "MSLS"/' "$tmp/cal_sd0.lua" > "$tmp/cal_global.lua"
expect calibrate-global-name 2 "cal_global.lua:4: droptest.calibrate: global: unknown global method 'MSLS' \(known: crs2, isres, mlsl\)" -- "$bin" run "$tmp/cal_global.lua" --db "$tmp/calg.db"
expect calibrate-global-no-run 0 '^0$' -- q "$tmp/calg.db" "SELECT count(*) FROM run"
sed 's/sd = 0}}/}}, global = "mlsl", max_evaluations = 1/' "$tmp/cal_sd0.lua" > "$tmp/cal_gbudget.lua"
expect calibrate-global-budget 2 "cal_gbudget.lua:4: droptest.calibrate: max_evaluations = 1: expected 2 or more with a global phase" -- "$bin" run "$tmp/cal_gbudget.lua" --db "$tmp/calgb.db"
expect calibrate-history 0 'calibration from histories: converged' -- "$bin" run "$lua/calibrate_history.lua" --db "$tmp/calh.db"
expect calibrate-history-value 0 '^0\.008(49|50|51)' -- q "$tmp/calh.db" "SELECT final FROM calibration_parameter"
expect calibrate-history-residual 0 '^history_residual\|0\.0\|' -- q "$tmp/calh.db" "SELECT metric, measured, computed FROM calibration_residual"
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\ndt.calibrate { name = "x", gear = g, measured = "measured", histories = {"speed"}, parameters = {{"strut.air.volume", 0.008, 0.01}} }\n' > "$tmp/cal_channel.lua"
expect calibrate-bad-channel 2 "cal_channel.lua:3: droptest.calibrate: histories: unknown channel 'speed'" -- "$bin" run "$tmp/cal_channel.lua" --db "$tmp/calc.db"
# a measured source the campaign lacks names those it has (before: only that it had none)
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\nlocal c = dt.condition{sink_speed = 5}\ndt.run { gear = g, condition = c }\ndt.measured { gear = g, condition = c, source = "drop", figures = {max_stroke = 0.42} }\ndt.calibrate { name = "x", gear = g, measured = "dorp", parameters = {{"strut.air.volume", 0.008, 0.01}} }\n' > "$tmp/cal_source.lua"
expect calibrate-unknown-source 2 "measured = 'dorp': the campaign has no successful run of that source; its runs' sources are 'drop', 'theoretical'" -- "$bin" run "$tmp/cal_source.lua" --db "$tmp/calsrc.db"
expect calibrate-resume 0 'calibration Table 3 drop test: kept from before' -- bash -c "'$bin' run '$camp/paper_calibrate.lua' --db '$tmp/calr.db' >/dev/null; sqlite3 '$tmp/calr.db' \"UPDATE campaign SET status = 'interrupted'\"; '$bin' run '$camp/paper_calibrate.lua' --db '$tmp/calr.db' --resume"
expect calibrate-resume-once 0 '^1\|4$' -- q "$tmp/calr.db" "SELECT (SELECT count(*) FROM calibration), (SELECT count(*) FROM run r JOIN source s USING (source_id) WHERE s.name LIKE 'calibrated:%')"
# killed between storing a calibration (a design) and storing its runs: --resume completes
# them with the gear it stored, not kept without them (the state made by deleting the runs)
"$bin" run "$camp/paper_calibrate.lua" --db "$tmp/calk.db" >/dev/null
q "$tmp/calk.db" "PRAGMA foreign_keys = ON; DELETE FROM run WHERE plan_key GLOB 'calibration#*|prediction|[12]'; UPDATE campaign SET status = 'interrupted'"
expect calibrate-resume-completes 0 'calibration Table 3 drop test: kept from before; searched again for its 2 missing runs' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/calk.db" --resume
expect calibrate-resume-completed 0 '^1\|4\|4\|1$' -- q "$tmp/calk.db" "SELECT (SELECT count(*) FROM calibration), count(*), count(DISTINCT plan_key), min(r.gear_id = (SELECT calibrated_gear_id FROM calibration)) FROM run r JOIN source s USING (source_id) WHERE s.name LIKE 'calibrated:%'"
"$bin" run "$camp/orifice_design.lua" --db "$tmp/odk.db" >/dev/null
q "$tmp/odk.db" "PRAGMA foreign_keys = ON; DELETE FROM run WHERE plan_key GLOB 'design#*|[23]'; UPDATE campaign SET status = 'interrupted'"
expect design-resume-completes 0 'orifice design pin 4-7 m/s: kept from before; searched again for its 2 missing runs' -- "$bin" run "$camp/orifice_design.lua" --db "$tmp/odk.db" --resume
expect design-resume-completed 0 '^1\|4\|4\|1$' -- q "$tmp/odk.db" "SELECT (SELECT count(*) FROM orifice_design), count(*), count(DISTINCT plan_key), min(r.gear_id = (SELECT designed_gear_id FROM orifice_design)) FROM run r JOIN source s USING (source_id) WHERE s.name LIKE 'designed:%'"
# a kept calibration that failed, and a kept derived run that failed, still count (exit 3)
q "$tmp/calk.db" "UPDATE run SET status = 'failed', message = 'made to fail' WHERE plan_key GLOB 'calibration#*|prediction|2'; UPDATE campaign SET status = 'interrupted'"
expect calibrate-resume-failed-run 3 '8 runs \(1 failed, 8 kept from before\)' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/calk.db" --resume
q "$tmp/calk.db" "PRAGMA foreign_keys = ON; DELETE FROM run WHERE plan_key GLOB 'calibration#*'; UPDATE calibration SET status = 'failed', calibrated_gear_id = NULL; UPDATE campaign SET status = 'interrupted'"
expect calibrate-resume-failed 3 'calibration Table 3 drop test: kept from before \(it failed\)' -- "$bin" run "$camp/paper_calibrate.lua" --db "$tmp/calk.db" --resume
# Ctrl-C inside a long calibration: it stops after the evaluation under way, is stored as
# stopped, the campaign as interrupted (130), and --resume searches it again
cp "$lua/gear.lua" "$tmp/gear.lua"
cat > "$tmp/long.lua" <<'LUA'
local dt = require "droptest"
local g = dt.gear "gear.lua"
local targets = {}
for i = 1, 32 do
  targets[i] = {condition = dt.condition{sink_speed = 3 + i * 0.1},
                figures = {max_stroke = 0.30, max_tire_force = 1e5}}  -- out of reach: no end
end
dt.calibrate { name = "long", gear = g, xtol = 1e-12, max_evaluations = tonumber(dt.param("budget", "100000")),
  targets = targets, parameters = {{"strut.air.volume", 0.008, 0.012}, {"strut.oil.main.cd", 0.5, 0.95},
                                   {"tire.scale", 0.5, 1.5}} }
LUA
"$bin" run "$tmp/long.lua" --db "$tmp/long.db" --jobs 1 >/dev/null 2>&1 &
sleep 2  # the search never ends by itself: 2 s in, it is under way whatever the build
kill -INT $!
wait $!
expect calibrate-sigint 0 '^130$' -- echo $?
expect calibrate-sigint-stored 0 '^stopped\|interrupted$' -- q "$tmp/long.db" "SELECT c.status, p.status FROM calibration c JOIN campaign p USING (campaign_id)"
expect calibrate-too-many 2 "calibration 'many': 65 targets: expected 1 to 64" -- "$bin" run "$lua/calibrate_many.lua" --db "$tmp/many.db"
expect calibrate-point-unit 0 'tire.curve\[2\] +195000 -> +[0-9.e+]+ \+- [0-9.e+]+ N +\[100000, 300000\] N prior 195000 \+- 20000 N' -- "$bin" run "$lua/calibrate_point_unit.lua" --db "$tmp/point_unit.db"
# Ctrl-C inside a run's Lua lift law: exit 130, the run not stored as failed, --resume makes it
cp "$lua/lift_law_slow.lua" "$tmp/lift_law_slow.lua"
"$bin" run "$tmp/lift_law_slow.lua" --db "$tmp/law.db" >/dev/null 2>&1 &
sleep 0.8
kill -INT $!
wait $!
expect lift-law-sigint 0 '^130$' -- echo $?
expect lift-law-sigint-none-failed 0 '^0$' -- q "$tmp/law.db" "SELECT count(*) FROM run WHERE status = 'failed'"
expect lift-law-resume 0 'campaign slow lift law: 2 runs \(0 failed' -- "$bin" run "$tmp/lift_law_slow.lua" --db "$tmp/law.db" --resume
# a drop mass below the gear's unsprung mass: that run stored failed, the others made (exit 3)
expect drop-mass-failed 3 'campaign drop mass: 3 runs \(1 failed' -- "$bin" run "$lua/drop_mass_fail.lua" --db "$tmp/dm.db"
expect drop-mass-failed-stored 0 '^ok\|failed\|ok$' -- q "$tmp/dm.db" "SELECT group_concat(status, '|') FROM (SELECT status FROM run ORDER BY run_id)"
# a user metric with no value (NaN) for a run: stored without it, its criterion failing as missing
expect user-metric-nan 1 'campaign user metric nan: 2 runs \(0 failed' -- "$bin" run "$lua/user_metric_nan.lua" --db "$tmp/nan.db"
expect user-metric-nan-stored 0 '^1$' -- q "$tmp/nan.db" "SELECT count(*) FROM metric WHERE name = 'odd'"
# a lift law is one run's: droptest.runs refuses it (it was ignored), and an unknown field
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\ndt.runs { gear = g, lift = function(t) return 1 end, sweep = { sink_speed = {3, 4} } }\n' > "$tmp/runs_lift.lua"
expect runs-lift 2 "runs_lift.lua:3: droptest.runs: unknown field 'lift' \(a lift law is one run's" -- "$bin" run "$tmp/runs_lift.lua" --db "$tmp/rl.db"
# a rate in hexadecimal is not a rate in Hz
expect history-hex 2 "--history" -- "$bin" run "$lua/user_metric_nan.lua" --db "$tmp/hex.db" --history 0x10
# a run planned by a hook would never be made: refused, at the hook's line
printf 'local dt = require "droptest"\nlocal g = dt.gear "gear.lua"\ndt.run { gear = g, condition = dt.condition { sink_speed = 3 }, duration = 0.3 }\nfunction on_run(r)\n  dt.run { gear = g, condition = dt.condition { sink_speed = 4 } }\nend\n' > "$tmp/hook_run.lua"
expect hook-run-closed 2 "on_run: .*hook_run.lua:5: droptest.run: the plan is closed" -- "$bin" run "$tmp/hook_run.lua" --db "$tmp/hookrun.db"
# a count that is not whole, or does not fit, is refused (a cast cut 2.5 to 2, wrapped 1e10)
expect calibrate-budget-whole 2 "calibrate: max_evaluations = 2.5: expected a whole number from 1 to 10000000" -- "$bin" run "$tmp/long.lua" --db "$tmp/whole.db" --param budget=2.5
expect calibrate-budget-huge 2 "calibrate: max_evaluations = 1e\+10: expected a whole number" -- "$bin" run "$tmp/long.lua" --db "$tmp/whole.db" --param budget=1e10
# a resume with another budget is refused (it would not be the campaign stored); with the same
# parameters the calibration is searched again (stopped here by --max-seconds, whatever the exit)
expect calibrate-sigint-other-budget 2 "was run without --param budget; resume with the same parameters" -- "$bin" run "$tmp/long.lua" --db "$tmp/long.db" --resume --param budget=3
expect calibrate-sigint-resume 0 'resuming campaign 1 \(long\).*calibration long: stopped at the time limit after [0-9]+ evaluations' -- bash -c "'$bin' run '$tmp/long.lua' --db '$tmp/long.db' --resume --jobs 1 --max-seconds 1 2>&1 | tr '\\n' ' '; true"
# orifice design: the design holds its limits at every condition, and is stored with them
expect design 0 'orifice design pin 4-7 m/s: converged in [0-9]+ evaluations: mean strut efficiency 0\.8[0-9]+ \(from 0\.8179\)' -- "$bin" run "$camp/orifice_design.lua" --db "$tmp/od.db"
expect design-criteria 0 'criteria: 12 passed, 0 failed' -- "$bin" run "$camp/orifice_design.lua" --db "$tmp/od2.db"
expect design-stored 0 '^1\|1\|1$' -- q "$tmp/od.db" "SELECT feasible, stroke_margin >= 0 AND load_factor_margin >= 0 AND rebound_margin >= 0, final_objective > start_objective FROM orifice_design"
# the same design and the same calibration whatever the number of processes
"$bin" run "$camp/orifice_design.lua" --db "$tmp/od1.db" --jobs 1 >/dev/null 2>&1
"$bin" run "$camp/orifice_design.lua" --db "$tmp/od3.db" --jobs 2 >/dev/null 2>&1
expect jobs-same-design 0 '^same$' -- bash -c "[ \"\$(sqlite3 '$tmp/od1.db' 'SELECT final_objective, evaluations FROM orifice_design')\" = \"\$(sqlite3 '$tmp/od3.db' 'SELECT final_objective, evaluations FROM orifice_design')\" ] && echo same"
"$bin" run "$camp/paper_calibrate.lua" --db "$tmp/cj1.db" --jobs 1 >/dev/null 2>&1
"$bin" run "$camp/paper_calibrate.lua" --db "$tmp/cj2.db" --jobs 2 >/dev/null 2>&1
expect jobs-same-calibration 0 '^same$' -- bash -c "[ \"\$(sqlite3 '$tmp/cj1.db' 'SELECT final_objective FROM calibration; SELECT derivative FROM calibration_sensitivity ORDER BY 1')\" = \"\$(sqlite3 '$tmp/cj2.db' 'SELECT final_objective FROM calibration; SELECT derivative FROM calibration_sensitivity ORDER BY 1')\" ] && echo same"
expect jobs-bad 2 "^droptest run: --jobs '0': expected a whole number of processes from 1 to 64$" -- "$bin" run "$camp/orifice_design.lua" --db "$tmp/x.db" --jobs 0
# a value that is no number is said once (before: that, and the range's line after it)
expect jobs-not-a-number 0 "^1 droptest run: --jobs 'abc': expected a number \\(processes\\)$" -- bash -c "'$bin' run '$camp/orifice_design.lua' --db '$tmp/x.db' --jobs abc 2>&1 | { mapfile -t l; echo \"\${#l[@]} \${l[0]}\"; }"
expect dry-run-calibration 0 'calibration Table 3 drop test \(theoretical model, 12 parameters\)' -- "$bin" run "$camp/paper_calibrate.lua" --dry-run
expect dry-run-calibration-start 2 "paper_calibrate.lua:[0-9]+: --param start=foo: expected searched \(the default\) or nominal" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param start=foo
expect dry-run-calibration-budget 2 "paper_calibrate.lua:[0-9]+: --param max_evaluations=abc: expected a number" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param max_evaluations=abc
expect dry-run-calibration-global 2 "paper_calibrate.lua:[0-9]+: --param global_evaluations=abc: expected a number" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param global_evaluations=abc
# a budget that is no whole number, or too small for the global phase, refused at the line on a
# dry run (before: after the campaign's runs, or blamed on the global phase's share)
expect dry-run-calibration-budget-whole 2 "paper_calibrate.lua:[0-9]+: droptest.calibrate: max_evaluations = 1.5: expected a whole number from 1 to 10000000" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param max_evaluations=1.5
expect dry-run-calibration-budget-inf 2 "paper_calibrate.lua:[0-9]+: droptest.calibrate: max_evaluations = inf: expected a whole number" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param max_evaluations=1e400
expect dry-run-calibration-budget-one 2 "paper_calibrate.lua:[0-9]+: droptest.calibrate: max_evaluations = 1: expected 2 or more with a global phase" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param max_evaluations=1
expect dry-run-calibration-global-whole 2 "paper_calibrate.lua:[0-9]+: droptest.calibrate: global_evaluations = 2.5: expected a whole number" -- "$bin" run "$camp/paper_calibrate.lua" --dry-run --param global_evaluations=2.5
expect far25 0 'criteria: 5 passed, 0 failed' -- "$bin" run "$camp/far25.lua" --db "$tmp/shipped.db"
expect far25-strict 1 '^  load_factor <= 1.5: 1 failed; worst: 1.71157 \(margin -0.211566\), run [0-9]+: theoretical, gear paper main gear, tag limit; sink 3.048 m/s, lift ratio 1.000, mass 9400.0 kg' -- "$bin" run "$camp/far25.lua" --db "$tmp/shipped.db" --param limit_load_factor=1.5
expect orifice-sweep 0 'best orifice: d = 10.0 mm' -- "$bin" run "$camp/orifice_sweep.lua" --db "$tmp/shipped.db"

# drop tests on a bench (docs/bench.md): the Lua API of a bench, the procedure of Fig. 6 on the
# virtual rig with each injected fault, the bench left safe after each, a script error and an
# interrupt in the middle of a procedure, and the shipped bench campaign
expect bench-api 0 '^bench api: ok$' -- "$bin" run "$lua/bench_api.lua" --db "$tmp/ba.db" --param out="$tmp/ba"
expect bench-api-dry 0 '^bench api: dry run: no bench is opened$' -- "$bin" run "$lua/bench_api.lua" --dry-run
expect bench-faults 1 'drop tests: 4 passed, 8 failed' -- "$bin" run "$lua/bench_faults.lua" --db "$tmp/bf.db"
bt() { q "$tmp/bf.db" "SELECT status || '|' || drops || '|' || coalesce(message, '') FROM bench_test_overview WHERE label = '$1'"; }
expect bench-sound 0 '^passed\|1\|$' -- bt sound
expect bench-user-metric 0 '^1$' -- q "$tmp/bf.db" "SELECT u.value = m.value FROM metric u JOIN metric m USING (run_id) JOIN run r USING (run_id) JOIN source s USING (source_id) WHERE s.name = 'sound' AND r.label = 'drop 1' AND u.name = 'platform_peak' AND m.name = 'max_tire_force'"
expect bench-interference 0 '^passed\|2\|$' -- bt interference
expect bench-interference-repeat 0 '^check_force\|repeat\|check_sensors\|ok$' -- q "$tmp/bf.db" "SELECT group_concat(name || '|' || status, '|') FROM (SELECT s.name, s.status FROM bench_step s JOIN bench_test t USING (test_id) WHERE t.label = 'interference' AND s.status = 'repeat' OR (t.label = 'interference' AND s.name = 'check_sensors') ORDER BY s.position)"
expect bench-dead-sensor 0 '^failed\|0\|confirm: sensor tire_force fails its self-test' -- bt dead-sensor
expect bench-leak 0 '^failed\|0\|confirm: the lift pressure fell [0-9.]+ kPa in 10 s .* a leak$' -- bt leak
expect bench-stuck-lock 0 '^failed\|0\|low_drop: the electromagnetic lock did not open within the timeout, 60 s$' -- bt stuck-lock
expect bench-platform 0 '^failed\|3\|check_force: measured force 4\.[0-9]+ % off its reference, after 3 drops$' -- bt platform
expect bench-transducer 0 '^passed\|2\|$' -- bt transducer
expect bench-transducer-adjusted 0 '^1$' -- q "$tmp/bf.db" "SELECT value / limit_value > 1.08 FROM bench_step s JOIN bench_test t USING (test_id) WHERE t.label = 'transducer' AND s.name = 'adjust_pressure'"
expect bench-filling 0 '^failed\|0\|check_filling: strut air 1\.19[0-9]+ MPa, the gear file.s 1\.1413 MPa' -- bt filling
expect bench-early-caps 0 '^failed\|[0-9]\|check_energy: .*the lift is right, the sink speed at contact is not' -- bt early-caps
expect bench-too-high 0 '^failed\|0\|raise: release height 1\.2746 m: the bench raises the body above 0 and up to 1\.000 m$' -- bt too-high
expect bench-slow-lift 0 '^failed\|0\|raise: the lift did not reach 1\.275 m within the timeout, 60 s$' -- bt slow-lift
expect bench-too-high-logged 0 '^raise\|1\.27[0-9]+\|refused$' -- q "$tmp/bf.db" "SELECT operation, round(value, 4), l.status FROM bench_log l JOIN bench_test t USING (test_id) WHERE t.label = 'too-high' AND l.status = 'refused'"
# Section 2.3's criteria as stored verdicts: an unbalanced lift changes the attitude, early caps
# the sink speed; a sound bench passes all three
expect bench-verdicts 0 '^attitude_change <= 0.00872665 \[imbalance\]\|imbalance\|0$' -- q "$tmp/bf.db" "SELECT criterion, source, passed FROM verdict_overview WHERE source = 'imbalance' AND passed = 0"
expect bench-verdicts-caps 0 '^sink_speed_deviation <= 0.02 \[early-caps\]$' -- q "$tmp/bf.db" "SELECT DISTINCT criterion FROM verdict_overview WHERE source = 'early-caps' AND passed = 0"
expect bench-verdicts-sound 0 '^8\|8$' -- q "$tmp/bf.db" "SELECT count(*), sum(passed) FROM verdict_overview WHERE source = 'sound'"
expect bench-all-safe 0 '^12$' -- q "$tmp/bf.db" "SELECT count(*) FROM bench_test t WHERE (SELECT name || '|' || status FROM bench_step s WHERE s.test_id = t.test_id ORDER BY position DESC LIMIT 1) = 'safe_state|ok' AND (SELECT operation FROM bench_log l WHERE l.test_id = t.test_id ORDER BY seq DESC LIMIT 1) = 'safe'"
cp "$lua/gear.lua" "$lua/rig.lua" "$tmp/"
cat > "$tmp/bench_stop.lua" <<'LUA'
local dt = require "droptest"
local what = dt.param("what", "loop")
dt.drop_test { bench = { driver = "sim", rig = dt.rig "rig.lua" }, gear = dt.gear "gear.lua",
  condition = dt.condition { sink_speed = 5 },
  procedure = dt.procedure:with { record_conditions = function(T)
    assert(T.bench:raise(1.0))
    print("raised and pressurised")
    if what == "error" then error("a step that breaks") end
    if what == "close" then T.bench:close() end
    while true do end
  end } }
LUA
"$bin" run "$tmp/bench_stop.lua" --db "$tmp/bs.db" --max-instructions 1e12 --max-seconds 100 >"$tmp/bs.out" 2>&1 &
for _ in $(seq 1 500); do grep -q raised "$tmp/bs.out" 2>/dev/null && break; sleep 0.01; done
kill -INT $!
wait $!
expect bench-sigint 0 '^130$' -- echo $?
expect bench-sigint-safe 0 '^interrupted\|safe_state\|ok\|safe\|interrupted$' -- q "$tmp/bs.db" "SELECT t.status, s.name, s.status, (SELECT operation FROM bench_log WHERE test_id = t.test_id ORDER BY seq DESC LIMIT 1), (SELECT status FROM campaign) FROM bench_test t JOIN bench_step s USING (test_id) ORDER BY s.position DESC LIMIT 1"
# killed (SIGKILL) in the middle of a procedure: every step it committed is there, the test
# left running; --resume keeps the tests that ended and does the rest again
"$bin" run "$tmp/bench_stop.lua" --db "$tmp/bk.db" --max-instructions 1e12 --max-seconds 100 >"$tmp/bk.out" 2>&1 &
for _ in $(seq 1 500); do grep -q raised "$tmp/bk.out" 2>/dev/null && break; sleep 0.01; done
kill -KILL $!
wait $! 2>/dev/null
expect bench-sigkill-kept 0 '^running\|6\|check_filling,weigh,pressurise,zero_point,low_drop,confirm$' -- q "$tmp/bk.db" "SELECT t.status, count(*), group_concat(s.name) FROM bench_test t JOIN bench_step s USING (test_id) GROUP BY t.test_id"
cp "$tmp/bf.db" "$tmp/br.db"
sqlite3 "$tmp/br.db" "UPDATE campaign SET status = 'interrupted'; UPDATE bench_test SET status = 'interrupted', message = 'killed' WHERE label = 'slow-lift'"
expect bench-resume 1 'drop tests: 4 passed, 8 failed \(11 kept from before\)' -- "$bin" run "$lua/bench_faults.lua" --db "$tmp/br.db" --resume
expect bench-error 2 'drop test procedure: .*bench_stop.lua:8: a step that breaks' -- "$bin" run "$tmp/bench_stop.lua" --db "$tmp/be.db" --param what=error
expect bench-close-held 2 'this bench belongs to the drop test under way' -- "$bin" run "$tmp/bench_stop.lua" --db "$tmp/bc.db" --param what=close
expect bench-close-held-safe 0 '^error\|safe_state\|ok$' -- q "$tmp/bc.db" "SELECT t.status, s.name, s.status FROM bench_test t JOIN bench_step s USING (test_id) ORDER BY s.position DESC LIMIT 1"
expect bench-error-safe 0 '^error\|1\|safe_state\|ok$' -- q "$tmp/be.db" "SELECT t.status, instr(t.message, 'a step that breaks') > 0, s.name, s.status FROM bench_test t JOIN bench_step s USING (test_id) ORDER BY s.position DESC LIMIT 1"
expect paper-bench 0 'drop tests: 5 passed, 0 failed' -- "$bin" run "$camp/paper_bench.lua" --db "$tmp/pb.db" --param out="$tmp/pb"
expect paper-bench-html 0 'Test 2: virtual rig \(sim\), 5 m/s, lift ratio 1: passed, 1 drop' -- cat "$tmp/pb/paper_bench.html"
expect paper-bench-table 0 '^\| Drop test \(virtual rig\) \| 494\.[0-9]+ \| 433\.[0-9]+ \|' -- "$bin" report --db "$tmp/pb.db" --sink 5
# sim -> file -> replay: the replayed drop's metrics are the live drop's, every one
expect paper-bench-replay 0 '^0\|[0-9]{2}$' -- q "$tmp/pb.db" "SELECT sum(b.value IS NOT a.value), count(*) FROM metric a JOIN run ra ON ra.run_id = a.run_id JOIN source sa ON sa.source_id = ra.source_id JOIN bench_test t ON t.run_id = ra.run_id JOIN metric b ON b.name = a.name JOIN run rb ON rb.run_id = b.run_id JOIN source sb ON sb.source_id = rb.source_id JOIN bench_test u ON u.run_id = rb.run_id WHERE sa.name = 'bench' AND sb.name = 'replay' AND ra.condition_id = rb.condition_id"

# time on a real rig (docs/bench.md): --max-seconds counts the script's own work, not the
# bench's waits (the virtual rig waiting in real time, wait_scale): a raise of 1.5 s and a
# lowering of 2 s under --max-seconds 1 complete, their progress on the terminal; a loop in
# Lua after the wait is still ended at the limit, a bench call that goes on past its own
# timeout by the watchdog, and Ctrl-C ends a wait under way, the bench made safe
(cd "$lua" && script -qec "'$bin' run bench_wait.lua --db '$tmp/bw.db' --max-seconds 1" /dev/null) >"$tmp/bw.out" 2>&1
expect bench-wait 0 '^0$' -- echo $?
expect bench-wait-passed 0 'drop tests: 1 passed, 0 failed' -- cat "$tmp/bw.out"
expect bench-wait-progress 0 'drop test 1 / 1: raise, waiting for height 0\.500 m, now 0\.[0-9]{3} m, [0-9]+ s, timeout 60 s; last reading pressure -?[0-9]+\.[0-9] kPa' -- cat "$tmp/bw.out"
expect bench-wait-erased 0 $'\r\033\\[Kraised to 0\\.[0-9]{3} m' -- cat "$tmp/bw.out"
(cd "$lua" && "$bin" run bench_wait.lua --db "$tmp/bw2.db" --max-seconds 1 --max-instructions 1e12 --param what=loop) >"$tmp/bw2.out" 2>&1
expect bench-wait-loop 0 '^2$' -- echo $?
expect bench-wait-loop-limit 0 'bench_wait.lua:[0-9]+: time limit of 1 s exceeded \(raise it with --max-seconds\)' -- cat "$tmp/bw2.out"
expect bench-wait-pipe 1 '^0$' -- grep -c 'waiting for' "$tmp/bw2.out"
expect bench-wait-overrun 124 'droptest: a bench call \(weigh\) went on 2 s past its own timeout of 0\.5 s, waiting on a driver that does not stop there; the watchdog ends droptest \(exit 124\)' -- bash -c "cd '$lua' && '$bin' run bench_wait.lua --db '$tmp/bw3.db' --max-seconds 60 --param what=overrun"
(cd "$lua" && exec "$bin" run bench_wait.lua --db "$tmp/bw4.db" --param scale=1) >"$tmp/bw4.out" 2>&1 &
for _ in $(seq 1 500); do grep -q raising "$tmp/bw4.out" 2>/dev/null && break; sleep 0.01; done
kill -INT $!
wait $!
expect bench-wait-sigint 0 '^130$' -- echo $?
expect bench-wait-sigint-safe 0 '^interrupted\|stopped\|safe_state\|ok$' -- q "$tmp/bw4.db" "SELECT t.status, (SELECT group_concat(DISTINCT status) FROM bench_log WHERE test_id = t.test_id AND status <> 'ok'), s.name, s.status FROM bench_test t JOIN bench_step s USING (test_id) ORDER BY s.position DESC LIMIT 1"

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
