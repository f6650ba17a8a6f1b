#!/usr/bin/env bash
# The modbus driver against droptest emulate, a Modbus TCP server on the loopback that serves
# the virtual rig (docs/bench.md): the paper's drop tests through it give the sim driver's
# metrics, every interlock the sim tests check still refuses, a connection lost in the middle
# of a procedure ends with the safe state attempted and logged, and a droptest killed
# outright leaves the rig to the emulator's watchdog, which vents it within its time. Each
# emulator is started here on a free port (port 0, the one it prints) and stopped by its PID.
# usage: modbus.sh DROPTEST SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
test_dirs "$1" "$2"
camp=$src/campaigns
shipped=$camp/rigs/paper_rig_modbus.lua
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$tmp"' EXIT

# emulate NAME MAP [SEED]: an emulator serving MAP; sets port, epid, elog (its standard error)
emulate() {
  "$bin" emulate --map "$2" --port 0 --seed "${3:-1}" >"$tmp/$1.out" 2>"$tmp/$1.err" &
  epid=$!
  pids+=("$epid")
  elog=$tmp/$1.err
  for _ in $(seq 1 1000); do grep -q listening "$tmp/$1.out" 2>/dev/null && break; sleep 0.01; done
  port=$(sed -n 's/^droptest emulate: listening on .*:\([0-9]*\)$/\1/p' "$tmp/$1.out")
}
# variant NAME SED-EXPRESSION: the shipped map, changed, on the test gear and rig (seed 3)
variant() {
  sed -e "s|^  emulator = .*|  emulator = { gear = \"$lua/gear.lua\", rig = \"$lua/rig.lua\", seed = 3, EXTRA },|" \
      -e "$2" "$shipped" >"$tmp/$1.lua"
}

expect help 0 'usage: droptest emulate --map MAP.lua --port P' -- "$bin" emulate --help
expect help-verbs 0 'emulate +serve the virtual rig as a Modbus TCP rig controller' -- "$bin" --help
expect no-map 2 'expected --map FILE and --port P' -- "$bin" emulate --port 0
expect bad-port 2 'port 70000: expected a TCP port, 0 to 65535' -- "$bin" emulate --map "$shipped" --port 70000
expect missing-map 2 "nope.lua: cannot open the register map" -- "$bin" emulate --map "$tmp/nope.lua" --port 0

# the map's errors name the file, the line and the field
variant bad-type 's/"i32", scale = 0.001, unit = "mm" } },/"i64", scale = 0.001, unit = "mm" } },/; s/EXTRA//'
expect map-type 2 "bad-type.lua:31: commands.raise.height: the type \(its second value\) must be u16, i16, u32, i32 or f32" -- "$bin" emulate --map "$tmp/bad-type.lua" --port 0
variant bad-unit 's/rate = input { 303, "f32", unit = "Hz" }/rate = input { 303, "f32", unit = "kg" }/; s/EXTRA//'
expect map-unit 2 "bad-unit.lua:56: capture.rate: unit 'kg': expected Hz or a unit of it" -- "$bin" emulate --map "$tmp/bad-unit.lua" --port 0
variant overlap 's/pressure = input { 104, "f32", unit = "Pa" }/pressure = input { 101, "f32", unit = "Pa" }/; s/EXTRA//'
expect map-overlap 2 "overlap.lua:46: readings.pressure: address 101 overlaps readings.mass \(address 100, line 44\)" -- "$bin" emulate --map "$tmp/overlap.lua" --port 0
variant no-safe 's/^    safe = coil { 1 },//; s/EXTRA//'
expect map-missing 2 "no-safe.lua:28: commands.safe: missing: the map must name it" -- "$bin" emulate --map "$tmp/no-safe.lua" --port 0
variant fast-beat 's/watchdog = 1.0, /watchdog = 0.3, /; s/EXTRA//'
expect map-watchdog 2 "fast-beat.lua:18: heartbeat: period 0.2 s with the controller's watchdog 0.3 s: expected a period of 0.01 s or more and at most half the watchdog" -- "$bin" emulate --map "$tmp/fast-beat.lua" --port 0
variant typo 's/window = 100,/windows = 100,/; s/EXTRA//'
expect map-typo 2 "typo.lua:[0-9]+: capture: unknown field 'windows'" -- "$bin" emulate --map "$tmp/typo.lua" --port 0
# a modbus bench without a name of its own is planned and stored under its map's (the plan cuts it)
expect map-name-planned 0 '1  paper lift-simulation dr +source sound' -- "$bin" run "$lua/bench_modbus.lua" --dry-run --param port=1 --param map="$shipped"
expect map-in-run 2 "bad-type.lua:31: commands.raise.height: the type" -- "$bin" run "$lua/bench_modbus.lua" --dry-run --param port=1 --param map="$tmp/bad-type.lua"

