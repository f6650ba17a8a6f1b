-- The plan as the library keeps it, read through droptest.core: what the host walks to print
-- a dry run's plan and to carry it out.
local dt = require "droptest"
local core = require "droptest.core"
dt.campaign "plan read"
local gear = dt.gear "gear.lua"
dt.run { gear = gear, condition = dt.condition { sink_speed = 3 }, label = "one" }
local plan = core.plan()
local n = 0
for _, list in pairs(plan) do
  if type(list) == "table" then n = n + #list end
end
print(plan.name, #plan.runs, n)
