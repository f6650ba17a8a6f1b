-- A drop mass the gear cannot take (below its unsprung mass) fails that run, stored as failed
-- with its reason; the campaign goes on to the next run (tests/campaign.sh); dt.simulate says
-- it as nil, message.
local dt = require "droptest"
dt.campaign "drop mass"
local g = dt.gear "gear.lua"
dt.run { gear = g, condition = dt.condition { sink_speed = 3 } }
dt.run { gear = g, condition = dt.condition { sink_speed = 3, drop_mass = 100 } }
dt.run { gear = g, condition = dt.condition { sink_speed = 4 } }
local r, why = dt.simulate { gear = g, condition = dt.condition { sink_speed = 3, drop_mass = 100 } }
assert(r == nil and why:find("drop_mass = 100 kg: not above the unsprung mass", 1, true), why)
