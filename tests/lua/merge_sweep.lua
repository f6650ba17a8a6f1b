-- A metrics-only sweep of 5 n theoretical drops (n sink speeds from 2.5 m/s by 0.1 mm/s steps,
-- by five lift ratios) with one criterion: the shards tests/perf/bench_merge.sh merges.
local dt = require "droptest"
dt.campaign "merge sweep"
local gear = dt.gear "gear.lua"
local n = tonumber(dt.param("n", "10"))
dt.criterion "max_stroke <= 0.42"
dt.runs { gear = gear, duration = 0.6, history = "none",
          sweep = { sink_speed = dt.range(2.5, 2.5 + 0.0001 * (n - 1), 0.0001),
                    lift_ratio = {0.6, 0.7, 0.8, 0.9, 1.0} } }
