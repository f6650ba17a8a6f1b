-- the shared string library reached as a table through a string value, then changed
local lib = ("").__index
lib.format = function() return "hijacked" end
