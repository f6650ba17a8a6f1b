-- The rig model from Lua (run by tests/campaign.sh): rigs and their variants, the runs that
-- need a rig and the ones that refuse it, and a rig run's own channels and metrics.
local dt = require "droptest"
dt.campaign "rig api"

local function raises(pattern, f, ...)
  local ok, err = pcall(f, ...)
  assert(not ok, "expected an error matching " .. pattern)
  assert(tostring(err):find(pattern, 1, true), "error '" .. tostring(err) .. "' lacks '" .. pattern .. "'")
end

local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
assert(rig.name == "paper lift-simulation drop rig", rig.name)
-- Eq. 16's piston area, n pi R^2 with four actuators of R = 0.1 m
assert(math.abs(rig.piston_area - 4 * math.pi * 0.01) < 1e-15)
local soft = rig:with { actuator = { pad = { stiffness = 2e5 } } }
assert(soft.name == "paper lift-simulation drop rig [actuator.pad.stiffness=200000.0]", soft.name)
assert(soft.hash ~= rig.hash and soft:params().actuator.pad.stiffness == 2e5)
raises("actuator.pad.stiffness = -1 N/m", rig.with, rig, { actuator = { pad = { stiffness = -1 } } })
raises("unknown field 'wheel.spin'", rig.with, rig, { wheel = { spin = 1 } })

local c = dt.condition { sink_speed = 5 }
raises("model 'rig' needs rig = droptest.rig(file)", dt.run, { gear = gear, condition = c, model = "rig" })
raises("a rig is for the rig model, not model = 'theoretical'", dt.run, { gear = gear, rig = rig, condition = c })
raises("lift is for the theoretical model", dt.run,
       { gear = gear, rig = rig, condition = c, model = "rig", lift = function() return 1 end })
raises("the theoretical model drops vertically", dt.run,
       { gear = gear, condition = dt.condition { sink_speed = 5, attitude = 0.1 } })

-- a rig run now: its channels and metrics
local r = assert(dt.simulate { gear = gear, rig = rig, condition = c, model = "rig" })
local names = r:channels()
assert(#names == 21 and names[14] == "piston_travel" and names[21] == "axle_acceleration", #names)
local p = assert(r:channel "actuator_pressure")
assert(math.abs(p[1] - r.metrics.lift_pressure) < 1e-6)
assert(r.metrics.lift_setpoint_ratio > 0.999999 and r.metrics.lift_setpoint_ratio < 1.000001)
local t = assert(dt.simulate { gear = gear, condition = c })
assert(#t:channels() == 13)
local none, why = t:channel "piston_travel"
assert(none == nil and why:find("rig model", 1, true), why)

-- planned: both models, the rig stored with its runs
dt.runs { gear = gear, rig = rig, models = { "theoretical", "rig" }, sweep = { sink_speed = { 4, 6 } } }
function on_finish(s)
  assert(s.runs == 4, s.runs)
  print "rig api: ok"
end
