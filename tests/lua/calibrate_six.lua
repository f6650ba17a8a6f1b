-- Six calibrations of one campaign, each on one parameter and predicting 4 and 6 m/s
-- (tests/plot.sh): more banded lines than the colour map had spare entries for their shades.
local dt = require "droptest"
dt.campaign "six calibrations"
local campaigns = dt.param("campaigns", "../../campaigns")
local gear = dt.gear(campaigns .. "/gears/paper_mlg.lua")
dt.import { file = campaigns .. "/data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }
local scales = {0.6, 0.7, 0.8, 0.9, 1.0, 1.1}
for k = 1, 6 do
  dt.calibrate {
    name = "c" .. k, gear = gear, model = "theoretical", measured = "measured",
    parameters = {{"tire.scale", scales[k] - 0.05, scales[k] + 0.05}},
    max_evaluations = 4,
    predict = dt.sweep { sink_speed = {4, 6}, lift_ratio = 1 },
    label = "Calibrated " .. k,
  }
end
