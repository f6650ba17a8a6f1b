-- a Lua error inside the lift law, which the solver calls: the run fails, nothing longjmps
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 },
         lift = function(t) if t > 0.01 then error("the lift law broke") end return 1.0 end }
dt.run { gear = gear, condition = dt.condition { sink_speed = 6 },
         lift = function(t) return 1.0 - 0.5 * math.min(t / 0.2, 1) end }   -- lift decaying
