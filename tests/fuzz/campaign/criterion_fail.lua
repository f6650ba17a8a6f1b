-- a criterion that fails: exit 1, the verdict stored
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 } }
dt.criterion "max_stroke <= 100 mm"
dt.criterion "load_factor <= 10"
