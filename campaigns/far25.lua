-- 14 CFR 25.473 / 25.723 (CS 25.723) drops of the paper's main gear at its design landing
-- weight, lift equal to weight:
--   limit drop           10 ft/s (3.05 m/s): the limit load factor and the operating stroke;
--   reserve-energy drop  12 ft/s (3.66 m/s): the gear may not fail, taken here as not using
--                        its structural stroke.
-- 25.723 asks that the lift not exceed the weight: a criterion on the conditions themselves.
local dt = require "droptest"

dt.campaign "far25"

local gear = dt.gear "gears/paper_mlg.lua"
local limit_load_factor = dt.param("limit_load_factor", 2.5)   -- the design's limit, 1

local limit = dt.condition { sink_speed = "10 ft/s", lift_ratio = 1.0, tag = "limit" }
local reserve = dt.condition { sink_speed = "12 ft/s", lift_ratio = 1.0, tag = "reserve" }
dt.run { gear = gear, condition = limit, model = "theoretical" }
dt.run { gear = gear, condition = reserve, model = "theoretical" }

dt.criterion { "load_factor <= " .. limit_load_factor, tag = "limit" }
dt.criterion { "max_stroke <= " .. gear.operating_stroke, tag = "limit" }
dt.criterion { "max_stroke <= " .. gear.stroke, tag = "reserve" }
dt.criterion "lift_ratio <= 1"

dt.report { format = "md" }

function on_run(r)
  print(string.format("%-8s drop at %.2f m/s: load factor %.2f, stroke %.1f mm of %.0f mm",
                      r.tag, r.condition.sink_speed, r.metrics.load_factor,
                      r.metrics.max_stroke * 1000, gear.stroke * 1000))
end
