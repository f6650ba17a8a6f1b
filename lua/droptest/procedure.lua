-- droptest.procedure: the landing-gear drop test procedure of Fig. 6, one function a step
-- (docs/bench.md). `droptest run` carries out each planned drop test (dt.drop_test) by
-- calling procedure:run(T) with the test T: its bench (a droptest.Bench), gear, condition,
-- tolerances, and T:step{...} and T:drop(record, {...}) that store what happened. Every step
-- returns status, message, value, limit, unit (and the drop's run id and metrics):
-- status is "ok", "failed" (the test ends), "repeat" (the drop is made again) or "skipped".
--
-- A campaign uses it as it is, or replaces any step:
--   dt.drop_test { ..., procedure = dt.procedure:with { weigh = function(T) ... end } }
local P = {}

-- The procedure's own limits. The paper's: the low-height drop at 100 +- 20 mm, the release
-- height within 1 %, the measured force and the energy within 3 %. Ours: the strut's charge
-- within 2 % of the gear file's, the drop body within 0.5 % of the equivalent mass, the lift
-- pressure losing at most 0.1 % of its set-point over the 10 s hold.
P.tolerances = {
  filling = 0.02, mass = 0.005, low_height = 0.020, height = 0.01, force = 0.03,
  energy = 0.03, leak = 0.001,
}
P.max_repeats = 3   -- drops for one test, the first included
P.max_adjust = 0.25 -- the largest pressure correction one energy check may make, a fraction
P.low_height = 0.1  -- m
P.hold = 10         -- s, the lift pressure's hold in the systems' check

local function pct(x) return string.format("%.2f %%", 100 * x) end

-- Check the filling parameters of the test article: the strut's air charge.
function P.check_filling(T)
  local p, err = T.bench:read_filling()
  if p == nil and err then return "failed", err end
  if p == nil then return "skipped", "the bench does not read the strut's charge" end
  local e = math.abs(p - T.filling) / T.filling
  return e <= T.tolerances.filling and "ok" or "failed",
         string.format("strut air %.4f MPa, the gear file's %.4f MPa (%s off)", p * 1e-6,
                       T.filling * 1e-6, pct(e)), e, T.tolerances.filling, "1"
end

-- Weigh the drop body; adjust the ballast to the equivalent mass.
function P.weigh(T)
  local b, target = T.bench, T.setup.drop_mass
  local m, err = b:weigh()
  if not m then return "failed", err end
  if math.abs(m - target) > T.tolerances.mass * target then
    local ok, e2 = b:set_ballast(target - m)
    if not ok then return "failed", e2 end
    m, err = b:weigh()
    if not m then return "failed", err end
  end
  local e = math.abs(m - target) / target
  return e <= T.tolerances.mass and "ok" or "failed",
         string.format("drop body %.1f kg for %.1f kg (%s off)", m, target, pct(e)),
         e, T.tolerances.mass, "1"
end

-- Pressurise the lift-simulation actuators to the set-point of Eq. 16.
function P.pressurise(T)
  if not (T.pressure > 0) then
    return "skipped", "no lift set-point: the test names no rig (bench.rig) for Eq. 16's piston area"
  end
  local ok, err = T.bench:set_pressure(T.pressure)
  if not ok then return "failed", err end
  local p, e2 = T.bench:pressure()
  if not p then return "failed", e2 end
  return "ok", string.format("lift actuators at %.1f kPa for %.1f kPa (Eq. 16)", p * 1e-3,
                             T.pressure * 1e-3), p, T.pressure, "Pa"
end

-- Determine the zero point: the body lowered until the tire touches the platform.
function P.zero_point(T)
  local ok, err = T.bench:zero_point()
  return ok and "ok" or "failed", err
end

-- One drop from height h: zero the platform and sensors, arm, release, capture, store.
-- Returns the step's outcome with the run id and the drop's metrics.
function P.drop_from(T, h, label, low)
  local b = T.bench
  local ok, err = b:zero()
  if ok then ok, err = b:arm { rate = T.rate, duration = math.sqrt(2 * h / T.g) + T.impact } end
  if ok then ok, err = b:release() end
  if not ok then return "failed", err end
  local setup = T.setup
  if low then
    setup = {}
    for k, v in pairs(T.setup) do setup[k] = v end
    setup.sink_speed = math.sqrt(2 * T.g * h)
  end
  local record
  record, err = b:capture(setup)
  if not record then return "failed", err end
  local run_id, metrics = T:drop(record, { label = label, low = low })
  if T.record and not low then
    local ok, werr = record:write(string.format(T.record, T.drops))
    if not ok then return "failed", werr end
  end
  local samples = record.samples
  record:close()
  if not run_id then return "failed", metrics end
  return "ok", string.format("%s: %d samples at %.0f Hz", label, samples, T.rate),
         nil, nil, nil, run_id, metrics
end

-- The low-height drop, H = 100 +- 20 mm: every channel must show a signal.
function P.low_drop(T)
  if not T.bench:info().repeatable then
    return "skipped", "a recording holds one drop: no low-height drop"
  end
  local ok, err = T.bench:raise(P.low_height)
  if not ok then return "failed", err end
  local h, e2 = T.bench:height()
  if not h then return "failed", e2 end
  if math.abs(h - P.low_height) > T.tolerances.low_height then
    return "failed", string.format("low-height drop at %.1f mm: expected 100 +- 20 mm", h * 1e3),
           h, P.low_height, "m"
  end
  local s, msg, _, _, _, run_id, m = T.procedure.drop_from(T, h, "low-height drop", true)
  if s ~= "ok" then return s, msg end
  for _, name in ipairs { "max_tire_force", "max_stroke", "max_cg_displacement" } do
    if not m[name] or m[name] <= 0 then
      return "failed", "the low-height drop shows no " .. name .. ": check the sensors",
             nil, nil, nil, run_id
    end
  end
  return "ok", string.format("low-height drop from %.1f mm: tire force %.1f kN", h * 1e3,
                             m.max_tire_force * 1e-3), h, P.low_height, "m", run_id
end

-- Confirm the operating status of each system: the sensors' self-test, and the lift
-- pressure held (a leak shows as a loss over the hold).
function P.confirm(T)
  local b = T.bench
  local ok, err = b:check_sensors()
  if not ok then return "failed", err end
  local p0, e0 = b:pressure()
  if not p0 then return "failed", e0 end
  ok, err = b:hold(P.hold)
  if not ok then return "failed", err end
  local p1, e1 = b:pressure()
  if not p1 then return "failed", e1 end
  if not (T.pressure > 0) then return "ok", "sensors pass their self-test; no lift to hold" end
  local loss = (p0 - p1) / T.pressure
  if loss > T.tolerances.leak then
    return "failed", string.format("the lift pressure fell %.1f kPa in %g s (%s of the set-point): "
                                   .. "a leak", (p0 - p1) * 1e-3, P.hold, pct(loss)),
           loss, T.tolerances.leak, "1"
  end
  return "ok", string.format("sensors pass their self-test; lift pressure held within %s",
                             pct(math.max(loss, 0))), loss, T.tolerances.leak, "1"
end

-- Record the system's operating conditions (the readings go to the log).
function P.record_conditions(T)
  local p = T.bench:pressure()
  return "ok", string.format("sink speed %.3f m/s, lift ratio %.2f, release height %.4f m, "
                             .. "lift pressure %s, drop mass %.1f kg", T.condition.sink_speed,
                             T.condition.lift_ratio, T.release_height,
                             p and string.format("%.1f kPa", p * 1e-3) or "unread",
                             T.setup.drop_mass)
end

-- Raise the body to the release height, within 1 % (raised again while it is not).
function P.raise(T, height)
  local b, tol = T.bench, T.tolerances.height
  local h, err
  for _ = 1, 3 do
    local ok, e = b:raise(height)
    if not ok then return "failed", e end
    h, err = b:height()
    if not h then return "failed", err end
    if math.abs(h - height) <= tol * height then
      return "ok", string.format("raised to %.4f m for %.4f m", h, height),
             math.abs(h - height) / height, tol, "1"
    end
    b:safe()   -- lowered, and the air vented: set again below
    local ok2, e2 = b:set_pressure(T.pressure)
    if not ok2 then return "failed", e2 end
  end
  return "failed", string.format("the release height stays %.4f m for %.4f m (more than %s off)",
                                 h, height, pct(tol)), math.abs(h - height) / height, tol, "1"
end

-- Unlock and drop, with the record captured and stored as a run of the bench's source.
function P.drop(T)
  T.drops = T.drops + 1
  return T.procedure.drop_from(T, T.release_height, string.format("drop %d", T.drops), false)
end

-- Is the measured force error <= 3 %? The platform's peak against the drop body's force
-- balance (docs/bench.md).
function P.check_force(T, m)
  local e = m.force_deviation
  if not e then return "failed", "no force check: the record lacks a channel it needs" end
  return e <= T.tolerances.force and "ok" or "repeat",
         string.format("measured force %s off its reference", pct(e)), e, T.tolerances.force, "1"
end

-- Check the sensors' sensitivity and eliminate line interference (a sensor that fails its
-- self-test ends the test).
function P.check_sensors(T)
  local ok, err = T.bench:check_sensors()
  return ok and "ok" or "failed", ok and "sensors pass their self-test" or err
