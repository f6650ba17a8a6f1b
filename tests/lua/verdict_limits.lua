-- A 6 x 4 sweep with two criteria that many runs fail, one named (its limit appears in its name
-- nowhere) and one dimensionless, its reports written by run and printed: tests/report.sh reads
-- the verdicts with their limits, the terminal's grouped failures, stdout and stderr.
local dt = require "droptest"
dt.campaign "verdict limits"
local gear = dt.gear "gear.lua"
dt.criterion { "max_stroke <= 420 mm", name = "stroke" }
dt.criterion "load_factor <= 1.5"
dt.runs { gear = gear, duration = 0.6,
          sweep = { sink_speed = {2.5, 3, 3.5, 4, 4.5, 5}, lift_ratio = {0.6, 0.8, 0.9, 1.0} } }
function on_finish(s) print("hook: " .. s.criteria_failed .. " failed") end
dt.report { format = "html", out = dt.param("out", "out") .. "/verdicts.html" }
dt.report { format = "md", out = dt.param("out", "out") .. "/verdicts.md" }
