-- A result kept past its hook: the host lets its time history go after the hooks (memory), but
-- its figures stay what they were (before: ok == false and no metrics, as if the run failed).
local dt = require "droptest"
dt.campaign "kept result"
local g = dt.gear "gear.lua"
dt.run { gear = g, condition = dt.condition { sink_speed = 3 } }
local kept
function on_run(r) kept = r end
function on_finish()
  local m = kept.metrics
  local ch, why = kept:channel("stroke")
  print(string.format("kept: ok %s, max_stroke %.3f m, history %s (%s)", tostring(kept.ok),
                      m.max_stroke, tostring(ch), why))
end
