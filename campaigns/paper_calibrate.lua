-- Calibrating the paper's gear on its drop test (the paper's argument for drop tests: the
-- theoretical model's sensitive parameters are corrected against parameter-selection drops,
-- then the corrected model is trusted where no drop was made). The measured 5 m/s row of
-- Table 3 is the only drop test we have: the unknown parameters of campaigns/gears/paper_mlg.lua
-- are calibrated on it, and the calibrated gear predicts 4, 6 and 7 m/s. The report shows the
-- gear as it was and as calibrated beside the drop test, says which condition served for the
-- calibration and which are predictions, and gives each calibrated figure its band.
local dt = require "droptest"

dt.campaign "paper calibration"

local gear = dt.gear "gears/paper_mlg.lua"
local budget = tonumber(dt.param("max_evaluations", "800"))

local speeds = {4, 5, 6, 7}
dt.runs { gear = gear, conditions = dt.sweep { sink_speed = speeds, lift_ratio = 1 },
          models = {"theoretical"} }
dt.import { file = "data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }

-- What the twin (tests/test_twin.c, docs/calibration.md) shows a calibration needs to reach a
-- real gear: a metering pin (four areas, from the paper's 12.4 mm orifice, 121 mm2, at 0, 160,
-- 320 and 480 mm), a tire curve free in scale and progression (docs/paper-gear.md: a constant
-- orifice and a linear tire cannot reach the drop test), the seal friction and the tire
-- damping; with priors (sd) where the paper gives a value or a range, and a global phase,
-- since four figures leave a wide valley.
local mm2 = 1e-6
local pinned = gear:with { name = "paper main gear, metering pin",
  strut = { oil = { main = { orifice = {{0, 121 * mm2}, {0.16, 121 * mm2}, {0.32, 121 * mm2},
                                        {0.48, 121 * mm2}} } } } }

dt.calibrate {
  name = "Table 3 drop test",
  gear = pinned,
  model = "theoretical",
  measured = "measured",
  parameters = {
    {"strut.oil.main.orifice[1]", "40 mm2", "300 mm2", sd = "150 mm2"},
    {"strut.oil.main.orifice[2]", "40 mm2", "300 mm2", sd = "150 mm2"},
    {"strut.oil.main.orifice[3]", "40 mm2", "300 mm2", sd = "150 mm2"},
    {"strut.oil.main.orifice[4]", "40 mm2", "300 mm2", sd = "150 mm2"},
    {"tire.scale", 0.3, 1.5, sd = 1},              -- the tire curve's forces
    {"tire.progression", 0.0, 1.5, sd = 2},        -- its shape: linear (0) or stiffening
    {"tire.damping", 0.0, 0.2, sd = 0.04},         -- s/m, C_T: the paper's 0.04
    {"strut.air.volume", 0.0079, 0.0120, sd = 0.001},  -- m3, V0: above A_a S_max = 0.00782 m3
    {"strut.air.polytropic", 1.0, 1.4, sd = 0.15}, -- n, isothermal to adiabatic
    {"strut.friction.seal", 0.0, 0.12, sd = 0.02},
  },
  -- the four measured figures alike: none is the engineer's to give up
  metrics = { max_cg_displacement = 1, max_stroke = 1, max_tire_force = 1, system_energy = 1 },
  max_evaluations = budget,
  global = "mlsl", global_evaluations = math.min(400, budget - 1),
  predict = dt.sweep { sink_speed = {4, 6, 7}, lift_ratio = 1 },
  label = "Theoretical simulation, calibrated at 5 m/s",
}

-- The calibrated gear's figures against the drop test it was calibrated on: the stroke within
-- 5 %, the energy within the paper's 3.97 %. The CG travel (7.5 %) and the tire force (7.9 %)
-- miss the aim of 5 % and are reported, not held: a softening tire (progression down to -1)
-- reaches 3.3 % and 3.0 % at 5 m/s but lets the CG travel 964 mm at 7 m/s (docs/paper-gear.md),
-- and the calibration itself says its predictions are not to be trusted (a misfit of 39, nine
-- of ten parameters unidentified by four figures).
local calibrated = "calibrated:Table 3 drop test"
dt.criterion { "max_stroke_error <= 0.05", source = calibrated }
dt.criterion { "energy_error <= 0.04", source = calibrated }

dt.compare { reference = "measured" }
dt.report { format = "md" }
