-- A planned entry changed after it was planned: its figures no table. The host's reads of
-- the plan check what they find (before: a SEGV).
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local m = dt.measured { gear = gear, condition = dt.condition { sink_speed = 3 }, figures = { max_stroke = 0.3 } }
m.figures = 5
