-- tests/plot.sh: two gear variants (the paper gear and a larger orifice) dropped at the same
-- sink speeds: each variant's curve on the load-stroke diagram and its line on the sweep,
-- named by its gear (a long name, --param name=..., in smaller type inside the page).
local dt = require "droptest"
dt.campaign "plot variants"
local g = dt.gear("gear.lua")
local large = g:with { name = dt.param("name", "large orifice"), strut = { oil = { main = { orifice = 2.0e-4 } } } }
dt.runs { gears = { g, large }, models = { "theoretical" },
          conditions = dt.sweep { sink_speed = { 4, 5, 6 } } }
dt.criterion "max_stroke <= 0.432"
