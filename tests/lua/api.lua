-- The Lua API's functions, each against what it must give (run by tests/campaign.sh).
local dt = require "droptest"
dt.campaign "api"

local function raises(pattern, f, ...)
  local ok, err = pcall(f, ...)
  assert(not ok, "expected an error matching " .. pattern)
  assert(tostring(err):find(pattern, 1, true), "error '" .. tostring(err) .. "' lacks '" .. pattern .. "'")
end
local function near(a, b, tol, what)
  assert(math.abs(a - b) <= tol, string.format("%s: %.12g, expected %.12g within %g", what, a, b, tol))
end

-- gears and variants
local gear = dt.gear "gear.lua"
assert(gear.name == "paper main gear" and gear.sprung_mass == 9200)
local soft = gear:with { strut = { air = { pressure = 1.2e6 } } }
assert(soft.name == "paper main gear [strut.air.pressure=1200000.0]", soft.name)
assert(soft:params().strut.air.pressure == 1.2e6 and gear:params().strut.air.pressure ~= 1.2e6)
assert(soft.hash ~= gear.hash)
raises("strut.air.volume = 0.001 m3: must be above", gear.with, gear, { strut = { air = { volume = 0.001 } } })
raises("unknown field 'strut.air.presure'", gear.with, gear, { strut = { air = { presure = 1 } } })
raises("stay inside the campaign's folder", dt.gear, "../campaigns/gears/paper_mlg.lua")
raises("stay inside the campaign's folder", dt.gear, "/etc/passwd")

-- plots: the kinds and devices there are, and paths that stay inside
raises("kind 'power': expected load-stroke, time or sweep", dt.plot, { kind = "power", out = "p.svg" })
raises("expected a file ending in .svg, .png or .pdf", dt.plot, { kind = "sweep", out = "p.jpg" })
raises("unknown field 'file'", dt.plot, { kind = "sweep", file = "p.svg" })
raises("unknown metric 'peak'", dt.plot, { kind = "sweep", out = "p.svg", metric = "peak" })
raises("stay inside the campaign's folder", dt.plot, { kind = "sweep", out = "/tmp/p.svg" })
raises("stay inside the campaign's folder", dt.plot, { kind = "sweep", out = "../p.svg" })

-- conditions: free fall gives h = V^2 / 2g; guide friction lengthens it; a height gives V
local c = dt.condition { sink_speed = 5 }
near(c.release_height, 25 / (2 * dt.g), 1e-12, "h = V^2 / 2g")
assert(c.lift_ratio == 1.0)
local cf = dt.condition { sink_speed = 5, guide_friction = 0.02 }
near(cf.release_height, 25 / (2 * dt.g * 0.98), 1e-12, "h with guide friction")
local ch = dt.condition { release_height = 1.0 }
near(ch.sink_speed, math.sqrt(2 * dt.g), 1e-12, "V = sqrt(2 g h)")
near(dt.condition { sink_speed = "10 ft/s" }.sink_speed, 3.048, 1e-12, "ft/s")
raises("lift_ratio = 1.2: expected 0 to 1 (Eq. 10", dt.condition, { sink_speed = 5, lift_ratio = 1.2 })
raises("unknown field 'sink'", dt.condition, { sink = 5 })
raises("give sink_speed (m/s) or release_height (m)", dt.condition, { lift_ratio = 1 })
-- core's one check of conditions, on what is given and on what follows from it (before: the
-- attitude and the derived height were checked by no one until the run failed)
raises("attitude = 1 rad: expected -0.5236 to 0.5236 rad", dt.condition, { sink_speed = 5, attitude = 1 })
raises("horizontal_speed = 200 m/s: expected 0 to 150 m/s", dt.condition, { sink_speed = 5, horizontal_speed = 200 })
raises("release_height = 203.943 m: expected 0 to 20 m, from the sink_speed and guide_friction given",
       dt.condition, { sink_speed = 20, guide_friction = 0.9 })
