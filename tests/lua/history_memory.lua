-- Time histories are C memory: they count against --max-memory. A history that cannot fit is
-- refused before the run; results held count while they live, and let go when collected.
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local c = dt.condition { sink_speed = 3 }
local mode = dt.param("mode", "huge")
if mode == "huge" then
  for _ = 1, 100 do dt.simulate { gear = gear, condition = c, duration = 60, rate = 1e6 } end
elseif mode == "drop" then -- each result let go: the loop runs to its end
  for _ = 1, 8 do dt.simulate { gear = gear, condition = c, duration = 1, rate = 1e5 } end
  print "history memory: dropped ok"
else -- each result kept: refused once they fill the limit
  local kept = {}
  for i = 1, 40 do kept[i] = dt.simulate { gear = gear, condition = c, duration = 1, rate = 1e5 } end
end
