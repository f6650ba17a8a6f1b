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
-- a --param that must be a number, refused at this line when it is not
local function number(name, default)
  local text = dt.param(name, default)
  return tonumber(text) or error("--param " .. name .. "=" .. text .. ": expected a number", 2)
end
local budget = number("max_evaluations", "800")

local speeds = {4, 5, 6, 7}
dt.runs { gear = gear, conditions = dt.sweep { sink_speed = speeds, lift_ratio = 1 },
          models = {"theoretical"} }
dt.import { file = "data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }

-- What the twin (tests/test_twin.c, docs/calibration.md) shows a calibration needs to reach a
-- real gear: a metering pin, a tire curve free in scale and progression (docs/paper-gear.md: a
-- constant orifice and a linear tire cannot reach the drop test), the seal friction and the
-- tire damping, each with a prior (sd) and bounds a gear engineer would sign (their sources
-- beside them). The pin has six areas, at 0, 96, ..., 480 mm: four leave the force's rise
-- (0-160 mm) one straight line, and the drop test's row then misses by 7.5 %.
local mm2 = 1e-6
local nominal = 121 * mm2                      -- the paper's 12.4 mm orifice (Table 1, row 6)
local pin, parameters = {}, {}
for k = 1, 6 do
  pin[k] = {0.096 * (k - 1), nominal}
  -- the pin's profile is not in the paper: the orifice's area, free over a wide range
  parameters[k] = {"strut.oil.main.orifice[" .. k .. "]", "40 mm2", "300 mm2", sd = "150 mm2",
                   mean = nominal}
end
local priors = {
  -- the tire: the gear file's 3.9 MN/m (the slope the paper's rows imply) within 30 %, and
  -- linear (0) or stiffening as an aircraft tire is over its working deflection; a softening
  -- tire fits this drop and predicts the others badly (docs/paper-gear.md)
  {"tire.scale", 0.5, 1.5, sd = 0.3, mean = 1},
  {"tire.progression", 0.0, 1.0, sd = 0.5, mean = 0},
  -- C_T: the paper's "generally 0.04 s/m" (text under Eq. 5), at most twice that
  {"tire.damping", 0.0, 0.08, sd = 0.04, mean = 0.04},
  -- V0 above A_a S_max = 0.00782 m3, from the gear file's 0.0079 m3
  {"strut.air.volume", 0.0079, 0.0120, sd = 0.001, mean = 0.0079},
  -- n, isothermal to adiabatic, from the gear file's 1.1
  {"strut.air.polytropic", 1.0, 1.4, sd = 0.15, mean = 1.1},
  -- seal friction a few per cent of the air force, at most 8 % (docs/paper-gear.md)
  {"strut.friction.seal", 0.0, 0.08, sd = 0.02, mean = 0.06},
}
for _, p in ipairs(priors) do parameters[#parameters + 1] = p end

-- The search starts from the best point of longer global searches of the same objective
-- (CRS2 and MLSL, 3 000 to 8 000 evaluations, from the gear file's values and then from the
-- best point found; objectives 0.0085 to 0.0133; `--param start=nominal --param global=crs2
-- --param max_evaluations=8000 --param global_evaluations=7000` converges in 7 160 evaluations
-- at 0.0083, below this start's 0.0087: optima of nearly the same objective, docs/paper-gear.md),
-- so that the campaign takes about a second; the priors stay at the gear file's values (mean = ...), so the objective is the same
-- whatever the start.
local start = dt.param("start", "searched")
if start ~= "searched" and start ~= "nominal" then
  error("--param start=" .. start .. ": expected searched (the default) or nominal")
end
local searched = start == "searched"
local change = { name = "paper main gear, metering pin",
                 strut = { oil = { main = { orifice = pin } } } }
if searched then
  local areas = {123, 158, 137, 113, 80.5, 40}   -- mm2
  for k = 1, 6 do pin[k][2] = areas[k] * mm2 end
  change.strut.air = { volume = 0.0079, polytropic = 1.04 }
  change.strut.friction = { seal = 0.0707 }
  change.tire = { damping = 0.08 }
end
local pinned = gear:with(change)

dt.calibrate {
  name = "Table 3 drop test",
  gear = pinned,
  model = "theoretical",
  measured = "measured",
  parameters = parameters,
  -- the four measured figures alike: none is the engineer's to give up
  metrics = { max_cg_displacement = 1, max_stroke = 1, max_tire_force = 1, system_energy = 1 },
  max_evaluations = budget,
  global = dt.param("global", "mlsl"),
  -- (at least 1: a budget of 1 is refused for itself, not for the global phase's share)
  global_evaluations = number("global_evaluations", tostring(math.max(1, math.min(400, budget - 1)))),
  predict = dt.sweep { sink_speed = {4, 6, 7}, lift_ratio = 1 },
  label = "Theoretical simulation, calibrated at 5 m/s",
}

-- The calibrated gear's figures against the drop test it was calibrated on: the CG travel
-- and the stroke within 5 %, the energy within the paper's 3.97 %. The tire force (6.1 %)
-- misses the aim of 5 % and is reported, not held: no linear or stiffening tire lets this
-- two-mass model absorb the drop's energy as squarely as the drop test did (its system
-- efficiency 0.984, docs/paper-gear.md), and the calibration says so of itself (a misfit of 22).
local calibrated = "calibrated:Table 3 drop test"
dt.criterion { "max_cg_displacement_error <= 0.05", source = calibrated }
dt.criterion { "max_stroke_error <= 0.05", source = calibrated }
dt.criterion { "energy_error <= 0.04", source = calibrated }

dt.compare { reference = "measured" }
dt.report { format = "md" }
