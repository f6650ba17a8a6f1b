-- A calibration that takes long (three parameters, a tolerance far below what the histories
-- resolve, many evaluations allowed): --max-seconds stops its search, stored as stopped.
local dt = require "droptest"
dt.campaign "calibrate slow"

local gear = dt.gear "gear.lua"
local truth = gear:with { strut = { air = { volume = 0.0085, pressure = 1.3e6 } } }
dt.run { gear = truth, condition = dt.condition { sink_speed = 5, tag = "truth" }, duration = 1, rate = 1e5 }
dt.calibrate {
  name = "slow", gear = gear, measured = "theoretical", tag = "truth",
  histories = { "stroke", "tire_force", weight = 1 }, metrics = {},
  parameters = { { "strut.air.volume", 0.0079, 0.0100 }, { "strut.air.pressure", 1.0e6, 1.6e6 },
                 { "strut.air.polytropic", 1.0, 1.4 } },
  xtol = 1e-15, max_evaluations = 100000,
}
