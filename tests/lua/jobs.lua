-- A campaign for --jobs (tests/jobs.sh): a lazy sweep whose runs the workers simulate, one of
-- them failing there (the reduced-mass drop at 0 m/s), a run with a lift law in Lua (which
-- runs in the parent), criteria, a user metric from the history and hooks; stored alike
-- whatever --jobs. --param stop=K: the on_run hook stops the campaign once run K is stored.
local dt = require "droptest"
dt.campaign "jobs"
local gear = dt.gear "gear.lua"
local speeds, n = {}, dt.param("n", 12)
for i = 0, n - 1 do speeds[#speeds + 1] = 6.6 * i / n end
dt.runs { gear = gear, sweep = { sink_speed = speeds, lift_ratio = {0.5, 1.0} },
          models = {"theoretical", "reduced-mass"}, duration = 0.6, rate = 200,
          label = function(g, c, m) return string.format("%s %.1f %.1f", m, c.sink_speed, c.lift_ratio) end }
dt.run { gear = gear, condition = dt.condition { sink_speed = 5 }, label = "lift law",
         lift = function(t) return 1.0 - 0.5 * math.min(t / 0.2, 1) end }
dt.run { gear = gear, condition = dt.condition { sink_speed = 6 }, label = "last" }
dt.criterion "max_stroke <= 0.4"
dt.criterion { "max_tire_force <= 2e5", source = "theoretical" }
dt.metric("samples", "1", function(r) return #r:channel("time") end)
local stop = dt.param("stop", 0)
function on_run(r) if r.run_id == stop then error("stopped once run " .. stop .. " is stored") end end
function on_failure(r) assert(r.message ~= nil) end
