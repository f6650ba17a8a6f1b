-- The droptest.bench Lua API, asserted inside Lua: a bench is a userdata that refuses with
-- nil, message, kind; its __close returns it to the safe state, on a normal exit and on an
-- error; closing twice is safe and a closed bench is misuse; a drop captured is a Record
-- whose metrics come from its channels; replay reads back what was written.
local dt = require "droptest"
dt.campaign "bench api"

local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
local out = dt.param("out", "out")
local spec = { driver = "sim", gear = gear, rig = rig, seed = 5 }

local b = dt.bench.open(spec)
if not b then print("bench api: " .. tostring(select(2, dt.bench.open(spec)))) return end
assert(tostring(b):match("^droptest.Bench %(virtual rig, sim%)"), tostring(b))
local info = b:info()
assert(info.driver == "sim" and info.repeatable and info.max_release_height == 3.0, info.driver)
local st = b:state()
assert(st.open and not st.pressurised and not st.raised and not st.armed)

-- refusals: nil, the message, its kind; nothing changes
local ok, msg, kind = b:raise(5)
assert(ok == nil and kind == "refused" and msg:match("up to 3%.000 m"), msg)
ok, msg, kind = b:release()
assert(ok == nil and kind == "refused" and msg:match("not raised"), msg)
assert(not b:state().raised)
assert(b:set_pressure(7e5) == true and b:state().pressurised)
assert(b:raise(1.0) == true and b:state().raised)
ok, msg = b:release()
assert(ok == nil and msg:match("not armed"), msg)

-- misuse raises
assert(not pcall(b.raise, b, "high"))
b:close()
b:close() -- twice: safe
assert(not b:state().open)
local okc, e = pcall(b.raise, b, 1)
assert(not okc and tostring(e):match("the bench is closed"), e)

-- __close: the safe state on leaving the block, and on an error inside it
local kept
do
  local c <close> = dt.bench.open(spec)
  assert(c:set_pressure(5e5) and c:raise(1.0))
  kept = c
end
assert(not kept:state().open and not kept:state().raised and not kept:state().pressurised)
local okp = pcall(function()
  local c <close> = dt.bench.open(spec)
  assert(c:set_pressure(5e5) and c:raise(1.0))
  kept = c
  error("a script error with the rig up")
end)
assert(not okp and not kept:state().open)

-- a drop, by hand
local mass = gear.sprung_mass + gear.unsprung_mass
local p = mass * dt.g / rig.piston_area -- Eq. 16
do
  local c <close> = dt.bench.open(spec)
  local m0 = assert(c:weigh())
  assert(c:set_ballast(mass - m0))
  assert(math.abs(assert(c:weigh()) - mass) < 10)
  assert(c:set_pressure(p) and c:pressure())
  assert(c:zero_point() and c:raise(1.2746) and c:height() and c:zero())
  assert(c:arm { rate = 2000, duration = 1.4 } and c:release())
  local rec <close> = assert(c:capture { drop_mass = mass, unsprung_mass = gear.unsprung_mass,
                                         piston_area = rig.piston_area, sink_speed = 5,
                                         lift_ratio = 1 })
  local m = assert(rec:metrics())
  assert(m.max_tire_force > 2e5 and m.system_energy > 1e5, m.max_tire_force)
  assert(math.abs(m.sink_speed_contact - 5) < 0.05, m.sink_speed_contact)
  assert(#rec:channel("tire_force") == rec.samples and rec.rate == 2000)
  assert(not pcall(rec.channel, rec, "air_force")) -- a bench does not measure it
  assert(rec:write(out .. "/api_drop.csv"))
  -- replayed: the same metrics
  local r <close> = assert(dt.bench.open { driver = "replay", file = out .. "/api_drop.csv" })
  assert(r:info().driver == "replay" and not r:info().repeatable)
  ok, msg, kind = r:raise(1.5)
  assert(ok == nil and kind == "fault" and msg:match("dropped from 1%.27"), msg)
  assert(r:raise(assert(r:height())) and r:arm { rate = 2000, duration = 1.4 } and r:release())
  local back <close> = assert(r:capture { drop_mass = 1, sink_speed = 5, lift_ratio = 1 })
  local mb = assert(back:metrics())
  for k, v in pairs(m) do assert(mb[k] == v, k) end
  -- the record a replay reads is never written over
  local okw, ew = back:write(out .. "/api_drop.csv")
  assert(okw == nil and ew:match("api_drop.csv: is the bench record this run reads"), ew)
  ok, msg = r:release()
  assert(ok == nil and msg:match("not raised"), msg)
end

-- a spec that is wrong is refused with the field
local okd, ed = pcall(dt.bench.open, { driver = "nope" })
assert(not okd and tostring(ed):match("driver = 'nope': expected 'sim'"), ed)
okd, ed = pcall(dt.bench.open, { driver = "sim", gear = gear, rig = rig, faults = { dropout = { channel = "air_force" } } })
assert(not okd and tostring(ed):match("faults.dropout.channel = air_force"), ed)
okd, ed = pcall(dt.bench.open, { driver = "sim", gear = gear, rig = rig, imperfections = { noise = { tire_force = -1 } } })
assert(not okd and tostring(ed):match("imperfections.noise.tire_force"), ed)
okd, ed = pcall(dt.bench.open, { driver = "sim", gear = gear })
assert(not okd and tostring(ed):match("rig: the sim driver needs"), ed)
okd, ed = pcall(dt.bench.open, { driver = "replay", file = out .. "/none.csv" })
assert(okd and ed == nil, "an absent file: nil and why")
okd, ed = pcall(dt.drop_test, { bench = spec, gear = gear, condition = dt.condition { sink_speed = 5 },
                               tolerances = { lfit = 0.1 } })
assert(not okd and tostring(ed):match("unknown tolerance 'lfit'"), ed)
print("bench api: ok")