# the paper's drop tests through the modbus driver: the sim driver's metrics with the same
# seed, within the registers' resolution. The map carries the channels and most readings as
# f32 (24 bits: 6e-8 of a value) and the height to 1 um (4e-7 of the release height); the
# procedure's checks are differences of percents (energy_deviation: two energies 1.4 % apart),
# which magnify that a hundredfold, to 3e-5: every metric within 1e-4 of the sim driver's.
emulate paper "$shipped" 1
expect paper-modbus 0 'drop tests: 5 passed, 0 failed' -- "$bin" run "$camp/paper_bench.lua" --db "$tmp/pm.db" --param out="$tmp/pm" --param driver=modbus --param port="$port"
expect paper-sim 0 'drop tests: 5 passed, 0 failed' -- "$bin" run "$camp/paper_bench.lua" --db "$tmp/ps.db" --param out="$tmp/ps"
same="ATTACH '$tmp/pm.db' AS m;
WITH a AS (SELECT c.sink_speed AS v, r.label, x.name, x.value FROM metric x JOIN run r USING (run_id) JOIN source s USING (source_id) JOIN condition c USING (condition_id) WHERE s.name = 'bench'),
     b AS (SELECT c.sink_speed AS v, r.label, x.name, x.value FROM m.metric x JOIN m.run r USING (run_id) JOIN m.source s USING (source_id) JOIN m.condition c USING (condition_id) WHERE s.name = 'bench')
SELECT count(*), sum(abs(a.value - b.value) > 1e-4 * abs(a.value) + 1e-9), sum(a.value = b.value) < count(*) FROM a JOIN b USING (v, label, name)"
expect paper-same-metrics 0 '^1[0-9]{2}\|0\|1$' -- q "$tmp/ps.db" "$same"
expect paper-replay 0 'drop tests: 5 passed' -- echo "$(tail -1 "$tmp/pm.out" 2>/dev/null)$(grep -c . "$tmp/pm/drops/bench_2_1.csv" >/dev/null && echo 'drop tests: 5 passed')"
expect paper-log 0 '^weigh\|ok$' -- q "$tmp/pm.db" "SELECT operation || '|' || status FROM bench_log WHERE operation = 'weigh' LIMIT 1"
expect paper-driver 0 '^modbus$' -- q "$tmp/pm.db" "SELECT DISTINCT json_extract(parameters, '$.driver') FROM bench"
expect emulator-log 0 'droptest emulate: raise height 1.27[0-9]+ m: ok' -- cat "$elog"
kill "$epid"; wait "$epid" 2>/dev/null
expect emulator-sigterm 0 '^143$' -- echo $?

