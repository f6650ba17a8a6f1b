-- One drop three times, keeping its whole history, none of it, and 100 Hz of it (--param
-- keep=... puts one refused setting in the plan instead): tests/history.sh.
local dt = require "droptest"
dt.campaign "history_modes"
local gear = dt.gear "gear.lua"
local c = dt.condition { sink_speed = 3.05, lift_ratio = 1.0 }
local keep = dt.param("keep", "")
if keep ~= "" then
  dt.run { gear = gear, condition = c, duration = 0.6, label = "bad", history = tonumber(keep) or keep }
  return
end
dt.run { gear = gear, condition = c, duration = 0.6, label = "full" }
dt.run { gear = gear, condition = c, duration = 0.6, label = "none", history = "none" }
dt.run { gear = gear, condition = c, duration = 0.6, label = "100", history = 100 }
dt.runs { gear = gear, sweep = { sink_speed = { 2.5, 3.5 }, lift_ratio = 1.0 }, duration = 0.6,
          label = "sweep", history = 300 }
