-- A symbolic link in the campaign's folder does not lead a script outside it: lnk points at a
-- folder outside, lnk2 at /, in (a link inside) at a folder of the campaign's own
-- (tests/campaign.sh makes them). Each route to a file is tried, one per run (--param what).
local dt = require "droptest"
dt.campaign "escape symlink"
local what = dt.param("what", "report")
local function gear() return dt.gear "gear.lua" end
if what == "report" then
  dt.report { out = "lnk/pwned.md" }
elseif what == "report-new-folder" then
  dt.report { out = "lnk/new/pwned.md" }
elseif what == "plot" then
  dt.plot { kind = "sweep", metric = "max_stroke", out = "lnk/pwned.svg" }
elseif what == "import" then
  dt.import { file = "lnk2/etc/passwd", gear = gear() }
elseif what == "gear" then
  dt.gear "lnk/gear.lua"
elseif what == "rig" then
  dt.rig "lnk/rig.lua"
elseif what == "replay" then
  dt.bench.open { driver = "replay", file = "lnk/drop.csv" }
elseif what == "record-folder" then
  dt.drop_test { bench = { driver = "sim", rig = dt.rig "rig.lua" }, gear = gear(),
                 condition = dt.condition { sink_speed = 3 }, record = "lnk" }
elseif what == "record" then
  local g, rig = gear(), dt.rig "rig.lua"
  local mass = g.sprung_mass + g.unsprung_mass
  local b <close> = assert(dt.bench.open { driver = "sim", gear = g, rig = rig, seed = 5 })
  assert(b:set_ballast(mass - assert(b:weigh())))
  assert(b:set_pressure(mass * dt.g / rig.piston_area) and b:zero_point())
  assert(b:raise(0.5) and b:zero() and b:arm { rate = 500, duration = 0.6 } and b:release())
  local rec <close> = assert(b:capture { drop_mass = mass, unsprung_mass = g.unsprung_mass,
                                         piston_area = rig.piston_area, sink_speed = 3,
                                         lift_ratio = 1 })
  assert(rec:write("in/inside.csv")) -- a link that stays inside is followed
  print(select(2, pcall(rec.write, rec, "lnk/pwned.csv")))
elseif what == "inside" then
  local g = dt.gear "in/gear.lua" -- a link that stays inside is followed
  dt.run { gear = g, condition = dt.condition { sink_speed = 3 } }
  dt.report { out = "in/report.md" }
  print("inside: ok")
elseif what == "import-param" then
  -- a file the command line gave is read, but a message does not quote a file outside
  dt.import { file = dt.param("file", ""), gear = gear() }
elseif what == "param" then
  -- a folder given on the command line: a link under it leads outside it, and is refused
  local dir = dt.param("dir", "")
  dt.gear(dir .. "/gear.lua") -- the folder itself may be a link: the user gave it
  dt.gear(dir .. "/out/gear.lua")
end
