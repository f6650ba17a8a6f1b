-- an error in a user metric: the campaign stops, recorded as failed, no half-written run
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.metric("broken", function(r) return r.metrics.max_stroke / nil end)
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 } }
