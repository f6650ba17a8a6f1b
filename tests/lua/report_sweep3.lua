-- A sweep of three condition variables (sink speed by lift ratio by drop mass): no sweep figure
-- over two of them, which would join the third's values into its lines (tests/report.sh).
local dt = require "droptest"
dt.campaign "report sweep3"
local gear = dt.gear "gear.lua"
dt.criterion "max_stroke <= 0.42"
dt.runs { gear = gear, duration = 0.6, history = "none",
          sweep = { sink_speed = {3, 4}, lift_ratio = {0.8, 1.0}, drop_mass = {9400, 11000} } }
