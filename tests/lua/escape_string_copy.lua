-- the script's string table is its own copy: changing it reaches neither the methods of
-- strings (the shared string library) nor the host's library, which formats and parses with
-- them (a unit's message below is the host's string.format and v:match at work)
string.format = function() return "hijacked" end
string.match = function() return "hijacked" end
string.rep = nil
local dt = require "droptest"
local ok, msg = pcall(dt.condition, { sink_speed = "3 parsec" })
error(("methods: %s %s; host: %s"):format(("ab"):rep(2), ("x"):upper(), msg))
