-- A bench spec's sub-table with a metatable the script sets after declaring the test: the
-- plan keeps a copy of the spec taken when the test was declared, so that no metamethod of
-- the script's runs when the host opens the bench (before: this backtracking __index ran
-- there, outside every limit, and droptest hung past --max-seconds and the first SIGTERM).
local dt = require "droptest"
dt.campaign "bench spec index"
local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
local lim = {}
dt.drop_test { bench = { driver = "sim", rig = rig, seed = 3, limits = lim }, gear = gear,
               condition = dt.condition { sink_speed = 3 } }
setmetatable(lim, { __index = function()
  return string.find(("a"):rep(200), ("a-"):rep(12) .. "b")
end })
