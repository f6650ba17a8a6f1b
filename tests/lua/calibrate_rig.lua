-- The rig model calibrated against a drop test (docs/calibration.md): a truth rig with stiffer,
-- more damped lift pads than the rig file's makes the drop; a calibration frees the pads by
-- their rig-file paths, with the rig model, and predicts 4 and 6 m/s with the calibrated rig.
local dt = require "droptest"
dt.campaign "calibrate rig"

local gear = dt.gear "gear.lua"
local rig = dt.rig "rig.lua"
local truth = rig:with { actuator = { pad = { stiffness = 8e5, damping = 3e3 } } }
local c = dt.condition { sink_speed = 5, lift_ratio = 1 }
local r = assert(dt.simulate { gear = gear, rig = truth, condition = c, model = "rig" })
local figures = {}
for _, k in ipairs { "max_cg_displacement", "max_stroke", "max_tire_force", "system_energy",
                     "lift_max_ratio", "lift_min_ratio" } do
  figures[k] = r.metrics[k]
end
dt.calibrate {
  name = "rig pads", gear = gear, rig = rig, model = "rig",
  targets = { { condition = c, figures = figures } },
  parameters = { { "rig.actuator.pad.stiffness", 2e5, 2e6 }, { "rig.actuator.pad.damping", 500, 8e3 } },
  metrics = { max_cg_displacement = 1, max_stroke = 1, max_tire_force = 1, system_energy = 1,
              lift_max_ratio = 1, lift_min_ratio = 1 },
  predict = dt.sweep { sink_speed = { 4, 6 }, lift_ratio = 1 },
}
