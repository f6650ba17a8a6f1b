-- a failed run, then the campaign stopped by its hook once the next run is stored (as a kill
-- would stop it): --resume keeps both runs and still counts the failure
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 },
         lift = function(t) if t > 0.01 then error("the lift law broke") end return 1.0 end }
dt.run { gear = gear, condition = dt.condition { sink_speed = 6 } }
dt.run { gear = gear, condition = dt.condition { sink_speed = 7 } }
function on_run(r) if r.run_id == 2 then error("stopped once run 2 is stored") end end
