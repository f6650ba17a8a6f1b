-- A calibration on whole time histories (run by tests/campaign.sh): the drop of a gear with
-- V0 = 0.0085 m3 serves as the measured drop; the gear file's V0 = 0.0079 m3 is calibrated on
-- its stroke and tire-force histories alone, and must come back to 0.0085 m3.
local dt = require "droptest"
dt.campaign "calibrate history"

local gear = dt.gear "gear.lua"
local truth = gear:with { strut = { air = { volume = 0.0085 } } }
dt.run { gear = truth, condition = dt.condition { sink_speed = 5, tag = "truth" }, duration = 0.4 }
dt.calibrate {
  name = "from histories", gear = gear, measured = "theoretical", tag = "truth",
  histories = { "stroke", "tire_force", weight = 1 }, metrics = {},
  parameters = { { "strut.air.volume", 0.0079, 0.0100 } }, xtol = 1e-7,
}
