local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.runs { gear = gear, sweep = { sink_speed = {4, 25} } }
