-- A curve point's or a pin point's bounds and prior carry the unit of the point's value: an
-- area for a pin's, a force for the tire curve's (before: such a path had no unit, and "40 mm"
-- for a pin's area or "5 mm" for a tire force was taken as 0.04 or 0.005 without a word).
local dt = require "droptest"
dt.campaign "calibrate point unit"
local g = dt.gear "gear.lua"
local pinned = g:with { strut = { oil = { main = { orifice = {{0, 121e-6}, {0.48, 121e-6}} } } } }
local target = {{condition = dt.condition {sink_speed = 5}, figures = {max_stroke = 0.3}}}
local function refused(param, what)
  local ok, err = pcall(dt.calibrate, {name = "unit", gear = pinned, targets = target,
                                       parameters = {param}})
  assert(not ok and tostring(err):find(what, 1, true), tostring(err))
end
refused({"strut.oil.main.orifice[1]", "40 mm", "300 mm2"}, "strut.oil.main.orifice[1] lower bound")
refused({"strut.oil.main.orifice[2]", "40 mm2", "300 mm2", sd = "150 mm"}, "strut.oil.main.orifice[2] prior sd")
refused({"tire.curve[2]", "100 kN", "300 kN", sd = "5 mm"}, "tire.curve[2] prior sd")
-- the right kinds are taken, in their SI value
dt.calibrate {name = "pin", gear = pinned, targets = target, max_evaluations = 1,
              parameters = {{"strut.oil.main.orifice[1]", "40 mm2", "300 mm2", sd = "150 mm2"},
                            {"tire.curve[2]", "100 kN", "300 kN", sd = "20 kN"}}}
print("point units ok")
