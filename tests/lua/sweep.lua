-- n theoretical drops (a sweep of sink speed), metrics stored and histories kept: make perf
local dt = require "droptest"
dt.campaign "sweep"
local gear = dt.gear "gear.lua"
local n = dt.param("n", 1000)
for i = 1, n do
  dt.run { gear = gear, condition = dt.condition { sink_speed = 3 + 5 * (i - 1) / n }, duration = 0.6 }
end
