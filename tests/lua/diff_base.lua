-- tests/diff.sh: a small sweep whose variant differs in one gear field (the air pressure),
-- run twice into one store (or two) and compared with droptest diff.
local dt = require "droptest"
dt.campaign(dt.param("name", "base"))
local g = dt.gear("gear.lua")  -- the paper gear
local p = dt.param("pressure", 0)
if p ~= 0 then g = g:with{strut = {air = {pressure = p}}} end
dt.criterion "max_stroke <= 0.43"
local speeds = dt.param("speeds", "3,4,5")
local sweep = {}
for v in tostring(speeds):gmatch("[^,]+") do sweep[#sweep + 1] = tonumber(v) end
dt.runs{gear = g, models = {"theoretical"}, sweep = {sink_speed = sweep, lift_ratio = {1}}}