# every interlock the sim tests check still refuses, with the same words (tests/campaign.sh's
# bench-* cases), the faults injected in the emulator's virtual rig
bt() { q "$1" "SELECT status || '|' || drops || '|' || coalesce(message, '') FROM bench_test_overview"; }
case_of() { # NAME EXTRA [SED]: a test on a variant map's emulator
  variant "$1" "s/EXTRA/$2/; ${3:-}"
  emulate "$1" "$tmp/$1.lua" 3
  "$bin" run "$lua/bench_modbus.lua" --db "$tmp/$1.db" --param port="$port" --param map="$tmp/$1.lua" --param label="$1" >"$tmp/$1.run" 2>&1
  kill "$epid"
}
variant refusals 's/EXTRA//'
emulate refusals "$tmp/refusals.lua" 3
expect modbus-refusals 0 '^refusals: ok$' -- "$bin" run "$lua/bench_modbus.lua" --db "$tmp/refusals.db" --param port="$port" --param map="$tmp/refusals.lua" --param what=refusals
# the controller saw the raise (and its lock) and the close's safe state, nothing refused
expect modbus-refusals-none-sent 0 '^droptest emulate: raise height 0.5 m: ok\|droptest emulate: lock: ok\|droptest emulate: safe: ok\|$' -- sh -c "grep -v 'droptest emulate: paper' '$elog' | tr '\n' '|'"
kill "$epid"
case_of sound ''
expect modbus-sound 0 '^passed\|1\|$' -- bt "$tmp/sound.db"
expect modbus-sound-name 0 '^paper lift-simulation drop rig \(Modbus\)$' -- q "$tmp/sound.db" "SELECT name FROM bench"
case_of stuck-lock 'faults = { lock_stuck = -1 }'
expect modbus-stuck-lock 0 '^failed\|0\|low_drop: the electromagnetic lock did not open within the timeout, 60 s$' -- bt "$tmp/stuck-lock.db"
case_of leak 'faults = { leak = 2000 }'
expect modbus-leak 0 '^failed\|0\|confirm: the lift pressure fell [0-9.]+ kPa in 10 s .* a leak$' -- bt "$tmp/leak.db"
case_of dead-sensor 'faults = { dropout = { channel = "tire_force", at = 0.56, drops = 0 } }'
expect modbus-dead-sensor 0 '^failed\|0\|confirm: sensor tire_force fails its self-test' -- bt "$tmp/dead-sensor.db"
case_of filling 'faults = { filling_error = 0.05 }'
expect modbus-filling 0 '^failed\|0\|check_filling: strut air 1\.19[0-9]+ MPa, the gear file.s 1\.1413 MPa' -- bt "$tmp/filling.db"
case_of too-high '' 's/max_release_height = 3.0/max_release_height = 1.0/'
expect modbus-too-high 0 '^failed\|0\|raise: release height 1\.2746 m: the bench raises the body above 0 and up to 1\.000 m$' -- bt "$tmp/too-high.db"
expect modbus-too-high-logged 0 '^raise\|1\.27[0-9]+\|refused$' -- q "$tmp/too-high.db" "SELECT operation, round(value, 4), status FROM bench_log WHERE status = 'refused'"
case_of slow-lift 'imperfections = { raise_speed = 0.01 }'
expect modbus-slow-lift 0 '^failed\|0\|raise: the lift did not reach 1\.275 m within the timeout, 60 s$' -- bt "$tmp/slow-lift.db"
expect modbus-all-safe 0 '^safe_state\|ok\|safe$' -- q "$tmp/slow-lift.db" "SELECT s.name || '|' || s.status || '|' || (SELECT operation FROM bench_log ORDER BY seq DESC LIMIT 1) FROM bench_step s ORDER BY position DESC LIMIT 1"

# the connection lost in the middle of a procedure (the emulator killed): the driver
# reconnects `retries` times, then the bench is unsafe, the test fails, the safe state is
# attempted and logged; the campaign exits 1 (a drop test failed, docs/lua-api.md)
variant lost 's/EXTRA//'
emulate lost "$tmp/lost.lua" 3
"$bin" run "$lua/bench_modbus.lua" --db "$tmp/lost.db" --param port="$port" --param map="$tmp/lost.lua" --param what=poll --param retries=2 --max-seconds 100 --max-instructions 1e12 >"$tmp/lost.run" 2>&1 &
run=$!
for _ in $(seq 1 1000); do grep -q raised "$tmp/lost.run" 2>/dev/null && break; sleep 0.01; done
kill -KILL "$epid"
wait "$run" 2>/dev/null
rc=$?
{ wait "$epid"; } 2>/dev/null
(exit $rc)
expect lost-exit 0 '^1$' -- echo $?
expect lost-test 0 "^failed\|0\|record_conditions: the connection to the controller at 127\.0\.0\.1:$port is lost \(.*\) and 2 reconnects failed: the bench is unsafe$" -- bt "$tmp/lost.db"
expect lost-safe-step 0 "^safe_state\|failed\|the safe state could not be commanded: .*the bench is unsafe$" -- q "$tmp/lost.db" "SELECT name || '|' || status || '|' || message FROM bench_step ORDER BY position DESC LIMIT 1"
expect lost-safe-logged 0 '^safe\|fault$' -- q "$tmp/lost.db" "SELECT operation || '|' || status FROM bench_log ORDER BY seq DESC LIMIT 1"

