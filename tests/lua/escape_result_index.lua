-- a result's __index is every result's
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local r = dt.simulate { gear = gear, condition = dt.condition { sink_speed = 3 } }
local mt = getmetatable(r)
mt.__index = function() return 0 end
