-- A planned run given a metatable whose __index raises: the host reads its plan raw, so that
-- no script code runs in its reads (before: exit 134 in a dry run).
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local r = dt.run { gear = gear, condition = dt.condition { sink_speed = 3 } }
setmetatable(r, { __index = function() error("boom") end })
setmetatable(r.condition, { __index = function() while true do end end })
