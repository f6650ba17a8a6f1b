-- a bench's methods are every bench's: its safe state must stay the host's
local dt = require "droptest"
local b = dt.bench.open { driver = "sim", gear = dt.gear "gear.lua", rig = dt.rig "rig.lua" }
getmetatable(b).__index.safe = function() end
