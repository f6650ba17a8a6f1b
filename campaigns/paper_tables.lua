-- The paper's study, Tables 3-4: the main gear of Tables 1-2 dropped at 4, 5, 6 and 7 m/s
-- with lift equal to weight (lift ratio 1), by the theoretical two-mass model and by the
-- model of the drop rig (the "drop simulation" rows); the measured 5 m/s drop of Table 3,
-- imported from data/table3_measured.csv; the paper's own computed rows as a further
-- reference; the comparison tables printed at the end. `make demo` runs it.
local dt = require "droptest"

dt.campaign "paper tables"

local gear = dt.gear "gears/paper_mlg.lua"
local rig = dt.rig "rigs/paper_rig.lua"
local rtol = dt.param("rtol", 1e-6)

-- Table 2: level landing, lift ratio 1. The release heights come from V^2 / 2g.
local conditions = dt.sweep { sink_speed = {4, 5, 6, 7}, lift_ratio = 1.0 }
dt.runs { gear = gear, rig = rig, conditions = conditions, models = {"theoretical", "rig"},
          rtol = rtol }

-- The measured row of Table 3.
dt.import { file = "data/table3_measured.csv", gear = gear, source = "measured",
            label = "Drop test" }

-- The paper's computed rows (Tables 3-4), kept as reference sources to compare against.
local paper = {
  [5] = { theoretical = {"488.24 mm", "423.36 mm", "247.28 kN", "119859.44 J", "107519.28 J"},
          drop        = {"495.92 mm", "427.84 mm", "236.48 kN", "116721.68 J", "103828.96 J"} },
  [6] = { theoretical = {"531.36 mm", "445.92 mm", "323.60 kN", "172514.56 J", "151383.28 J"},
          drop        = {"530.40 mm", "445.44 mm", "316.80 kN", "161567.52 J", "141260.24 J"} },
}
local columns = {"max_cg_displacement", "max_stroke", "max_tire_force", "system_energy",
                 "strut_energy"}
local references = {
  {row = "theoretical", source = "paper:theoretical", label = "Theoretical simulation (paper)"},
  {row = "drop", source = "paper:drop-simulation", label = "Drop simulation (paper)"},
}
for _, v in ipairs {5, 6} do
  for _, ref in ipairs(references) do
    local figures = {}
    for i, name in ipairs(columns) do figures[name] = paper[v][ref.row][i] end
    dt.measured { gear = gear, condition = dt.condition { sink_speed = v, lift_ratio = 1.0 },
                  source = ref.source, kind = "reference", label = ref.label, figures = figures }
  end
end

-- The paper's verdict: its computed figures agree with the drop test within 3.97 %, which
-- "satisfies engineering requirements". Ours are held to 5 % on travel and energy; the tire
-- force is the known disagreement of the paper's rows (docs/paper-gear.md).
dt.criterion { "max_cg_displacement_error <= 0.05", source = "theoretical" }
dt.criterion { "max_stroke_error <= 0.05", source = "theoretical" }
dt.criterion { "energy_error <= 0.05", source = "theoretical" }
-- and the gear stays within its structural stroke at every sink speed
dt.criterion { "max_stroke <= 0.480", source = "theoretical" }
-- The drop simulation against the drop test, as the paper holds its own (3.97 % at most).
dt.criterion { "max_cg_displacement_error <= 0.05", source = "rig" }
dt.criterion { "energy_error <= 0.05", source = "rig" }
-- Section 2.3's first lift-loading criterion on the planned rig: once the pads are
-- compressed the lift stays near its set-point. The pistons' inertia makes it overshoot at
-- contact, the more the faster the drop (docs/rig-file.md): held to +30 % / -10 %.
dt.criterion { "lift_max_ratio <= 1.3", source = "rig" }
dt.criterion { "lift_min_ratio >= 0.9", source = "rig" }

dt.compare { reference = "measured" }
dt.report { format = "md" }

-- The report to hand over (one self-contained HTML file) and the load-stroke diagrams of
-- Figs. 9-12, into the folder --param out=DIR names (default: reports/ beside this script).
local out = dt.param("out", "reports")
dt.report { format = "html", out = out .. "/paper_tables.html" }
for _, v in ipairs {4, 5, 6, 7} do
  dt.plot { kind = "load-stroke", sink = v, out = string.format("%s/load_stroke_%d.svg", out, v) }
end
-- and Fig. 8's question, the actuators' pressure through the 5 m/s drop on the rig
dt.plot { kind = "time", sink = 5, channels = {"lift", "actuator_pressure", "piston_travel"},
          title = "Lift actuators through the 5 m/s drop (Fig. 8)",
          out = out .. "/actuator_pressure_5.svg" }

function on_finish(summary)
  print(string.format("paper tables: %d runs, %d criteria passed, %d failed",
                      summary.runs, summary.criteria_passed, summary.criteria_failed))
end
