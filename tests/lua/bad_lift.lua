local dt = require "droptest"
local c = dt.condition { sink_speed = 5, lift_ratio = 1.5 }
