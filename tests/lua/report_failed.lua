-- tests/report.sh: failed runs in the report. A drop mass below the gear's unsprung mass fails
-- its run (stored failed, with its reason); --param all=1 makes every run of the campaign so.
local dt = require "droptest"
local all = dt.param("all", 0) ~= 0
dt.campaign(all and "all failed" or "some failed")
local g = dt.gear "gear.lua"
if not all then dt.run { gear = g, condition = dt.condition { sink_speed = 3 } } end
dt.run { gear = g, condition = dt.condition { sink_speed = 3, drop_mass = 100 } }
dt.run { gear = g, condition = dt.condition { sink_speed = 4, drop_mass = 90 } }