end

-- Is the energy error <= 3 %? The system energy against the condition's impact energy. When
-- the lift that acted is right and the energy is not, the sink speed at contact is wrong, which
-- no pressure mends: the test fails (Section 2.3's second criterion says why).
function P.check_energy(T, m)
  local e, acted = m.energy_deviation, m.lift_from_energy
  if not e or not acted then return "failed", "no energy check: the record lacks a channel it needs" end
  local msg = string.format("energy %s off the impact energy; the lift that acted %.1f kN for %.1f kN",
                            pct(e), acted * 1e-3, T.lift * 1e-3)
  if e <= T.tolerances.energy then return "ok", msg, e, T.tolerances.energy, "1" end
  if math.abs(acted / T.lift - 1) <= T.tolerances.energy then
    return "failed", string.format("%s: the lift is right, the sink speed at contact is not "
                                   .. "(%.3f m/s for %.3f m/s): check the release height and the "
                                   .. "actuators' caps", msg, m.sink_speed_contact or 0,
                                   T.condition.sink_speed), e, T.tolerances.energy, "1"
  end
  return "repeat", msg, e, T.tolerances.energy, "1"
end

-- Adjust the lift actuators' pressure: Eq. 16 is linear in p, so the set-point is scaled by
-- the lift wanted over the lift the energy balance says acted.
function P.adjust_pressure(T, m)
  local acted = m.lift_from_energy
  if not acted or acted <= 0 then return "failed", "no lift from the energy balance to adjust by" end
  local p = T.pressure * T.lift / acted
  if math.abs(p / T.pressure - 1) > T.procedure.max_adjust then
    return "failed", string.format("the energy asks for the lift pressure %.1f kPa -> %.1f kPa, more "
                                   .. "than %s: not a pressure error; check the sensors and the rig",
                                   T.pressure * 1e-3, p * 1e-3, pct(T.procedure.max_adjust))
  end
  local ok, err = T.bench:set_pressure(p)
  if not ok then return "failed", err end
  local old = T.pressure
  T.pressure = p
  return "ok", string.format("lift pressure %.1f kPa -> %.1f kPa (Eq. 16)", old * 1e-3, p * 1e-3),
         p, old, "Pa"
end

-- The flow of Fig. 6. Returns "passed" or "failed" and why.
function P:run(T)
  T.procedure = self
  T.drops = 0
  local attempts = {}
  local function step(name, ...)
    local status, message, value, limit, unit, run_id, metrics = self[name](T, ...)
    attempts[name] = (attempts[name] or 0) + 1
    T:step { name = name, status = status, message = message, value = value, limit = limit,
             unit = unit, run_id = run_id, attempt = attempts[name] }
    return status, message and (name .. ": " .. message) or name, metrics
  end
  for _, name in ipairs { "check_filling", "weigh", "pressurise", "zero_point", "low_drop",
                          "confirm", "record_conditions" } do
    local status, message = step(name)
    if status == "failed" then return "failed", message end
  end
  local repeatable = T.bench:info().repeatable
  local last = "no drop"
  for _ = 1, self.max_repeats do
    local status, message = step("raise", T.release_height)
    if status == "failed" then return "failed", message end
    local m
    status, message, m = step("drop")
    if status == "failed" then return "failed", message end
    status, message = step("check_force", m)
    if status == "failed" then return "failed", message end
    if status == "repeat" then
      last = message
      local s2, m2 = step("check_sensors")
      if s2 == "failed" then return "failed", m2 end
    else
      status, message = step("check_energy", m)
      if status == "ok" then return "passed" end
      if status == "failed" then return "failed", message end
      last = message
      if repeatable then
        local s3, m3 = step("adjust_pressure", m)
        if s3 == "failed" then return "failed", m3 end
      end
    end
    if not repeatable then return "failed", last .. " (a recording cannot be repeated)" end
  end
  return "failed", string.format("%s, after %d drops", last, self.max_repeats)
end

-- A variant with some steps (or limits) replaced.
function P:with(t)
  local v = setmetatable({}, { __index = self })
  for k, x in pairs(t) do v[k] = x end
  if t.tolerances then
    v.tolerances = setmetatable({}, { __index = self.tolerances })
    for k, x in pairs(t.tolerances) do v.tolerances[k] = x end
  end
  return v
end

return P
