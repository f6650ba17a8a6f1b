-- Calibrating the paper's gear on its drop test (the paper's argument for drop tests: the
-- theoretical model's sensitive parameters are corrected against parameter-selection drops,
-- then the corrected model is trusted where no drop was made). The measured 5 m/s row of
-- Table 3 is the only drop test we have: the unknown parameters of campaigns/gears/paper_mlg.lua
-- are calibrated on it, and the calibrated gear predicts 4, 6 and 7 m/s. The report shows the
-- gear as it was and as calibrated beside the drop test, and says which condition served for
-- the calibration and which are predictions.
local dt = require "droptest"

dt.campaign "paper calibration"

local gear = dt.gear "gears/paper_mlg.lua"
local budget = tonumber(dt.param("max_evaluations", "300"))

local speeds = {4, 5, 6, 7}
dt.runs { gear = gear, conditions = dt.sweep { sink_speed = speeds, lift_ratio = 1 },
          models = {"theoretical"} }
dt.import { file = "data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }

-- Four figures measured (the drop test has no strut energy), four parameters freed: the
-- ones docs/paper-gear.md had to choose, within physically plausible bounds.
dt.calibrate {
  name = "Table 3 drop test",
  gear = gear,
  model = "theoretical",
  measured = "measured",
  parameters = {
    {"strut.air.volume", 0.0079, 0.0120},   -- m3, V0: above A_a S_max = 0.00782 m3
    {"strut.oil.main.cd", 0.5, 0.95},       -- C_d of the main orifice
    {"strut.air.polytropic", 1.0, 1.4},     -- n, isothermal to adiabatic
    {"tire.scale", 0.5, 1.5},               -- the tire curve's forces
  },
  -- Travel first, as docs/paper-gear.md chose: the drop test's figures are not all reachable
  -- by one consistent model (docs/model.md: a system efficiency of 0.98), and the tire force is
  -- the one that gives (weight 0.05), the energy next (0.2: with lift equal to weight it is
  -- the impact energy, 1/2 M V^2, 1.3 % above the measured one whatever the gear).
  metrics = { max_cg_displacement = 1, max_stroke = 1, max_tire_force = 0.05, system_energy = 0.2 },
  max_evaluations = budget,
  predict = dt.sweep { sink_speed = {4, 6, 7}, lift_ratio = 1 },
  label = "Theoretical simulation, calibrated at 5 m/s",
}

-- the calibrated gear reproduces the travel and the energy it was calibrated on within the
-- paper's 3.97 %; the tire force is reported, not held (see above)
dt.criterion { "max_cg_displacement_error <= 0.04", source = "calibrated:Table 3 drop test" }
dt.criterion { "max_stroke_error <= 0.04", source = "calibrated:Table 3 drop test" }
dt.criterion { "energy_error <= 0.04", source = "calibrated:Table 3 drop test" }

dt.compare { reference = "measured" }
dt.report { format = "md" }
