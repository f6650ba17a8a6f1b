-- The planned drop test checked on the drop rig before test day (Section 2.3, Eq. 8-16): the
-- paper's main gear on the paper's lift-simulation rig, lift ratio 1, by the rig model.
--   planned   5 m/s level, as the rig will run it: Section 2.3's lift-loading criteria, the
--             lift constant through the impact and the sink speed at contact unchanged by
--             it, and the pistons inside their stroke;
--   early     the same with the caps set 30 mm high, so that the basket meets them before the
--             tire meets the platform: the lift then slows the sink speed (reported, and held
--             to no criterion: it is the mistake the check is there to catch);
--   dragged   a carrier landing's 60 m/s horizontal speed and 6 degrees nose-up, the wheel
--             not pre-spun, half pre-spun and pre-spun to rolling speed (Eq. 14): spin-up
--             time, drag load and spring-back.
-- One line a run is the report: the Tables 3-4 report keeps the latest run of a source at a
-- condition, and the variants here share theirs. The third criterion of Section 2.3, the attitude unchanged, holds by construction here:
-- the actuators push at the drop body's centre of gravity (Fig. 7) and the basket runs on
-- its guides. A bench drop measures it (issue 6).
local dt = require "droptest"

dt.campaign "rig check"

local gear = dt.gear "gears/paper_mlg.lua"
local rig = dt.rig "rigs/paper_rig.lua"

-- how far the lift moved the sink speed at contact off the planned one, as a fraction
dt.metric("sink_speed_change", "1", function(r)
  return math.abs(r.metrics.sink_speed_contact - r.condition.sink_speed) / r.condition.sink_speed
end)

local planned = dt.condition { sink_speed = 5, lift_ratio = 1, tag = "planned" }
dt.run { gear = gear, rig = rig, model = "rig", condition = planned, label = "planned" }
dt.run { gear = gear, rig = rig:with { actuator = { cap_gap = -0.03 } }, model = "rig",
         condition = dt.condition { sink_speed = 5, lift_ratio = 1, tag = "early" },
         label = "caps 30 mm early" }

local dragged = dt.condition { sink_speed = 5, lift_ratio = 1, horizontal_speed = 60,
                               attitude = 6 * math.pi / 180, tag = "dragged" }
for _, prespin in ipairs { 0, 0.5, 1 } do
  dt.run { gear = gear, rig = rig:with { wheel = { prespin = prespin } }, model = "rig",
           condition = dragged, label = string.format("pre-spin %.0f %%", 100 * prespin) }
end

dt.criterion { "lift_max_ratio <= 1.3", tag = "planned", source = "rig" }
dt.criterion { "lift_min_ratio >= 0.9", tag = "planned", source = "rig" }
dt.criterion { "sink_speed_change <= 0.01", tag = "planned", source = "rig" }
dt.criterion { "actuator_travel <= 0.9", source = "rig" }   -- the actuators' stroke, m
dt.criterion { "energy_residual <= 1e-3", source = "rig" }

local function mm(x) return x and string.format("%.1f mm", 1e3 * x) or "-" end
local function kN(x) return x and string.format("%.1f kN", 1e-3 * x) or "-" end
function on_run(r)
  local m = r.metrics
  print(string.format("%-18s sink speed at contact %.3f m/s, lift %.2f-%.2f of %s (%.4f MPa), "
                      .. "rise %.1f ms, piston %s", r.label, m.sink_speed_contact,
                      m.lift_min_ratio or 0, m.lift_max_ratio or 0, kN(m.lift),
                      (m.lift_pressure or 0) * 1e-6, (m.lift_rise_time or 0) * 1e3,
                      mm(m.actuator_travel)))
  if r.tag == "dragged" then
    print(string.format("%-18s spin-up %s, drag %s, aft %s, spring-back %s, slip work %.0f J",
                        "", m.spin_up_time and string.format("%.1f ms", 1e3 * m.spin_up_time)
                        or "none", kN(m.max_drag_load), mm(m.max_aft_deflection),
                        mm(m.max_spring_back), m.platform_friction_work or 0))
  end
end
