-- The paper gear's metering pin designed over 4-7 m/s, as ALTLAS optimises orifices: a pin
-- of four points from full extension to the structural stroke, its area never growing with the
-- stroke, chosen to make the strut as efficient as it can be at every sink speed, within
--   the stroke: 470 mm at 7 m/s (the structural stroke less a 10 mm margin),
--   the load factor: 6 (the tire force over the weight),
--   the rebound: half the maximum CG travel regained before the tire leaves the platform.
-- The designed gear's runs sit beside the starting gear's in the report.
local dt = require "droptest"

dt.campaign "orifice design"

local gear = dt.gear "gears/paper_mlg.lua"
local conditions = dt.sweep { sink_speed = {4, 5, 6, 7}, lift_ratio = 1 }

dt.runs { gear = gear, conditions = conditions, models = {"theoretical"} }
dt.design_orifice {
  name = "pin 4-7 m/s",
  gear = gear,
  goal = "efficiency",
  pin_points = 4,
  area = {"30 mm2", "300 mm2"},         -- the 12.4 mm orifice of Table 1 is 121 mm2
  conditions = conditions,
  max_stroke = 0.470,
  max_load_factor = 6.0,
  max_rebound = 0.5,
  max_evaluations = tonumber(dt.param("max_evaluations", "300")),
  label = "Theoretical simulation, metering pin designed",
}

-- the design holds its constraints at every condition
dt.criterion { "max_stroke <= 0.470", source = "designed:pin 4-7 m/s" }
dt.criterion { "load_factor <= 6", source = "designed:pin 4-7 m/s" }
dt.criterion { "rebound <= 0.5", source = "designed:pin 4-7 m/s" }

dt.report { format = "md" }
