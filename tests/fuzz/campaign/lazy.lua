-- a lazy product: 2 sink speeds x 2 lift ratios x 2 models, made one run at a time
local dt = require "droptest"
local gear = dt.gear "gear.lua"
dt.runs { gear = gear, sweep = { sink_speed = {4, 5}, lift_ratio = {0.5, 1.0} },
          models = {"theoretical", "reduced-mass"},
          label = function(g, c, m) return string.format("%s %.0f %.1f", m, c.sink_speed, c.lift_ratio) end }
