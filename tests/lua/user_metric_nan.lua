-- A user metric that gives NaN or an infinity for some runs: those runs are stored without it
-- (as a built-in metric that does not apply), the others with it; a criterion on it fails as
-- missing where it has no value (tests/campaign.sh). It used to end the campaign with a
-- constraint error and no run stored.
local dt = require "droptest"
dt.campaign "user metric nan"
local gear = dt.gear "gear.lua"
dt.metric("odd", "1", function(r) return r.metrics.max_stroke > 0.42 and 0 / 0 or 1 / 0 < 0 and 0 or 1 end)
dt.criterion "odd <= 2"
dt.runs { gear = gear, duration = 0.6, history = "none", sweep = { sink_speed = {3, 5} } }
