-- The procedure of Fig. 6 on the virtual rig, once sound and once with each injected fault
-- (tests/campaign.sh checks where each test ended, and how): a line interference that spoils
-- one drop, a dead sensor, a leak, a stuck lock, a miscalibrated platform, a miscalibrated
-- pressure transducer, a strut charged wrong, an unbalanced lift, caps set early, a
-- release height past the bench's limit, and a lift too slow for the bench's timeout.
local dt = require "droptest"
dt.campaign "bench faults"

local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
local at5 = dt.condition { sink_speed = 5, lift_ratio = 1 }

-- a user metric on every drop, from the bench's own channel: the platform's peak
dt.metric("platform_peak", "N", function(r)
  local peak = 0
  for _, f in ipairs(assert(r:channel "tire_force")) do peak = math.max(peak, f) end
  return peak
end)

local function test(label, bench, extra)
  local spec = { driver = "sim", rig = rig, seed = 3 }
  for k, v in pairs(bench) do spec[k] = v end
  local t = { bench = spec, gear = gear, condition = at5, label = label, source = label }
  for k, v in pairs(extra or {}) do t[k] = v end
  dt.drop_test(t)
end

test("sound", {})
test("interference", { faults = { dropout = { channel = "tire_force", at = 0.56, drops = 2 } } })
test("dead-sensor", { faults = { dropout = { channel = "tire_force", at = 0.56, drops = 0 } } })
test("leak", { faults = { leak = 2000 } })
test("stuck-lock", { faults = { lock_stuck = -1 } })
test("platform", { faults = { force_gain = 0.05 } })
test("transducer", { faults = { pressure_gain = 0.10 } })
test("filling", { faults = { filling_error = 0.05 } })
test("imbalance", { imperfections = { imbalance = 0.3 } })
test("early-caps", { rig = rig:with { actuator = { cap_gap = -0.10 } } })
test("too-high", { limits = { max_release_height = 1.0 } })
test("slow-lift", { imperfections = { raise_speed = 0.01 }, timeout = 60 })