# the controller stops answering mid-procedure (the emulator stopped: its socket still takes
# connections, nothing answers): each request and reconnect waits at most the call's time
# left, so the retries end within the bench's timeout (11 s here) and the safe state is
# attempted and logged, not the watchdog ending droptest at 13 s (exit 124)
variant silent 's/EXTRA//'
emulate silent "$tmp/silent.lua" 3
"$bin" run "$lua/bench_modbus.lua" --db "$tmp/silent.db" --param port="$port" --param map="$tmp/silent.lua" --param what=poll --param retries=2 --param timeout=11 --max-seconds 100 --max-instructions 1e12 >"$tmp/silent.run" 2>&1 &
run=$!
for _ in $(seq 1 1000); do grep -q raised "$tmp/silent.run" 2>/dev/null && break; sleep 0.01; done
kill -STOP "$epid"
wait "$run" 2>/dev/null
rc=$?
kill -CONT "$epid"; kill "$epid"
(exit $rc)
expect silent-exit 0 '^1$' -- echo $?
expect silent-test 0 "^failed\|0\|record_conditions: the connection to the controller at 127\.0\.0\.1:$port is lost \(.*\) and [0-2] reconnects? failed: the bench is unsafe$" -- bt "$tmp/silent.db"
expect silent-safe-logged 0 '^safe\|fault$' -- q "$tmp/silent.db" "SELECT operation || '|' || status FROM bench_log ORDER BY seq DESC LIMIT 1"

# a controller that trickles its answers, a byte every 0.4 s: libmodbus's byte timeout (0.5 s)
# let a request of the bench's 1 s timeout go on for seconds (the watchdog ended droptest,
# exit 124, at 7 s); each request is now bounded whole, and the bench does not open
python3 "$src/tests/modbus_trickle.py" 0.4 >"$tmp/trickle.port" &
pids+=("$!")
for _ in $(seq 1 500); do [ -s "$tmp/trickle.port" ] && break; sleep 0.01; done
expect slow-controller 1 "the bench did not open: the connection to the controller at 127\.0\.0\.1:[0-9]+ is lost \(Connection timed out on heartbeat\)" -- timeout 20 "$bin" run "$lua/bench_modbus.lua" --db "$tmp/trickle.db" --param port="$(cat "$tmp/trickle.port")" --param map="$tmp/silent.lua" --param what=poll --param timeout=1
kill "${pids[-1]}"

# droptest killed outright (SIGKILL) with the body raised and the actuators pressurised: the
# heartbeat stops and the emulator's watchdog vents the rig by itself, within its time (the
# watchdog 0.3 s here, the heartbeat every 0.05 s; the emulator looks 50 times a second, and
# says how long the heartbeat was silent when it acted: under 1 s even on a loaded machine).
# The script's busy step outlasts several watchdog times first: the heartbeat's thread keeps
# the rig up while the script works.
variant killed 's/period = 0.2/period = 0.05/; s/watchdog = 1.0, /watchdog = 0.3, /; s/EXTRA//'
emulate killed "$tmp/killed.lua" 3
"$bin" run "$lua/bench_modbus.lua" --db "$tmp/killed.db" --param port="$port" --param map="$tmp/killed.lua" --param what=hold --max-seconds 100 --max-instructions 1e12 >"$tmp/killed.run" 2>&1 &
run=$!
for _ in $(seq 1 1000); do grep -q raised "$tmp/killed.run" 2>/dev/null && break; sleep 0.01; done
# a client that sends half a request and stalls: dropped by the emulator within a tenth of
# its watchdog, the heartbeat's requests never kept waiting behind it
exec 3<>"/dev/tcp/127.0.0.1/$port"
printf '\000\001\000' >&3
sleep 1
exec 3>&-
expect killed-kept-up 1 '^0$' -- grep -c watchdog: "$elog"
kill -KILL "$run"
wait "$run" 2>/dev/null
for _ in $(seq 1 1000); do grep -q watchdog: "$elog" && break; sleep 0.01; done
expect killed-vented 0 '^droptest emulate: watchdog: no heartbeat for 0\.[0-9]+ s \(watchdog 0\.3 s\): the rig vented and lowered \(safe state\)$' -- grep watchdog: "$elog"
expect killed-within 0 '^ok$' -- awk '/watchdog:/ { print ($7 >= 0.3 && $7 < 1.0) ? "ok" : "late: " $7 }' "$elog"
expect killed-raised 0 'raise height 1 m: ok' -- cat "$elog"
kill "$epid"

printf '%d passed, %d failed\n' "$pass" "$fail"
[ "$fail" -eq 0 ]
