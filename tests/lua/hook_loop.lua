-- a runaway loop inside a hook, after the plan was made
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 } }
function on_run() while true do end end
