-- A certification-style matrix: sink speed by lift ratio, theoretical drops of the paper's gear,
-- checked against its operating stroke. Its report is a summary: one row per condition, the
-- verdict matrix over the two swept variables, and the sweep figures (docs/cli.md, report).
-- The fast drops at low lift pass the operating stroke: seven of the 24 fail on purpose, so that
-- the matrix shows where, and `droptest run` exits 1 (a criterion failed).
local dt = require "droptest"

dt.campaign "sweep matrix"

local gear = dt.gear "gears/paper_mlg.lua"
dt.criterion { "max_stroke <= " .. gear.operating_stroke }
dt.runs { gear = gear, duration = 0.6,
          sweep = { sink_speed = {2.5, 3, 3.5, 4, 4.5, 5}, lift_ratio = {0.6, 0.8, 0.9, 1.0} } }
