-- The paper's drop tests on the virtual rig: the main gear of Tables 1-2 dropped at 4, 5, 6 and
-- 7 m/s with lift equal to weight, each by the test procedure of Fig. 6 on the `sim` bench
-- (the rig model as the physical truth, with a real bench's imperfections: docs/bench.md),
-- beside the theoretical model and the rig model; Tables 3-4 printed with the bench's drops
-- as the measured rows, and Section 2.3's lift-loading criteria checked on every drop.
-- The 5 m/s drop's record is then replayed from its file, as a recorded drop from elsewhere
-- would be: it must read exactly as the live drop did.
local dt = require "droptest"

dt.campaign "paper bench"

local gear = dt.gear "gears/paper_mlg.lua"
local rig = dt.rig "rigs/paper_rig.lua"
local out = dt.param("out", "reports")

local conditions = dt.sweep { sink_speed = {4, 5, 6, 7}, lift_ratio = 1.0 }
dt.runs { gear = gear, rig = rig, conditions = conditions, models = {"theoretical", "rig"} }

-- The virtual rig: the paper's rig with its default imperfections (positioning 2 mm, lock
-- delay 15 ms, guide friction, sensors' gains, offsets and noise, a 500 Hz anti-alias filter
-- at 2 kHz), seed 1 so that the campaign is reproducible. --param driver=modbus --param
-- port=P drives the same virtual rig as a rig controller over Modbus TCP instead, served by
-- `droptest emulate --map campaigns/rigs/paper_rig_modbus.lua --port P` (docs/bench.md): the
-- procedure is the same, and so are the drops, to the registers' resolution.
local bench = { driver = "sim", name = "virtual rig", rig = rig, seed = 1 }
if dt.param("driver", "sim") == "modbus" then
  bench = { driver = "modbus", name = "virtual rig over Modbus", rig = rig,
            host = dt.param("host", "127.0.0.1"), port = tonumber(dt.param("port", "502")),
            map = "rigs/paper_rig_modbus.lua" }
end
dt.drop_test { bench = bench, gear = gear, conditions = conditions, record = out .. "/drops",
               tolerances = { lift = 0.25 } }

-- The 5 m/s test is the second planned; its first drop's record replayed.
dt.drop_test { bench = { driver = "replay", name = "replay of the 5 m/s drop",
                         file = out .. "/drops/bench_2_1.csv", rig = rig },
               gear = gear, condition = conditions[2], source = "replay",
               tolerances = { lift = 0.25 } }

dt.criterion "max_stroke <= 0.480"
dt.compare { reference = "bench" }
dt.report { format = "md" }
dt.report { format = "html", out = out .. "/paper_bench.html" }
dt.plot { kind = "load-stroke", sink = 5, out = out .. "/bench_load_stroke_5.svg",
          title = "Load-stroke at 5 m/s: models and the virtual rig's drop" }
dt.plot { kind = "time", sink = 5, channels = { "lift", "actuator_pressure" },
          out = out .. "/bench_lift_5.svg", title = "Lift and actuator pressure at 5 m/s" }
