-- One drop test of Fig. 6's procedure on a rig controller over Modbus TCP (tests/modbus.sh
-- serves the virtual rig with droptest emulate): --param port=P map=FILE label=NAME, and
-- what = "" (the procedure as it is), "hold" (raised, then a step that keeps the script busy
-- until the process is killed) or "poll" (raised, then the height read until the bench fails).
local dt = require "droptest"
dt.campaign "bench over modbus"

local label = dt.param("label", "sound")
local what = dt.param("what", "")
local rig = dt.rig "rig.lua"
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
dt.drop_test { bench = { driver = "modbus", port = tonumber(dt.param("port")), map = dt.param("map"),
                         rig = rig, retries = tonumber(dt.param("retries", "3")) },
               gear = dt.gear "gear.lua", condition = dt.condition { sink_speed = 5, lift_ratio = 1 },
               label = label, source = label, procedure = proc }