raises("sink_speed = 25 m/s: expected 0 to 20 m/s", dt.condition, { sink_speed = 25 })

-- sweeps are products; ranges include their ends
local sw = dt.sweep { sink_speed = {4, 5, 6}, lift_ratio = {0.8, 1.0} }
assert(#sw == 6, #sw)
assert(#dt.range(3, 8, 0.5) == 11 and dt.range(3, 8, 0.5)[11] == 8)
assert(#dt.sweep { {sink_speed = 4}, {sink_speed = 5, tag = "x"} } == 2)

-- units where figures are typed in
near(dt.si("423.60 mm"), 0.4236, 1e-15, "mm")
near(dt.si("240.88 kN"), 240880, 1e-9, "kN")
assert(dt.si(3) == 3)
raises("unknown unit 'furlong'", dt.si, "3 furlong")

-- parameters from the command line (tests/campaign.sh passes speed=6)
assert(dt.param("speed", 5) == 6, "the --param value")
assert(dt.param("absent", 7) == 7, "the default")

-- criteria parse, and refuse what they cannot check
raises("unknown quantity 'stroke_max'", dt.criterion, "stroke_max <= 1")
raises("expected 'quantity OP limit'", dt.criterion, "max_stroke = 1")
dt.criterion "max_stroke <= 480 mm"
dt.criterion { "energy_error <= 0.5", source = "theoretical" }

-- runs: misuse raises
raises("unknown field 'modle'", dt.run, { gear = gear, condition = c, modle = "x" })
raises("model 'rig2'", dt.run, { gear = gear, condition = c, model = "rig2" })
raises("gear must be a droptest.gear", dt.run, { gear = {}, condition = c })
raises("expected a droptest.condition", dt.run, { gear = gear, condition = { sink_speed = 5 } })

-- simulate now: a result with metrics and channels (a dry run simulates nothing)
local r, why = dt.simulate { gear = gear, condition = c }
if r == nil then
  assert(why == "dry run: nothing is simulated", why)
else
  assert(r.ok and r.source == "theoretical")
  near(r.metrics.sink_speed_contact, 5, 1e-9, "contact speed")
  local t, stroke = r:channel("time"), r:channel("stroke")
  assert(#t == #stroke and #t > 100)
  raises("no channel 'strokes'", r.channel, r, "strokes")
  r:close()
  r:close() -- safe twice
  -- an expected failure is nil and the reason: a lift law that raises
  local nothing, reason = dt.simulate { gear = gear, condition = c, lift = function() error("boom") end }
  assert(nothing == nil and reason:find("lift law: ", 1, true) and reason:find("boom", 1, true), reason)
end

-- a user metric over the time history: the largest CG acceleration by differences
dt.metric("peak_deceleration", "m/s2", function(res)
  local tt, v = res:channel("time"), res:channel("cg_velocity")
  local peak = 0
  for i = 2, #tt do peak = math.max(peak, -(v[i] - v[i - 1]) / (tt[i] - tt[i - 1])) end
  return peak
end)

raises("name must be an identifier", dt.metric, "2fast", function() return 1 end)
raises("is a built-in metric", dt.metric, "max_stroke", function() return 1 end)

-- the plan
dt.runs { gear = gear, conditions = dt.sweep { sink_speed = {5, 6} }, models = {"theoretical", "reduced-mass"} }
dt.measured { gear = gear, condition = c, figures = { max_stroke = "423.60 mm", max_cg_displacement = "489.36 mm" } }

local seen, failures = 0, 0
function on_run(res)
  seen = seen + 1
  assert(res.run_id and res.metrics.peak_deceleration and res.metrics.peak_deceleration > 0)
end
function on_failure() failures = failures + 1 end
function on_finish(summary)
  assert(seen == 4 and failures == 0 and summary.runs == 4 and summary.measured == 1, seen)
  local results = dt.results()
  assert(#results == 5, #results)
  print("api: ok")
end
