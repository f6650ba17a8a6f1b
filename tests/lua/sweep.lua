-- n theoretical drops (a sweep of sink speed), metrics stored and histories kept (--param
-- history=none for metrics only, or a rate in Hz to keep; --param rate= the runs' own rate,
-- 1 kHz by default): make perf, and docs/performance.md's --jobs figures.
-- The sweep is lazy: each run is made when its turn comes, so memory does not grow with n.
local dt = require "droptest"
dt.campaign "sweep"
local gear = dt.gear "gear.lua"
local n = dt.param("n", 1000)
local speeds = {}
for i = 1, n do speeds[i] = 3 + 5 * (i - 1) / n end
dt.runs { gear = gear, sweep = { sink_speed = speeds, lift_ratio = 1.0 }, duration = 0.6,
          rate = dt.param("rate", 1000), history = dt.param("history", "full") }
