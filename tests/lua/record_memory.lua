-- A bench's records are C memory: they count against --max-memory. An armed record that
-- cannot fit is refused at bench:arm; records a script keeps count while they live, so that
-- keeping them ends in the limit's error instead of the machine's memory.
local dt = require "droptest"
local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
local mode = dt.param("mode", "arm")
local mass = gear.sprung_mass + gear.unsprung_mass
local b <close> = assert(dt.bench.open { driver = "sim", gear = gear, rig = rig, seed = 5,
                                         timeout = 1e6 })
if mode == "arm" then -- one record larger than the limit: refused before any sample is taken
  b:arm { rate = 20000, duration = 1e5 }
end
local kept = {}
for i = 1, 12 do
  assert(b:set_ballast(mass - assert(b:weigh())))
  assert(b:set_pressure(mass * dt.g / rig.piston_area))
  assert(b:zero_point() and b:raise(0.5) and b:height() and b:zero())
  assert(b:arm { rate = 20000, duration = 1.0 } and b:release())
  local rec = assert(b:capture { drop_mass = mass, unsprung_mass = gear.unsprung_mass,
                                 piston_area = rig.piston_area, sink_speed = 3, lift_ratio = 1 })
  if mode == "keep" then kept[i] = rec else rec:close() end
end
print "record memory: closed ok"
