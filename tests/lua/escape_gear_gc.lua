-- replacing a gear's __gc would replace every gear's (one shared metatable)
local dt = require "droptest"
local mt = getmetatable(dt.gear "gear.lua")
mt.__gc = function() print "escaped" end
