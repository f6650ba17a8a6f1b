-- A label or tag longer than the store's field: refused with a message, never cut.
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local what = dt.param("what", "label")
if what == "label" then
  dt.run { gear = gear, condition = dt.condition { sink_speed = 3 }, label = ("x"):rep(300) }
else
  dt.run { gear = gear, condition = dt.condition { sink_speed = 3, tag = ("t"):rep(100) } }
end
