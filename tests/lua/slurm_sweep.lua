-- The campaign of tests/slurm.sh: n theoretical drops (a sweep of sink speed and lift ratio),
-- metrics only, run in shards on a one-node Slurm cluster and in one process; a criterion, so
-- that verdicts are merged too. --param note= goes into every label (the test gives it quotes,
-- $( ) and backquotes: the job scripts must pass it through, not run it).
local dt = require "droptest"
dt.campaign "slurm_sweep"
local gear = dt.gear "gear.lua"
local n, note = dt.param("n", 2000), dt.param("note", "")
local speeds = {}
for i = 1, n // 2 do speeds[i] = 3 + 4 * (i - 1) / (n // 2) end
dt.runs { gear = gear, sweep = { sink_speed = speeds, lift_ratio = {0.8, 1.0} }, duration = 0.6,
          rate = 200, history = "none",
          label = function(g, c, m) return string.format("%s%.4f %.1f", note, c.sink_speed, c.lift_ratio) end }
dt.criterion "max_stroke <= 0.46"
