-- A 6 x 4 sweep of theoretical drops (sink speed by lift ratio) with one criterion that some
-- conditions fail: tests/report.sh reads its summary report.
local dt = require "droptest"
dt.campaign "report sweep"
local gear = dt.gear "gear.lua"
dt.criterion "max_stroke <= 0.42"
dt.runs { gear = gear, duration = 0.6,
          sweep = { sink_speed = {2.5, 3, 3.5, 4, 4.5, 5}, lift_ratio = {0.6, 0.8, 0.9, 1.0} } }
