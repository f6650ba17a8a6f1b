-- More than a calibration takes: 33 parameters are refused as the plan is made, 65 targets as
-- the calibration is carried out, each in the core's words (before: the parameters met a bare
-- argument check, and the targets were cut to 32 without a word).
local dt = require "droptest"
dt.campaign "calibrate many"
local g = dt.gear "gear.lua"
local many = {}
for i = 1, 33 do many[i] = {"strut.air.volume", 0.008, 0.012} end
local ok, err = pcall(dt.calibrate, {name = "wide", gear = g, parameters = many,
                                     targets = {{condition = dt.condition {sink_speed = 5}, figures = {max_stroke = 0.3}}}})
assert(not ok and tostring(err):find("33 parameters: expected 1 to 32", 1, true), tostring(err))
local targets = {}
for i = 1, 65 do
  targets[i] = {condition = dt.condition {sink_speed = 3 + 0.01 * i}, figures = {max_stroke = 0.3}}
end
dt.calibrate {name = "many", gear = g, max_evaluations = 1, targets = targets,
              parameters = {{"strut.air.volume", 0.008, 0.012}}}
