-- A calibration on the 5 m/s drop test that predicts 100 sink speeds (tests/plot.sh): a sweep
-- dense enough to be drawn as lines without symbols, beside the single points of the drop test
-- and the uncalibrated gear, and more predicted conditions than get a band (the first 64).
local dt = require "droptest"
dt.campaign "dense calibration"
local campaigns = dt.param("campaigns", "../../campaigns")
local gear = dt.gear(campaigns .. "/gears/paper_mlg.lua")
dt.runs { gear = gear, conditions = dt.sweep { sink_speed = {5}, lift_ratio = 1 },
          models = {"theoretical"} }
dt.import { file = campaigns .. "/data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }
local speeds = {}
for k = 1, 100 do speeds[k] = 3 + 0.04 * k end
dt.calibrate {
  name = "dense", gear = gear, model = "theoretical", measured = "measured",
  parameters = {{"strut.air.volume", 0.0079, 0.0120}, {"tire.scale", 0.5, 1.5}},
  max_evaluations = 10,
  predict = dt.sweep { sink_speed = speeds, lift_ratio = 1 },
  label = "Calibrated",
}
