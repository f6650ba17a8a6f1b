-- a long series of drops, for --resume after SIGKILL
local dt = require "droptest"
dt.campaign "series"
local gear = dt.gear "gear.lua"
local n = dt.param("n", 300)
for i = 1, n do
  dt.run { gear = gear, condition = dt.condition { sink_speed = 3 + 4 * (i - 1) / n }, label = "drop " .. i,
           duration = 0.6 }
end
