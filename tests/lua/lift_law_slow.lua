-- Drops whose lift law is slow Lua (each call a loop): an interrupt lands inside a run's lift
-- law; the run is then not stored as failed, and --resume makes it (tests/campaign.sh).
local dt = require "droptest"
dt.campaign "slow lift law"
local gear = dt.gear "gear.lua"
local function law(t)
  local x = 0
  for i = 1, 60000 do x = x + i end
  return x > 0 and 1 or 0
end
for v = 4, 5 do
  dt.run { gear = gear, condition = dt.condition { sink_speed = v }, lift = law, duration = 0.4 }
end
