-- One drop test of Fig. 6's procedure on a rig controller over Modbus TCP (tests/modbus.sh
-- serves the virtual rig with droptest emulate): --param port=P map=FILE label=NAME, and
-- what = "" (the procedure as it is), "refusals" (the layer's interlocks on a bench opened
-- here), "hold" (raised, then a step that keeps the script busy
-- until the process is killed) or "poll" (raised, then the height read until the bench fails).
local dt = require "droptest"
dt.campaign "bench over modbus"

local label = dt.param("label", "sound")
local what = dt.param("what", "")
local rig = dt.rig "rig.lua"
local map, port = dt.param("map"), tonumber(dt.param("port"))
if what == "refusals" then
  -- the layer's interlocks on a modbus bench: each refused before a command goes out
  local b = assert(dt.bench.open { driver = "modbus", port = port, map = map })
  local function refused(kind, pattern, ok, err, k)
    assert(ok == nil and k == kind and err:find(pattern), tostring(err))
  end
  refused("refused", "not raised and locked", b:release())
  refused("refused", "no drop has been released", b:capture {})
  refused("refused", "up to 3.000 m", b:raise(5))
  refused("refused", "0 to 1600000 Pa", b:set_pressure(2e6))
  refused("refused", "weigh the drop body first", b:set_ballast(10))
  assert(b:weigh())
  refused("refused", "the bench takes 0.0 to 20000.0 kg", b:set_ballast(30000))
  assert(b:raise(0.5))
  refused("refused", "lower it onto the scale first", b:weigh())
  refused("refused", "the acquisition is not armed", b:release())
  refused("refused", "above 0 to 50000 Hz", b:arm { rate = 1e5, duration = 1 })
  assert(b:info().driver == "modbus" and b:state().raised)
  b:close()
  print("refusals: ok")
  return
end
local proc = dt.procedure
if what ~= "" then
  proc = dt.procedure:with { record_conditions = function(T)
    assert(T.bench:raise(1.0))
    print("raised and pressurised")
    if what == "poll" then
      while true do
        local h, err = T.bench:height()
        if not h then return "failed", err end
      end
    end
    while true do end
  end }
end
dt.drop_test { bench = { driver = "modbus", port = port, map = map,
                         rig = rig, retries = tonumber(dt.param("retries", "3")),
                         timeout = tonumber(dt.param("timeout", "60")) },
               gear = dt.gear "gear.lua", condition = dt.condition { sink_speed = 5, lift_ratio = 1 },
               label = label, source = label, procedure = proc }
