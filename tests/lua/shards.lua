-- A campaign for tests/shards.sh, run whole and in shards then merged: measured data, a lazy
-- sweep without histories, single runs with theirs, a metric criterion, error criteria of
-- two sources and the comparisons against the measured data, a user metric.
local dt = require "droptest"
dt.campaign "shards"
local gear = dt.gear "gear.lua"
local n = tonumber(dt.param("n", "6"))
dt.criterion "max_stroke <= 0.42"
-- a user metric of every run (a row of user_metric each, merged with its run)
dt.metric("stroke_ratio", "1", function(r) return r.metrics.max_stroke / r.metrics.max_cg_displacement end)
dt.criterion { "max_stroke_error <= 0.05", source = "theoretical" }
dt.criterion { "max_cg_displacement_error <= 0.2" }
for _, v in ipairs {3, 4} do
  dt.measured { gear = gear, condition = dt.condition { sink_speed = v, lift_ratio = 1.0 },
                figures = { max_stroke = 0.40 + 0.01 * v, max_cg_displacement = 0.45 + 0.01 * v } }
end
dt.runs { gear = gear, duration = 0.6, history = "none",
          sweep = { sink_speed = dt.range(2.5, 2.5 + 0.25 * (n - 1), 0.25), lift_ratio = {0.8, 1.0} } }
for _, v in ipairs {3, 4} do
  dt.run { gear = gear, condition = dt.condition { sink_speed = v, lift_ratio = 1.0 },
           duration = 0.6, rate = 500, label = "drop " .. v }
  dt.run { gear = gear, condition = dt.condition { sink_speed = v, lift_ratio = 1.0 },
           model = "reduced-mass", duration = 0.6, rate = 500, label = "reduced " .. v }
end
